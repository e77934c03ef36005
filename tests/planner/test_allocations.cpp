// Zero heap allocations per planning cycle after setup. This executable
// interposes the C allocation functions (glibc exposes the real ones as
// __libc_*), so every allocation of the process is counted: operator new,
// the standard library and oneTBB's own allocations alike.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "aimppi/aimppi.hpp"
#include "planner/ranges_model.hpp"
#include "planner/road_scene.hpp"
#include "support/alloc_counter.hpp"

using aimppi::testing::g_allocations;
using aimppi::testing::g_counting;

namespace aimppi {
namespace {

TEST(Allocations, NoneDuringPlanningCycles) {
#if !AIMPPI_COUNTING
  GTEST_SKIP() << "allocation counting is off under sanitizers";
#else
  for (int threads : {1, 2}) {
    PlannerOptions o;
    o.execution.threads = threads;
    Planner planner(o);
    ASSERT_TRUE(planner.setup_status().is_ok());
    Scene s;
    for (int i = 0; i <= 300; ++i) s.route.path.push_back({i * 1.0, 2.0 * std::sin(i / 20.0)});
    s.ego = {0.0, 1.0, 0.0, 7.0, 0.0};
    // Warm-up cycles: the worker threads start and their task pools fill.
    for (int c = 0; c < 5; ++c) {
      s.ego = step_bicycle(o.vehicle, s.ego, planner.plan(s).controls[0], 0.1);
    }
    Scene bad = s;  // copied before counting: the copy allocates
    bad.ego.x = NAN;
    g_allocations = 0;
    g_counting = true;
    for (int c = 0; c < 50; ++c) {
      const Plan& p = planner.plan(s);
      s.ego = step_bicycle(o.vehicle, s.ego, p.controls[0], 0.1);
    }
    // A failing cycle (fallback) must not allocate either.
    const Plan& fb = planner.plan(bad);
    g_counting = false;
    EXPECT_TRUE(fb.fallback);
    EXPECT_EQ(g_allocations.load(), 0) << "threads = " << threads;
  }
#endif
}

TEST(Allocations, NoneWithThePredictor) {
#if !AIMPPI_COUNTING
  GTEST_SKIP() << "allocation counting is off under sanitizers";
#else
  for (Method method : {Method::kOurs, Method::kPredictThenPlan}) {
    PlannerOptions o;
    o.method = method;
    o.prediction.model_path = testing::kModel;
    o.mppi.samples = 512;
    o.prediction.clusters = 4;
    o.prediction.rollouts = 8;
    o.execution.threads = 2;
    Planner planner(o);
    ASSERT_TRUE(planner.setup_status().is_ok()) << planner.setup_status().message();
    testing::Road road;
    for (int c = 0; c < 3; ++c) {
      road.scene.ego =
          step_bicycle(o.vehicle, road.scene.ego, planner.plan(road.scene).controls[0], 0.1);
    }
    g_allocations = 0;
    g_counting = true;
    for (int c = 0; c < 10; ++c) {
      const Plan& p = planner.plan(road.scene);
      road.scene.ego = step_bicycle(o.vehicle, road.scene.ego, p.controls[0], 0.1);
    }
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0) << to_string(method);
  }
#endif
}

// With training ranges that flag every agent (the ego's speed is outside
// them): the check and the widened risk geometry allocate nothing either,
// with the table and with the quadrature.
TEST(Allocations, NoneWithAgentsOutsideTheTrainingRanges) {
#if !AIMPPI_COUNTING
  GTEST_SKIP() << "allocation counting is off under sanitizers";
#else
  testing::Ranges r;
  r.ego_speed_lo = 20.0;  // the ego drives at 7-8 m/s
  r.ego_speed_hi = 30.0;
  const testing::RangesModel model(r.json(), "allocations");
  ASSERT_FALSE(model.path.empty());
  for (bool tabulated : {true, false}) {
    PlannerOptions o;
    o.method = Method::kOurs;
    o.prediction.model_path = model.path;
    o.mppi.samples = 256;
    o.prediction.clusters = 4;
    o.prediction.rollouts = 8;
    o.execution.threads = 2;
    o.risk.tabulated = tabulated;
    Planner planner(o);
    ASSERT_TRUE(planner.setup_status().is_ok()) << planner.setup_status().message();
    testing::Road road;
    for (int c = 0; c < 3; ++c) {
      road.scene.ego =
          step_bicycle(o.vehicle, road.scene.ego, planner.plan(road.scene).controls[0], 0.1);
    }
    g_allocations = 0;
    g_counting = true;
    int flagged = 0;
    for (int c = 0; c < 5; ++c) {
      const Plan& p = planner.plan(road.scene);
      flagged += p.diagnostics.ood_agents;
      road.scene.ego = step_bicycle(o.vehicle, road.scene.ego, p.controls[0], 0.1);
    }
    g_counting = false;
    EXPECT_EQ(flagged, 5 * 2);
    EXPECT_EQ(g_allocations.load(), 0) << "tabulated = " << tabulated;
  }
#endif
}

TEST(Allocations, CounterSeesAllocations) {
#if !AIMPPI_COUNTING
  GTEST_SKIP() << "allocation counting is off under sanitizers";
#else
  // The counter itself works: a vector growth is seen.
  g_allocations = 0;
  g_counting = true;
  std::vector<int>* v = new std::vector<int>(100);
  g_counting = false;
  delete v;
  EXPECT_GE(g_allocations.load(), 2);
#endif
}

}  // namespace
}  // namespace aimppi
