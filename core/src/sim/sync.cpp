#include "tessera/sim/sync.hpp"

#include <string>

#include "tessera/common/error.hpp"

namespace tessera::sim {

MeetingPoint::MeetingPoint(std::vector<int> group_sizes) : size_(std::move(group_sizes)) {
  if (size_.empty()) throw Error("a meeting point needs at least one group", {"", 0, "group_sizes", -1});
  for (std::size_t k = 0; k < size_.size(); ++k)
    if (size_[k] < 1)
      throw Error("group size " + std::to_string(size_[k]) + " is not positive",
                  {"", 0, "group_sizes", static_cast<long>(k)});
  waiting_.assign(size_.size(), 0);
  releases_.assign(size_.size(), 0);
}

bool MeetingPoint::join(int group) {
  if (group < 0 || group >= num_groups())
    throw Error("group " + std::to_string(group) + " is outside [0, " + std::to_string(num_groups()) + ")",
                {"", 0, "group", group});
  std::unique_lock<std::mutex> lock(mutex_);
  const auto k = static_cast<std::size_t>(group);
  if (waiting_[k] >= size_[k])
    throw Error("more workers joined group " + std::to_string(group) + " than its " +
                    std::to_string(size_[k]) + " members",
                {"", 0, "group", group});
  ++waiting_[k];
  const std::int64_t seen = releases_[k];
  cv_.notify_all();  // the coordinator may be waiting for this arrival
  cv_.wait(lock, [&] { return shut_down_ || releases_[k] != seen; });
  return !shut_down_;
}

bool MeetingPoint::wait_joined(std::unique_lock<std::mutex>& lock, int group) {
  const auto k = static_cast<std::size_t>(group);
  cv_.wait(lock, [&] { return shut_down_ || waiting_[k] == size_[k]; });
  if (error_) std::rethrow_exception(error_);
  return !shut_down_;
}

void MeetingPoint::release(int group) {
  const auto k = static_cast<std::size_t>(group);
  waiting_[k] = 0;
  ++releases_[k];
  cv_.notify_all();
}

bool MeetingPoint::cycle() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (int k = 0; k < num_groups(); ++k) {
    // Group k's members are parked from the previous cycle (or from their first join), and group
    // k-1 has just joined again: its last worker has finished.
    if (!wait_joined(lock, k)) return false;
    release(k);
    if (!wait_joined(lock, k)) return false;
  }
  ++cycles_;
  return true;
}

void MeetingPoint::shutdown() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    shut_down_ = true;
  }
  cv_.notify_all();
}

void MeetingPoint::fail(std::exception_ptr error) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!error_) error_ = std::move(error);
    shut_down_ = true;
  }
  cv_.notify_all();
}

bool MeetingPoint::is_shut_down() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return shut_down_;
}

std::int64_t MeetingPoint::completed_cycles() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return cycles_;
}

SynchronizedThread::SynchronizedThread(MeetingPoint& meeting_point, int group,
                                       std::function<void()> work)
    : meeting_point_(meeting_point) {
  if (group < 0 || group >= meeting_point.num_groups())
    throw Error("group " + std::to_string(group) + " is outside [0, " +
                    std::to_string(meeting_point.num_groups()) + ")",
                {"", 0, "group", group});
  if (!work) throw Error("a synchronized thread needs a work function", {"", 0, "work", group});
  thread_ = std::thread([this, group, work = std::move(work)] {
    try {
      while (meeting_point_.join(group)) work();
    } catch (...) {
      meeting_point_.fail(std::current_exception());
    }
  });
}

SynchronizedThread::~SynchronizedThread() { stop(); }

void SynchronizedThread::stop() {
  meeting_point_.shutdown();
  if (thread_.joinable()) thread_.join();
}

}  // namespace tessera::sim
