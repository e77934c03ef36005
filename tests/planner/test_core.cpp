// The MPPI core's stages run by hand (no graph): warm-start shift, weighted
// update and the effect of the temperature.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "kernels/kernels.hpp"
#include "planner/mppi_core.hpp"

namespace aimppi::detail {
namespace {

Scene scene() {
  Scene s;
  for (int i = 0; i <= 100; ++i) s.route.path.push_back({i * 1.0, 0.0});
  s.route.target_speed = 8.0;
  s.ego = {0.0, 1.0, 0.0, 6.0, 0.0};
  return s;
}

Plan sized_plan(int steps) {
  Plan p;
  p.controls.resize(steps);
  p.trajectory.resize(steps + 1);
  return p;
}

void run_cycle(MppiCore& core, const Scene& s, Plan& plan) {
  ASSERT_TRUE(core.prepare(s).is_ok());
  for (int c = 0; c < core.chunk_count(); ++c) core.run_chunk(c);
  core.finalize(plan);
}

TEST(Core, ShiftedWarmStart) {
  PlannerOptions o;
  o.mppi.samples = 32;
  o.mppi.steps = 10;
  o.mppi.noise_accel_std = 0.0;  // every sample equals the warm start
  o.mppi.noise_steering_rate_std = 0.0;
  MppiCore core;
  core.setup(o, kernels::scalar_kernels());
  std::vector<float> a(10), r(10);
  for (int k = 0; k < 10; ++k) {
    a[k] = 0.1f * k;
    r[k] = 0.01f * (k - 5);
  }
  core.set_warm_start(a.data(), r.data());
  Plan plan = sized_plan(10);
  run_cycle(core, scene(), plan);
  // U* equals the warm start (weights sum to one), shifted by one step, with
  // the last control repeated.
  for (int k = 0; k < 9; ++k) {
    EXPECT_NEAR(core.warm_start_accel(k), a[k + 1], 1e-5) << k;
    EXPECT_NEAR(core.warm_start_steering_rate(k), r[k + 1], 1e-6) << k;
  }
  EXPECT_NEAR(core.warm_start_accel(9), a[9], 1e-5);
  EXPECT_NEAR(core.warm_start_steering_rate(9), r[9], 1e-6);
  EXPECT_NEAR(plan.controls[0].accel, a[0], 1e-5);
  EXPECT_NEAR(plan.controls[3].steering_rate, r[3], 1e-6);
  EXPECT_EQ(core.cycle(), 1u);
}

TEST(Core, ColdTemperaturePicksTheCheapestSample) {
  PlannerOptions o;
  o.mppi.samples = 200;
  o.mppi.steps = 15;
  o.mppi.temperature = 1e-6;
  o.mppi.target_ess_fraction = 0.0;  // fixed beta
  MppiCore core;
  core.setup(o, kernels::best_kernels());
  Plan plan = sized_plan(15);
  run_cycle(core, scene(), plan);
  int best = 0;
  double wsum = 0.0;
  for (int i = 0; i < core.samples(); ++i) {
    if (core.sample_cost(i) < core.sample_cost(best)) best = i;
    wsum += core.sample_weight(i);
  }
  EXPECT_NEAR(wsum, 1.0, 1e-5);
  EXPECT_NEAR(core.sample_weight(best), 1.0, 1e-4);
  for (int k = 0; k < 15; ++k) {
    EXPECT_NEAR(plan.controls[k].accel, core.sample_accel(k, best), 1e-4) << k;
    EXPECT_NEAR(plan.controls[k].steering_rate, core.sample_steering_rate(k, best), 1e-4) << k;
  }
  EXPECT_NEAR(plan.diagnostics.min_cost, core.sample_cost(best), 1e-6);
  EXPECT_NEAR(plan.diagnostics.effective_sample_size, 1.0, 1e-3);
}

TEST(Core, HotTemperatureAveragesAllSamples) {
  PlannerOptions o;
  o.mppi.samples = 100;
  o.mppi.steps = 5;
  o.mppi.temperature = 1e9;
  o.mppi.target_ess_fraction = 0.0;
  MppiCore core;
  core.setup(o, kernels::scalar_kernels());
  Plan plan = sized_plan(5);
  run_cycle(core, scene(), plan);
  double mean = 0.0;
  for (int i = 0; i < 100; ++i) mean += core.sample_accel(0, i);
  mean /= 100.0;
  EXPECT_NEAR(plan.controls[0].accel, mean, 1e-4);
  EXPECT_NEAR(plan.diagnostics.effective_sample_size, 100.0, 1e-2);
}

TEST(Core, SamplesRespectLimits) {
  PlannerOptions o;
  o.mppi.samples = 256;
  o.mppi.steps = 20;
  o.mppi.noise_accel_std = 10.0;  // most perturbations exceed the limits
  o.mppi.noise_steering_rate_std = 5.0;
  MppiCore core;
  core.setup(o, kernels::best_kernels());
  Plan plan = sized_plan(20);
  run_cycle(core, scene(), plan);
  for (int k = 0; k < 20; ++k) {
    for (int i = 0; i < 256; ++i) {
      EXPECT_LE(core.sample_accel(k, i), o.vehicle.max_accel + 1e-4);
      EXPECT_GE(core.sample_accel(k, i), -o.vehicle.max_decel - 1e-4);
      EXPECT_LE(std::abs(core.sample_steering_rate(k, i)), o.vehicle.max_steering_rate + 1e-4);
    }
  }
  for (const auto& s : plan.trajectory) {
    EXPECT_GE(s.speed, 0.0);
    EXPECT_LE(std::abs(s.steering), o.vehicle.max_steering + 1e-9);
  }
}

}  // namespace
}  // namespace aimppi::detail

namespace aimppi::detail {
namespace {

TEST(Core, AdaptiveTemperatureReachesTheTargetEss) {
  PlannerOptions o;
  o.mppi.samples = 1024;
  o.mppi.target_ess_fraction = 0.05;
  MppiCore core;
  core.setup(o, kernels::best_kernels());
  Plan plan = sized_plan(o.mppi.steps);
  run_cycle(core, scene(), plan);
  EXPECT_NEAR(plan.diagnostics.effective_sample_size, 0.05 * 1024, 0.05 * 1024 * 0.05);
  EXPECT_GT(plan.diagnostics.temperature, 0.0);
}

}  // namespace
}  // namespace aimppi::detail
