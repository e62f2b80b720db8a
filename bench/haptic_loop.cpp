// Haptic loop of the default scene in real time: the loop tessera_sim runs (one wrench tick at a time,
// paced by the wall clock), driven by the probe bag's motion, with the achieved wrench rate and the
// p99 period jitter.
//
// The tool follows press_motion of scripts/make_bags.py (the motion of data/bags/probe_press.bag:
// 5 mm above the block, press 4 mm in over 1.5 s, slide 10 mm, retract; 6 s), repeated, sampled at
// 100 Hz as the bag is. Each wall period of 1/(rate · speed) the loop advances the simulation by one
// tick of the contact's rate group (Simulation::advance_to_ns) and reads the wrench. With
// --tissue-threading real_time (the default, what tessera_sim does with ~tissue_threading real_time)
// the tissue steps on its own thread and hands over at the tissue ticks it has finished; inline, a
// tick where the tissue steps costs the tissue step on the haptic thread. Figures: ticks run, achieved
// rate (ticks / wall time), the period between tick starts (mean, mean and p99 of |period − nominal|,
// max), ticks that overran their period, the haptic thread's CPU time at tissue ticks and at the
// others, and the tissue's achieved rate (steps handed over / wall time) and skipped hand-overs.
// Force accuracy: before the timed run the same motion is simulated for one period (6 s) in
// lock-step, inline, with the tissue stepped at every tick of the wrench rate and no local model (the
// reference); the timed run's |F| at each tick is compared with the reference's at the same time in
// the period: peak |F|, and the max and RMS of the difference over the ticks where either touches.
// --local-model on|off sets the contact's local_model (penalty_contact.hpp (L1)–(L3)) of the timed
// run; by default the scene's.
//
// Usage: bench_haptic_loop [--seconds S = 60] [--speed F = 1] [--scene PATH = data/scenes/tissue_probe.yaml]
//                          [--tissue-threading inline|lock_step|real_time = real_time]
//                          [--priority P = 80: SCHED_FIFO priority of the haptic thread, 0 = time-shared]
//                          [--local-model on|off]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tessera/common/error.hpp"
#include "tessera/sim/thread_priority.hpp"
#include "tessera/world/simulation.hpp"

using namespace tessera;

namespace {

double ramp(double t, double t0, double t1) {
  if (t <= t0) return 0.0;
  if (t >= t1) return 1.0;
  return 0.5 - 0.5 * std::cos(M_PI * (t - t0) / (t1 - t0));
}

// scripts/make_bags.py press_motion (top face z = 0.02 m, probe radius 5 mm, block centre x = y = 0.02 m).
Eigen::Vector3d press_motion(double t) {
  const double z_free = 0.02 + 0.005 + 0.005, z_pressed = 0.02 + 0.005 - 0.004;
  const double z = z_free + (z_pressed - z_free) * (ramp(t, 0.5, 2.0) - ramp(t, 4.5, 5.8));
  return {0.02 - 0.005 + 0.010 * ramp(t, 2.3, 4.3), 0.02, z};
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::min<double>(v.size() - 1, std::floor(p * (v.size() - 1) + 0.5)))];
}

// The scene file with its contact's local_model set (mesh paths made absolute), as a temporary file.
std::filesystem::path with_local_model(const std::string& scene_path, bool on) {
  std::ifstream in(scene_path);
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  const std::string dir = std::filesystem::absolute(std::filesystem::path(scene_path).parent_path()).string() + "/";
  for (std::size_t at = s.find("../meshes/"); at != std::string::npos; at = s.find("../meshes/", at + dir.size() + 10))
    s.insert(at, dir);
  const std::size_t contact = s.find("type: node_penalty");
  if (contact == std::string::npos) throw Error("--local-model needs a node_penalty contact", {scene_path, 0, "components.contact.type", -1});
  s.insert(contact + 18, std::string("\n    local_model: ") + (on ? "true" : "false"));
  const auto out = std::filesystem::temp_directory_path() / "tessera_bench_haptic_loop" / (on ? "with.yaml" : "without.yaml");
  std::filesystem::create_directories(out.parent_path());
  std::ofstream(out) << s;
  return out;
}

// The bench's tool motion at simulated time t_ns: the bag's 100 Hz samples of press_motion, repeated.
Eigen::Isometry3d tool_pose(tessera::sim::TimeNs t_ns) {
  const double t_s = std::fmod(tessera::sim::ns_to_seconds(t_ns), 6.0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = press_motion(std::floor(t_s * 100.0) / 100.0);
  return T;
}

double thread_cpu_s() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 60.0, speed = 1.0;
  std::string scene_path = std::string(TESSERA_DATA_DIR) + "/scenes/tissue_probe.yaml";
  std::string threading = "real_time";
  int priority = 80;
  std::string local_model;  // empty: the scene's
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--seconds") && i + 1 < argc) seconds = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--speed") && i + 1 < argc) speed = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--scene") && i + 1 < argc) scene_path = argv[++i];
    else if (!std::strcmp(argv[i], "--tissue-threading") && i + 1 < argc) threading = argv[++i];
    else if (!std::strcmp(argv[i], "--priority") && i + 1 < argc) priority = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--local-model") && i + 1 < argc) local_model = argv[++i];
    else {
      std::fprintf(stderr, "usage: bench_haptic_loop [--seconds S] [--speed F] [--scene PATH] "
                           "[--tissue-threading inline|lock_step|real_time] [--priority P] [--local-model on|off]\n");
      return 2;
    }
  }
  try {
    if (!local_model.empty() && local_model != "on" && local_model != "off")
      throw Error("--local-model must be on or off", {"", 0, "--local-model", -1});
    // The reference: one motion period, tissue at the wrench rate (after the wrench's group at shared
    // ticks), inline, no local model.
    std::vector<double> reference_N;
    double reference_cpu_s = 0.0, tissue_Hz = 0.0;
    {
      scene::SceneFile ref_scene = scene::load_scene_file(with_local_model(scene_path, false));
      const std::string tissue_group = ref_scene.find("tissue")->rate_group, wrench_group = ref_scene.find("contact")->rate_group;
      tissue_Hz = ref_scene.rate_Hz(tissue_group);
      for (auto& g : ref_scene.rates)
        if (g.name == tissue_group) g.rate_Hz = ref_scene.rate_Hz(wrench_group);
      std::stable_partition(ref_scene.rates.begin(), ref_scene.rates.end(), [&](const auto& g) { return g.name == wrench_group; });
      world::Simulation ref(std::move(ref_scene), world::builtin_registry());
      const sim::Rate tick = ref.wrench_rate();
      const double c0 = thread_cpu_s();
      while (sim::ns_to_seconds(ref.now_ns()) < 6.0) {
        ref.command_tool_pose(tool_pose(ref.now_ns()));
        ref.advance_to_ns(tick.next_tick_after(ref.now_ns()));
        reference_N.push_back(ref.tool_wrench().force_N.norm());
      }
      reference_cpu_s = thread_cpu_s() - c0;
    }
    world::Simulation sim(scene::load_scene_file(local_model.empty() ? std::filesystem::path(scene_path)
                                                                      : with_local_model(scene_path, local_model == "on")),
                          world::builtin_registry());
    if (threading == "lock_step") sim.set_tissue_threading(world::Threading::kLockStep);
    else if (threading == "real_time") sim.set_tissue_threading(world::Threading::kRealTime);
    else if (threading != "inline") throw Error("--tissue-threading must be inline, lock_step or real_time", {"", 0, "--tissue-threading", -1});
    // After the tissue thread has started: a thread inherits its creator's policy, and the tissue
    // thread must stay time-shared.
    const std::string refused = priority > 0 ? sim::request_realtime_priority(priority) : "time-shared";
    const sim::Rate tick = sim.wrench_rate();
    const sim::Rate main = sim::Rate::from_Hz(sim.scene().rate_Hz("main"));
    using Clock = std::chrono::steady_clock;
    const double nominal_s = tick.period_s() / speed;
    std::vector<double> periods_s, tissue_cpu_s, wrench_cpu_s;
    long overruns = 0, ticks = 0;
    double peak_force_N = 0.0, max_error_N = 0.0, max_error_at_s = 0.0, sum_sq_error_N2 = 0.0;
    long compared = 0;
    const Clock::time_point start = Clock::now();
    Clock::time_point next = start, last_start = start;
    while (std::chrono::duration<double>(Clock::now() - start).count() < seconds) {
      std::this_thread::sleep_until(next);
      const Clock::time_point t_start = Clock::now();
      if (ticks > 0) periods_s.push_back(std::chrono::duration<double>(t_start - last_start).count());
      last_start = t_start;
      const sim::TimeNs t0 = sim.now_ns(), t1 = tick.next_tick_after(t0);
      sim.command_tool_pose(tool_pose(t0));
      const bool tissue_tick = main.ticks_before(t1) != main.ticks_before(t0);
      const double c0 = thread_cpu_s();
      sim.advance_to_ns(t1);
      const double F = sim.tool_wrench().force_N.norm();
      peak_force_N = std::max(peak_force_N, F);
      const double F_ref = reference_N[tick.ticks_before(t0) % static_cast<std::int64_t>(reference_N.size())];
      (tissue_tick ? tissue_cpu_s : wrench_cpu_s).push_back(thread_cpu_s() - c0);
      if (F > 0.0 || F_ref > 0.0) {
        if (std::abs(F - F_ref) > max_error_N) {
          max_error_N = std::abs(F - F_ref);
          max_error_at_s = std::fmod(sim::ns_to_seconds(t0), 6.0);
        }
        sum_sq_error_N2 += (F - F_ref) * (F - F_ref);
        ++compared;
      }
      ++ticks;
      next += std::chrono::nanoseconds(static_cast<std::int64_t>(nominal_s * 1e9));
      if (Clock::now() > next) {
        ++overruns;
        next = Clock::now();  // no catch-up burst: the next tick starts now
      }
    }
    const double wall_s = std::chrono::duration<double>(Clock::now() - start).count();
    const world::HandOverStats tissue = sim.tissue_hand_over();
    std::vector<double> jitter_s;
    for (const double p : periods_s) jitter_s.push_back(std::abs(p - nominal_s));
    double mean_period = 0.0;
    for (const double p : periods_s) mean_period += p / periods_s.size();
    auto mean = [](const std::vector<double>& v) {
      double s = 0.0;
      for (const double x : v) s += x;
      return v.empty() ? 0.0 : s / v.size();
    };
    std::printf("# haptic loop: %s, wrench rate %.0f Hz, speed %.2f (nominal period %.3f ms), tissue threading %s, haptic thread %s, %.1f s wall\n",
                sim.scene().name.c_str(), tick.Hz(), speed, nominal_s * 1e3, threading.c_str(),
                refused.empty() ? ("SCHED_FIFO " + std::to_string(priority)).c_str() : refused.c_str(), wall_s);
    std::printf("ticks %ld  achieved %.1f Hz (%.1f %% of nominal)  simulated %.3f s\n", ticks, ticks / wall_s,
                100.0 * ticks / wall_s * nominal_s, sim::ns_to_seconds(sim.now_ns()));
    std::printf("period mean %.3f ms  |period - nominal| mean %.3f ms p99 %.3f ms  max period %.3f ms  overruns %ld (%.1f %%)\n",
                mean_period * 1e3, mean(jitter_s) * 1e3, percentile(jitter_s, 0.99) * 1e3,
                periods_s.empty() ? 0.0 : *std::max_element(periods_s.begin(), periods_s.end()) * 1e3, overruns,
                100.0 * overruns / std::max<long>(1, ticks));
    std::printf("tissue: %lld steps handed over (%.1f Hz of %.0f Hz nominal), %lld skipped hand-overs, tissue time %.3f s\n",
                static_cast<long long>(tissue.steps_taken), tissue.steps_taken / wall_s, main.Hz() * speed,
                static_cast<long long>(tissue.skipped_ticks), sim.tissue_state().time_s);
    std::printf("haptic thread CPU per tick: at tissue ticks mean %.3f ms p99 %.3f ms (%zu ticks); wrench only mean %.3f ms p99 %.3f ms (%zu ticks)\n",
                mean(tissue_cpu_s) * 1e3, percentile(tissue_cpu_s, 0.99) * 1e3, tissue_cpu_s.size(),
                mean(wrench_cpu_s) * 1e3, percentile(wrench_cpu_s, 0.99) * 1e3, wrench_cpu_s.size());
    std::printf("peak |F| %.4f N; against the reference (tissue at %.0f Hz instead of %.0f, inline, no local model; %.1f s CPU): "
                "peak |F| %.4f N, max |dF| %.4f N (at %.3f s of the period), RMS dF %.4f N over %ld ticks in contact; local model %s\n",
                peak_force_N, tick.Hz(), tissue_Hz, reference_cpu_s, *std::max_element(reference_N.begin(), reference_N.end()),
                max_error_N, max_error_at_s, std::sqrt(sum_sq_error_N2 / std::max<long>(1, compared)), compared,
                local_model.empty() ? "as the scene sets" : local_model.c_str());
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_haptic_loop: %s\n", e.what());
    return 1;
  }
  return 0;
}
