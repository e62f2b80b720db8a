#include <gtest/gtest.h>

#include <cmath>

#include "tessera/collide/penalty_contact.hpp"
#include "tessera/collide/tool.hpp"

namespace tessera::collide {
namespace {

Eigen::Isometry3d pose(const Eigen::Vector3d& t, const Eigen::AngleAxisd& r) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = r.toRotationMatrix();
  T.translation() = t;
  return T;
}

TEST(SignedDistance, SphereMatchesAnalytic) {
  const ToolModel sphere{"s", 0.01, 0.0};
  const Eigen::Isometry3d T = pose({1, 2, 3}, Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  Eigen::Vector3d n;
  const Eigen::Vector3d p(1.003, 2.004, 3.0);  // 5 mm from the centre
  EXPECT_NEAR(signed_distance(sphere, T, p, &n), 0.005 - 0.01, 1e-15);
  EXPECT_NEAR((n - Eigen::Vector3d(0.6, 0.8, 0.0)).norm(), 0.0, 1e-12);
}

TEST(SignedDistance, CapsuleSideAndCapAreAnalytic) {
  const ToolModel capsule{"c", 0.002, 0.1};
  // Tool axis along world −y: rotate tool +z onto world +y.
  const Eigen::Isometry3d T = pose({0, 0, 0}, Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()));
  Eigen::Vector3d n;
  // Beside the shaft, 5 cm back from the tip (shaft goes towards world −y).
  EXPECT_NEAR(signed_distance(capsule, T, {0.003, -0.05, 0}, &n), 0.001, 1e-15);
  EXPECT_NEAR((n - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-12);
  // Past the tip (world +y): distance to the tip's hemisphere.
  EXPECT_NEAR(signed_distance(capsule, T, {0, 0.01, 0}, &n), 0.008, 1e-15);
  EXPECT_NEAR((n - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  // Beyond the back end.
  EXPECT_NEAR(signed_distance(capsule, T, {0, -0.11, 0}, &n), 0.008, 1e-15);
}

TEST(PenaltyContact, ForcesBalanceAndFollowSpringLaw) {
  const ToolModel sphere{"s", 0.01, 0.0};
  ToolState s;
  s.T_world_tool.translation() = Eigen::Vector3d(0, 0, 0.009);  // 1 mm below z = 0.01 top? sphere touches z=0 plane by 1 mm
  Eigen::Matrix3Xd x(3, 4);
  x << 0.0, 0.003, 0.05, 0.0,
       0.0, 0.0,   0.0,  0.004,
       0.0, 0.0,   0.0,  0.0;
  const Eigen::Matrix3Xd v = Eigen::Matrix3Xd::Zero(3, 4);
  ContactResult r;
  compute_penalty_contact({1000.0, 0.0}, sphere, s, x, v, {0, 1, 2, 3}, &r);
  EXPECT_EQ(r.num_contacts, 3);  // node 2 is 5 cm away
  EXPECT_NEAR(r.max_penetration_m, 0.001, 1e-15);
  // Node 0: directly below the centre, pushed straight down by k·p.
  EXPECT_NEAR((r.node_force_N.col(0) - Eigen::Vector3d(0, 0, -1.0)).norm(), 0.0, 1e-12);
  // Node 1: penetration 0.01 − |(0.003, 0, −0.009)|.
  const double d1 = std::sqrt(0.003 * 0.003 + 0.009 * 0.009);
  EXPECT_NEAR(r.node_force_N.col(1).norm(), 1000.0 * (0.01 - d1), 1e-12);
  // Action = −reaction, and torque about the centre vanishes for central forces.
  EXPECT_NEAR((r.force_on_tool_world_N + r.node_force_N.rowwise().sum()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(r.torque_on_tool_world_Nm.norm(), 0.0, 1e-14);
  EXPECT_GT(r.force_on_tool_world_N.z(), 0.0);  // the tissue pushes the tool up
}

TEST(PenaltyContact, DampingNeverPulls) {
  const ToolModel sphere{"s", 0.01, 0.0};
  ToolState s;
  s.T_world_tool.translation() = Eigen::Vector3d(0, 0, 0.0095);
  s.velocity_world_m_s = Eigen::Vector3d(0, 0, 1.0);  // retracting fast: damping exceeds the spring
  Eigen::Matrix3Xd x = Eigen::Matrix3Xd::Zero(3, 1);
  ContactResult r;
  compute_penalty_contact({1000.0, 10.0}, sphere, s, x, Eigen::Matrix3Xd::Zero(3, 1), {0}, &r);
  EXPECT_EQ(r.num_contacts, 1);
  EXPECT_EQ(r.node_force_N.col(0).norm(), 0.0);
}

}  // namespace
}  // namespace tessera::collide

namespace tessera::collide {
namespace {

// Zero-thickness contacts: a node exactly on the sphere carries no force, one 1e-12 m inside carries
// k · 1e-12 (the force is continuous at first touch), and a node exactly at the centre, where the
// normal is undefined, gets the finite k R along the documented fallback (+x of the tool).
TEST(PenaltyContact, ZeroThicknessAndCentreContactsAreFiniteAndContinuous) {
  const ToolModel sphere{"s", 0.01, 0.0};
  ToolState s;
  Eigen::Matrix3Xd x(3, 3);
  x << 0.01, 0.01 - 1e-12, 0.0,
       0.0,  0.0,          0.0,
       0.0,  0.0,          0.0;
  ContactResult r;
  compute_penalty_contact({1e6, 0.0}, sphere, s, x, Eigen::Matrix3Xd::Zero(3, 3), {0, 1, 2}, &r);
  EXPECT_EQ(r.node_force_N.col(0).norm(), 0.0);
  EXPECT_NEAR(r.node_force_N.col(1).x(), 1e6 * 1e-12, 1e-9);
  EXPECT_NEAR((r.node_force_N.col(2) - Eigen::Vector3d(1e6 * 0.01, 0, 0)).norm(), 0.0, 1e-9);
  EXPECT_TRUE(r.node_force_N.allFinite());
  EXPECT_EQ(r.num_contacts, 2);
}

}  // namespace
}  // namespace tessera::collide
