// Scheduler — runs rate groups (engines stepped at their own rates) on one simulation clock.
//
// A rate group is a name, a rate and a callback step(t_ns, dt_s) that advances the group's own
// state over [t, t + dt]. Tick k of a group lies at Rate::tick_ns(k) (exact, drift-free, see
// time.hpp); dt_s is the group's nominal period (times the number of ticks covered, which is > 1
// only after a real-time overrun). The group with the highest rate, or the one named by
// set_main_group(), is the master clock that step(n) counts in.
//
// Three ways to run the same groups:
//  - Single thread, deterministic (advance_to / step): every due callback runs on the calling
//    thread in order of tick time, ties broken by registration order. Identical inputs give
//    bit-identical results.
//  - Threads in lock-step with simulation time (start with Pacing::kLockStep): one std::thread per
//    group. A step's outputs count as available at the end of its step (its next tick), which is
//    the contract of HandOver (hand_over.hpp). Group g starts its tick at t only when every other
//    group h has completed all ticks whose end is ≤ t, i.e. t < t_h(k_h + 1) with k_h h's first
//    unfinished tick. No group therefore runs ahead of another group h by more than one period of
//    h (in particular not ahead of the master by more than one master period), the group with the
//    earliest pending tick can always proceed (no deadlock), and groups that exchange data only
//    through HandOver get exactly the single-thread results. In both threaded modes callbacks run
//    concurrently: state shared between groups other than through HandOver / Rendezvous
//    (sync.hpp) is a data race.
//  - Threads paced by the wall clock (Pacing::kRealTime): tick k of a group starts at
//    wall_anchor + (t_k − t_anchor) / real_time_factor; groups never wait for each other (the main
//    loop never blocks on a slower engine). A group whose callback overran skips the ticks that are
//    already past (counted in skipped_ticks) and its next callback's dt covers them.
//
// An exception thrown by a callback on a group thread stops all groups and is rethrown from the
// controlling call (wait() or stop()).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "tessera/sim/time.hpp"

namespace tessera::sim {

using GroupStep = std::function<void(TimeNs t_ns, double dt_s)>;

enum class Pacing { kLockStep, kRealTime };

inline constexpr TimeNs kNoEnd = std::numeric_limits<TimeNs>::max();

struct ThreadedRun {
  Pacing pacing = Pacing::kLockStep;
  TimeNs until_ns = kNoEnd;        // every group runs all its ticks before this time, then idles
  double real_time_factor = 1.0;   // kRealTime: simulated seconds per wall-clock second, > 0
};

// Wall-clock statistics of one group. Percentiles are over the most recent 8192 callbacks.
struct GroupStats {
  std::int64_t steps = 0;          // callbacks run
  std::int64_t skipped_ticks = 0;  // kRealTime: ticks dropped after overruns
  std::int64_t overruns = 0;       // callbacks longer than the group's wall period (period / rtf)
  double achieved_rate_Hz = 0.0;   // (steps − 1) / wall time from the first to the last callback start
  double mean_wall_s = 0.0;        // callback duration
  double p99_wall_s = 0.0;
  double max_wall_s = 0.0;
  // kRealTime: p99 of |actual − nominal| wall time between consecutive callback starts; 0 otherwise.
  double p99_jitter_s = 0.0;
};

class Scheduler {
 public:
  Scheduler();
  ~Scheduler();  // stops group threads (an exception they captured is dropped)
  Scheduler(const Scheduler&) = delete;
  Scheduler& operator=(const Scheduler&) = delete;

  // Registers a group and returns its id (0, 1, … in registration order). Its first tick is the
  // first one at or after now_ns(). Error if the name is empty or taken, the rate breaks the Rate
  // policy, the callback is empty, or threads are running.
  int add_group(std::string name, double rate_Hz, GroupStep step);
  void set_main_group(int group);
  int main_group() const;  // Error if there is no group
  int num_groups() const { return static_cast<int>(groups_.size()); }
  const std::string& group_name(int group) const;
  const Rate& group_rate(int group) const;
  int find_group(const std::string& name) const;  // Error if absent

  // Simulation time up to which every group has run every tick (the last horizon reached).
  TimeNs now_ns() const { return now_ns_; }

  // --- single-thread deterministic mode (Error while threads run) ---
  // Runs every tick t < t_end_ns of every group; then now_ns() = t_end_ns. Error if t_end < now.
  void advance_to(TimeNs t_end_ns);
  // Lock-step by the master clock: exactly n_main_steps ticks of the main group (and every other
  // group's ticks before the main group's next tick).
  void step(int n_main_steps);

  // --- multi-threaded mode ---
  // Starts one thread per group and returns. Error if already running, no groups, or a bad factor.
  void start(const ThreadedRun& run);
  // Blocks until every group has run all ticks before run.until_ns (then the threads end), or until
  // stop() is called from another thread. Rethrows a callback's exception.
  void wait();
  // Every group finishes its current callback and exits; joins. Rethrows a callback's exception
  // (once). No effect if no threads run.
  void stop();
  // Asks every group to exit after its current callback and returns at once; wait() then returns.
  // The one control call a group callback may make (e.g. when its scenario has ended).
  void request_stop();
  // Blocks until no callback is running and none will start before resume(). In real-time mode the
  // time spent paused is taken out of the wall clock, so no ticks are skipped because of it.
  void pause();
  void resume();
  // advance_to, step, start, wait, stop and pause called from inside a callback are an Error (they
  // would wait for the callback that calls them).
  bool running() const;

  GroupStats stats(int group) const;

  // The earliest simulation time at which some group may still read data: the minimum over groups
  // of the time of the first tick not yet completed. HandOver drops versions superseded before it.
  TimeNs read_horizon_ns() const { return read_horizon_ns_.load(std::memory_order_acquire); }

 private:
  struct Group;
  using Clock = std::chrono::steady_clock;

  Group& group(int id);
  const Group& group(int id) const;
  void require_idle(const char* what) const;
  void require_outside_callback(const char* what) const;
  void record(Group& g, TimeNs t_ns, std::int64_t n_ticks, Clock::time_point start,
              Clock::time_point end, bool real_time);
  void thread_loop(int id);
  Clock::time_point wall_time_of(TimeNs t_ns) const;
  TimeNs sim_time_of(Clock::time_point wall) const;
  bool lock_step_may_start(int id, TimeNs t_ns) const;
  bool all_done() const;
  void update_read_horizon();
  void join_threads();
  void rethrow_once();

  std::vector<std::unique_ptr<Group>> groups_;
  int main_group_ = -1;
  TimeNs now_ns_ = 0;
  bool advancing_ = false;  // inside advance_to
  std::atomic<TimeNs> read_horizon_ns_{0};

  // Threaded mode; every field below is guarded by mutex_ while threads run.
  ThreadedRun run_;
  std::vector<std::thread> threads_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;          // group threads wait here
  std::condition_variable control_cv_;  // wait() and pause() wait here
  std::atomic<bool> running_{false};
  bool stop_requested_ = false;
  bool paused_ = false;
  int in_callback_ = 0;
  Clock::time_point wall_anchor_;
  TimeNs sim_anchor_ns_ = 0;
  Clock::time_point pause_started_;
  std::exception_ptr error_;
  std::mutex control_mutex_;  // serialises joining (wait() and stop() may race from two threads)
};

}  // namespace tessera::sim
