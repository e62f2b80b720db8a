#include "tessera/world/tool_command.hpp"

#include <cmath>
#include <sstream>

#include "tessera/common/error.hpp"

namespace tessera::world {

Eigen::Isometry3d validate_pose_command(const Eigen::Vector3d& position_m, const Eigen::Quaterniond& q,
                                        const std::string& frame_id, const std::string& world_frame) {
  if (frame_id != world_frame)
    throw Error("unknown frame '" + frame_id + "' (tool poses must be given in '" + world_frame + "')",
                {"", 0, "header.frame_id", -1});
  if (!position_m.allFinite()) throw Error("position is not finite", {"", 0, "pose.position", -1});
  if (!q.coeffs().allFinite()) throw Error("orientation is not finite", {"", 0, "pose.orientation", -1});
  const double norm = q.norm();
  if (std::fabs(norm - 1.0) > kQuaternionNormTolerance) {
    std::ostringstream m;
    m << "orientation quaternion has norm " << norm << ", not 1 (tolerance " << kQuaternionNormTolerance << ")";
    throw Error(m.str(), {"", 0, "pose.orientation", -1});
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = position_m;
  return T;
}

}  // namespace tessera::world
