#include "tessera/collide/penalty_contact.hpp"

#include <Eigen/LU>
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

void predict_tool_wrench(const PenaltyContactModel& model, const ToolModel& tool, const ToolState& tool_state,
                         const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xd& velocities_m_s,
                         const LocalContactResponse& response, ContactResult* out) {
  const int m = static_cast<int>(response.nodes.size());
  if (m == 0) return;
  const double k = model.stiffness_N_m;
  const Eigen::MatrixXd& G = response.compliance_m_N;
  const Eigen::Vector3d origin = tool_state.T_world_tool.translation();
  Eigen::VectorXd alpha(m), penetration(m);
  const Eigen::VectorXd& lambda0 = response.force_N;
  Eigen::Matrix3Xd n_now(3, m);
  std::vector<bool> active(m);
  for (int a = 0; a < m; ++a) {
    const int i = response.nodes[a];
    const Eigen::Vector3d x = positions_m.col(i);
    Eigen::Vector3d n;
    penetration(a) = -signed_distance(tool, tool_state.T_world_tool, x, &n);
    n_now.col(a) = n;
    alpha(a) = k * penetration(a) - model.damping_N_s_m * (velocities_m_s.col(i) - point_velocity(tool_state, x)).dot(response.normals.col(a));
    active[a] = alpha(a) > 0.0;
    if (penetration(a) > 0.0) --out->num_contacts;  // counted again below at its predicted depth
  }
  // The tool's side anew: the penalty against x⁰ at the nodes the response does not cover, then (L3).
  out->force_on_tool_world_N.setZero();
  out->torque_on_tool_world_Nm.setZero();
  out->max_penetration_m = 0.0;
  for (const int i : out->contact_nodes) {
    if (std::find(response.nodes.begin(), response.nodes.end(), i) != response.nodes.end()) continue;
    const Eigen::Vector3d f = out->node_force_N.col(i);
    out->force_on_tool_world_N -= f;
    out->torque_on_tool_world_Nm += (positions_m.col(i) - origin).cross(-f);
    out->max_penetration_m = std::max(out->max_penetration_m, -signed_distance(tool, tool_state.T_world_tool, positions_m.col(i), nullptr));
  }
  // (L3) with the active-set update.
  Eigen::VectorXd s = Eigen::VectorXd::Zero(m), rhs(m);
  Eigen::MatrixXd A(m, m);
  for (int pass = 0; pass < kActiveSetPasses; ++pass) {
    A.setIdentity();
    for (int a = 0; a < m; ++a) {
      rhs(a) = (active[a] ? alpha(a) : 0.0) - lambda0(a);
      if (active[a]) A.col(a) += k * G.col(a);
    }
    s = A.partialPivLu().solve(G * rhs);
    bool changed = false;
    for (int a = 0; a < m; ++a) {
      const bool now = alpha(a) - k * s(a) > 0.0;
      changed |= now != active[a];
      active[a] = now;
    }
    if (!changed) break;
  }
  for (int a = 0; a < m; ++a) {
    const double predicted = penetration(a) - s(a);
    const double lambda = active[a] ? std::max(0.0, alpha(a) - k * s(a)) : 0.0;
    const Eigen::Vector3d f = lambda * n_now.col(a);
    const Eigen::Vector3d x = positions_m.col(response.nodes[a]) + s(a) * response.normals.col(a);
    out->force_on_tool_world_N -= f;
    out->torque_on_tool_world_Nm += (x - origin).cross(-f);
    if (predicted > 0.0) {
      ++out->num_contacts;
      out->max_penetration_m = std::max(out->max_penetration_m, predicted);
    }
  }
}

}  // namespace tessera::collide
