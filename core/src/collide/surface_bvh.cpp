#include "tessera/collide/surface_bvh.hpp"

#include <fcl/fcl.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "tessera/common/error.hpp"

namespace tessera::collide {
namespace {

std::vector<fcl::Vector3d> to_points(const Eigen::Matrix3Xd& x) {
  std::vector<fcl::Vector3d> p(x.cols());
  for (int i = 0; i < x.cols(); ++i) {
    if (!x.col(i).allFinite()) throw Error("non-finite surface vertex", {"", 0, "positions_m", i});
    p[i] = x.col(i);
  }
  return p;
}

// The tool's shape in FCL and its pose: FCL capsules are centred on their origin along z, the
// ToolModel capsule runs from the tip (origin) back along −z, so the FCL frame sits at z = −length/2.
std::shared_ptr<fcl::CollisionGeometryd> tool_geometry(const ToolModel& tool) {
  if (!(tool.radius_m > 0.0) || !(tool.length_m >= 0.0))
    throw Error("tool radius must be > 0 and length >= 0", {"", 0, "tool " + tool.name, -1});
  if (tool.length_m == 0.0) return std::make_shared<fcl::Sphered>(tool.radius_m);
  return std::make_shared<fcl::Capsuled>(tool.radius_m, tool.length_m);
}

fcl::Transform3d tool_pose(const ToolModel& tool, const Eigen::Isometry3d& T_world_tool) {
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.linear() = T_world_tool.linear();
  T.translation() = T_world_tool * Eigen::Vector3d(0.0, 0.0, -0.5 * tool.length_m);
  return T;
}

}  // namespace

// Two hierarchies over the same triangles: an AABB tree for contact queries, refitted bottom-up each
// step (exact for boxes, O(n)), and an OBB-RSS tree for distance queries (FCL has no AABB mesh–shape
// distance), refitted top-down (O(n log n)) only when a distance is asked for after the surface
// moved: FCL 0.7's bottom-up merge of OBB-RSS (and RSS) volumes gave distances centimetres too
// large on a jittered surface (test DistanceEqualsBruteForceOnADeformedSurface).
struct SurfaceBvh::Impl {
  std::shared_ptr<fcl::BVHModel<fcl::AABBd>> contact_model;
  std::unique_ptr<fcl::CollisionObjectd> contact_object;
  std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> model;
  std::unique_ptr<fcl::CollisionObjectd> object;
  std::vector<fcl::Vector3d> points;
  bool distance_stale = false;
  int num_vertices = 0;
  int num_triangles = 0;
};

SurfaceBvh::SurfaceBvh(const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xi& triangles)
    : impl_(std::make_unique<Impl>()) {
  const std::vector<fcl::Vector3d> points = to_points(positions_m);
  std::vector<fcl::Triangle> tris(triangles.cols());
  for (int t = 0; t < triangles.cols(); ++t) {
    for (int a = 0; a < 3; ++a)
      if (triangles(a, t) < 0 || triangles(a, t) >= positions_m.cols())
        throw Error("vertex index " + std::to_string(triangles(a, t)) + " outside [0, " +
                        std::to_string(positions_m.cols()) + ")",
                    {"", 0, "triangles", t});
    tris[t] = fcl::Triangle(triangles(0, t), triangles(1, t), triangles(2, t));
  }
  impl_->model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  impl_->model->beginModel(static_cast<int>(tris.size()), static_cast<int>(points.size()));
  impl_->model->addSubModel(points, tris);
  impl_->model->endModel();
  impl_->object = std::make_unique<fcl::CollisionObjectd>(impl_->model, fcl::Transform3d::Identity());
  impl_->object->computeAABB();
  impl_->contact_model = std::make_shared<fcl::BVHModel<fcl::AABBd>>();
  impl_->contact_model->beginModel(static_cast<int>(tris.size()), static_cast<int>(points.size()));
  impl_->contact_model->addSubModel(points, tris);
  impl_->contact_model->endModel();
  impl_->contact_object = std::make_unique<fcl::CollisionObjectd>(impl_->contact_model, fcl::Transform3d::Identity());
  impl_->contact_object->computeAABB();
  impl_->num_vertices = static_cast<int>(points.size());
  impl_->num_triangles = static_cast<int>(tris.size());
}

SurfaceBvh::~SurfaceBvh() = default;
SurfaceBvh::SurfaceBvh(SurfaceBvh&&) noexcept = default;
SurfaceBvh& SurfaceBvh::operator=(SurfaceBvh&&) noexcept = default;

int SurfaceBvh::num_triangles() const { return impl_->num_triangles; }
int SurfaceBvh::num_vertices() const { return impl_->num_vertices; }

void SurfaceBvh::refit(const Eigen::Matrix3Xd& positions_m) {
  if (positions_m.cols() != impl_->num_vertices)
    throw Error("refit with " + std::to_string(positions_m.cols()) + " vertices for a surface of " +
                    std::to_string(impl_->num_vertices),
                {"", 0, "positions_m", -1});
  impl_->points = to_points(positions_m);
  impl_->contact_model->beginUpdateModel();
  impl_->contact_model->updateSubModel(impl_->points);
  impl_->contact_model->endUpdateModel(true, true);   // refit, bottom-up
  impl_->contact_object->computeAABB();
  impl_->distance_stale = true;
}

SurfaceDistance SurfaceBvh::distance(const ToolModel& tool, const Eigen::Isometry3d& T_world_tool) {
  if (impl_->distance_stale) {
    impl_->model->beginUpdateModel();
    impl_->model->updateSubModel(impl_->points);
    impl_->model->endUpdateModel(true, false);   // refit, top-down
    impl_->object->computeAABB();
    impl_->distance_stale = false;
  }
  const fcl::CollisionObjectd tool_object(tool_geometry(tool), tool_pose(tool, T_world_tool));
  fcl::DistanceRequestd request(true);   // nearest points
  request.distance_tolerance = 1e-12;    // GJK stop threshold [m] (FCL default 1e-6)
  request.gjk_solver_type = fcl::GST_INDEP;
  fcl::DistanceResultd result;
  fcl::distance(impl_->object.get(), &tool_object, request, result);
  SurfaceDistance d;
  d.distance_m = std::max(0.0, result.min_distance);
  d.point_on_surface_world = result.nearest_points[0];
  // The tool's point from its own geometry (FCL's second nearest point is not in the world frame
  // for mesh–shape pairs): the surface point pushed back onto the tool surface.
  const Eigen::Vector3d p_tool = T_world_tool.inverse() * d.point_on_surface_world;
  const Eigen::Vector3d axis(0.0, 0.0, std::clamp(p_tool.z(), -tool.length_m, 0.0));
  const Eigen::Vector3d out = p_tool - axis;
  d.point_on_tool_world =
      T_world_tool * (out.norm() > 0 ? Eigen::Vector3d(axis + tool.radius_m * out.normalized()) : axis);
  d.triangle = static_cast<int>(result.b1);
  return d;
}

void SurfaceBvh::contacts(const ToolModel& tool, const Eigen::Isometry3d& T_world_tool, int max_contacts,
                          std::vector<SurfaceContact>* out) const {
  out->clear();
  if (max_contacts <= 0) return;
  const fcl::CollisionObjectd tool_object(tool_geometry(tool), tool_pose(tool, T_world_tool));
  fcl::CollisionRequestd request(static_cast<std::size_t>(max_contacts), true);
  request.gjk_solver_type = fcl::GST_INDEP;
  fcl::CollisionResultd result;
  fcl::collide(impl_->contact_object.get(), &tool_object, request, result);
  for (std::size_t i = 0; i < result.numContacts(); ++i) {
    const fcl::Contactd& c = result.getContact(i);
    SurfaceContact s;
    s.triangle = static_cast<int>(c.b1);
    s.position_world = c.pos;
    // FCL 0.7's sphere–triangle and GJK paths disagree on the signs of depth and normal; take the
    // magnitude and orient the normal from the surface towards the tool axis.
    const Eigen::Vector3d p_tool = T_world_tool.inverse() * c.pos;
    const Eigen::Vector3d axis_world =
        T_world_tool * Eigen::Vector3d(0.0, 0.0, std::clamp(p_tool.z(), -tool.length_m, 0.0));
    s.normal_world = c.normal.normalized();
    if (s.normal_world.dot(axis_world - c.pos) < 0) s.normal_world = -s.normal_world;
    s.penetration_depth_m = std::abs(c.penetration_depth);
    out->push_back(s);
  }
}

}  // namespace tessera::collide
