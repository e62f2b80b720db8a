// Tip estimators on analytic features of a cylinder (spec 10.1-10.4, 10.9).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "cylinder_features.hpp"
#include "tessera/vision/tool_geometry.hpp"

using namespace tessera::vision;

namespace {

Eigen::Matrix3d K_640() {
  Eigen::Matrix3d K;
  K << 457.0, 0, 319.5, 0, 457.0, 239.5, 0, 0, 1;
  return K;
}

}  // namespace

TEST(ToolGeometry, SyntheticExactness) {
  const Eigen::Matrix3d K = K_640();
  ToolGeometry g{K, Eigen::Vector3d(0.08, -0.06, 0.02), 0.005};
  for (const Eigen::Vector3d& P : {Eigen::Vector3d(0.0, 0.01, 0.12), Eigen::Vector3d(-0.03, 0.02, 0.09),
                                   Eigen::Vector3d(0.02, -0.01, 0.16)}) {
    const Eigen::Vector3d d = (P - g.trocar_camera_m).normalized();
    const ShaftFeatures f = cylinder_features(K, P, d, 0.0025);
    const VanishingPointEstimate a = tip_by_vanishing_point(f, g);
    const WidthEstimate b = tip_by_apparent_width(f, g);
    ASSERT_TRUE(a.valid && b.valid);
    EXPECT_LT((a.tip_m - P).norm() / P.norm(), 1e-6);         // A3
    EXPECT_LT((a.tip_on_ray_m - P).norm() / P.norm(), 1e-6);  // A1, the paper's Eq. (1)
    EXPECT_LT((b.tip_m - P).norm() / P.norm(), 1e-6);         // B3
    EXPECT_LT((a.axis - d).norm(), 1e-9);
    // Angle identity: α + β + γ = π with α measured directly at T.
    const double alpha = std::acos((-g.trocar_camera_m).dot(a.axis) / g.trocar_camera_m.norm());
    EXPECT_NEAR(alpha + a.beta_rad + a.gamma_rad, M_PI, 1e-9);
    // B1, B2: approximations; on these shafts (35–45° off the viewing ray) within 0.2 % and 0.5 %.
    const double sin_psi = P.normalized().cross(d).norm();
    EXPECT_LT(std::abs(b.tip_angle_m.norm() / P.norm() - 1), 2e-3);
    EXPECT_LT(std::abs(b.tip_similar_m.norm() / P.norm() - 1), 5e-3);
    const FusedEstimate fz = tip_fused(f, g, FeatureNoise{});
    // E′ = P′ here (no cap in the analytic features): tangency puts the centre r behind E′'s ray.
    EXPECT_TRUE(fz.valid);
    EXPECT_LT((fz.tip_m - P).norm(), 0.0025 / std::max(1e-3, sin_psi) + 1e-6);
  }
}

TEST(ToolGeometry, ApparentWidthBiasSmallWhenPerpendicular) {
  // Shaft perpendicular to the viewing ray, α_w < 5°: B1 and B2 within 0.5 % (spec 10.1).
  const Eigen::Matrix3d K = K_640();
  const Eigen::Vector3d P(0, 0, 0.15), d(1, 0, 0);
  ToolGeometry g{K, Eigen::Vector3d(-0.1, 0, 0.15), 0.005};
  const WidthEstimate b = tip_by_apparent_width(cylinder_features(K, P, d, 0.0025), g);
  ASSERT_TRUE(b.valid);
  EXPECT_LT(std::abs(b.tip_angle_m.norm() / 0.15 - 1), 5e-3);
  EXPECT_LT(std::abs(b.tip_similar_m.norm() / 0.15 - 1), 5e-3);
}

TEST(ToolGeometry, VanishingPointAtInfinity) {
  // Shaft parallel to the image plane: parallel edge lines, Ṽ₃ = 0; A still exact.
  const Eigen::Matrix3d K = K_640();
  const Eigen::Vector3d P(0.01, 0.0, 0.12), T(-0.09, 0.0, 0.12);
  ToolGeometry g{K, T, 0.005};
  const ShaftFeatures f = cylinder_features(K, P, (P - T).normalized(), 0.0025);
  const Eigen::Vector3d V = f.line1.cross(f.line2);
  EXPECT_LT(std::abs(V.z()) / V.head<2>().norm(), 1e-12);
  const VanishingPointEstimate a = tip_by_vanishing_point(f, g);
  ASSERT_TRUE(a.valid);
  EXPECT_LT((a.tip_m - P).norm(), 1e-9);
}

TEST(ToolGeometry, LookingAlongTheShaftIsFlagged) {
  // C, T, P collinear: sin²γ = 0, A refuses.
  const Eigen::Matrix3d K = K_640();
  const Eigen::Vector3d P(0.0, 0.0, 0.12), d(0.01, 0, 1);
  ToolGeometry g{K, P - 0.1 * d.normalized(), 0.005};
  ShaftFeatures f = cylinder_features(K, P, d.normalized(), 0.0025);
  // Make the tip ray parallel to the axis.
  f.tip_px = project(K, d);
  const VanishingPointEstimate a = tip_by_vanishing_point(f, g);
  EXPECT_FALSE(a.valid);
  EXPECT_LT(a.sin2_gamma, 1e-6);
  // Coincident edges: no direction.
  f.line2 = f.line1;
  EXPECT_FALSE(tip_by_vanishing_point(f, g).valid);
  // Zero width: B refuses.
  f.width_e2_px = f.width_e1_px;
  EXPECT_FALSE(tip_by_apparent_width(f, g).valid);
}

TEST(ToolGeometry, TrocarErrorMovesOnlyTheVanishingPointMethod) {
  // Spec 10.9: a 5 mm trocar error changes A, leaves B untouched.
  const Eigen::Matrix3d K = K_640();
  const Eigen::Vector3d P(0.0, 0.01, 0.12), T(0.08, -0.06, 0.02);
  const ShaftFeatures f = cylinder_features(K, P, (P - T).normalized(), 0.0025);
  ToolGeometry g{K, T + Eigen::Vector3d(0.005, 0, 0), 0.005};
  EXPECT_GT((tip_by_vanishing_point(f, g).tip_m - P).norm(), 1e-3);
  EXPECT_LT((tip_by_apparent_width(f, g).tip_m - P).norm(), 1e-9);
}
