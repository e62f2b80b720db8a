// A rigid surgical tool: its immutable shape (ToolModel) and its commanded motion (ToolState).
//
// Shapes are capsules in the tool frame: the tip is the origin, the tool looks along its +z axis (a
// scope's view and inflow direction), and the shaft runs from the tip along −z towards the handle for
// length_m, swept by radius_m. A sphere is a capsule of zero length. The signed distance of a point to the
// tool is what the contact models consume.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace tessera::collide {

struct ToolModel {
  std::string name = "tool";      // also the ROS frame id of the tool
  double radius_m = 0.005;
  double length_m = 0.0;          // 0: a sphere centred at the tip
};

struct ToolState {
  Eigen::Isometry3d T_world_tool = Eigen::Isometry3d::Identity();
  Eigen::Vector3d velocity_world_m_s = Eigen::Vector3d::Zero();   // of the tool origin
  Eigen::Vector3d angular_velocity_world_rad_s = Eigen::Vector3d::Zero();
};

// Signed distance [m] from point p_world to the tool surface (negative inside) and the outward unit
// normal at the closest surface point (world frame). At the exact axis the normal is +x of the tool.
double signed_distance(const ToolModel& tool, const Eigen::Isometry3d& T_world_tool,
                       const Eigen::Vector3d& p_world, Eigen::Vector3d* normal_world);

// Velocity [m/s] of the tool material point at p_world (rigid motion).
inline Eigen::Vector3d point_velocity(const ToolState& s, const Eigen::Vector3d& p_world) {
  return s.velocity_world_m_s + s.angular_velocity_world_rad_s.cross(p_world - s.T_world_tool.translation());
}

}  // namespace tessera::collide
