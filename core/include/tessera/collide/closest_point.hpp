// Closest point on a triangle to a point (used by the penetration estimate and as the brute-force
// reference for the FCL surface queries).
#pragma once

#include <Eigen/Core>

namespace tessera::collide {

// The point of triangle (a, b, c) nearest to p; a zero-area triangle returns a corner or edge point.
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c);

}  // namespace tessera::collide
