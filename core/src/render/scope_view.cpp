#include "tessera/render/scope_view.hpp"

#include "tessera/common/error.hpp"

namespace tessera::render {

ScopeViewSpec::ScopeViewSpec() {
  material.albedo_rgb = {0.86f, 0.42f, 0.40f};  // endometrium under white light
  material.specular = 0.25f;                     // moist, distension fluid on it
  material.shininess = 30.0f;
  lighting.reference_distance_m = 0.04f;         // unit irradiance at the fundus seen from the inner os
  // The scope's camera exposes itself: the light at its tip gives (d_ref/d)² more irradiance at 1 mm
  // from the wall than at the fundus 4 cm away (a factor 1,600), far beyond a fixed exposure.
  exposure.automatic = true;
  exposure.gamma = 2.2;
}

ScopeView::ScopeView(const Eigen::Matrix3Xi& surface_triangles, const std::vector<int>& surface_nodes,
                     const Eigen::Matrix3Xd& positions_m, const ScopeViewSpec& spec)
    : nodes_(surface_nodes), num_positions_(positions_m.cols()), renderer_(spec.camera) {
  const int n = static_cast<int>(nodes_.size());
  for (int i = 0; i < n; ++i)
    if (nodes_[i] < 0 || nodes_[i] >= num_positions_)
      throw Error("surface node index outside the positions", ErrorContext{"", 0, "scope_view.surface_nodes", i});
  if (surface_triangles.size() && (surface_triangles.minCoeff() < 0 || surface_triangles.maxCoeff() >= n))
    throw Error("surface triangle index outside surface_nodes", ErrorContext{"", 0, "scope_view.surface_triangles", -1});
  renderer_.set_lighting(spec.lighting);
  renderer_.set_exposure(spec.exposure);
  renderer_.set_sensor(spec.sensor);
  renderer_.set_clip_range(spec.near_m, spec.far_m);
  gather(positions_m);
  mesh::TriMesh surface;
  surface.positions_m = surface_positions_m_;
  surface.triangles = surface_triangles;
  mesh_id_ = renderer_.add_mesh(surface, spec.material);
}

void ScopeView::gather(const Eigen::Matrix3Xd& positions_m) {
  if (positions_m.cols() != num_positions_)
    throw Error("positions must have one column per tissue node", ErrorContext{"", 0, "scope_view.positions_m", -1});
  surface_positions_m_.resize(3, static_cast<Eigen::Index>(nodes_.size()));
  for (std::size_t i = 0; i < nodes_.size(); ++i) surface_positions_m_.col(i) = positions_m.col(nodes_[i]);
}

Frame ScopeView::render(const Eigen::Matrix3Xd& positions_m, const Eigen::Isometry3d& T_world_tool) {
  gather(positions_m);
  renderer_.set_mesh_positions(mesh_id_, surface_positions_m_);
  renderer_.set_camera_pose(T_world_tool);
  ++frames_;
  return renderer_.render();
}

}  // namespace tessera::render
