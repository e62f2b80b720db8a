#include "tessera/sim/scheduler.hpp"

#include <algorithm>
#include <cmath>

#include "tessera/common/error.hpp"

namespace tessera::sim {
namespace {

constexpr std::size_t kWindow = 8192;  // samples kept for percentiles (8 s at 1 kHz)

// A fixed-capacity ring of the most recent samples.
struct Window {
  std::vector<double> samples;
  std::size_t next = 0;
  void push(double v) {
    if (samples.size() < kWindow) {
      samples.push_back(v);
    } else {
      samples[next] = v;
      next = (next + 1) % kWindow;
    }
  }
};

double p99(std::vector<double> s) {
  if (s.empty()) return 0.0;
  const auto rank = static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(s.size()))) - 1;
    std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(rank), s.end());
  return s[rank];
}

// The scheduler whose callback the current thread is running, if any.
thread_local const void* t_in_callback_of = nullptr;

struct CallbackScope {
  explicit CallbackScope(const void* scheduler) : previous(t_in_callback_of) { t_in_callback_of = scheduler; }
  ~CallbackScope() { t_in_callback_of = previous; }
  const void* previous;
};

double seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

}  // namespace

struct Scheduler::Group {
  Group(std::string n, Rate r, GroupStep s) : name(std::move(n)), rate(r), step(std::move(s)) {}
  std::string name;
  Rate rate;
  GroupStep step;
  std::int64_t k = 0;      // first tick not yet completed
  TimeNs next_t_ns = 0;    // rate.tick_ns(k)
  std::int64_t k_end = 0;  // ticks before the current horizon
  // Statistics.
  std::int64_t steps = 0, skipped = 0, overruns = 0;
  double sum_wall_s = 0.0, max_wall_s = 0.0;
  Window wall, jitter;
  Clock::time_point first_start, last_start;
  TimeNs last_t_ns = 0;
};

Scheduler::Scheduler() = default;

Scheduler::~Scheduler() {
  try {
    stop();
  } catch (...) {  // a destructor cannot report a callback's failure; stop() is the place to see it
  }
}

Scheduler::Group& Scheduler::group(int id) {
  if (id < 0 || id >= num_groups())
    throw Error("group id " + std::to_string(id) + " is outside [0, " + std::to_string(num_groups()) + ")",
                {"", 0, "group", id});
  return *groups_[static_cast<std::size_t>(id)];
}
const Scheduler::Group& Scheduler::group(int id) const { return const_cast<Scheduler*>(this)->group(id); }

void Scheduler::require_idle(const char* what) const {
  if (running_.load()) throw Error(std::string(what) + " while group threads are running", {"", 0, "scheduler", -1});
}

void Scheduler::require_outside_callback(const char* what) const {
  if (t_in_callback_of == this || advancing_)
    throw Error(std::string(what) + " called from inside a rate-group callback", {"", 0, "scheduler", -1});
}

int Scheduler::add_group(std::string name, double rate_Hz, GroupStep step) {
  require_idle("add_group");
  require_outside_callback("add_group");
  if (name.empty()) throw Error("a rate group needs a name", {"", 0, "name", num_groups()});
  for (const auto& g : groups_)
    if (g->name == name) throw Error("rate group '" + name + "' is already registered", {"", 0, "name", num_groups()});
  if (!step) throw Error("rate group '" + name + "' has no step callback", {"", 0, name, num_groups()});
  const Rate rate = Rate::from_Hz(rate_Hz, name + ".rate_Hz");
  auto g = std::make_unique<Group>(std::move(name), rate, std::move(step));
  g->k = rate.ticks_before(now_ns_);
  g->next_t_ns = rate.tick_ns(g->k);
  groups_.push_back(std::move(g));
  update_read_horizon();
  return num_groups() - 1;
}

void Scheduler::set_main_group(int id) {
  group(id);
  main_group_ = id;
}

int Scheduler::main_group() const {
  if (groups_.empty()) throw Error("the scheduler has no rate groups", {"", 0, "main_group", -1});
  if (main_group_ >= 0) return main_group_;
  int best = 0;
  for (int i = 1; i < num_groups(); ++i) {
    const Rate& a = groups_[static_cast<std::size_t>(i)]->rate;
    const Rate& b = groups_[static_cast<std::size_t>(best)]->rate;
    // a > b exactly: a.num/a.den > b.num/b.den; the first registered wins a tie.
    if (static_cast<__int128>(a.numerator()) * b.denominator() >
        static_cast<__int128>(b.numerator()) * a.denominator())
      best = i;
  }
  return best;
}

const std::string& Scheduler::group_name(int id) const { return group(id).name; }
const Rate& Scheduler::group_rate(int id) const { return group(id).rate; }

int Scheduler::find_group(const std::string& name) const {
  for (int i = 0; i < num_groups(); ++i)
    if (groups_[static_cast<std::size_t>(i)]->name == name) return i;
  throw Error("no rate group named '" + name + "'", {"", 0, "group", -1});
}

void Scheduler::update_read_horizon() {
  TimeNs h = kNoEnd;
  for (const auto& g : groups_) h = std::min(h, g->next_t_ns);
  read_horizon_ns_.store(h, std::memory_order_release);
}

void Scheduler::record(Group& g, TimeNs t_ns, std::int64_t n_ticks, Clock::time_point start,
                       Clock::time_point end, bool real_time) {
  const double rtf = real_time ? run_.real_time_factor : 1.0;
  const double wall_s = seconds(end - start);
  if (real_time && g.steps > 0) {
    const double nominal_s = static_cast<double>(t_ns - g.last_t_ns) * 1e-9 / rtf;
    g.jitter.push(std::abs(seconds(start - g.last_start) - nominal_s));
  }
  if (g.steps == 0) g.first_start = start;
  ++g.steps;
  g.skipped += n_ticks - 1;
  if (wall_s > g.rate.period_s() / rtf) ++g.overruns;
  g.sum_wall_s += wall_s;
  g.max_wall_s = std::max(g.max_wall_s, wall_s);
  g.wall.push(wall_s);
  g.last_start = start;
  g.last_t_ns = t_ns;
}

GroupStats Scheduler::stats(int id) const {
  std::vector<double> wall, jitter;
  GroupStats s;
  {
    // Copy under the lock, sort outside it: a running group waits only for the copy.
    std::lock_guard<std::mutex> lock(mutex_);
    const Group& g = group(id);
    wall = g.wall.samples;
    jitter = g.jitter.samples;
    s.steps = g.steps;
    s.skipped_ticks = g.skipped;
    s.overruns = g.overruns;
    const double span_s = seconds(g.last_start - g.first_start);
    s.achieved_rate_Hz = (g.steps > 1 && span_s > 0.0) ? static_cast<double>(g.steps - 1) / span_s : 0.0;
    s.mean_wall_s = g.steps > 0 ? g.sum_wall_s / static_cast<double>(g.steps) : 0.0;
    s.max_wall_s = g.max_wall_s;
  }
  s.p99_wall_s = p99(std::move(wall));
  s.p99_jitter_s = p99(std::move(jitter));
  return s;
}

// ---------------------------------------------------------------------------------------------------
// Single-thread deterministic mode.

void Scheduler::advance_to(TimeNs t_end_ns) {
  require_idle("advance_to");
  require_outside_callback("advance_to");
  if (t_end_ns < now_ns_)
    throw Error("cannot advance to " + std::to_string(t_end_ns) + " ns, before the current time " +
                    std::to_string(now_ns_) + " ns",
                {"", 0, "t_end_ns", -1});
  for (auto& g : groups_) g->k_end = g->rate.ticks_before(t_end_ns);
  for (;;) {
    Group* next = nullptr;
    for (auto& g : groups_)  // strict '<': the earlier registered group wins a tie
      if (g->k < g->k_end && (next == nullptr || g->next_t_ns < next->next_t_ns)) next = g.get();
    if (next == nullptr) break;
    const Clock::time_point start = Clock::now();
    advancing_ = true;
    try {
      next->step(next->next_t_ns, next->rate.period_s());
    } catch (...) {
      advancing_ = false;
      throw;
    }
    advancing_ = false;
    record(*next, next->next_t_ns, 1, start, Clock::now(), false);
    ++next->k;
    next->next_t_ns = next->rate.tick_ns(next->k);
    update_read_horizon();
  }
  now_ns_ = t_end_ns;
}

void Scheduler::step(int n_main_steps) {
  if (n_main_steps < 0)
    throw Error("step count " + std::to_string(n_main_steps) + " is negative", {"", 0, "n_main_steps", -1});
  const Group& m = group(main_group());
  advance_to(m.rate.tick_ns(m.k + n_main_steps));
}

// ---------------------------------------------------------------------------------------------------
// Multi-threaded mode.

Scheduler::Clock::time_point Scheduler::wall_time_of(TimeNs t_ns) const {
  const double wall_ns = static_cast<double>(t_ns - sim_anchor_ns_) / run_.real_time_factor;
  return wall_anchor_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::nano>(wall_ns));
}

TimeNs Scheduler::sim_time_of(Clock::time_point wall) const {
  const double wall_ns = std::chrono::duration<double, std::nano>(wall - wall_anchor_).count();
  return sim_anchor_ns_ + static_cast<TimeNs>(wall_ns * run_.real_time_factor);
}

bool Scheduler::lock_step_may_start(int id, TimeNs t_ns) const {
  for (int h = 0; h < num_groups(); ++h) {
    if (h == id) continue;
    const Group& o = *groups_[static_cast<std::size_t>(h)];
    // Everything h produces from now on becomes visible at its next tick or later.
    if (t_ns >= o.rate.tick_ns(o.k + 1)) return false;
  }
  return true;
}

bool Scheduler::all_done() const {
  for (const auto& g : groups_)
    if (g->k < g->k_end) return false;
  return true;
}

void Scheduler::start(const ThreadedRun& run) {
  require_outside_callback("start");
  std::lock_guard<std::mutex> control(control_mutex_);
  require_idle("start");
  if (groups_.empty()) throw Error("the scheduler has no rate groups to run", {"", 0, "groups", -1});
  if (run.until_ns < now_ns_)
    throw Error("run end " + std::to_string(run.until_ns) + " ns is before the current time " +
                    std::to_string(now_ns_) + " ns",
                {"", 0, "until_ns", -1});
  if (!std::isfinite(run.real_time_factor) || run.real_time_factor <= 0.0)
    throw Error("real-time factor " + std::to_string(run.real_time_factor) + " is not finite and positive",
                {"", 0, "real_time_factor", -1});
  run_ = run;
  for (auto& g : groups_) g->k_end = g->rate.ticks_before(run.until_ns);
  stop_requested_ = false;
  paused_ = false;
  in_callback_ = 0;
  error_ = nullptr;
  sim_anchor_ns_ = now_ns_;
  wall_anchor_ = Clock::now();
  running_.store(true);
  threads_.reserve(groups_.size());
  for (int id = 0; id < num_groups(); ++id) threads_.emplace_back([this, id] { thread_loop(id); });
}

void Scheduler::thread_loop(int id) {
  Group& g = *groups_[static_cast<std::size_t>(id)];
  const bool real_time = run_.pacing == Pacing::kRealTime;
  const CallbackScope scope(this);
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_requested_) {
    if (paused_ || g.k >= g.k_end) {
      cv_.wait(lock);
      continue;
    }
    std::int64_t k = g.k;
    std::int64_t n_ticks = 1;
    if (!real_time) {
      if (!lock_step_may_start(id, g.next_t_ns)) {
        cv_.wait(lock);
        continue;
      }
    } else {
      const Clock::time_point now = Clock::now();
      const Clock::time_point due = wall_time_of(g.next_t_ns);
      if (now < due) {
        cv_.wait_until(lock, due);
        continue;
      }
      // Late by whole ticks (an overrun): run the latest due tick, covering the ones skipped.
      const std::int64_t latest = std::min(g.rate.ticks_before(sim_time_of(now) + 1) - 1, g.k_end - 1);
      if (latest > k) {
        n_ticks = latest - k + 1;
        k = latest;
      }
    }
    const TimeNs t_ns = g.rate.tick_ns(k);
    ++in_callback_;
    lock.unlock();
    std::exception_ptr failure;
    const Clock::time_point start = Clock::now();
    try {
      g.step(t_ns, static_cast<double>(n_ticks) * g.rate.period_s());
    } catch (...) {
      failure = std::current_exception();
    }
    const Clock::time_point end = Clock::now();
    lock.lock();
    --in_callback_;
    if (failure) {
      if (!error_) error_ = failure;
      stop_requested_ = true;
      cv_.notify_all();
      control_cv_.notify_all();
      break;
    }
    record(g, t_ns, n_ticks, start, end, real_time);
    g.k = k + 1;
    g.next_t_ns = g.rate.tick_ns(g.k);
    update_read_horizon();
    // In lock-step another group may be waiting for this tick; in real time no group waits for
    // another, so only the controller (wait(), pause()) is told.
    if (!real_time) cv_.notify_all();
    control_cv_.notify_all();
  }
}

void Scheduler::join_threads() {
  std::lock_guard<std::mutex> control(control_mutex_);
  if (!running_.load()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_requested_ = true;
  }
  cv_.notify_all();
  control_cv_.notify_all();
  for (auto& t : threads_) t.join();
  threads_.clear();
  if (all_done()) {
    now_ns_ = run_.until_ns;
  } else {
    TimeNs reached = kNoEnd;
    for (const auto& g : groups_) reached = std::min(reached, g->next_t_ns);
    now_ns_ = std::max(now_ns_, reached);
  }
  running_.store(false);
}

void Scheduler::rethrow_once() {
  std::exception_ptr e;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    std::swap(e, error_);
  }
  if (e) std::rethrow_exception(e);
}

void Scheduler::wait() {
  require_outside_callback("wait");
  if (!running_.load()) {
    rethrow_once();
    return;
  }
  {
    std::unique_lock<std::mutex> lock(mutex_);
    control_cv_.wait(lock, [&] { return stop_requested_ || all_done(); });
  }
  join_threads();
  rethrow_once();
}

void Scheduler::stop() {
  require_outside_callback("stop");
  join_threads();
  rethrow_once();
}

void Scheduler::request_stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_requested_ = true;
  }
  cv_.notify_all();
  control_cv_.notify_all();
}

void Scheduler::pause() {
  require_outside_callback("pause");
  std::unique_lock<std::mutex> lock(mutex_);
  if (!running_.load()) return;
  if (!paused_) {
    paused_ = true;
    pause_started_ = Clock::now();
  }
  control_cv_.wait(lock, [&] { return in_callback_ == 0; });
}

void Scheduler::resume() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!paused_) return;
    paused_ = false;
    wall_anchor_ += Clock::now() - pause_started_;
  }
  cv_.notify_all();
}

bool Scheduler::running() const { return running_.load(); }

}  // namespace tessera::sim
