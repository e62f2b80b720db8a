#include "tessera/sim/scheduler.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <thread>
#include <tuple>
#include <vector>

#include "tessera/common/error.hpp"
#include "tessera/sim/hand_over.hpp"
#include "tessera/sim/state_hash.hpp"
#include "tessera/sim/sync.hpp"

namespace tessera::sim {
namespace {

struct Call {
  int group;
  TimeNs t_ns;
  double dt_s;
};

// 1000, 30 and 25 Hz over 2 s of simulated time: every tick exactly once, at its exact time, in
// global time order.
TEST(Scheduler, RunsEachGroupAtItsRateWithExactTickTimes) {
  Scheduler s;
  std::vector<Call> log;
  const double rates[] = {1000.0, 30.0, 25.0};
  for (int g = 0; g < 3; ++g)
    s.add_group("g" + std::to_string(g), rates[g], [&log, g](TimeNs t, double dt) { log.push_back({g, t, dt}); });
  s.advance_to(2 * kNsPerSecond);
  EXPECT_EQ(s.now_ns(), 2 * kNsPerSecond);
  std::vector<std::vector<Call>> per(3);
  for (const Call& c : log) per[c.group].push_back(c);
  ASSERT_EQ(per[0].size(), 2000u);
  ASSERT_EQ(per[1].size(), 60u);
  ASSERT_EQ(per[2].size(), 50u);
  for (std::size_t k = 0; k < per[0].size(); ++k) EXPECT_EQ(per[0][k].t_ns, static_cast<TimeNs>(k) * 1000000);
  for (std::size_t k = 0; k < per[1].size(); ++k) {
    EXPECT_EQ(per[1][k].t_ns, static_cast<TimeNs>(k) * kNsPerSecond / 30);  // 0, 33333333, 66666666, 100000000, ...
    EXPECT_EQ(per[1][k].dt_s, 1.0 / 30.0);
  }
  for (std::size_t k = 0; k < per[2].size(); ++k) EXPECT_EQ(per[2][k].t_ns, static_cast<TimeNs>(k) * 40000000);
  EXPECT_EQ(per[1][59].t_ns, 1966666666);
  for (std::size_t i = 1; i < log.size(); ++i) {
    const auto a = std::make_pair(log[i - 1].t_ns, log[i - 1].group);
    const auto b = std::make_pair(log[i].t_ns, log[i].group);
    ASSERT_LT(a, b) << "call " << i;
  }
  // Splitting the run gives the same calls.
  Scheduler split;
  std::vector<Call> log2;
  for (int g = 0; g < 3; ++g)
    split.add_group("g" + std::to_string(g), rates[g], [&log2, g](TimeNs t, double dt) { log2.push_back({g, t, dt}); });
  split.advance_to(123456789);
  split.advance_to(123456789);
  split.advance_to(2 * kNsPerSecond);
  ASSERT_EQ(log2.size(), log.size());
  for (std::size_t i = 0; i < log.size(); ++i) EXPECT_EQ(std::tie(log[i].group, log[i].t_ns), std::tie(log2[i].group, log2[i].t_ns));
}

TEST(Scheduler, TiesRunInRegistrationOrder) {
  Scheduler s;
  std::vector<std::pair<TimeNs, char>> log;
  s.add_group("slow", 10.0, [&](TimeNs t, double) { log.emplace_back(t, 's'); });
  s.add_group("fast", 100.0, [&](TimeNs t, double) { log.emplace_back(t, 'f'); });
  s.add_group("mid", 50.0, [&](TimeNs t, double) { log.emplace_back(t, 'm'); });
  s.advance_to(110000000);  // 110 ms
  std::vector<std::pair<TimeNs, char>> expected;
  for (TimeNs t = 0; t < 110000000; t += 10000000) {
    if (t % 100000000 == 0) expected.emplace_back(t, 's');
    expected.emplace_back(t, 'f');
    if (t % 20000000 == 0) expected.emplace_back(t, 'm');
  }
  EXPECT_EQ(log, expected);
}

TEST(Scheduler, StepRunsExactlyNMainPeriods) {
  Scheduler s;
  std::map<std::string, int> count;
  s.add_group("vision", 300.0, [&](TimeNs, double) { ++count["vision"]; });
  s.add_group("haptic", 1000.0, [&](TimeNs, double) { ++count["haptic"]; });
  EXPECT_EQ(s.main_group(), 1);  // the highest rate
  s.step(5);
  EXPECT_EQ(count["haptic"], 5);
  EXPECT_EQ(count["vision"], 2);  // ticks 0 and 3333333 ns lie before 5 ms
  EXPECT_EQ(s.now_ns(), 5000000);
  s.advance_to(7500000);  // haptic ticks 5, 6, 7 ms
  EXPECT_EQ(count["haptic"], 8);
  s.step(2);              // haptic 8, 9 ms: lock-step resumes on the master grid
  EXPECT_EQ(count["haptic"], 10);
  EXPECT_EQ(s.now_ns(), 10000000);
  s.set_main_group(s.find_group("vision"));
  s.step(3);  // vision ticks at 10, 13.33, 16.67 ms; next vision tick 20 ms
  EXPECT_EQ(s.now_ns(), 20000000);
  EXPECT_EQ(count["vision"], 6);
  EXPECT_EQ(count["haptic"], 20);
  EXPECT_THROW(s.step(-1), Error);
}

TEST(Scheduler, RejectsBadRegistrationsAndTimeReversal) {
  Scheduler s;
  EXPECT_THROW(s.main_group(), Error);
  EXPECT_THROW(s.step(1), Error);
  s.add_group("main", 500.0, [](TimeNs, double) {});
  EXPECT_THROW(s.add_group("main", 100.0, [](TimeNs, double) {}), Error);
  EXPECT_THROW(s.add_group("", 100.0, [](TimeNs, double) {}), Error);
  EXPECT_THROW(s.add_group("empty", 100.0, GroupStep{}), Error);
  try {
    s.add_group("fluid", -25.0, [](TimeNs, double) {});
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.context().field, "fluid.rate_Hz");
  }
  EXPECT_THROW(s.find_group("fluid"), Error);
  EXPECT_THROW(s.set_main_group(3), Error);
  s.advance_to(1000000);
  EXPECT_THROW(s.advance_to(999999), Error);
  EXPECT_THROW(s.start({Pacing::kRealTime, kNoEnd, 0.0}), Error);
  EXPECT_THROW(s.start({Pacing::kLockStep, 5}), Error);  // before now
}

TEST(Scheduler, GroupAddedLaterStartsAtItsFirstTickAfterNow) {
  Scheduler s;
  s.add_group("main", 1000.0, [](TimeNs, double) {});
  s.advance_to(50000001);
  std::vector<TimeNs> ticks;
  s.add_group("late", 30.0, [&](TimeNs t, double) { ticks.push_back(t); });
  s.advance_to(100000001);
  EXPECT_EQ(ticks, (std::vector<TimeNs>{66666666, 100000000}));
}

// ---------------------------------------------------------------------------------------------------
// Two coupled oscillators (x1'' = −ω1² x1 + c (x2 − x1), x2'' = −ω2² x2 + c (x1 − x2)), each stepped
// by symplectic Euler in its own rate group (1000 Hz and 250 Hz) and coupled only through
// HandOver channels, plus a 30 Hz observer that hashes what it sees.

struct Osc {
  double x, v;
};

Osc step_osc(Osc s, double omega2, double c, double x_other, double dt) {
  s.v += dt * (-omega2 * s.x + c * (x_other - s.x));
  s.x += dt * s.v;
  return s;
}

constexpr double kW1 = 40.0 * 40.0, kW2 = 25.0 * 25.0, kC = 300.0;

struct OscResult {
  Osc a, b;
  std::uint64_t observer_digest;
  std::int64_t observer_calls;
};

OscResult run_oscillators(bool threaded) {
  Osc a{1.0, 0.0}, b{0.0, 0.5};
  StateHasher observed;
  std::int64_t observer_calls = 0;
  // The channels need their writers' rates, so they are made once the groups are registered.
  Scheduler run;
  std::unique_ptr<HandOver<double>> xa, xb;
  run.add_group("a", 1000.0, [&](TimeNs t, double dt) {
    a = step_osc(a, kW1, kC, xb->read(t), dt);
    xa->publish(t, a.x);
  });
  run.add_group("b", 250.0, [&](TimeNs t, double dt) {
    b = step_osc(b, kW2, kC, xa->read(t), dt);
    xb->publish(t, b.x);
  });
  run.add_group("observer", 30.0, [&](TimeNs t, double) {
    observed.add(t);
    observed.add(xa->read(t));
    observed.add(xb->read(t));
    ++observer_calls;
  });
  xa = std::make_unique<HandOver<double>>(run, 0, a.x);
  xb = std::make_unique<HandOver<double>>(run, 1, b.x);
  if (threaded) {
    run.start({Pacing::kLockStep, 2 * kNsPerSecond});
    run.wait();
  } else {
    run.advance_to(2 * kNsPerSecond);
  }
  EXPECT_EQ(run.now_ns(), 2 * kNsPerSecond);
  // Retained: the writer's versions since the slowest reader's pending tick (1000/30 of them at
  // most in lock-step) plus the one visible at it; far fewer in single-thread order.
  EXPECT_LE(xa->retained_versions(), threaded ? 36u : 3u);
  return {a, b, observed.digest(), observer_calls};
}

std::uint64_t digest(const OscResult& r) {
  StateHasher h;
  for (double v : {r.a.x, r.a.v, r.b.x, r.b.v}) h.add(v);
  h.add(static_cast<std::int64_t>(r.observer_digest));
  return h.digest();
}

TEST(Scheduler, SingleThreadRunMatchesTheHandComputedCoupling) {
  const OscResult r = run_oscillators(false);
  // By the hand-over contract, A's step i (t = i ms) sees B after floor(i/4) steps and B's step j
  // (t = 4j ms) sees A after 4j steps.
  std::vector<Osc> A(2001), B(501);
  A[0] = {1.0, 0.0};
  B[0] = {0.0, 0.5};
  for (int i = 0; i < 2000; ++i) {
    if (i % 4 == 0) B[i / 4 + 1] = step_osc(B[i / 4], kW2, kC, A[i].x, 1.0 / 250.0);
    A[i + 1] = step_osc(A[i], kW1, kC, B[i / 4].x, 1.0 / 1000.0);
  }
  EXPECT_EQ(r.a.x, A[2000].x);  // bitwise: same operations in the same order
  EXPECT_EQ(r.a.v, A[2000].v);
  EXPECT_EQ(r.b.x, B[500].x);
  EXPECT_EQ(r.b.v, B[500].v);
  EXPECT_EQ(r.observer_calls, 60);
  // The observer at t sees A after floor(t / 1 ms) steps and B after floor(t / 4 ms) steps.
  StateHasher expected;
  for (int k = 0; k < 60; ++k) {
    const TimeNs t = static_cast<TimeNs>(k) * kNsPerSecond / 30;
    expected.add(t);
    expected.add(A[static_cast<std::size_t>(t / 1000000)].x);
    expected.add(B[static_cast<std::size_t>(t / 4000000)].x);
  }
  EXPECT_EQ(r.observer_digest, expected.digest());
  // The motion is not trivial: both oscillators moved and exchanged energy.
  EXPECT_GT(std::abs(r.b.x) + std::abs(r.b.v), 1e-3);
  EXPECT_EQ(digest(run_oscillators(false)), digest(r));  // run twice: identical
}

TEST(Scheduler, LockStepThreadsReproduceTheSingleThreadDigest) {
  const std::uint64_t reference = digest(run_oscillators(false));
  for (int repeat = 0; repeat < 3; ++repeat) EXPECT_EQ(digest(run_oscillators(true)), reference) << repeat;
}

// The lock-step rule, checked from inside the callbacks: the 25 Hz group never starts before the
// master has completed every tick before it, and the master at t never starts before the slow
// group has completed every step that ends at or before t.
TEST(Scheduler, LockStepThreadsNeverRunAheadOfTheirInputs) {
  Scheduler s;
  std::atomic<std::int64_t> master_done{0}, slow_done{0}, violations{0};
  const Rate master = Rate::from_Hz(1000.0), slow = Rate::from_Hz(25.0);
  s.add_group("master", 1000.0, [&](TimeNs t, double) {
    if (slow_done.load() < slow.ticks_before(t + 1) - 1) ++violations;
    ++master_done;
  });
  s.add_group("slow", 25.0, [&](TimeNs t, double) {
    if (master_done.load() < master.ticks_before(t)) ++violations;
    ++slow_done;
  });
  s.start({Pacing::kLockStep, kNsPerSecond});
  s.wait();
  EXPECT_EQ(violations.load(), 0);
  EXPECT_EQ(master_done.load(), 1000);
  EXPECT_EQ(slow_done.load(), 25);
  EXPECT_FALSE(s.running());
}

TEST(Scheduler, ExceptionInAGroupThreadIsRethrownByWait) {
  for (Pacing pacing : {Pacing::kLockStep, Pacing::kRealTime}) {
    Scheduler s;
    s.add_group("main", 1000.0, [](TimeNs, double) {});
    s.add_group("fluid", 25.0, [](TimeNs t, double) {
      if (t >= 200000000) throw Error("pressure solve diverged", {"", 0, "fluid", 7});
    });
    s.start({pacing, kNoEnd, 50.0});
    try {
      s.wait();
      ADD_FAILURE() << "no exception";
    } catch (const Error& e) {
      EXPECT_EQ(e.message(), "pressure solve diverged");
      EXPECT_EQ(e.context().element, 7);
    }
    EXPECT_FALSE(s.running());
    s.stop();  // already stopped, the error was delivered once
  }
}

TEST(Scheduler, CallbacksMayOnlyRequestAStop) {
  Scheduler single;
  single.add_group("main", 100.0, [&](TimeNs, double) { single.advance_to(kNsPerSecond); });
  EXPECT_THROW(single.advance_to(kNsPerSecond), Error);  // re-entry would recurse
  EXPECT_EQ(single.stats(0).steps, 0);

  Scheduler blocking;
  blocking.add_group("main", 100.0, [&](TimeNs, double) { blocking.stop(); });
  blocking.start({Pacing::kLockStep});
  EXPECT_THROW(blocking.wait(), Error);  // stop() inside a callback would join its own thread

  Scheduler s;
  std::atomic<TimeNs> last{-1};
  s.add_group("main", 1000.0, [&](TimeNs t, double) {
    last = t;
    if (t == 100000000) s.request_stop();
  });
  s.add_group("vision", 30.0, [](TimeNs, double) {});
  s.start({Pacing::kLockStep});
  s.wait();  // returns because the callback asked for it
  EXPECT_FALSE(s.running());
  EXPECT_EQ(last.load(), 100000000);  // the main group exits right after the requesting tick
}

// Threads stop cleanly mid-run (bounded by joins, not sleeps) and the single-thread mode then
// carries on: every group's ticks form one gap-free sequence.
TEST(Scheduler, StopPauseResumeAndContinueSingleThreaded) {
  Scheduler s;
  std::vector<std::vector<TimeNs>> ticks(3);
  std::atomic<std::int64_t> main_calls{0};
  s.add_group("main", 1000.0, [&](TimeNs t, double) {
    ticks[0].push_back(t);
    ++main_calls;
  });
  s.add_group("fluid", 33.0, [&](TimeNs t, double) { ticks[1].push_back(t); });
  s.add_group("vision", 30.0, [&](TimeNs t, double) { ticks[2].push_back(t); });
  s.start({Pacing::kLockStep});
  EXPECT_THROW(s.advance_to(kNsPerSecond), Error);
  EXPECT_THROW(s.add_group("late", 10.0, [](TimeNs, double) {}), Error);
  while (main_calls.load() < 100) std::this_thread::yield();
  s.pause();
  const std::int64_t paused_at = main_calls.load();
  for (int i = 0; i < 2000; ++i) std::this_thread::yield();
  EXPECT_EQ(main_calls.load(), paused_at);
  EXPECT_EQ(s.stats(0).steps, paused_at);
  s.resume();
  while (main_calls.load() < paused_at + 100) std::this_thread::yield();
  s.stop();
  EXPECT_FALSE(s.running());
  // now_ns() is the time up to which every group has completed every tick: the earliest
  // first-unrun tick.
  const Rate rates[] = {Rate::from_Hz(1000.0), Rate::from_Hz(33.0), Rate::from_Hz(30.0)};
  TimeNs earliest_unrun = kNoEnd;
  for (int g = 0; g < 3; ++g)
    earliest_unrun = std::min(earliest_unrun, rates[g].tick_ns(static_cast<std::int64_t>(ticks[g].size())));
  EXPECT_EQ(s.now_ns(), earliest_unrun);
  EXPECT_GE(ticks[0].size(), 200u);
  s.advance_to(s.now_ns() + kNsPerSecond);
  for (int g = 0; g < 3; ++g) {
    const std::int64_t n = rates[g].ticks_before(s.now_ns());
    ASSERT_EQ(static_cast<std::int64_t>(ticks[g].size()), n) << g;
    for (std::int64_t k = 0; k < n; ++k) ASSERT_EQ(ticks[g][static_cast<std::size_t>(k)], rates[g].tick_ns(k));
  }
}

// Real time at 20× (0.2 s simulated in 10 ms of wall time): every tick is either run or skipped
// after an overrun, and the dt handed to the callbacks adds up to the simulated span exactly.
TEST(Scheduler, RealTimeCoversEveryTickOnce) {
  Scheduler s;
  double sum_dt = 0;
  TimeNs last_t = -1;
  bool ordered = true;
  s.add_group("haptic", 1000.0, [&](TimeNs t, double dt) {
    ordered = ordered && t > last_t;
    last_t = t;
    sum_dt += dt;
  });
  s.add_group("vision", 30.0, [](TimeNs, double) {});
  s.start({Pacing::kRealTime, 200000000, 20.0});
  s.wait();
  const GroupStats st = s.stats(0);
  EXPECT_EQ(st.steps + st.skipped_ticks, 200);
  EXPECT_NEAR(sum_dt, 0.2, 1e-12);
  EXPECT_TRUE(ordered);
  EXPECT_EQ(last_t, 199000000);
  EXPECT_EQ(s.stats(1).steps + s.stats(1).skipped_ticks, 6);
  EXPECT_EQ(s.now_ns(), 200000000);
  EXPECT_GE(st.p99_jitter_s, 0.0);
  EXPECT_LE(st.p99_wall_s, st.max_wall_s);
}

// The spec's vision hand-over (§2.3): the main loop serves appearance data through a
// non-blocking Rendezvous only when the 30 Hz vision group has asked for a frame. Every frame the
// vision group receives is a consistent snapshot of one main-loop state, frames never go back in
// time, and the main loop runs all its ticks.
TEST(Scheduler, RealTimeMainLoopServesVisionThroughARendezvous) {
  struct Surface {
    TimeNs t_ns = -1;
    Eigen::VectorXd x = Eigen::VectorXd::Constant(300, -1.0);
  };
  Rendezvous<Surface> rv(RendezvousMode::kNonBlocking);
  Scheduler s;
  std::int64_t served = 0, frames = 0, torn = 0, backwards = 0;
  TimeNs last_frame_t = -1;
  s.add_group("main", 1000.0, [&](TimeNs t, double) {
    served += rv.serve([t](Surface& out) {
      out.t_ns = t;
      out.x.setConstant(static_cast<double>(t));
    });
  });
  s.add_group("vision", 30.0, [&](TimeNs, double) {
    const Surface& f = rv.exchange();
    ++frames;
    if (f.t_ns >= 0 && (f.x.array() != static_cast<double>(f.t_ns)).any()) ++torn;
    if (f.t_ns < last_frame_t) ++backwards;
    last_frame_t = f.t_ns;
  });
  s.start({Pacing::kRealTime, 500000000, 20.0});
  s.wait();
  const GroupStats m = s.stats(0);
  EXPECT_EQ(m.steps + m.skipped_ticks, 500);
  EXPECT_EQ(frames + s.stats(1).skipped_ticks, 15);
  EXPECT_EQ(torn, 0);
  EXPECT_EQ(backwards, 0);
  EXPECT_LE(served, frames);  // the server hands over only what was requested
  EXPECT_EQ(served, rv.exchanges());
}

TEST(Scheduler, SingleThreadStatisticsCountEveryCall) {
  Scheduler s;
  s.add_group("main", 1000.0, [](TimeNs, double) {});
  s.add_group("vision", 30.0, [](TimeNs, double) {});
  s.advance_to(kNsPerSecond);
  const GroupStats m = s.stats(0), v = s.stats(1);
  EXPECT_EQ(m.steps, 1000);
  EXPECT_EQ(v.steps, 30);
  EXPECT_EQ(m.skipped_ticks, 0);
  EXPECT_EQ(m.p99_jitter_s, 0.0);  // jitter is a real-time figure
  EXPECT_LE(m.mean_wall_s, m.max_wall_s);
  EXPECT_LE(m.p99_wall_s, m.max_wall_s);
  EXPECT_GT(m.achieved_rate_Hz, 0.0);
}

// ---------------------------------------------------------------------------------------------------
TEST(HandOver, ValueBecomesVisibleAtTheEndOfTheWritersStep) {
  Scheduler s;
  std::unique_ptr<HandOver<int>> ch;
  std::map<TimeNs, int> seen;
  s.add_group("writer", 100.0, [&](TimeNs t, double) { ch->publish(t, static_cast<int>(t / 10000000) + 1); });
  s.add_group("reader", 1000.0, [&](TimeNs t, double) { seen[t] = ch->read(t); });
  ch = std::make_unique<HandOver<int>>(s, 0, 0);
  s.advance_to(25000001);
  EXPECT_EQ(seen[0], 0);         // the writer's step at 0 ends at 10 ms
  EXPECT_EQ(seen[9000000], 0);
  EXPECT_EQ(seen[10000000], 1);  // published at t = 0, visible from 10 ms
  EXPECT_EQ(seen[19000000], 1);
  EXPECT_EQ(seen[20000000], 2);
  EXPECT_EQ(seen[25000000], 2);
  EXPECT_LE(ch->retained_versions(), 3u);
  EXPECT_THROW(ch->read(0), Error);  // history before the read horizon was dropped
  EXPECT_THROW(ch->publish(0, 9), Error);
}

}  // namespace
}  // namespace tessera::sim
