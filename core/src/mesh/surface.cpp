#include "tessera/mesh/surface.hpp"

#include <Eigen/Geometry>
#include <array>

#include "tessera/mesh/faces.hpp"

namespace tessera::mesh {

Surface extract_surface(const TetMesh& mesh) {
  const std::vector<OrientedFace> faces = sorted_faces(mesh);
  std::vector<const OrientedFace*> boundary;
  for (std::size_t i = 0; i < faces.size();) {
    std::size_t j = i + 1;
    while (j < faces.size() && faces[j].key == faces[i].key) ++j;
    if (j - i == 1) boundary.push_back(&faces[i]);
    i = j;
  }
  Surface s;
  std::vector<int> vertex_of_node(static_cast<std::size_t>(mesh.num_nodes()), -1);
  for (const OrientedFace* f : boundary)
    for (int n : f->key) vertex_of_node[static_cast<std::size_t>(n)] = 0;
  for (int n = 0; n < mesh.num_nodes(); ++n)
    if (vertex_of_node[static_cast<std::size_t>(n)] == 0) {
      vertex_of_node[static_cast<std::size_t>(n)] = static_cast<int>(s.nodes.size());
      s.nodes.push_back(n);
    }
  s.mesh.positions_m.resize(3, static_cast<Eigen::Index>(s.nodes.size()));
  for (std::size_t i = 0; i < s.nodes.size(); ++i)
    s.mesh.positions_m.col(static_cast<Eigen::Index>(i)) = mesh.positions_m.col(s.nodes[i]);
  s.mesh.triangles.resize(3, static_cast<Eigen::Index>(boundary.size()));
  s.tet_of_triangle.resize(static_cast<Eigen::Index>(boundary.size()));
  for (std::size_t t = 0; t < boundary.size(); ++t) {
    const OrientedFace& f = *boundary[t];
    for (int a = 0; a < 3; ++a)
      s.mesh.triangles(a, static_cast<Eigen::Index>(t)) =
          vertex_of_node[static_cast<std::size_t>(mesh.tets(kTetFaces[f.local][a], f.tet))];
    s.tet_of_triangle[static_cast<Eigen::Index>(t)] = f.tet;
  }
  return s;
}

double enclosed_volume_m3(const TriMesh& surface) {
  // Measured from the vertex centroid c (any point gives the same V for a closed surface; a nearby one
  // avoids cancellation): V = Σ (x0 − c) · ((x1 − c) × (x2 − c)) / 6.
  if (surface.num_vertices() == 0) return 0;
  const Eigen::Vector3d c = surface.positions_m.rowwise().mean();
  double v = 0;
  for (int t = 0; t < surface.num_triangles(); ++t) {
    const auto& x = surface.positions_m;
    const Eigen::Vector3d a = x.col(surface.triangles(0, t)) - c, b = x.col(surface.triangles(1, t)) - c,
                          d = x.col(surface.triangles(2, t)) - c;
    v += a.dot(b.cross(d));
  }
  return v / 6.0;
}

}  // namespace tessera::mesh
