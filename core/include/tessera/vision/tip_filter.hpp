// vision::TipFilter — temporal filter of the tracked instrument tip on the trocar-constrained
// parameters (spec Sect. 5.8 and 9 "temporal smoothing"; the toolkit's design).
//
// The instrument passes through the trocar T, so its tip is P = T + s d̂ with d̂ on the unit sphere.
// d̂ is charted gnomonically about a reference axis ê_z (fixed at the first measurement): in the frame
// (ê_x, ê_y, ê_z), d̂ ∝ (a, b, 1), i.e. a = tan of the pivot angle about ê_y, b likewise about ê_x;
// the chart is smooth for pivot angles well below 90° (a laparoscopic instrument sweeps about ±45°).
// State x = (a, b, s, ȧ, ḃ, ṡ); a constant-velocity model driven by white acceleration noise of
// spectral densities q_a (1/s³, for a and b) and q_s (m²/s³) (Bar-Shalom, Li & Kirubarajan,
// "Estimation with Applications to Tracking and Navigation", Wiley 2001, Sect. 6.2.2, eq. 6.2.2-12):
//   F = [I  Δt I; 0  I],   Q = [Δt³/3 Q_c  Δt²/2 Q_c; Δt²/2 Q_c  Δt Q_c],  Q_c = diag(q_a, q_a, q_s).
// Measurement z = (a, b, s) of the per-frame fused tip P_F, with covariance J Σ_P Jᵀ: Σ_P has the
// fused depth variance along the camera ray û (inverse-variance combination of σ_A and σ_B) and
// (|P_F| σ_lat / f)² across it, J = ∂(a, b, s)/∂P. Gating: a measurement whose normalised innovation
// νᵀ S⁻¹ ν exceeds gate_chi2 (χ²₃ at 99.9 %: 16.27) is not used; after max_rejections consecutive
// ones (or a gap of more than max_gap_s without an accepted measurement) the filter restarts from the
// next measurement.
#pragma once

#include <Eigen/Core>

#include "tessera/vision/tracker.hpp"

namespace tessera::vision {

// Defaults: q_s = 5e-4 m²/s³ lets the tip's velocity wander by √(q_s·1 s) ≈ 22 mm/s in a second —
// slow, deliberate motion such as the seed's sweeps (raise it for fast motion); q_a = q_s/(0.1 m)², the
// same for the sideways motion at a typical 100 mm insertion.
struct TipFilterParams {
  double q_angle_per_s3 = 0.05;     // q_a: spectral density of the chart slopes' acceleration
  double q_insertion_m2_per_s3 = 5e-4;  // q_s
  double lateral_sigma_px = 0.3;    // tip image position noise across the ray
  double gate_chi2 = 16.27;
  int max_rejections = 2;           // a real jump (or a sharp turn) is followed from its 2nd frame
  double max_gap_s = 0.5;
};

struct FilteredTip {
  bool valid = false;           // false before the first measurement and after a restart
  bool measurement_used = false;
  double innovation_chi2 = 0;   // νᵀ S⁻¹ ν of this frame's measurement (0 without one)
  Eigen::Vector3d tip_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d tip_sigma_m = Eigen::Vector3d::Zero();  // 1σ per camera axis
};

class TipFilter {
 public:
  // focal_px: the camera's focal length; Error on a non-finite trocar, f <= 0 or bad parameters.
  TipFilter(const Eigen::Vector3d& trocar_camera_m, double focal_px, const TipFilterParams& params = {});
  // The filtered tip at time t_s (non-decreasing); `frame` is this frame's tracker result (its fused
  // estimate is the measurement when found), or nullptr for a frame without one.
  FilteredTip update(double t_s, const TrackResult* frame);
  void reset();

 private:
  bool initialise(double t_s, const Eigen::Vector3d& tip_m);
  Eigen::Vector3d measure(const Eigen::Vector3d& tip_m, Eigen::Matrix3d* J) const;
  FilteredTip output(bool used, double chi2) const;

  Eigen::Vector3d trocar_;
  double focal_px_;
  TipFilterParams params_;
  Eigen::Matrix3d R_ref_ = Eigen::Matrix3d::Identity();  // columns ê_x, ê_y, ê_z
  bool started_ = false, fresh_ = false;
  double t_s_ = 0, last_accept_s_ = 0;
  int rejections_ = 0;
  Eigen::Matrix<double, 6, 1> x_ = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> P_ = Eigen::Matrix<double, 6, 6>::Zero();
};

}  // namespace tessera::vision
