#include "tessera/world/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "tessera/common/error.hpp"
#include "tessera/sim/state_hash.hpp"

namespace tessera::world {
namespace {

// An engine's step thread for `threading`: none inline, started on first use otherwise (the caller
// has finished the step in flight).
template <class In, class Out, class Step>
void run_on(Threading threading, std::unique_ptr<sim::AsyncStep<In, Out>>* thread, Step step) {
  if (threading == Threading::kInline)
    thread->reset();
  else if (!*thread)
    *thread = std::make_unique<sim::AsyncStep<In, Out>>(step);
}

}  // namespace

Simulation::Simulation(scene::SceneFile scene, const Registry& registry)
    : scene_(std::move(scene)) {
  BuildContext context{&scene_, nullptr, nullptr};
  for (const auto& spec : scene_.components) {
    if (spec.slot == "tissue") {
      tissue_ = registry.build<tissue::DeformableBody>(spec, context);
      context.tissue = tissue_.get();
      const Eigen::Matrix3Xd& X = tissue_->rest_mesh().positions_m;
      tissue_rest_radius_m_ = (X.colwise() - X.rowwise().mean()).colwise().norm().maxCoeff();
    } else if (spec.slot == "tool") {
      tool_ = registry.build<ToolSetup>(spec, context);
      context.tool = tool_.get();
    } else if (spec.slot == "contact") {
      contact_ = registry.build<ContactModel>(spec, context);
    } else if (spec.slot == "fluid") {
      fluid_wall_from_tissue_ = spec.params.choice("cavity_wall", {"domain", "tissue"}, "domain") == "tissue";
      if (fluid_wall_from_tissue_ && !tissue_) spec.params.fail("cavity_wall", "cavity_wall: tissue needs a tissue component");
      fluid_ = registry.build<fluid::DistensionFluid>(spec, context);
      fluid_commands_ = fluid_->commands();
      if (fluid_wall_from_tissue_) cavity_ = fluid::cavity_surface(tissue_->rest_mesh());
    } else if (spec.slot == "renderer") {
      view_ = registry.build<render::ScopeView>(spec, context);
    } else {
      spec.params.fail("type", "the '" + spec.slot + "' slot is not available in this build");
    }
  }
  reset();
}

// One scheduler group per rate group that steps something; faster groups first so that at a shared
// tick the tool and contact update before the tissue step consumes their forces. With a tissue, a
// group registered first (so it runs first at each of its ticks) hands the tissue over at the
// tissue's rate.
std::unique_ptr<sim::Scheduler> Simulation::make_scheduler() {
  auto scheduler = std::make_unique<sim::Scheduler>();
  if (tissue_)
    scheduler->add_group("tissue_hand_over", scene_.rate_Hz(scene_.find("tissue")->rate_group),
                         [this](sim::TimeNs, double) { hand_over_tissue(); });
  std::vector<scene::RateGroupSpec> groups = scene_.rates;
  std::stable_sort(groups.begin(), groups.end(), [](const auto& a, const auto& b) { return a.rate_Hz > b.rate_Hz; });
  for (const auto& g : groups) {
    const bool steps_tissue = tissue_ && scene_.find("tissue")->rate_group == g.name;
    const bool steps_tool = tool_ && scene_.find("tool")->rate_group == g.name;
    const bool steps_contact = contact_ && scene_.find("contact")->rate_group == g.name;
    const bool steps_fluid = fluid_ && scene_.find("fluid")->rate_group == g.name;
    const bool steps_view = view_ && scene_.find("renderer")->rate_group == g.name;
    if (g.name != "main" && !steps_tissue && !steps_tool && !steps_contact && !steps_fluid && !steps_view) continue;
    const int id = scheduler->add_group(
        g.name, g.rate_Hz,
        [this, steps_tissue, steps_tool, steps_contact, steps_fluid, steps_view](sim::TimeNs t_ns, double dt_s) {
          if (view_) hand_over_view();
          if (steps_tool) update_tool(dt_s);
          if (steps_contact) update_contact(dt_s);
          if (steps_fluid) update_fluid(t_ns, dt_s);
          if (steps_tissue) post_tissue(t_ns, dt_s);
          if (steps_view) update_view(t_ns);  // what the scope sees at the end of this tick
        });
    if (g.name == "main") scheduler->set_main_group(id);
  }
  return scheduler;
}

// The engine threads go first: their steps read the engines, which the other members outlive.
Simulation::~Simulation() {
  fluid_thread_.reset();
  tissue_thread_.reset();
  view_thread_.reset();
}

void Simulation::step(int n_main_steps) { scheduler_->step(n_main_steps); }

void Simulation::advance_to_ns(sim::TimeNs t_ns) { scheduler_->advance_to(t_ns); }

sim::Rate Simulation::wrench_rate() const {
  const std::string group = contact_ ? scene_.find("contact")->rate_group : std::string("main");
  return sim::Rate::from_Hz(scene_.rate_Hz(group));
}

sim::TimeNs Simulation::now_ns() const { return scheduler_->now_ns(); }

double Simulation::main_dt_s() const { return 1.0 / scene_.rate_Hz("main"); }

void Simulation::reset() {
  scheduler_ = make_scheduler();
  if (tissue_) {
    wait_tissue();
    tissue_pending_.reset();
    tissue_->reset();
    tissue_visible_ = TissueState{0.0, tissue_->positions_m(), tissue_->velocities_m_s(), {}};
    tissue_posted_until_s_ = 0.0;
    tissue_stats_ = HandOverStats{};
  }
  tool_state_ = collide::ToolState{};
  if (tool_) {
    tool_state_.T_world_tool = tool_->T_world_tool_initial;
    T_world_tool_command_ = tool_->T_world_tool_initial;
  }
  contact_result_ = collide::ContactResult{};
  if (tissue_) contact_result_.node_force_N.setZero(3, tissue_->positions_m().cols());
  if (contact_) contact_->reset();
  tunnelled_nodes_ = 0;
  if (fluid_) {
    wait_fluid();
    fluid_pending_.reset();
    fluid_->reset();
    fluid_commands_ = fluid_->commands();
    fluid_posted_until_s_ = 0.0;
    fluid_stats_ = HandOverStats{};
    fluid_outputs_ = FluidOutputs{};
    fluid_outputs_.commands = fluid_commands_;
    fluid_outputs_.hydraulics = fluid_->hydraulics();
    fluid_outputs_.cavity_volume_m3 = fluid_->cavity_volume_m3();
    fluid_outputs_.particle_positions_m = fluid_->particle_positions_m();
    fluid_outputs_.particle_blood.setZero(fluid_outputs_.particle_positions_m.cols());
    if (fluid_wall_from_tissue_) fluid_outputs_.wall_pressure_Pa.setZero(cavity_.mesh.triangles.cols());
  }
  if (view_) {
    wait_view();  // a frame in flight is dropped: none of the state before reset() is shown after it
    view_pending_.reset();
    view_visible_ = ViewFrame{};
    view_stats_ = HandOverStats{};
  }
}

// Every tick, first thing: a frame that is done becomes visible (real time: the first tick after it
// is done; a frame in flight that is not done changes nothing).
void Simulation::hand_over_view() {
  if (view_thread_ && view_thread_->in_flight()) {
    if (!view_thread_->ready()) return;
    view_pending_ = view_thread_->take();
  }
  if (view_pending_) {
    take_view_frame(std::move(*view_pending_));
    view_pending_.reset();
  }
}

// View tick: the frame of what the loop sees now, visible at the end of this tick inline and in
// lock-step (the tick waits for the view thread); in real time it is posted, and a tick that finds
// the last frame still in flight renders nothing.
void Simulation::update_view(sim::TimeNs t_ns) {
  if (view_thread_ && view_thread_->in_flight()) {
    ++view_stats_.skipped_ticks;
    return;
  }
  ViewInputs in{sim::ns_to_seconds(t_ns), tissue_visible_.positions_m, tool_state_.T_world_tool};
  ++view_stats_.steps_posted;
  if (!view_thread_) {
    take_view_frame(render_view(in));
    return;
  }
  view_thread_->post(std::move(in));
  if (view_threading_ == Threading::kLockStep) take_view_frame(view_thread_->take());
}

// One frame; touches only the renderer (it runs on the view thread when threaded).
ViewFrame Simulation::render_view(const ViewInputs& in) {
  return ViewFrame{in.time_s, view_->render(in.tissue_positions_m, in.T_world_tool)};
}

void Simulation::take_view_frame(ViewFrame frame) {
  view_visible_ = std::move(frame);
  ++view_stats_.steps_taken;
}

void Simulation::command_valves(double inflow_open, double outflow_open) {
  fluid::HydraulicsInput c = fluid_commands_;
  c.inflow_open = inflow_open;
  c.outflow_open = outflow_open;
  fluid::validate(c);
  fluid_commands_ = c;
}

void Simulation::command_pump_pressure(double pressure_Pa) {
  fluid::HydraulicsInput c = fluid_commands_;
  c.pump_pressure_Pa = pressure_Pa;
  fluid::validate(c);
  fluid_commands_ = c;
}

void Simulation::set_fluid_threading(Threading threading) {
  if (!fluid_ || threading == fluid_threading_) {
    fluid_threading_ = threading;
    return;
  }
  if (fluid_thread_ && fluid_thread_->in_flight()) fluid_pending_ = fluid_thread_->take();
  fluid_threading_ = threading;
  run_on(threading, &fluid_thread_, [this](const FluidInputs& in) { return step_fluid(in); });
}

void Simulation::set_tissue_threading(Threading threading) {
  if (!tissue_ || threading == tissue_threading_) {
    tissue_threading_ = threading;
    return;
  }
  wait_tissue();
  tissue_threading_ = threading;
  run_on(threading, &tissue_thread_, [this](const TissueInputs& in) { return step_tissue(in); });
}

void Simulation::set_view_threading(Threading threading) {
  if (!view_ || threading == view_threading_) {
    view_threading_ = threading;
    return;
  }
  wait_view();
  view_threading_ = threading;
  run_on(threading, &view_thread_, [this](const ViewInputs& in) { return render_view(in); });
}

void Simulation::wait_view() {
  if (view_thread_ && view_thread_->in_flight()) view_pending_ = view_thread_->take();
}

void Simulation::wait_tissue() {
  if (tissue_thread_ && tissue_thread_->in_flight()) tissue_pending_ = tissue_thread_->take();
}

void Simulation::wait_fluid() {
  if (fluid_thread_ && fluid_thread_->in_flight()) fluid_pending_ = fluid_thread_->take();
}

void Simulation::command_tool_pose(const Eigen::Isometry3d& T_world_tool) {
  if (!tool_) throw Error("the scene has no tool to command", {scene_.file.string(), 0, "components.tool", -1});
  if (!T_world_tool.matrix().allFinite()) throw Error("tool pose is not finite", {"", 0, "pose", -1});
  const Eigen::Matrix3d R = T_world_tool.linear();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0)
    throw Error("tool rotation is not a proper rotation", {"", 0, "pose.orientation", -1});
  T_world_tool_command_ = T_world_tool;
}

const collide::ToolModel& Simulation::tool() const {
  if (!tool_) throw Error("the scene has no tool", {scene_.file.string(), 0, "components.tool", -1});
  return tool_->model;
}

const collide::ToolState& Simulation::tool_state() const { return tool_state_; }

ToolWrench Simulation::tool_wrench() const {
  ToolWrench w;
  const Eigen::Matrix3d R_tool_world = tool_state_.T_world_tool.linear().transpose();
  w.force_N = R_tool_world * contact_result_.force_on_tool_world_N;
  w.torque_Nm = R_tool_world * contact_result_.torque_on_tool_world_Nm;
  w.num_contacts = contact_result_.num_contacts;
  w.max_penetration_m = contact_result_.max_penetration_m;
  w.tunnelled_nodes = tunnelled_nodes_;
  w.tool_inside_tissue = contact_result_.tool_inside_tissue;
  return w;
}

const Eigen::VectorXd& Simulation::friction_work_density_J_m2() const {
  if (!contact_) throw Error("the scene has no contact", {scene_.file.string(), 0, "components.contact", -1});
  return contact_->friction_work_density_J_m2();
}

// The tool jumps to the latest command; its velocity is the finite difference over this update
// (what the contact damping needs).
void Simulation::update_tool(double dt_s) {
  const Eigen::Isometry3d& T0 = tool_state_.T_world_tool;
  const Eigen::Isometry3d& T1 = T_world_tool_command_;
  tool_state_.velocity_world_m_s = (T1.translation() - T0.translation()) / dt_s;
  const Eigen::AngleAxisd dR(T1.linear() * T0.linear().transpose());
  tool_state_.angular_velocity_world_rad_s = dR.axis() * (dR.angle() / dt_s);
  tool_state_.T_world_tool = T1;
}

void Simulation::update_contact(double dt_s) {
  contact_->update(tool_->model, tool_state_, TissueView{*tissue_, tissue_visible_}, dt_s, &contact_result_);
  tunnelled_nodes_ += contact_result_.tunnelled_nodes;
}

// Tissue tick k, first thing: the state at the end of step k − 1 becomes what the loop sees. A
// real-time tick whose step in flight is not done changes nothing (the haptic loop goes on against
// the last surface).
void Simulation::hand_over_tissue() {
  if (tissue_thread_ && tissue_thread_->in_flight()) {
    if (tissue_threading_ == Threading::kRealTime && !tissue_thread_->ready()) {
      ++tissue_stats_.skipped_ticks;
      return;
    }
    tissue_pending_ = tissue_thread_->take();
  }
  if (tissue_pending_) {
    tissue_visible_ = std::move(*tissue_pending_);
    tissue_pending_.reset();
    ++tissue_stats_.steps_taken;
  }
}

// Tissue tick k, after the tool, contact and fluid of this tick: post step k with their loads (the
// contact's linearisation goes with its forces, so the implicit step treats the contact stiffness
// implicitly and is stable at any k; the fluid's wall pressure stays explicit, applied on the wall as
// the step starts). Nothing is posted while a skipped real-time step is still in flight.
void Simulation::post_tissue(sim::TimeNs t_ns, double dt_s) {
  if (tissue_thread_ && tissue_thread_->in_flight()) return;
  TissueInputs in;
  const double end_s = sim::ns_to_seconds(t_ns) + dt_s;
  in.dt_s = end_s - tissue_posted_until_s_;  // > dt_s only after skipped real-time ticks
  in.end_time_s = tissue_posted_until_s_ = end_s;
  in.force_N = contact_result_.node_force_N;
  in.wall_pressure_Pa = fluid_outputs_.wall_pressure_Pa;
  in.contact_nodes = contact_result_.contact_nodes;
  in.stiffness_N_m = contact_result_.node_stiffness_N_m;
  in.damping_N_s_m = contact_result_.node_damping_N_s_m;
  if (const std::optional<double> margin = contact_ ? contact_->local_model_margin_m() : std::nullopt) {
    in.T_world_tool = tool_state_.T_world_tool;
    in.local_model_margin_m = *margin;
  }
  ++tissue_stats_.steps_posted;
  if (tissue_thread_)
    tissue_thread_->post(std::move(in));
  else
    tissue_pending_ = step_tissue(in);
}

// One tissue step on its inputs, and the contact's local response after it; touches only the body
// (it runs on the tissue thread when threaded). The wall pressures load the cavity wall as it is at
// the start of the step (see the header).
TissueState Simulation::step_tissue(const TissueInputs& in) {
  Eigen::Matrix3Xd start_m;  // the contact nodes at the start of the step
  if (in.T_world_tool) start_m = tissue_->positions_m()(Eigen::all, in.contact_nodes);
  Eigen::Matrix3Xd force_N = in.force_N;
  if (fluid_wall_from_tissue_)
    force_N(Eigen::all, cavity_.nodes) += fluid::pressure_forces_N(
        in.wall_pressure_Pa, tissue_->positions_m()(Eigen::all, cavity_.nodes), cavity_.mesh.triangles);
  tissue_->set_external_forces(force_N);
  tissue_->set_external_stiffness(in.contact_nodes, in.stiffness_N_m, in.damping_N_s_m);
  tissue_->step(in.dt_s);
  refuse_runaway_step(in);
  TissueState out{in.end_time_s, tissue_->positions_m(), tissue_->velocities_m_s(), {}};
  if (in.T_world_tool) out.contact_response = local_contact_response(in, start_m);
  return out;
}

// A step that put a node further from the body's centroid than twice the body's rest radius has run
// away (no tissue stretches that far; the hysteroscopy wall's unstable explicit load reached 1e115 m
// that way, each step finite): Error naming the node, the step and the bound. The state it left is
// never handed over (the step's caller gets the Error instead).
void Simulation::refuse_runaway_step(const TissueInputs& in) const {
  const Eigen::Matrix3Xd& x = tissue_->positions_m();
  Eigen::Index node = 0;
  const double r = (x.colwise() - x.rowwise().mean()).colwise().norm().maxCoeff(&node);
  if (r <= 2.0 * tissue_rest_radius_m_) return;
  throw Error("tissue step to t = " + std::to_string(in.end_time_s) + " s (dt " + std::to_string(in.dt_s) +
                  " s) put a node " + std::to_string(r) + " m from the body's centroid, over twice its rest radius " +
                  std::to_string(tissue_rest_radius_m_) + " m: the step is unstable and is refused",
              {scene_.file.string(), 0, "components.tissue", static_cast<long>(node)});
}

// penalty_contact.hpp (L1) after a step: the (at most kMaxResponseNodes nearest) surface nodes within
// the margin of the tool's pose the contact was computed at, their normals there, G from the static
// compliance, and λ⁰ from the step's start positions at the nodes it loaded.
collide::LocalContactResponse Simulation::local_contact_response(const TissueInputs& in, const Eigen::Matrix3Xd& start_m) {
  const Eigen::Matrix3Xd& x = tissue_->positions_m();
  std::vector<std::pair<double, int>> near;  // (signed distance, surface node)
  for (const int i : tissue_->surface_nodes()) {
    const double d = collide::signed_distance(tool_->model, *in.T_world_tool, x.col(i), nullptr);
    if (d < in.local_model_margin_m) near.emplace_back(d, i);
  }
  if (static_cast<int>(near.size()) > collide::kMaxResponseNodes) {
    std::nth_element(near.begin(), near.begin() + collide::kMaxResponseNodes, near.end());
    near.resize(collide::kMaxResponseNodes);
    std::sort(near.begin(), near.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
  }
  collide::LocalContactResponse r;
  const int m = static_cast<int>(near.size());
  if (m == 0) return r;
  for (const auto& [d, i] : near) r.nodes.push_back(i);
  const Eigen::MatrixXd C = tissue_->static_compliance_m_N(r.nodes);
  r.normals.resize(3, m);
  r.force_N.setZero(m);
  for (int a = 0; a < m; ++a) {
    const int i = r.nodes[a];
    Eigen::Vector3d n;
    collide::signed_distance(tool_->model, *in.T_world_tool, x.col(i), &n);
    r.normals.col(a) = n;
    const auto q = std::find(in.contact_nodes.begin(), in.contact_nodes.end(), i) - in.contact_nodes.begin();
    if (q == static_cast<long>(in.contact_nodes.size())) continue;
    const double p_start = -collide::signed_distance(tool_->model, *in.T_world_tool, start_m.col(q), nullptr);
    r.force_N(a) = n.dot(in.stiffness_N_m[q] * n) * (p_start - n.dot(x.col(i) - start_m.col(q)));
  }
  r.compliance_m_N.resize(m, m);
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b) r.compliance_m_N(a, b) = r.normals.col(a).dot(C.block<3, 3>(3 * a, 3 * b) * r.normals.col(b));
  return r;
}

// Fluid tick k: hand over the outputs of step k − 1, then post step k with the inputs as they are
// now (see the header). A real-time tick whose step in flight is not done changes nothing.
void Simulation::update_fluid(sim::TimeNs t_ns, double dt_s) {
  if (fluid_thread_ && fluid_thread_->in_flight()) {
    if (fluid_threading_ == Threading::kRealTime && !fluid_thread_->ready()) {
      ++fluid_stats_.skipped_ticks;
      return;
    }
    fluid_pending_ = fluid_thread_->take();
  }
  if (fluid_pending_) {
    take_fluid_outputs(std::move(*fluid_pending_));
    fluid_pending_.reset();
  }
  FluidInputs in;
  const double end_s = sim::ns_to_seconds(t_ns) + dt_s;
  in.dt_s = end_s - fluid_posted_until_s_;  // > dt_s only after skipped real-time ticks
  fluid_posted_until_s_ = end_s;
  in.commands = fluid_commands_;
  if (tool_) in.T_world_tip = tool_state_.T_world_tool;
  if (fluid_wall_from_tissue_) {
    in.wall_m = tissue_visible_.positions_m(Eigen::all, cavity_.nodes);
    in.wall_velocity_m_s = tissue_visible_.velocities_m_s(Eigen::all, cavity_.nodes);
  }
  ++fluid_stats_.steps_posted;
  if (fluid_thread_)
    fluid_thread_->post(std::move(in));
  else
    fluid_pending_ = step_fluid(in);
}

// One fluid step on its inputs; touches only the engine (it runs on the fluid thread when threaded).
FluidOutputs Simulation::step_fluid(const FluidInputs& in) {
  fluid_->set_valves(in.commands.inflow_open, in.commands.outflow_open);
  fluid_->set_pump_pressure_Pa(in.commands.pump_pressure_Pa);
  if (in.T_world_tip) fluid_->set_scope_tip(*in.T_world_tip);
  if (fluid_wall_from_tissue_) fluid_->set_wall(in.wall_m, cavity_.mesh.triangles, in.wall_velocity_m_s);
  FluidOutputs out;
  out.report = fluid_->step(in.dt_s);
  out.time_s = fluid_->time_s();
  out.commands = fluid_->commands();
  out.hydraulics = fluid_->hydraulics();
  out.cavity_volume_m3 = fluid_->cavity_volume_m3();
  out.particle_positions_m = fluid_->particle_positions_m();
  out.particle_blood.resize(out.particle_positions_m.cols());
  for (Eigen::Index i = 0; i < out.particle_positions_m.cols(); ++i)
    out.particle_blood[i] = fluid_->blood_concentration(out.particle_positions_m.col(i));
  out.slice = fluid_->slice(fluid::SliceField::kSpeed, 1, fluid_->grid().ny() / 2);
  if (fluid_wall_from_tissue_) out.wall_pressure_Pa = fluid_->wall_pressures_Pa(in.wall_m, cavity_.mesh.triangles);
  return out;
}

// The main loop's side of the hand-over: the outputs become visible and load the wall.
void Simulation::take_fluid_outputs(FluidOutputs out) {
  fluid_outputs_ = std::move(out);
  ++fluid_stats_.steps_taken;
}

std::uint64_t Simulation::state_hash() const {
  sim::StateHasher h;
  h.add(static_cast<std::int64_t>(now_ns()));
  if (tissue_) {
    if (tissue_thread_ && tissue_thread_->in_flight())
      throw Error("state_hash while a tissue step is in flight (wait_tissue() first)", {"", 0, "state_hash", -1});
    h.add(tissue_visible_.time_s);
    h.add(tissue_visible_.positions_m);
    h.add(tissue_visible_.velocities_m_s);
    h.add(tissue_pending_ ? 1 : 0);
    if (tissue_pending_) {
      h.add(tissue_pending_->positions_m);
      h.add(tissue_pending_->velocities_m_s);
    }
  }
  h.add(tool_state_.T_world_tool.matrix());
  h.add(tool_state_.velocity_world_m_s);
  h.add(contact_result_.node_force_N);
  h.add(contact_result_.force_on_tool_world_N);
  if (contact_) contact_->hash(h);
  if (fluid_) {
    h.add(fluid_outputs_.time_s);
    h.add(fluid_outputs_.hydraulics.cavity_pressure_Pa);
    h.add(fluid_outputs_.particle_positions_m);
    h.add(fluid_outputs_.wall_pressure_Pa);
  }
  return h.digest();
}

}  // namespace tessera::world
