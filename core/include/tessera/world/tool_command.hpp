// Validation of tool pose commands arriving from outside (ROS messages, bags, CLI).
//
// A command is accepted only if its frame is the scene's world frame, every number is finite and
// its quaternion has unit norm to within kQuaternionNormTolerance (it is then renormalised). Anything
// else is an Error naming the offending field, and the caller keeps its last good command.
#pragma once

#include <Eigen/Geometry>
#include <string>

namespace tessera::world {

inline constexpr double kQuaternionNormTolerance = 1e-3;

// position_m: tool origin in `frame_id`; q: orientation quaternion (w, x, y, z) of the tool frame.
Eigen::Isometry3d validate_pose_command(const Eigen::Vector3d& position_m, const Eigen::Quaterniond& q,
                                        const std::string& frame_id, const std::string& world_frame);

}  // namespace tessera::world
