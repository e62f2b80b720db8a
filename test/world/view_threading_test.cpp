// The renderer component on its own thread (simulation.hpp, set_view_threading): the probe scene with a
// scope camera looking down at the block. Inline, each frame is the view of the state the loop sees at
// its tick (a separate ScopeView rendering that state is the reference); in lock-step the view thread
// gives the same pixels at the same ticks; in real time a frame that does not finish never holds a
// tick up, later frame ticks are skipped and counted, the frame shows the state of the tick it was
// posted at and becomes visible at the first tick after it is done, and reset() drops a frame in
// flight (asserted on tick counts, simulated times and pixels, not timings).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <vector>

#include "../support/gate.hpp"
#include "../support/probe_scene.hpp"
#include "tessera/render/scope_view.hpp"
#include "tessera/world/simulation.hpp"

namespace tessera::world {
namespace {

// The probe scene with a 160 × 120 scope camera on the sphere tool, a frame at every tissue tick.
std::filesystem::path scene_with_camera(const std::string& name, const std::string& camera_block) {
  return test::probe_scene_with("tessera_world_view_test", name, "    damping_N_s_m: 0.05",
                                "    damping_N_s_m: 0.05\n  renderer:\n    rate: main\n" + camera_block);
}
const std::string kScopeCamera = "    type: scope_camera\n    width_px: 160\n    height_px: 120\n    hfov_deg: 100\n";

render::ScopeViewSpec camera_spec() {
  render::ScopeViewSpec s;
  s.camera = render::CameraModel::from_horizontal_fov(160, 120, 100.0 * M_PI / 180);
  return s;
}

// The sphere centre (the camera) at (20, 20, z) mm looking straight down at the block's top face
// (z = 20 mm): tool +z = world −z.
Eigen::Isometry3d looking_down(double z_m) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.02, 0.02, z_m);
  return T;
}

// What the loop showed at one wrench tick: the frame count and the newest frame.
struct Shown {
  std::int64_t frames = 0;
  double time_s = -1.0;
  std::vector<std::uint8_t> rgb;
  std::vector<float> depth_m;
};

// The sphere from 1 mm above the block pressed 3 mm in over 40 ms and slid 2 mm over the next 40, one
// command per haptic tick; what the loop shows after every tick.
std::vector<Shown> press_and_slide(Simulation& sim) {
  std::vector<Shown> shown;
  const sim::Rate haptic = sim.wrench_rate();
  for (int i = 1; i <= 80; ++i) {
    const double s = i / 40.0;
    Eigen::Isometry3d T = looking_down(0.026 - 0.003 * std::min(1.0, s));
    T.translation().x() += 0.002 * std::max(0.0, s - 1.0);
    sim.command_tool_pose(T);
    sim.advance_to_ns(haptic.next_tick_after(sim.now_ns()));
    Shown now;
    now.frames = sim.view_frames();
    if (const ViewFrame* f = sim.view_frame()) now = Shown{now.frames, f->time_s, f->frame.rgb, f->frame.depth_m};
    shown.push_back(now);
  }
  return shown;
}

TEST(ViewThreading, InlineFramesShowTheStateOfTheirTick) {
  Simulation sim(scene::load_scene_file(scene_with_camera("inline.yaml", kScopeCamera)), builtin_registry());
  const Eigen::Matrix3Xd rest = sim.tissue_state().positions_m;
  render::ScopeView reference(sim.tissue()->surface_triangles(), sim.tissue()->surface_nodes(), rest, camera_spec());
  const sim::Rate haptic = sim.wrench_rate();
  int seen = 0;
  std::vector<float> first_depth_m;
  for (int tick = 0; tick < 40; ++tick) {
    sim.command_tool_pose(looking_down(0.026 - 0.0001 * tick));  // from 1 mm above the block to 2.9 mm in
    sim.advance_to_ns(haptic.next_tick_after(sim.now_ns()));
    EXPECT_EQ(sim.view_frames(), tick / 2 + 1) << "tick " << tick;  // a frame at every main tick (0, 2, … ms)
    if (tick % 2) continue;
    // The frame of this tick: the tissue handed over at it and the tool pose it moved to.
    const render::Frame expected = reference.render(sim.tissue_state().positions_m, sim.tool_state().T_world_tool);
    const ViewFrame* f = sim.view_frame();
    ASSERT_NE(f, nullptr);
    EXPECT_DOUBLE_EQ(f->time_s, 0.001 * tick);
    EXPECT_EQ(f->frame.rgb, expected.rgb) << "tick " << tick;
    EXPECT_EQ(f->frame.depth_m, expected.depth_m) << "tick " << tick;
    if (tick == 0) first_depth_m = f->frame.depth_m;
    ++seen;
  }
  EXPECT_EQ(seen, 20);
  // The block fills the view. The first frame looks at the flat top face from 6 mm: camera-frame depth
  // 6 mm at every pixel. At the last the sphere is 2.8 mm into the block, and at the image centre the
  // camera looks into the dimple it presses (flat, the face would be 2.2 mm away).
  EXPECT_EQ(first_depth_m.size(), 160u * 120u);
  for (const float d : first_depth_m) ASSERT_NEAR(d, 0.006, 1e-6);
  const render::Frame& last = sim.view_frame()->frame;
  for (const float d : last.depth_m) ASSERT_TRUE(std::isfinite(d));
  EXPECT_GT(last.depth_m[last.index(80, 60)], 0.004);
  EXPECT_EQ(sim.view_hand_over().steps_posted, 20);
  EXPECT_EQ(sim.view_hand_over().skipped_ticks, 0);
}

TEST(ViewThreading, LockStepViewThreadGivesTheInlineFramesAtTheSameTicks) {
  Simulation inline_sim(scene::load_scene_file(scene_with_camera("lock_step.yaml", kScopeCamera)), builtin_registry());
  Simulation threaded(scene::load_scene_file(scene_with_camera("lock_step.yaml", kScopeCamera)), builtin_registry());
  threaded.set_view_threading(Threading::kLockStep);
  const std::vector<Shown> a = press_and_slide(inline_sim), b = press_and_slide(threaded);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].frames, b[i].frames) << "haptic tick " << i;
    EXPECT_EQ(a[i].time_s, b[i].time_s) << "haptic tick " << i;
    EXPECT_EQ(a[i].rgb, b[i].rgb) << "haptic tick " << i;
    EXPECT_EQ(a[i].depth_m, b[i].depth_m) << "haptic tick " << i;
  }
  EXPECT_EQ(b.back().frames, 40);
  EXPECT_NE(a.front().rgb, a.back().rgb);  // the frames follow the press and slide
  EXPECT_EQ(threaded.view_hand_over().steps_posted, 40);
  EXPECT_EQ(threaded.view_hand_over().steps_taken, 40);
  EXPECT_EQ(threaded.view_hand_over().skipped_ticks, 0);
  threaded.wait_view();
  EXPECT_EQ(threaded.state_hash(), inline_sim.state_hash());
}

// A scope camera whose frames wait until the test opens its gate (a deliberately slow renderer).
class GatedScopeView final : public render::ScopeView {
 public:
  GatedScopeView(const tissue::DeformableBody& body, test::Gate& gate)
      : ScopeView(body.surface_triangles(), body.surface_nodes(), body.positions_m(), camera_spec()), gate_(gate) {}
  render::Frame render(const Eigen::Matrix3Xd& positions_m, const Eigen::Isometry3d& T_world_tool) override {
    gate_.pass();
    return ScopeView::render(positions_m, T_world_tool);
  }

 private:
  test::Gate& gate_;
};

Registry gated_registry(test::Gate& gate) {
  Registry registry = builtin_registry();
  registry.add<render::ScopeView>("renderer", "gated_camera", [&gate](const scene::Params&, const BuildContext& c) {
    return std::make_unique<GatedScopeView>(*c.tissue, gate);
  });
  return registry;
}

// A simulation of `file` whose camera renders only while `gate` is open, its view on its own thread
// in real time.
struct GatedRealTimeView {
  explicit GatedRealTimeView(const std::string& file)
      : sim(scene::load_scene_file(scene_with_camera(file, "    type: gated_camera\n")), gated_registry(gate)) {
    sim.set_view_threading(Threading::kRealTime);
  }
  ~GatedRealTimeView() { gate.set_open(); }  // the view thread must finish before the simulation is destroyed
  test::Gate gate;
  Simulation sim;
};

TEST(ViewThreading, RealTimeLoopNeverWaitsForASlowFrame) {
  GatedRealTimeView view("gated.yaml");
  test::Gate& gate = view.gate;
  Simulation& sim = view.sim;
  const Eigen::Matrix3Xd rest = sim.tissue_state().positions_m;
  const sim::Rate haptic = sim.wrench_rate();
  const Eigen::Isometry3d T0 = looking_down(0.026);

  // 20 ms with the frame posted at 0 stuck: every tick runs, and the 9 later frame ticks are skipped.
  for (int tick = 0; tick < 20; ++tick) {
    sim.command_tool_pose(looking_down(0.026 - 0.0001 * tick));
    sim.advance_to_ns(haptic.next_tick_after(sim.now_ns()));
  }
  const sim::Scheduler& s = sim.scheduler();
  EXPECT_EQ(s.stats(s.find_group("haptic")).steps, 20);
  EXPECT_EQ(s.stats(s.find_group("main")).steps, 10);
  EXPECT_EQ(sim.view_frames(), 0);
  EXPECT_EQ(sim.view_frame(), nullptr);
  EXPECT_EQ(sim.view_hand_over().steps_posted, 1);
  EXPECT_EQ(sim.view_hand_over().skipped_ticks, 9);

  // Released and done: visible from the next tick (at 20 ms), and it shows the state of tick 0 (the
  // rest tissue, the tool at T0), not the state it becomes visible at. That tick posts the next frame.
  gate.set_open();
  sim.wait_view();
  EXPECT_EQ(sim.view_frames(), 0);
  sim.command_tool_pose(looking_down(0.024));
  sim.advance_to_ns(haptic.next_tick_after(sim.now_ns()));
  ASSERT_EQ(sim.view_frames(), 1);
  render::ScopeView reference(sim.tissue()->surface_triangles(), sim.tissue()->surface_nodes(), rest, camera_spec());
  const render::Frame expected = reference.render(rest, T0);
  EXPECT_EQ(sim.view_frame()->time_s, 0.0);
  EXPECT_EQ(sim.view_frame()->frame.rgb, expected.rgb);
  EXPECT_EQ(sim.view_frame()->frame.depth_m, expected.depth_m);
  EXPECT_EQ(sim.view_hand_over().steps_posted, 2);

  // Frames flowing: each newly visible frame shows a frame tick (even ms) before the tick it became
  // visible at and after the last; every frame tick either posted a frame or was skipped.
  double last_s = 0.0;
  for (int tick = 21; tick < 60; ++tick) {
    sim.command_tool_pose(looking_down(0.024 - 0.00005 * (tick - 20)));
    const std::int64_t before = sim.view_frames();
    const double tick_s = sim::ns_to_seconds(sim.now_ns());
    sim.advance_to_ns(haptic.next_tick_after(sim.now_ns()));
    if (sim.view_frames() == before) continue;
    EXPECT_EQ(sim.view_frames(), before + 1);
    const double t = sim.view_frame()->time_s;
    EXPECT_LT(t, tick_s) << "tick " << tick;  // never at the tick that posted it
    EXPECT_GT(t, last_s) << "tick " << tick;
    EXPECT_NEAR(std::remainder(t, 0.002), 0.0, 1e-12) << "tick " << tick;
    last_s = t;
  }
  sim.wait_view();
  sim.advance_to_ns(haptic.next_tick_after(sim.now_ns()));  // the tick at 60 ms: shows the last, posts one
  sim.wait_view();
  sim.advance_to_ns(haptic.next_tick_after(sim.now_ns()));  // 61 ms, no frame tick: shows it
  const HandOverStats& h = sim.view_hand_over();
  EXPECT_EQ(s.stats(s.find_group("main")).steps, 31);  // frame ticks at 0, 2, …, 60 ms
  EXPECT_EQ(h.steps_posted + h.skipped_ticks, 31);
  EXPECT_EQ(h.steps_taken, h.steps_posted);
  EXPECT_EQ(sim.view_frames(), h.steps_taken);
  EXPECT_DOUBLE_EQ(sim.view_frame()->time_s, 0.060);
  EXPECT_GE(h.skipped_ticks, 9);
}

TEST(ViewThreading, ResetDropsTheFrameInFlight) {
  GatedRealTimeView view("reset.yaml");
  test::Gate& gate = view.gate;
  Simulation& sim = view.sim;
  const Eigen::Matrix3Xd rest = sim.tissue_state().positions_m;
  const sim::Rate haptic = sim.wrench_rate();
  sim.command_tool_pose(looking_down(0.030));  // 10 mm above the block
  for (int tick = 0; tick < 5; ++tick) sim.advance_to_ns(haptic.next_tick_after(sim.now_ns()));
  EXPECT_EQ(sim.view_hand_over().steps_posted, 1);
  EXPECT_EQ(sim.view_hand_over().skipped_ticks, 2);

  gate.set_open();  // the frame of tick 0 finishes during reset(), which drops it
  sim.reset();
  EXPECT_EQ(sim.now_ns(), 0);
  EXPECT_EQ(sim.view_frame(), nullptr);
  EXPECT_EQ(sim.view_frames(), 0);
  EXPECT_EQ(sim.view_hand_over().steps_posted, 0);
  EXPECT_EQ(sim.view_hand_over().skipped_ticks, 0);

  // The first frame after reset() is the one posted after it: 4 mm above the block, not 10 mm (depth is
  // exact whatever the frames before; colour carries the auto-exposure of earlier frames).
  sim.command_tool_pose(looking_down(0.024));
  sim.advance_to_ns(haptic.next_tick_after(sim.now_ns()));  // tick 0: posts
  sim.wait_view();
  sim.advance_to_ns(haptic.next_tick_after(sim.now_ns()));  // tick 1: shows it
  ASSERT_EQ(sim.view_frames(), 1);
  EXPECT_EQ(sim.view_hand_over().steps_posted, 1);
  EXPECT_EQ(sim.view_frame()->time_s, 0.0);
  render::ScopeView reference(sim.tissue()->surface_triangles(), sim.tissue()->surface_nodes(), rest, camera_spec());
  const render::Frame dropped = reference.render(rest, looking_down(0.030));
  const render::Frame expected = reference.render(rest, looking_down(0.024));
  EXPECT_EQ(sim.view_frame()->frame.depth_m, expected.depth_m);
  EXPECT_NE(sim.view_frame()->frame.depth_m, dropped.depth_m);
}

}  // namespace
}  // namespace tessera::world
