#include "tessera/world/registry.hpp"

#include <cmath>

#include "tessera/collide/penalty_contact.hpp"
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

class NodePenaltyContact final : public ContactModel {
 public:
  explicit NodePenaltyContact(collide::PenaltyContactModel model) : model_(model) {}
  void compute(const collide::ToolModel& tool, const collide::ToolState& state, const tissue::DeformableBody& body,
               collide::ContactResult* out) const override {
    collide::compute_penalty_contact(model_, tool, state, body.positions_m(), body.velocities_m_s(),
                                     body.surface_nodes(), out);
  }

 private:
  collide::PenaltyContactModel model_;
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
    return std::make_unique<NodePenaltyContact>(m);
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
