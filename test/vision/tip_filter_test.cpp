// TipFilter: beats the per-frame fused estimate on a noisy rendered sequence (against the rendered
// ground truth), gates outliers, restarts after a real jump, refuses bad input.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <random>

#include "tessera/common/error.hpp"
#include "tessera/render/laparoscopy.hpp"
#include "tessera/vision/tip_filter.hpp"
#include "tessera/vision/tracker.hpp"

using namespace tessera;

namespace {

vision::TrackResult measured(const Eigen::Vector3d& tip_m, double sigma_m) {
  vision::TrackResult r;
  r.found = true;
  r.status = vision::TrackStatus::kFound;
  r.fused.valid = true;
  r.fused.tip_m = tip_m;
  r.fused.sigma_vanishing_point_m = 3 * sigma_m;
  r.fused.sigma_width_m = sigma_m;
  return r;
}

const Eigen::Vector3d kTrocar(0.08, -0.06, 0.02);

// A smooth, slow tip path in the trocar's reach: 40 mm sweep across and 20 mm in depth.
Eigen::Vector3d path(double t) {
  return Eigen::Vector3d(0.02 * std::sin(0.5 * t), 0.01 * std::cos(0.4 * t), 0.1 + 0.01 * std::sin(0.3 * t));
}

}  // namespace

TEST(TipFilter, BeatsThePerFrameFusedEstimateOnANoisyRenderedSequence) {
  // 640×480 renders with strong sensor noise (6 levels, no blur) of the tip sliding over the 30° board
  // at 25 frames/s: the filter's RMS 3D error against the rendered truth must be clearly below the
  // per-frame fused estimate's (measured: 0.41 vs 0.52 mm). Only the frame-to-frame part of the error
  // can be filtered; the pose-dependent bias (0.37 mm RMS noise-free, more with blur) stays.
  render::LapScene scene(render::default_lap_scene(0.005));
  scene.renderer().set_sensor({0.0, 6.0, 5});
  vision::TrackerParams tp;
  tp.camera = scene.spec().camera;
  tp.trocar_camera_m = scene.trocar_camera_m();
  const vision::Tracker tracker(tp);
  vision::TipFilter filter(tp.trocar_camera_m, tp.camera.fx_px);
  const Eigen::Vector3d n = scene.spec().board_normal.normalized(), e1 = Eigen::Vector3d::UnitX(), e2 = n.cross(e1);
  double se_fused = 0, se_filtered = 0;
  int count = 0;
  const int frames = 50;
  for (int i = 0; i < frames; ++i) {
    const double t = i / 25.0;
    scene.set_tool(scene.state_touching_board(scene.spec().board_centre_m + 0.025 * std::sin(1.5 * t) * e1 +
                                              0.015 * std::cos(1.1 * t) * e2));
    render::Frame f = scene.render();
    const vision::TrackResult r = tracker.track(cv::Mat(f.height_px, f.width_px, CV_8UC3, f.rgb.data()));
    const vision::FilteredTip out = filter.update(t, &r);
    ASSERT_TRUE(r.found) << vision::to_string(r.status) << " frame " << i;
    ASSERT_TRUE(out.valid);
    const Eigen::Vector3d truth = scene.tip_camera_m();
    se_fused += (r.fused.tip_m - truth).squaredNorm();
    se_filtered += (out.tip_m - truth).squaredNorm();
    ++count;
  }
  const double rms_fused = std::sqrt(se_fused / count), rms_filtered = std::sqrt(se_filtered / count);
  std::printf("RMS 3D tip error over %d noisy frames: fused %.3f mm, filtered %.3f mm\n", count, 1e3 * rms_fused,
              1e3 * rms_filtered);
  EXPECT_LT(rms_filtered, 0.9 * rms_fused);
}

TEST(TipFilter, GatesAnOutlierAndRestartsAfterAJump) {
  vision::TipFilter filter(kTrocar, 457.0);
  // Measurements with the filter's noise model: 0.3 mm along the camera ray, 0.3 px across it.
  std::mt19937 rng(1);
  std::normal_distribution<double> gauss(0, 1);
  auto noisy = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d u = p.normalized(), a = u.unitOrthogonal(), b = u.cross(a);
    const double lateral = p.norm() * 0.3 / 457.0;
    return Eigen::Vector3d(p + 0.3e-3 * gauss(rng) * u + lateral * (gauss(rng) * a + gauss(rng) * b));
  };
  const double dt = 0.04;
  int i = 0;
  for (; i < 40; ++i) {
    const Eigen::Vector3d truth = path(i * dt);
    const vision::TrackResult r = measured(noisy(truth), 0.3e-3);
    const vision::FilteredTip out = filter.update(i * dt, &r);
    ASSERT_TRUE(out.valid && out.measurement_used) << "frame " << i;
  }
  // One wild measurement 15 mm off along the ray: not used, the output stays within 1 mm.
  {
    const Eigen::Vector3d truth = path(i * dt);
    const vision::TrackResult wild = measured(truth * (1 + 0.015 / truth.norm()), 0.3e-3);
    const vision::FilteredTip out = filter.update(i * dt, &wild);
    EXPECT_FALSE(out.measurement_used);
    EXPECT_GT(out.innovation_chi2, 16.27);
    EXPECT_LT((out.tip_m - truth).norm(), 1e-3);
    ++i;
  }
  // Frames without a measurement: prediction only.
  const vision::FilteredTip coast = filter.update(i * dt, nullptr);
  EXPECT_TRUE(coast.valid);
  EXPECT_FALSE(coast.measurement_used);
  EXPECT_LT((coast.tip_m - path(i * dt)).norm(), 1e-3);
  ++i;
  const vision::TrackResult good = measured(path(i * dt), 0.3e-3);
  EXPECT_TRUE(filter.update(i * dt, &good).measurement_used);
  ++i;
  // The tool really jumps 20 mm sideways and stays: the max_rejections-th consecutive rejection
  // restarts the filter on that frame, and it follows from there.
  const Eigen::Vector3d jump(0.02, 0, 0);
  vision::FilteredTip out;
  int first_used = -1;
  for (int k = 0; k < 8; ++k, ++i) {
    const vision::TrackResult r = measured(path(i * dt) + jump, 0.3e-3);
    out = filter.update(i * dt, &r);
    if (out.measurement_used && first_used < 0) first_used = k;
  }
  EXPECT_EQ(first_used, vision::TipFilterParams{}.max_rejections - 1);
  EXPECT_LT((out.tip_m - (path((i - 1) * dt) + jump)).norm(), 1e-3);
}

TEST(TipFilter, RefusesBadInput) {
  EXPECT_THROW(vision::TipFilter(Eigen::Vector3d(NAN, 0, 0), 500.0), Error);
  EXPECT_THROW(vision::TipFilter(kTrocar, 0.0), Error);
  vision::TipFilter filter(kTrocar, 500.0);
  EXPECT_FALSE(filter.update(0.0, nullptr).valid);  // nothing measured yet
  const vision::TrackResult r = measured(path(0), 0.3e-3);
  EXPECT_TRUE(filter.update(1.0, &r).valid);
  EXPECT_THROW(filter.update(0.5, &r), Error);  // time went backwards
  EXPECT_THROW(filter.update(NAN, &r), Error);
  vision::TrackResult lost;  // not found: predict only
  EXPECT_FALSE(filter.update(1.1, &lost).measurement_used);
}
