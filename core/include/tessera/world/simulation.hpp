// tessera::world::Simulation — a scene's components, built from its scene file and stepped by the
// multi-rate scheduler.
//
// Only the components the scene file names are built. A fluid block with `cavity_wall: tissue` takes
// its domain from the tissue mesh's inner (cavity) surface, which it re-reads from the deformed
// tissue at every fluid step, and its wall pressure forces load the tissue; with the default
// `cavity_wall: domain` the fluid keeps its own analytic domain. The tool, when present, is the
// hysteroscope whose tip the inflow jet leaves from. Each component is stepped by the rate group
// its block names; at a tick where several groups are due, faster groups run first (a haptic-rate
// contact update sees the tissue state of the previous main step, and the main step then consumes
// the contact forces of this tick). Everything is deterministic in lock-step mode: the same scene and
// the same tool commands give bit-identical states (state_hash()).
//
// The fluid engine hands over at its ticks (spec §2.3, the Flow Engine's Rendezvous): at fluid tick
// k the main loop first takes the outputs of step k − 1 (cavity pressure, wall pressures, particles,
// slice), which become what the main loop sees (fluid_outputs()) and the wall load of the tissue,
// then posts the inputs of step k (commands, scope tip, deformed wall as they are at tick k). So a
// step's outputs are visible from the end of its step, as with sim::HandOver. set_fluid_threading picks
// where step k runs: inline at its tick, or on the fluid's own thread while the main loop goes on
// (lock-step: the next tick waits for it, results bit-identical to inline; real time: the next
// tick never waits — if the step is not done, the hand-over is skipped, the main loop keeps the
// last outputs, and the next posted step covers the skipped time).
//
// The tissue hands over the same way (spec §5, haptic rate: "a 1 kHz haptic servo needs a local force
// model ... updated by the main loop"): at tissue tick k the state at the end of step k − 1 (node
// positions and velocities) becomes what the contact, the fluid wall and the renderer see
// (tissue_state()); then the tool and the contact update against it, and step k is posted with the
// contact forces and their linearisation k n nᵀ, c n nᵀ of this tick and the fluid's wall pressures. At
// the haptic ticks between two tissue ticks the contact is re-evaluated at the tool's new pose against
// that last surface (the penalty against the last surface; the implicit step then takes the
// linearised response). With the contact's local model (ContactModel::local_model_margin_m) the state
// also carries the response of the surface nodes near the tool, computed on the tissue thread after
// the step (collide::LocalContactResponse, penalty_contact.hpp (L1)), and the tool's wrench at every
// haptic tick is the penalty against the surface that response predicts (L3). The wall load follows
// the wall: a tissue step applies the fluid's pressure per cavity triangle on the area vectors of the
// body as the step starts, p A n̂ (fluid::pressure_forces_N), not on the older wall the fluid step
// saw. (Nodal forces on that older wall, a follower load up to a fluid period plus two tissue steps
// stale, made the hysteroscopy wall oscillate with a sign flip every tissue step and grow, ×1e2 in
// 0.3 s, once the steps covered 20 ms or more.) A step whose result left the body's own size is
// refused (Error naming the node and the step), so an unstable step never hands over. Threading
// picks where step k runs: inline, or on the tissue's own thread
// (lock-step: bit-identical to inline; real time: a tissue step that is not done never delays a
// haptic tick, the hand-over is skipped and the next posted step covers the skipped time).
//
// The renderer component (spec §1, the Vision Engine: the lowest rate, clamped; §2.3, the Rendezvous
// that hands it the surfaces only when it needs a new frame, so it never holds up the main loop)
// renders at its ticks what the loop sees then: the tissue state handed over and the tool pose of the
// tick; a frame carries the simulated time of that tick. Threading picks
// where: inline (at the end of the tick, visible at once), lock-step (on the view's own thread while the
// tick waits: the same frames at the same ticks as inline) or real time (posted at its tick, visible
// from the first tick of any group after it is done; the loop never waits for a frame, and a view tick
// that comes while a frame is in flight renders nothing and is counted as skipped).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "tessera/collide/penalty_contact.hpp"
#include "tessera/collide/tool.hpp"
#include "tessera/fluid/distension_fluid.hpp"
#include "tessera/fluid/voxelize.hpp"
#include "tessera/render/scope_view.hpp"
#include "tessera/scene/scene_file.hpp"
#include "tessera/sim/async_step.hpp"
#include "tessera/sim/scheduler.hpp"
#include "tessera/sim/state_hash.hpp"
#include "tessera/tissue/deformable_body.hpp"
#include "tessera/world/registry.hpp"

namespace tessera::world {

// The tissue as the haptic loop sees it: the state last handed over (tissue time, nodes) and, with the
// contact's local model, the response of the surface nodes near the tool.
struct TissueState {
  double time_s = 0.0;
  Eigen::Matrix3Xd positions_m, velocities_m_s;
  collide::LocalContactResponse contact_response;  // empty without a local model
};

// What a contact update reads of the tissue: its topology (surface nodes and triangles, rest mesh,
// never changed by a step) and the state last handed over.
struct TissueView {
  const tissue::DeformableBody& body;
  const TissueState& state;
};

// Tool–tissue contact as a scene component. It owns what it carries from one update to the next
// (friction forces and stick anchors, the friction-work density Ω_f, the last tool pose for the
// tunnelling check): reset() restores its start, hash() adds it to the simulation's state hash.
class ContactModel {
 public:
  virtual ~ContactModel() = default;
  // One update over dt_s [s], the period of the contact's rate group.
  virtual void update(const collide::ToolModel& tool, const collide::ToolState& state, const TissueView& tissue,
                      double dt_s, collide::ContactResult* out) = 0;
  virtual void reset() = 0;
  virtual void hash(sim::StateHasher& h) const = 0;
  // Ω_f = ∫ τ_f · v dt per tissue node [J/m²] (zero off the surface, and everywhere without friction).
  virtual const Eigen::VectorXd& friction_work_density_J_m2() const = 0;
  // With a local model between tissue updates (penalty_contact.hpp (L1)–(L3)): the distance [m] from
  // the tool within which surface nodes get a response at each tissue step; nullopt without one.
  virtual std::optional<double> local_model_margin_m() const = 0;
};

// A tool component: its shape and where it starts.
struct ToolSetup {
  collide::ToolModel model;
  Eigen::Isometry3d T_world_tool_initial = Eigen::Isometry3d::Identity();
};

// The components built before the one being built (nullptr where the scene has none).
struct BuildContext {
  const scene::SceneFile* scene = nullptr;
  tissue::DeformableBody* tissue = nullptr;
  const ToolSetup* tool = nullptr;
};

// Force and torque the environment applies to a tool, expressed in the tool frame (REP-103).
struct ToolWrench {
  Eigen::Vector3d force_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque_Nm = Eigen::Vector3d::Zero();
  int num_contacts = 0;
  double max_penetration_m = 0.0;
  long tunnelled_nodes = 0;         // surface nodes the tool passed over since reset (a warning count)
  bool tool_inside_tissue = false;  // the tool is inside the tissue and touches no surface node (a warning)
};

// Where an engine's steps run (the fluid's, the tissue's and the renderer's, each set on its own; see
// the header).
enum class Threading { kInline, kLockStep, kRealTime };

// What the main loop hands the tissue at a tissue tick: the external loads of this tick.
struct TissueInputs {
  double dt_s = 0.0;
  double end_time_s = 0.0;                               // tissue time at the end of the step
  Eigen::Matrix3Xd force_N;                              // contact, per node
  Eigen::VectorXd wall_pressure_Pa;                      // fluid, per cavity triangle (cavity_wall: tissue)
  std::vector<int> contact_nodes;                        // the contact's linearisation
  std::vector<Eigen::Matrix3d> stiffness_N_m, damping_N_s_m;
  // With the contact's local model: the tool pose the contact was computed at, and the margin.
  std::optional<Eigen::Isometry3d> T_world_tool;
  double local_model_margin_m = 0.0;
};

// What the main loop hands the fluid engine at a fluid tick.
struct FluidInputs {
  double dt_s = 0.0;
  fluid::HydraulicsInput commands;
  std::optional<Eigen::Isometry3d> T_world_tip;  // the tool's pose, when the scene has a tool
  Eigen::Matrix3Xd wall_m, wall_velocity_m_s;    // cavity wall nodes (cavity_wall: tissue only)
};

// What a fluid step hands back: the state at the end of that step.
struct FluidOutputs {
  double time_s = 0.0;                  // fluid time of this state (0 before the first hand-over)
  fluid::HydraulicsInput commands;      // the commands the step ran with
  fluid::HydraulicsState hydraulics;    // cavity pressure and flows
  double cavity_volume_m3 = 0.0;
  fluid::FluidStepReport report;
  Eigen::Matrix3Xd particle_positions_m;
  Eigen::VectorXd particle_blood;       // blood concentration at each particle
  fluid::SliceImage slice;              // speed [m/s] on the grid's mid-plane normal to y
  Eigen::VectorXd wall_pressure_Pa;     // per cavity-wall triangle (cavity_wall: tissue only)
};

// What the main loop hands the renderer at a view tick: the state the frame shows.
struct ViewInputs {
  double time_s = 0.0;                  // the view tick's simulated time
  Eigen::Matrix3Xd tissue_positions_m;  // the tissue state handed over by then
  Eigen::Isometry3d T_world_tool = Eigen::Isometry3d::Identity();
};

// A scope frame and the simulated time of the state it shows (its view tick).
struct ViewFrame {
  double time_s = 0.0;
  render::Frame frame;
};

// Hand-over counts of an engine on its own thread (tick counts, not timings).
struct HandOverStats {
  std::int64_t steps_posted = 0;
  std::int64_t steps_taken = 0;
  std::int64_t skipped_ticks = 0;       // real time: ticks at which the step in flight was not done
};

class Simulation {
 public:
  Simulation(scene::SceneFile scene, const Registry& registry);
  ~Simulation();

  // Lock-step: advance exactly n main-group periods.
  void step(int n_main_steps);
  // Lock-step up to simulated time t_ns: every tick of every group before it runs (Error if
  // t_ns < now_ns()). With wrench_rate() a caller can publish the tool wrench at every contact tick.
  void advance_to_ns(sim::TimeNs t_ns);
  // The rate at which the tool wrench is recomputed: the contact's rate group (the main rate without
  // a contact). Between two tissue steps the contact is re-evaluated against the tissue of the last
  // step and the tool's new pose, with the contact's local model if it has one (see the header).
  sim::Rate wrench_rate() const;
  sim::TimeNs now_ns() const;
  double main_dt_s() const;
  // Back to the initial state: time 0, tissue at rest, tool at its initial pose.
  void reset();

  // Tool command (world frame). Throws Error (state untouched) if the pose is not finite or its
  // rotation is not orthonormal; the tool moves to it at the next tool update.
  void command_tool_pose(const Eigen::Isometry3d& T_world_tool);
  bool has_tool() const { return tool_ != nullptr; }
  const collide::ToolModel& tool() const;
  const collide::ToolState& tool_state() const;
  ToolWrench tool_wrench() const;
  // The contact's friction-work density Ω_f per tissue node [J/m²]; Error without a contact component.
  const Eigen::VectorXd& friction_work_density_J_m2() const;

  // Distension fluid commands, used from the next fluid tick on (out-of-range or non-finite values
  // throw Error and change nothing). No effect without fluid.
  void command_valves(double inflow_open, double outflow_open);
  void command_pump_pressure(double pressure_Pa);
  bool has_fluid() const { return fluid_ != nullptr; }
  const fluid::HydraulicsInput& fluid_commands() const { return fluid_commands_; }
  // What the main loop sees of the fluid: the outputs of the last step handed over.
  const FluidOutputs& fluid_outputs() const { return fluid_outputs_; }
  // The engine itself (nullptr without fluid); while a step is in flight on the fluid thread it may
  // be read only after wait_fluid().
  const fluid::DistensionFluid* fluid() const { return fluid_.get(); }
  // Switches where fluid steps run; a step in flight is finished first and handed over as usual.
  void set_fluid_threading(Threading threading);
  Threading fluid_threading() const { return fluid_threading_; }
  // Waits until no fluid step is in flight (its output is still handed over at the next tick).
  void wait_fluid();
  const HandOverStats& fluid_hand_over() const { return fluid_stats_; }

  // The renderer component (scene slot `renderer`): the scope-tip view of the tissue surface at each
  // tick of its rate group (see the header). view_frame() is the last frame that became visible
  // (nullptr without a renderer, or before the first); view_frames() counts them since reset().
  const ViewFrame* view_frame() const { return view_ && view_stats_.steps_taken > 0 ? &view_visible_ : nullptr; }
  const render::CameraModel* view_camera() const { return view_ ? &view_->camera() : nullptr; }
  std::int64_t view_frames() const { return view_stats_.steps_taken; }
  // Switches where frames are rendered; a frame in flight is finished first and becomes visible at the
  // next tick.
  void set_view_threading(Threading threading);
  Threading view_threading() const { return view_threading_; }
  // Waits until no frame is in flight (it still becomes visible at the next tick).
  void wait_view();
  // steps_posted: frames rendered or in flight; steps_taken: frames made visible; skipped_ticks: view
  // ticks that came while a real-time frame was in flight.
  const HandOverStats& view_hand_over() const { return view_stats_; }

  // The tissue state the haptic loop sees: the state at the end of the last step handed over.
  const TissueState& tissue_state() const { return tissue_visible_; }
  // Switches where tissue steps run; a step in flight is finished first and handed over as usual.
  void set_tissue_threading(Threading threading);
  Threading tissue_threading() const { return tissue_threading_; }
  // Waits until no tissue step is in flight (its output is still handed over at the next tick).
  void wait_tissue();
  const HandOverStats& tissue_hand_over() const { return tissue_stats_; }
  // The body itself, one step ahead of tissue_state() after a tissue tick; while a step is in flight
  // on the tissue thread it may be read only after wait_tissue().
  tissue::DeformableBody* tissue() { return tissue_.get(); }
  const tissue::DeformableBody* tissue() const { return tissue_.get(); }
  const scene::SceneFile& scene() const { return scene_; }
  const sim::Scheduler& scheduler() const { return *scheduler_; }

  // 64-bit digest of every state variable (time, tissue state seen and stepped, tool state, forces).
  // Error while a tissue step is in flight (wait_tissue() first).
  std::uint64_t state_hash() const;

 private:
  std::unique_ptr<sim::Scheduler> make_scheduler();
  void update_tool(double dt_s);
  void update_contact(double dt_s);
  void update_fluid(sim::TimeNs t_ns, double dt_s);
  FluidOutputs step_fluid(const FluidInputs& in);
  void take_fluid_outputs(FluidOutputs out);
  void hand_over_tissue();
  void post_tissue(sim::TimeNs t_ns, double dt_s);
  TissueState step_tissue(const TissueInputs& in);
  void refuse_runaway_step(const TissueInputs& in) const;
  collide::LocalContactResponse local_contact_response(const TissueInputs& in, const Eigen::Matrix3Xd& start_m);
  void hand_over_view();
  void update_view(sim::TimeNs t_ns);
  ViewFrame render_view(const ViewInputs& in);
  void take_view_frame(ViewFrame frame);

  scene::SceneFile scene_;
  std::unique_ptr<sim::Scheduler> scheduler_;
  std::unique_ptr<tissue::DeformableBody> tissue_;
  std::unique_ptr<ToolSetup> tool_;
  std::unique_ptr<ContactModel> contact_;
  std::unique_ptr<fluid::DistensionFluid> fluid_;
  bool fluid_wall_from_tissue_ = false;
  fluid::CavitySurface cavity_;          // tissue cavity surface (nodes index the tissue mesh)
  fluid::HydraulicsInput fluid_commands_;
  Threading fluid_threading_ = Threading::kInline;
  std::optional<FluidOutputs> fluid_pending_;  // inline: done, handed over at the next tick
  std::unique_ptr<sim::AsyncStep<FluidInputs, FluidOutputs>> fluid_thread_;
  double fluid_posted_until_s_ = 0.0;    // fluid time at the end of the last posted step
  FluidOutputs fluid_outputs_;
  HandOverStats fluid_stats_;
  Threading tissue_threading_ = Threading::kInline;
  std::optional<TissueState> tissue_pending_;  // done, handed over at the next tissue tick
  std::unique_ptr<sim::AsyncStep<TissueInputs, TissueState>> tissue_thread_;
  double tissue_posted_until_s_ = 0.0;   // tissue time at the end of the last posted step
  double tissue_rest_radius_m_ = 0.0;    // largest distance of a rest node from the rest centroid
  TissueState tissue_visible_;
  HandOverStats tissue_stats_;
  std::unique_ptr<render::ScopeView> view_;
  Threading view_threading_ = Threading::kInline;
  std::optional<ViewFrame> view_pending_;  // done, visible at the next tick
  std::unique_ptr<sim::AsyncStep<ViewInputs, ViewFrame>> view_thread_;
  ViewFrame view_visible_;
  HandOverStats view_stats_;

  Eigen::Isometry3d T_world_tool_command_ = Eigen::Isometry3d::Identity();
  collide::ToolState tool_state_;
  collide::ContactResult contact_result_;
  long tunnelled_nodes_ = 0;  // Σ over contact updates since reset
};

}  // namespace tessera::world
