// Jaw tasks (spec jaw-larynx-rigid-muscle §8): an excitation programme run on a JawSimulator, sampled
// into the mid-incisor and hyoid trajectories (the paper's Fig. 4 outcome measure).
//
// Task file (YAML, data/jaw/tasks/*.yaml), SI units:
//   task: wide_gape                 # name
//   duration_s: 1.5
//   dt_s: 0.001
//   sample_rate_Hz: 200
//   solver: dantzig                 # pgs | dantzig | lemke | rk4 | implicit (default dantzig)
//   max_substep_s: 0.0005           # optional
//   head_rotation_deg: 15           # optional, backward > 0
//   passive_scale: {closers: 0.5}   # optional, per muscle / pair / group
//   excitation:                     # per muscle / pair / group: flat knot list t0, e0, t1, e1, …
//     openers: [0.3, 0, 0.4, 1]
// Later entries of `excitation` override earlier ones for the muscles they share.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "tessera/muscle/excitation.hpp"
#include "tessera/rigid/jaw_sim.hpp"

namespace tessera::rigid {

struct JawTask {
  std::string name;
  double duration_s = 1.0;
  double dt_s = 1e-3;
  double sample_rate_Hz = 200.0;
  SimOptions options;
  std::vector<std::pair<std::string, double>> passive_scale;
  std::vector<std::pair<std::string, muscle::Timeline>> excitation;
};

struct TaskSample {
  double time_s = 0.0;
  Eigen::Vector3d incisor_skull_m = Eigen::Vector3d::Zero();    // lower mid-incisor, skull frame
  Eigen::Vector3d hyoid_tip_world_m = Eigen::Vector3d::Zero();  // anterior hyoid tip, world (sternum) frame
  Eigen::Vector3d hyoid_tip_skull_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d larynx_world_m = Eigen::Vector3d::Zero();    // thyroid + cricoid centre of mass, world
  double menton_z_skull_m = 0.0;        // lower mandibular border at the symphysis, skull frame
  double gap_m = 0.0;                   // interincisal distance
  double bite_distance_m = 0.0;         // signed g_b
  double bite_force_N = 0.0;            // |bite reaction|
  double constraint_violation_m = 0.0;
};

// Throws tessera::Error with file, line and key of a bad entry (unknown muscle names are checked when run).
JawTask load_jaw_task(const std::filesystem::path& file);

// Runs the task from the reference posture; samples at sample_rate_Hz (first sample at t = 0).
std::vector<TaskSample> run_jaw_task(const JawModel& model, const JawTask& task);

// Writes the samples as CSV (header line, SI units: t_s, incisor_x_m, …).
void write_task_csv(const std::filesystem::path& file, const std::vector<TaskSample>& samples);

}  // namespace tessera::rigid
