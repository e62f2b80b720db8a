// The demo's scope path (data/bags/hysteroscope_survey_poses.csv, written by scripts/make_bags.py with
// the bag it drives) against the shipped uterus (data/meshes/uterus_cavity.msh): the rigid scope
// passes the open cervical canal and sweeps the cavity without touching tissue, and touches only at
// the fundus, where the bag plans it.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tessera/mesh/io.hpp"
#include "tessera/mesh/surface.hpp"

namespace tessera::mesh {
namespace {

const std::filesystem::path kData(TESSERA_DATA_DIR);

struct ScopePose {
  double t_s;
  Eigen::Isometry3d T_world_tool;
};

std::vector<ScopePose> read_poses(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t_s,x_m,y_m,z_m,qw,qx,qy,qz");
  std::vector<ScopePose> poses;
  while (std::getline(in, line)) {
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream f(line);
    double t, x, y, z, qw, qx, qy, qz;
    f >> t >> x >> y >> z >> qw >> qx >> qy >> qz;
    EXPECT_FALSE(f.fail()) << line;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
    T.translation() = Eigen::Vector3d(x, y, z);
    poses.push_back({t, T});
  }
  return poses;
}

// Distance from p to the scope's surface (negative inside): a capsule of radius r around the segment
// from the tip (tool origin) back along −z for length L (collide::ToolModel's convention).
double scope_distance(const Eigen::Isometry3d& T, double radius_m, double length_m, const Eigen::Vector3d& p) {
  const Eigen::Vector3d a = T.translation(), axis = -T.linear().col(2);
  const double s = std::clamp((p - a).dot(axis), 0.0, length_m);
  return (p - (a + s * axis)).norm() - radius_m;
}

TEST(ScopePath, ClearsTheCanalAndCavityUntilTheFundus) {
  const TetMesh wall = read_tet_mesh(kData / "meshes/uterus_cavity.msh");
  const Surface surface = extract_surface(wall);
  const std::vector<ScopePose> poses = read_poses(kData / "bags/hysteroscope_survey_poses.csv");
  ASSERT_EQ(poses.size(), 601u);
  // data/scenes/hysteroscopy.yaml's tool: capsule_tool, radius_m 0.0025, length_m 0.1.
  const double radius_m = 0.0025, length_m = 0.1;
  // The inner fundus pole, the node the cap's front is aimed at.
  int pole = -1;
  for (int v = 0; v < surface.mesh.num_vertices(); ++v)
    if (surface.mesh.positions_m.col(v).head<2>().norm() < 1e-12 &&
        (pole < 0 || surface.mesh.positions_m(2, v) < surface.mesh.positions_m(2, pole)))
      pole = v;
  ASSERT_GE(pole, 0);
  EXPECT_NEAR(surface.mesh.positions_m(2, pole), 0.065, 1e-12);
  double first_contact_s = -1, deepest_m = 1e9, min_clearance_elsewhere_m = 1e9;
  for (const ScopePose& p : poses) {
    for (int v = 0; v < surface.mesh.num_vertices(); ++v) {
      const double d = scope_distance(p.T_world_tool, radius_m, length_m, surface.mesh.positions_m.col(v));
      if (v != pole) {
        min_clearance_elsewhere_m = std::min(min_clearance_elsewhere_m, d);
        continue;
      }
      if (d < 0 && first_contact_s < 0) first_contact_s = p.t_s;
      deepest_m = std::min(deepest_m, d);
    }
  }
  // Planned touch: the cap's front (tip + 2.5 mm) reaches the fundus at tip z = 62.5 mm, t = 4.42 s on
  // the bag's cosine ramp; the deepest press is 1.5 mm (tip z = 64 mm).
  EXPECT_NEAR(first_contact_s, 4.42, 0.02);
  EXPECT_NEAR(deepest_m, -0.0015, 1e-6);
  // Every other node stays off the scope over the whole path (entry, ±0.18 rad sweep about the canal's
  // middle, press, withdrawal). The nearest, just above the internal os (r = 4.19 mm, 7.2 mm above
  // the pivot), comes within 0.33 mm of the shaft at the sweep's extremes; the canal's facets sag at
  // most r (1 − cos 7.5°) = 0.03 mm between its nodes.
  EXPECT_GT(min_clearance_elsewhere_m, 0.0003);
}

}  // namespace
}  // namespace tessera::mesh
