#include "tessera/collide/tool.hpp"

#include <algorithm>

namespace tessera::collide {

double signed_distance(const ToolModel& tool, const Eigen::Isometry3d& T_world_tool,
                       const Eigen::Vector3d& p_world, Eigen::Vector3d* normal_world) {
  const Eigen::Vector3d p_tool = T_world_tool.inverse() * p_world;
  // Closest point on the axis segment {(0, 0, z) : z in [-length, 0]}.
  const Eigen::Vector3d q_tool(0.0, 0.0, std::clamp(p_tool.z(), -tool.length_m, 0.0));
  const Eigen::Vector3d d = p_tool - q_tool;
  const double r = d.norm();
  const Eigen::Vector3d n_tool = r > 0.0 ? Eigen::Vector3d(d / r) : Eigen::Vector3d::UnitX();
  if (normal_world) *normal_world = T_world_tool.linear() * n_tool;
  return r - tool.radius_m;
}

}  // namespace tessera::collide
