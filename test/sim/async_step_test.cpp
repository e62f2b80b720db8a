#include "tessera/sim/async_step.hpp"

#include <gtest/gtest.h>

#include <future>
#include <stdexcept>

namespace tessera::sim {
namespace {

// A step that waits for the test's go-ahead: ready() must stay false (never block) until it returns,
// take() then yields exactly its output, and one step at a time is in flight.
TEST(AsyncStep, RunsOneStepAtATimeOnItsThreadAndHandsBackItsOutput) {
  std::promise<void> go;
  std::shared_future<void> released = go.get_future().share();
  AsyncStep<int, int> engine([released](const int& n) {
    released.wait();
    return n * n;
  });
  EXPECT_FALSE(engine.in_flight());
  EXPECT_THROW(engine.take(), Error);
  engine.post(7);
  EXPECT_TRUE(engine.in_flight());
  EXPECT_FALSE(engine.ready());
  EXPECT_THROW(engine.post(8), Error);
  go.set_value();
  EXPECT_EQ(engine.take(), 49);
  EXPECT_FALSE(engine.in_flight());
  engine.post(3);
  EXPECT_EQ(engine.take(), 9);
}

TEST(AsyncStep, AnExceptionOfTheStepIsRethrownByTake) {
  AsyncStep<int, int> engine([](const int& n) -> int {
    if (n < 0) throw std::runtime_error("negative");
    return n;
  });
  engine.post(-1);
  EXPECT_THROW(engine.take(), std::runtime_error);
  engine.post(2);  // the engine goes on after a failed step
  EXPECT_EQ(engine.take(), 2);
}

}  // namespace
}  // namespace tessera::sim
