// Benchmark harness shared by every tissue model's benchmark (header-only: CMake compiles only
// bench/*.cpp). A Sweep runs a function over the Cartesian product of named knobs; each point reports
// its cost (ms per step or per solve) and its error against a reference plus free-form extra columns,
// and the whole sweep is written as one CSV (one row per point) that bench/plot_sweep.py turns into a
// Pareto plot (error vs cost). Timing is wall-clock (steady_clock) on whatever thread count the caller
// set; benchmarks that quote single-core figures call omp_set_num_threads(1) first and report the
// thread CPU time as the cost (wall time is an extra column).
#pragma once

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace tessera::bench {

struct Knob {
  std::string name;
  std::vector<std::string> values;
};

// One knob setting of a sweep point, e.g. {"dt_s": "0.01", "solver": "ldlt"}.
using Config = std::map<std::string, std::string>;

struct PointResult {
  double cost_ms = 0.0;  // cost of one step (or solve) [ms]
  double error = 0.0;    // error against the reference, in `error_unit`
  bool stable = true;    // false: the run blew up or stopped with an Error (cost/error then NaN)
  bool skip = false;     // true: this combination is meaningless (e.g. a tolerance for a direct solver)
  std::map<std::string, double> extra;  // more columns (iterations, real-time factor, ...)
};

inline double knob_number(const Config& c, const std::string& key) { return std::stod(c.at(key)); }

class Sweep {
 public:
  Sweep(std::string name, std::vector<Knob> knobs, std::string error_unit)
      : name_(std::move(name)), knobs_(std::move(knobs)), error_unit_(std::move(error_unit)) {}

  // Calls `point` for every knob combination (first knob varies slowest) and prints one line each;
  // with a non-empty `csv_path` the CSV is rewritten after every point, so a long sweep that is
  // interrupted keeps what it measured.
  void run(const std::function<PointResult(const Config&)>& point, const std::string& csv_path = "") {
    std::vector<std::size_t> idx(knobs_.size(), 0);
    for (;;) {
      Config c;
      for (std::size_t k = 0; k < knobs_.size(); ++k) c[knobs_[k].name] = knobs_[k].values[idx[k]];
      PointResult r = point(c);
      if (r.skip) {
        if (!advance(idx)) return;
        continue;
      }
      rows_.push_back({c, r});
      std::printf("%s:", name_.c_str());
      for (const auto& k : knobs_) std::printf(" %s=%s", k.name.c_str(), c[k.name].c_str());
      std::printf("  cost %.4g ms  error %.4g %s%s", r.cost_ms, r.error, error_unit_.c_str(), r.stable ? "" : "  UNSTABLE");
      for (const auto& [key, v] : r.extra) std::printf("  %s %.4g", key.c_str(), v);
      std::printf("\n");
      std::fflush(stdout);
      if (!csv_path.empty()) write_csv(csv_path);
      if (!advance(idx)) return;
    }
  }

  // Columns: sweep, the knobs, cost_ms, error, error_unit, stable, then the union of extra keys.
  void write_csv(const std::string& path) const {
    std::ofstream out(path);
    if (!out) throw std::runtime_error("cannot write " + path);
    std::vector<std::string> extra;
    for (const auto& row : rows_)
      for (const auto& kv : row.second.extra)
        if (std::find(extra.begin(), extra.end(), kv.first) == extra.end()) extra.push_back(kv.first);
    out << "sweep";
    for (const auto& k : knobs_) out << "," << k.name;
    out << ",cost_ms,error,error_unit,stable";
    for (const auto& e : extra) out << "," << e;
    out << "\n";
    for (const auto& [c, r] : rows_) {
      out << name_;
      for (const auto& k : knobs_) out << "," << c.at(k.name);
      out << "," << r.cost_ms << "," << r.error << "," << error_unit_ << "," << (r.stable ? 1 : 0);
      for (const auto& e : extra) {
        auto it = r.extra.find(e);
        out << ",";
        if (it != r.extra.end()) out << it->second;
      }
      out << "\n";
    }
  }

 private:
  // Next knob combination (last knob fastest); false after the last one.
  bool advance(std::vector<std::size_t>& idx) const {
    for (std::size_t k = knobs_.size(); k > 0; --k) {
      if (++idx[k - 1] < knobs_[k - 1].values.size()) return true;
      idx[k - 1] = 0;
    }
    return false;
  }

  std::string name_;
  std::vector<Knob> knobs_;
  std::string error_unit_;
  std::vector<std::pair<Config, PointResult>> rows_;
};

// Milliseconds per call of `fn`, averaged over `repeats` calls: CPU time of the calling thread
// (robust on a shared, loaded machine; the figure to quote for single-thread runs) and wall time.
struct Timing {
  double cpu_ms = 0.0;
  double wall_ms = 0.0;
};

inline Timing time_ms(const std::function<void()>& fn, int repeats = 1) {
  auto thread_ms = [] {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
  };
  const double c0 = thread_ms();
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < repeats; ++i) fn();
  const auto t1 = std::chrono::steady_clock::now();
  const double c1 = thread_ms();
  return {(c1 - c0) / repeats, std::chrono::duration<double, std::milli>(t1 - t0).count() / repeats};
}

}  // namespace tessera::bench
