#include "tessera/world/registry.hpp"

#include <cmath>
#include <optional>

#include "tessera/collide/contact_checks.hpp"
#include "tessera/collide/friction.hpp"
#include "tessera/collide/penalty_contact.hpp"
#include "tessera/collide/surface_bvh.hpp"
#include "tessera/collide/surface_penalty.hpp"
#include "tessera/fluid/factory.hpp"
#include "tessera/render/scope_view.hpp"
#include "tessera/tissue/factory.hpp"
#include "tessera/world/simulation.hpp"

namespace tessera::world {

std::vector<std::string> Registry::types(const std::string& slot) const {
  std::vector<std::string> out;
  const auto it = entries_.find(slot);
  if (it != entries_.end())
    for (const auto& [type, factory] : it->second) out.push_back(type);
  return out;
}

int Registry::constructed(const std::string& type) const {
  const auto it = constructed_.find(type);
  return it == constructed_.end() ? 0 : it->second;
}

const std::any& Registry::find(const scene::ComponentSpec& spec) const {
  const auto slot = entries_.find(spec.slot);
  if (slot != entries_.end()) {
    const auto type = slot->second.find(spec.type);
    if (type != slot->second.end()) return type->second;
  }
  std::string known;
  for (const auto& t : types(spec.slot)) known += (known.empty() ? "" : ", ") + t;
  spec.params.fail("type", "unknown " + spec.slot + " type '" + spec.type + "' (known: " +
                               (known.empty() ? "none in this build" : known) + ")");
}

namespace {

// sphere_tool / capsule_tool: {radius_m, length_m (capsule), initial_position_m, initial_rpy_rad}.
ToolSetup make_tool(const scene::Params& p, bool capsule) {
  ToolSetup t;
  t.model.name = p.text("frame_id", "tool");
  t.model.radius_m = p.number("radius_m", scene::Range::positive());
  t.model.length_m = capsule ? p.number("length_m", scene::Range::positive()) : 0.0;
  const Eigen::Vector3d xyz = p.vec3("initial_position_m", Eigen::Vector3d::Zero());
  const Eigen::Vector3d rpy = p.vec3("initial_rpy_rad", Eigen::Vector3d::Zero());
  // REP-103 fixed-axis roll–pitch–yaw: R = Rz(yaw) Ry(pitch) Rx(roll).
  t.T_world_tool_initial.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                                     Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                                     Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                                        .toRotationMatrix();
  t.T_world_tool_initial.translation() = xyz;
  return t;
}

// The warnings of contact_checks.hpp: surface nodes the tool passed over since its previous pose
// (when there is one), and a tool inside the tissue that touches nothing.
void run_contact_checks(const collide::ToolModel& tool, const Eigen::Isometry3d* T_world_tool_previous,
                        const collide::ToolState& state, const TissueView& tissue, collide::ContactResult* out) {
  const tissue::DeformableBody& body = tissue.body;
  const Eigen::Matrix3Xd& x = tissue.state.positions_m;
  if (T_world_tool_previous)
    out->tunnelled_nodes = collide::count_tunnelled_nodes(tool, *T_world_tool_previous, state.T_world_tool, x, body.surface_nodes());
  const Eigen::Vector3d o = state.T_world_tool.translation();
  if (out->num_contacts == 0) {
    const Eigen::Matrix3Xd s = x(Eigen::all, body.surface_nodes());
    const bool in_box = (o.array() >= s.rowwise().minCoeff().array()).all() && (o.array() <= s.rowwise().maxCoeff().array()).all();
    out->tool_inside_tissue = in_box && collide::inside_closed_surface(o, x, body.surface_triangles(), body.surface_nodes());
  }
}

// surface_penalty: the triangle penalty (surface_penalty.hpp) against the surface triangles the tool
// overlaps, found in an FCL hierarchy (surface_bvh.hpp) refitted whenever a new tissue state has been
// handed over; the same warnings as node_penalty. No friction.
class SurfacePenaltyContact final : public ContactModel {
 public:
  SurfacePenaltyContact(collide::PenaltyContactModel model, const tissue::DeformableBody& body)
      : model_(model),
        adjacency_(node_triangles(body), static_cast<int>(body.positions_m().cols())),
        bvh_(body.rest_mesh().positions_m, adjacency_.triangles()) {
    no_friction_.setZero(body.positions_m().cols());
    reset();
  }

  void update(const collide::ToolModel& tool, const collide::ToolState& state, const TissueView& tissue, double,
              collide::ContactResult* out) override {
    if (tissue.state.time_s != bvh_time_s_) {
      bvh_.refit(tissue.state.positions_m);
      bvh_time_s_ = tissue.state.time_s;
    }
    bvh_.contacts(tool, state.T_world_tool, bvh_.num_triangles(), &hits_);
    candidates_.clear();
    for (const auto& h : hits_) candidates_.push_back(h.triangle);
    std::sort(candidates_.begin(), candidates_.end());
    candidates_.erase(std::unique(candidates_.begin(), candidates_.end()), candidates_.end());
    collide::compute_surface_penalty_contact(model_, tool, state, tissue.state.positions_m, tissue.state.velocities_m_s,
                                             adjacency_, candidates_, out);
    run_contact_checks(tool, has_previous_ ? &T_world_tool_previous_ : nullptr, state, tissue, out);
    T_world_tool_previous_ = state.T_world_tool;
    has_previous_ = true;
  }

  void reset() override {
    has_previous_ = false;
    T_world_tool_previous_ = Eigen::Isometry3d::Identity();
    bvh_time_s_ = -1.0;
  }

  void hash(sim::StateHasher& h) const override {
    h.add(has_previous_ ? 1 : 0);
    h.add(T_world_tool_previous_.matrix());
  }

  const Eigen::VectorXd& friction_work_density_J_m2() const override { return no_friction_; }
  std::optional<double> local_model_margin_m() const override { return std::nullopt; }  // none (yet) for triangles

 private:
  // The surface triangles over tissue node indices (the body's index surface_nodes()).
  static Eigen::Matrix3Xi node_triangles(const tissue::DeformableBody& body) {
    Eigen::Matrix3Xi t = body.surface_triangles();
    for (int j = 0; j < t.cols(); ++j)
      for (int k = 0; k < 3; ++k) t(k, j) = body.surface_nodes()[t(k, j)];
    return t;
  }

  collide::PenaltyContactModel model_;
  collide::SurfaceAdjacency adjacency_;
  collide::SurfaceBvh bvh_;
  double bvh_time_s_ = -1.0;  // tissue time of the positions the hierarchy is fitted to
  std::vector<collide::SurfaceContact> hits_;
  std::vector<int> candidates_;
  bool has_previous_ = false;
  Eigen::Isometry3d T_world_tool_previous_ = Eigen::Isometry3d::Identity();
  Eigen::VectorXd no_friction_;  // Ω_f = 0 at every node
};

// node_penalty: the penalty normal force (penalty_contact.hpp), optionally Coulomb friction on top
// (friction.hpp: slip increment Δg_i = Δx_i − v_tool(x_i) dt of the tissue node against the tool, Δx_i
// its displacement since the last contact update (zero between two tissue steps: ẋ_i dt would count a
// main step's motion at each haptic tick and lag the stick force by half a period, which drove a
// sustained shear oscillation of the block),
// normal force N_i = the penalty force, lumped area A_i = ⅓ Σ of the rest surface triangles at i),
// and the tunnelling and tool-inside checks (contact_checks.hpp). A sticking node's linearisation
// gains the tangential stiffness k_T (I − n nᵀ), so a stiff stick stays stable in the implicit step.
// With the local model (local_model, on by default without friction; penalty_contact.hpp (L1)–(L3))
// the tool's force is the penalty against the surface the state's response predicts. It is refused
// with friction, whose stick-slip state follows the normal loads of the penalty against the state:
// the tool would read a normal force other than the one its friction comes from.
class NodePenaltyContact final : public ContactModel {
 public:
  NodePenaltyContact(collide::PenaltyContactModel model, std::optional<collide::CoulombFrictionModel> friction,
                     std::optional<double> local_model_margin_m, const tissue::DeformableBody& body)
      : model_(model), friction_(friction), local_model_margin_m_(local_model_margin_m) {
    const int n = static_cast<int>(body.positions_m().cols());
    area_m2_.setZero(n);
    const auto& nodes = body.surface_nodes();
    const auto& tris = body.surface_triangles();
    const Eigen::Matrix3Xd& X = body.rest_mesh().positions_m;
    for (int t = 0; t < tris.cols(); ++t) {
      const int a = nodes[tris(0, t)], b = nodes[tris(1, t)], c = nodes[tris(2, t)];
      const double area = 0.5 * (X.col(b) - X.col(a)).cross(X.col(c) - X.col(a)).norm();
      for (const int i : {a, b, c}) area_m2_[i] += area / 3.0;
    }
    reset();
  }

  void update(const collide::ToolModel& tool, const collide::ToolState& state, const TissueView& tissue, double dt_s,
              collide::ContactResult* out) override {
    const tissue::DeformableBody& body = tissue.body;
    const Eigen::Matrix3Xd& x = tissue.state.positions_m;
    collide::compute_penalty_contact(model_, tool, state, x, tissue.state.velocities_m_s, body.surface_nodes(), out);
    if (local_model_margin_m_)
      collide::predict_tool_wrench(model_, tool, state, x, tissue.state.velocities_m_s, tissue.state.contact_response, out);
    if (friction_) apply_friction(state, x, dt_s, out);
    positions_previous_m_ = x;
    run_contact_checks(tool, has_previous_ ? &T_world_tool_previous_ : nullptr, state, tissue, out);
    T_world_tool_previous_ = state.T_world_tool;
    has_previous_ = true;
  }

  void reset() override {
    friction_state_ = collide::make_friction_state(static_cast<int>(area_m2_.size()));
    has_previous_ = false;
    T_world_tool_previous_ = Eigen::Isometry3d::Identity();
    positions_previous_m_.resize(3, 0);
  }

  void hash(sim::StateHasher& h) const override {
    h.add(friction_state_.tangential_force_N);
    h.add(friction_state_.work_density_J_m2);
    h.add(has_previous_ ? 1 : 0);
    h.add(T_world_tool_previous_.matrix());
    h.add(positions_previous_m_);
  }

  const Eigen::VectorXd& friction_work_density_J_m2() const override { return friction_state_.work_density_J_m2; }
  std::optional<double> local_model_margin_m() const override { return local_model_margin_m_; }

 private:
  void apply_friction(const collide::ToolState& state, const Eigen::Matrix3Xd& x, double dt_s, collide::ContactResult* out) {
    const int n = static_cast<int>(x.cols());
    normal_.setZero(3, n);
    normal_force_N_.setZero(n);
    slip_m_.setZero(3, n);
    for (const int i : out->contact_nodes) {
      const double N = out->node_force_N.col(i).norm();
      normal_.col(i) = out->node_force_N.col(i) / N;
      normal_force_N_[i] = N;
      const Eigen::Vector3d moved = has_previous_ ? Eigen::Vector3d(x.col(i) - positions_previous_m_.col(i)) : Eigen::Vector3d::Zero();
      slip_m_.col(i) = moved - collide::point_velocity(state, x.col(i)) * dt_s;
    }
    collide::step_coulomb_friction(*friction_, normal_, normal_force_N_, slip_m_, area_m2_, &friction_state_);
    const Eigen::Vector3d o = state.T_world_tool.translation();
    for (std::size_t k = 0; k < out->contact_nodes.size(); ++k) {
      const int i = out->contact_nodes[k];
      const Eigen::Vector3d t = friction_state_.tangential_force_N.col(i);
      out->node_force_N.col(i) += t;
      out->force_on_tool_world_N -= t;
      out->torque_on_tool_world_Nm += (x.col(i) - o).cross(-t);
      if (!friction_state_.slipping[i])
        out->node_stiffness_N_m[k] += friction_->tangential_stiffness_N_m *
                                      (Eigen::Matrix3d::Identity() - normal_.col(i) * normal_.col(i).transpose());
    }
  }

  collide::PenaltyContactModel model_;
  std::optional<collide::CoulombFrictionModel> friction_;
  std::optional<double> local_model_margin_m_;
  Eigen::VectorXd area_m2_;  // lumped rest surface area per node (zero off the surface)
  collide::FrictionState friction_state_;
  bool has_previous_ = false;
  Eigen::Isometry3d T_world_tool_previous_ = Eigen::Isometry3d::Identity();
  Eigen::Matrix3Xd positions_previous_m_;  // tissue nodes at the last update
  Eigen::Matrix3Xd normal_, slip_m_;  // per-update buffers
  Eigen::VectorXd normal_force_N_;
};

}  // namespace

Registry builtin_registry() {
  Registry r;
  for (const auto& type : tissue::tissue_types())
    r.add<tissue::DeformableBody>("tissue", type, [type](const scene::Params& p, const BuildContext&) {
      return tissue::make_tissue(type, p);
    });
  r.add<ToolSetup>("tool", "sphere_tool", [](const scene::Params& p, const BuildContext&) {
    return std::make_unique<ToolSetup>(make_tool(p, false));
  });
  r.add<ToolSetup>("tool", "capsule_tool", [](const scene::Params& p, const BuildContext&) {
    return std::make_unique<ToolSetup>(make_tool(p, true));
  });
  r.add<ContactModel>("contact", "node_penalty", [](const scene::Params& p, const BuildContext& c) {
    if (!c.tissue || !c.tool) p.fail("type", "node_penalty contact needs both a tissue and a tool component");
    collide::PenaltyContactModel m;
    m.stiffness_N_m = p.number("stiffness_N_m", scene::Range::positive());
    m.damping_N_s_m = p.number("damping_N_s_m", 0.0, scene::Range::non_negative());
    std::optional<collide::CoulombFrictionModel> friction;
    const double mu = p.number("friction_coefficient", 0.0, scene::Range::non_negative());
    const double k_t = p.number("tangential_stiffness_N_m", m.stiffness_N_m, scene::Range::positive());
    if (mu > 0.0) friction = collide::CoulombFrictionModel{mu, k_t};
    // The local model between tissue updates: on by default without friction (both shipped scenes
    // step the tissue 2 to 10 haptic ticks apart, and it also tracks a 1 kHz-tissue reference better
    // at 500 Hz; test/world/haptic_local_model_test.cpp).
    const bool local_model = p.boolean("local_model", !friction);
    if (local_model && friction) p.fail("local_model", "the local model is not available with friction_coefficient > 0");
    const double margin = p.number("local_model_margin_m", 0.001, scene::Range::positive());
    return std::make_unique<NodePenaltyContact>(m, friction, local_model ? std::optional<double>(margin) : std::nullopt,
                                                *c.tissue);
  });
  r.add<ContactModel>("contact", "surface_penalty", [](const scene::Params& p, const BuildContext& c) {
    if (!c.tissue || !c.tool) p.fail("type", "surface_penalty contact needs both a tissue and a tool component");
    collide::PenaltyContactModel m;
    m.stiffness_N_m = p.number("stiffness_N_m", scene::Range::positive());
    m.damping_N_s_m = p.number("damping_N_s_m", 0.0, scene::Range::non_negative());
    return std::make_unique<SurfacePenaltyContact>(m, *c.tissue);
  });
  r.add<fluid::DistensionFluid>("fluid", "stable_fluids", [](const scene::Params& p, const BuildContext&) {
    return fluid::make_fluid("stable_fluids", p);
  });
  // scope_camera: the tool tip's view (tool +z = optical axis) of the tissue surface, render::ScopeView.
  r.add<render::ScopeView>("renderer", "scope_camera", [](const scene::Params& p, const BuildContext& c) {
    if (!c.tissue || !c.tool) p.fail("type", "scope_camera needs a tissue and a tool component before it");
    render::ScopeViewSpec s;
    s.camera = render::CameraModel::from_horizontal_fov(p.integer("width_px", 320, scene::Range::closed(16, 4096)),
                                                        p.integer("height_px", 240, scene::Range::closed(16, 4096)),
                                                        p.number("hfov_deg", 100.0, scene::Range::closed(10, 170)) * M_PI / 180);
    s.near_m = p.number("near_m", s.near_m, scene::Range::positive());
    s.far_m = p.number("far_m", s.far_m, scene::Range::positive());
    if (!(s.far_m > s.near_m)) p.fail("far_m", "far_m must exceed near_m");
    s.sensor.defocus_sigma_px = p.number("defocus_sigma_px", 0.0, scene::Range::closed(0, 20));
    s.sensor.noise_sd_levels = p.number("noise_sd_levels", 0.0, scene::Range::closed(0, 255));
    s.sensor.seed = static_cast<std::uint64_t>(p.integer("seed", 1, scene::Range::non_negative()));
    return std::make_unique<render::ScopeView>(c.tissue->surface_triangles(), c.tissue->surface_nodes(),
                                               c.tissue->positions_m(), s);
  });
  return r;
}

}  // namespace tessera::world
