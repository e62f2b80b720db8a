// AsyncStep<In, Out> — one engine's step run on its own thread, handed over at the engine's ticks.
//
// The framework paper's Flow Engine (spec §2.3–2.4): the main loop owns the engine's rate group; at
// one of its ticks it posts the inputs of the next step (a snapshot: commands, deformed wall) and the
// engine's thread computes Out = step(In) while the main loop goes on; the output is taken at a
// later tick. This is the client side of a Rendezvous with one request in flight at most:
//  - post(in)   starts a step (Error if one is still in flight: take its output first);
//  - ready()    whether the step in flight has finished (never blocks; the real-time main loop
//               skips a hand-over rather than wait for a slow engine);
//  - take()     waits for the step in flight and returns its output, rethrowing what step threw.
// Taking every output at the tick after its post gives exactly the results of running the steps
// inline with the same hand-over delay (HandOver's contract, hand_over.hpp), whatever the timing.
#pragma once

#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include "tessera/common/error.hpp"

namespace tessera::sim {

template <class In, class Out>
class AsyncStep {
 public:
  explicit AsyncStep(std::function<Out(const In&)> step) : step_(std::move(step)), thread_([this] { loop(); }) {}
  AsyncStep(const AsyncStep&) = delete;
  AsyncStep& operator=(const AsyncStep&) = delete;
  // Waits for the step in flight (its output and any exception are dropped) and joins.
  ~AsyncStep() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }

  void post(In in) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (input_ || output_ || error_ || busy_)
        throw Error("AsyncStep::post while a step is in flight (take() its output first)", {"", 0, "post", -1});
      input_ = std::move(in);
    }
    cv_.notify_all();
  }

  bool in_flight() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return input_ || busy_ || output_ || error_;
  }

  bool ready() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return output_.has_value() || error_ != nullptr;
  }

  Out take() {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!input_ && !busy_ && !output_ && !error_)
      throw Error("AsyncStep::take with no step in flight", {"", 0, "take", -1});
    cv_.wait(lock, [&] { return output_.has_value() || error_ != nullptr; });
    if (error_) {
      std::exception_ptr e = std::exchange(error_, nullptr);
      std::rethrow_exception(e);
    }
    Out out = std::move(*output_);
    output_.reset();
    return out;
  }

 private:
  void loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      cv_.wait(lock, [&] { return quit_ || input_.has_value(); });
      if (quit_) return;
      In in = std::move(*input_);
      input_.reset();
      busy_ = true;
      lock.unlock();
      std::optional<Out> out;
      std::exception_ptr error;
      try {
        out.emplace(step_(in));
      } catch (...) {
        error = std::current_exception();
      }
      lock.lock();
      busy_ = false;
      output_ = std::move(out);
      error_ = error;
      cv_.notify_all();
    }
  }

  std::function<Out(const In&)> step_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::optional<In> input_;
  std::optional<Out> output_;
  std::exception_ptr error_;
  bool busy_ = false;
  bool quit_ = false;
  std::thread thread_;  // last: starts after every member it uses is constructed
};

}  // namespace tessera::sim
