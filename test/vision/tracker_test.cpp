// Tracker on noise-free renders of the laparoscopic scene at known poses, and robustness frames.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <random>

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
    }
    std::printf("worst: A %.2f B3 %.2f F %.2f mm\n", worst_a * 1e3, worst_b * 1e3, worst_f * 1e3);
    EXPECT_LT(worst_b, 1e-3);
    EXPECT_LT(worst_f, 1e-3);
  }
}
