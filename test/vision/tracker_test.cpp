// Tracker on noise-free renders of the laparoscopic scene at known poses, and robustness frames.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <random>

#include "cylinder_features.hpp"
#include "tessera/common/error.hpp"
#include "tessera/render/laparoscopy.hpp"
#include "tessera/vision/tracker.hpp"

using namespace tessera;

namespace {

cv::Mat to_mat(const render::Frame& f) {
  return cv::Mat(f.height_px, f.width_px, CV_8UC3, const_cast<std::uint8_t*>(f.rgb.data())).clone();
}

vision::TrackerParams params_for(const render::LapScene& scene) {
  vision::TrackerParams p;
  p.camera = scene.spec().camera;
  p.trocar_camera_m = scene.trocar_camera_m();
  p.tool_diameter_m = scene.spec().instrument.diameter_m;
  return p;
}

// 20 board points spread over the visible board, in board-plane coordinates (m).
std::vector<Eigen::Vector2d> twenty_poses() {
  std::vector<Eigen::Vector2d> p;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> x(-0.04, 0.03), y(-0.03, 0.03);
  for (int i = 0; i < 20; ++i) p.emplace_back(x(rng), y(rng));
  return p;
}

Eigen::Vector3d board_point(const render::LapScene& s, const Eigen::Vector2d& xy) {
  const Eigen::Vector3d n = s.spec().board_normal.normalized();
  const Eigen::Vector3d e1 = Eigen::Vector3d::UnitX(), e2 = n.cross(e1);
  return s.spec().board_centre_m + xy.x() * e1 + xy.y() * e2;
}

}  // namespace

TEST(Tracker, TwentyNoiseFreePoses) {
  for (double diameter : {0.005, 0.01}) {
    render::LapScene scene(render::default_lap_scene(diameter));
    const vision::Tracker tracker(params_for(scene));
    double worst_b = 0, worst_f = 0, worst_a = 0;
    int i = 0;
    for (const Eigen::Vector2d& xy : twenty_poses()) {
      scene.set_tool(scene.state_touching_board(board_point(scene, xy), 0.3 * i++));
      const vision::TrackResult r = tracker.track(to_mat(scene.render()));
      ASSERT_TRUE(r.found) << vision::to_string(r.status) << " at pose " << i;
      const Eigen::Vector3d truth = scene.tip_camera_m();
      const double eb = (r.apparent_width.tip_m - truth).norm(), ef = (r.fused.tip_m - truth).norm();
      const double ea = (r.vanishing_point.tip_m - truth).norm();
      std::printf("D=%.0f mm pose %2d: w=%.2f px  A %.2f  B3 %.2f  B1 %.2f  F %.2f mm  conf %.2f\n", diameter * 1e3, i,
                  r.width_px, ea * 1e3, eb * 1e3, (r.apparent_width.tip_angle_m - truth).norm() * 1e3, ef * 1e3,
                  r.confidence);
      worst_b = std::max(worst_b, eb), worst_f = std::max(worst_f, ef), worst_a = std::max(worst_a, ea);
      // Vanishing-point error bound from the rendered edge errors: to first order
      // |δP_A| ≤ Σ_i |∂P/∂x_i| |δx_i| over each edge's offset and angle and the tip pixel, the
      // sensitivities taken at the exact features (tool_geometry.hpp, tip_sensitivity).
      const vision::ToolGeometry g{scene.spec().camera.K(), scene.trocar_camera_m(), diameter};
      const vision::ShaftFeatures exact =
          vision::cylinder_features(g.K, truth, scene.axis_camera(), 0.5 * diameter);
      const Eigen::Matrix<double, 6, 1> sens = vision::tip_sensitivity(exact, g, 0);
      Eigen::Matrix<double, 6, 1> delta;
      const Eigen::Vector3d measured[2] = {r.features.line1, r.features.line2};
      const Eigen::Vector3d truth_lines[2] = {exact.line1, exact.line2};
      for (int k = 0; k < 2; ++k) {
        // Pair each measured edge with the nearer exact one, normals aligned.
        const Eigen::Vector3d& t = truth_lines[k];
        auto gap = [&](const Eigen::Vector3d& l) {
          const Eigen::Vector2d foot = exact.tip_px - (t.head<2>().dot(exact.tip_px) + t.z()) * t.head<2>();
          return std::abs(l.head<2>().dot(foot) + l.z());
        };
        Eigen::Vector3d m = gap(measured[0]) < gap(measured[1]) ? measured[0] : measured[1];
        if (m.head<2>().dot(t.head<2>()) < 0) m = -m;
        const Eigen::Vector2d foot = exact.tip_px - (t.head<2>().dot(exact.tip_px) + t.z()) * t.head<2>();
        delta[2 * k] = -(m.head<2>().dot(foot) + m.z());
        delta[2 * k + 1] = std::atan2(t.x() * m.y() - t.y() * m.x(), t.head<2>().dot(m.head<2>()));
      }
      delta.tail<2>() = r.features.tip_px - exact.tip_px;
      const double bound = sens.cwiseProduct(delta.cwiseAbs()).sum();
      EXPECT_LE(ea, 1.25 * bound + 1e-4) << "pose " << i << ": bound " << bound * 1e3 << " mm";
    }
    std::printf("worst: A %.2f B3 %.2f F %.2f mm\n", worst_a * 1e3, worst_b * 1e3, worst_f * 1e3);
    EXPECT_LT(worst_b, 1e-3);
    EXPECT_LT(worst_f, 1e-3);
  }
}

TEST(Tracker, DistortionIsUndoneBeforeEstimation) {
  render::LapSceneSpec spec = render::default_lap_scene(0.005);
  spec.camera.distortion.k1 = -0.3;  // barrel, with k2 keeping the radial map monotonic to the corners
  spec.camera.distortion.k2 = 0.1;
  render::LapScene scene(spec);
  const vision::Tracker tracker(params_for(scene));
  vision::TrackerParams ignoring = params_for(scene);
  ignoring.camera.distortion = {};
  const vision::Tracker naive(ignoring);
  double worst = 0, worst_naive = 0;
  for (const Eigen::Vector2d& xy : {Eigen::Vector2d(-0.035, 0.02), Eigen::Vector2d(0.0, -0.025), Eigen::Vector2d(-0.03, -0.02)}) {
    scene.set_tool(scene.state_touching_board(board_point(scene, xy)));
    const cv::Mat img = to_mat(scene.render());
    const vision::TrackResult r = tracker.track(img), rn = naive.track(img);
    ASSERT_TRUE(r.found) << vision::to_string(r.status);
    worst = std::max(worst, (r.apparent_width.tip_m - scene.tip_camera_m()).norm());
    if (rn.found) worst_naive = std::max(worst_naive, (rn.apparent_width.tip_m - scene.tip_camera_m()).norm());
    else worst_naive = INFINITY;
  }
  std::printf("k1 = -0.3, k2 = 0.1: B3 worst %.2f mm undistorted, %.2f mm ignoring distortion\n", worst * 1e3, worst_naive * 1e3);
  EXPECT_LT(worst, 1e-3);
  EXPECT_GT(worst_naive, 3 * worst);
}

TEST(Tracker, NotFoundFramesCarryAStatusAndLowConfidence) {
  render::LapSceneSpec spec = render::default_lap_scene(0.005);
  spec.camera = render::CameraModel::from_horizontal_fov(320, 240, 70.0 * M_PI / 180);
  render::LapScene scene(spec);
  const vision::Tracker tracker(params_for(scene));
  // Black and saturated frames.
  for (int level : {0, 255}) {
    const vision::TrackResult r = tracker.track(cv::Mat(240, 320, CV_8UC3, cv::Scalar::all(level)));
    EXPECT_FALSE(r.found);
    EXPECT_EQ(r.status, vision::TrackStatus::kBlankFrame);
    EXPECT_EQ(r.confidence, 0.0);
  }
  // No tool.
  scene.renderer().set_visible(scene.tool_id(), false);
  vision::TrackResult r = tracker.track(to_mat(scene.render()));
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.status, vision::TrackStatus::kNoTool) << vision::to_string(r.status);
  EXPECT_LE(r.confidence, 0.3);
  scene.renderer().set_visible(scene.tool_id(), true);
  // Tip beyond the left border: the shaft crosses the image.
  scene.set_tool(scene.state_touching_board(board_point(scene, {-0.12, 0.0})));
  r = tracker.track(to_mat(scene.render()));
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.status, vision::TrackStatus::kTipOutOfView) << vision::to_string(r.status);
  EXPECT_LE(r.confidence, 0.3);
  // Wrong size is an Error.
  EXPECT_THROW(tracker.track(cv::Mat(10, 10, CV_8UC3)), tessera::Error);
}

TEST(Tracker, EndOnViewIsNotAWildPose) {
  // Trocar almost on the optical axis behind the tip: the camera looks down the shaft.
  render::LapSceneSpec spec = render::default_lap_scene(0.005);
  spec.camera = render::CameraModel::from_horizontal_fov(320, 240, 70.0 * M_PI / 180);
  spec.T_world_trocar = Eigen::Isometry3d::Identity();
  spec.T_world_trocar.translation() << 0.004, 0.003, 0.01;
  render::LapScene scene(spec);
  const vision::Tracker tracker(params_for(scene));
  scene.set_tool(render::trocar_state_for_tip(spec.T_world_trocar, {0.0, 0.0, 0.1}));
  const vision::TrackResult r = tracker.track(to_mat(scene.render()));
  std::printf("end-on: %s, confidence %.2f\n", vision::to_string(r.status), r.confidence);
  if (r.found) {
    EXPECT_LT((r.fused.tip_m - scene.tip_camera_m()).norm(), 5e-3);
  } else {
    EXPECT_LE(r.confidence, 0.3);
  }
}
