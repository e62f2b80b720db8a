// HandOver<T> — a time-stamped channel from one rate group to any others, the hand-over point
// that makes multi-threaded lock-step runs reproduce single-thread runs bit for bit.
//
// Contract: what the writer group publishes during its step at tick t (which covers [t, t + dt])
// becomes visible at the end of that step, i.e. at the writer's next tick t⁺. A read at time t
// returns the most recently published value whose visibility time is ≤ t (the initial value before
// any). The value seen therefore depends only on simulation times, never on which thread ran
// first; the Scheduler's lock-step rule guarantees that every version visible at t has been
// published before any group starts its tick at t.
//
// Versions that can no longer be read (superseded before Scheduler::read_horizon_ns()) are dropped
// on publish; reading at a time before the retained history is an Error. read() and publish() hold
// a mutex only for a copy, so in real-time mode a reader never waits for a slower writer: it gets
// the newest value already visible.
#pragma once

#include <deque>
#include <limits>
#include <mutex>
#include <string>
#include <utility>

#include "tessera/common/error.hpp"
#include "tessera/sim/scheduler.hpp"

namespace tessera::sim {

template <class T>
class HandOver {
 public:
  // `writer_group` is the id of the only group that publishes into this channel.
  HandOver(const Scheduler& scheduler, int writer_group, T initial)
      : scheduler_(scheduler), writer_rate_(scheduler.group_rate(writer_group)) {
    versions_.emplace_back(std::numeric_limits<TimeNs>::min(), std::move(initial));
  }
  HandOver(const HandOver&) = delete;
  HandOver& operator=(const HandOver&) = delete;

  // Called by the writer's step at tick t_ns; a second publish in the same step replaces the first.
  void publish(TimeNs t_ns, T value) {
    const TimeNs visible_ns = writer_rate_.next_tick_after(t_ns);
    std::lock_guard<std::mutex> lock(mutex_);
    if (visible_ns < versions_.back().first)
      throw Error("publish at " + std::to_string(t_ns) + " ns is older than the last published step",
                  {"", 0, "t_ns", -1});
    if (visible_ns == versions_.back().first)
      versions_.back().second = std::move(value);
    else
      versions_.emplace_back(visible_ns, std::move(value));
    const TimeNs horizon = scheduler_.read_horizon_ns();
    while (versions_.size() >= 2 && versions_[1].first <= horizon) versions_.pop_front();
  }

  // The value visible at t_ns (see the contract above).
  T read(TimeNs t_ns) const {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = versions_.rbegin(); it != versions_.rend(); ++it)
      if (it->first <= t_ns) return it->second;
    throw Error("read at " + std::to_string(t_ns) + " ns is before the retained history (from " +
                    std::to_string(versions_.front().first) + " ns)",
                {"", 0, "t_ns", -1});
  }

  std::size_t retained_versions() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return versions_.size();
  }

 private:
  const Scheduler& scheduler_;
  const Rate writer_rate_;
  mutable std::mutex mutex_;
  std::deque<std::pair<TimeNs, T>> versions_;  // (visible from [ns], value), increasing times
};

}  // namespace tessera::sim
