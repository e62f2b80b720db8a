#include "tessera/world/recorder.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>

#include "tessera/common/error.hpp"

namespace tessera::world {

Recorder::Recorder(const std::filesystem::path& output_dir, const Simulation& sim)
    : dir_(output_dir), sim_(sim), wall_start_(std::chrono::steady_clock::now()) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  const auto csv_path = dir_ / "wrench.csv";
  csv_.open(csv_path);
  if (!csv_) throw Error("cannot write output file", {csv_path.string(), 0, "", -1});
  csv_ << "t_s,tool_x_m,tool_y_m,tool_z_m,force_x_N,force_y_N,force_z_N,torque_x_Nm,torque_y_Nm,torque_z_Nm,"
          "contacts,max_penetration_m\n";
  csv_ << std::setprecision(9);
  if (sim.has_fluid()) {
    const auto fluid_path = dir_ / "fluid.csv";
    fluid_csv_.open(fluid_path);
    if (!fluid_csv_) throw Error("cannot write output file", {fluid_path.string(), 0, "", -1});
    fluid_csv_ << "t_s,cavity_pressure_Pa,inflow_open,outflow_open,pump_pressure_Pa,inflow_mL_min,outflow_mL_min,"
                  "cavity_volume_mL,max_speed_m_s,warnings\n";
    fluid_csv_ << std::setprecision(9);
  }
}

void Recorder::record(const Simulation& sim) {
  const auto now = std::chrono::steady_clock::now();
  if (rows_ == 0) {
    first_record_ = now;
  } else {
    const double period_s = std::chrono::duration<double>(now - last_record_).count();
    max_period_s_ = std::max(max_period_s_, period_s);
    if (periods_s_.size() < kPeriods)
      periods_s_.push_back(period_s);
    else
      periods_s_[(rows_ - 1) % kPeriods] = period_s;
  }
  last_record_ = now;
  csv_ << sim::ns_to_seconds(sim.now_ns());
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  ToolWrench w;
  if (sim.has_tool()) {
    p = sim.tool_state().T_world_tool.translation();
    w = sim.tool_wrench();
  }
  for (int i = 0; i < 3; ++i) csv_ << ',' << p[i];
  for (int i = 0; i < 3; ++i) csv_ << ',' << w.force_N[i];
  for (int i = 0; i < 3; ++i) csv_ << ',' << w.torque_Nm[i];
  csv_ << ',' << w.num_contacts << ',' << w.max_penetration_m << '\n';
  peak_force_N_ = std::max(peak_force_N_, w.force_N.norm());
  ++rows_;
  if (sim.has_fluid() && sim.fluid_outputs().time_s != last_fluid_time_s_) {
    const FluidOutputs& f = sim.fluid_outputs();
    last_fluid_time_s_ = f.time_s;
    peak_cavity_pressure_Pa_ = std::max(peak_cavity_pressure_Pa_, f.hydraulics.cavity_pressure_Pa);
    constexpr double kmL_min = 6e7;  // m³/s -> mL/min
    fluid_csv_ << f.time_s << ',' << f.hydraulics.cavity_pressure_Pa << ',' << f.commands.inflow_open << ','
               << f.commands.outflow_open << ',' << f.commands.pump_pressure_Pa << ',' << f.hydraulics.inflow_m3_s * kmL_min
               << ',' << f.hydraulics.outflow_m3_s * kmL_min << ',' << f.cavity_volume_m3 * 1e6 << ','
               << f.report.max_speed_m_s << ",\"";
    for (std::size_t i = 0; i < f.report.warnings.size(); ++i) fluid_csv_ << (i ? "; " : "") << f.report.warnings[i];
    fluid_csv_ << "\"\n";
  }
}

void Recorder::write_summary(long commands_accepted, long commands_rejected) const {
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
  const double sim_s = sim::ns_to_seconds(sim_.now_ns());
  const auto path = dir_ / "summary.yaml";
  std::ofstream out(path);
  if (!out) throw Error("cannot write output file", {path.string(), 0, "", -1});
  out << std::setprecision(6);
  out << "scene: " << sim_.scene().name << "\n"
      << "scene_file: " << sim_.scene().file.string() << "\n"
      << "simulated_time_s: " << sim_s << "\n"
      << "wall_time_s: " << wall_s << "\n"
      << "realtime_factor: " << (wall_s > 0 ? sim_s / wall_s : 0.0) << "\n"
      << "recorded_steps: " << rows_ << "\n"
      << "peak_tool_force_N: " << peak_force_N_ << "\n"
      << "tool_commands: {accepted: " << commands_accepted << ", rejected: " << commands_rejected << "}\n";
  if (rows_ > 1) {
    // The pace of the recorded (wrench) steps on the wall clock; jitter is |period − mean period|,
    // the deviation from the nominal period when the loop keeps its pace.
    const double mean_s = std::chrono::duration<double>(last_record_ - first_record_).count() / (rows_ - 1);
    std::vector<double> jitter_s;
    for (const double p : periods_s_) jitter_s.push_back(std::abs(p - mean_s));
    const std::size_t k = (jitter_s.size() - 1) * 99 / 100;
    std::nth_element(jitter_s.begin(), jitter_s.begin() + k, jitter_s.end());
    out << "recorded_steps_wall: {rate_Hz: " << 1.0 / mean_s << ", mean_period_ms: " << mean_s * 1e3
        << ", p99_jitter_ms: " << jitter_s[k] * 1e3 << ", max_period_ms: " << max_period_s_ * 1e3
        << ", last_periods: " << jitter_s.size() << "}\n";
  }
  auto name = [](Threading t) {
    return t == Threading::kInline ? "inline" : t == Threading::kLockStep ? "lock_step" : "real_time";
  };
  if (sim_.tissue()) {
    const HandOverStats& h = sim_.tissue_hand_over();
    out << "tissue: {threading: " << name(sim_.tissue_threading()) << ", steps_posted: " << h.steps_posted
        << ", steps_handed_over: " << h.steps_taken << ", skipped_ticks: " << h.skipped_ticks
        << ", tissue_time_s: " << sim_.tissue_state().time_s << "}\n";
  }
  if (sim_.has_fluid()) {
    const HandOverStats& h = sim_.fluid_hand_over();
    out << "fluid: {threading: " << name(sim_.fluid_threading()) << ", steps_posted: " << h.steps_posted << ", steps_handed_over: "
        << h.steps_taken << ", skipped_ticks: " << h.skipped_ticks << ", fluid_time_s: " << sim_.fluid_outputs().time_s
        << ", peak_cavity_pressure_Pa: " << peak_cavity_pressure_Pa_ << "}\n";
  }
  if (sim_.view_camera()) {
    const HandOverStats& h = sim_.view_hand_over();
    out << "view: {threading: " << name(sim_.view_threading()) << ", steps_posted: " << h.steps_posted
        << ", steps_handed_over: " << h.steps_taken << ", skipped_ticks: " << h.skipped_ticks << "}\n";
  }
  out << "rate_groups:\n";
  const sim::Scheduler& scheduler = sim_.scheduler();
  for (int id = 0; id < scheduler.num_groups(); ++id) {
    const sim::GroupStats g = scheduler.stats(id);
    out << "  " << scheduler.group_name(id) << ": {rate_Hz: " << scheduler.group_rate(id).Hz() << ", steps: " << g.steps
        << ", mean_ms: " << g.mean_wall_s * 1e3 << ", p99_ms: " << g.p99_wall_s * 1e3
        << ", max_ms: " << g.max_wall_s * 1e3 << "}\n";
  }
}

}  // namespace tessera::world
