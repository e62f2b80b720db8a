// The contact's local model between tissue updates (penalty_contact.hpp (L1)–(L3), simulation.hpp):
// the tissue's static compliance it is built from, checked against static equilibria, and the force a
// press feels with the tissue updated ten times slower than the haptic loop, against the tissue at the
// haptic rate.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "../support/probe_scene.hpp"
#include "tessera/common/error.hpp"
#include "tessera/tissue/fem_body.hpp"
#include "tessera/world/simulation.hpp"

namespace tessera::world {
namespace {

const std::filesystem::path kProbeScene = std::filesystem::path(TESSERA_DATA_DIR) / "scenes/tissue_probe.yaml";

// DeformableBody::static_compliance_m_N against finite differences of static equilibria: the probe
// scene's block (corotational, bottom glued) with gravity cancelled, solved once unloaded and once
// with 10 µN on one DOF of a listed node; at 10 µN the displacement is ~0.5 µm, where the warped law is
// linear to ~1e-4, so (x' − x) / δ must equal C's column.
TEST(TissueStaticCompliance, EqualsTheStaticResponseToASmallForce) {
  Simulation sim(scene::load_scene_file(kProbeScene), builtin_registry());
  auto& body = dynamic_cast<tissue::FemBody&>(*sim.tissue());
  const Eigen::Matrix3Xd& X = body.rest_mesh().positions_m;
  auto nearest = [&](const Eigen::Vector3d& p) {
    Eigen::Index best;
    (X.colwise() - p).colwise().squaredNorm().minCoeff(&best);
    return static_cast<int>(best);
  };
  const int top = nearest({0.02, 0.02, 0.02}), side = nearest({0.025, 0.02, 0.02}), base = nearest({0.02, 0.02, 0.0});
  const std::vector<int> nodes = {top, side, base};
  const double delta = 1e-5;
  auto equilibrium_with = [&](int node, int axis) {
    body.reset();
    Eigen::Matrix3Xd f = -body.model().gravity_force_N;
    if (node >= 0) f(axis, node) += delta;
    body.set_external_forces(f);
    body.solve_static(3, 1e-9);
    return Eigen::Matrix3Xd(body.positions_m());
  };
  const Eigen::Matrix3Xd x = equilibrium_with(-1, 0);
  const Eigen::MatrixXd C = body.static_compliance_m_N(nodes);
  ASSERT_EQ(C.rows(), 9);
  ASSERT_EQ(C.cols(), 9);
  EXPECT_LT((C - C.transpose()).norm(), 1e-9 * C.norm());  // K⁻¹ is symmetric
  EXPECT_EQ((C.block<3, 9>(6, 0).norm()), 0.0);            // the glued base node does not move
  for (const int col : {0, 2, 4, 5}) {  // top x and z, side y and z
    const Eigen::Matrix3Xd du = (equilibrium_with(nodes[col / 3], col % 3) - x) / delta;
    Eigen::VectorXd fd(9);
    for (int a = 0; a < 3; ++a) fd.segment<3>(3 * a) = du.col(nodes[a]);
    EXPECT_LT((fd - C.col(col)).norm(), 1e-3 * C.col(col).norm()) << "column " << col;
  }
  // A top node under a vertical force yields tens of N/m: 1/C_zz within the block's 10–100 N/m.
  EXPECT_GT(1.0 / C(2, 2), 10.0);
  EXPECT_LT(1.0 / C(2, 2), 100.0);
  EXPECT_TRUE((body.static_compliance_m_N({side, top}).block<3, 3>(3, 0) == C.block<3, 3>(0, 3)));  // any node order
  EXPECT_THROW(body.static_compliance_m_N({-1}), Error);
}

// The probe scene with the tissue stepped at tissue_Hz (the haptic group first at shared ticks, so
// each step takes the contact of its own tick) and the contact's local model on or off.
scene::SceneFile probe_scene(double tissue_Hz, bool local_model) {
  scene::SceneFile f = scene::load_scene_file(test::probe_scene_with(
      "tessera_haptic_local_model_test", local_model ? "with.yaml" : "without.yaml", "type: node_penalty",
      std::string("type: node_penalty\n    local_model: ") + (local_model ? "true" : "false")));
  for (auto& g : f.rates)
    if (g.name == "main") g.rate_Hz = tissue_Hz;
  std::stable_partition(f.rates.begin(), f.rates.end(), [](const scene::RateGroupSpec& g) { return g.name == "haptic"; });
  return f;
}

double ramp(double t, double t0, double t1) { return t <= t0 ? 0.0 : t >= t1 ? 1.0 : 0.5 - 0.5 * std::cos(M_PI * (t - t0) / (t1 - t0)); }

// The probe 1 mm above the block, pressed 3 mm in over 0.3 s (2 mm into the surface, up to 16 mm/s),
// then slid 3 mm sideways over 0.3 s (over one node spacing, up to 16 mm/s); |F| at each of 800
// haptic ticks.
std::vector<double> press(Simulation& sim) {
  std::vector<double> force_N;
  const sim::Rate haptic = sim.wrench_rate();
  for (int i = 0; i < 800; ++i) {
    const double t = 1e-3 * i;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0.02 + 0.003 * ramp(t, 0.45, 0.75), 0.02, 0.026 - 0.003 * ramp(t, 0.05, 0.35));
    sim.command_tool_pose(T);
    sim.advance_to_ns(haptic.next_tick_after(sim.now_ns()));
    force_N.push_back(sim.tool_wrench().force_N.norm());
  }
  return force_N;
}

struct Error_N {
  double peak_force, max_error, rms_error;  // peak |F|; max and RMS of | |F| − |F_ref| | over the ticks either touches
};
Error_N compare(const std::vector<double>& f, const std::vector<double>& ref) {
  Error_N e{0.0, 0.0, 0.0};
  int n = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    e.peak_force = std::max(e.peak_force, f[i]);
    if (f[i] == 0.0 && ref[i] == 0.0) continue;
    const double d = std::abs(f[i] - ref[i]);
    e.max_error = std::max(e.max_error, d);
    e.rms_error += d * d;
    ++n;
  }
  e.rms_error = std::sqrt(e.rms_error / std::max(n, 1));
  return e;
}

// Reference: the tissue at the haptic rate (1 kHz, every tick), no local model. The tissue at 100 Hz
// (a new surface every 10 haptic ticks, as the real-time loop gets on this machine) without the
// local model lets the probe sink into the stale surface by up to 10 ticks of its travel against the
// 500 N/m penalty; with it the surface yields with the block's compliance between updates.
TEST(HapticLocalModel, TenTimesSlowerTissueFeelsTheFullRateForce) {
  Simulation reference_sim(probe_scene(1000.0, false), builtin_registry());
  Simulation with_sim(probe_scene(100.0, true), builtin_registry());
  Simulation without_sim(probe_scene(100.0, false), builtin_registry());
  const std::vector<double> reference = press(reference_sim);
  const Error_N with = compare(press(with_sim), reference), without = compare(press(without_sim), reference);
  const double peak = compare(reference, reference).peak_force;
  std::printf("reference peak |F| %.4f N; 100 Hz tissue with local model: peak %.4f, max error %.4f, RMS error %.4f N; "
              "without: peak %.4f, max error %.4f, RMS error %.4f N\n",
              peak, with.peak_force, with.max_error, with.rms_error, without.peak_force, without.max_error, without.rms_error);
  EXPECT_GT(peak, 0.04);  // a real press
  EXPECT_NEAR(with.peak_force, peak, 0.15 * peak);
  EXPECT_LT(with.rms_error, 0.1 * peak);
  EXPECT_LT(with.max_error, 0.3 * peak);
  EXPECT_GT(without.peak_force, 3.0 * peak);
  EXPECT_GT(without.rms_error, 0.5 * peak);
}

// The friction's stick-slip state follows the normal loads of the penalty against the state, so a
// local model (another normal force at the tool) is refused with friction, naming the key.
TEST(HapticLocalModel, IsRefusedWithFriction) {
  const auto file = test::probe_scene_with("tessera_haptic_local_model_test", "friction.yaml", "type: node_penalty",
                                           "type: node_penalty\n    friction_coefficient: 0.3\n    local_model: true");
  try {
    Simulation sim(scene::load_scene_file(file), builtin_registry());
    FAIL() << "a local model with friction was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("components.contact.local_model"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tessera::world
