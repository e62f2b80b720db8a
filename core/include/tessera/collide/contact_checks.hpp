// Checks that tell when node-penalty contact cannot see the tool: tunnelling through the surface
// between two updates, and a tool that sits inside the tissue with no surface node touching it.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "tessera/collide/tool.hpp"

namespace tessera::collide {

// Surface nodes the tool passed over between two updates without holding them: outside the tool at
// T_to but inside it at one of the intermediate poses T(s), s = j/m, j = 1 … m − 1, on the straight
// translation and the geodesic rotation from T_from to T_to, with m = ⌈motion / (radius / 2)⌉ and
// motion = ‖Δt‖ + |Δθ| · length (the largest displacement of a point of the axis). A node inside at
// T_from is not counted (the tool left it). Zero when the tool moves less than half its radius.
int count_tunnelled_nodes(const ToolModel& tool, const Eigen::Isometry3d& T_from, const Eigen::Isometry3d& T_to,
                          const Eigen::Matrix3Xd& positions_m, const std::vector<int>& surface_nodes);

// Whether p lies inside the closed, outward-oriented triangle surface (triangles index
// surface_nodes, whose entries index positions_m): generalised winding number w(p) = Σ Ω_t / 4π > ½
// (Jacobson, Kavan & Sorkine-Hornung 2013, eq. 3), each triangle's signed solid angle Ω_t by Van
// Oosterom & Strackee (1983): tan(Ω/2) = a·(b×c) / (abc + (a·b)c + (b·c)a + (c·a)b).
bool inside_closed_surface(const Eigen::Vector3d& p, const Eigen::Matrix3Xd& positions_m,
                           const Eigen::Matrix3Xi& triangles, const std::vector<int>& surface_nodes);

}  // namespace tessera::collide
