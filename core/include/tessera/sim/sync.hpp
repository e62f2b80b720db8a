// Synchronisation primitives of the multi-rate framework, after "A Flexible Framework for
// Highly-Modular Surgical Simulation Systems" (ISBMS 2006), §2.3 of the spec digest:
//
//  - MeetingPoint: a generalised barrier with a coordinator. Worker threads belong to an ordered
//    sequence of groups; in one cycle the coordinator releases group 0, and releases group k+1 only
//    when the last worker of group k has joined again (finished its work). Repeats for any number
//    of cycles (generations).
//  - SynchronizedThread: a worker whose loop is fixed: join the meeting point → wait for release →
//    work(). Several of them under one MeetingPoint form a parallel block.
//  - Rendezvous<T>: client/server hand-over of a snapshot between two independent threads. The
//    client only requests an exchange; the server alone decides when it happens (at a consistent
//    point of its own loop). Blocking mode: the client waits until the server has served its
//    request. Non-blocking mode: the client never waits for the server's work; it gets the newest
//    snapshot delivered so far, and the server hands over with try_lock, so it never waits for the
//    client either. A triple buffer makes each side's critical section a constant-time index swap.
//
// All three are built on std::mutex / std::condition_variable (the paper uses POSIX threads; a
// priority-inheriting mutex is not portable through the standard library and is not used).
#pragma once

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace tessera::sim {

class MeetingPoint {
 public:
  // group_sizes[k] = number of workers in group k (≥ 1 each, at least one group), else Error.
  explicit MeetingPoint(std::vector<int> group_sizes);
  MeetingPoint(const MeetingPoint&) = delete;
  MeetingPoint& operator=(const MeetingPoint&) = delete;

  int num_groups() const { return static_cast<int>(size_.size()); }
  int group_size(int group) const { return size_.at(static_cast<std::size_t>(group)); }

  // Worker side: "I am done with my previous work; wait until my group is released again".
  // Returns true when released, false once the meeting point is shut down. Error if `group` is out
  // of range or more workers join a group than it has members.
  bool join(int group);

  // Coordinator side: one cycle. Waits until every worker of group 0 has joined, releases it, waits
  // until all of group 0 have joined again, releases group 1, …, and returns when the last group
  // has joined again. Returns false if the meeting point was shut down; rethrows the exception a
  // worker reported through fail().
  bool cycle();

  // Wakes every waiting thread; join() and cycle() return false from now on. Idempotent.
  void shutdown();
  // Shuts down and records `error` (the first one wins) for cycle() to rethrow.
  void fail(std::exception_ptr error);
  bool is_shut_down() const;
  std::int64_t completed_cycles() const;

 private:
  bool wait_joined(std::unique_lock<std::mutex>& lock, int group);
  void release(int group);

  std::vector<int> size_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<int> waiting_;              // workers of each group currently parked in join()
  std::vector<std::int64_t> releases_;    // release count of each group
  std::int64_t cycles_ = 0;
  bool shut_down_ = false;
  std::exception_ptr error_;
};

// A worker thread of a parallel block: loop { join(group) → released → work() } until the meeting
// point shuts down. An exception from work() is handed to MeetingPoint::fail(), so the
// coordinator's cycle() rethrows it. The meeting point must outlive the thread.
class SynchronizedThread {
 public:
  SynchronizedThread(MeetingPoint& meeting_point, int group, std::function<void()> work);
  SynchronizedThread(const SynchronizedThread&) = delete;
  SynchronizedThread& operator=(const SynchronizedThread&) = delete;
  // stop(): a parallel block lives and dies together, so this shuts the whole meeting point down.
  ~SynchronizedThread();

  // Shuts the meeting point down and joins this thread (after its current work() returns).
  void stop();

 private:
  MeetingPoint& meeting_point_;
  std::thread thread_;
};

enum class RendezvousMode { kBlocking, kNonBlocking };

// One client thread and one server thread; T must be copy-assignable (the server writes into a
// buffer it owns, see serve()).
template <class T>
class Rendezvous {
 public:
  explicit Rendezvous(RendezvousMode mode, const T& initial = T{})
      : mode_(mode), slot_{initial, initial, initial} {}
  Rendezvous(const Rendezvous&) = delete;
  Rendezvous& operator=(const Rendezvous&) = delete;

  RendezvousMode mode() const { return mode_; }

  // Client: requests an exchange and returns the client's snapshot, valid until its next exchange().
  // kBlocking: returns once the server has served this request (or close() was called).
  // kNonBlocking: takes one mutex held by the other side only for an index swap, never waits for
  // the server's work, and returns the newest snapshot delivered so far (`initial` before the
  // first hand-over).
  const T& exchange() {
    std::unique_lock<std::mutex> lock(mutex_);
    const std::int64_t ticket = requests_.fetch_add(1) + 1;
    if (mode_ == RendezvousMode::kBlocking)
      cv_.wait(lock, [&] { return served_.load() >= ticket || closed_; });
    if (fresh_) {
      std::swap(front_, middle_);
      fresh_ = false;
    }
    return slot_[front_];
  }

  // Server: whether a request is waiting to be served.
  bool requested() const { return requests_.load() > served_.load(); }

  // Server: if a request is pending, calls fill(T& buffer) to write a snapshot into the server's
  // own buffer and hands it over. kNonBlocking: if the client holds the mutex at that moment the
  // hand-over is skipped (try_lock) and happens on a later serve(). Returns true if handed over.
  template <class Fill>
  bool serve(Fill&& fill) {
    const std::int64_t pending = requests_.load();
    if (pending <= served_.load()) return false;
    fill(slot_[back_]);
    std::unique_lock<std::mutex> lock(mutex_, std::defer_lock);
    if (mode_ == RendezvousMode::kNonBlocking) {
      if (!lock.try_lock()) return false;
    } else {
      lock.lock();
    }
    std::swap(back_, middle_);
    fresh_ = true;
    served_.store(pending);
    ++exchanges_;
    lock.unlock();
    cv_.notify_all();
    return true;
  }

  // Wakes a client blocked in exchange(); later blocking exchanges return at once.
  void close() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
    }
    cv_.notify_all();
  }
  bool closed() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return closed_;
  }
  std::int64_t exchanges() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return exchanges_;
  }

 private:
  const RendezvousMode mode_;
  std::array<T, 3> slot_;
  int back_ = 0;    // written by the server only (between hand-overs)
  int middle_ = 1;  // the hand-over slot, swapped under mutex_
  int front_ = 2;   // read by the client only
  bool fresh_ = false;  // middle_ holds a snapshot the client has not taken yet
  bool closed_ = false;
  std::int64_t exchanges_ = 0;
  std::atomic<std::int64_t> requests_{0};
  std::atomic<std::int64_t> served_{0};  // every request with ticket ≤ served_ has been served
  mutable std::mutex mutex_;
  std::condition_variable cv_;
};

}  // namespace tessera::sim
