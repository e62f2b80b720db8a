#include "tessera/collide/contact_checks.hpp"

#include <cmath>

namespace tessera::collide {

int count_tunnelled_nodes(const ToolModel& tool, const Eigen::Isometry3d& T_from, const Eigen::Isometry3d& T_to,
                          const Eigen::Matrix3Xd& positions_m, const std::vector<int>& surface_nodes) {
  const Eigen::Vector3d dt = T_to.translation() - T_from.translation();
  const Eigen::AngleAxisd dR(T_to.linear() * T_from.linear().transpose());
  const double motion = dt.norm() + std::abs(dR.angle()) * tool.length_m;
  const int m = static_cast<int>(std::ceil(motion / (0.5 * tool.radius_m)));
  if (m <= 1) return 0;
  std::vector<Eigen::Isometry3d> poses;
  for (int j = 1; j < m; ++j) {
    const double s = static_cast<double>(j) / m;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(s * dR.angle(), dR.axis()).toRotationMatrix() * T_from.linear();
    T.translation() = T_from.translation() + s * dt;
    poses.push_back(T);
  }
  // Only nodes near the swept segment can be swept over.
  const Eigen::Vector3d mid = 0.5 * (T_from.translation() + T_to.translation());
  const double reach = 0.5 * motion + tool.length_m + tool.radius_m;
  int count = 0;
  for (const int i : surface_nodes) {
    const Eigen::Vector3d x = positions_m.col(i);
    if ((x - mid).norm() > reach) continue;
    if (signed_distance(tool, T_to, x, nullptr) < 0.0 || signed_distance(tool, T_from, x, nullptr) < 0.0) continue;
    for (const auto& T : poses)
      if (signed_distance(tool, T, x, nullptr) < 0.0) {
        ++count;
        break;
      }
  }
  return count;
}

bool inside_closed_surface(const Eigen::Vector3d& p, const Eigen::Matrix3Xd& positions_m,
                           const Eigen::Matrix3Xi& triangles, const std::vector<int>& surface_nodes) {
  double omega = 0.0;
  for (int t = 0; t < triangles.cols(); ++t) {
    const Eigen::Vector3d a = positions_m.col(surface_nodes[triangles(0, t)]) - p;
    const Eigen::Vector3d b = positions_m.col(surface_nodes[triangles(1, t)]) - p;
    const Eigen::Vector3d c = positions_m.col(surface_nodes[triangles(2, t)]) - p;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double num = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    omega += 2.0 * std::atan2(num, den);
  }
  return omega / (4.0 * M_PI) > 0.5;
}

}  // namespace tessera::collide
