// CommandWatchdog — drops stale tool commands and notices when commands stop coming.
//
// A teleoperation or bag player stamps its commands on its own clock, which need not be the
// simulation's (a bag replays stamps from when it was recorded). The watchdog therefore measures
// lateness, not age: with r_k the time at which command k is received, on a clock that runs at the
// commander's pace (the wall clock times the real-time factor the commander is slowed by), and s_k
// its stamp, the lead λ = max over accepted commands of (s_k − r_k) is the commander's clock offset
// seen through the least-delayed command, and command k is late by λ − (s_k − r_k) ≥ 0. A command
// later than timeout_s (it waited in a queue, or it is an old message replayed) or stamped before the
// last accepted one (out of order) is dropped. Lateness does not use simulated time: a simulation that
// falls behind and catches up would otherwise make punctual commands look late. Commands are stale
// when none has been accepted for timeout_s of simulated time: the tool then holds its last pose and
// the caller flags the wrench; a paused simulation ages nothing.
#pragma once

#include <cstdint>
#include <optional>

#include "tessera/sim/time.hpp"

namespace tessera::world {

class CommandWatchdog {
 public:
  // Error if timeout_s is not finite and > 0.
  explicit CommandWatchdog(double timeout_s);

  enum class Verdict { kAccepted, kLate, kOutOfOrder };
  // A command stamped stamp_ns (commander's clock), received at received_ns on the commander-paced
  // clock and at simulated time sim_ns.
  Verdict receive(std::int64_t stamp_ns, std::int64_t received_ns, sim::TimeNs sim_ns);
  // True when no command has been accepted for timeout_s before now_ns (or none ever was).
  bool stale(sim::TimeNs now_ns) const;
  // How late the last received command was [s] (0 for the least-delayed one).
  double last_lateness_s() const { return last_lateness_s_; }
  void reset();

 private:
  sim::TimeNs timeout_ns_;
  std::optional<std::int64_t> lead_ns_, last_stamp_ns_;
  std::optional<sim::TimeNs> last_accepted_ns_;
  double last_lateness_s_ = 0.0;
};

}  // namespace tessera::world
