// jaw_task — runs one jaw/larynx task (data/jaw/tasks/<task>.yaml) and writes the mid-incisor and hyoid
// trajectories as CSV plus a PNG plot (data/jaw/plot_trajectory.py, the paper's Fig. 4 sagittal view).
//
//   jaw_task <task.yaml> <output_dir> [--solver pgs|dantzig|lemke|rk4|implicit] [--no-plot]
// Prints the summary figures (final/max gap, hyoid displacement, constraint violation) to stdout.
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

#include "tessera/common/error.hpp"
#include "tessera/rigid/jaw_model.hpp"
#include "tessera/rigid/jaw_task.hpp"

int main(int argc, char** argv) {
  using namespace tessera::rigid;
  if (argc < 3) {
    std::cerr << "usage: jaw_task <task.yaml> <output_dir> [--solver pgs|dantzig|lemke|rk4|implicit] [--no-plot]\n";
    return 2;
  }
  try {
    JawTask task = load_jaw_task(argv[1]);
    bool plot = true;
    for (int i = 3; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--solver" && i + 1 < argc) {
        task.options.solver = parse_solver(argv[++i], "--solver");
      } else if (a == "--no-plot") {
        plot = false;
      } else {
        std::cerr << "unknown argument '" << a << "'\n";
        return 2;
      }
    }
    const JawModel model = load_default_jaw_model();
    const std::vector<TaskSample> s = run_jaw_task(model, task);
    const std::filesystem::path dir = argv[2];
    std::filesystem::create_directories(dir);
    const std::filesystem::path csv = dir / (task.name + ".csv");
    write_task_csv(csv, s);
    double max_gap = 0.0, max_violation = 0.0, min_bite = 1.0;
    for (const TaskSample& x : s) {
      max_gap = std::max(max_gap, x.gap_m);
      max_violation = std::max(max_violation, x.constraint_violation_m);
      min_bite = std::min(min_bite, x.bite_distance_m);
    }
    const TaskSample& a = s.front();
    const TaskSample& b = s.back();
    std::cout << "task " << task.name << " (" << solver_name(task.options.solver) << ", dt " << task.dt_s * 1e3 << " ms)\n"
              << "  final gap " << b.gap_m * 1e3 << " mm, max gap " << max_gap * 1e3 << " mm\n"
              << "  incisor displacement (y, z) " << (b.incisor_skull_m - a.incisor_skull_m).y() * 1e3 << ", "
              << (b.incisor_skull_m - a.incisor_skull_m).z() * 1e3 << " mm\n"
              << "  hyoid tip displacement, world (y, z) " << (b.hyoid_tip_world_m - a.hyoid_tip_world_m).y() * 1e3 << ", "
              << (b.hyoid_tip_world_m - a.hyoid_tip_world_m).z() * 1e3 << " mm\n"
              << "  larynx (thyroid + cricoid COM) displacement, world (y, z) "
              << (b.larynx_world_m - a.larynx_world_m).y() * 1e3 << ", " << (b.larynx_world_m - a.larynx_world_m).z() * 1e3 << " mm\n"
              << "  hyoid tip minus menton height (skull) " << (b.hyoid_tip_skull_m.z() - b.menton_z_skull_m) * 1e3 << " mm\n"
              << "  min bite distance " << min_bite * 1e3 << " mm, final bite force " << b.bite_force_N << " N\n"
              << "  max constraint violation " << max_violation << " m\n"
              << "  wrote " << csv.string() << "\n";
    if (plot) {
      const std::string cmd = "/usr/bin/python3 '" + (jaw_data_dir() / "plot_trajectory.py").string() + "' '" +
                              csv.string() + "' '" + (dir / (task.name + ".png")).string() + "'";
      if (std::system(cmd.c_str()) != 0) {
        std::cerr << "plotting failed: " << cmd << "\n";
        return 1;
      }
    }
  } catch (const tessera::Error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
