// Camera model: projection / back-projection round trips, the Brown–Conrady inverse, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tessera/common/error.hpp"
#include "tessera/render/camera.hpp"

using tessera::render::CameraModel;

namespace {

CameraModel distorted_camera() {
  CameraModel c = CameraModel::from_horizontal_fov(640, 480, 70.0 * M_PI / 180);
  c.cx_px = 322.7;
  c.cy_px = 236.1;
  c.distortion = {-0.3, 0.08, 0.001, -0.0015, 0.0};
  c.validate();
  return c;
}

}  // namespace

TEST(Camera, FocalLengthFromFieldOfView) {
  const CameraModel c = CameraModel::from_horizontal_fov(640, 480, M_PI / 2);
  EXPECT_NEAR(c.fx_px, 320.0, 1e-12);  // f = (W/2)/tan(45°)
  EXPECT_NEAR(c.cx_px, 319.5, 1e-12);
  // A point on the right edge of the 90° field projects to the right image border (u = W/2 + cx).
  EXPECT_NEAR(c.project({1.0, 0.0, 1.0}).x(), 639.5, 1e-12);
}

TEST(Camera, IdealRoundTripBelow1e9Pixel) {
  const CameraModel c = CameraModel::from_horizontal_fov(640, 480, 1.2);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-50, 690), v(-50, 530), z(0.01, 2.0);
  double worst = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector2d px(u(rng), v(rng));
    const Eigen::Vector3d r = c.ray(px);
    EXPECT_NEAR(r.norm(), 1.0, 1e-15);
    worst = std::max(worst, (c.project(z(rng) * r) - px).norm());
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(Camera, DistortedRoundTripBelow1e9Pixel) {
  const CameraModel c = distorted_camera();
  double worst = 0;
  for (int v = 0; v < 480; v += 7)
    for (int u = 0; u < 640; u += 7) {
      const Eigen::Vector2d px(u, v);
      worst = std::max(worst, (c.project(0.1 * c.ray(px)) - px).norm());
    }
  EXPECT_LT(worst, 1e-9);
}

TEST(Camera, DistortionJacobianMatchesFiniteDifferences) {
  const CameraModel c = distorted_camera();
  const Eigen::Vector2d xy(0.31, -0.22);
  const Eigen::Matrix2d j = c.distort_jacobian(xy);
  for (int k = 0; k < 2; ++k) {
    Eigen::Vector2d h = Eigen::Vector2d::Zero();
    h[k] = 1e-6;
    const Eigen::Vector2d fd = (c.distort(xy + h) - c.distort(xy - h)) / 2e-6;
    EXPECT_NEAR((j.col(k) - fd).norm(), 0.0, 1e-9);
  }
}

TEST(Camera, BarrelDistortionPullsCornersInward) {
  // k1 < 0: the distorted radius r_d = r (1 + k1 r²) of a point at r = 0.5 is 0.5 (1 − 0.3·0.25).
  CameraModel c = CameraModel::from_horizontal_fov(640, 480, 1.2);
  c.distortion.k1 = -0.3;
  const Eigen::Vector2d xd = c.distort({0.5, 0.0});
  EXPECT_NEAR(xd.x(), 0.5 * (1 - 0.3 * 0.25), 1e-15);
  EXPECT_NEAR((c.undistort(xd) - Eigen::Vector2d(0.5, 0.0)).norm(), 0.0, 1e-14);
  // The ideal pixel of a distorted corner lies farther from the principal point.
  const Eigen::Vector2d corner(0, 0);
  const Eigen::Vector2d ideal = c.undistort_pixel(corner);
  EXPECT_GT((ideal - Eigen::Vector2d(c.cx_px, c.cy_px)).norm(), (corner - Eigen::Vector2d(c.cx_px, c.cy_px)).norm());
}

TEST(Camera, BadInputIsAnErrorNamingTheField) {
  CameraModel c = CameraModel::from_horizontal_fov(640, 480, 1.2);
  c.fx_px = -1;
  try {
    c.validate();
    FAIL() << "negative focal length accepted";
  } catch (const tessera::Error& e) {
    EXPECT_EQ(e.context().field, "camera.fx_px");
  }
  c = CameraModel::from_horizontal_fov(640, 480, 1.2);
  c.distortion.k1 = -2.0;  // folds over inside the image
  EXPECT_THROW(c.validate(), tessera::Error);
  c.distortion.k1 = 0;
  EXPECT_THROW(c.project({0, 0, -1}), tessera::Error);
  EXPECT_THROW(c.ray({NAN, 3}), tessera::Error);
  EXPECT_THROW(CameraModel::from_horizontal_fov(640, 480, 4.0), tessera::Error);
}
