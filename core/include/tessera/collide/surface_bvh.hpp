// Rigid tool vs deforming tissue surface with FCL (Pan, Chitta, Manocha, "FCL: A general purpose
// library for collision and proximity queries", ICRA 2012): the surface triangles in bounding-volume
// hierarchies built once from the rest shape and refitted to the current vertex positions (the tree
// topology is kept, only the volumes change), queried against the tool's capsule or sphere
// (ToolModel) for the triangle contacts (AABB tree, refitted every step in O(n)) and for the closest
// distance (OBB-RSS tree, refitted in O(n log n) on the first distance query after a move).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "tessera/collide/tool.hpp"

namespace tessera::collide {

struct SurfaceDistance {
  double distance_m = 0.0;                // > 0 apart; 0 when touching or overlapping
  Eigen::Vector3d point_on_surface_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d point_on_tool_world = Eigen::Vector3d::Zero();
  int triangle = -1;                      // closest surface triangle
};

struct SurfaceContact {
  int triangle = -1;
  Eigen::Vector3d position_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_world = Eigen::Vector3d::Zero();   // unit, from the surface towards the tool
  double penetration_depth_m = 0.0;
};

class SurfaceBvh {
 public:
  // Triangles index the columns of positions_m; an index out of range or a non-finite position is a
  // tessera::Error naming the triangle or vertex.
  SurfaceBvh(const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xi& triangles);
  ~SurfaceBvh();
  SurfaceBvh(SurfaceBvh&&) noexcept;
  SurfaceBvh& operator=(SurfaceBvh&&) noexcept;

  // Moves the vertices to positions_m (same count) and refits the contact hierarchy.
  void refit(const Eigen::Matrix3Xd& positions_m);

  // Closest points between the tool at T_world_tool and the surface (FCL's GJK for capsules, run to
  // a 1e-12 m stop threshold; spheres use FCL's closed form). 0 when they overlap. Non-const: it
  // refits the distance hierarchy if the surface moved since the last distance query.
  SurfaceDistance distance(const ToolModel& tool, const Eigen::Isometry3d& T_world_tool);

  // Triangles the tool overlaps (at most max_contacts), with FCL's per-triangle contact estimate
  // (depth of the tool into that triangle's closest feature).
  void contacts(const ToolModel& tool, const Eigen::Isometry3d& T_world_tool, int max_contacts,
                std::vector<SurfaceContact>* out) const;

  int num_triangles() const;
  int num_vertices() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tessera::collide
