// Exact image features of a cylinder, for the vision tests.
#pragma once

#include <Eigen/Geometry>
#include <cmath>

#include "tessera/vision/tool_geometry.hpp"

namespace tessera::vision {

inline Eigen::Vector2d project(const Eigen::Matrix3d& K, const Eigen::Vector3d& p) { return (K * p).hnormalized(); }

// Exact features of a cylinder of radius r with axis through P along d (camera at the origin): the
// silhouette planes n = cos φ e1 ± sin φ e2 (cos φ = r/ρ) and their lines K⁻ᵀn, P′ = K P, the edge
// points on the image perpendicular through P′.
inline ShaftFeatures cylinder_features(const Eigen::Matrix3d& K, const Eigen::Vector3d& P, const Eigen::Vector3d& d, double r) {
  const Eigen::Vector3d pp = P - P.dot(d) * d;
  const double rho = pp.norm(), c = r / rho, s = std::sqrt(1 - c * c);
  const Eigen::Vector3d e1 = pp / rho, e2 = d.cross(e1);
  ShaftFeatures f;
  Eigen::Vector3d lines[2];
  for (int k = 0; k < 2; ++k) {
    const Eigen::Vector3d l = K.inverse().transpose() * (c * e1 + (k ? -s : s) * e2);
    lines[k] = l / l.head<2>().norm();
  }
  f.line1 = lines[0];
  f.line2 = lines[1];
  f.tip_px = project(K, P);
  f.tip_end_px = f.tip_px;
  const Eigen::Vector2d a = (project(K, P + 0.01 * d) - f.tip_px).normalized(), perp(-a.y(), a.x());
  auto hit = [&](const Eigen::Vector3d& l) {
    return Eigen::Vector2d(f.tip_px - (l.head<2>().dot(f.tip_px) + l.z()) / l.head<2>().dot(perp) * perp);
  };
  f.width_e1_px = hit(f.line1);
  f.width_e2_px = hit(f.line2);
  return f;
}

}  // namespace tessera::vision
