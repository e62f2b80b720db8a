// Coulomb friction with stick/slip at contact nodes and the friction-work density output.
//
// Per contact node i, with unit normal n_i, normal force N_i ≥ 0 (from the penalty or projection
// response), tangential slip increment Δg_i (relative displacement of tissue against tool over the
// step, projected on the tangent plane) and lumped surface area A_i, the tangential force follows the
// return mapping of the penalty-regularised Coulomb law ("Computer Prediction of Friction in Balloon
// Angioplasty and Stent Implantation", §2.2, after Laursen–Simo):
//     t_trial = P_n t_old − k_T Δg,    stick if ‖t_trial‖ ≤ μ N:  t = t_trial,
//                                      slip otherwise:           t = μ N t_trial / ‖t_trial‖,
// and the friction-work density (same paper, eqs. 1–2, incremental form)
//     Ω_f,i ← Ω_f,i + ‖t‖ ‖Δg_slip‖ / A_i,    Δg_slip = (‖t_trial‖ − μ N) / k_T  (slip steps only),
// which is ∫ τ_f · v dt per unit area: in steady sliding Δg_slip = ‖Δg‖, and the elastic stick
// displacement (recoverable) is not counted. Model (μ, k_T) and state (t, Ω_f) are separate types.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace tessera::collide {

struct CoulombFrictionModel {
  double friction_coefficient = 0.1;         // μ [-]
  double tangential_stiffness_N_m = 1.0e4;   // k_T per node [N/m]: stick compliance
};

struct FrictionState {
  Eigen::Matrix3Xd tangential_force_N;   // t on the tissue node (world), 3 × num_nodes
  Eigen::VectorXd work_density_J_m2;     // Ω_f per node, accumulated
  std::vector<char> slipping;            // last step's branch per node
};

// Sizes `state` for num_nodes nodes, all zero.
FrictionState make_friction_state(int num_nodes);

// One step. Columns/entries are per node; a node with N_i = 0 is out of contact and its stored
// tangential force is released. Non-finite input, N < 0, A ≤ 0 at a node in contact, or sizes that
// differ from the state are a tessera::Error naming the field and node.
void step_coulomb_friction(const CoulombFrictionModel& model, const Eigen::Matrix3Xd& normal,
                           const Eigen::VectorXd& normal_force_N, const Eigen::Matrix3Xd& slip_increment_m,
                           const Eigen::VectorXd& area_m2, FrictionState* state);

}  // namespace tessera::collide
