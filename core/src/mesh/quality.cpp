#include "tessera/mesh/quality.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "tessera/common/error.hpp"
#include "tessera/mesh/faces.hpp"

namespace tessera::mesh {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Corners {
  Eigen::Vector3d x[4];
};

Corners corners(const TetMesh& m, int e) {
  Corners c;
  for (int a = 0; a < 4; ++a) c.x[a] = m.positions_m.col(m.tets(a, e));
  return c;
}

class Accumulator {
 public:
  void add(double v) {
    min_ = std::min(min_, v);
    max_ = std::max(max_, v);
    sum_ += v;
    ++n_;
  }
  Stats stats() const { return n_ == 0 ? Stats{} : Stats{min_, max_, sum_ / static_cast<double>(n_)}; }

 private:
  double min_ = std::numeric_limits<double>::infinity();
  double max_ = -std::numeric_limits<double>::infinity();
  double sum_ = 0;
  long n_ = 0;
};

double mean_edge_length(const TetMesh& m) {
  double sum = 0;
  for (int e = 0; e < m.num_tets(); ++e) {
    const Corners c = corners(m, e);
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) sum += (c.x[a] - c.x[b]).norm();
  }
  return sum / (6.0 * m.num_tets());
}

}  // namespace

double signed_volume_m3(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2,
                        const Eigen::Vector3d& x3) {
  return (x1 - x0).dot((x2 - x0).cross(x3 - x0)) / 6.0;
}

double signed_volume_m3(const TetMesh& mesh, int tet) {
  const Corners c = corners(mesh, tet);
  return signed_volume_m3(c.x[0], c.x[1], c.x[2], c.x[3]);
}

double aspect_ratio(const TetMesh& mesh, int tet) {
  const Corners c = corners(mesh, tet);
  const Eigen::Vector3d a = c.x[1] - c.x[0], b = c.x[2] - c.x[0], d = c.x[3] - c.x[0];
  const double det = std::abs(a.dot(b.cross(d)));  // 6 |V|
  if (det == 0) return std::numeric_limits<double>::infinity();
  // Circumradius R = |a²(b×d) + b²(d×a) + d²(a×b)| / (12 |V|); inradius r = 3 |V| / (sum of face areas).
  const double circumradius = (a.squaredNorm() * b.cross(d) + b.squaredNorm() * d.cross(a) +
                               d.squaredNorm() * a.cross(b)).norm() / (2.0 * det);
  double area = 0;
  for (int k = 0; k < 4; ++k) {
    const auto& f = kTetFaces[k];
    area += 0.5 * (c.x[f[1]] - c.x[f[0]]).cross(c.x[f[2]] - c.x[f[0]]).norm();
  }
  const double inradius = 0.5 * det / area;
  return circumradius / (3.0 * inradius);
}

Eigen::Vector2d dihedral_range_deg(const TetMesh& mesh, int tet) {
  const Corners c = corners(mesh, tet);
  Eigen::Vector3d n[4];  // unit outward normal of the face opposite corner k
  for (int k = 0; k < 4; ++k) {
    const auto& f = kTetFaces[k];
    n[k] = (c.x[f[1]] - c.x[f[0]]).cross(c.x[f[2]] - c.x[f[0]]).normalized();
  }
  // The dihedral angle along the edge shared by faces k and l is π minus the angle between normals.
  double lo = 180, hi = 0;
  for (int k = 0; k < 4; ++k)
    for (int l = k + 1; l < 4; ++l) {
      const double angle = (kPi - std::acos(std::clamp(n[k].dot(n[l]), -1.0, 1.0))) * 180.0 / kPi;
      lo = std::min(lo, angle);
      hi = std::max(hi, angle);
    }
  return {lo, hi};
}

QualityReport quality(const TetMesh& mesh) {
  QualityReport q;
  q.num_nodes = mesh.num_nodes();
  q.num_tets = mesh.num_tets();
  if (mesh.num_nodes() > 0) {
    q.bbox_min_m = mesh.positions_m.rowwise().minCoeff();
    q.bbox_max_m = mesh.positions_m.rowwise().maxCoeff();
  }
  Accumulator volume, edge, aspect, min_dihedral, max_dihedral;
  for (int e = 0; e < mesh.num_tets(); ++e) {
    const double v = signed_volume_m3(mesh, e);
    volume.add(v);
    q.total_volume_m3 += v;
    const Corners c = corners(mesh, e);
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) edge.add((c.x[a] - c.x[b]).norm());
    aspect.add(aspect_ratio(mesh, e));
    const Eigen::Vector2d d = dihedral_range_deg(mesh, e);
    min_dihedral.add(d[0]);
    max_dihedral.add(d[1]);
  }
  q.volume_m3 = volume.stats();
  q.edge_length_m = edge.stats();
  q.aspect_ratio = aspect.stats();
  q.min_dihedral_deg = min_dihedral.stats();
  q.max_dihedral_deg = max_dihedral.stats();
  return q;
}

void validate(const TetMesh& mesh, const std::string& source_name) {
  auto fail = [&](const std::string& field, long element, const std::string& message) {
    throw Error(message, {source_name, 0, field, element});
  };
  if (mesh.num_tets() == 0) fail("tets", -1, "mesh has no tetrahedra");
  for (int j = 0; j < mesh.num_nodes(); ++j)
    if (!mesh.positions_m.col(j).allFinite()) fail("node", j, "node coordinates are not finite");
  for (int e = 0; e < mesh.num_tets(); ++e) {
    for (int a = 0; a < 4; ++a) {
      const int n = mesh.tets(a, e);
      if (n < 0 || n >= mesh.num_nodes())
        fail("tet", e, "node index " + std::to_string(n) + " is outside [0, " +
                           std::to_string(mesh.num_nodes()) + ")");
      for (int b = 0; b < a; ++b)
        if (mesh.tets(b, e) == n) fail("tet", e, "node " + std::to_string(n) + " appears twice");
    }
  }
  if (mesh.region.size() != 0 && mesh.region.size() != mesh.num_tets())
    fail("region", -1, "region has " + std::to_string(mesh.region.size()) + " entries for " +
                           std::to_string(mesh.num_tets()) + " tetrahedra");
  const double edge = mean_edge_length(mesh);
  const double min_volume = kDegenerateVolumeFraction * edge * edge * edge;
  for (int e = 0; e < mesh.num_tets(); ++e) {
    const double v = signed_volume_m3(mesh, e);
    if (std::abs(v) < min_volume) {
      char ratio[32];
      std::snprintf(ratio, sizeof ratio, "%.3g", std::abs(v) / (edge * edge * edge));
      fail("tet", e, std::string("degenerate tetrahedron: |volume| = ") + ratio +
                         " x (mean edge length)^3, below the 1e-9 threshold");
    }
    if (v < 0) fail("tet", e, "inverted tetrahedron (negative signed volume)");
  }
  const std::vector<OrientedFace> faces = sorted_faces(mesh);
  for (std::size_t i = 0; i < faces.size();) {
    std::size_t j = i + 1;
    while (j < faces.size() && faces[j].key == faces[i].key) ++j;
    if (j - i > 2) fail("tet", faces[i + 2].tet, "face shared by more than two tetrahedra (non-manifold)");
    if (j - i == 2 && faces[i].even == faces[i + 1].even)
      fail("tet", faces[i + 1].tet,
           "overlaps tetrahedron " + std::to_string(faces[i].tet) + ": both lie on the same side of their shared face");
    i = j;
  }
}

int orient_positive(TetMesh& mesh) {
  int flipped = 0;
  for (int e = 0; e < mesh.num_tets(); ++e)
    if (signed_volume_m3(mesh, e) < 0) {
      std::swap(mesh.tets(2, e), mesh.tets(3, e));
      ++flipped;
    }
  return flipped;
}

}  // namespace tessera::mesh
