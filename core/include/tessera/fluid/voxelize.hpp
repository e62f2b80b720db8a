// Voxelisation of the cavity: which grid cells are fluid.
//
// A cell is fluid when its centre lies inside the cavity. For a closed triangle surface (the inner
// surface of the uterus wall, any orientation) inside-ness is ray parity: a ray along +x from the
// centre crosses the surface an odd number of times. The ray is offset by an irrational fraction of a
// cell (1e-6 h) so it never passes exactly through an edge or vertex of a grid-aligned mesh.
// Masks are dense (unpadded) arrays, index Grid::dense_index, 1 = fluid.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

#include "tessera/fluid/grid.hpp"
#include "tessera/mesh/tet_mesh.hpp"

namespace tessera::fluid {

using CellMask = std::vector<std::uint8_t>;

// Cells whose centres are inside the closed surface (positions_m 3×V, triangles 3×T). Throws
// tessera::Error (field "triangles"/"positions_m", element index) on out-of-range indices or
// non-finite positions.
CellMask voxelize_surface(const Grid& grid, const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xi& triangles);
CellMask voxelize_surface(const Grid& grid, const mesh::TriMesh& surface);

// The cavity of a wall mesh: for a closed wall the boundary component of the tet mesh that encloses
// no tissue; for a wall open through a canal (the uterus with its open cervical canal) the smooth
// boundary patch (split at edges sharper than 60°) that, with its opening capped by a flat fan of
// triangles over the opening's rim nodes (where the scope's sheath seals the canal), encloses no
// tissue. Re-wound so that its normals point out of the cavity (into the wall), as set_wall() and
// wall_forces_N() expect. nodes[i] is the tet-mesh node of surface
// vertex i, so the wall's node velocities can be gathered for the moving boundary. Throws
// tessera::Error when the mesh has no enclosed cavity.
struct CavitySurface {
  mesh::TriMesh mesh;
  std::vector<int> nodes;
};
CavitySurface cavity_surface(const mesh::TetMesh& wall);

// Cells whose centres satisfy `inside` (analytic domains: boxes, channels, ellipsoids).
CellMask voxelize_implicit(const Grid& grid, const std::function<bool(const Eigen::Vector3d&)>& inside);

}  // namespace tessera::fluid
