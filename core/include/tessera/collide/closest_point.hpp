// Closest point on a triangle to a point (used by the penetration estimate and as the brute-force
// reference for the FCL surface queries).
#pragma once

#include <Eigen/Core>

namespace tessera::collide {

// The point of triangle (a, b, c) nearest to p; a zero-area triangle returns a corner or edge point.
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c);

// The same point with its barycentric weights (w_a, w_b, w_c), ≥ 0 and summing to 1; a weight is
// exactly 0 when the point lies on the opposite edge (two are 0 at a corner).
struct TrianglePoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d weights = Eigen::Vector3d(1.0, 0.0, 0.0);
};
TrianglePoint closest_point_on_triangle_barycentric(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                                    const Eigen::Vector3d& b, const Eigen::Vector3d& c);

}  // namespace tessera::collide
