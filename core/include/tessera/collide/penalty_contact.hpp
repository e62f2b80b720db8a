// Node-based penalty contact between a rigid tool and a deformable body's surface nodes.
//
// For every surface node x_i inside the tool (signed distance d_i < 0) the tool pushes it out along
// the surface normal n_i with a spring-damper of the penetration depth p_i = −d_i:
//     f_i = max(0, k p_i − c (v_i − v_tool(x_i)) · n_i) n_i               (no adhesion)
// and the tool receives the reaction F = −Σ f_i and torque τ = Σ (x_i − o) × (−f_i) about its
// origin o. This is the classic penalty method (e.g. Teschner et al. 2005, "Collision detection for
// deformable objects", §contact response); its stiffness k is per node, so the contact stiffness
// seen by the tool grows with the number of nodes in contact (refine the surface to converge it).
// Its linearisation per contact node, K_i = −∂f_i/∂x_i = k n_i n_iᵀ and D_i = −∂f_i/∂ẋ_i = c n_i n_iᵀ,
// is what an implicit tissue step needs to stay stable at a stiff k (DeformableBody::
// set_external_stiffness); the curvature term k p_i ∂n_i/∂x_i, smaller by p_i / (tool radius), is left
// out (it is not positive definite and would only matter at penetrations comparable to the radius).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "tessera/collide/tool.hpp"

namespace tessera::collide {

struct PenaltyContactModel {
  double stiffness_N_m = 500.0;    // k, per node
  double damping_N_s_m = 0.5;      // c, per node
};

struct ContactResult {
  Eigen::Matrix3Xd node_force_N;                            // 3 × num_nodes, zero off contact
  Eigen::Vector3d force_on_tool_world_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque_on_tool_world_Nm = Eigen::Vector3d::Zero();  // about the tool origin
  int num_contacts = 0;
  double max_penetration_m = 0.0;
  // Linearisation at the nodes that carry a force (order of surface_nodes).
  std::vector<int> contact_nodes;
  std::vector<Eigen::Matrix3d> node_stiffness_N_m, node_damping_N_s_m;
  // Warnings (contact_checks.hpp), filled by the caller that can see them: surface nodes the tool
  // passed over in this update, and a tool inside the tissue that no surface node touches.
  int tunnelled_nodes = 0;
  bool tool_inside_tissue = false;

  // No contact on a body of num_nodes nodes (keeps the vectors' capacity for the next update).
  void reset(int num_nodes);
};

// Evaluates the contact for the listed surface nodes; `out` is resized to the node count.
void compute_penalty_contact(const PenaltyContactModel& model, const ToolModel& tool, const ToolState& tool_state,
                             const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xd& velocities_m_s,
                             const std::vector<int>& surface_nodes, ContactResult* out);

}  // namespace tessera::collide
