#include "tessera/world/command_watchdog.hpp"

#include <gtest/gtest.h>

#include "tessera/common/error.hpp"

namespace tessera::world {
namespace {

constexpr std::int64_t kMs = 1'000'000;

// A commander whose clock is 5 s ahead of simulated time, sending every 10 ms with 0–3 ms of
// transport delay; one command is held up 150 ms in a queue, one is an old replay, then the commander
// stops. Timeout 100 ms.
TEST(CommandWatchdog, DropsLateAndOutOfOrderCommandsAndFlagsSilence) {
  CommandWatchdog w(0.1);
  EXPECT_TRUE(w.stale(0));  // nothing received yet
  const std::int64_t offset = 5000 * kMs;
  for (int k = 0; k < 10; ++k) {
    const std::int64_t sent = k * 10 * kMs;
    EXPECT_EQ(w.receive(offset + sent, sent + (k % 4) * kMs, sent + (k % 4) * kMs), CommandWatchdog::Verdict::kAccepted) << k;
    EXPECT_LE(w.last_lateness_s(), 0.003 + 1e-12);
  }
  EXPECT_FALSE(w.stale(95 * kMs));
  // Sent at 100 ms, received at 250 ms: 150 ms late.
  EXPECT_EQ(w.receive(offset + 100 * kMs, 250 * kMs, 250 * kMs), CommandWatchdog::Verdict::kLate);
  EXPECT_NEAR(w.last_lateness_s(), 0.15, 1e-9);
  // A fresh one is accepted again; a replay of an older stamp is out of order.
  EXPECT_EQ(w.receive(offset + 250 * kMs, 251 * kMs, 251 * kMs), CommandWatchdog::Verdict::kAccepted);
  EXPECT_EQ(w.receive(offset + 240 * kMs, 252 * kMs, 252 * kMs), CommandWatchdog::Verdict::kOutOfOrder);
  // Lateness is on the commander-paced clock, not simulated time: a simulation that fell 300 ms behind
  // (sim_ns) does not make a punctual command late.
  EXPECT_EQ(w.receive(offset + 251 * kMs, 251 * kMs, -49 * kMs), CommandWatchdog::Verdict::kAccepted);
  EXPECT_EQ(w.receive(offset + 251 * kMs, 251 * kMs, 251 * kMs), CommandWatchdog::Verdict::kAccepted);
  // Silence (simulated time): stale once 100 ms pass without an accepted command.
  EXPECT_FALSE(w.stale(351 * kMs));
  EXPECT_TRUE(w.stale(352 * kMs));
  w.reset();
  EXPECT_TRUE(w.stale(352 * kMs));
  EXPECT_EQ(w.receive(0, 352 * kMs, 352 * kMs), CommandWatchdog::Verdict::kAccepted);  // a new commander clock
  EXPECT_THROW(CommandWatchdog(0.0), Error);
}

}  // namespace
}  // namespace tessera::world
