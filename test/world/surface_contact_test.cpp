// The surface_penalty contact in the composed simulation (the default scene's block, 5 mm nodes, and
// its 5 mm probe): pressed 2 mm and slid one node spacing, the sliding force stays finite and varies
// less, relative to its mean, than the node penalty's. (The force levels differ: at 2 mm the
// triangle contact holds 0.10 N, the node penalty, whose probe sinks between the nodes, 0.04 N.)
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "../support/probe_scene.hpp"
#include "tessera/world/simulation.hpp"

namespace tessera::world {
namespace {

Eigen::Isometry3d at(double x, double y, double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

Simulation probe_scene(const std::string& contact_type) {
  return Simulation(scene::load_scene_file(test::probe_scene_with("tessera_surface_contact_test", contact_type + ".yaml",
                                                                  "type: node_penalty", "type: " + contact_type)),
                    builtin_registry());
}

struct SlideRun {
  double held_Fz = 0.0, slide_mean_Fz = 0.0, slide_rms_dFz = 0.0, slide_min_Fz = 1e9, slide_max_Fz = 0.0;
};

// 2 mm into the block over 0.1 s, held 0.05 s, slid 5 mm along x over 0.25 s at the held depth.
SlideRun press_and_slide(const std::string& contact_type) {
  Simulation sim = probe_scene(contact_type);
  const double x0 = 0.015, y = 0.0213, z_free = 0.026, z_pressed = 0.023;
  for (int i = 1; i <= 50; ++i) {
    sim.command_tool_pose(at(x0, y, z_free + (z_pressed - z_free) * i / 50.0));
    sim.step(1);
  }
  sim.step(25);
  SlideRun r;
  r.held_Fz = sim.tool_wrench().force_N.z();
  double sum = 0.0, prev = r.held_Fz, sum_d2 = 0.0;
  const int n = 125;
  for (int i = 1; i <= n; ++i) {
    sim.command_tool_pose(at(x0 + 0.005 * i / n, y, z_pressed));
    sim.step(1);
    const Eigen::Vector3d F = sim.tool_wrench().force_N;
    EXPECT_TRUE(F.allFinite());
    sum += F.z();
    sum_d2 += (F.z() - prev) * (F.z() - prev);
    prev = F.z();
    r.slide_min_Fz = std::min(r.slide_min_Fz, F.z());
    r.slide_max_Fz = std::max(r.slide_max_Fz, F.z());
  }
  r.slide_mean_Fz = sum / n;
  r.slide_rms_dFz = std::sqrt(sum_d2 / n);
  std::printf("%s: held Fz %.4f N; sliding Fz mean %.4f N, %.4f..%.4f N, rms step-to-step change %.5f N\n",
              contact_type.c_str(), r.held_Fz, r.slide_mean_Fz, r.slide_min_Fz, r.slide_max_Fz, r.slide_rms_dFz);
  return r;
}

TEST(SurfaceContact, SlidingForceVariesLessThanTheNodePenaltys) {
  const SlideRun nodes = press_and_slide("node_penalty"), triangles = press_and_slide("surface_penalty");
  ASSERT_GT(triangles.slide_mean_Fz, 0.0);
  ASSERT_GT(nodes.slide_mean_Fz, 0.0);
  auto swing = [](const SlideRun& r) { return (r.slide_max_Fz - r.slide_min_Fz) / r.slide_mean_Fz; };
  auto roughness = [](const SlideRun& r) { return r.slide_rms_dFz / r.slide_mean_Fz; };
  std::printf("swing (max - min) / mean: triangles %.3f, nodes %.3f; rms change / mean: triangles %.4f, nodes %.4f\n",
              swing(triangles), swing(nodes), roughness(triangles), roughness(nodes));
  EXPECT_LT(swing(triangles), 0.7 * swing(nodes));
  EXPECT_LT(roughness(triangles), 0.7 * roughness(nodes));
}

}  // namespace
}  // namespace tessera::world
