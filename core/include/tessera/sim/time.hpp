// Simulation time and tick rates.
//
// Simulation time is a signed 64-bit count of nanoseconds (TimeNs): exact, totally ordered and
// identical on every machine, so a multi-rate run is reproducible bit for bit.
//
// Rate policy (chosen over "round the period to whole ns"): a rate is held exactly as a fraction
// num/den Hz and tick k of a group lies at
//     t_k = floor(k · 10⁹ · den / num) ns,
// computed in integer arithmetic. Ticks therefore never drift: a 30 Hz group ticks at
// 0, 33333333, 66666666, 100000000 ns, …, exactly 30 times per simulated second, and coincides with
// a 1 kHz group every 100 ms. Individual tick spacings differ from 10⁹·den/num by less than 1 ns.
// A rate must be finite, in (0, 1 GHz], and within 1e-9 relative of a fraction with den ≤ 1000
// (30, 29.97 = 2997/100, 1/3 Hz are accepted; π Hz is rejected): anything else is an Error.
#pragma once

#include <cstdint>
#include <string>

namespace tessera::sim {

using TimeNs = std::int64_t;
inline constexpr TimeNs kNsPerSecond = 1'000'000'000;

class Rate {
 public:
  // Throws tessera::Error naming `field` if rate_Hz breaks the policy above.
  static Rate from_Hz(double rate_Hz, const std::string& field = "rate_Hz");

  std::int64_t numerator() const { return num_; }    // rate = numerator / denominator Hz
  std::int64_t denominator() const { return den_; }  // reduced fraction, den ≤ 1000
  double Hz() const { return static_cast<double>(num_) / static_cast<double>(den_); }
  // Nominal period den/num [s]: the dt a group's callback receives for one tick.
  double period_s() const { return static_cast<double>(den_) / static_cast<double>(num_); }

  // Time of tick k ≥ 0: floor(k · 10⁹ · den / num) ns.
  TimeNs tick_ns(std::int64_t k) const;
  // Number of ticks strictly before t, i.e. the index of the first tick at or after t.
  std::int64_t ticks_before(TimeNs t_ns) const;
  // The first tick strictly after t.
  TimeNs next_tick_after(TimeNs t_ns) const { return tick_ns(ticks_before(t_ns + 1)); }

  bool operator==(const Rate& o) const { return num_ == o.num_ && den_ == o.den_; }

 private:
  Rate(std::int64_t num, std::int64_t den) : num_(num), den_(den) {}
  std::int64_t num_, den_;
};

// Seconds → nanoseconds, rounded to the nearest ns; Error if not finite or out of int64 range.
TimeNs seconds_to_ns(double t_s, const std::string& field = "time_s");
inline double ns_to_seconds(TimeNs t_ns) { return static_cast<double>(t_ns) * 1e-9; }

}  // namespace tessera::sim
