#include "tessera/collide/friction.hpp"

#include <gtest/gtest.h>

#include "tessera/common/error.hpp"

namespace tessera::collide {
namespace {

// A block pressed on a plane with pressure p (N = p A on each of 25 bottom nodes, normal +z) slides
// along x at v for duration T, then optionally back: the Angioplasty-friction work density Ω_f = μ p s
// (eqs. 1–2) minus the elastic stick displacement μ N / k_T at the start and 2 μ N / k_T at a reversal.
struct Block {
  static constexpr int kNodes = 25;
  static constexpr double kArea_m2 = 1e-4, kPressure_Pa = 2e4, kDt_s = 1e-3, kSpeed_m_s = 0.01;
  Eigen::Matrix3Xd normal = Eigen::Matrix3Xd::Zero(3, kNodes);
  Eigen::VectorXd N = Eigen::VectorXd::Constant(kNodes, kPressure_Pa * kArea_m2);
  Eigen::VectorXd area = Eigen::VectorXd::Constant(kNodes, kArea_m2);
  FrictionState state = make_friction_state(kNodes);
  Block() { normal.row(2).setOnes(); }
  void slide(const CoulombFrictionModel& m, double direction, int steps) {
    Eigen::Matrix3Xd dg = Eigen::Matrix3Xd::Zero(3, kNodes);
    dg.row(0).setConstant(direction * kSpeed_m_s * kDt_s);
    dg.row(2).setConstant(-3e-7);   // a normal component, which friction ignores
    for (int k = 0; k < steps; ++k) step_coulomb_friction(m, normal, N, dg, area, &state);
  }
};

TEST(CoulombFriction, BlockOnPlaneWorkDensityIsMuPS) {
  const double mu = 0.3, s = 0.02;
  for (const double kT : {1e4, 1e9}) {
    Block b;
    const CoulombFrictionModel m{mu, kT};
    b.slide(m, 1.0, 2000);   // s = v T = 0.02 m
    const double stick_m = mu * Block::kPressure_Pa * Block::kArea_m2 / kT;
    for (int i = 0; i < Block::kNodes; ++i) {
      EXPECT_NEAR(b.state.work_density_J_m2[i], mu * Block::kPressure_Pa * (s - stick_m), 1e-9 * mu * Block::kPressure_Pa * s);
      EXPECT_TRUE(b.state.slipping[i]);
      // Kinetic friction opposes the slip of the tissue node (+x): −μ N x̂.
      EXPECT_NEAR(b.state.tangential_force_N(0, i), -mu * b.N[i], 1e-12);
      EXPECT_EQ(b.state.tangential_force_N(2, i), 0.0);
    }
    if (kT == 1e9) {
      EXPECT_NEAR(b.state.work_density_J_m2[0], mu * Block::kPressure_Pa * s, 1e-6 * 120.0);   // 120 J/m²
    }
  }
}

TEST(CoulombFriction, ReversalPassesThroughStick) {
  const double mu = 0.3, kT = 1e4;
  Block b;
  const CoulombFrictionModel m{mu, kT};
  b.slide(m, 1.0, 1000);    // 10 mm forward
  b.slide(m, -1.0, 500);    // 5 mm back
  const double muN = mu * b.N[0];
  EXPECT_NEAR(b.state.work_density_J_m2[0], mu * Block::kPressure_Pa * (0.015 - 3 * muN / kT), 1e-9 * 100);
  EXPECT_NEAR(b.state.tangential_force_N(0, 0), +muN, 1e-12);
}

TEST(CoulombFriction, StickBelowTheConeDissipatesNothingAndIsElastic) {
  const double mu = 0.3, kT = 1e4;
  Block b;
  const CoulombFrictionModel m{mu, kT};
  // Back and forth by 40 µm: k_T g = 0.4 N < μ N = 0.6 N.
  for (int cycle = 0; cycle < 10; ++cycle) {
    b.slide(m, 1.0, 4);
    EXPECT_NEAR(b.state.tangential_force_N(0, 3), -kT * 4e-5, 1e-12);
    b.slide(m, -1.0, 4);
  }
  EXPECT_EQ(b.state.work_density_J_m2.maxCoeff(), 0.0);
  EXPECT_NEAR(b.state.tangential_force_N.norm(), 0.0, 1e-12);
  // Lifting off releases the stored force.
  b.slide(m, 1.0, 3);
  b.N[7] = 0.0;
  b.slide(m, 1.0, 1);
  EXPECT_EQ(b.state.tangential_force_N.col(7).norm(), 0.0);
  EXPECT_NEAR(b.state.tangential_force_N(0, 6), -kT * 4e-5, 1e-12);
}

TEST(CoulombFriction, BadInputIsAnErrorNamingTheNode) {
  Block b;
  const CoulombFrictionModel m{0.3, 1e4};
  Eigen::Matrix3Xd dg = Eigen::Matrix3Xd::Zero(3, Block::kNodes);
  dg(1, 11) = std::nan("");
  try {
    step_coulomb_friction(m, b.normal, b.N, dg, b.area, &b.state);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().element, 11);
  }
  dg.setZero();
  b.N[4] = -1.0;
  EXPECT_THROW(step_coulomb_friction(m, b.normal, b.N, dg, b.area, &b.state), Error);
  b.N[4] = 1.0;
  b.area[2] = 0.0;
  EXPECT_THROW(step_coulomb_friction(m, b.normal, b.N, dg, b.area, &b.state), Error);
  EXPECT_THROW(step_coulomb_friction({-0.1, 1e4}, b.normal, b.N, dg, Eigen::VectorXd::Ones(Block::kNodes), &b.state),
               Error);
  EXPECT_THROW(step_coulomb_friction(m, b.normal.leftCols(3), b.N, dg, b.area, &b.state), Error);
}

}  // namespace
}  // namespace tessera::collide
