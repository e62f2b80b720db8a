#include "tessera/sim/time.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "tessera/common/error.hpp"

namespace tessera::sim {
namespace {

constexpr std::int64_t kMaxDenominator = 1000;
constexpr double kRelativeTolerance = 1e-9;

// 128-bit intermediates: k · 10⁹ · den overflows int64 after ~9e6 s at den = 1000.
using Wide = __int128;

std::string show(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

}  // namespace

Rate Rate::from_Hz(double rate_Hz, const std::string& field) {
  if (!std::isfinite(rate_Hz) || rate_Hz <= 0.0)
    throw Error("rate " + show(rate_Hz) + " Hz is not a finite positive number", {"", 0, field, -1});
  if (rate_Hz > 1e9)
    throw Error("rate " + show(rate_Hz) + " Hz exceeds 1 GHz (the period would be under 1 ns)",
                {"", 0, field, -1});
  // The smallest denominator whose fraction matches within the tolerance is already reduced.
  for (std::int64_t den = 1; den <= kMaxDenominator; ++den) {
    const double num = std::round(rate_Hz * static_cast<double>(den));
    if (num < 1.0) continue;
    if (std::abs(num / static_cast<double>(den) - rate_Hz) <= kRelativeTolerance * rate_Hz)
      return Rate(static_cast<std::int64_t>(num), den);
  }
  throw Error("rate " + show(rate_Hz) + " Hz is not within 1e-9 of a fraction p/q with q <= 1000, " +
                  "so its ticks cannot be placed exactly on the ns clock",
              {"", 0, field, -1});
}

TimeNs Rate::tick_ns(std::int64_t k) const {
  // Fast path in 64 bits while k · 10⁹ · den fits (k < 9.2e9 / den, e.g. 106 days at 1 kHz).
  if (k >= 0 && k <= std::numeric_limits<std::int64_t>::max() / (kNsPerSecond * den_))
    return k * kNsPerSecond * den_ / num_;
  const Wide t = Wide(k) * kNsPerSecond * den_ / num_;
  // Saturate: "never" (TimeNs max) is a valid horizon and the tick after it must not wrap.
  return t > Wide(std::numeric_limits<TimeNs>::max()) ? std::numeric_limits<TimeNs>::max()
                                                       : static_cast<TimeNs>(t);
}

std::int64_t Rate::ticks_before(TimeNs t_ns) const {
  if (t_ns <= 0) return 0;
  // floor(k·P) < t  ⇔  k·P < t (t integer)  ⇔  k < t·num/(10⁹·den); count = ceil(t·num/(10⁹·den)).
  const Wide a = Wide(t_ns) * num_;
  const Wide b = Wide(kNsPerSecond) * den_;
  return static_cast<std::int64_t>((a + b - 1) / b);
}

TimeNs seconds_to_ns(double t_s, const std::string& field) {
  if (!std::isfinite(t_s) || std::abs(t_s) > 9.2e9)
    throw Error("time " + show(t_s) + " s is not finite or exceeds the int64 ns range",
                {"", 0, field, -1});
  return static_cast<TimeNs>(std::llround(t_s * 1e9));
}

}  // namespace tessera::sim
