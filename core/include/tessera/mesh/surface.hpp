// Boundary surface of a tetrahedral mesh.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "tessera/mesh/tet_mesh.hpp"

namespace tessera::mesh {

struct Surface {
  TriMesh mesh;                    // boundary triangles, CCW seen from outside (outward normals)
  std::vector<int> nodes;          // surface vertex i is tet-mesh node nodes[i] (ascending)
  Eigen::VectorXi tet_of_triangle; // the tet that owns each boundary triangle
};

// The faces used by exactly one tet, wound outward, with the vertices compacted to the nodes they use.
// `mesh` must be valid (see validate()): positively oriented and manifold.
Surface extract_surface(const TetMesh& mesh);

// Volume enclosed by a closed, outward-wound triangle surface, by the divergence theorem:
// V = Σ_triangles x0 · (x1 × x2) / 6 (taken about the vertex centroid).
double enclosed_volume_m3(const TriMesh& surface);

}  // namespace tessera::mesh
