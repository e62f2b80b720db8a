#include "tessera/sim/thread_priority.hpp"

#include <pthread.h>
#include <sched.h>

#include <cstring>

namespace tessera::sim {

std::string request_realtime_priority(int priority) {
  if (priority < sched_get_priority_min(SCHED_FIFO) || priority > sched_get_priority_max(SCHED_FIFO))
    return "priority " + std::to_string(priority) + " is outside SCHED_FIFO's range";
  sched_param param{};
  param.sched_priority = priority;
  const int error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  return error == 0 ? std::string() : std::string("SCHED_FIFO refused: ") + std::strerror(error);
}

}  // namespace tessera::sim
