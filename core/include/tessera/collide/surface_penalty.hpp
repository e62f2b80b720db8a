// Triangle penalty contact between a rigid tool and a deformable body's surface triangles.
//
// The node penalty (penalty_contact.hpp) pushes only the surface nodes that are inside the tool, so a
// tool about as wide as the node spacing sinks between nodes when it slides and meets the next row
// from the side. Here the tool pushes the surface where it is closest to the tool's core (the sphere
// centre, or the capsule's axis segment): at each local minimum over the surface of the distance
// d(q) = |q − s(q)| from a surface point q to its nearest core point s, with penetration p = r − d > 0,
// the surface is pushed along n = (q − s) / d with the spring-damper of the node penalty
//     f = max(0, k p − c (v_q − v_tool(q)) · n) n,      v_q = Σ_a w_a v_a,
// shared by the triangle's nodes with the barycentric weights w_a of q (f_a = w_a f); the tool takes
// −f at q. The local minima are found per triangle from the closest point of each triangle (Ericson,
// "Real-Time Collision Detection" 2005, §5.1.5): a point inside a triangle is one; a point on an edge
// (a corner) is one only if every triangle around that edge (corner) has its closest point there too,
// otherwise it is the flank of a neighbour's minimum and would count the same contact twice. On a flat
// face the contact is then one point whatever the tool's position over the mesh, so the force of a
// tool sliding at constant depth is constant (the node penalty's is not). Like a single node, k is
// per contact point, and a conforming contact (the tissue wrapped around the tool) has several.
//
// Linearisation for the implicit tissue step (DeformableBody::set_external_stiffness): the exact
// blocks are K_ab = −∂f_a/∂x_b = w_a w_b k n nᵀ (and D_ab = w_a w_b c n nᵀ, exact), leaving out the
// terms of the turning normal and of the moving weights, which vanish with p (relative sizes p / d and
// p d / (w_a w_b L²), L the triangle's size; not positive definite). The tissue interface takes one
// block per node, so they are lumped by rows: K_a = Σ_b K_ab = w_a k n nᵀ. That is exact for the
// triangle's rigid translation (Σ_ab K_ab = k n nᵀ) and stiffer otherwise (diag(w) − w wᵀ ⪰ 0), so
// the step stays at least as stable as with the exact blocks.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "tessera/collide/penalty_contact.hpp"
#include "tessera/collide/tool.hpp"

namespace tessera::collide {

// The surface's adjacency, from its triangles (node indices): how many triangles share each edge and
// each corner, so a contact on an edge or corner can be told from a neighbour's flank.
class SurfaceAdjacency {
 public:
  SurfaceAdjacency(const Eigen::Matrix3Xi& triangles, int num_nodes);
  const Eigen::Matrix3Xi& triangles() const { return triangles_; }
  int edge_valence(int a, int b) const;  // triangles sharing edge (a, b)
  int corner_valence(int a) const { return corner_valence_[a]; }

 private:
  Eigen::Matrix3Xi triangles_;
  std::vector<int> corner_valence_;
  std::vector<std::vector<std::pair<int, int>>> edges_;  // per lower node: (higher node, valence)
};

// Evaluates the contact over the candidate triangles (those the tool may touch: at least every one
// within the tool radius of its core, e.g. SurfaceBvh::contacts); `out` is resized to the node count.
void compute_surface_penalty_contact(const PenaltyContactModel& model, const ToolModel& tool, const ToolState& tool_state,
                                     const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xd& velocities_m_s,
                                     const SurfaceAdjacency& surface, const std::vector<int>& candidate_triangles,
                                     ContactResult* out);

}  // namespace tessera::collide
