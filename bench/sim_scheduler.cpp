// bench_sim_scheduler — figures for the multi-rate scheduler (core/sim).
//
//  1. Single-thread overhead per tick: empty callbacks at 1000/250/30 Hz (and 8 groups) advanced
//     through simulated time as fast as possible; wall time / callbacks.
//  2. Threaded lock-step throughput: the same groups on their own threads, callbacks per second.
//  3. MeetingPoint with groups of (2, 4, 1) empty workers (spec §8.1 layout): time per cycle.
//  4. Real time: a 1 kHz group (plus a 30 Hz group with ~2 ms of work, like a renderer) paced by the
//     wall clock for --seconds; achieved rate, p99 period jitter, overruns, skipped ticks.
//
// Usage: bench_sim_scheduler [--seconds S] [--real-time-factor F]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "tessera/common/error.hpp"
#include "tessera/sim/scheduler.hpp"
#include "tessera/sim/sync.hpp"

using namespace tessera::sim;

namespace {

double wall_s(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

void busy_for(double seconds) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < until) {
  }
}

void single_thread_overhead(int n_groups, double sim_seconds) {
  Scheduler s;
  long calls = 0;
  const double rates[] = {1000.0, 250.0, 30.0, 500.0, 100.0, 60.0, 25.0, 10.0};
  for (int g = 0; g < n_groups; ++g)
    s.add_group("g" + std::to_string(g), rates[g], [&calls](TimeNs, double) { ++calls; });
  const auto a = std::chrono::steady_clock::now();
  s.advance_to(seconds_to_ns(sim_seconds));
  const auto b = std::chrono::steady_clock::now();
  std::printf("single-thread, %d groups: %ld callbacks in %.3f s wall: %.1f ns per tick\n", n_groups, calls,
              wall_s(a, b), 1e9 * wall_s(a, b) / static_cast<double>(calls));
}

void lock_step_threads(double sim_seconds) {
  Scheduler s;
  const double rates[] = {1000.0, 250.0, 30.0};
  for (int g = 0; g < 3; ++g) s.add_group("g" + std::to_string(g), rates[g], [](TimeNs, double) {});
  const auto a = std::chrono::steady_clock::now();
  s.start({Pacing::kLockStep, seconds_to_ns(sim_seconds)});
  s.wait();
  const auto b = std::chrono::steady_clock::now();
  long calls = 0;
  for (int g = 0; g < 3; ++g) calls += s.stats(g).steps;
  std::printf("lock-step threads, 3 groups: %ld callbacks in %.3f s wall: %.2f us per tick, %.0f sim s / wall s\n",
              calls, wall_s(a, b), 1e6 * wall_s(a, b) / static_cast<double>(calls), sim_seconds / wall_s(a, b));
}

void meeting_point_cycles(int cycles) {
  MeetingPoint mp({2, 4, 1});
  std::vector<std::unique_ptr<SynchronizedThread>> workers;
  for (int g = 0; g < mp.num_groups(); ++g)
    for (int i = 0; i < mp.group_size(g); ++i) workers.push_back(std::make_unique<SynchronizedThread>(mp, g, [] {}));
  const auto a = std::chrono::steady_clock::now();
  for (int c = 0; c < cycles; ++c) mp.cycle();
  const auto b = std::chrono::steady_clock::now();
  std::printf("meeting point (2, 4, 1) on %u hardware threads: %d cycles, %.2f us per cycle\n",
              std::thread::hardware_concurrency(), cycles, 1e6 * wall_s(a, b) / cycles);
}

void real_time(double seconds, double rtf) {
  Scheduler s;
  const int haptic = s.add_group("haptic", 1000.0, [](TimeNs, double) {});
  const int vision = s.add_group("vision", 30.0, [](TimeNs, double) { busy_for(0.002); });
  s.start({Pacing::kRealTime, seconds_to_ns(seconds * rtf), rtf});
  s.wait();
  for (int g : {haptic, vision}) {
    const GroupStats st = s.stats(g);
    std::printf(
        "real time x%.2f, %-6s %7.1f Hz nominal: achieved %9.3f Hz, p99 jitter %7.1f us, callback mean %7.2f us "
        "p99 %7.2f us max %7.2f us, %lld overruns, %lld skipped ticks, %lld steps\n",
        rtf, s.group_name(g).c_str(), s.group_rate(g).Hz() * rtf, st.achieved_rate_Hz, 1e6 * st.p99_jitter_s,
        1e6 * st.mean_wall_s, 1e6 * st.p99_wall_s, 1e6 * st.max_wall_s, static_cast<long long>(st.overruns),
        static_cast<long long>(st.skipped_ticks), static_cast<long long>(st.steps));
  }
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 3.0, rtf = 1.0;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if ((arg == "--seconds" || arg == "--real-time-factor") && i + 1 < argc) {
      char* end = nullptr;
      const double v = std::strtod(argv[++i], &end);
      if (*end != '\0' || !(v > 0.0)) {
        std::fprintf(stderr, "%s needs a positive number, got '%s'\n", arg.c_str(), argv[i]);
        return 2;
      }
      (arg == "--seconds" ? seconds : rtf) = v;
    } else {
      std::fprintf(stderr, "usage: %s [--seconds S] [--real-time-factor F]\n", argv[0]);
      return 2;
    }
  }
  try {
    single_thread_overhead(3, 1000.0);
    single_thread_overhead(8, 200.0);
    lock_step_threads(20.0);
    meeting_point_cycles(5000);
    real_time(seconds, rtf);
  } catch (const tessera::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
