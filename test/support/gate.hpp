// A gate a test opens to release a deliberately slow engine: pass() blocks until set_open().
#pragma once

#include <condition_variable>
#include <mutex>

namespace tessera::test {

struct Gate {
  std::mutex mutex;
  std::condition_variable cv;
  bool open = false;
  void set_open() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      open = true;
    }
    cv.notify_all();
  }
  void pass() {
    std::unique_lock<std::mutex> lock(mutex);
    cv.wait(lock, [&] { return open; });
  }
};

}  // namespace tessera::test
