// The tissue's hand-over to the haptic loop (simulation.hpp): the state of a tissue step is visible
// from the next tissue tick, the haptic ticks between see the last surface, the tissue thread in
// lock-step is bit-identical to inline stepping, and in real time a tissue step that does not finish
// never holds a haptic tick up (asserted on tick counts and simulated times, not timings).
#include <gtest/gtest.h>

#include <filesystem>

#include "../support/gate.hpp"
#include "../support/probe_scene.hpp"
#include "../support/wrapped_body.hpp"
#include "tessera/collide/penalty_contact.hpp"
#include "tessera/tissue/factory.hpp"
#include "tessera/world/simulation.hpp"

namespace tessera::world {
namespace {

const std::filesystem::path kProbeScene = std::filesystem::path(TESSERA_DATA_DIR) / "scenes/tissue_probe.yaml";

Eigen::Isometry3d at(double x, double y, double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

// The probe 1 mm above the block's top face (z = 20 mm), pressed 3 mm in over 40 ms and slid 2 mm
// over the next 40, one command per haptic tick; the wrench of every haptic tick.
std::vector<Eigen::Vector3d> press_and_slide(Simulation& sim) {
  std::vector<Eigen::Vector3d> forces;
  const sim::Rate haptic = sim.wrench_rate();
  for (int i = 1; i <= 80; ++i) {
    const double s = i / 40.0;
    sim.command_tool_pose(at(0.02 + 0.002 * std::max(0.0, s - 1.0), 0.02, 0.026 - 0.003 * std::min(1.0, s)));
    sim.advance_to_ns(haptic.next_tick_after(sim.now_ns()));
    forces.push_back(sim.tool_wrench().force_N);
  }
  return forces;
}

TEST(TissueHandOver, LockStepTissueThreadIsBitIdenticalToInline) {
  Simulation inline_sim(scene::load_scene_file(kProbeScene), builtin_registry());
  Simulation threaded(scene::load_scene_file(kProbeScene), builtin_registry());
  threaded.set_tissue_threading(Threading::kLockStep);
  const std::vector<Eigen::Vector3d> a = press_and_slide(inline_sim), b = press_and_slide(threaded);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]) << "haptic tick " << i;
  EXPECT_GT(a.back().z(), 0.01);  // a real contact: the probe is 2 mm into the block
  threaded.wait_tissue();
  EXPECT_EQ(threaded.state_hash(), inline_sim.state_hash());
  EXPECT_EQ(threaded.tissue_hand_over().steps_posted, 40);  // at 0, 2, …, 78 ms
  EXPECT_EQ(threaded.tissue_hand_over().steps_taken, 39);   // at 2, …, 78 ms
  EXPECT_EQ(threaded.tissue_hand_over().skipped_ticks, 0);
  // Back to inline mid-run: the same bits go on.
  threaded.set_tissue_threading(Threading::kInline);
  inline_sim.step(5);
  threaded.step(5);
  EXPECT_EQ(threaded.state_hash(), inline_sim.state_hash());
}

// The state of step [0, 2 ms] becomes visible at the tick at 2 ms; the haptic tick at 1 ms (and the
// one at 3 ms) re-evaluates the penalty against the last surface handed over at the tool's new pose
// (without the contact's local model; haptic_local_model_test.cpp has it).
TEST(TissueHandOver, HapticTicksBetweenTissueStepsUseTheLastSurface) {
  Simulation sim(scene::load_scene_file(test::probe_scene_with("tessera_world_tissue_test", "plain.yaml", "type: node_penalty",
                                                               "type: node_penalty\n    local_model: false")),
                 builtin_registry());
  const collide::PenaltyContactModel contact{500.0, 0.05};  // the scene's contact
  const sim::Rate haptic = sim.wrench_rate();
  double z = 0.0245;  // 0.5 mm into the block
  for (int tick = 0; tick < 4; ++tick) {
    sim.command_tool_pose(at(0.02, 0.02, z));
    sim.advance_to_ns(haptic.next_tick_after(sim.now_ns()));  // runs the haptic tick at `tick` ms
    EXPECT_DOUBLE_EQ(sim.tissue_state().time_s, 0.002 * (tick / 2)) << "tick " << tick;
    collide::ContactResult expected;
    collide::compute_penalty_contact(contact, sim.tool(), sim.tool_state(), sim.tissue_state().positions_m,
                                     sim.tissue_state().velocities_m_s, sim.tissue()->surface_nodes(), &expected);
    ASSERT_GT(expected.num_contacts, 0);
    EXPECT_EQ(sim.tool_wrench().force_N, expected.force_on_tool_world_N) << "tick " << tick;  // tool frame = world here
    z -= 0.0002;
  }
  // The body itself is one step ahead: it has run the step posted at 2 ms.
  EXPECT_NE(sim.tissue()->positions_m(), sim.tissue_state().positions_m);
}

// A tissue model whose steps wait until the test opens its gate (a deliberately slow tissue).
using test::Gate;

class GatedTissue final : public test::WrappedBody {
 public:
  GatedTissue(std::unique_ptr<tissue::DeformableBody> inner, Gate& gate) : WrappedBody(std::move(inner)), gate_(gate) {}
  std::string_view model_name() const override { return "gated"; }

  std::vector<double> steps_dt_s;  // written on the tissue thread, read after wait_tissue()

 private:
  void before_step(double dt_s) override {
    gate_.pass();
    steps_dt_s.push_back(dt_s);
  }
  Gate& gate_;
};

TEST(TissueHandOver, RealTimeHapticLoopNeverWaitsForASlowTissue) {
  Gate gate;
  GatedTissue* body = nullptr;
  Registry registry = builtin_registry();
  registry.add<tissue::DeformableBody>("tissue", "gated_fem", [&](const scene::Params& p, const BuildContext&) {
    auto t = std::make_unique<GatedTissue>(tissue::make_tissue("corotational_fem", p), gate);
    body = t.get();
    return t;
  });
  Simulation sim(scene::load_scene_file(test::probe_scene_with("tessera_world_tissue_test", "gated.yaml",
                                                               "type: corotational_fem", "type: gated_fem")),
                 registry);
  struct OpenAtExit {
    Gate& gate;
    ~OpenAtExit() { gate.set_open(); }  // the tissue thread must finish before sim is destroyed
  } open_at_exit{gate};
  sim.set_tissue_threading(Threading::kRealTime);

  // 100 ms with the first tissue step stuck: every haptic tick runs and its wrench follows the tool
  // against the rest surface; every later tissue tick finds the step in flight and skips its hand-over.
  const sim::Rate haptic = sim.wrench_rate();
  double previous_Fz = 0.0;
  for (int tick = 0; tick < 100; ++tick) {
    sim.command_tool_pose(at(0.02, 0.02, 0.025 - 0.00002 * tick));  // 0 … 2 mm into the block
    sim.advance_to_ns(haptic.next_tick_after(sim.now_ns()));
    if (tick > 5) {
      EXPECT_GT(sim.tool_wrench().force_N.z(), previous_Fz) << "tick " << tick;
    }
    previous_Fz = sim.tool_wrench().force_N.z();
  }
  const sim::Scheduler& s = sim.scheduler();
  EXPECT_EQ(s.stats(s.find_group("haptic")).steps, 100);
  EXPECT_EQ(s.stats(s.find_group("main")).steps, 50);
  EXPECT_EQ(sim.tissue_hand_over().steps_posted, 1);
  EXPECT_EQ(sim.tissue_hand_over().steps_taken, 0);
  EXPECT_EQ(sim.tissue_hand_over().skipped_ticks, 49);
  EXPECT_EQ(sim.tissue_state().time_s, 0.0);

  // Released: the tick at 100 ms takes the step [0, 2 ms] and posts one covering [2 ms, 102 ms], so
  // the tissue catches up with simulated time.
  gate.set_open();
  sim.wait_tissue();
  sim.step(1);
  EXPECT_NEAR(sim.tissue_state().time_s, 0.002, 1e-15);
  sim.wait_tissue();
  sim.step(1);
  EXPECT_NEAR(sim.tissue_state().time_s, 0.102, 1e-15);
  sim.wait_tissue();
  ASSERT_EQ(body->steps_dt_s.size(), 3u);
  EXPECT_NEAR(body->steps_dt_s[0], 0.002, 1e-15);
  EXPECT_NEAR(body->steps_dt_s[1], 0.100, 1e-15);
  EXPECT_NEAR(body->steps_dt_s[2], 0.002, 1e-15);
  EXPECT_EQ(sim.tissue_hand_over().steps_taken, 2);
  EXPECT_EQ(sim.tissue_hand_over().skipped_ticks, 49);
  // The block has yielded under the 2 mm press: the step posted at 100 ms carried the contact.
  EXPECT_GT((sim.tissue()->rest_mesh().positions_m.row(2) - sim.tissue_state().positions_m.row(2)).maxCoeff(), 1e-4);
  EXPECT_TRUE(sim.tissue_state().positions_m.allFinite());
}

}  // namespace
}  // namespace tessera::world
