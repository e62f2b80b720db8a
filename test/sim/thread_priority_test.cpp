// sim::request_realtime_priority: a bad priority is refused with its reason, and a granted request
// really puts the calling thread (only it) under SCHED_FIFO at that priority.
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <thread>

#include "tessera/sim/thread_priority.hpp"

namespace tessera::sim {
namespace {

TEST(ThreadPriority, OutOfRangePriorityIsRefusedWithItsReason) {
  EXPECT_NE(request_realtime_priority(0).find("outside SCHED_FIFO's range"), std::string::npos);
  EXPECT_NE(request_realtime_priority(100).find("outside SCHED_FIFO's range"), std::string::npos);
}

TEST(ThreadPriority, GrantedRequestAppliesToTheCallingThreadOnly) {
  int policy = -1, priority = -1;
  std::string refused;
  std::thread([&] {
    refused = request_realtime_priority(10);
    sched_param p{};
    pthread_getschedparam(pthread_self(), &policy, &p);
    priority = p.sched_priority;
  }).join();
  int main_policy = -1;
  sched_param main_param{};
  pthread_getschedparam(pthread_self(), &main_policy, &main_param);
  EXPECT_EQ(main_policy, SCHED_OTHER);
  if (!refused.empty()) {  // no CAP_SYS_NICE here: the thread keeps its policy and says why
    EXPECT_NE(refused.find("SCHED_FIFO refused"), std::string::npos) << refused;
    EXPECT_EQ(policy, SCHED_OTHER);
    return;
  }
  EXPECT_EQ(policy, SCHED_FIFO);
  EXPECT_EQ(priority, 10);
}

}  // namespace
}  // namespace tessera::sim
