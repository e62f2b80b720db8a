// Mass properties of a closed, outward-oriented triangle surface (uniform density).
//
// Volume, centroid and inertia tensor from the divergence theorem applied face by face: the polyhedral
// volume integrals of Mirtich 1996 ("Fast and accurate computation of polyhedral mass properties",
// J. Graphics Tools 1(2)) in the compact per-triangle form of Eberly ("Polyhedral Mass Properties
// (Revisited)", Geometric Tools 2002, eqs. for ∫1, ∫x, ∫x², ∫xy over the solid). Written here because
// neither Eigen nor Bullet provides exact mesh inertia (Bullet's btConvexTriangleMeshShape only
// approximates it, and only for convex hulls).
#pragma once

#include <Eigen/Core>
#include <string>

#include "tessera/mesh/tet_mesh.hpp"

namespace tessera::rigid {

struct MassProperties {
  double mass_kg = 0.0;
  double volume_m3 = 0.0;
  Eigen::Vector3d centroid_m = Eigen::Vector3d::Zero();          // in the mesh frame
  Eigen::Matrix3d inertia_kg_m2 = Eigen::Matrix3d::Zero();       // about the centroid, mesh-frame axes
  // Principal frame: inertia = R diag(principal) Rᵀ, R a proper rotation (columns = principal axes).
  Eigen::Vector3d principal_kg_m2 = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_mesh_principal = Eigen::Matrix3d::Identity();
};

// Mass properties of `surface` scaled to total mass `mass_kg` (ρ = m / V). Throws tessera::Error (file =
// `source`) if the surface encloses no positive volume (open, inverted or degenerate mesh).
MassProperties mass_properties(const mesh::TriMesh& surface, double mass_kg, const std::string& source = "");

// Reads a Wavefront OBJ surface ("v x y z" and triangular or polygonal "f" records, fans triangulated),
// multiplying coordinates by `scale_to_m` (0.001 for millimetres). Throws tessera::Error with file and line.
mesh::TriMesh read_obj(const std::string& path, double scale_to_m);

}  // namespace tessera::rigid
