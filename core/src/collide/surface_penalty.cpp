#include "tessera/collide/surface_penalty.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <string>

#include "tessera/collide/closest_point.hpp"
#include "tessera/common/error.hpp"

namespace tessera::collide {

SurfaceAdjacency::SurfaceAdjacency(const Eigen::Matrix3Xi& triangles, int num_nodes)
    : triangles_(triangles), corner_valence_(num_nodes, 0), edges_(num_nodes) {
  for (int t = 0; t < triangles.cols(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const int a = triangles(k, t), b = triangles((k + 1) % 3, t);
      if (a < 0 || a >= num_nodes || b < 0 || b >= num_nodes)
        throw Error("surface triangle node out of range", {"", 0, "triangles", t});
      ++corner_valence_[a];
      auto& row = edges_[std::min(a, b)];
      const int hi = std::max(a, b);
      auto it = std::find_if(row.begin(), row.end(), [hi](const auto& e) { return e.first == hi; });
      if (it == row.end())
        row.emplace_back(hi, 1);
      else
        ++it->second;
    }
  }
}

int SurfaceAdjacency::edge_valence(int a, int b) const {
  for (const auto& [hi, valence] : edges_[std::min(a, b)])
    if (hi == std::max(a, b)) return valence;
  return 0;
}

namespace {

struct TriangleContact {
  TrianglePoint on_surface;    // closest point of the triangle to the core, and its weights
  Eigen::Vector3d core_point;  // nearest core point to it
  int triangle = -1;
};

// Closest points of the tool's core (its tip, or the segment from the tip back along −z) and the
// triangle. For a segment, g(s) = distance from P(s) to the triangle is convex in s (the distance to
// a convex set, along a line), so a golden-section search finds its minimum; 60 steps shrink the
// interval by 0.618⁶⁰ ≈ 3e-13 of the length.
TriangleContact closest_to_core(const ToolModel& tool, const Eigen::Isometry3d& T, const Eigen::Vector3d& a,
                                const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d tip = T.translation(), back = -T.linear().col(2);
  auto at = [&](double s) {
    const Eigen::Vector3d p = tip + s * back;
    return std::make_pair(p, closest_point_on_triangle_barycentric(p, a, b, c));
  };
  if (tool.length_m == 0.0) {
    const auto [p, q] = at(0.0);
    return {q, p, -1};
  }
  const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
  double lo = 0.0, hi = tool.length_m;
  double s1 = hi - phi * (hi - lo), s2 = lo + phi * (hi - lo);
  auto g = [&](double s) {
    const auto [p, q] = at(s);
    return (q.point - p).squaredNorm();
  };
  double g1 = g(s1), g2 = g(s2);
  for (int i = 0; i < 60; ++i) {
    if (g1 <= g2) {
      hi = s2, s2 = s1, g2 = g1;
      s1 = hi - phi * (hi - lo), g1 = g(s1);
    } else {
      lo = s1, s1 = s2, g1 = g2;
      s2 = lo + phi * (hi - lo), g2 = g(s2);
    }
  }
  // The ends are candidates too (the search keeps the minimum inside [lo, hi], which may sit at an end).
  double best = 0.5 * (lo + hi), g_best = g(best);
  for (const double s : {0.0, tool.length_m})
    if (g(s) < g_best) best = s, g_best = g(s);
  const auto [p, q] = at(best);
  return {q, p, -1};
}

}  // namespace

void compute_surface_penalty_contact(const PenaltyContactModel& model, const ToolModel& tool, const ToolState& tool_state,
                                     const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xd& velocities_m_s,
                                     const SurfaceAdjacency& surface, const std::vector<int>& candidate_triangles,
                                     ContactResult* out) {
  out->reset(static_cast<int>(positions_m.cols()));
  const Eigen::Matrix3Xi& tris = surface.triangles();
  const double r = tool.radius_m;

  // Each candidate's closest point, grouped by the feature it lies on: (t, −1, −1) inside triangle t,
  // (a, b, −2) on edge a < b, (a, −3, −3) at corner a. A feature is a contact if every triangle around
  // it reported it.
  std::map<std::array<int, 3>, std::pair<TriangleContact, int>> features;
  for (const int t : candidate_triangles) {
    const Eigen::Vector3i v = tris.col(t);
    TriangleContact tc = closest_to_core(tool, tool_state.T_world_tool, positions_m.col(v[0]), positions_m.col(v[1]),
                                         positions_m.col(v[2]));
    if ((tc.on_surface.point - tc.core_point).norm() >= r) continue;
    tc.triangle = t;
    const Eigen::Vector3d& w = tc.on_surface.weights;
    const int zeros = (w.array() == 0.0).count();
    std::array<int, 3> key{t, -1, -1};
    if (zeros == 1) {
      int a = -1, b = -1;
      for (int k = 0; k < 3; ++k)
        if (w[k] != 0.0) (a < 0 ? a : b) = v[k];
      key = {std::min(a, b), std::max(a, b), -2};
    } else if (zeros == 2) {
      int a = 0;
      for (int k = 0; k < 3; ++k)
        if (w[k] != 0.0) a = v[k];
      key = {a, -3, -3};
    }
    auto [it, inserted] = features.try_emplace(key, tc, 0);
    ++it->second.second;
  }

  std::map<int, int> block_of_node;  // node → its index in contact_nodes
  const Eigen::Vector3d origin = tool_state.T_world_tool.translation();
  for (const auto& [key, entry] : features) {
    const auto& [tc, reports] = entry;
    if (key[2] == -2 && reports < surface.edge_valence(key[0], key[1])) continue;
    if (key[2] == -3 && reports < surface.corner_valence(key[0])) continue;
    const Eigen::Vector3i v = tris.col(tc.triangle);
    const Eigen::Vector3d q = tc.on_surface.point, w = tc.on_surface.weights;
    const Eigen::Vector3d offset = q - tc.core_point;
    const double d = offset.norm();
    Eigen::Vector3d n;
    if (d > 1e-9 * r) {
      n = offset / d;
    } else {  // the core on the surface: push the surface straight in, against its outward normal
      const Eigen::Vector3d a = positions_m.col(v[0]);
      n = -(positions_m.col(v[1]) - a).cross(positions_m.col(v[2]) - a).normalized();
      if (!n.allFinite()) continue;  // a degenerate triangle carries no contact
    }
    const double penetration = r - d;
    Eigen::Vector3d v_q = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) v_q += w[k] * velocities_m_s.col(v[k]);
    const double v_rel_n = (v_q - point_velocity(tool_state, q)).dot(n);
    const double magnitude = std::max(0.0, model.stiffness_N_m * penetration - model.damping_N_s_m * v_rel_n);
    const Eigen::Vector3d f = magnitude * n;
    const Eigen::Matrix3d nn = n * n.transpose();
    for (int k = 0; k < 3; ++k) {
      if (w[k] == 0.0) continue;
      out->node_force_N.col(v[k]) += w[k] * f;
      if (magnitude == 0.0) continue;  // the clamp (no adhesion) has zero derivative
      auto [it, inserted] = block_of_node.try_emplace(v[k], static_cast<int>(out->contact_nodes.size()));
      if (inserted) {
        out->contact_nodes.push_back(v[k]);
        out->node_stiffness_N_m.push_back(Eigen::Matrix3d::Zero());
        out->node_damping_N_s_m.push_back(Eigen::Matrix3d::Zero());
      }
      out->node_stiffness_N_m[it->second] += w[k] * model.stiffness_N_m * nn;
      out->node_damping_N_s_m[it->second] += w[k] * model.damping_N_s_m * nn;
    }
    out->force_on_tool_world_N -= f;
    out->torque_on_tool_world_Nm += (q - origin).cross(-f);
    ++out->num_contacts;
    out->max_penetration_m = std::max(out->max_penetration_m, penetration);
  }
}

}  // namespace tessera::collide
