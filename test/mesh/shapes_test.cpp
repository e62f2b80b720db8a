// Ellipsoid shell, uterus and polyp generators against their analytic shapes.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "tessera/common/error.hpp"
#include "tessera/mesh/generate.hpp"
#include "tessera/mesh/quality.hpp"
#include "tessera/mesh/surface.hpp"

namespace tessera::mesh {
namespace {

const double kPi = std::acos(-1.0);

EllipsoidShellSpec shell(int cells) {
  EllipsoidShellSpec s;
  s.inner_radii_m = {0.02, 0.025, 0.03};
  s.outer_radii_m = {0.03, 0.035, 0.04};
  s.cells = cells;
  return s;
}

// Piecewise-linear surfaces inscribed in both ellipsoids: the volume error falls as h², i.e. ×1/4 per
// doubling of the cells, towards V = 4π/3 (ABC − abc).
TEST(EllipsoidShell, VolumeConvergesQuadraticallyToAnalytic) {
  const double exact = 4 * kPi / 3 * (0.03 * 0.035 * 0.04 - 0.02 * 0.025 * 0.03);
  double previous = 0;
  for (int cells : {4, 8, 16}) {
    const TetMesh m = make_ellipsoid_shell(shell(cells));
    EXPECT_NO_THROW(validate(m, "shell"));
    EXPECT_EQ(m.num_tets(), 6 * 2 * 2 * 3 * cells * cells);
    const double error = std::abs(quality(m).total_volume_m3 - exact) / exact;
    if (cells == 16) {
      EXPECT_LT(error, 0.005);
    }
    if (previous > 0) {
      EXPECT_NEAR(previous / error, 4.0, 0.3) << cells;
    }
    previous = error;
  }
}

TEST(EllipsoidShell, BoundaryNodesLieOnTheEllipsoids) {
  const EllipsoidShellSpec spec = shell(6);
  const Surface s = extract_surface(make_ellipsoid_shell(spec));
  for (int v = 0; v < s.mesh.num_vertices(); ++v) {
    const Eigen::Vector3d x = s.mesh.positions_m.col(v);
    const double fi = x.cwiseQuotient(spec.inner_radii_m).squaredNorm(), fo = x.cwiseQuotient(spec.outer_radii_m).squaredNorm();
    EXPECT_LT(std::min(std::abs(fi - 1), std::abs(fo - 1)), 1e-12) << v;
  }
}

TEST(EllipsoidShell, BadSpecsAreErrors) {
  EllipsoidShellSpec s = shell(4);
  s.outer_radii_m.y() = 0.02;
  EXPECT_THROW(make_ellipsoid_shell(s), Error);
  s = shell(0);
  EXPECT_THROW(make_ellipsoid_shell(s), Error);
  s = shell(4);
  s.layers = 0;
  EXPECT_THROW(make_ellipsoid_shell(s), Error);
}

// Analytic cavity volume ∫ π r(z)² dz over the profile, Simpson's rule on 2000 intervals.
double cavity_volume(const UterusSpec& spec) {
  const UterusProfile profile(spec);
  const int n = 2000;
  double v = 0;
  for (int i = 0; i <= n; ++i) {
    const double u = static_cast<double>(i) / n, r = profile.inner_wall(u, 0).position_m.x();
    v += (i == 0 || i == n ? 1 : (i % 2 ? 4 : 2)) * kPi * r * r;
  }
  return v * spec.cavity_length_m / (3 * n);
}

TEST(Uterus, DefaultMeshMatchesTheScene) {
  const UterusSpec spec;
  const TetMesh m = make_uterus(spec);
  EXPECT_EQ(m.num_tets(), 3312);  // the paper's organ: 3,198
  EXPECT_NO_THROW(validate(m, "uterus"));
  const QualityReport q = quality(m);
  EXPECT_GT(q.min_dihedral_deg.min, 10.0);  // 10.6°
  EXPECT_NEAR(q.bbox_min_m.z(), 0.0, 1e-15);  // the external os
  EXPECT_NEAR(q.bbox_max_m.z(), spec.cavity_length_m + spec.wall_thickness_m, 1e-12);
  // The widest outer ring: fundus radius + wall, to within the polygon's chord sag.
  EXPECT_NEAR(q.bbox_max_m.x(), spec.fundus_radius_m + spec.wall_thickness_m, 0.02 * q.bbox_max_m.x());
}

// The cervical canal is an open lumen: the wall's boundary is one closed surface (inner surface, the
// flat annulus of the external os at z = 0 between r = canal_radius_m and canal_radius_m + wall, outer
// surface), every node up to the internal os lies at r >= canal_radius_m, and the canal's inner nodes
// at exactly canal_radius_m.
TEST(Uterus, CervicalCanalIsAnOpenTube) {
  const UterusSpec spec;
  const Surface s = extract_surface(make_uterus(spec));
  // One component: union–find over the triangles' vertices.
  std::vector<int> parent(s.mesh.num_vertices());
  for (std::size_t v = 0; v < parent.size(); ++v) parent[v] = static_cast<int>(v);
  auto find = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (int t = 0; t < s.mesh.num_triangles(); ++t)
    for (int c = 1; c < 3; ++c) parent[find(s.mesh.triangles(c, t))] = find(s.mesh.triangles(0, t));
  for (int v = 0; v < s.mesh.num_vertices(); ++v) EXPECT_EQ(find(v), find(0));
  // Closed (every edge shared by two triangles) and enclosing the wall's volume, not a hole.
  EXPECT_NEAR(enclosed_volume_m3(s.mesh), quality(make_uterus(spec)).total_volume_m3, 1e-12);
  int rim_triangles = 0, canal_nodes = 0;
  for (int t = 0; t < s.mesh.num_triangles(); ++t) {
    bool at_os = true;
    for (int a = 0; a < 3; ++a) at_os = at_os && s.mesh.positions_m(2, s.mesh.triangles(a, t)) == 0.0;
    rim_triangles += at_os;
  }
  EXPECT_EQ(rim_triangles, 2 * spec.layers * 4 * spec.cells_across);
  for (int v = 0; v < s.mesh.num_vertices(); ++v) {
    const Eigen::Vector3d x = s.mesh.positions_m.col(v);
    const double r = std::hypot(x.x(), x.y());
    if (x.z() > spec.canal_length_m) continue;
    EXPECT_GE(r, spec.canal_radius_m - 1e-12) << "vertex " << v;
    if (x.z() == 0.0) EXPECT_LE(r, spec.canal_radius_m + spec.wall_thickness_m + 1e-12);
    canal_nodes += std::abs(r - spec.canal_radius_m) < 1e-12;
  }
  EXPECT_EQ(canal_nodes, 3 * 4 * spec.cells_across);  // rings at z = 0, 4.4 and 8.8 mm
}

// Inner-surface nodes lie on the analytic profile; outer-surface nodes are one wall thickness from it.
TEST(Uterus, WallIsExactlyOneThicknessFromTheInnerProfile) {
  const UterusSpec spec;
  const Surface s = extract_surface(make_uterus(spec));
  const UterusProfile shape(spec);
  std::vector<Eigen::Vector2d> profile;
  for (int i = 0; i <= 40000; ++i) {
    const Eigen::Vector3d p = shape.inner_wall(i / 40000.0, 0).position_m;
    profile.emplace_back(p.x(), p.z());
  }
  int inner = 0, outer = 0, rim = 0;
  for (int v = 0; v < s.mesh.num_vertices(); ++v) {
    const Eigen::Vector3d x = s.mesh.positions_m.col(v);
    const Eigen::Vector2d rz(std::hypot(x.x(), x.y()), x.z());
    double d = 1e9;
    for (const auto& p : profile) d = std::min(d, (p - rz).norm());
    if (d < 1e-5) {
      ++inner;
    } else if (x.z() == 0.0 && std::abs(d - spec.wall_thickness_m) > 1e-6) {
      ++rim;  // a layer node on the external os' annulus
      EXPECT_NEAR(d, spec.wall_thickness_m / spec.layers, 1e-12) << "vertex " << v;
    } else {
      ++outer;
      EXPECT_NEAR(d, spec.wall_thickness_m, 2e-6) << "vertex " << v;
    }
  }
  EXPECT_EQ(rim, (spec.layers - 1) * 4 * spec.cells_across);
  EXPECT_EQ(inner, (s.mesh.num_vertices() - rim) / 2);
  EXPECT_EQ(outer, (s.mesh.num_vertices() - rim) / 2);
}

// The cavity (inner surface, wound into the cavity, closed by a flat cap over the external os)
// converges as h² to the volume of revolution.
TEST(Uterus, CavityVolumeConvergesToVolumeOfRevolution) {
  UterusSpec spec;
  const UterusProfile profile(spec);
  const double exact = cavity_volume(spec);
  EXPECT_NEAR(exact, 31.2e-6, 0.1e-6);  // 31.2 mL, 0.6 mL of it the canal
  std::vector<double> error;
  for (int scale : {1, 2}) {
    spec.cells_across = 6 * scale;
    spec.cells_along = 10 * scale;
    const Surface s = extract_surface(make_uterus(spec));
    // The inner component: triangles whose three vertices lie on the analytic inner profile.
    TriMesh inner = s.mesh;
    int kept = 0;
    for (int f = 0; f < s.mesh.num_triangles(); ++f) {
      bool on_inner = true;
      for (int a = 0; a < 3; ++a) {
        const Eigen::Vector3d x = s.mesh.positions_m.col(s.mesh.triangles(a, f));
        const double u = x.z() / spec.cavity_length_m;
        on_inner = on_inner && u >= 0 && u <= 1 &&
                   std::abs(std::hypot(x.x(), x.y()) - profile.inner_wall(u, 0).position_m.x()) < 1e-9;
      }
      if (on_inner) inner.triangles.col(kept++) = s.mesh.triangles.col(f);
    }
    inner.triangles.conservativeResize(3, kept);
    EXPECT_EQ(kept, 2 * (spec.cells_across * spec.cells_across + 4 * spec.cells_across * spec.cells_along));
    // Divergence theorem about the origin, which lies in the plane of the cap (z = 0): the cap's
    // triangles add x0 · (x1 × x2) = 0, so the open inner surface's sum is the capped volume.
    double v = 0;
    for (int f = 0; f < kept; ++f)
      v += inner.positions_m.col(inner.triangles(0, f))
               .dot(inner.positions_m.col(inner.triangles(1, f)).cross(inner.positions_m.col(inner.triangles(2, f)))) / 6;
    error.push_back(std::abs(-v - exact) / exact);
  }
  EXPECT_LT(error[0], 0.045);  // 4.4 % at the default 3,312 tets (1.1 % and 0.28 % at 2× and 4× the cells)
  EXPECT_NEAR(error[0] / error[1], 4.0, 0.3);
}

TEST(Uterus, InnerWallPointAndNormal) {
  const UterusSpec spec;
  const UterusProfile profile(spec);
  const WallPoint bottom = profile.inner_wall(0, 0), top = profile.inner_wall(1, 0);
  EXPECT_TRUE(bottom.position_m.isApprox(Eigen::Vector3d(spec.canal_radius_m, 0, 0), 1e-15));  // external os
  EXPECT_TRUE(bottom.normal.isApprox(-Eigen::Vector3d::UnitX(), 1e-15));                       // towards the axis
  EXPECT_TRUE(top.position_m.isApprox(Eigen::Vector3d(0, 0, spec.cavity_length_m), 1e-12));
  EXPECT_TRUE(top.normal.isApprox(-Eigen::Vector3d::UnitZ(), 1e-9));
  // The canal: radius canal_radius_m; at the internal os the fillet's middle, r_c + s a / 4 with the
  // body's slope s = w_c cot α_c there and a = wall s; widest ring: fundus_radius_m, normal pointing at
  // the axis.
  const double u_c = spec.canal_length_m / spec.cavity_length_m, alpha_c = std::acos(1 - 2 * u_c);
  const double slope = spec.canal_radius_m / (spec.cavity_length_m * std::sqrt(u_c * (1 - u_c))) / std::tan(alpha_c);
  EXPECT_EQ(profile.inner_wall(0.5 * u_c, 0).position_m.x(), spec.canal_radius_m);
  EXPECT_NEAR(profile.inner_wall(u_c, 0).position_m.x(), spec.canal_radius_m + slope * slope * spec.wall_thickness_m / 4, 1e-12);
  double widest = 0, u_widest = 0;
  for (int i = 0; i <= 1000; ++i) {
    const double r = profile.inner_wall(i / 1000.0, 0).position_m.x();
    if (r > widest) widest = r, u_widest = i / 1000.0;
  }
  EXPECT_NEAR(widest, spec.fundus_radius_m, 1e-5);
  const WallPoint side = profile.inner_wall(u_widest, 0.5 * kPi);
  EXPECT_NEAR(side.normal.y(), -1, 1e-4);
}

TEST(Uterus, BadSpecsAreErrors) {
  UterusSpec s;
  s.wall_thickness_m = 0.03;  // thicker than the isthmus' radius of curvature: the offset folds over
  try {
    make_uterus(s);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.context().file, "make_uterus");
    EXPECT_NE(std::string(e.what()).find("inverted"), std::string::npos) << e.what();
  }
  s = UterusSpec{};
  s.canal_radius_m = 0.03;
  EXPECT_THROW(make_uterus(s), Error);
  s = UterusSpec{};
  s.canal_length_m = 0.06;
  EXPECT_THROW(make_uterus(s), Error);
  EXPECT_THROW(UterusProfile(UterusSpec{}).inner_wall(1.5, 0), Error);
}

TEST(Polyp, VolumeConvergesToHalfEllipsoid) {
  PolypSpec spec;
  const double exact = 2 * kPi / 3 * spec.base_radius_m * spec.base_radius_m * spec.height_m;
  double previous = 0;
  for (int cells : {4, 8, 16}) {
    spec.cells = cells;
    const TetMesh m = make_polyp(spec);
    const double error = std::abs(quality(m).total_volume_m3 - exact) / exact;
    if (cells == 4) {
      EXPECT_EQ(m.num_tets(), 192);  // the paper's pathology: 206
      EXPECT_LT(error, 0.07);        // 6.1 %
    }
    if (previous > 0) {
      EXPECT_NEAR(previous / error, 4.0, 0.5) << cells;
    }
    previous = error;
  }
}

TEST(Polyp, SitsOnItsBaseAlongTheAxis) {
  PolypSpec spec;
  spec.axis = Eigen::Vector3d(1, -2, 0.5).normalized();
  spec.base_center_m = Eigen::Vector3d(0.01, 0.02, 0.03);
  const TetMesh m = make_polyp(spec);
  EXPECT_NO_THROW(validate(m, "polyp"));
  double top = -1, base_radius = 0;
  for (int j = 0; j < m.num_nodes(); ++j) {
    const Eigen::Vector3d d = m.positions_m.col(j) - spec.base_center_m;
    const double along = d.dot(spec.axis);
    EXPECT_GT(along, -1e-15);
    top = std::max(top, along);
    if (std::abs(along) < 1e-15) base_radius = std::max(base_radius, d.norm());
  }
  EXPECT_NEAR(top, spec.height_m, 1e-15);
  EXPECT_NEAR(base_radius, spec.base_radius_m, 1e-15);
  const QualityReport q = quality(m);
  EXPECT_GT(q.min_dihedral_deg.min, 20.0);
}

TEST(Polyp, BadSpecsAreErrors) {
  PolypSpec s;
  s.cells = 3;
  EXPECT_THROW(make_polyp(s), Error);
  s = PolypSpec{};
  s.axis.setZero();
  EXPECT_THROW(make_polyp(s), Error);
  s = PolypSpec{};
  s.height_m = -1;
  EXPECT_THROW(make_polyp(s), Error);
}

}  // namespace
}  // namespace tessera::mesh
