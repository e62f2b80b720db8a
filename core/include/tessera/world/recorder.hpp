// Writes a simulation's outputs to a folder: wrench.csv (one row per recorded step) and, at the
// end, summary.yaml (scene, simulated and wall time, real-time factor, per-rate-group timing, the
// wall-clock pace of the recorded steps, tool command counts, peak force, tissue, fluid
// and view hand-overs). With a fluid: fluid.csv, one row per fluid hand-over.
#pragma once

#include <chrono>
#include <filesystem>
#include <fstream>
#include <vector>

#include "tessera/world/simulation.hpp"

namespace tessera::world {

class Recorder {
 public:
  // Creates `output_dir` if needed; throws Error if it cannot be written.
  Recorder(const std::filesystem::path& output_dir, const Simulation& sim);

  // Appends the current tool state and wrench: t_s, tool position (world), force and torque
  // (tool frame), contact count and largest penetration. With a fluid, after each hand-over also a
  // fluid.csv row: fluid time, cavity pressure, valve openings and pump, mean flows, distension
  // volume, max speed and the step's warnings.
  void record(const Simulation& sim);
  // Writes summary.yaml; commands_accepted/rejected are the tool-command counts of the caller.
  void write_summary(long commands_accepted, long commands_rejected) const;

 private:
  std::filesystem::path dir_;
  const Simulation& sim_;
  std::ofstream csv_, fluid_csv_;
  double last_fluid_time_s_ = -1.0;
  double peak_cavity_pressure_Pa_ = 0.0;
  std::chrono::steady_clock::time_point wall_start_;
  long rows_ = 0;
  // Wall time between consecutive record() calls: the last kPeriods in a ring, all in the sums.
  static constexpr std::size_t kPeriods = 65536;
  std::chrono::steady_clock::time_point first_record_, last_record_;
  std::vector<double> periods_s_;
  double max_period_s_ = 0.0;
  double peak_force_N_ = 0.0;
};

}  // namespace tessera::world
