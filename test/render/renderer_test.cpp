// Renderer: pixel-exact coverage, metric depth against analytic ray-plane depth, instance ids,
// the spotlight's Phong radiance, lens distortion, sensor blur and noise, PNG output. All headless (OSMesa).
#include <gtest/gtest.h>
#include <png.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "tessera/common/error.hpp"
#include "tessera/render/renderer.hpp"

using namespace tessera::render;
using tessera::mesh::TriMesh;

namespace {

CameraModel small_camera() { return CameraModel::from_horizontal_fov(320, 240, 1.2); }

TriMesh triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  TriMesh m;
  m.positions_m.resize(3, 3);
  m.positions_m << a, b, c;
  m.triangles.resize(3, 1);
  m.triangles << 0, 1, 2;
  return m;
}

TriMesh quad(const Eigen::Vector3d& corner, const Eigen::Vector3d& e1, const Eigen::Vector3d& e2) {
  TriMesh m;
  m.positions_m.resize(3, 4);
  m.positions_m << corner, corner + e1, corner + e1 + e2, corner + e2;
  m.triangles.resize(3, 2);
  m.triangles << 0, 0, 1, 2, 2, 3;
  return m;
}

// Camera-frame point at depth z that projects to ideal pixel (u, v).
Eigen::Vector3d at_pixel(const CameraModel& c, double u, double v, double z) {
  return {(u - c.cx_px) / c.fx_px * z, (v - c.cy_px) / c.fy_px * z, z};
}

}  // namespace

TEST(Renderer, TriangleCoversExactlyThePixelCentresInside) {
  const CameraModel cam = small_camera();
  Renderer r(cam);
  const Eigen::Vector2d p[3] = {{20.3, 30.7}, {250.6, 60.2}, {90.4, 200.1}};
  const int id = r.add_mesh(triangle(at_pixel(cam, p[0].x(), p[0].y(), 0.5), at_pixel(cam, p[1].x(), p[1].y(), 0.5),
                                     at_pixel(cam, p[2].x(), p[2].y(), 0.5)),
                            Material{});
  const Frame f = r.render();
  int mismatches = 0, inside = 0;
  for (int v = 0; v < cam.height_px; ++v)
    for (int u = 0; u < cam.width_px; ++u) {
      auto edge = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
        return (b.x() - a.x()) * (v - a.y()) - (b.y() - a.y()) * (u - a.x());
      };
      const double e0 = edge(p[0], p[1]), e1 = edge(p[1], p[2]), e2 = edge(p[2], p[0]);
      const bool in = (e0 > 0 && e1 > 0 && e2 > 0) || (e0 < 0 && e1 < 0 && e2 < 0);
      inside += in;
      mismatches += in != (f.instance[f.index(u, v)] == static_cast<unsigned>(id));
    }
  EXPECT_GT(inside, 15000);
  EXPECT_EQ(mismatches, 0);
}

TEST(Renderer, DepthIsTheAnalyticRayPlaneDepth) {
  const CameraModel cam = small_camera();
  Renderer r(cam);
  // Plane through q0 with normal n, tilted 40° about the camera x axis.
  const Eigen::Vector3d q0(0, 0, 0.12), n = Eigen::Vector3d(0, std::sin(0.7), -std::cos(0.7));
  const Eigen::Vector3d e1 = Eigen::Vector3d::UnitX(), e2 = n.cross(e1).normalized();
  r.add_mesh(quad(q0 - 0.5 * e1 - 0.5 * e2, e1, e2), Material{});
  const Frame f = r.render();
  double worst_rel = 0;
  for (int v = 0; v < cam.height_px; v += 3)
    for (int u = 0; u < cam.width_px; u += 3) {
      const Eigen::Vector3d ray = cam.ray({u, v});
      const double z = ray.z() * n.dot(q0) / n.dot(ray);  // z of the ray-plane intersection
      worst_rel = std::max(worst_rel, std::abs(f.depth_m[f.index(u, v)] - z) / z);
    }
  EXPECT_LT(worst_rel, 2e-6);  // float32 interpolation
}

TEST(Renderer, NearerInstanceWinsAndBackgroundIsZero) {
  const CameraModel cam = small_camera();
  Renderer r(cam);
  const int far = r.add_mesh(quad({-0.05, -0.05, 0.2}, {0.1, 0, 0}, {0, 0.1, 0}), Material{});
  const int near = r.add_mesh(quad({-0.01, -0.01, 0.1}, {0.02, 0, 0}, {0, 0.02, 0}), Material{});
  EXPECT_EQ(far, 1);
  EXPECT_EQ(near, 2);
  const Frame f = r.render();
  const int uc = 160, vc = 120;
  EXPECT_EQ(f.instance[f.index(uc, vc)], 2u);
  EXPECT_NEAR(f.depth_m[f.index(uc, vc)], 0.1, 1e-6);
  // The near square spans ±0.01/0.1·f px around the centre; beyond it the far one, beyond that nothing.
  const int half_near = static_cast<int>(0.1 * cam.fx_px);
  EXPECT_EQ(f.instance[f.index(uc + half_near + 3, vc)], 1u);
  EXPECT_EQ(f.instance[f.index(2, 2)], 0u);
  EXPECT_TRUE(std::isinf(f.depth_m[f.index(2, 2)]));
  r.set_visible(near, false);
  EXPECT_EQ(r.render().instance[f.index(uc, vc)], 1u);
}

TEST(Renderer, SpotlightPhongRadianceOnAxis) {
  // Fronto-parallel plane at the reference distance: n·l = 1, spot = 1, attenuation = 1, so
  // L = albedo (ambient + 1) + k_s; with albedo 0.5, ambient 0.08, k_s 0: 0.54 → 137.7/255.
  const CameraModel cam = small_camera();
  Renderer r(cam);
  Material m;
  m.albedo_rgb = {0.5f, 0.25f, 0.1f};
  m.specular = 0;
  r.add_mesh(quad({-0.2, -0.2, 0.1}, {0.4, 0, 0}, {0, 0.4, 0}), m);
  const Frame f = r.render();
  const std::size_t o = f.index(160, 120);
  EXPECT_NEAR(f.rgb[3 * o + 0], 0.5 * 1.08 * 255, 1.0);
  EXPECT_NEAR(f.rgb[3 * o + 1], 0.25 * 1.08 * 255, 1.0);
  EXPECT_NEAR(f.rgb[3 * o + 2], 0.1 * 1.08 * 255, 1.0);
  // Off axis the spot falls as cos²θ·(n·l)·(d_ref/d)² = cos⁵θ on this plane (d = d_ref / cos θ).
  const int u = 300;
  const double cos_t = cam.ray({u, 120}).z();
  const std::size_t q = f.index(u, 120);
  EXPECT_NEAR(f.rgb[3 * q], 255 * 0.5 * (0.08 + std::pow(cos_t, 5)), 1.0);
}

TEST(Renderer, DistortedImageFollowsTheLensModel) {
  CameraModel cam = small_camera();
  cam.distortion = {-0.3, 0.05, 0.0005, -0.0008, 0};
  Renderer r(cam);
  // A small square far off-centre: its pixels' centroid lies at the distorted projection.
  const Eigen::Vector3d centre = at_pixel(cam, 40, 35, 0.2);
  r.add_mesh(quad(centre - Eigen::Vector3d(0.004, 0.004, 0), {0.008, 0, 0}, {0, 0.008, 0}), Material{});
  const Frame f = r.render();
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int count = 0;
  for (int v = 0; v < cam.height_px; ++v)
    for (int u = 0; u < cam.width_px; ++u)
      if (f.instance[f.index(u, v)] == 1u) sum += Eigen::Vector2d(u, v), ++count;
  ASSERT_GT(count, 20);
  const Eigen::Vector2d expected = cam.project(centre);
  EXPECT_GT((expected - Eigen::Vector2d(40, 35)).norm(), 10.0);  // distortion moved it visibly
  EXPECT_LT((sum / count - expected).norm(), 0.5);
}

TEST(Renderer, DeformingSurfaceUpdatesDepth) {
  const CameraModel cam = small_camera();
  Renderer r(cam);
  const TriMesh q = quad({-0.1, -0.1, 0.1}, {0.2, 0, 0}, {0, 0.2, 0});
  const int id = r.add_mesh(q, Material{});
  Eigen::Matrix3Xd moved = q.positions_m;
  moved.row(2).array() += 0.05;
  r.set_mesh_positions(id, moved);
  EXPECT_NEAR(r.render().depth_m[160 + 120 * 320], 0.15, 1e-6);
  EXPECT_THROW(r.set_mesh_positions(id, Eigen::Matrix3Xd::Zero(3, 2)), tessera::Error);
  EXPECT_THROW(r.set_mesh_pose(7, Eigen::Isometry3d::Identity()), tessera::Error);
  Eigen::Matrix3Xd bad = q.positions_m;
  bad(0, 0) = NAN;
  EXPECT_THROW(r.set_mesh_positions(id, bad), tessera::Error);
}

// Unlit flat albedo (ambient 1, no spot): colour = albedo exactly, so the sensor stages are seen alone.
void make_unlit(Renderer& r) {
  Lighting flat;
  flat.ambient = 1.0f;
  flat.reference_distance_m = 0.0f;  // spot attenuation (d_ref/d)² = 0
  r.set_lighting(flat);
}

TEST(Renderer, DefocusBlurOfAStepIsTheGaussianEdgeProfile) {
  // A vertical edge between pixel columns 160 and 161 (at u = 160.5) blurred by a Gaussian PSF of SD σ:
  // I(u) = I₀ Φ((160.5 − u)/σ), Φ the standard normal CDF.
  const CameraModel cam = small_camera();
  Renderer r(cam);
  make_unlit(r);
  Material m;
  m.albedo_rgb = {0.8f, 0.8f, 0.8f};
  const double z = 0.1;
  r.add_mesh(quad(at_pixel(cam, -50, -50, z), at_pixel(cam, 160.5, -50, z) - at_pixel(cam, -50, -50, z),
                  at_pixel(cam, -50, 300, z) - at_pixel(cam, -50, -50, z)),
             m);
  const double i0 = std::lround(0.8 * 255);
  EXPECT_EQ(r.render().rgb[3 * (120 * 320 + 160)], i0);
  EXPECT_EQ(r.render().rgb[3 * (120 * 320 + 161)], 0);
  const double sigma = 1.7;
  r.set_sensor({sigma, 0, 1});
  const Frame f = r.render();
  double worst = 0;
  for (int u = 150; u <= 171; ++u) {
    const double expected = i0 * 0.5 * std::erfc((u - 160.5) / (sigma * std::sqrt(2.0)));
    worst = std::max(worst, std::abs(f.rgb[3 * f.index(u, 120)] - expected));
  }
  EXPECT_LT(worst, 2.0);  // 0.5 level of 8-bit rounding plus OpenCV's sampled kernel (< 0.75 % of I₀)
  EXPECT_THROW(r.set_sensor({-1, 0, 1}), tessera::Error);
  EXPECT_THROW(r.set_sensor({0, NAN, 1}), tessera::Error);
}

TEST(Renderer, SensorNoiseHasItsSdAndRepeatsWithItsSeed) {
  const CameraModel cam = small_camera();
  Renderer r(cam);
  make_unlit(r);
  Material m;
  m.albedo_rgb = {0.5f, 0.4f, 0.6f};  // mid-range: no saturation at ±5σ
  r.add_mesh(quad({-0.3, -0.3, 0.1}, {0.6, 0, 0}, {0, 0.6, 0}), m);
  const Frame clean = r.render();
  const double sigma = 4.0;
  r.set_sensor({0, sigma, 42});
  const Frame a = r.render(), b = r.render();
  double sum = 0, sum2 = 0;
  for (std::size_t i = 0; i < a.rgb.size(); ++i) {
    const double d = double(a.rgb[i]) - clean.rgb[i];
    sum += d, sum2 += d * d;
  }
  const double n = a.rgb.size(), mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.05);
  EXPECT_NEAR(sd, std::sqrt(sigma * sigma + 1.0 / 12), 0.03 * sigma);  // rounding adds 1/12 level²
  EXPECT_NE(a.rgb, b.rgb);          // a new draw each frame
  r.set_sensor({0, sigma, 42});
  EXPECT_EQ(r.render().rgb, a.rgb);  // the same sequence from the same seed
  EXPECT_EQ(r.render().depth_m, clean.depth_m);  // ground truth is untouched
}

TEST(Renderer, PngRoundTrip) {
  const int w = 7, h = 5;
  std::vector<std::uint8_t> rgb(w * h * 3);
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<std::uint8_t>(i * 37);
  const auto file = std::filesystem::temp_directory_path() / "tessera_render_png_test.png";
  write_png(file, w, h, rgb);
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  ASSERT_TRUE(png_image_begin_read_from_file(&image, file.c_str()));
  image.format = PNG_FORMAT_RGB;
  std::vector<std::uint8_t> back(PNG_IMAGE_SIZE(image));
  ASSERT_TRUE(png_image_finish_read(&image, nullptr, back.data(), 0, nullptr));
  EXPECT_EQ(image.width, 7u);
  EXPECT_EQ(back, rgb);
  std::filesystem::remove(file);
  EXPECT_THROW(write_png("/nonexistent_dir/x.png", w, h, rgb), tessera::Error);
  EXPECT_THROW(write_png(file, w, h + 1, rgb), tessera::Error);
}
