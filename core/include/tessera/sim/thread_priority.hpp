// Real-time scheduling for a servo thread (the 1 kHz haptic loop).
//
// A haptic loop does little work per tick (tens of µs) but must start each tick on time; under a
// loaded machine the default time-sharing scheduler lets it wait behind other runnable threads for
// whole time slices. POSIX SCHED_FIFO (sched(7)) runs it ahead of every time-shared thread as soon as
// its sleep ends; it cannot starve them, since it sleeps most of each period. Needs CAP_SYS_NICE (or
// an RLIMIT_RTPRIO allowance); without it the thread keeps its normal policy and the reason is
// returned.
#pragma once

#include <string>

namespace tessera::sim {

// Puts the calling thread under SCHED_FIFO at `priority` (1 … 99). Returns "" on success, else why not.
std::string request_realtime_priority(int priority);

}  // namespace tessera::sim
