#include "tessera/collide/surface_bvh.hpp"

#include <gtest/gtest.h>

#include <random>

#include "tessera/collide/closest_point.hpp"
#include "tessera/common/error.hpp"
#include "tessera/mesh/generate.hpp"
#include "tessera/mesh/surface.hpp"

namespace tessera::collide {
namespace {

// The closed surface of the box [0, 0.1] × [0, 0.1] × [0, 0.02] m, 10 × 10 × 2 cells.
mesh::TriMesh slab() {
  return mesh::extract_surface(mesh::make_box({0, 0, 0}, {0.1, 0.1, 0.02}, 10, 10, 2)).mesh;
}

Eigen::Isometry3d at(const Eigen::Vector3d& t, const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity()) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

TEST(SurfaceBvh, SphereAndCapsuleDistanceToTheTopFaceAreAnalyticAndFollowTheRefit) {
  mesh::TriMesh s = slab();
  SurfaceBvh bvh(s.positions_m, s.triangles);
  const ToolModel sphere{"sphere", 0.005, 0.0};
  SurfaceDistance d = bvh.distance(sphere, at({0.043, 0.051, 0.028}));
  EXPECT_NEAR(d.distance_m, 0.003, 1e-9);
  EXPECT_NEAR((d.point_on_surface_world - Eigen::Vector3d(0.043, 0.051, 0.02)).norm(), 0.0, 1e-6);
  EXPECT_NEAR((d.point_on_tool_world - Eigen::Vector3d(0.043, 0.051, 0.023)).norm(), 0.0, 1e-6);
  // A 40 mm capsule lying along world +x (tool −z axis turned onto +x), 2 mm above the top.
  const ToolModel capsule{"probe", 0.002, 0.04};
  const Eigen::Matrix3d R = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  ASSERT_NEAR((R * Eigen::Vector3d(0, 0, -1) - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-12);
  d = bvh.distance(capsule, at({0.03, 0.05, 0.024}, R));
  EXPECT_NEAR(d.distance_m, 0.002, 1e-9);
  // The tissue sinks by 1.5 mm: the refitted hierarchy sees it.
  s.positions_m.row(2).array() -= 0.0015;
  bvh.refit(s.positions_m);
  EXPECT_NEAR(bvh.distance(capsule, at({0.03, 0.05, 0.024}, R)).distance_m, 0.0035, 1e-9);
  EXPECT_NEAR(bvh.distance(sphere, at({0.043, 0.051, 0.028})).distance_m, 0.0045, 1e-9);
}

// On a randomly jittered (deformed) surface, 200 random sphere poses: FCL's distance equals the
// brute-force minimum over all triangles of |p − closest point| − r, to 1e-9 m.
TEST(SurfaceBvh, DistanceEqualsBruteForceOnADeformedSurface) {
  mesh::TriMesh s = slab();
  SurfaceBvh bvh(s.positions_m, s.triangles);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> jitter(-0.002, 0.002), u(-0.02, 0.12);
  for (int i = 0; i < s.num_vertices(); ++i) s.positions_m.col(i) += Eigen::Vector3d(jitter(rng), jitter(rng), jitter(rng));
  bvh.refit(s.positions_m);
  SurfaceBvh fresh(s.positions_m, s.triangles);
  const ToolModel sphere{"sphere", 0.003, 0.0};
  int checked = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d c(u(rng), u(rng), 0.3 * u(rng) + 0.02);
    double brute = std::numeric_limits<double>::infinity();
    for (int t = 0; t < s.num_triangles(); ++t)
      brute = std::min(brute, (closest_point_on_triangle(c, s.positions_m.col(s.triangles(0, t)),
                                                         s.positions_m.col(s.triangles(1, t)),
                                                         s.positions_m.col(s.triangles(2, t))) - c).norm());
    brute -= sphere.radius_m;
    if (brute <= 1e-6) continue;   // overlapping: distance is 0 by definition
    EXPECT_NEAR(bvh.distance(sphere, at(c)).distance_m, brute, 1e-9) << "pose " << k;
    EXPECT_NEAR(fresh.distance(sphere, at(c)).distance_m, brute, 1e-9) << "fresh pose " << k;
    ++checked;
  }
  EXPECT_GT(checked, 150);
}

TEST(SurfaceBvh, ContactsOfAPressedSphereReportItsPenetration) {
  const mesh::TriMesh s = slab();
  SurfaceBvh bvh(s.positions_m, s.triangles);
  std::vector<SurfaceContact> c;
  bvh.contacts({"sphere", 0.005, 0.0}, at({0.043, 0.051, 0.023}), 100, &c);   // 2 mm into the top face
  ASSERT_FALSE(c.empty());
  SurfaceContact deepest;
  for (const SurfaceContact& k : c) {
    EXPECT_LE(k.penetration_depth_m, 0.002 + 1e-9);
    if (k.penetration_depth_m > deepest.penetration_depth_m) deepest = k;
  }
  EXPECT_NEAR(deepest.normal_world.z(), 1.0, 1e-9);   // out of the top face, towards the tool
  EXPECT_NEAR(deepest.penetration_depth_m, 0.002, 1e-9);
  bvh.contacts({"sphere", 0.005, 0.0}, at({0.043, 0.051, 0.0251}), 100, &c);   // 0.1 mm above
  EXPECT_TRUE(c.empty());
  // The surface sinks by 1 mm: after the refit the same pose is 1 mm into it.
  mesh::TriMesh moved = s;
  moved.positions_m.row(2).array() -= 0.001;
  bvh.refit(moved.positions_m);
  bvh.contacts({"sphere", 0.005, 0.0}, at({0.043, 0.051, 0.023}), 100, &c);
  double deepest_after = 0.0;
  for (const SurfaceContact& k : c) deepest_after = std::max(deepest_after, k.penetration_depth_m);
  EXPECT_NEAR(deepest_after, 0.001, 1e-9);
}

TEST(SurfaceBvh, BadInputIsAnError) {
  mesh::TriMesh s = slab();
  Eigen::Matrix3Xi bad = s.triangles;
  bad(1, 7) = s.num_vertices();
  try {
    SurfaceBvh b(s.positions_m, bad);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().element, 7);
  }
  SurfaceBvh bvh(s.positions_m, s.triangles);
  s.positions_m(0, 3) = std::nan("");
  EXPECT_THROW(bvh.refit(s.positions_m), Error);
  EXPECT_THROW(bvh.refit(s.positions_m.leftCols(4)), Error);
  EXPECT_THROW(bvh.distance({"bad", 0.0, 0.0}, at({0, 0, 0})), Error);
}

}  // namespace
}  // namespace tessera::collide
