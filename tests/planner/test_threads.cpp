// One planner called from several threads at once (issue 15: it crashed in
// the risk stage or returned an internal error). Overlapping calls must get
// a busy braking fallback and leave the planner intact. Under the tsan
// preset this also checks that the guard itself is race-free: a thread reads
// only the plans it owns (busy plans live in the calling thread).
#include <gtest/gtest.h>

#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include "aimppi/aimppi.hpp"
#include "planner/road_scene.hpp"

namespace aimppi {
namespace {

// Small, so that the test stays short under ThreadSanitizer (every stage
// still runs: two clusters, two chunks per cluster's samples).
PlannerOptions options(Method method) {
  PlannerOptions o;
  o.method = method;
  o.prediction.model_path = testing::kModel;
  o.mppi.samples = 128;
  o.mppi.steps = 20;
  o.prediction.clusters = 2;
  o.prediction.rollouts = 4;
  o.prediction.max_agents = 2;
  o.execution.threads = 2;
  o.execution.chunk_samples = 32;
  return o;
}

struct Counts {
  std::atomic<int> cycles{0}, busy{0}, bad_busy{0}, resets_busy{0};
};

// Each thread makes at least kCalls calls, starting together, and goes on
// (up to kMaxCalls) until some call overlapped another: a fast cycle on a
// loaded machine may otherwise never overlap. Busy plans are checked in the
// thread that owns them; the planner's own plan is never read while other
// threads may write it.
void hammer(Planner& planner, const Scene& scene, const Plan* own, Counts& c, bool resets,
            std::atomic<int>& ready) {
  constexpr int kCalls = 12, kMaxCalls = 20000;
  ++ready;
  while (ready.load() < 3) {
  }
  for (int call = 0; call < kMaxCalls && (call < kCalls || c.busy.load() == 0); ++call) {
    if (resets && call % 4 == 3) {
      if (planner.reset().code() == StatusCode::kBusy) ++c.resets_busy;
      continue;
    }
    const Plan& p = planner.plan(scene);
    if (&p == own) {
      ++c.cycles;
      continue;
    }
    ++c.busy;
    const bool ok = p.status.code() == StatusCode::kBusy && p.fallback && !p.controls.empty() &&
                    p.trajectory[0].x == scene.ego.x && p.controls[0].accel < 0.0;
    if (!ok) ++c.bad_busy;
  }
}

TEST(Threads, OverlappingCallsGetBusyAndThePlannerSurvives) {
  for (Method m : {Method::kOurs, Method::kTrackingOnly}) {
    Planner planner(options(m));
    ASSERT_TRUE(planner.setup_status().is_ok()) << planner.setup_status().message();
    testing::Road road;
    const Plan* own = &planner.plan(road.scene);
    Counts c;
    std::atomic<int> ready{0};
    std::vector<std::thread> pool;
    for (int t = 0; t < 3; ++t) {
      pool.emplace_back(hammer, std::ref(planner), std::cref(road.scene), own, std::ref(c), t == 2,
                        std::ref(ready));
    }
    for (auto& th : pool) th.join();
    EXPECT_GT(c.busy.load(), 0) << to_string(m) << ": no call overlapped another";
    EXPECT_GT(c.cycles.load(), 0) << to_string(m);
    EXPECT_EQ(c.bad_busy.load(), 0) << to_string(m);
    // Alone again, the planner plans normally.
    EXPECT_TRUE(planner.reset().is_ok());
    for (int k = 0; k < 3; ++k) {
      const Plan& p = planner.plan(road.scene);
      ASSERT_TRUE(p.status.is_ok()) << to_string(m) << ": " << p.status.message();
      EXPECT_FALSE(p.fallback);
    }
  }
}

// The controls of the second cycle of a new planner on the road scene.
std::vector<Control> two_cycles(const PlannerOptions& o) {
  Planner planner(o);
  testing::Road road;
  std::vector<Control> controls;
  for (int k = 0; k < 2; ++k) controls = planner.plan(road.scene).controls;
  return controls;
}

void expect_same_controls(const std::vector<Control>& got, const std::vector<Control>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].accel, want[i].accel);
    EXPECT_EQ(got[i].steering_rate, want[i].steering_rate);
  }
}

// Distinct planners on distinct threads are independent: each gives the
// plans it gives alone, bit for bit.
TEST(Threads, DistinctPlannersOnDistinctThreadsAreIndependent) {
  const PlannerOptions o = options(Method::kOurs);
  const std::vector<Control> alone = two_cycles(o);
  std::vector<Control> got[2];
  std::vector<std::thread> pool;
  for (int t = 0; t < 2; ++t) {
    pool.emplace_back([&, t] { got[t] = two_cycles(o); });
  }
  for (auto& th : pool) th.join();
  for (const auto& g : got) expect_same_controls(g, alone);
}

// A planner made on one thread after another thread's planner has ended,
// with no synchronisation between the two threads (a relaxed flag, which
// orders nothing for ThreadSanitizer). TBB's own allocator hands the ended
// planner's arena and graph memory to the new one; under the tsan preset
// this checks that only TBB's constructors meet that reuse (tests/tsan.supp)
// and that the new planner plans as one made alone.
TEST(Threads, PlannerMadeAfterAnotherThreadsPlannerEnded) {
  const PlannerOptions o = options(Method::kOurs);
  const std::vector<Control> alone = two_cycles(o);
  std::atomic<bool> first_ended{false};
  std::vector<Control> got[2];
  auto run = [&](int t) { got[t] = two_cycles(o); };
  std::thread second([&] {
    while (!first_ended.load(std::memory_order_relaxed)) std::this_thread::yield();
    run(1);
  });
  std::thread first([&] {
    run(0);
    first_ended.store(true, std::memory_order_relaxed);
  });
  first.join();
  second.join();
  for (const auto& g : got) expect_same_controls(g, alone);
}

}  // namespace
}  // namespace aimppi
