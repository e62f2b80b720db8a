#include "tessera/world/command_watchdog.hpp"

#include <algorithm>
#include <cmath>

#include "tessera/common/error.hpp"

namespace tessera::world {

CommandWatchdog::CommandWatchdog(double timeout_s) {
  if (!(timeout_s > 0.0) || !std::isfinite(timeout_s))
    throw Error("tool command timeout must be finite and > 0", {"", 0, "tool_command_timeout_s", -1});
  timeout_ns_ = sim::seconds_to_ns(timeout_s, "tool_command_timeout_s");
}

CommandWatchdog::Verdict CommandWatchdog::receive(std::int64_t stamp_ns, std::int64_t received_ns, sim::TimeNs sim_ns) {
  const std::int64_t lead = stamp_ns - received_ns;
  const std::int64_t late = lead_ns_ ? std::max<std::int64_t>(0, *lead_ns_ - lead) : 0;
  last_lateness_s_ = sim::ns_to_seconds(late);
  if (last_stamp_ns_ && stamp_ns < *last_stamp_ns_) return Verdict::kOutOfOrder;
  if (late > timeout_ns_) return Verdict::kLate;
  lead_ns_ = lead_ns_ ? std::max(*lead_ns_, lead) : lead;
  last_stamp_ns_ = stamp_ns;
  last_accepted_ns_ = sim_ns;
  return Verdict::kAccepted;
}

bool CommandWatchdog::stale(sim::TimeNs now_ns) const {
  return !last_accepted_ns_ || now_ns - *last_accepted_ns_ > timeout_ns_;
}

void CommandWatchdog::reset() {
  lead_ns_.reset();
  last_stamp_ns_.reset();
  last_accepted_ns_.reset();
  last_lateness_s_ = 0.0;
}

}  // namespace tessera::world
