#include "tessera/sim/time.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "tessera/common/error.hpp"

namespace tessera::sim {
namespace {

TEST(Rate, ThirtyHertzTicksExactlyWithoutDrift) {
  const Rate r = Rate::from_Hz(30.0);
  EXPECT_EQ(r.numerator(), 30);
  EXPECT_EQ(r.denominator(), 1);
  EXPECT_EQ(r.tick_ns(0), 0);
  EXPECT_EQ(r.tick_ns(1), 33333333);
  EXPECT_EQ(r.tick_ns(2), 66666666);
  EXPECT_EQ(r.tick_ns(3), 100000000);
  EXPECT_EQ(r.tick_ns(30), kNsPerSecond);
  // One year of 30 Hz ticks ends exactly on the year.
  const std::int64_t year_s = 365LL * 86400;
  EXPECT_EQ(r.tick_ns(30 * year_s), year_s * kNsPerSecond);
  EXPECT_DOUBLE_EQ(r.period_s(), 1.0 / 30.0);
}

TEST(Rate, FractionalRatesAreHeldAsExactFractions) {
  const Rate ntsc = Rate::from_Hz(29.97);
  EXPECT_EQ(ntsc.numerator(), 2997);
  EXPECT_EQ(ntsc.denominator(), 100);
  EXPECT_EQ(ntsc.tick_ns(2997), 100 * kNsPerSecond);  // 2997 frames take exactly 100 s
  const Rate third = Rate::from_Hz(1.0 / 3.0);
  EXPECT_EQ(third.numerator(), 1);
  EXPECT_EQ(third.denominator(), 3);
  EXPECT_EQ(third.tick_ns(1), 3 * kNsPerSecond);
  const Rate ghz = Rate::from_Hz(1e9);
  EXPECT_EQ(ghz.tick_ns(12345), 12345);
}

TEST(Rate, RejectsRatesOffTheNanosecondGridWithTheFieldName) {
  for (double bad : {0.0, -30.0, std::nan(""), std::numeric_limits<double>::infinity(), 2e9, M_PI}) {
    try {
      Rate::from_Hz(bad, "vision.rate_Hz");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const Error& e) {
      EXPECT_EQ(e.context().field, "vision.rate_Hz");
    }
  }
}

TEST(Rate, TicksBeforeInvertsTickTime) {
  std::mt19937_64 rng(7);
  for (double hz : {1000.0, 30.0, 25.0, 29.97, 1.0 / 3.0, 7.0, 1e9}) {
    const Rate r = Rate::from_Hz(hz);
    EXPECT_EQ(r.ticks_before(0), 0);
    EXPECT_EQ(r.ticks_before(1), 1);  // tick 0 at t = 0 lies before 1 ns
    std::uniform_int_distribution<TimeNs> t_dist(1, 1000 * kNsPerSecond);
    for (int i = 0; i < 2000; ++i) {
      const TimeNs t = t_dist(rng);
      const std::int64_t n = r.ticks_before(t);
      EXPECT_GE(r.tick_ns(n), t) << hz << " Hz, t " << t;
      EXPECT_LT(r.tick_ns(n - 1), t) << hz << " Hz, t " << t;
      EXPECT_GT(r.next_tick_after(t), t);
      EXPECT_LE(r.tick_ns(r.ticks_before(r.next_tick_after(t)) - 1), t);
    }
  }
}

TEST(Rate, SaturatesAtTheEndOfTime) {
  const Rate r = Rate::from_Hz(1000.0);
  const std::int64_t n = r.ticks_before(std::numeric_limits<TimeNs>::max());
  EXPECT_EQ(r.tick_ns(n + 1), std::numeric_limits<TimeNs>::max());
}

TEST(Time, SecondsToNanoseconds) {
  EXPECT_EQ(seconds_to_ns(1.5), 1500000000);
  EXPECT_EQ(seconds_to_ns(-2e-9), -2);
  EXPECT_DOUBLE_EQ(ns_to_seconds(250000000), 0.25);
  EXPECT_THROW(seconds_to_ns(std::nan("")), Error);
  EXPECT_THROW(seconds_to_ns(1e10), Error);
}

}  // namespace
}  // namespace tessera::sim
