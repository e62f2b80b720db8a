// Laparoscopic scene: trocar kinematics, the rendered tool against its analytic projection.
#include <gtest/gtest.h>

#include <cmath>

#include "tessera/common/error.hpp"
#include "tessera/render/laparoscopy.hpp"

using namespace tessera::render;

TEST(Laparoscopy, TrocarKinematicsRoundTripAndPivot) {
  const LapSceneSpec spec = default_lap_scene();
  const TrocarState s{0.21, -0.33, 0.117, 0.8};
  const Eigen::Isometry3d T = tool_pose(spec.T_world_trocar, s);
  // The tip lies insertion_m from the pivot, and the axis passes through the pivot.
  EXPECT_NEAR((T.translation() - spec.T_world_trocar.translation()).norm(), 0.117, 1e-15);
  const Eigen::Vector3d back = T.translation() - 0.117 * T.linear().col(2);
  EXPECT_NEAR((back - spec.T_world_trocar.translation()).norm(), 0.0, 1e-15);
  const TrocarState r = trocar_state_for_tip(spec.T_world_trocar, T.translation(), 0.8);
  EXPECT_NEAR(r.pitch_rad, 0.21, 1e-12);
  EXPECT_NEAR(r.yaw_rad, -0.33, 1e-12);
  EXPECT_NEAR(r.insertion_m, 0.117, 1e-15);
  // Roll does not move the tip.
  EXPECT_NEAR((tool_pose(spec.T_world_trocar, {0.21, -0.33, 0.117, -2.0}).translation() - T.translation()).norm(), 0, 1e-15);
  EXPECT_THROW(trocar_state_for_tip(spec.T_world_trocar, spec.T_world_trocar.translation()), tessera::Error);
  // A commanded pose gives back pitch, yaw, insertion and roll.
  const TrocarState p = trocar_state_for_tool_pose(spec.T_world_trocar, T);
  EXPECT_NEAR(p.pitch_rad, 0.21, 1e-12);
  EXPECT_NEAR(p.yaw_rad, -0.33, 1e-12);
  EXPECT_NEAR(p.insertion_m, 0.117, 1e-15);
  EXPECT_NEAR(p.roll_rad, 0.8, 1e-12);
}

TEST(Laparoscopy, RenderedShaftWidthMatchesProjection) {
  LapSceneSpec spec = default_lap_scene(0.01);
  spec.camera = CameraModel::from_horizontal_fov(320, 240, 70.0 * M_PI / 180);
  LapScene scene(spec);
  scene.set_tool(scene.state_touching_board(spec.board_centre_m));
  const Frame f = scene.render();
  const Eigen::Vector3d tip = scene.tip_camera_m(), d = scene.axis_camera();
  // The tip's cap touches the board: the board is 5 mm behind the tip centre along its normal.
  const Eigen::Vector3d n = spec.board_normal.normalized();
  EXPECT_NEAR(std::abs(n.dot(tip - spec.board_centre_m)), 0.005, 1e-12);
  // 15 mm back along the shaft, the instance buffer across the shaft (perpendicular to its image
  // direction) is as wide as the analytic silhouette.
  const Eigen::Vector3d q = tip - 0.015 * d;
  const Eigen::Vector2d qp = spec.camera.project(q), qd = spec.camera.project(q - 0.01 * d);
  const Eigen::Vector2d along = (qp - qd).normalized(), perp(-along.y(), along.x());
  ASSERT_EQ(f.instance[f.index(std::lround(qp.x()), std::lround(qp.y()))], static_cast<unsigned>(scene.tool_id()));
  int covered = 0;
  for (double t = -40; t <= 40; t += 0.05) {
    const Eigen::Vector2d p = qp + t * perp;
    covered += f.instance[f.index(std::lround(p.x()), std::lround(p.y()))] == static_cast<unsigned>(scene.tool_id());
  }
  const double width_px = covered * 0.05;
  // Analytic silhouette: the two planes through C tangent to the cylinder have unit normals
  // n = cos φ e1 ± sin φ e2 (e1 = q_⊥/ρ, e2 = d × e1, cos φ = r/ρ, so n·q = r: the axis is on the
  // positive side of both); their image lines are l = K⁻ᵀ n.
  const Eigen::Vector3d qperp = q - q.dot(d) * d;
  const double rho = qperp.norm(), r = 0.005;
  const Eigen::Vector3d e1 = qperp / rho, e2 = d.cross(e1);
  double w_expected = 0;
  {
    // Distance from qp to each line, measured along perp; qp lies between them.
    const double c = r / rho, s = std::sqrt(1 - c * c);
    double dist[2];
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector3d nn = c * e1 + (k ? -s : s) * e2;
      const Eigen::Vector3d l = spec.camera.K().inverse().transpose() * nn;
      dist[k] = (l.x() * qp.x() + l.y() * qp.y() + l.z()) / l.head<2>().norm();
      const double cos_a = std::abs(l.head<2>().normalized().dot(perp));
      dist[k] /= cos_a;
    }
    w_expected = dist[0] + dist[1];
  }
  EXPECT_GT(w_expected, 15.0);
  EXPECT_NEAR(width_px, w_expected, 1.2);  // pixel-centre sampling of two edges
}
