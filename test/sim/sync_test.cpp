#include "tessera/sim/sync.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <random>
#include <vector>

#include "tessera/common/error.hpp"

namespace tessera::sim {
namespace {

// Spec §8.1 check 1: groups of (2, 4, 1) workers; in every cycle no worker of group k+1 starts
// before the last worker of group k has finished, and no worker of cycle c+1 starts before cycle
// c's last group has finished. Order is recorded with one global sequence counter.
TEST(MeetingPoint, GroupsRunInOrderOverManyCycles) {
  const std::vector<int> sizes = {2, 4, 1};
  const int cycles = 3000;
  MeetingPoint mp(sizes);
  std::atomic<std::int64_t> seq{0};
  struct Span { std::int64_t start, end; };
  std::vector<std::vector<std::vector<Span>>> log(sizes.size());  // [group][worker][cycle]
  std::vector<std::unique_ptr<SynchronizedThread>> workers;
  for (int g = 0; g < 3; ++g) {
    log[g].resize(static_cast<std::size_t>(sizes[g]));
    for (auto& w : log[g]) w.reserve(cycles);
  }
  for (int g = 0; g < 3; ++g)
    for (auto& w : log[g])
      workers.push_back(std::make_unique<SynchronizedThread>(mp, g, [&seq, &w] {
        const std::int64_t s = seq.fetch_add(1);
        const std::int64_t e = seq.fetch_add(1);
        w.push_back({s, e});
      }));
  for (int c = 0; c < cycles; ++c) ASSERT_TRUE(mp.cycle());
  EXPECT_EQ(mp.completed_cycles(), cycles);
  workers.clear();  // shuts down and joins

  std::int64_t previous_cycle_end = -1;
  for (int c = 0; c < cycles; ++c) {
    std::int64_t previous_group_end = previous_cycle_end;
    for (int g = 0; g < 3; ++g) {
      std::int64_t first_start = std::numeric_limits<std::int64_t>::max(), last_end = -1;
      for (const auto& w : log[g]) {
        ASSERT_EQ(w.size(), static_cast<std::size_t>(cycles));
        first_start = std::min(first_start, w[c].start);
        last_end = std::max(last_end, w[c].end);
      }
      ASSERT_GT(first_start, previous_group_end) << "cycle " << c << " group " << g;
      previous_group_end = last_end;
    }
    previous_cycle_end = previous_group_end;
  }
}

TEST(MeetingPoint, RejectsBadGroupsWithTheirIndex) {
  EXPECT_THROW(MeetingPoint({}), Error);
  try {
    MeetingPoint mp({2, 0});
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.context().element, 1);
  }
  MeetingPoint mp({1});
  EXPECT_THROW(mp.join(1), Error);
  EXPECT_THROW(SynchronizedThread(mp, 3, [] {}), Error);
}

TEST(MeetingPoint, WorkerExceptionIsRethrownByTheCoordinator) {
  MeetingPoint mp({3});
  std::atomic<int> calls{0};
  std::vector<std::unique_ptr<SynchronizedThread>> workers;
  for (int i = 0; i < 3; ++i)
    workers.push_back(std::make_unique<SynchronizedThread>(mp, 0, [&calls, i] {
      if (++calls > 10 && i == 1) throw Error("partition solver diverged", {"", 0, "slab", i});
    }));
  bool thrown = false;
  try {
    for (int c = 0; c < 100; ++c) mp.cycle();
  } catch (const Error& e) {
    thrown = true;
    EXPECT_EQ(e.message(), "partition solver diverged");
    EXPECT_EQ(e.context().element, 1);
  }
  EXPECT_TRUE(thrown);
  EXPECT_TRUE(mp.is_shut_down());
  workers.clear();  // joins: must not hang
}

TEST(MeetingPoint, ShutdownReleasesACoordinatorWaitingForAMissingWorker) {
  MeetingPoint mp({2});
  SynchronizedThread only_one(mp, 0, [] {});
  bool result = true;
  std::thread coordinator([&] { result = mp.cycle(); });
  mp.shutdown();
  coordinator.join();
  EXPECT_FALSE(result);
  EXPECT_EQ(mp.completed_cycles(), 0);
}

struct Frame {
  std::int64_t head = 0;
  std::vector<double> body = std::vector<double>(512, 0.0);
  std::int64_t tail = 0;
  bool consistent() const {
    return head == tail && std::all_of(body.begin(), body.end(), [&](double v) { return v == head; });
  }
};

void write_frame(Frame& f, std::int64_t id) {
  f.head = id;
  std::fill(f.body.begin(), f.body.end(), static_cast<double>(id));
  f.tail = id;
}

// Spec §8.1 check 2 without timing: the server is provably busy (parked on a flag that only the
// client sets after its requests), so if exchange() waited for the server the client could never
// get there; a 60 s guard turns that deadlock into a failure instead of a hang.
TEST(Rendezvous, NonBlockingClientNeverWaitsForABusyServer) {
  Rendezvous<Frame> rv(RendezvousMode::kNonBlocking);
  std::mutex m;
  std::condition_variable cv;
  bool server_busy = false, client_done = false, server_timed_out = false;

  EXPECT_EQ(rv.exchange().head, 0);  // request 1: nothing delivered yet
  ASSERT_TRUE(rv.requested());
  std::thread server([&] {
    while (!rv.serve([](Frame& f) { write_frame(f, 1); })) std::this_thread::yield();
    std::unique_lock<std::mutex> lock(m);
    server_busy = true;  // a long fluid step begins
    cv.notify_all();
    server_timed_out = !cv.wait_for(lock, std::chrono::seconds(60), [&] { return client_done; });
    if (server_timed_out) rv.close();
  });
  {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return server_busy; });
  }
  EXPECT_EQ(rv.exchange().head, 1);  // takes the delivered frame, leaves a new request
  for (int i = 0; i < 1000; ++i) {
    const Frame& f = rv.exchange();
    EXPECT_EQ(f.head, 1);
    EXPECT_TRUE(f.consistent());
  }
  EXPECT_TRUE(rv.requested());  // still pending: the busy server has not served it
  {
    std::lock_guard<std::mutex> lock(m);
    client_done = true;
  }
  cv.notify_all();
  server.join();
  EXPECT_FALSE(server_timed_out);
  EXPECT_EQ(rv.exchanges(), 1);
}

// Snapshots are never torn and never go backwards while both sides run flat out.
TEST(Rendezvous, NonBlockingSnapshotsAreConsistentAndMonotone) {
  Rendezvous<Frame> rv(RendezvousMode::kNonBlocking);
  std::atomic<bool> done{false};
  std::thread server([&] {
    std::int64_t id = 0;
    while (!done.load()) {
      ++id;
      rv.serve([&](Frame& f) { write_frame(f, id); });
    }
  });
  std::int64_t last = 0, fresh = 0;
  while (last < 200) {
    const Frame& f = rv.exchange();
    ASSERT_TRUE(f.consistent()) << "torn frame " << f.head << "/" << f.tail;
    ASSERT_GE(f.head, last);
    fresh += f.head > last;
    last = f.head;
  }
  done = true;
  server.join();
  EXPECT_GT(fresh, 0);
  EXPECT_LE(fresh, rv.exchanges());
}

// Spec §8.1 check 3: a blocking client returns only after an exchange made after its request; no
// request is lost under random server delays.
TEST(Rendezvous, BlockingClientGetsAFreshFrameForEveryRequest) {
  Rendezvous<Frame> rv(RendezvousMode::kBlocking);
  std::atomic<bool> done{false};
  std::atomic<std::int64_t> frames_written{0};
  std::thread server([&] {
    std::mt19937 rng(3);
    std::uniform_int_distribution<int> delay_us(0, 200);
    while (!done.load()) {
      std::this_thread::sleep_for(std::chrono::microseconds(delay_us(rng)));
      const std::int64_t id = frames_written.load() + 1;
      if (rv.serve([&](Frame& f) { write_frame(f, id); })) frames_written = id;
    }
  });
  std::int64_t last = 0;
  for (int i = 0; i < 200; ++i) {
    const std::int64_t before = frames_written.load();
    const Frame& f = rv.exchange();
    ASSERT_TRUE(f.consistent());
    ASSERT_GT(f.head, before) << "request " << i << " answered with an older frame";
    ASSERT_GT(f.head, last);
    last = f.head;
  }
  done = true;
  server.join();
  EXPECT_EQ(rv.exchanges(), 200);  // the server only serves pending requests
}

TEST(Rendezvous, CloseReleasesABlockedClient) {
  Rendezvous<int> rv(RendezvousMode::kBlocking, 42);
  int got = 0;
  std::thread client([&] { got = rv.exchange(); });
  rv.close();
  client.join();
  EXPECT_EQ(got, 42);
  EXPECT_TRUE(rv.closed());
}

}  // namespace
}  // namespace tessera::sim
