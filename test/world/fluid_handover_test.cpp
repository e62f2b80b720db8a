// The fluid's hand-over to the main loop (simulation.hpp): outputs visible from the next fluid tick,
// the fluid thread in lock-step bit-identical to inline stepping, and in real time a fluid that
// does not finish never holds the main loop up (asserted on tick counts, not timings).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "../support/gate.hpp"
#include "../support/temp_file.hpp"
#include "tessera/common/error.hpp"
#include "tessera/fluid/factory.hpp"
#include "tessera/world/simulation.hpp"

namespace tessera::world {
namespace {

const std::string kScene = R"(scene: f
rates_Hz: {main: 100, fluid: 25}
components:
  fluid:
    type: TYPE
    rate: fluid
    domain_min_m: [-0.01, -0.01, -0.01]
    domain_max_m: [0.01, 0.01, 0.01]
    spacing_m: 0.002
    outflow_open: 0
    pump_pressure_Pa: 10000
    particle_count: 20
)";

scene::SceneFile fluid_scene(const std::string& type) {
  std::string text = kScene;
  text.replace(text.find("TYPE"), 4, type);
  return scene::load_scene_file(test::write_temp_file("tessera_world_fluid_test", type + ".yaml", text));
}

// Outflow shut from t = 0: P(t) = P_pump (1 − e^(−t/τ)), τ = R_in C (spec §3.5, default R_in, C),
// which the hydraulics integrate exactly for any step length.
double filling_pressure_Pa(double t_s) { return 10000.0 * (1.0 - std::exp(-t_s / (3.2e9 * 3.75e-10))); }

TEST(FluidHandOver, OutputsOfAStepAreVisibleFromTheNextFluidTick) {
  Simulation sim(fluid_scene("stable_fluids"), builtin_registry());
  sim.step(4);  // main ticks 0 … 30 ms: the fluid tick at 0 posted the step [0, 40 ms]
  EXPECT_EQ(sim.fluid_outputs().time_s, 0.0);
  EXPECT_EQ(sim.fluid_outputs().hydraulics.cavity_pressure_Pa, 0.0);
  sim.step(1);  // the tick at 40 ms hands it over
  EXPECT_NEAR(sim.fluid_outputs().time_s, 0.04, 1e-15);
  EXPECT_NEAR(sim.fluid_outputs().hydraulics.cavity_pressure_Pa, filling_pressure_Pa(0.04), 1e-9 * 10000.0);
  EXPECT_EQ(sim.fluid_outputs().particle_positions_m.cols(), 20);
  EXPECT_EQ(sim.fluid_outputs().particle_blood.size(), 20);
  const fluid::SliceImage& s = sim.fluid_outputs().slice;
  EXPECT_EQ(s.axis, 1);
  EXPECT_EQ(s.width * s.height, static_cast<int>(s.values.size()));
  EXPECT_GT(s.width, 0);

  // Bad commands change nothing; a good one reaches the step posted at the next fluid tick.
  EXPECT_THROW(sim.command_valves(std::numeric_limits<double>::quiet_NaN(), 0.0), Error);
  EXPECT_THROW(sim.command_valves(1.0, 1.5), Error);
  EXPECT_THROW(sim.command_pump_pressure(-1.0), Error);
  EXPECT_THROW(sim.command_pump_pressure(std::numeric_limits<double>::infinity()), Error);
  EXPECT_EQ(sim.fluid_commands().outflow_open, 0.0);
  EXPECT_EQ(sim.fluid_commands().pump_pressure_Pa, 10000.0);
  sim.command_valves(0.0, 0.0);  // used from the tick at 80 ms
  sim.step(8);                   // visible: the step [80, 120 ms], valves closed
  EXPECT_NEAR(sim.fluid_outputs().time_s, 0.12, 1e-15);
  EXPECT_EQ(sim.fluid_outputs().commands.inflow_open, 0.0);
  EXPECT_NEAR(sim.fluid_outputs().hydraulics.cavity_pressure_Pa, filling_pressure_Pa(0.08), 1e-9 * 10000.0);
}

// The hysteroscopy scene (tissue wall, scope, wall pressure loading the tissue): running the fluid
// on its own thread in lock-step gives the same bits as stepping it inline.
TEST(FluidHandOver, LockStepFluidThreadIsBitIdenticalToInline) {
  const auto path = std::filesystem::path(TESSERA_DATA_DIR) / "scenes/hysteroscopy.yaml";
  Simulation inline_sim(scene::load_scene_file(path), builtin_registry());
  Simulation threaded(scene::load_scene_file(path), builtin_registry());
  threaded.set_fluid_threading(Threading::kLockStep);
  for (Simulation* sim : {&inline_sim, &threaded}) {
    sim->command_valves(1.0, 0.0);
    sim->step(10);
    Eigen::Isometry3d T = sim->tool_state().T_world_tool;
    T.translation().z() += 0.004;  // scope advanced 4 mm
    sim->command_tool_pose(T);
    sim->step(15);
  }
  EXPECT_EQ(threaded.fluid_hand_over().steps_taken, 6);
  EXPECT_EQ(threaded.fluid_hand_over().skipped_ticks, 0);
  EXPECT_NEAR(threaded.fluid_outputs().time_s, 0.24, 1e-15);
  EXPECT_GT(threaded.fluid_outputs().hydraulics.cavity_pressure_Pa, 1000.0);
  EXPECT_EQ(threaded.fluid_outputs().hydraulics.cavity_pressure_Pa, inline_sim.fluid_outputs().hydraulics.cavity_pressure_Pa);
  EXPECT_EQ(threaded.state_hash(), inline_sim.state_hash());
  // The wall load reached the tissue: it has moved.
  EXPECT_GT((threaded.tissue()->positions_m() - threaded.tissue()->rest_mesh().positions_m).cwiseAbs().maxCoeff(), 1e-7);
}

// A fluid engine whose steps wait until the test opens its gate (a deliberately slow fluid).
using test::Gate;

class GatedFluid final : public fluid::DistensionFluid {
 public:
  GatedFluid(std::unique_ptr<fluid::DistensionFluid> inner, Gate& gate) : inner_(std::move(inner)), gate_(gate) {}
  std::string_view model_name() const override { return "gated"; }
  fluid::FluidStepReport step(double dt_s) override {
    gate_.pass();
    return inner_->step(dt_s);
  }
  void reset() override { inner_->reset(); }
  double time_s() const override { return inner_->time_s(); }
  const fluid::Grid& grid() const override { return inner_->grid(); }
  void set_valves(double a, double b) override { inner_->set_valves(a, b); }
  void set_pump_pressure_Pa(double p) override { inner_->set_pump_pressure_Pa(p); }
  void set_scope_tip(const Eigen::Isometry3d& T) override { inner_->set_scope_tip(T); }
  using DistensionFluid::set_wall;
  void set_wall(const Eigen::Matrix3Xd& x, const Eigen::Matrix3Xi& t, const Eigen::Matrix3Xd& v) override { inner_->set_wall(x, t, v); }
  void add_bleeding_source(const fluid::BleedingSource& s) override { inner_->add_bleeding_source(s); }
  void seed_particles(const Eigen::Matrix3Xd& x) override { inner_->seed_particles(x); }
  const fluid::HydraulicsInput& commands() const override { return inner_->commands(); }
  const fluid::HydraulicsState& hydraulics() const override { return inner_->hydraulics(); }
  double cavity_volume_m3() const override { return inner_->cavity_volume_m3(); }
  const Eigen::Matrix3Xd& particle_positions_m() const override { return inner_->particle_positions_m(); }
  Eigen::Vector3d velocity_m_s(const Eigen::Vector3d& x) const override { return inner_->velocity_m_s(x); }
  double blood_concentration(const Eigen::Vector3d& x) const override { return inner_->blood_concentration(x); }
  fluid::SliceImage slice(fluid::SliceField f, int axis, int index) const override { return inner_->slice(f, axis, index); }
  Eigen::VectorXd wall_pressures_Pa(const Eigen::Matrix3Xd& x, const Eigen::Matrix3Xi& t) const override { return inner_->wall_pressures_Pa(x, t); }

 private:
  std::unique_ptr<fluid::DistensionFluid> inner_;
  Gate& gate_;
};

TEST(FluidHandOver, RealTimeMainLoopNeverWaitsForASlowFluid) {
  Gate gate;
  Registry registry = builtin_registry();
  registry.add<fluid::DistensionFluid>("fluid", "gated_fluids", [&gate](const scene::Params& p, const BuildContext&) {
    return std::make_unique<GatedFluid>(fluid::make_fluid("stable_fluids", p), gate);
  });
  Simulation sim(fluid_scene("gated_fluids"), registry);
  struct OpenAtExit {
    Gate& gate;
    ~OpenAtExit() { gate.set_open(); }  // the fluid thread must finish before sim is destroyed
  } open_at_exit{gate};
  sim.set_fluid_threading(Threading::kRealTime);

  // One simulated second with the first fluid step stuck: every main tick runs, every later fluid
  // tick finds the step still in flight and skips its hand-over.
  sim.step(100);
  const sim::Scheduler& s = sim.scheduler();
  EXPECT_EQ(s.stats(s.find_group("main")).steps, 100);
  EXPECT_EQ(s.stats(s.find_group("fluid")).steps, 25);
  EXPECT_EQ(sim.fluid_hand_over().steps_posted, 1);
  EXPECT_EQ(sim.fluid_hand_over().steps_taken, 0);
  EXPECT_EQ(sim.fluid_hand_over().skipped_ticks, 24);
  EXPECT_EQ(sim.fluid_outputs().time_s, 0.0);

  // Released: the tick at 1.00 s takes the step [0, 40 ms] and posts one covering [40 ms, 1.04 s],
  // so the fluid catches up with simulated time, and its pressure is on the exact filling curve.
  gate.set_open();
  sim.wait_fluid();
  sim.step(4);
  EXPECT_NEAR(sim.fluid_outputs().time_s, 0.04, 1e-15);
  sim.wait_fluid();
  sim.step(4);
  EXPECT_NEAR(sim.fluid_outputs().time_s, 1.04, 1e-12);
  EXPECT_NEAR(sim.fluid_outputs().hydraulics.cavity_pressure_Pa, filling_pressure_Pa(1.04), 1e-9 * 10000.0);
  EXPECT_EQ(sim.fluid_hand_over().steps_taken, 2);
  EXPECT_EQ(sim.fluid_hand_over().skipped_ticks, 24);
}

}  // namespace
}  // namespace tessera::world
