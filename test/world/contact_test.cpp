// Tool–tissue contact in the composed simulation: the implicit contact stiffness path.
#include <gtest/gtest.h>

#include <cmath>

#include "../support/temp_file.hpp"
#include "tessera/common/error.hpp"
#include "tessera/tissue/fem_body.hpp"
#include "tessera/world/simulation.hpp"

namespace tessera::world {
namespace {

// One tet with three nodes fixed; the free node carries a linearised spring-damper (K = kI, D = cI)
// towards an anchor. With the tet 1e6 times softer than the spring, one implicit step must be the
// backward Euler step of m ẍ = −k(x − a) − c ẋ: (m + hc + h²k) ẋ⁺ = m ẋ − hk(x − a).
tissue::FemBody spring_tet(tissue::Integrator integrator) {
  mesh::TetMesh mesh;
  const double L = 0.01;
  mesh.positions_m.resize(3, 4);
  mesh.positions_m << 0, L, 0, 0, 0, 0, L, 0, 0, 0, 0, L;
  mesh.tets.resize(4, 1);
  mesh.tets << 0, 1, 2, 3;
  tissue::FemSpec spec;
  spec.material.law = tissue::MaterialLaw::kLinear;
  spec.material.young_modulus_Pa = 1.0;  // k_el ~ E L = 0.01 N/m
  spec.material.poisson_ratio = 0.3;
  spec.fixed_nodes = {0, 1, 2};
  tissue::FemOptions options;
  options.integrator = integrator;
  return tissue::FemBody(tissue::FemModel::build(mesh, spec), options);
}

TEST(ImplicitContactStiffness, LinearisedSpringStepIsBackwardEulerOfTheSpring) {
  tissue::FemBody body = spring_tet(tissue::Integrator::kImplicitEuler);
  const double k = 1e4, c = 0.5, h = 2e-3, m = body.model().mass_kg(3);
  Eigen::Matrix3Xd x = body.positions_m(), v = Eigen::Matrix3Xd::Zero(3, 4);
  v(2, 3) = 0.1;
  body.set_state(x, v);
  const Eigen::Vector3d anchor = x.col(3) - Eigen::Vector3d(0.0, 0.0, 0.001);
  Eigen::Matrix3Xd f = Eigen::Matrix3Xd::Zero(3, 4);
  f.col(3) = -k * (x.col(3) - anchor) - c * v.col(3);
  body.set_external_forces(f);
  body.set_external_stiffness({3}, {k * Eigen::Matrix3d::Identity()}, {c * Eigen::Matrix3d::Identity()});
  body.step(h);
  const double expected = (m * 0.1 - h * k * 0.001) / (m + h * c + h * h * k);
  EXPECT_NEAR(body.velocities_m_s()(2, 3), expected, 1e-5 * std::abs(expected));
  EXPECT_NEAR(body.positions_m()(2, 3), x(2, 3) + h * expected, 1e-5 * h * std::abs(expected));
  // Without the linearisation the same force is explicit: the step is m ẋ⁺ = m ẋ + h f.
  tissue::FemBody explicit_body = spring_tet(tissue::Integrator::kImplicitEuler);
  explicit_body.set_state(x, v);
  explicit_body.set_external_forces(f);
  explicit_body.step(h);
  // (1e-3: the node moves 1 m in that step, so the soft tet's implicit elastic term shows.)
  EXPECT_NEAR(explicit_body.velocities_m_s()(2, 3), 0.1 + h / m * f(2, 3), 1e-3 * std::abs(h / m * f(2, 3)));
  // reset() clears it.
  body.reset();
  body.set_state(x, v);
  body.set_external_forces(f);
  body.step(h);
  EXPECT_NEAR(body.velocities_m_s()(2, 3), explicit_body.velocities_m_s()(2, 3), 1e-12);
}

TEST(ImplicitContactStiffness, SymplecticEulerRefusesStiffnessBeyondItsBound) {
  tissue::FemBody body = spring_tet(tissue::Integrator::kSymplecticEuler);
  const double m = body.model().mass_kg(3), h = 1e-3;
  const double k_bound = 4.0 * m / (h * h);
  body.set_external_stiffness({3}, {0.9 * k_bound * Eigen::Matrix3d::Identity()}, {Eigen::Matrix3d::Zero()});
  EXPECT_NO_THROW(body.step(h));
  body.set_external_stiffness({3}, {1.1 * k_bound * Eigen::Matrix3d::Identity()}, {Eigen::Matrix3d::Zero()});
  try {
    body.step(h);
    FAIL() << "expected the symplectic step to refuse";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().field, "external_stiffness_N_m");
    EXPECT_EQ(e.context().element, 3);
  }
  EXPECT_THROW(body.set_external_stiffness({4}, {Eigen::Matrix3d::Zero()}, {Eigen::Matrix3d::Zero()}), Error);
  EXPECT_THROW(body.set_external_stiffness({3}, {Eigen::Matrix3d::Constant(std::nan(""))}, {Eigen::Matrix3d::Zero()}), Error);
  EXPECT_THROW(body.set_external_stiffness({3}, {}, {}), Error);
}

Eigen::Isometry3d at(double x, double y, double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

// The block of the default scene (5 mm nodes of ~6e-5 kg at 2 ms: explicit coupling is unstable
// above ~60 N/m per node) probed 2 mm deep with a penalty 1e3 to 1e6 times that: the implicit
// contact stiffness keeps it finite and steady, and the penalty converges to the non-penetration
// constraint (force within 2 % between 1e4 and 1e5 N/m, penetration ∝ 1/k).
TEST(ImplicitContactStiffness, StiffPenaltyOnTheDefaultBlockSettlesAndConverges) {
  auto held_force = [](double k, double* penetration) {
    const std::string text = "scene: stiff\nrates_Hz: {main: 500, haptic: 1000}\ncomponents:\n"
                             "  tissue: {type: corotational_fem, mesh: " TESSERA_DATA_DIR "/meshes/soft_block.msh,"
                             " young_modulus_Pa: 5000, poisson_ratio: 0.45, rayleigh_alpha_1_s: 2.0,"
                             " rayleigh_beta_s: 0.005, fixed_below_z_m: 0.0005, solver: ldlt}\n"
                             "  tool: {type: sphere_tool, rate: haptic, frame_id: probe, radius_m: 0.005,"
                             " initial_position_m: [0.02, 0.02, 0.03]}\n"
                             "  contact: {type: node_penalty, rate: haptic, stiffness_N_m: " + std::to_string(k) +
                             ", damping_N_s_m: 0.05}\n";
    Simulation sim(scene::load_scene_file(test::write_temp_file("tessera_contact_test", "stiff.yaml", text)),
                   builtin_registry());
    sim.command_tool_pose(at(0.02, 0.02, 0.023));
    sim.step(150);
    const ToolWrench a = sim.tool_wrench();
    sim.step(25);
    const ToolWrench b = sim.tool_wrench();
    EXPECT_TRUE(b.force_N.allFinite());
    EXPECT_NEAR(b.force_N.z(), a.force_N.z(), 0.01 * a.force_N.z()) << "k = " << k;
    *penetration = b.max_penetration_m;
    return b.force_N.z();
  };
  double p3, p4, p5;
  const double f3 = held_force(1e3, &p3), f4 = held_force(1e4, &p4), f5 = held_force(1e5, &p5);
  EXPECT_GT(f3, 0.0);
  EXPECT_NEAR(f5, f4, 0.02 * f5);
  EXPECT_LT(f3, f4);                // a softer penalty lets the probe sink in and unloads the block
  EXPECT_LT(p5, 0.2 * p4);          // penetration falls with k
  EXPECT_LT(p4, 0.2 * p3);
  EXPECT_LT(p4, 0.05e-3);
}

}  // namespace
}  // namespace tessera::world
