#include "tessera/vision/tool_geometry.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>

namespace tessera::vision {
namespace {

Eigen::Vector3d ray(const Eigen::Matrix3d& K, const Eigen::Vector2d& px) {
  return (K.inverse() * Eigen::Vector3d(px.x(), px.y(), 1.0)).normalized();
}

// Silhouette plane normal n̂ = Kᵀl / |Kᵀl|, oriented so that n̂·û > 0 (the axis is on its positive side).
Eigen::Vector3d plane_normal(const Eigen::Matrix3d& K, const Eigen::Vector3d& line, const Eigen::Vector3d& u) {
  Eigen::Vector3d n = (K.transpose() * line).normalized();
  return n.dot(u) < 0 ? Eigen::Vector3d(-n) : n;
}

ShaftFeatures with_inputs(const ShaftFeatures& f, const Eigen::Matrix<double, 6, 1>& dx) {
  ShaftFeatures p = f;
  p.line1 = perturb_line(f.line1, f.tip_px, dx[0], dx[1]);
  p.line2 = perturb_line(f.line2, f.tip_px, dx[2], dx[3]);
  p.tip_px += dx.tail<2>();
  return p;
}

}  // namespace

Eigen::Vector3d perturb_line(const Eigen::Vector3d& line, const Eigen::Vector2d& pivot, double offset_px,
                             double angle_rad) {
  const Eigen::Vector2d n = line.head<2>();
  const Eigen::Vector2d foot = pivot - (n.dot(pivot) + line.z()) * n;
  const Eigen::Vector2d n2 = Eigen::Rotation2Dd(angle_rad) * n;
  return {n2.x(), n2.y(), -n2.dot(foot) - offset_px};
}

VanishingPointEstimate tip_by_vanishing_point(const ShaftFeatures& f, const ToolGeometry& g) {
  VanishingPointEstimate e;
  const Eigen::Vector3d u = ray(g.K, f.tip_px);
  // d ∝ (Kᵀl1) × (Kᵀl2) = K⁻¹ Ṽ up to scale: homogeneous, no division by Ṽ₃.
  Eigen::Vector3d d = (g.K.transpose() * f.line1).cross(g.K.transpose() * f.line2);
  if (!(d.norm() > 0) || !d.allFinite()) return e;
  d.normalize();
  const Eigen::Vector3d T = g.trocar_camera_m, w0 = -T;  // w0 = C − T
  // Orient d̂ from T towards P: the tip lies along the ray, so T + s d̂ must approach the ray with s > 0.
  for (int sign = 0; sign < 2; ++sign) {
    const double b = u.dot(d), d1 = u.dot(w0), ee = d.dot(w0);
    const double denom = 1 - b * b;  // = sin²γ
    e.sin2_gamma = denom;
    if (denom < 1e-6) return e;
    const double t = (b * ee - d1) / denom, s = (ee - b * d1) / denom;  // (A2)
    if (s > 0 && t > 0) {
      const Eigen::Vector3d on_ray = t * u, on_axis = T + s * d;
      e.tip_m = 0.5 * (on_ray + on_axis);  // (A3)
      e.skew_m = (on_ray - on_axis).norm();
      e.axis = d;
      // Law-of-sines reading of Eq. (1): γ at P (cos γ = û·d̂), β at C, α = π − β − γ at T.
      e.gamma_rad = std::acos(std::clamp(b, -1.0, 1.0));
      e.beta_rad = std::acos(std::clamp(T.dot(u) / T.norm(), -1.0, 1.0));
      e.alpha_rad = M_PI - e.beta_rad - e.gamma_rad;
      e.tip_on_ray_m = T.norm() * u * std::sin(e.alpha_rad) / std::sin(e.gamma_rad);  // Eq. (1)
      e.valid = e.tip_m.allFinite();
      return e;
    }
    d = -d;
  }
  return e;
}

WidthEstimate tip_by_apparent_width(const ShaftFeatures& f, const ToolGeometry& g) {
  WidthEstimate e;
  const Eigen::Vector3d u = ray(g.K, f.tip_px);
  const double r = 0.5 * g.diameter_m;
  e.width_px = (f.width_e1_px - f.width_e2_px).norm();
  if (!(e.width_px >= 1.0) || !u.allFinite()) return e;
  // (B3): each silhouette plane is tangent to the cylinder, so the axis point on û is r from it.
  const double c1 = plane_normal(g.K, f.line1, u).dot(u), c2 = plane_normal(g.K, f.line2, u).dot(u);
  if (!(c1 > 1e-9 && c2 > 1e-9)) return e;
  e.tip_m = 0.5 * (r / c1 + r / c2) * u;
  // (B1): isosceles triangle with apex angle α_w between the rays of the two edge points.
  const double alpha_w = std::acos(std::clamp(ray(g.K, f.width_e1_px).dot(ray(g.K, f.width_e2_px)), -1.0, 1.0));
  e.tip_angle_m = r / std::tan(0.5 * alpha_w) * u;
  // (B2): CP = (D / w) CP′ with CP′ = (u − cx, v − cy, f) in pixels (square pixels: f = fx).
  const Eigen::Vector3d cp(f.tip_px.x() - g.K(0, 2), f.tip_px.y() - g.K(1, 2), g.K(0, 0));
  e.tip_similar_m = g.diameter_m / e.width_px * cp;
  e.valid = e.tip_m.allFinite() && e.tip_angle_m.allFinite();
  return e;
}

Eigen::Matrix<double, 6, 1> tip_sensitivity(const ShaftFeatures& f, const ToolGeometry& g, int method) {
  auto tip = [&](const ShaftFeatures& p, bool& ok) -> Eigen::Vector3d {
    if (method == 0) {
      const VanishingPointEstimate a = tip_by_vanishing_point(p, g);
      ok = ok && a.valid;
      return a.tip_m;
    }
    const WidthEstimate b = tip_by_apparent_width(p, g);
    ok = ok && b.valid;
    return b.tip_m;
  };
  const double steps[6] = {0.05, 1e-4, 0.05, 1e-4, 0.05, 0.05};
  Eigen::Matrix<double, 6, 1> s = Eigen::Matrix<double, 6, 1>::Constant(INFINITY);
  for (int i = 0; i < 6; ++i) {
    Eigen::Matrix<double, 6, 1> dx = Eigen::Matrix<double, 6, 1>::Zero();
    dx[i] = steps[i];
    bool ok = true;
    const Eigen::Vector3d plus = tip(with_inputs(f, dx), ok), minus = tip(with_inputs(f, -dx), ok);
    if (ok) s[i] = (plus - minus).norm() / (2 * steps[i]);
  }
  return s;
}

FusedEstimate tip_fused(const ShaftFeatures& f, const ToolGeometry& g, const FeatureNoise& noise) {
  FusedEstimate e;
  const VanishingPointEstimate a = tip_by_vanishing_point(f, g);
  const WidthEstimate b = tip_by_apparent_width(f, g);
  if (!b.valid) return e;
  const Eigen::Vector3d u = ray(g.K, f.tip_px);
  const Eigen::Matrix<double, 6, 1> sb = tip_sensitivity(f, g, 1);
  e.sigma_width_m = std::hypot(sb[0] * noise.line_offset_px, sb[1] * noise.line_angle_rad,
                               std::hypot(sb[2] * noise.line_offset_px, sb[3] * noise.line_angle_rad));
  double t = u.dot(b.tip_m);
  if (a.valid) {
    const Eigen::Matrix<double, 6, 1> sa = tip_sensitivity(f, g, 0);
    e.sigma_vanishing_point_m = std::hypot(sa[0] * noise.line_offset_px, sa[1] * noise.line_angle_rad,
                                           std::hypot(sa[2] * noise.line_offset_px, sa[3] * noise.line_angle_rad));
    if (std::isfinite(e.sigma_vanishing_point_m) && e.sigma_vanishing_point_m > 0 && e.sigma_width_m > 0) {
      const double wa = 1 / (e.sigma_vanishing_point_m * e.sigma_vanishing_point_m);
      const double wb = 1 / (e.sigma_width_m * e.sigma_width_m);
      t = (wa * u.dot(a.tip_m) + wb * t) / (wa + wb);
    }
  } else {
    e.sigma_vanishing_point_m = INFINITY;
  }
  const Eigen::Vector3d T = g.trocar_camera_m, p0 = t * u;
  if (!((p0 - T).norm() > 0)) return e;
  const Eigen::Vector3d d = (p0 - T).normalized();
  e.axis = d;
  // Cap tangency: |a + s b|² = r² with a = T × ê, b = d̂ × ê (C = 0), smaller root.
  const Eigen::Vector3d ray_end = ray(g.K, f.tip_end_px);
  const Eigen::Vector3d av = T.cross(ray_end), bv = d.cross(ray_end);
  const double r = 0.5 * g.diameter_m, qa = bv.squaredNorm(), qb = 2 * av.dot(bv), qc = av.squaredNorm() - r * r;
  const double disc = qb * qb - 4 * qa * qc;
  if (qa > 1e-12 && disc >= 0) {
    const double s = (-qb - std::sqrt(disc)) / (2 * qa);
    e.tip_m = T + s * d;
  } else {
    e.tip_m = p0;  // the E′ ray misses the cap sphere on this axis: keep the fused point on û
  }
  e.valid = e.tip_m.allFinite();
  return e;
}

}  // namespace tessera::vision
