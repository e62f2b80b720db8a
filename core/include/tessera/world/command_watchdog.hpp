// CommandWatchdog — drops stale tool commands and notices when commands stop coming.
//
// A teleoperation or bag player stamps its commands on its own clock, which need not be the
// simulation's (a bag replays stamps from when it was recorded). The watchdog therefore measures
// lateness, not age: with r_k the simulated time at which command k is received and s_k its stamp,
// the lead λ = max over accepted commands of (s_k − r_k) is the commander's clock offset seen through
// the least-delayed command, and command k is late by λ − (s_k − r_k) ≥ 0. A command later than
// timeout_s (it waited in a queue, or it is an old message replayed) or stamped before the last
// accepted one (out of order) is dropped. Commands are stale when none has been accepted for
// timeout_s of simulated time: the tool then holds its last pose and the caller flags the wrench.
// Both use simulated time, so a paused simulation ages nothing and a simulation slowed down together
// with its commander (the demo's speed) keeps their clocks in step; without pacing (as fast as
// possible) simulated time says nothing about the commander, and the caller should not use it.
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
  // A command stamped stamp_ns (commander's clock) received at simulated time received_ns.
  Verdict receive(std::int64_t stamp_ns, sim::TimeNs received_ns);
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
