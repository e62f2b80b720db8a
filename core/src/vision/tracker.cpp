#include "tessera/vision/tracker.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "tessera/common/error.hpp"

namespace tessera::vision {
namespace {

float bilinear(const cv::Mat& img, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= img.cols || y0 + 1 >= img.rows) return NAN;
  const float ax = static_cast<float>(x - x0), ay = static_cast<float>(y - y0);
  const float* r0 = img.ptr<float>(y0);
  const float* r1 = img.ptr<float>(y0 + 1);
  return (1 - ax) * (1 - ay) * r0[x0] + ax * (1 - ay) * r0[x0 + 1] + (1 - ax) * ay * r1[x0] + ax * ay * r1[x0 + 1];
}

// Sub-pixel position of the largest value of f on samples at spacing h: parabola through the peak.
double parabolic_peak(const std::vector<double>& f, int i, double h) {
  if (i <= 0 || i + 1 >= static_cast<int>(f.size())) return i * h;
  const double den = f[i - 1] - 2 * f[i] + f[i + 1];
  return (i + (den < 0 ? 0.5 * (f[i - 1] - f[i + 1]) / den : 0.0)) * h;
}

Eigen::Vector3d line_through(const Eigen::Vector2d& p, const Eigen::Vector2d& dir) {
  const Eigen::Vector2d n(-dir.y(), dir.x());
  return {n.x(), n.y(), -n.dot(p)};
}

}  // namespace

const char* to_string(TrackStatus s) {
  switch (s) {
    case TrackStatus::kFound: return "found";
    case TrackStatus::kBlankFrame: return "blank frame";
    case TrackStatus::kNoTool: return "no tool";
    case TrackStatus::kEndOn: return "tool end-on to the camera";
    case TrackStatus::kTipOutOfView: return "tip outside the image";
    case TrackStatus::kEdgesNotFound: return "shaft edges not found";
  }
  return "unknown";
}

Tracker::Tracker(const TrackerParams& params) : params_(params) {
  params_.camera.validate();
  if (!(params.tool_diameter_m > 0) || !params.trocar_camera_m.allFinite())
    throw Error("tool diameter must be positive and the trocar point finite", ErrorContext{"", 0, "tracker", -1});
  const render::CameraModel& c = params_.camera;
  geometry_.K = c.K();
  geometry_.trocar_camera_m = params.trocar_camera_m;
  geometry_.diameter_m = params.tool_diameter_m;
  if (!c.distortion.is_zero()) {
    map_x_.create(c.height_px, c.width_px, CV_32F);
    map_y_.create(c.height_px, c.width_px, CV_32F);
    for (int v = 0; v < c.height_px; ++v)
      for (int u = 0; u < c.width_px; ++u) {
        const Eigen::Vector2d d = c.project(Eigen::Vector3d((u - c.cx_px) / c.fx_px, (v - c.cy_px) / c.fy_px, 1.0));
        map_x_.at<float>(v, u) = static_cast<float>(d.x());
        map_y_.at<float>(v, u) = static_cast<float>(d.y());
      }
  }
}

TrackResult Tracker::track(const cv::Mat& input) const {
  const render::CameraModel& cam = params_.camera;
  if (input.type() != CV_8UC3 || input.cols != cam.width_px || input.rows != cam.height_px)
    throw Error("frame must be 8-bit RGB of the camera's size", ErrorContext{"", 0, "tracker.image", -1});
  TrackResult res;
  cv::Mat rgb;
  if (map_x_.empty()) rgb = input;
  else cv::remap(input, rgb, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);

  // 1. Colour cue.
  std::vector<cv::Mat> ch;
  cv::split(rgb, ch);
  cv::Mat vmax, vmin, chroma;
  cv::max(ch[0], ch[1], vmax);
  cv::max(vmax, ch[2], vmax);
  cv::min(ch[0], ch[1], vmin);
  cv::min(vmin, ch[2], vmin);
  cv::subtract(vmax, vmin, chroma);
  cv::Scalar mean_v, sd_v;
  cv::meanStdDev(vmax, mean_v, sd_v);
  if (sd_v[0] < 4.0) {
    res.status = TrackStatus::kBlankFrame;
    return res;
  }
  cv::Mat limit, grey;
  cv::addWeighted(vmax, params_.grey_fraction, vmax, 0.0, params_.grey_offset, limit, CV_8U);
  grey = (chroma < limit) & (vmax > params_.min_value);
  cv::morphologyEx(grey, grey, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));

  // 2. Shaft component.
  // Components are labelled at half resolution (4x fewer pixels; the shaft is several pixels wide)
  // and measured in full-resolution pixels: x_full = 2 x_half + 1/2.
  cv::Mat grey_half, labels, stats, centroids;
  cv::resize(grey, grey_half, {}, 0.5, 0.5, cv::INTER_NEAREST);
  const int n = cv::connectedComponentsWithStats(grey_half, labels, stats, centroids, 8, CV_32S);
  const Eigen::Vector3d t_h = geometry_.K * params_.trocar_camera_m;  // t̃′, homogeneous
  auto dir_to_trocar = [&](const Eigen::Vector2d& m) {
    Eigen::Vector2d d = t_h.head<2>() - t_h.z() * m;
    if (t_h.z() < 0) d = -d;
    return d.normalized();
  };
  int best = -1;
  double best_area = 0, best_elong = 0, best_len = 0, best_wid = 0;
  Eigen::Vector2d best_mean = Eigen::Vector2d::Zero();
  bool saw_blob = false;
  // Second moments of every component in one pass over the label image.
  std::vector<Eigen::Vector3d> second(n, Eigen::Vector3d::Zero());  // Σx², Σxy, Σy²
  for (int y = 0; y < labels.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    for (int x = 0; x < labels.cols; ++x)
      if (l[x] > 0) second[l[x]] += Eigen::Vector3d(double(x) * x, double(x) * y, double(y) * y);
  }
  for (int k = 1; k < n; ++k) {
    const int area_half = stats.at<int>(k, cv::CC_STAT_AREA);
    const double area = 4.0 * area_half;
    if (area < params_.min_shaft_area_px) continue;
    saw_blob = true;
    const Eigen::Vector2d mh(centroids.at<double>(k, 0), centroids.at<double>(k, 1));
    const Eigen::Vector2d mean = 2 * mh + Eigen::Vector2d::Constant(0.5);
    Eigen::Matrix2d cov;
    cov << second[k][0] / area_half - mh.x() * mh.x(), second[k][1] / area_half - mh.x() * mh.y(),
        second[k][1] / area_half - mh.x() * mh.y(), second[k][2] / area_half - mh.y() * mh.y();
    cov *= 4.0;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
    const double len = std::sqrt(12 * std::max(es.eigenvalues()[1], 0.0));
    const double wid = std::sqrt(12 * std::max(es.eigenvalues()[0], 1e-9));
    const Eigen::Vector2d axis = es.eigenvectors().col(1);
    const double angle = std::acos(std::min(1.0, std::abs(axis.dot(dir_to_trocar(mean)))));
    if (angle > 2 * params_.cone_rad) continue;
    if (area > best_area) {
      best = k, best_area = area, best_elong = len / wid, best_mean = mean, best_len = len, best_wid = wid;
    }
  }
  if (best < 0) {
    res.status = saw_blob ? TrackStatus::kEndOn : TrackStatus::kNoTool;
    res.confidence = saw_blob ? 0.1 : 0.0;
    return res;
  }
  if (best_elong < params_.min_elongation) {
    res.status = TrackStatus::kEndOn;
    res.confidence = 0.1 * best_elong / params_.min_elongation;
    return res;
  }
  // The rest works in the component's bounding box grown by 10 px (offset o), in full-image
  // coordinates for every point and line.
  const int margin = 10;
  const int rx0 = std::max(0, 2 * stats.at<int>(best, cv::CC_STAT_LEFT) - margin);
  const int ry0 = std::max(0, 2 * stats.at<int>(best, cv::CC_STAT_TOP) - margin);
  const int rx1 = std::min(cam.width_px, 2 * (stats.at<int>(best, cv::CC_STAT_LEFT) + stats.at<int>(best, cv::CC_STAT_WIDTH)) + margin);
  const int ry1 = std::min(cam.height_px, 2 * (stats.at<int>(best, cv::CC_STAT_TOP) + stats.at<int>(best, cv::CC_STAT_HEIGHT)) + margin);
  const cv::Rect roi(rx0, ry0, rx1 - rx0, ry1 - ry0);
  const Eigen::Vector2d o(rx0, ry0);
  // Full-resolution shaft mask: the grey pixels whose half-resolution (dilated) label is the shaft's.
  cv::Mat mine = labels == best, mine_full;
  cv::dilate(mine, mine, cv::Mat());
  cv::resize(mine, mine_full, grey.size(), 0, 0, cv::INTER_NEAREST);
  cv::Mat shaft = grey(roi) & mine_full(roi);

  // 3. Hough lines on the band around the component, restricted by the trocar direction.
  cv::Mat blurred, edges, band, inner;
  cv::GaussianBlur(chroma(roi), blurred, {5, 5}, 1.0, 1.0, cv::BORDER_REPLICATE);
  cv::Canny(blurred, edges, params_.canny_low, params_.canny_high);
  cv::dilate(shaft, band, cv::Mat(), {-1, -1}, 3);
  cv::erode(shaft, inner, cv::Mat(), {-1, -1}, 3);
  band &= ~inner;
  edges &= band;
  // The Hough accumulator spans only normal angles θ within cone_rad of the normal of the direction
  // to t̃′ (split in two where that range wraps past 0 or π).
  const Eigen::Vector2d toward = dir_to_trocar(best_mean);
  std::vector<cv::Vec3f> hough;  // ρ, θ, votes
  {
    double theta0 = std::atan2(toward.x(), -toward.y());  // the normal (−t_y, t_x) as (cos θ, sin θ)
    theta0 = std::fmod(theta0 + 2 * M_PI, M_PI);
    const double lo = theta0 - params_.cone_rad, hi = theta0 + params_.cone_rad;
    const int votes = std::max(20, static_cast<int>(0.25 * best_len));
    std::vector<cv::Vec3f> part;
    auto run = [&](double a, double b) {
      cv::HoughLines(edges, part, 1, CV_PI / 360, votes, 0, 0, a, b);
      hough.insert(hough.end(), part.begin(), part.end());
    };
    if (lo < 0) run(0, hi), run(lo + M_PI, M_PI);
    else if (hi > M_PI) run(lo, M_PI), run(0, hi - M_PI);
    else run(lo, hi);
    std::stable_sort(hough.begin(), hough.end(), [](const cv::Vec3f& a, const cv::Vec3f& b) { return a[2] > b[2]; });
  }
  Eigen::Vector3d coarse[2];
  bool have[2] = {false, false};
  for (const cv::Vec3f& hl : hough) {
    const Eigen::Vector2d ln(std::cos(hl[1]), std::sin(hl[1]));
    const Eigen::Vector3d l(ln.x(), ln.y(), -hl[0] - ln.dot(o));
    const Eigen::Vector2d dir(-l.y(), l.x());
    if (std::acos(std::min(1.0, std::abs(dir.dot(toward)))) > params_.cone_rad) continue;
    const double dist = l.head<2>().dot(best_mean) + l.z();
    if (std::abs(dist) > best_wid + 4) continue;
    // Side: sign of the offset of the centroid relative to the line, in the frame of `toward`.
    const Eigen::Vector2d normal(-toward.y(), toward.x());
    const int side = (l.head<2>().dot(normal) * dist) > 0 ? 0 : 1;
    if (!have[side]) coarse[side] = l, have[side] = true;
    if (have[0] && have[1]) break;
  }
  if (!(have[0] && have[1])) {
    res.status = TrackStatus::kEdgesNotFound;
    res.confidence = 0.2;
    return res;
  }

  // 4. Sub-pixel refinement along each coarse line.
  cv::Mat gx, gy;
  cv::Mat bf;
  blurred.convertTo(bf, CV_32F);
  cv::Sobel(bf, gx, CV_32F, 1, 0, 3, 1.0 / 8);
  cv::Sobel(bf, gy, CV_32F, 0, 1, 3, 1.0 / 8);
  // Extent of the shaft along the axis direction (from the trocar side to the far end).
  Eigen::Vector2d a_dir = -toward;  // towards the tip
  double s_lo = 1e300, s_hi = -1e300;
  std::vector<cv::Point> pts;
  cv::findNonZero(shaft, pts);
  for (cv::Point& p : pts) {
    p += cv::Point(rx0, ry0);
    const double s = a_dir.dot(Eigen::Vector2d(p.x, p.y) - best_mean);
    s_lo = std::min(s_lo, s), s_hi = std::max(s_hi, s);
  }
  Eigen::Vector3d fine[2];
  for (int k = 0; k < 2; ++k) {
    Eigen::Vector3d l = coarse[k];
    for (int pass = 0; pass < 2; ++pass) {
      const Eigen::Vector2d n = l.head<2>();
      const Eigen::Vector2d dir(-n.y(), n.x());
      const Eigen::Vector2d foot = best_mean - (n.dot(best_mean) + l.z()) * n;
      // Outward normal: away from the centroid (chroma rises from shaft to tissue).
      const double out = (n.dot(best_mean) + l.z()) > 0 ? -1.0 : 1.0;
      const double half = pass == 0 ? 4.0 : 2.0, h = 0.25;
      std::vector<cv::Point2f> edge_pts;
      // The line point at axis coordinate s (along a_dir from the centroid), stopping 1.5 widths
      // before the far end, where the cap's silhouette bends away from the line.
      for (double s = s_lo + 2; s < s_hi - 1.5 * best_wid; s += 1.0) {
        const Eigen::Vector2d base = foot + (s - a_dir.dot(foot - best_mean)) / a_dir.dot(dir) * dir;
        std::vector<double> prof;
        bool ok = true;
        for (double t = -half; t <= half + 1e-9; t += h) {
          const Eigen::Vector2d q = base + out * t * n;
          const float vx = bilinear(gx, q.x() - o.x(), q.y() - o.y()), vy = bilinear(gy, q.x() - o.x(), q.y() - o.y());
          if (std::isnan(vx)) { ok = false; break; }
          prof.push_back(out * (vx * n.x() + vy * n.y()));
        }
        if (!ok) continue;
        const int i = static_cast<int>(std::max_element(prof.begin(), prof.end()) - prof.begin());
        if (prof[i] < 2.0) continue;
        const double t = parabolic_peak(prof, i, h) - half;
        const Eigen::Vector2d q = base + out * t * n;
        edge_pts.emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()));
      }
      if (edge_pts.size() < 10) {
        res.status = TrackStatus::kEdgesNotFound;
        res.confidence = 0.2;
        return res;
      }
      cv::Vec4f fit;
      cv::fitLine(edge_pts, fit, cv::DIST_HUBER, 0, 0.01, 0.01);
      l = line_through({fit[2], fit[3]}, {fit[0], fit[1]});
      if (pass == 1) {
        double ss = 0;
        for (const cv::Point2f& p : edge_pts) ss += std::pow(l.x() * p.x + l.y() * p.y + l.z(), 2);
        res.edge_rms_px[k] = std::sqrt(ss / edge_pts.size());
        res.edge_points[k] = static_cast<int>(edge_pts.size());
      }
    }
    fine[k] = l;
  }

  // 5. Image axis (bisector), tip end E′, tip P′ and width.
  Eigen::Vector2d d1(-fine[0].y(), fine[0].x()), d2(-fine[1].y(), fine[1].x());
  if (d1.dot(a_dir) < 0) d1 = -d1;
  if (d2.dot(a_dir) < 0) d2 = -d2;
  a_dir = (d1 + d2).normalized();
  const Eigen::Vector2d perp(-a_dir.y(), a_dir.x());
  // Midpoint between the lines at the centroid's cross-section.
  auto hit = [&](const Eigen::Vector3d& l, const Eigen::Vector2d& p, const Eigen::Vector2d& dir) {
    const double den = l.head<2>().dot(dir);
    return Eigen::Vector2d(p - (l.head<2>().dot(p) + l.z()) / den * dir);
  };
  const Eigen::Vector2d mid = 0.5 * (hit(fine[0], best_mean, perp) + hit(fine[1], best_mean, perp));
  // E′: the strongest chroma rise along the axis within 4 px of the grey region's far end.
  double s_end = -1e300;
  for (const cv::Point& p : pts) s_end = std::max(s_end, a_dir.dot(Eigen::Vector2d(p.x, p.y) - mid));
  const double h = 0.25;
  std::vector<double> prof;
  bool inside = true;
  for (double t = -4; t <= 4 + 1e-9; t += h) {
    const Eigen::Vector2d q = mid + (s_end + t) * a_dir;
    const float vx = bilinear(gx, q.x() - o.x(), q.y() - o.y()), vy = bilinear(gy, q.x() - o.x(), q.y() - o.y());
    if (std::isnan(vx)) { inside = false; break; }
    prof.push_back(vx * a_dir.x() + vy * a_dir.y());
  }
  const Eigen::Vector2d coarse_end = mid + s_end * a_dir;
  const double border = 3.0;
  if (!inside || coarse_end.x() < border || coarse_end.y() < border || coarse_end.x() > cam.width_px - 1 - border ||
      coarse_end.y() > cam.height_px - 1 - border) {
    res.status = TrackStatus::kTipOutOfView;
    res.confidence = 0.3;
    return res;
  }
  const int imax = static_cast<int>(std::max_element(prof.begin(), prof.end()) - prof.begin());
  const Eigen::Vector2d end = mid + (s_end - 4 + parabolic_peak(prof, imax, h)) * a_dir;
  auto width_at = [&](const Eigen::Vector2d& p, Eigen::Vector2d& e1, Eigen::Vector2d& e2) {
    e1 = hit(fine[0], p, perp);
    e2 = hit(fine[1], p, perp);
    return (e1 - e2).norm();
  };
  Eigen::Vector2d e1, e2;
  double w = width_at(end, e1, e2);
  Eigen::Vector2d tip = end - 0.5 * w * a_dir;
  w = width_at(tip, e1, e2);
  tip = end - 0.5 * w * a_dir;
  w = width_at(tip, e1, e2);
  // Centre the tip between the edges.
  tip = 0.5 * (e1 + e2);

  res.features = {fine[0], fine[1], tip, end, e1, e2};
  res.width_px = w;
  res.vanishing_point = tip_by_vanishing_point(res.features, geometry_);
  res.apparent_width = tip_by_apparent_width(res.features, geometry_);
  FeatureNoise noise = params_.noise;
  const double rms = std::max(0.05, 0.5 * (res.edge_rms_px[0] + res.edge_rms_px[1]));
  const int npts = std::max(2, std::min(res.edge_points[0], res.edge_points[1]));
  // From the fit when not given: the standard errors of a line's offset (4σ²/N at an end of the
  // support) and slope (12σ²/N³), floored by the systematic errors seen on noise-free renders
  // (0.03 px, 1 mrad: aliasing and the cap's silhouette).
  if (noise.line_offset_px <= 0) noise.line_offset_px = std::max(0.03, rms * std::sqrt(4.0 / npts));
  if (noise.line_angle_rad <= 0) noise.line_angle_rad = std::max(1e-3, rms * std::sqrt(12.0 / npts) / npts);
  res.fused = tip_fused(res.features, geometry_, noise);
  res.found = res.apparent_width.valid && res.fused.valid;
  res.status = res.found ? TrackStatus::kFound : TrackStatus::kEdgesNotFound;
  // Confidence: edge support relative to the visible length, fit quality, and agreement of the two
  // silhouette lines' lengths.
  const double support = std::min(1.0, std::min(res.edge_points[0], res.edge_points[1]) / std::max(1.0, best_len - 2 * w));
  const double quality = std::exp(-rms / 0.5);
  res.confidence = res.found ? std::clamp(support * quality, 0.0, 1.0) : 0.2;
  return res;
}

}  // namespace tessera::vision
