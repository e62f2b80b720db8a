// The fluid's wall load on tissue steps that cover several tissue ticks (what a real-time tissue does
// after skipped hand-overs, simulation.hpp), and the refusal of a step that runs away.
#include <gtest/gtest.h>

#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <string>

#include "../support/probe_scene.hpp"
#include "../support/wrapped_body.hpp"
#include "tessera/common/error.hpp"
#include "tessera/tissue/factory.hpp"
#include "tessera/world/simulation.hpp"

namespace tessera::world {
namespace {

// Permits a test hands out one per tissue step.
struct Permits {
  std::mutex mutex;
  std::condition_variable cv;
  int count = 0;
  void give() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      ++count;
    }
    cv.notify_all();
  }
  void take() {
    std::unique_lock<std::mutex> lock(mutex);
    cv.wait(lock, [&] { return count > 0; });
    --count;
  }
};

// A corotational body whose steps each wait for a permit, so a real-time tissue finishes its steps
// exactly when the test says (deterministic skipped ticks).
class PermittedTissue final : public test::WrappedBody {
 public:
  PermittedTissue(std::unique_ptr<tissue::DeformableBody> inner, Permits& permits)
      : WrappedBody(std::move(inner)), permits_(permits) {}
  std::string_view model_name() const override { return "permitted"; }

 private:
  void before_step(double) override { permits_.take(); }
  Permits& permits_;
};

// The hysteroscopy scene (data/scenes/hysteroscopy.yaml: 3,312-tet wall, fluid domain from the
// deformed cavity, wall pressures loading the tissue) with its tissue of type `tissue_type`.
scene::SceneFile hysteroscopy_scene(const std::string& tissue_type) {
  return scene::load_scene_file(test::shipped_scene_with("hysteroscopy", "uterus_cavity.msh", "tessera_world_wall_load_test",
                                                         tissue_type + ".yaml", "type: corotational_fem",
                                                         "type: " + tissue_type));
}

// The cavity filling to 100 mmHg (outflow shut, P → P_pump with τ = R_in C = 1.2 s), scope at the
// internal os (no contact): tissue steps of 30 ms (each covering three 10 ms tissue ticks, the
// fluid at 25 Hz seeing the wall only at the steps handed over) against the scene's own 10 ms steps,
// inline. The wall load used to be nodal forces on the wall the fluid step saw, a follower load up
// to 100 ms stale at 30 ms steps: the wall then oscillated with a sign flip every step and grew
// until this test found a node 1.5e44 m out at 2.98 s (the bag's run, 20 and 30 ms steps, ran away
// the same way). Applied on the wall as each step starts, the long steps follow the normal ones.
TEST(WallLoad, LongRealTimeTissueStepsFollowTheNormalSteps) {
  constexpr int kTicksPerStep = 3, kTicks = 298;  // the last long step ends at 2.98 s, as the normal one
  Simulation normal(hysteroscopy_scene("corotational_fem"), builtin_registry());
  normal.command_valves(1.0, 0.0);
  normal.step(kTicks);  // its body has run the step posted at the tick at 2.97 s: [2.97, 2.98 s]

  Permits permits;
  Registry registry = builtin_registry();
  registry.add<tissue::DeformableBody>("tissue", "permitted_fem", [&](const scene::Params& p, const BuildContext&) {
    return std::make_unique<PermittedTissue>(tissue::make_tissue("corotational_fem", p), permits);
  });
  Simulation long_steps(hysteroscopy_scene("permitted_fem"), registry);
  struct FinishAtExit {
    Simulation& sim;
    Permits& permits;
    ~FinishAtExit() {  // the tissue thread must finish before the simulation is destroyed
      permits.give();
      sim.wait_tissue();
    }
  } finish_at_exit{long_steps, permits};
  long_steps.set_tissue_threading(Threading::kRealTime);
  long_steps.command_valves(1.0, 0.0);
  for (int tick = 0; tick < kTicks; ++tick) {
    if (tick > 0 && tick % kTicksPerStep == 0) {  // the step in flight is done by this tick
      permits.give();
      long_steps.wait_tissue();
    }
    long_steps.step(1);
  }
  permits.give();
  long_steps.wait_tissue();  // the body has run the step posted at 2.97 s: [2.95, 2.98 s]
  const HandOverStats& h = long_steps.tissue_hand_over();
  EXPECT_EQ(h.steps_posted, 100);
  EXPECT_EQ(h.skipped_ticks, 2 * 99);

  const Eigen::Matrix3Xd& X = normal.tissue()->rest_mesh().positions_m;
  const Eigen::Matrix3Xd& x_ref = normal.tissue()->positions_m();
  const Eigen::Matrix3Xd& x = long_steps.tissue()->positions_m();
  ASSERT_TRUE(x.allFinite());
  const double moved_m = (x_ref - X).colwise().norm().maxCoeff();
  EXPECT_GT(moved_m, 1e-3);  // the wall has distended by millimetres
  EXPECT_LT((x - x_ref).colwise().norm().maxCoeff(), 0.01 * moved_m);  // measured 0.04 %
  // Quasi-static filling: no node moves faster than a few millimetres per second (measured 0.2).
  EXPECT_LT(long_steps.tissue()->velocities_m_s().colwise().norm().maxCoeff(), 2e-3);
}

// A step that runs away (symplectic Euler on the probe block at 2 ms, far beyond its bound 2/ω_max) is
// refused with an Error naming the tissue and the node before any state 1e115 m away is seen: the
// states handed over stay within the body's size.
TEST(WallLoad, RunawayTissueStepIsRefused) {
  Simulation sim(scene::load_scene_file(test::probe_scene_with("tessera_world_wall_load_test", "explicit.yaml",
                                                               "integrator: implicit_euler",
                                                               "integrator: symplectic_euler")),
                 builtin_registry());
  const Eigen::Matrix3Xd& X = sim.tissue()->rest_mesh().positions_m;
  const double radius_m = (X.colwise() - X.rowwise().mean()).colwise().norm().maxCoeff();
  int steps = 0;
  try {
    for (; steps < 1000; ++steps) {
      sim.step(1);
      const Eigen::Matrix3Xd& x = sim.tissue_state().positions_m;
      ASSERT_LE((x.colwise() - x.rowwise().mean()).colwise().norm().maxCoeff(), 2.0 * radius_m) << "step " << steps;
    }
    FAIL() << "1000 explicit steps beyond their bound ran";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().field, "components.tissue");
    EXPECT_GE(e.context().element, 0);
    EXPECT_NE(e.message().find("unstable and is refused"), std::string::npos) << e.message();
  }
  EXPECT_GT(steps, 0);
  EXPECT_TRUE(sim.tissue_state().positions_m.allFinite());
}

}  // namespace
}  // namespace tessera::world
