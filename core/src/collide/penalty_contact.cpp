#include "tessera/collide/penalty_contact.hpp"

#include <algorithm>

namespace tessera::collide {

void ContactResult::reset(int num_nodes) {
  node_force_N.setZero(3, num_nodes);
  force_on_tool_world_N.setZero();
  torque_on_tool_world_Nm.setZero();
  num_contacts = 0;
  max_penetration_m = 0.0;
  contact_nodes.clear();
  node_stiffness_N_m.clear();
  node_damping_N_s_m.clear();
  tunnelled_nodes = 0;
  tool_inside_tissue = false;
}

void compute_penalty_contact(const PenaltyContactModel& model, const ToolModel& tool, const ToolState& tool_state,
                             const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xd& velocities_m_s,
                             const std::vector<int>& surface_nodes, ContactResult* out) {
  out->reset(static_cast<int>(positions_m.cols()));
  const Eigen::Vector3d origin = tool_state.T_world_tool.translation();
  for (const int i : surface_nodes) {
    const Eigen::Vector3d x = positions_m.col(i);
    Eigen::Vector3d n;
    const double d = signed_distance(tool, tool_state.T_world_tool, x, &n);
    if (d >= 0.0) continue;
    const double penetration = -d;
    const double v_rel_n = (velocities_m_s.col(i) - point_velocity(tool_state, x)).dot(n);
    const double magnitude = std::max(0.0, model.stiffness_N_m * penetration - model.damping_N_s_m * v_rel_n);
    const Eigen::Vector3d f = magnitude * n;
    if (magnitude > 0.0) {  // the clamp (no adhesion) has zero derivative
      const Eigen::Matrix3d nn = n * n.transpose();
      out->contact_nodes.push_back(i);
      out->node_stiffness_N_m.push_back(model.stiffness_N_m * nn);
      out->node_damping_N_s_m.push_back(model.damping_N_s_m * nn);
    }
    out->node_force_N.col(i) = f;
    out->force_on_tool_world_N -= f;
    out->torque_on_tool_world_Nm += (x - origin).cross(-f);
    ++out->num_contacts;
    out->max_penetration_m = std::max(out->max_penetration_m, penetration);
  }
}

}  // namespace tessera::collide
