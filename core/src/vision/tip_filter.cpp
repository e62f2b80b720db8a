#include "tessera/vision/tip_filter.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>

#include "tessera/common/error.hpp"

namespace tessera::vision {

namespace {
// Initial 1σ of the rates: the instrument may start moving at ~1 rad/s and 0.1 m/s.
constexpr double kInitialSlopeRateSigma = 1.0, kInitialInsertionRateSigma = 0.1;
}  // namespace

TipFilter::TipFilter(const Eigen::Vector3d& trocar_camera_m, double focal_px, const TipFilterParams& params)
    : trocar_(trocar_camera_m), focal_px_(focal_px), params_(params) {
  if (!trocar_camera_m.allFinite() || !(focal_px > 0) || !(params.q_angle_per_s3 > 0) ||
      !(params.q_insertion_m2_per_s3 > 0) || !(params.lateral_sigma_px > 0) || !(params.gate_chi2 > 0) ||
      params.max_rejections < 1 || !(params.max_gap_s > 0))
    throw Error("trocar must be finite, focal length, noise densities, gate and gap positive",
                ErrorContext{"", 0, "tip_filter", -1});
}

void TipFilter::reset() {
  started_ = false;
  rejections_ = 0;
}

// (a, b, s) of a tip, and J = ∂(a, b, s)/∂P if asked. NaN when the tip is not in front of the chart's
// plane through T (pivot angle >= 90° from ê_z).
Eigen::Vector3d TipFilter::measure(const Eigen::Vector3d& tip_m, Eigen::Matrix3d* J) const {
  const Eigen::Vector3d v = R_ref_.transpose() * (tip_m - trocar_);
  const double s = v.norm();
  if (!(v.z() > 1e-3 * s)) return Eigen::Vector3d::Constant(NAN);
  if (J) {
    Eigen::Matrix3d Jv;
    Jv << 1 / v.z(), 0, -v.x() / (v.z() * v.z()), 0, 1 / v.z(), -v.y() / (v.z() * v.z()), (v / s).transpose();
    *J = Jv * R_ref_.transpose();
  }
  return {v.x() / v.z(), v.y() / v.z(), s};
}

bool TipFilter::initialise(double t_s, const Eigen::Vector3d& tip_m) {
  const Eigen::Vector3d d = (tip_m - trocar_).normalized();
  if (!d.allFinite()) return false;
  // ê_z = the first axis; ê_x, ê_y any orthonormal completion.
  const Eigen::Vector3d ex = d.unitOrthogonal(), ey = d.cross(ex);
  R_ref_ << ex, ey, d;
  x_.setZero();
  x_.head<3>() = measure(tip_m, nullptr);
  P_.setZero();
  t_s_ = last_accept_s_ = t_s;
  started_ = fresh_ = true;
  rejections_ = 0;
  return true;
}

FilteredTip TipFilter::update(double t_s, const TrackResult* frame) {
  if (!std::isfinite(t_s) || (started_ && t_s < t_s_))
    throw Error("filter time must be finite and non-decreasing", ErrorContext{"", 0, "tip_filter.t_s", -1});
  const bool has_measurement = frame && frame->found && frame->fused.valid && frame->fused.tip_m.allFinite();
  if (started_ && t_s - last_accept_s_ > params_.max_gap_s) reset();
  if (!started_) {
    if (!has_measurement) return {};
    if (!initialise(t_s, frame->fused.tip_m)) return {};
  }

  // Predict (F, Q above).
  const double dt = t_s - t_s_;
  t_s_ = t_s;
  Eigen::Matrix<double, 6, 6> F = Eigen::Matrix<double, 6, 6>::Identity();
  F.topRightCorner<3, 3>() = dt * Eigen::Matrix3d::Identity();
  const Eigen::Vector3d qc(params_.q_angle_per_s3, params_.q_angle_per_s3, params_.q_insertion_m2_per_s3);
  Eigen::Matrix<double, 6, 6> Q = Eigen::Matrix<double, 6, 6>::Zero();
  Q.topLeftCorner<3, 3>() = (dt * dt * dt / 3) * qc.asDiagonal().toDenseMatrix();
  Q.topRightCorner<3, 3>() = (dt * dt / 2) * qc.asDiagonal().toDenseMatrix();
  Q.bottomLeftCorner<3, 3>() = Q.topRightCorner<3, 3>();
  Q.bottomRightCorner<3, 3>() = dt * qc.asDiagonal().toDenseMatrix();
  x_ = F * x_;
  P_ = F * P_ * F.transpose() + Q;
  if (!has_measurement) return output(false, 0);

  // Measurement and its covariance J Σ_P Jᵀ.
  const FusedEstimate& m = frame->fused;
  Eigen::Matrix3d J;
  const Eigen::Vector3d z = measure(m.tip_m, &J);
  if (!z.allFinite()) return output(false, 0);
  const double range = m.tip_m.norm();
  const Eigen::Vector3d u = m.tip_m / range;
  const double var_a = m.sigma_vanishing_point_m * m.sigma_vanishing_point_m, var_b = m.sigma_width_m * m.sigma_width_m;
  const double var_depth = var_a > 0 && var_b > 0 ? 1.0 / (1.0 / var_a + 1.0 / var_b) : std::max(var_a, var_b);
  const double var_lateral = std::pow(range * params_.lateral_sigma_px / focal_px_, 2);
  const Eigen::Matrix3d Sigma_P = var_depth * u * u.transpose() + var_lateral * (Eigen::Matrix3d::Identity() - u * u.transpose());
  const Eigen::Matrix3d R = J * Sigma_P * J.transpose();
  if (fresh_) {  // just initialised: the state is this measurement, the rates unknown
    fresh_ = false;
    P_.topLeftCorner<3, 3>() = R;
    P_.bottomRightCorner<3, 3>() = Eigen::Vector3d(kInitialSlopeRateSigma * kInitialSlopeRateSigma,
                                                   kInitialSlopeRateSigma * kInitialSlopeRateSigma,
                                                   kInitialInsertionRateSigma * kInitialInsertionRateSigma)
                                       .asDiagonal();
    return output(true, 0);
  }
  const Eigen::Vector3d nu = z - x_.head<3>();
  const Eigen::Matrix3d S = P_.topLeftCorner<3, 3>() + R;
  const Eigen::LDLT<Eigen::Matrix3d> S_ldlt(S);
  const double chi2 = nu.dot(S_ldlt.solve(nu));
  if (!(chi2 <= params_.gate_chi2)) {
    if (++rejections_ >= params_.max_rejections) {
      // The motion left the model (or the filter locked on a wrong track): restart from this frame.
      reset();
      return update(t_s, frame);
    }
    return output(false, chi2);
  }
  rejections_ = 0;
  last_accept_s_ = t_s;
  // K = P Hᵀ S⁻¹ with H = [I 0]; Joseph form keeps P symmetric positive definite.
  const Eigen::Matrix<double, 6, 3> K = S_ldlt.solve(P_.topRows<3>()).transpose();
  x_ += K * nu;
  Eigen::Matrix<double, 6, 6> IKH = Eigen::Matrix<double, 6, 6>::Identity();
  IKH.leftCols<3>() -= K;
  P_ = IKH * P_ * IKH.transpose() + K * R * K.transpose();
  return output(true, chi2);
}

FilteredTip TipFilter::output(bool used, double chi2) const {
  FilteredTip out;
  out.valid = true;
  out.measurement_used = used;
  out.innovation_chi2 = chi2;
  const Eigen::Vector3d w(x_[0], x_[1], 1.0);
  const double rho = w.norm(), s = x_[2];
  const Eigen::Vector3d n = w / rho;
  out.axis = R_ref_ * n;
  out.tip_m = trocar_ + s * out.axis;
  // ∂P/∂(a, b, s): s R_ref ∂n/∂a, s R_ref ∂n/∂b, d̂, with ∂n/∂a = e_x/ρ − w a/ρ³.
  Eigen::Matrix3d G;
  G.col(0) = s * R_ref_ * (Eigen::Vector3d::UnitX() / rho - w * x_[0] / (rho * rho * rho));
  G.col(1) = s * R_ref_ * (Eigen::Vector3d::UnitY() / rho - w * x_[1] / (rho * rho * rho));
  G.col(2) = out.axis;
  out.tip_sigma_m = (G * P_.topLeftCorner<3, 3>() * G.transpose()).diagonal().cwiseMax(0).cwiseSqrt();
  return out;
}

}  // namespace tessera::vision
