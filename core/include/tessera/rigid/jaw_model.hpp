// JawModel — the immutable description of the jaw/larynx multibody (spec jaw-larynx-rigid-muscle §2-§5):
// bodies with mesh-derived mass properties, straight-line muscles, membrane strands, the two TMJ
// point-on-plane constraints, the unilateral bite plane and the cricothyroid hinge.
//
// Loaded from data/jaw/: jaw.urdf (bodies, masses, meshes, joints; parsed with urdfdom) and
// jaw_muscles.yaml (landmarks, planes, muscles, strands, groups, damping). All geometry is stored in the
// skull frame S of the reference (CT, teeth together) posture, head upright: origin midway between the
// condyle points, x to the patient's right, y anterior, z superior, metres. A dynamic body's frame is its
// principal inertia frame at its centre of mass; attachment points are stored in that frame.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "tessera/muscle/excitation.hpp"
#include "tessera/muscle/muscle_law.hpp"
#include "tessera/rigid/mass_properties.hpp"

namespace tessera::rigid {

struct Body {
  std::string name;
  bool fixed = false;        // ground (skull, sternum)
  bool follows_head = false; // turned with the head rotation (skull, and the mandible's start pose)
  double mass_kg = 0.0;
  Eigen::Vector3d principal_inertia_kg_m2 = Eigen::Vector3d::Zero();
  Eigen::Isometry3d T_skull_body = Eigen::Isometry3d::Identity();  // reference pose (COM principal frame)
  Eigen::Isometry3d T_skull_link = Eigen::Isometry3d::Identity();  // reference pose of the URDF link frame
  double linear_damping_per_s = 0.0;   // c_t / m
  double angular_damping_per_s = 0.0;  // c_r / I (isotropic rate)
};

// A point fixed in a body; point_body_m is in that body's frame (for ground bodies: the skull frame S).
struct Attachment {
  int body = -1;
  Eigen::Vector3d point_body_m = Eigen::Vector3d::Zero();
};

struct MuscleElement {
  std::string name;  // "r_AT", "l_AT", …, "TA"
  Attachment origin, insertion;
  muscle::MuscleParams params;
};

// Axial spring between two body points, F = k (l − l₀) + c l̇ (spec §4). A ligament is tension-only and
// slack below its rest (slack) length l₀: F = max(0, k (l − l₀) + c l̇) for l > l₀, else 0.
struct Strand {
  std::string name;
  Attachment a, b;
  double stiffness_N_per_m = 0.0, damping_Ns_per_m = 0.0, rest_length_m = 0.0;
  bool tension_only = false;
};

// n̂ᵀ(c − o) = 0 (bilateral) or ≥ 0 (unilateral) for the body point c; plane fixed in the skull (spec §3.1-3.2).
struct PlaneConstraint {
  std::string name;  // "tmj_right", "tmj_left", "fossa_right", "fossa_left", "bite"
  Attachment point;
  Eigen::Vector3d plane_point_skull_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_skull = Eigen::Vector3d::UnitZ();
  bool unilateral = false;
};

// Revolute joint between two dynamic bodies (spec §3.4), pivot and axis given in S at the reference pose.
struct Hinge {
  std::string name;
  int body_a = -1, body_b = -1;
  Eigen::Vector3d pivot_skull_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_skull = Eigen::Vector3d::UnitX();
};

struct JawModel {
  std::vector<Body> bodies;
  std::vector<MuscleElement> muscles;
  std::vector<muscle::Group> groups;  // functional groups and bilateral pairs, as muscle indices
  std::vector<Strand> strands;        // membrane strands, then ligaments, then muscle length limits (tension_only)
  std::vector<PlaneConstraint> planes;
  std::vector<Hinge> hinges;
  Eigen::Vector3d gravity_m_per_s2{0.0, 0.0, -9.81};  // world frame (head upright)
  Eigen::Vector3d head_pivot_skull_m = Eigen::Vector3d::Zero();
  Attachment lower_incisor;                // mandible mid-incisor point
  Eigen::Vector3d upper_incisor_skull_m = Eigen::Vector3d::Zero();
  Attachment hyoid_tip;                    // anterior tip of the hyoid body
  Attachment menton;                       // lower mandibular border at the symphysis
  std::vector<MassProperties> mass_properties;  // per body (zero for ground bodies), mesh frame = S

  int body(const std::string& name) const;    // throws tessera::Error if unknown
  int muscle(const std::string& name) const;  // throws tessera::Error if unknown
  std::vector<std::string> muscle_names() const;
};

// Throws tessera::Error naming the file, line and field of the first bad entry.
JawModel load_jaw_model(const std::filesystem::path& urdf_file, const std::filesystem::path& muscles_file);
// data/jaw/jaw.urdf + data/jaw/jaw_muscles.yaml of this source tree.
JawModel load_default_jaw_model();
std::filesystem::path jaw_data_dir();

}  // namespace tessera::rigid
