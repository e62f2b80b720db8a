// render::CameraModel — the endoscope camera: pinhole intrinsics plus Brown–Conrady lens distortion.
//
// Frame: the camera's optical frame (OpenCV convention), origin at the optical centre, +z along the
// optical axis (depth), +x right and +y down in the image. Pixel (u, v) has its centre at integer
// coordinates, (0, 0) the centre of the top-left pixel.
//
// Distortion (Brown, "Decentering distortion of lenses", Photogramm. Eng. 32 (1966); the plumb_bob
// order k1, k2, p1, p2, k3 of ROS CameraInfo): for normalised ideal coordinates (x, y), r² = x² + y²,
//   x_d = x (1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x y + p2 (r² + 2 x²)
//   y_d = y (1 + k1 r² + k2 r⁴ + k3 r⁶) + p1 (r² + 2 y²) + 2 p2 x y
// and pixel = (fx x_d + cx, fy y_d + cy). The inverse has no closed form; undistort() solves it by
// Newton's method on the 2×2 system (written here: it is the toolkit's own camera model, OpenCV's
// calib3d is not a dependency).
#pragma once

#include <Eigen/Core>

namespace tessera::render {

struct Distortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  bool is_zero() const { return k1 == 0 && k2 == 0 && p1 == 0 && p2 == 0 && k3 == 0; }
};

struct CameraModel {
  int width_px = 640, height_px = 480;
  double fx_px = 500, fy_px = 500;  // focal lengths in pixels
  double cx_px = 319.5, cy_px = 239.5;  // principal point
  Distortion distortion;

  // Square pixels, principal point at the image centre, f = (W/2) / tan(θ_h/2).
  static CameraModel from_horizontal_fov(int width_px, int height_px, double fov_rad);

  // Throws tessera::Error (field "camera.<name>") on a non-positive size or focal length, a non-finite
  // value, or a distortion that is not invertible over the image (the radial map must stay monotonic
  // out to the image corners).
  void validate() const;

  Eigen::Matrix3d K() const;
  // Normalised ideal (x, y) -> normalised distorted (x_d, y_d), and its Jacobian.
  Eigen::Vector2d distort(const Eigen::Vector2d& xy) const;
  Eigen::Matrix2d distort_jacobian(const Eigen::Vector2d& xy) const;
  // Inverse of distort() by Newton iteration to |residual| < 1e-15; Error if it does not converge.
  Eigen::Vector2d undistort(const Eigen::Vector2d& xy_distorted) const;

  // Camera-frame point (z > 0) -> distorted image pixel. Error if z <= 0 or not finite.
  Eigen::Vector2d project(const Eigen::Vector3d& p_camera_m) const;
  // Ideal pinhole pixel (no distortion) of a camera-frame point.
  Eigen::Vector2d project_ideal(const Eigen::Vector3d& p_camera_m) const;
  // Distorted pixel -> the ideal pinhole pixel that sees the same ray.
  Eigen::Vector2d undistort_pixel(const Eigen::Vector2d& pixel) const;
  // Distorted pixel -> unit ray direction in the camera frame.
  Eigen::Vector3d ray(const Eigen::Vector2d& pixel) const;
};

}  // namespace tessera::render
