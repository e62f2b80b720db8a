// Penalty response for the spatial hash's vertex-in-tet contacts (hysteroscopy framework paper,
// "A Flexible Framework for Highly-Modular Surgical Simulation Systems", §4.3): a vertex p at depth d
// along direction n inside a tet (x0..x3) with barycentrics λ gets
//     f = max(0, k d − c (v_p − v_tet(p)) · n) n,     v_tet(p) = Σ λ_k v_k   (no adhesion),
// and the tet's nodes get −λ_k f. Since p = Σ λ_k x_k and Σ λ_k = 1, the pair exerts no net force
// and no net moment: momentum and angular momentum are conserved.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "tessera/collide/spatial_hash.hpp"

namespace tessera::collide {

struct VertexTetPenaltyModel {
  double stiffness_N_m = 500.0;   // k
  double damping_N_s_m = 0.0;     // c
};

// Adds the contact forces to forces_N (one 3 × num_nodes matrix per object, resized and zeroed
// here); positions and velocities are per object in the order detect() saw them.
void compute_vertex_tet_penalty(const VertexTetPenaltyModel& model, const std::vector<VertexTetContact>& contacts,
                                const std::vector<const Eigen::Matrix3Xd*>& positions_m,
                                const std::vector<const Eigen::Matrix3Xd*>& velocities_m_s,
                                const std::vector<const CollisionTopology*>& objects,
                                std::vector<Eigen::Matrix3Xd>* forces_N);

}  // namespace tessera::collide
