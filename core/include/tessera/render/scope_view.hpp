// render::ScopeView — a rigid endoscope's view of a deforming tissue surface (the hysteroscope looking
// into the uterine cavity): one Renderer holding the tissue's boundary triangles, their vertex
// positions replaced every frame (normals recomputed), the camera at the scope tip.
//
// Frames: the scope tip's tool frame is the camera's optical frame — the scope looks along its +z, its
// +x is image right and +y image down — so T_world_camera = T_world_tool. The light is the renderer's
// scope-tip spotlight (Lighting), which is where a hysteroscope's fibre light exits; its irradiance
// falls off as (d_ref/d)², so the camera runs with automatic exposure and a 2.2 gamma (Exposure): a wall 1 mm away is bright but not saturated, the far fundus dim but visible. The
// near plane (0.5 mm) sits inside the 2.5 mm tip cap, so the wall stays in view while the cap
// touches it.
// The surface is given as a tissue model gives it (tissue::DeformableBody::surface_triangles() indexing
// surface_nodes(), whose entries index positions_m() columns), so any tissue model can be viewed
// without render depending on tissue.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "tessera/render/renderer.hpp"

namespace tessera::render {

struct ScopeViewSpec {
  CameraModel camera = CameraModel::from_horizontal_fov(320, 240, 100.0 * M_PI / 180);  // wide-angle scope
  Lighting lighting;
  Exposure exposure;            // default: automatic, gamma 2.2 (set in scope_view.cpp)
  SensorModel sensor;
  Material material;            // default: moist pink endometrium (set in scope_view.cpp)
  double near_m = 0.0005, far_m = 0.5;
  ScopeViewSpec();
};

class ScopeView {
 public:
  // Error if a triangle indexes outside surface_nodes, a node outside positions, or a value is bad.
  ScopeView(const Eigen::Matrix3Xi& surface_triangles, const std::vector<int>& surface_nodes,
            const Eigen::Matrix3Xd& positions_m, const ScopeViewSpec& spec = {});
  virtual ~ScopeView() = default;
  // The frame seen from T_world_tool with the tissue nodes at positions_m (same node count as built).
  // Any one thread at a time may call it (Renderer). Virtual so that a test can stand a slow frame in.
  virtual Frame render(const Eigen::Matrix3Xd& positions_m, const Eigen::Isometry3d& T_world_tool);
  const CameraModel& camera() const { return renderer_.camera(); }
  int frames_rendered() const { return frames_; }

 private:
  void gather(const Eigen::Matrix3Xd& positions_m);

  std::vector<int> nodes_;
  Eigen::Index num_positions_ = 0;
  Eigen::Matrix3Xd surface_positions_m_;
  Renderer renderer_;
  int mesh_id_ = 0;
  int frames_ = 0;
};

}  // namespace tessera::render
