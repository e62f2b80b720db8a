#include "tessera/rigid/mass_properties.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <fstream>
#include <sstream>

#include "tessera/common/error.hpp"

namespace tessera::rigid {
namespace {

// Eberly's subexpressions of the integrals of w, w², w³ over a triangle (per coordinate).
struct Sub {
  double f1, f2, f3, g0, g1, g2;
};
Sub subexpressions(double w0, double w1, double w2) {
  const double t0 = w0 + w1, t1 = w0 * w0, t2 = t1 + w1 * t0;
  Sub s;
  s.f1 = t0 + w2;
  s.f2 = t2 + w2 * s.f1;
  s.f3 = w0 * t1 + w1 * t2 + w2 * s.f2;
  s.g0 = s.f2 + w0 * (s.f1 + w0);
  s.g1 = s.f2 + w1 * (s.f1 + w1);
  s.g2 = s.f2 + w2 * (s.f1 + w2);
  return s;
}

}  // namespace

MassProperties mass_properties(const mesh::TriMesh& surface, double mass_kg, const std::string& source) {
  ErrorContext where;
  where.file = source;
  if (!(mass_kg > 0.0 && std::isfinite(mass_kg))) throw Error("mass must be positive", where);
  // Integrals of 1, x, y, z, x², y², z², xy, yz, zx over the enclosed solid.
  double in[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  const Eigen::Matrix3Xd& P = surface.positions_m;
  for (int t = 0; t < surface.num_triangles(); ++t) {
    for (int k = 0; k < 3; ++k)
      if (surface.triangles(k, t) < 0 || surface.triangles(k, t) >= surface.num_vertices()) {
        where.element = t;
        throw Error("triangle references a missing vertex", where);
      }
    const Eigen::Vector3d p0 = P.col(surface.triangles(0, t)), p1 = P.col(surface.triangles(1, t)),
                          p2 = P.col(surface.triangles(2, t));
    const Eigen::Vector3d d = (p1 - p0).cross(p2 - p0);
    const Sub x = subexpressions(p0.x(), p1.x(), p2.x());
    const Sub y = subexpressions(p0.y(), p1.y(), p2.y());
    const Sub z = subexpressions(p0.z(), p1.z(), p2.z());
    in[0] += d.x() * x.f1;
    in[1] += d.x() * x.f2;
    in[2] += d.y() * y.f2;
    in[3] += d.z() * z.f2;
    in[4] += d.x() * x.f3;
    in[5] += d.y() * y.f3;
    in[6] += d.z() * z.f3;
    in[7] += d.x() * (p0.y() * x.g0 + p1.y() * x.g1 + p2.y() * x.g2);
    in[8] += d.y() * (p0.z() * y.g0 + p1.z() * y.g1 + p2.z() * y.g2);
    in[9] += d.z() * (p0.x() * z.g0 + p1.x() * z.g1 + p2.x() * z.g2);
  }
  const double mult[10] = {1.0 / 6, 1.0 / 24, 1.0 / 24, 1.0 / 24, 1.0 / 60, 1.0 / 60, 1.0 / 60, 1.0 / 120, 1.0 / 120, 1.0 / 120};
  for (int i = 0; i < 10; ++i) in[i] *= mult[i];

  MassProperties m;
  m.volume_m3 = in[0];
  if (!(m.volume_m3 > 0.0) || !std::isfinite(m.volume_m3))
    throw Error("surface encloses no positive volume (open or inward-oriented mesh?)", where);
  const double rho = mass_kg / m.volume_m3;
  m.mass_kg = mass_kg;
  m.centroid_m = Eigen::Vector3d(in[1], in[2], in[3]) / in[0];
  const Eigen::Vector3d c = m.centroid_m;
  const double V = in[0];
  Eigen::Matrix3d I;
  I(0, 0) = in[5] + in[6] - V * (c.y() * c.y() + c.z() * c.z());
  I(1, 1) = in[4] + in[6] - V * (c.z() * c.z() + c.x() * c.x());
  I(2, 2) = in[4] + in[5] - V * (c.x() * c.x() + c.y() * c.y());
  I(0, 1) = I(1, 0) = -(in[7] - V * c.x() * c.y());
  I(1, 2) = I(2, 1) = -(in[8] - V * c.y() * c.z());
  I(0, 2) = I(2, 0) = -(in[9] - V * c.z() * c.x());
  m.inertia_kg_m2 = rho * I;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m.inertia_kg_m2);
  m.principal_kg_m2 = eig.eigenvalues();
  m.R_mesh_principal = eig.eigenvectors();
  if (m.R_mesh_principal.determinant() < 0) m.R_mesh_principal.col(2) *= -1.0;
  return m;
}

mesh::TriMesh read_obj(const std::string& path, double scale_to_m) {
  std::ifstream in(path);
  ErrorContext where;
  where.file = path;
  if (!in) throw Error("cannot open mesh file", where);
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> f;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    where.line = line_no;
    std::istringstream s(line);
    std::string tag;
    if (!(s >> tag) || tag[0] == '#') continue;
    if (tag == "v") {
      Eigen::Vector3d p;
      if (!(s >> p.x() >> p.y() >> p.z()) || !p.allFinite()) throw Error("expected 'v x y z'", where);
      v.push_back(p * scale_to_m);
    } else if (tag == "f") {
      std::vector<int> idx;
      std::string tok;
      while (s >> tok) {
        int i = 0;
        try {
          i = std::stoi(tok.substr(0, tok.find('/')));
        } catch (const std::exception&) {
          throw Error("bad face index '" + tok + "'", where);
        }
        i = i < 0 ? static_cast<int>(v.size()) + i : i - 1;
        if (i < 0 || i >= static_cast<int>(v.size())) throw Error("face index '" + tok + "' out of range", where);
        idx.push_back(i);
      }
      if (idx.size() < 3) throw Error("face with fewer than 3 vertices", where);
      for (std::size_t k = 1; k + 1 < idx.size(); ++k) f.emplace_back(idx[0], idx[k], idx[k + 1]);
    }
  }
  mesh::TriMesh m;
  m.positions_m.resize(3, static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) m.positions_m.col(static_cast<Eigen::Index>(i)) = v[i];
  m.triangles.resize(3, static_cast<Eigen::Index>(f.size()));
  for (std::size_t i = 0; i < f.size(); ++i) m.triangles.col(static_cast<Eigen::Index>(i)) = f[i];
  if (f.empty()) {
    where.line = 0;
    throw Error("mesh has no faces", where);
  }
  return m;
}

}  // namespace tessera::rigid
