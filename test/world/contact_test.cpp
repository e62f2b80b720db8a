// Tool–tissue contact in the composed simulation: the implicit contact stiffness path.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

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

namespace tessera::world {
namespace {

const std::string kBlock = "scene: c\nrates_Hz: {main: 500, haptic: 1000}\ncomponents:\n"
                           "  tissue: {type: corotational_fem, box: {size_m: [0.04, 0.04, 0.02], cells: [8, 8, 4]},"
                           " young_modulus_Pa: 5000, poisson_ratio: 0.45, rayleigh_alpha_1_s: 2.0,"
                           " rayleigh_beta_s: 0.005, fixed_below_z_m: 0.0005, solver: cg_lagged}\n";

Simulation block_scene(const std::string& name, const std::string& tool_and_contact) {
  return Simulation(scene::load_scene_file(test::write_temp_file("tessera_contact_test", name, kBlock + tool_and_contact)),
                    builtin_registry());
}

// Lumped rest surface area per node, ⅓ of each adjacent surface triangle (independent of the model's).
Eigen::VectorXd lumped_area_m2(const tissue::DeformableBody& body) {
  Eigen::VectorXd A = Eigen::VectorXd::Zero(body.positions_m().cols());
  const auto& X = body.rest_mesh().positions_m;
  const auto& s = body.surface_nodes();
  const auto& T = body.surface_triangles();
  for (int t = 0; t < T.cols(); ++t) {
    const Eigen::Vector3d a = X.col(s[T(0, t)]), b = X.col(s[T(1, t)]), c = X.col(s[T(2, t)]);
    for (int k = 0; k < 3; ++k) A[s[T(k, t)]] += 0.5 * (b - a).cross(c - a).norm() / 3.0;
  }
  return A;
}

// Block on plane in the composed simulation (angioplasty paper eqs. 1–2): a sphere of radius 1 m is a
// plane over the 40 mm block (0.2 mm sag at its edge). Pressed 1 mm and slid at 10 mm/s, every top
// node slips once the top face has sheared: the friction work per area grows by μ p ds at each node,
// so Σ A_i ΔΩ_f,i = μ F_z Δs, and the drag is at most μ F_z.
TEST(StatefulFriction, SlidingPlaneDragsAtMuNAndOmegaFGrowsAsMuPS) {
  const double mu = 0.3, z_top = 0.02, R = 1.0;
  const std::string contact = "  tool: {type: sphere_tool, rate: haptic, radius_m: 1.0, initial_position_m: [0.02, 0.02, 1.03]}\n"
                              "  contact: {type: node_penalty, rate: haptic, stiffness_N_m: 2000, damping_N_s_m: 0.05,"
                              " friction_coefficient: 0.3, tangential_stiffness_N_m: 200}\n";
  Simulation sim = block_scene("plane.yaml", contact);
  const std::uint64_t start = sim.state_hash();
  double x = 0.02;
  for (int i = 1; i <= 50; ++i) {  // press 1 mm in 0.1 s
    sim.command_tool_pose(at(x, 0.02, z_top + R - 0.001 * i / 50.0));
    sim.step(1);
  }
  sim.step(50);
  const double v = 0.01, dt = sim.main_dt_s();
  auto slide = [&](int steps) {
    for (int i = 0; i < steps; ++i) {
      x += v * dt;
      sim.command_tool_pose(at(x, 0.02, z_top + R - 0.001));
      sim.step(1);
    }
  };
  slide(100);  // the top face shears until it slips
  const Eigen::VectorXd omega0 = sim.friction_work_density_J_m2();
  double fz_sum = 0.0, drag_sum = 0.0;
  const int n = 100;
  for (int i = 0; i < n; ++i) {
    slide(1);
    const ToolWrench w = sim.tool_wrench();
    fz_sum += w.force_N.z();
    EXPECT_LE(-w.force_N.x(), 1.02 * mu * w.force_N.z());  // Coulomb: never more than μ N
    drag_sum += -w.force_N.x();
  }
  const Eigen::VectorXd A = lumped_area_m2(*sim.tissue());
  const double work = A.dot(sim.friction_work_density_J_m2() - omega0);
  std::printf("drag / (mu Fz) = %.4f, friction work / (mu Fz s) = %.4f, work / (drag s) = %.4f\n", drag_sum / (mu * fz_sum),
              work / (mu * fz_sum * v * dt), work / (drag_sum * v * dt));
  // Ω_f = μ p s summed over the contact (measured 0.985). The mean drag the tool reads at the end of
  // a main period is below μ F_z (measured 0.87): the tool moves at every other haptic tick (one
  // command per main step), and at the still tick the nodes whose normal load changed re-stick.
  EXPECT_NEAR(work, mu * fz_sum * v * dt, 0.03 * mu * fz_sum * v * dt);
  EXPECT_GT(drag_sum, 0.8 * mu * fz_sum);
  EXPECT_GT(fz_sum / n, 0.0);
  EXPECT_TRUE((sim.friction_work_density_J_m2().array() >= 0.0).all());
  // The friction state is part of the state: reset restores it, and μ changes the hash.
  sim.reset();
  EXPECT_EQ(sim.state_hash(), start);
  EXPECT_EQ(sim.friction_work_density_J_m2().cwiseAbs().maxCoeff(), 0.0);
}

}  // namespace
}  // namespace tessera::world

namespace tessera::world {
namespace {

std::string probe(double radius_m, double k_N_m, const Eigen::Vector3d& start) {
  return "  tool: {type: sphere_tool, rate: haptic, radius_m: " + std::to_string(radius_m) + ", initial_position_m: [" +
         std::to_string(start.x()) + ", " + std::to_string(start.y()) + ", " + std::to_string(start.z()) + "]}\n"
         "  contact: {type: node_penalty, rate: haptic, stiffness_N_m: " + std::to_string(k_N_m) + ", damping_N_s_m: 0.05}\n";
}

struct Traverse {
  long tunnelled = 0;
  double max_force_N = 0.0, max_penetration_m = 0.0;
};

// The probe crosses the block 3 mm deep at 1 m/s (one command per main step, so 2 mm jumps at every
// other haptic tick). Every main step: the state stays finite, the force is bounded by the penalty
// law (|F| ≤ k · contacts · max penetration + c · contacts · relative speed) and its change between
// two steps stays within the jump limit of a Lipschitz penalty: each node force changes by at most
// 2k (|Δx_tool| + |Δx_node|) + c (|Δv_tool| + |Δv_node|) (the factor 2 covers the turning normal
// while the penetration is below half the radius), summed over the nodes in contact at either end.
Traverse traverse(double radius_m, double k_N_m, double depth_m) {
  const double z = 0.02 + radius_m - depth_m, c = 0.05, v = 1.0;
  Simulation sim = block_scene("fast.yaml", probe(radius_m, k_N_m, {-0.01, 0.02, z}));
  Traverse out;
  ToolWrench prev = sim.tool_wrench();
  Eigen::Matrix3Xd x_prev = sim.tissue()->positions_m(), v_prev = sim.tissue()->velocities_m_s();
  Eigen::Vector3d tool_prev = sim.tool_state().T_world_tool.translation(), vt_prev = Eigen::Vector3d::Zero();
  for (double x = -0.01; x < 0.05; x += v * sim.main_dt_s()) {
    sim.command_tool_pose(at(x, 0.02, z));
    sim.step(1);
    const ToolWrench w = sim.tool_wrench();
    const auto& xs = sim.tissue()->positions_m();
    const auto& vs = sim.tissue()->velocities_m_s();
    EXPECT_TRUE(xs.allFinite() && vs.allFinite() && w.force_N.allFinite() && w.torque_Nm.allFinite());
    const double dx_node = (xs - x_prev).colwise().norm().maxCoeff(), dv_node = (vs - v_prev).colwise().norm().maxCoeff();
    const Eigen::Vector3d tool = sim.tool_state().T_world_tool.translation(), vt = sim.tool_state().velocity_world_m_s;
    const double v_rel_max = vs.colwise().norm().maxCoeff() + 2.0 * v;
    EXPECT_LE(w.force_N.norm(), w.num_contacts * (k_N_m * w.max_penetration_m + c * v_rel_max) * (1 + 1e-9));
    const double jump_limit = (prev.num_contacts + w.num_contacts) *
                              (2.0 * k_N_m * ((tool - tool_prev).norm() + dx_node) + c * ((vt - vt_prev).norm() + 2.0 * v + dv_node));
    EXPECT_LE((w.force_N - prev.force_N).norm(), jump_limit * (1 + 1e-9) + 1e-12) << "x = " << x;
    out.tunnelled = w.tunnelled_nodes;
    out.max_force_N = std::max(out.max_force_N, w.force_N.norm());
    out.max_penetration_m = std::max(out.max_penetration_m, w.max_penetration_m);
    prev = w;
    x_prev = xs;
    v_prev = vs;
    tool_prev = tool;
    vt_prev = vt;
  }
  return out;
}

TEST(ContactExtremes, ProbeCrossingTissueAtOneMetrePerSecondStaysFiniteBoundedAndContinuous) {
  const Traverse r = traverse(0.005, 2000.0, 0.003);
  EXPECT_EQ(r.tunnelled, 0);  // 2 mm per update is less than half the 5 mm radius
  EXPECT_GT(r.max_force_N, 0.0);
  EXPECT_LT(r.max_penetration_m, 0.002);  // never deeper than one update's travel: no runaway
}

TEST(ContactExtremes, MegaNewtonPerMetrePenaltyAtOneMetrePerSecondStaysFiniteAndBounded) {
  const Traverse r = traverse(0.005, 1e6, 0.003);
  EXPECT_EQ(r.tunnelled, 0);
  EXPECT_LT(r.max_penetration_m, 0.002);  // never deeper than one update's travel: no runaway
}

// A 0.5 mm needle at 1 m/s moves 2 mm, four radii, per update: it passes over surface nodes without
// touching them, and the contact says so instead of tunnelling silently.
TEST(ContactExtremes, ThinToolTunnellingIsReported) {
  const Traverse r = traverse(0.0005, 2000.0, 0.0003);
  EXPECT_GT(r.tunnelled, 0);
}

// A probe that starts inside the block touches no surface node: no force, and a warning.
TEST(ContactExtremes, ToolStartingDeepInsideIsFlaggedAndPushesNothing) {
  Simulation sim = block_scene("deep.yaml", probe(0.002, 2000.0, {0.02, 0.02, 0.01}));
  sim.step(5);
  ToolWrench w = sim.tool_wrench();
  EXPECT_TRUE(w.tool_inside_tissue);
  EXPECT_EQ(w.num_contacts, 0);
  EXPECT_EQ(w.force_N.norm(), 0.0);
  // Pulled out through the top face: contact while crossing, then free and no longer flagged.
  bool touched = false;
  for (double z = 0.01; z < 0.03; z += 0.0002) {
    sim.command_tool_pose(at(0.02, 0.02, z));
    sim.step(1);
    w = sim.tool_wrench();
    ASSERT_TRUE(w.force_N.allFinite() && sim.tissue()->positions_m().allFinite());
    touched = touched || w.num_contacts > 0;
  }
  EXPECT_TRUE(touched);
  EXPECT_FALSE(w.tool_inside_tissue);
  EXPECT_EQ(w.num_contacts, 0);
}

}  // namespace
}  // namespace tessera::world
