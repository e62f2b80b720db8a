// vision::Tracker — finds a laparoscopic instrument's shaft in an endoscope frame and locates its
// tip in 3D by the vanishing-point, apparent-width and fused estimators (tool_geometry.hpp).
//
// Pipeline (spec Sect. 5), all in ideal pixels after undoing lens distortion with cv::remap:
//  1. colour cue: chroma = max(R,G,B) − min(R,G,B); the metal shaft is grey (chroma below
//     grey_fraction·value + grey_offset), tissue is not;
//  2. the grey connected components; the shaft is the largest elongated one whose principal axis
//     points at the projected trocar t̃′ = K T (tested homogeneously: the direction to t̃′ from a point
//     m is t̃′₁₂ − t̃′₃ m, valid when t̃′ is at infinity or behind the camera);
//  3. Canny edges of the chroma image in a band around that component, Hough lines (ρ, θ) kept only
//     within cone_rad of the direction to t̃′ (Voros et al., BIOROB 2006): the strongest on each side;
//  4. each edge refined to sub-pixel: gradient peaks along the normal (parabolic interpolation),
//     robust line fit (cv::fitLine, Huber);
//  5. the image axis is the bisector; E′ the end of the grey region along it (sub-pixel gradient
//     peak); P′ = E′ − (w/2)·axis; the width w between the edges perpendicular to the axis at P′.
// Failures (blank frame, no shaft, end-on view, tip outside the image, edges not found) give
// found = false, a status and a confidence in [0, 1]; never a pose.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>

#include "tessera/render/camera.hpp"
#include "tessera/vision/tool_geometry.hpp"

namespace tessera::vision {

struct TrackerParams {
  render::CameraModel camera;
  Eigen::Vector3d trocar_camera_m = Eigen::Vector3d::Zero();
  double tool_diameter_m = 0.005;
  double grey_fraction = 0.15;     // chroma / value below which a pixel is metal
  double grey_offset = 6.0;        // chroma offset (8-bit levels) for sensor noise
  double min_value = 25.0;         // darker pixels are not classified
  double min_shaft_area_px = 150;  // smallest shaft region
  double min_elongation = 2.5;     // length / width of the shaft region
  double cone_rad = 0.2;           // Hough restriction around the direction to t̃′
  double canny_low = 15, canny_high = 45;
  FeatureNoise noise{0, 0};        // fused estimator's weights; a 0 entry is taken from the edge fits
};

enum class TrackStatus { kFound, kBlankFrame, kNoTool, kEndOn, kTipOutOfView, kEdgesNotFound };
const char* to_string(TrackStatus s);

struct TrackResult {
  TrackStatus status = TrackStatus::kNoTool;
  bool found = false;
  double confidence = 0;           // in [0, 1]
  ShaftFeatures features;          // ideal pixels
  double width_px = 0;
  double edge_rms_px[2] = {0, 0};  // residual of each edge fit
  int edge_points[2] = {0, 0};
  VanishingPointEstimate vanishing_point;
  WidthEstimate apparent_width;
  FusedEstimate fused;
};

class Tracker {
 public:
  explicit Tracker(const TrackerParams& params);  // Error on invalid camera / diameter
  const TrackerParams& params() const { return params_; }
  // rgb: CV_8UC3 in R, G, B order, camera.width_px × camera.height_px (Error otherwise).
  TrackResult track(const cv::Mat& rgb) const;

 private:
  TrackerParams params_;
  cv::Mat map_x_, map_y_;  // ideal pixel -> distorted pixel, empty without distortion
  ToolGeometry geometry_;
};

}  // namespace tessera::vision
