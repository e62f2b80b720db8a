// ScopeView: the scope's depth image of a deformed tissue surface equals a CPU ray cast against the
// same deformed triangles, and follows the deformation frame to frame; its auto-exposed frames in the
// uterus are neither saturated nor dark from the internal os to the fundus wall.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include "tessera/common/error.hpp"
#include "tessera/mesh/generate.hpp"
#include "tessera/mesh/surface.hpp"
#include "tessera/render/scope_view.hpp"

using namespace tessera;

namespace {

// Distance along the unit ray o + t d to the nearest triangle (Möller & Trumbore, J. Graphics Tools
// 2 (1997)), +inf if none.
double ray_cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const mesh::TriMesh& m) {
  double best = std::numeric_limits<double>::infinity();
  for (int t = 0; t < m.num_triangles(); ++t) {
    const Eigen::Vector3d a = m.positions_m.col(m.triangles(0, t)), b = m.positions_m.col(m.triangles(1, t)),
                          c = m.positions_m.col(m.triangles(2, t));
    const Eigen::Vector3d e1 = b - a, e2 = c - a, p = d.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-18) continue;
    const Eigen::Vector3d s = o - a;
    const double u = s.dot(p) / det;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) / det, dist = e2.dot(q) / det;
    if (u >= 0 && v >= 0 && u + v <= 1 && dist > 0) best = std::min(best, dist);
  }
  return best;
}

// A 160 × 160 × 10 mm tissue slab with a Gaussian bulge of height h (1/e radius 12 mm) pushed up on
// its top face: z += h exp(−r²/w²) (z/10 mm)
Eigen::Matrix3Xd bulged(const mesh::TetMesh& slab, double h_m) {
  Eigen::Matrix3Xd p = slab.positions_m;
  for (int i = 0; i < p.cols(); ++i) {
    const double r2 = p(0, i) * p(0, i) + p(1, i) * p(1, i);
    p(2, i) += h_m * std::exp(-r2 / (0.012 * 0.012)) * (p(2, i) / 0.01);
  }
  return p;
}

}  // namespace

TEST(ScopeView, DepthOfADeformedTissueSurfaceMatchesARayCast) {
  const mesh::TetMesh slab = mesh::make_box({-0.08, -0.08, 0.0}, {0.16, 0.16, 0.01}, 32, 32, 2);
  const mesh::Surface surface = mesh::extract_surface(slab);
  render::ScopeViewSpec spec;
  spec.camera = render::CameraModel::from_horizontal_fov(160, 120, 100.0 * M_PI / 180);
  render::ScopeView view(surface.mesh.triangles, surface.nodes, slab.positions_m, spec);
  // Scope tip 30 mm above the slab centre, looking down (tool +z = world −z), slightly tilted.
  Eigen::Isometry3d T_world_tool = Eigen::Isometry3d::Identity();
  T_world_tool.linear() = (Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()))
                              .toRotationMatrix();
  T_world_tool.translation() = Eigen::Vector3d(0.003, -0.002, 0.04);

  const render::Frame flat = view.render(slab.positions_m, T_world_tool);
  const double h = 0.006;
  const Eigen::Matrix3Xd deformed = bulged(slab, h);
  const render::Frame f = view.render(deformed, T_world_tool);
  mesh::TriMesh reference = surface.mesh;
  for (std::size_t i = 0; i < surface.nodes.size(); ++i) reference.positions_m.col(i) = deformed.col(surface.nodes[i]);

  double worst_rel = 0;
  int checked = 0, changed = 0;
  for (int v = 2; v < spec.camera.height_px; v += 7)
    for (int u = 2; u < spec.camera.width_px; u += 7) {
      const Eigen::Vector3d ray_camera = spec.camera.ray({u, v});
      const double dist = ray_cast(T_world_tool.translation(), T_world_tool.linear() * ray_camera, reference);
      ASSERT_TRUE(std::isfinite(dist));  // the slab fills the view
      const double z = dist * ray_camera.z();
      worst_rel = std::max(worst_rel, std::abs(f.depth_m[f.index(u, v)] - z) / z);
      changed += std::abs(f.depth_m[f.index(u, v)] - flat.depth_m[f.index(u, v)]) > 1e-3;
      ++checked;
    }
  EXPECT_LT(worst_rel, 1e-5);  // float32 depth
  EXPECT_GT(changed, checked / 10);  // the bulge moved a good part of the image
  EXPECT_EQ(view.frames_rendered(), 2);
  // The bulge top (node at the slab centre, z = 10 mm + h) is 30 mm − h in front of the tip.
  const Eigen::Vector3d top(0, 0, 0.01 + h);
  const Eigen::Vector2d px = spec.camera.project(T_world_tool.inverse() * top);
  const int u = static_cast<int>(std::lround(px.x())), v = static_cast<int>(std::lround(px.y()));
  EXPECT_NEAR(f.depth_m[f.index(u, v)], (T_world_tool.inverse() * top).z(), 2e-4);

  EXPECT_THROW(view.render(Eigen::Matrix3Xd::Zero(3, 5), T_world_tool), Error);
  EXPECT_THROW(render::ScopeView(surface.mesh.triangles, {0, 1}, slab.positions_m, spec), Error);
}

namespace {

struct Exposure {
  double saturated;  // fraction of pixels with a channel at 255
  double mean;       // mean level over all channels
};

Exposure measure(const render::Frame& f) {
  std::size_t saturated = 0;
  double sum = 0;
  for (std::size_t p = 0; p < f.rgb.size() / 3; ++p) {
    saturated += std::max({f.rgb[3 * p], f.rgb[3 * p + 1], f.rgb[3 * p + 2]}) == 255;
    for (int k = 0; k < 3; ++k) sum += f.rgb[3 * p + k];
  }
  return {static_cast<double>(saturated) / (f.rgb.size() / 3), sum / f.rgb.size()};
}

Eigen::Isometry3d scope_at(const Eigen::Vector3d& tip_m, const Eigen::Matrix3d& R_world_tool = Eigen::Matrix3d::Identity()) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_world_tool;
  T.translation() = tip_m;
  return T;
}

}  // namespace

// The hysteroscope in the shipped uterus (make_uterus defaults, as in data/scenes/hysteroscopy.yaml),
// advancing along the axis from the internal os to the fundus: the tip light's irradiance grows by
// (53 mm / 0.6 mm)² ≈ 7,800 over the path, and the auto-exposed frames stay neither saturated (< 5 %
// of the pixels at 255) nor dark (mean level in [60, 200] of 255), down to 0.6 mm from the wall (the
// near plane is 0.5 mm; the cap touches the fundus with the lens 2.5 mm from it, the demo presses it to
// 1 mm). With the fixed exposure and linear output that the scope camera had before, the frame at
// 2 mm is mostly saturated.
TEST(ScopeView, AutoExposureKeepsTheWallVisibleFromFarToContact) {
  const mesh::UterusSpec uterus;
  const mesh::TetMesh wall = mesh::make_uterus(uterus);
  const mesh::Surface surface = mesh::extract_surface(wall);
  render::ScopeView view(surface.mesh.triangles, surface.nodes, wall.positions_m);
  const double fundus_z = uterus.cavity_length_m;
  for (const double gap_mm : {53.0, 25.0, 10.0, 5.0, 2.5, 2.0, 1.0, 0.6}) {
    const render::Frame f = view.render(wall.positions_m, scope_at({0, 0, fundus_z - 1e-3 * gap_mm}));
    const Exposure e = measure(f);
    EXPECT_LT(e.saturated, 0.05) << gap_mm << " mm from the fundus";
    EXPECT_GT(e.mean, 60) << gap_mm << " mm from the fundus";
    EXPECT_LT(e.mean, 200) << gap_mm << " mm from the fundus";
    // The fundus pole is on the axis; the pixel next to it sees the pole's facets within 0.1 %.
    EXPECT_NEAR(f.depth_m[f.index(160, 120)], 1e-3 * gap_mm, 1e-6 * gap_mm);
  }
  // Side wall 2 mm and 1 mm away at the widest ring, the scope turned to look along +x.
  const Eigen::Matrix3d R_look_x = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  double widest_z = 0, widest_r = 0;
  for (int i = 0; i < wall.num_nodes(); ++i)
    if (std::abs(wall.positions_m(1, i)) < 1e-12 && wall.positions_m(0, i) > widest_r && wall.positions_m(0, i) < uterus.fundus_radius_m + 1e-4)
      widest_r = wall.positions_m(0, i), widest_z = wall.positions_m(2, i);
  for (const double gap_mm : {2.0, 1.0}) {
    const Exposure e = measure(view.render(wall.positions_m, scope_at({widest_r - 1e-3 * gap_mm, 0, widest_z}, R_look_x)));
    EXPECT_LT(e.saturated, 0.05) << gap_mm << " mm from the side wall";
    EXPECT_GT(e.mean, 60) << gap_mm << " mm from the side wall";
    EXPECT_LT(e.mean, 200) << gap_mm << " mm from the side wall";
  }
  // Back at the internal os: the gain rises over frames (no black frame on the way), and settles.
  std::vector<double> gains;
  for (int k = 0; k < 12; ++k) {
    const render::Frame f = view.render(wall.positions_m, scope_at({0, 0, uterus.canal_length_m}));
    EXPECT_GT(measure(f).mean, 10) << "frame " << k;
    gains.push_back(f.exposure);
  }
  for (std::size_t k = 1; k < gains.size(); ++k) EXPECT_GE(gains[k], gains[k - 1]);
  EXPECT_NEAR(gains[11] / gains[10], 1.0, 5e-3);  // the log gap halves per frame
  const Exposure settled = measure(view.render(wall.positions_m, scope_at({0, 0, uterus.canal_length_m})));
  EXPECT_LT(settled.saturated, 0.05);
  EXPECT_GT(settled.mean, 60);

  render::ScopeViewSpec fixed;
  fixed.exposure.automatic = false;
  fixed.exposure.gamma = 1;
  render::ScopeView old_camera(surface.mesh.triangles, surface.nodes, wall.positions_m, fixed);
  EXPECT_GT(measure(old_camera.render(wall.positions_m, scope_at({0, 0, fundus_z - 0.002}))).saturated, 0.5);
}

// A sensor model that cannot expose is refused.
TEST(ScopeView, BadExposureSettingsAreErrors) {
  const mesh::TetMesh slab = mesh::make_box({-0.01, -0.01, 0.0}, {0.02, 0.02, 0.01}, 2, 2, 1);
  const mesh::Surface surface = mesh::extract_surface(slab);
  for (const auto& edit : std::vector<std::function<void(render::Exposure&)>>{
           [](render::Exposure& e) { e.gain = 0; }, [](render::Exposure& e) { e.gamma = -1; },
           [](render::Exposure& e) { e.percentile = 1.5; }, [](render::Exposure& e) { e.rise_per_frame = 0; },
           [](render::Exposure& e) { e.max_gain = std::numeric_limits<double>::infinity(); }}) {
    render::ScopeViewSpec spec;
    edit(spec.exposure);
    EXPECT_THROW(render::ScopeView(surface.mesh.triangles, surface.nodes, slab.positions_m, spec), Error);
  }
}
