// Recovery from a stop off the path's heading (MppiOptions::recovery_*,
// planner/recovery.hpp): the feedback law's controls, the gate (stopped,
// misaligned, for recovery_delay of scene time), where the samples go, and
// the closed loop it was made for: an ego that braked and swerved in a left
// turn, at rest 1 rad off its path, which path tracking alone leaves there.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "aimppi/aimppi.hpp"
#include "kernels/kernels.hpp"
#include "planner/mppi_core.hpp"
#include "planner/recovery.hpp"
#include "planner/route.hpp"
#include "planner/route_distance.hpp"

namespace aimppi::detail {
namespace {

// The left turn of the simulator's scenario: north along x = 1.75, then a
// quarter circle of radius 9 m to the west.
std::vector<Point2> left_turn_route() {
  std::vector<Point2> pts;
  for (double y = -31.25; y < -7.25; y += 2.0) pts.push_back({1.75, y});
  for (int i = 0; i <= 30; ++i) {
    const double a = M_PI * i / 60.0;  // 0 .. pi/2
    pts.push_back({-7.25 + 9.0 * std::cos(a), -7.25 + 9.0 * std::sin(a)});
  }
  for (double x = -9.25; x > -60.0; x -= 2.0) pts.push_back({x, 1.75});
  return pts;
}

// At rest where such an ego stopped: 1.3 m right of the curve, heading
// 1.16 rad against the path's 2.1 rad, steered fully left.
EgoState stuck_ego() {
  return {1.728, -2.111, 1.163, 0.03, 0.575};
}

using testing::distance_to;

struct BuiltPath {
  RoutePath path;
  explicit BuiltPath(const std::vector<Point2>& pts, Point2 origin = {}) {
    path.setup(4096);
    Route r;
    r.path = pts;
    EXPECT_TRUE(path.build(r, origin, 4.0, 60.0, 1.0).is_ok());
  }
};

TEST(Recovery, ProjectionAndHeadingError) {
  std::vector<Point2> line;
  for (int i = 0; i <= 20; ++i) line.push_back({i * 1.0, 0.0});
  BuiltPath b(line);
  const kernels::PathView v = b.path.view();
  const PathProjection q = project_on_path(v, 3.5, 1.25);
  EXPECT_NEAR(q.s - project_on_path(v, 0.0, 0.0).s, 3.5, 1e-5);
  EXPECT_NEAR(q.distance, 1.25, 1e-5);
  EXPECT_NEAR(q.ux, 1.0, 1e-6);
  const Point2 p = path_point_at(v, q.s + 2.0);
  EXPECT_NEAR(p.x, 5.5, 1e-4);
  EXPECT_NEAR(p.y, 0.0, 1e-5);
  EXPECT_NEAR(heading_error(v, {3.0, 1.0, 0.5, 0.0, 0.0}), 0.5, 1e-6);
  EXPECT_NEAR(heading_error(v, {3.0, 1.0, -3.0, 0.0, 0.0}), 3.0, 1e-6);
  EXPECT_NEAR(heading_error(v, {3.0, 1.0, 2 * M_PI + 0.2, 0.0, 0.0}), 0.2, 1e-6);
}

// From the stuck pose, in the frame centred on the ego as the planner uses
// it: the feedback law's controls are within the vehicle's limits and bring
// the ego (1.3 m off, 0.94 rad) back to the curve within the 4 s horizon,
// still swinging (0.6 m, 0.33 rad: a proposal for the samples, which the
// optimisation refines, not a plan).
TEST(Recovery, PursuitControlsStayWithinLimitsAndReachThePath) {
  const EgoState world = stuck_ego();
  BuiltPath b(left_turn_route(), {world.x, world.y});
  const VehicleParams vehicle;
  EgoState s = world;
  s.x = s.y = 0.0;
  const kernels::PathView v = b.path.view();
  ASSERT_GT(heading_error(v, s), 0.9);
  constexpr int kSteps = 40;
  std::vector<float> a(kSteps), r(kSteps);
  pursuit_controls(v, vehicle, 0.1, s, 6.0, kSteps, a.data(), r.data());
  std::vector<Point2> route = left_turn_route();
  for (Point2& p : route) p = {p.x - world.x, p.y - world.y};
  for (int k = 0; k < kSteps; ++k) {
    EXPECT_LE(a[k], vehicle.max_accel + 1e-6);
    EXPECT_GE(a[k], -vehicle.max_decel - 1e-6);
    EXPECT_LE(std::abs(r[k]), vehicle.max_steering_rate + 1e-6);
    s = step_bicycle(vehicle, s, {a[k], r[k]}, 0.1);
  }
  EXPECT_LT(distance_to(route, s.x, s.y), 0.75);
  EXPECT_LT(heading_error(v, s), 0.4);
  EXPECT_GT(s.speed, 4.0);
}

PlannerOptions core_options() {
  PlannerOptions o;
  o.mppi.samples = 32;
  o.mppi.steps = 10;
  o.mppi.noise_accel_std = 0.0;  // every sample equals what it is drawn around
  o.mppi.noise_steering_rate_std = 0.0;
  o.mppi.recovery_fraction = 0.25;  // samples 24-31
  o.mppi.ood_stop_fraction = 0.25;
  return o;
}

// The first-step acceleration of every sample after one cycle at `time`.
std::vector<float> first_accels(MppiCore& core, const Scene& s, bool stop_samples) {
  EXPECT_TRUE(core.prepare(s).is_ok());
  if (stop_samples) core.draw_stop_samples();
  for (int c = 0; c < core.chunk_count(); ++c) core.run_chunk(c);
  std::vector<float> a;
  for (int i = 0; i < core.samples(); ++i) a.push_back(core.sample_accel(0, i));
  return a;
}

TEST(Recovery, SamplesAfterTheDelayOnlyWhenStoppedOffHeading) {
  const PlannerOptions o = core_options();
  MppiCore core;
  core.setup(o, kernels::scalar_kernels());
  Scene s;
  s.route.path = left_turn_route();
  s.route.target_speed = 6.0;
  s.ego = stuck_ego();
  // Stopped off heading since t = 5 s: nothing before 6 s, then samples
  // 24-31 start accelerating (the law's first control), the rest hold.
  for (double t : {5.0, 5.5, 5.9}) {
    s.time = t;
    for (float a : first_accels(core, s, false)) EXPECT_EQ(a, 0.0f) << t;
  }
  s.time = 6.0;
  std::vector<float> a = first_accels(core, s, false);
  for (int i = 0; i < 24; ++i) EXPECT_EQ(a[i], 0.0f) << i;
  for (int i = 24; i < 32; ++i) EXPECT_GT(a[i], 1.0f) << i;
  // With stop samples (24-31), the recovery samples come just before them.
  a = first_accels(core, s, true);
  for (int i = 0; i < 16; ++i) EXPECT_EQ(a[i], 0.0f) << i;
  for (int i = 16; i < 24; ++i) EXPECT_GT(a[i], 1.0f) << i;
  for (int i = 24; i < 32; ++i) EXPECT_LE(a[i], 0.0f) << i;
  // Moving, or aligned with the path: the clock restarts.
  s.ego.speed = 0.5;
  for (float x : first_accels(core, s, false)) EXPECT_EQ(x, 0.0f);
  s.ego.speed = 0.03;
  s.time = 7.5;
  for (float x : first_accels(core, s, false)) EXPECT_EQ(x, 0.0f);
  s.ego = {1.75, -12.0, M_PI / 2, 0.0, 0.0};
  s.time = 20.0;
  for (float x : first_accels(core, s, false)) EXPECT_EQ(x, 0.0f);
  // A scene time before the recorded one (a new episode without reset()).
  s.ego = stuck_ego();
  s.time = 0.0;
  for (float x : first_accels(core, s, false)) EXPECT_EQ(x, 0.0f);
}

// Closed loop, path tracking only, 10 s from the stuck pose. Without the
// recovery samples the ego stays there (a local minimum of the tracking
// cost: every small move forward first takes it away from the curve);
// with them it is back on the curve at speed, and once it moves no more
// recovery samples are drawn.
TEST(Recovery, GetsAStoppedMisalignedEgoBackOnItsPath) {
  for (bool recovery : {false, true}) {
    PlannerOptions o;
    o.execution.threads = 2;
    if (!recovery) o.mppi.recovery_fraction = 0.0;
    Planner planner(o);
    ASSERT_TRUE(planner.setup_status().is_ok());
    Scene s;
    s.route.path = left_turn_route();
    s.route.target_speed = 6.0;
    s.ego = stuck_ego();
    int recovery_cycles = 0, first = -1, last = -1;
    for (int c = 0; c < 100; ++c) {
      s.time = 0.1 * c;
      const Plan& p = planner.plan(s);
      ASSERT_FALSE(p.fallback) << p.status.message();
      if (p.diagnostics.recovery_samples > 0) {
        EXPECT_EQ(p.diagnostics.recovery_samples, o.mppi.samples / 8);
        ++recovery_cycles;
        if (first < 0) first = c;
        last = c;
      }
      s.ego = step_bicycle(o.vehicle, s.ego, p.controls[0], o.mppi.dt);
    }
    const double off = distance_to(left_turn_route(), s.ego.x, s.ego.y);
    SCOPED_TRACE(recovery ? "with recovery" : "without");
    if (!recovery) {
      EXPECT_EQ(recovery_cycles, 0);
      EXPECT_LT(std::hypot(s.ego.x - stuck_ego().x, s.ego.y - stuck_ego().y), 2.0);
      continue;
    }
    // Not before recovery_delay (1 s) of the stop; moving within a second
    // of the first recovery samples.
    EXPECT_GE(first, 10);
    EXPECT_LE(first, 30);
    EXPECT_LT(last, first + 10);
    EXPECT_LT(off, 0.3);
    EXPECT_LT(s.ego.x, -20.0);  // well into the straight after the turn
    EXPECT_NEAR(s.ego.speed, 6.0, 1.0);
  }
}

}  // namespace
}  // namespace aimppi::detail
