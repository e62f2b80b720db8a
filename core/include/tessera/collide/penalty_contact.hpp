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
//
// Local model between tissue updates (multirate haptics, Çavuşoğlu & Tendick 2000, "Multirate
// simulation for high fidelity haptic interaction with deformable objects in virtual environments",
// ICRA: the slow full model updates a low-order linear model of the contact region that runs at the
// haptic rate). A tissue state x⁰ arrives every few haptic ticks; against it alone the tool, moving on,
// sinks into a surface that does not yield and feels the penalty's k instead of the tissue. So with
// the state comes the response of the surface nodes a near the tool (LocalContactResponse, derived
// here): with C the tissue's static compliance at rest (DeformableBody::static_compliance_m_N) and
// the contact forces along fixed normals n_a (the tool's at T⁰, the pose the state was computed
// for), a change of the normal forces from λ⁰ to λ moves the nodes along their normals by
//     s = G (λ − λ⁰),   G_ab = n_aᵀ C_ab n_b   [m/N]                                        (L1)
// (quasi-static: the block's slow modes relax in ~10 ms, short against a press; the step's own
// response h² S⁻¹ tracked a 1 kHz-tissue reference worse in a prototype, RMS 0.010 against 0.004 N at
// a 20 Hz tissue). The penalty against that predicted surface, p_a the penetration at x⁰ for the
// tool's current pose and v_a·n_a the normal relative velocity there, is
//     λ_a = max(0, k (p_a − s_a) − c v_a·n_a)                                              (L2)
// and on the active set A (λ_a > 0), with Λ = diag(k on A, 0 off A) and α_a = k p_a − c v_a·n_a on A,
// 0 off A, (L1)–(L2) are the small linear system
//     (I + G Λ) s = G (α − λ⁰),   λ = α − Λ s                                                (L3)
// solved by Eigen's LU, the active set updated until it no longer changes (at most kActiveSetPasses
// passes; then λ is clamped at 0). I + GΛ is invertible for any k (G ≥ 0, Λ ≥ 0), so a stiff penalty
// stays finite: the force tends to the tissue's own, 1/G per node. λ⁰ is the elastic force the
// implicit step applied at its end, λ⁰_a = k_a (p_a(x, T⁰) − n_a·(x⁰_a − x_a)) from its start x and
// linearisation k_a = n_aᵀ K_a n_a (0 at nodes it did not load): what x⁰ carries. In a slow press it
// equals the penalty against x⁰, so the force is continuous at hand-overs; a node that the step left
// unloaded and that sprang into the tool (a long step) carries nothing and yields, where the penalty
// against x⁰ would push with k times its depth. The damping part is left out: a transient (a tool
// jump) would otherwise read as a held load that the quasi-static (L1) springs back from. Only the
// tool's wrench uses the prediction: the node forces and linearisation handed to the tissue stay the
// penalty against x⁰, which the implicit step resolves itself. Hand-written because it is a few lines
// of dense algebra on ≤ tens of nodes (Eigen does the LU); no library offers the model.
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

// The response of the surface nodes near the tool that a tissue state carries (L1).
struct LocalContactResponse {
  std::vector<int> nodes;          // tissue nodes a
  Eigen::Matrix3Xd normals;        // n_a at T⁰, the tool pose the state was computed for (unit), 3 × m
  Eigen::MatrixXd compliance_m_N;  // G, m × m
  Eigen::VectorXd force_N;         // λ⁰
};

// Most surface nodes a response covers (the nearest ones, by distance to the tool at T⁰); further
// nodes keep the penalty against the state. Bounds the haptic tick's dense algebra.
constexpr int kMaxResponseNodes = 24;
// Most active-set passes of (L3) per haptic tick.
constexpr int kActiveSetPasses = 8;

// Evaluates the contact for the listed surface nodes; `out` is resized to the node count.
void compute_penalty_contact(const PenaltyContactModel& model, const ToolModel& tool, const ToolState& tool_state,
                             const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xd& velocities_m_s,
                             const std::vector<int>& surface_nodes, ContactResult* out);

// The local model (L3): replaces the tool's side of `out` (force, torque, contact count, depth), which
// compute_penalty_contact filled for the same positions, by the penalty against the surface the
// response predicts at the response's nodes (elsewhere the penalty against `positions_m` stays).
void predict_tool_wrench(const PenaltyContactModel& model, const ToolModel& tool, const ToolState& tool_state,
                         const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xd& velocities_m_s,
                         const LocalContactResponse& response, ContactResult* out);

}  // namespace tessera::collide
