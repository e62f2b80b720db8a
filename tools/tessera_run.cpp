// tessera_run — runs a scene headless without ROS, in lock-step, and prints timing and the tool wrench.
//
//   tessera_run SCENE.yaml [--steps N] [--tool-position X Y Z] [--output-dir DIR]
//
// --tool-position holds the tool at a fixed world position (metres); --output-dir writes wrench.csv
// and summary.yaml as the tessera_sim node does. Errors print the message and exit 1.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>
#include <string>

#include "tessera/common/error.hpp"
#include "tessera/world/recorder.hpp"
#include "tessera/world/simulation.hpp"

int main(int argc, char** argv) {
  using namespace tessera;
  if (argc < 2 || !std::strcmp(argv[1], "--help")) {
    std::cerr << "usage: tessera_run SCENE.yaml [--steps N] [--tool-position X Y Z] [--output-dir DIR]\n";
    return 2;
  }
  try {
    int steps = 500;
    std::unique_ptr<Eigen::Vector3d> tool_position;
    std::string output_dir;
    for (int i = 2; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--steps" && i + 1 < argc) {
        steps = std::atoi(argv[++i]);
      } else if (a == "--tool-position" && i + 3 < argc) {
        tool_position = std::make_unique<Eigen::Vector3d>(std::atof(argv[i + 1]), std::atof(argv[i + 2]), std::atof(argv[i + 3]));
        i += 3;
      } else if (a == "--output-dir" && i + 1 < argc) {
        output_dir = argv[++i];
      } else {
        throw Error("unknown or incomplete argument '" + a + "'");
      }
    }
    world::Simulation sim(scene::load_scene_file(argv[1]), world::builtin_registry());
    std::unique_ptr<world::Recorder> recorder;
    if (!output_dir.empty()) recorder = std::make_unique<world::Recorder>(output_dir, sim);
    if (tool_position) {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.translation() = *tool_position;
      sim.command_tool_pose(T);
    }
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < steps; ++i) {
      sim.step(1);
      if (recorder) recorder->record(sim);
    }
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (recorder) recorder->write_summary(tool_position ? 1 : 0, 0);
    const double sim_s = sim::ns_to_seconds(sim.now_ns());
    std::printf("scene %s: %d main steps, %.4f s simulated in %.4f s wall (%.3f ms/step, real-time factor %.2f)\n",
                sim.scene().name.c_str(), steps, sim_s, wall_s, 1e3 * wall_s / steps, sim_s / wall_s);
    const sim::Scheduler& s = sim.scheduler();
    for (int g = 0; g < s.num_groups(); ++g) {
      const sim::GroupStats st = s.stats(g);
      std::printf("  group %-8s %7.1f Hz  %6lld steps  mean %.3f ms  p99 %.3f ms  max %.3f ms\n", s.group_name(g).c_str(),
                  s.group_rate(g).Hz(), static_cast<long long>(st.steps), 1e3 * st.mean_wall_s, 1e3 * st.p99_wall_s,
                  1e3 * st.max_wall_s);
    }
    if (sim.has_tool()) {
      const world::ToolWrench w = sim.tool_wrench();
      std::printf("  tool %s force [%.6g %.6g %.6g] N (tool frame), %d contacts, max penetration %.3g m\n",
                  sim.tool().name.c_str(), w.force_N.x(), w.force_N.y(), w.force_N.z(), w.num_contacts,
                  w.max_penetration_m);
    }
    return 0;
  } catch (const Error& e) {
    std::cerr << "tessera_run: " << e.what() << "\n";
    return 1;
  }
}
