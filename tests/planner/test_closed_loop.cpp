// Closed loop with the library's own bicycle model as the plant.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "aimppi/aimppi.hpp"
#include "planner/route_distance.hpp"

namespace aimppi {
namespace {

std::vector<Point2> curved_route() {
  std::vector<Point2> pts;
  for (double x = -10.0; x <= 40.0; x += 2.0) pts.push_back({x, 0.0});
  for (int i = 1; i <= 30; ++i) {
    const double a = -M_PI / 2 + (M_PI / 2) * i / 30.0;
    pts.push_back({40.0 + 30.0 * std::cos(a), 30.0 + 30.0 * std::sin(a)});
  }
  for (double y = 32.0; y <= 150.0; y += 2.0) pts.push_back({70.0, y});
  return pts;
}

using testing::distance_to;

TEST(ClosedLoop, ConvergesFromTwoMetresOffsetWithinFiveSeconds) {
  PlannerOptions o;
  o.execution.threads = 2;
  Planner planner(o);
  ASSERT_TRUE(planner.setup_status().is_ok());
  Scene s;
  s.route.path = curved_route();
  s.route.target_speed = 8.0;
  s.ego = {0.0, -2.0, 0.0, 5.0, 0.0};
  std::vector<double> err, xs;
  for (int c = 0; c < 150; ++c) {  // 15 s, through the curve
    const Plan& p = planner.plan(s);
    ASSERT_FALSE(p.fallback) << p.status.message();
    s.ego = step_bicycle(o.vehicle, s.ego, p.controls[0], o.mppi.dt);
    err.push_back(distance_to(s.route.path, s.ego.x, s.ego.y));
    xs.push_back(s.ego.x);
  }
  // Within 0.2 m by t = 5 s and staying there along the straight; through
  // the 30 m curve and after it, within 0.3 m (the steering-rate limit makes
  // the curve entry and exit transients).
  for (std::size_t i = 49; i < err.size(); ++i) {
    if (xs[i] < 40.0) {
      EXPECT_LT(err[i], 0.2) << "at t = " << (i + 1) * 0.1 << " s";
    } else {
      EXPECT_LT(err[i], 0.3) << "at t = " << (i + 1) * 0.1 << " s";
    }
  }
  EXPECT_NEAR(s.ego.speed, 8.0, 1.0);
}

TEST(ClosedLoop, BitIdenticalWithOneAndTwoThreads) {
  std::vector<Control> runs[2];
  for (int threads : {1, 2}) {
    PlannerOptions o;
    o.mppi.samples = 1000;  // not a multiple of the chunk size
    o.execution.threads = threads;
    o.execution.chunk_samples = 128;
    Planner planner(o);
    Scene s;
    s.route.path = curved_route();
    s.ego = {0.0, -1.0, 0.05, 6.0, 0.0};
    for (int c = 0; c < 30; ++c) {
      const Plan& p = planner.plan(s);
      ASSERT_FALSE(p.fallback);
      runs[threads - 1].insert(runs[threads - 1].end(), p.controls.begin(), p.controls.end());
      s.ego = step_bicycle(o.vehicle, s.ego, p.controls[0], o.mppi.dt);
    }
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  EXPECT_EQ(std::memcmp(runs[0].data(), runs[1].data(), runs[0].size() * sizeof(Control)), 0);
}

TEST(ClosedLoop, SeedChangesThePlanButNotItsQuality) {
  double final_err[2];
  Control first[2];
  for (int i = 0; i < 2; ++i) {
    PlannerOptions o;
    o.mppi.seed = 100 + i;
    Planner planner(o);
    Scene s;
    s.route.path = curved_route();
    s.ego = {0.0, -2.0, 0.0, 5.0, 0.0};
    for (int c = 0; c < 80; ++c) {
      const Plan& p = planner.plan(s);
      if (c == 0) first[i] = p.controls[0];
      s.ego = step_bicycle(o.vehicle, s.ego, p.controls[0], o.mppi.dt);
    }
    final_err[i] = distance_to(s.route.path, s.ego.x, s.ego.y);
  }
  EXPECT_NE(first[0].steering_rate, first[1].steering_rate);
  EXPECT_LT(final_err[0], 0.3);
  EXPECT_LT(final_err[1], 0.3);
}

}  // namespace
}  // namespace aimppi
