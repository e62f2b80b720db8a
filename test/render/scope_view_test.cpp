// ScopeView: the scope's depth image of a deformed tissue surface equals a CPU ray cast against the
// same deformed triangles, and follows the deformation frame to frame.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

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
