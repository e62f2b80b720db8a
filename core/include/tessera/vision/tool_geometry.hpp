// vision: 3D instrument-tip position from the shaft's image features (Sect. 3–4 of the spec
// shared/spec/laparoscopic-video-tool-tracking.md, after "New Methods for Video-Based Tracking of
// Laparoscopic Tools", ISBMS 2006, LNCS 4072).
//
// Camera frame: optical centre C = 0, +z depth, +x right, +y down. Image quantities are in ideal
// (undistorted) pixels: lens distortion is undone before any of this (Tracker remaps the frame).
// The instrument is a cylinder of diameter D whose axis passes through the trocar point T; the tip P
// is the axis point at the end of the cylindrical shaft (the centre of a hemispherical cap).
#pragma once

#include <Eigen/Core>

namespace tessera::vision {

// Image lines are (a, b, c) with a u + b v + c = 0 and a² + b² = 1.
struct ShaftFeatures {
  Eigen::Vector3d line1, line2;            // the two silhouette edges
  Eigen::Vector2d tip_px;                  // P′: the image of the tip point
  Eigen::Vector2d tip_end_px;              // E′: where the cap's silhouette ends along the image axis
  Eigen::Vector2d width_e1_px, width_e2_px;  // the edges on the perpendicular to the axis through P′
};

struct ToolGeometry {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Vector3d trocar_camera_m = Eigen::Vector3d::Zero();
  double diameter_m = 0.005;
};

// Method A (spec 3.2): axis direction d ∝ (Kᵀl1) × (Kᵀl2) (the vanishing direction, valid when the
// vanishing point is at infinity), oriented from T towards P; the tip is where the camera ray û of P′
// meets the line T + s d̂. tip_m is the midpoint of the closest points (A2–A3), tip_on_ray_m the
// paper's Eq. (1) |CP| = |CT| sin α / sin γ along û (the point C + t* û). valid is false when
// 1 − b² = sin²γ < 1e-6 (looking along the shaft) or the solution lies behind the camera or trocar.
struct VanishingPointEstimate {
  bool valid = false;
  Eigen::Vector3d tip_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d tip_on_ray_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double gamma_rad = 0, alpha_rad = 0, beta_rad = 0;
  double sin2_gamma = 0;
  double skew_m = 0;  // distance between the two closest points (A3)
};
VanishingPointEstimate tip_by_vanishing_point(const ShaftFeatures& f, const ToolGeometry& g);

// Method B (spec 4.2): tip_m is the cylinder-exact form (B3) t_k = r / (n̂_k·û), |CP| = (t1 + t2)/2,
// with n̂_k the unit silhouette-plane normals Kᵀl_k oriented towards the axis; tip_angle_m the
// exact-angle form (B1) |CP| = (D/2)/tan(α_w/2), tip_similar_m the paper's Eq. (2) CP = (D/w) CP′.
// B1/B2 treat the cut through P′ as an isosceles triangle of base D (small-angle in B2); on inclined
// shafts their bias is 0.1–0.3 % of |CP| (tool_geometry_test), B3 is exact. valid is false when
// w < 1 px.
struct WidthEstimate {
  bool valid = false;
  Eigen::Vector3d tip_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d tip_angle_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d tip_similar_m = Eigen::Vector3d::Zero();
  double width_px = 0;
};
WidthEstimate tip_by_apparent_width(const ShaftFeatures& f, const ToolGeometry& g);

// Feature noise levels for the fused estimator (1σ, ideal pixels).
struct FeatureNoise {
  double line_offset_px = 0.1;  // each edge line's offset at the tip
  double line_angle_rad = 1e-3; // each edge line's direction
};

// Fused estimate (the toolkit's own design, spec 9 "method fusion"):
//  1. depth along û by inverse-variance weighting of t_A = û·P_A and t_B = û·P_B, the variances
//     propagated to first order from the line noise (finite differences of A and B in each line's
//     offset and angle);
//  2. axis through T and that point, d̂_F;
//  3. the tip refined on that axis so that the cap sphere (radius D/2, centre T + s d̂_F) is tangent to
//     the ray of E′: |(T + s d̂_F) × ê| = D/2, the smaller root (the centre lies behind E′), which
//     removes the error of taking P′ half a width behind E′ in the image.
struct FusedEstimate {
  bool valid = false;
  Eigen::Vector3d tip_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double sigma_vanishing_point_m = 0, sigma_width_m = 0;  // propagated 1σ of t_A and t_B
};
FusedEstimate tip_fused(const ShaftFeatures& f, const ToolGeometry& g, const FeatureNoise& noise);

// First-order sensitivity of a method's tip to the features: |∂P/∂x_i| for x = (offset1, angle1,
// offset2, angle2, tip_u, tip_v) (m per px or per rad), lines turned about their foot points nearest P′.
// `method` 0 = vanishing point (A3), 1 = apparent width (B3).
Eigen::Matrix<double, 6, 1> tip_sensitivity(const ShaftFeatures& f, const ToolGeometry& g, int method);

// Perturbs a line by an offset (px, along its normal) and a rotation (rad) about its point nearest
// `pivot`.
Eigen::Vector3d perturb_line(const Eigen::Vector3d& line, const Eigen::Vector2d& pivot, double offset_px,
                             double angle_rad);

}  // namespace tessera::vision
