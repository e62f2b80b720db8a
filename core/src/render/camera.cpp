#include "tessera/render/camera.hpp"

#include <Eigen/LU>
#include <cmath>
#include <string>

#include "tessera/common/error.hpp"

namespace tessera::render {
namespace {

void require(bool ok, const std::string& field, const std::string& message) {
  if (!ok) throw Error(message, ErrorContext{"", 0, "camera." + field, -1});
}

}  // namespace

CameraModel CameraModel::from_horizontal_fov(int width_px, int height_px, double fov_rad) {
  require(std::isfinite(fov_rad) && fov_rad > 0 && fov_rad < M_PI, "fov_rad",
          "horizontal field of view must be in (0, pi), got " + std::to_string(fov_rad));
  CameraModel c;
  c.width_px = width_px;
  c.height_px = height_px;
  c.fx_px = c.fy_px = 0.5 * width_px / std::tan(0.5 * fov_rad);
  c.cx_px = 0.5 * (width_px - 1);
  c.cy_px = 0.5 * (height_px - 1);
  c.validate();
  return c;
}

void CameraModel::validate() const {
  require(width_px > 0 && width_px <= 16384, "width_px", "image width must be in [1, 16384]");
  require(height_px > 0 && height_px <= 16384, "height_px", "image height must be in [1, 16384]");
  require(std::isfinite(fx_px) && fx_px > 0, "fx_px", "focal length must be positive and finite");
  require(std::isfinite(fy_px) && fy_px > 0, "fy_px", "focal length must be positive and finite");
  require(std::isfinite(cx_px), "cx_px", "principal point must be finite");
  require(std::isfinite(cy_px), "cy_px", "principal point must be finite");
  const Distortion& d = distortion;
  for (auto [v, name] : {std::pair{d.k1, "k1"}, {d.k2, "k2"}, {d.p1, "p1"}, {d.p2, "p2"}, {d.k3, "k3"}})
    require(std::isfinite(v), std::string("distortion.") + name, "distortion coefficient must be finite");
  // Radial monotonicity: d/dr [r (1 + k1 r² + k2 r⁴ + k3 r⁶)] > 0 out to 1.5 × the corner radius
  // (the undistorted corner lies beyond the distorted one under barrel distortion).
  const double xc = std::max(cx_px, width_px - 1 - cx_px) / fx_px;
  const double yc = std::max(cy_px, height_px - 1 - cy_px) / fy_px;
  const double r_max = 1.5 * std::hypot(xc, yc);
  for (int i = 1; i <= 200; ++i) {
    const double r2 = std::pow(r_max * i / 200.0, 2);
    const double slope = 1 + 3 * d.k1 * r2 + 5 * d.k2 * r2 * r2 + 7 * d.k3 * r2 * r2 * r2;
    require(slope > 0, "distortion", "radial distortion folds over inside the image (k1, k2, k3 too large)");
  }
}

Eigen::Matrix3d CameraModel::K() const {
  Eigen::Matrix3d k;
  k << fx_px, 0, cx_px, 0, fy_px, cy_px, 0, 0, 1;
  return k;
}

Eigen::Vector2d CameraModel::distort(const Eigen::Vector2d& xy) const {
  const Distortion& d = distortion;
  const double x = xy.x(), y = xy.y(), r2 = x * x + y * y;
  const double radial = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  return {x * radial + 2 * d.p1 * x * y + d.p2 * (r2 + 2 * x * x),
          y * radial + d.p1 * (r2 + 2 * y * y) + 2 * d.p2 * x * y};
}

Eigen::Matrix2d CameraModel::distort_jacobian(const Eigen::Vector2d& xy) const {
  const Distortion& d = distortion;
  const double x = xy.x(), y = xy.y(), r2 = x * x + y * y;
  const double radial = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  const double dradial_dr2 = d.k1 + r2 * (2 * d.k2 + 3 * r2 * d.k3);
  Eigen::Matrix2d j;
  j(0, 0) = radial + x * dradial_dr2 * 2 * x + 2 * d.p1 * y + d.p2 * 6 * x;
  j(0, 1) = x * dradial_dr2 * 2 * y + 2 * d.p1 * x + d.p2 * 2 * y;
  j(1, 0) = y * dradial_dr2 * 2 * x + d.p1 * 2 * x + 2 * d.p2 * y;
  j(1, 1) = radial + y * dradial_dr2 * 2 * y + d.p1 * 6 * y + 2 * d.p2 * x;
  return j;
}

Eigen::Vector2d CameraModel::undistort(const Eigen::Vector2d& xy_distorted) const {
  require(xy_distorted.allFinite(), "pixel", "cannot undistort a non-finite point");
  if (distortion.is_zero()) return xy_distorted;
  Eigen::Vector2d xy = xy_distorted;
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector2d residual = distort(xy) - xy_distorted;
    if (residual.norm() < 1e-15) return xy;
    xy -= distort_jacobian(xy).lu().solve(residual);
  }
  const Eigen::Vector2d residual = distort(xy) - xy_distorted;
  require(residual.norm() < 1e-12, "pixel", "distortion inverse did not converge (point outside the lens model)");
  return xy;
}

Eigen::Vector2d CameraModel::project_ideal(const Eigen::Vector3d& p) const {
  require(p.allFinite() && p.z() > 0, "point", "projected point must be finite and in front of the camera");
  return {fx_px * p.x() / p.z() + cx_px, fy_px * p.y() / p.z() + cy_px};
}

Eigen::Vector2d CameraModel::project(const Eigen::Vector3d& p) const {
  require(p.allFinite() && p.z() > 0, "point", "projected point must be finite and in front of the camera");
  const Eigen::Vector2d xd = distort({p.x() / p.z(), p.y() / p.z()});
  return {fx_px * xd.x() + cx_px, fy_px * xd.y() + cy_px};
}

Eigen::Vector2d CameraModel::undistort_pixel(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d xy = undistort({(pixel.x() - cx_px) / fx_px, (pixel.y() - cy_px) / fy_px});
  return {fx_px * xy.x() + cx_px, fy_px * xy.y() + cy_px};
}

Eigen::Vector3d CameraModel::ray(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d xy = undistort({(pixel.x() - cx_px) / fx_px, (pixel.y() - cy_px) / fy_px});
  return Eigen::Vector3d(xy.x(), xy.y(), 1.0).normalized();
}

}  // namespace tessera::render
