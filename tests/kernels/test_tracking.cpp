// tracking_cost: hand-computed costs, the segment window rule, SIMD against
// scalar on rolled-out samples.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "aimppi/time_grid.hpp"
#include "kernels/kernel_test_support.hpp"
#include "kernels/kernels.hpp"

namespace aimppi::kernels {
namespace {

using testing::Buffer;
using testing::TestPath;
using testing::TestRng;

// Defaults of aimppi::CostOptions.
TrackingParams default_params() {
  TrackingParams p{};
  p.w_lateral = 2.0f;
  p.w_heading = 4.0f;
  p.w_speed = 0.5f;
  p.w_accel = 0.05f;
  p.w_steering_rate = 0.5f;
  p.w_steering = 0.5f;
  p.w_accel_change = 0.5f;
  p.w_steering_rate_change = 2.0f;
  p.w_terminal_lateral = 10.0f;
  p.w_terminal_heading = 20.0f;
  p.w_terminal_speed = 2.0f;
  p.target_speed = 10.0f;
  p.resolution = 1.0f;
  p.window_back = 2;
  p.window_ahead = 6;
  return p;
}

struct Block {
  Block(int n_, int steps_, int stride_, int offset = 0)
      : n(n_),
        steps(steps_),
        stride(stride_),
        accel(steps_ * stride_, offset),
        rate(steps_ * stride_, offset),
        x((steps_ + 1) * stride_, offset),
        y((steps_ + 1) * stride_, offset),
        heading((steps_ + 1) * stride_, offset),
        speed((steps_ + 1) * stride_, offset),
        steering((steps_ + 1) * stride_, offset),
        tracking(n_, offset, -1.0f),
        speed_cost(n_, offset, -1.0f),
        effort(n_, offset, -1.0f),
        terminal(n_, offset, -1.0f),
        scratch(n_, offset) {}
  // Every sample i gets the same state and control in every row.
  void fill(float x0, float y0, float h, float v, float delta, float a, float r) {
    for (int at = 0; at < (steps + 1) * stride; ++at) {
      x[at] = x0, y[at] = y0, heading[at] = h, speed[at] = v, steering[at] = delta;
    }
    for (int at = 0; at < steps * stride; ++at) accel[at] = a, rate[at] = r;
  }
  void run(const KernelTable& t, const TrackingParams& p, const PathView& path) {
    t.tracking_cost(p, path, {x.data(), y.data(), heading.data(), speed.data(), steering.data()},
                    accel.data(), rate.data(), n, steps, stride, scratch.data(),
                    {tracking.data(), speed_cost.data(), effort.data(), terminal.data()});
  }
  bool guards_intact() const {
    return tracking.guard_intact() && speed_cost.guard_intact() && effort.guard_intact() &&
           terminal.guard_intact() && scratch.guard_intact();
  }
  int n, steps, stride;
  Buffer<float> accel, rate, x, y, heading, speed, steering;
  Buffer<float> tracking, speed_cost, effort, terminal, scratch;
};

TestPath straight_path(int segments) {
  TestPath p;
  p.add_edge(0, 0, static_cast<float>(segments), 0, segments);
  return p;
}

// On the path, aligned, at target speed, no control: every cost is zero.
TEST(Tracking, PerfectTrackingCostsNothing) {
  const TestPath path = straight_path(100);
  for (const KernelTable* t : usable_kernels()) {
    SCOPED_TRACE(t->isa);
    TrackingParams p = default_params();
    Block b(17, 5, 17);
    b.fill(0, 0, 0, p.target_speed, 0, 0, 0);
    for (int k = 0; k <= 5; ++k) {
      for (int i = 0; i < 17; ++i) b.x[k * 17 + i] = static_cast<float>(k);
    }
    b.run(*t, p, path.view());
    for (int i = 0; i < 17; ++i) {
      EXPECT_EQ(b.tracking[i], 0.0f);
      EXPECT_EQ(b.speed_cost[i], 0.0f);
      EXPECT_EQ(b.effort[i], 0.0f);
      EXPECT_EQ(b.terminal[i], 0.0f);
      EXPECT_EQ(b.scratch[i], 5.0f);  // arc length at the last step
    }
    EXPECT_TRUE(b.guards_intact());
  }
}

// 3 steps at y = 1 beside the x axis, heading 0.5 rad, speed target + 2,
// steering 0.1, a = 1 and r = 0.5 throughout, previous controls (0, 0.1).
// By hand with the CostOptions defaults (1 - cos 0.5 = 0.12241744):
//   tracking = 3 (2 * 1 + 4 * 0.12241744) = 7.4690093
//   speed    = 3 * 0.5 * 2^2 = 6
//   effort   = 3 (0.05 * 1 + 0.5 * 0.25 + 0.5 * 0.01) + 0.5 * 1^2 + 2 * 0.4^2 = 1.36
//              (change terms only at k = 1, against the previous controls)
//   terminal = 10 * 1 + 20 * 0.12241744 + 2 * 2^2 = 20.448349
// Float rounding: relative 1e-5.
TEST(Tracking, HandComputedCosts) {
  const TestPath path = straight_path(100);
  for (const KernelTable* t : usable_kernels()) {
    for (int n : {1, 16, 19}) {
      SCOPED_TRACE(std::string(t->isa) + " n=" + std::to_string(n));
      TrackingParams p = default_params();
      p.prev_accel = 0.0f;
      p.prev_steering_rate = 0.1f;
      Block b(n, 3, n);
      b.fill(0, 1, 0.5f, p.target_speed + 2, 0.1f, 1.0f, 0.5f);
      for (int k = 0; k <= 3; ++k) {
        for (int i = 0; i < n; ++i) b.x[k * n + i] = 5.0f + k;
      }
      b.run(*t, p, path.view());
      for (int i = 0; i < n; ++i) {
        EXPECT_NEAR(b.tracking[i], 7.4690093f, 1e-5f * 7.47f);
        EXPECT_NEAR(b.speed_cost[i], 6.0f, 1e-5f * 6.0f);
        EXPECT_NEAR(b.effort[i], 1.36f, 1e-5f * 1.36f);
        EXPECT_NEAR(b.terminal[i], 20.448349f, 1e-5f * 20.45f);
      }
      EXPECT_TRUE(b.guards_intact());
    }
  }
}

// The window of kernels.hpp: with s_init = 0, window_back = 0 and
// window_ahead = 2, step 1 searches segments [0, 3) only, so a sample at
// (10, 0) projects to (3, 0): d2 = 49, s = 3. Step 2 searches [3, 6): d2 = 16.
TEST(Tracking, WindowFollowsPreviousProgress) {
  const TestPath path = straight_path(30);
  for (const KernelTable* t : usable_kernels()) {
    SCOPED_TRACE(t->isa);
    TrackingParams p = default_params();
    p.window_back = 0;
    p.window_ahead = 2;
    p.target_speed = 0.0f;
    Block b(20, 2, 20);
    b.fill(10, 0, 0, 0, 0, 0, 0);
    b.run(*t, p, path.view());
    for (int i = 0; i < 20; ++i) {
      EXPECT_EQ(b.tracking[i], 2.0f * (49.0f + 16.0f));
      EXPECT_EQ(b.terminal[i], 10.0f * 16.0f);
      EXPECT_EQ(b.scratch[i], 6.0f);
    }
  }
}

// The window spans the whole block: one sample far ahead widens it for all.
TEST(Tracking, WindowSpansBlock) {
  const TestPath path = straight_path(30);
  for (const KernelTable* t : usable_kernels()) {
    SCOPED_TRACE(t->isa);
    TrackingParams p = default_params();
    p.window_back = 0;
    p.window_ahead = 0;
    p.s_init = 0.0f;
    p.target_speed = 0.0f;
    Block b(17, 2, 17);
    b.fill(0, 0, 0, 0, 0, 0, 0);
    // Step 1 ([0, 1)): sample 16 at x = 20 projects to s = 1. Step 2 is
    // then [0, 2): sample 16 at x = 1.5 is on the path; everyone else at 0.
    b.x[17 + 16] = 20.0f;
    b.x[34 + 16] = 1.5f;
    b.run(*t, p, path.view());
    EXPECT_EQ(b.scratch[16], 1.5f);
    EXPECT_EQ(b.terminal[16], 0.0f);
    EXPECT_EQ(b.tracking[16], 2.0f * 19.0f * 19.0f);
    EXPECT_EQ(b.scratch[0], 0.0f);
  }
}

// Degenerate windows: progress beyond the path end or NaN states still
// search one segment (the last, or the clipped one) and finish.
TEST(Tracking, DegenerateWindows) {
  const TestPath path = straight_path(10);
  for (const KernelTable* t : usable_kernels()) {
    SCOPED_TRACE(t->isa);
    TrackingParams p = default_params();
    p.window_back = 0;
    p.s_init = 1000.0f;
    Block b(9, 3, 9);
    b.fill(12, 0, 0, p.target_speed, 0, 0, 0);
    b.run(*t, p, path.view());
    for (int i = 0; i < 9; ++i) EXPECT_EQ(b.tracking[i], 3.0f * 2.0f * 4.0f);  // (10,0) is 2 m off
    Block nan_block(9, 3, 9);
    nan_block.fill(std::numeric_limits<float>::quiet_NaN(), 0, 0, 0, 0, 0, 0);
    nan_block.run(*t, p, path.view());
    EXPECT_TRUE(std::isnan(nan_block.tracking[0]));
    EXPECT_EQ(nan_block.speed_cost[0], 3.0f * 0.5f * 100.0f);
  }
}

// SIMD against scalar on 40-step rollouts along a curved path (noisy
// controls, so the samples spread and the window grows), every size,
// aligned and misaligned, stride = n and n + 5, including one sample whose
// states are NaN from step 10 on. Speed and effort costs, and the arc lengths
// (hence the windows), involve no transcendental function and are
// bit-identical; tracking and terminal differ by the sincos of the heading
// term (a few ulps per step, times w_heading = 4 over 40 steps): within
// 1e-4 + 1e-6 relative and 2e-5 + 1e-6 relative.
TEST(Tracking, SimdMatchesScalar) {
  const TestPath path = testing::curved_path(400);
  const BicycleParams bicycle = bicycle_params(VehicleParams(), kPredictorDt);
  const int steps = 40;
  TestRng rng(5);
  for (const KernelTable* t : testing::simd_variants()) {
    for (int n : testing::kSizes) {
      for (int offset : {0, 1}) {
        SCOPED_TRACE(std::string(t->isa) + " n=" + std::to_string(n) +
                     " offset=" + std::to_string(offset));
        const int stride = offset == 0 ? n : n + 5;
        Block b(n, steps, stride, offset);
        for (int at = 0; at < steps * stride; ++at) {
          b.accel[at] = rng.uniform(-2.0f, 2.0f);
          b.rate[at] = rng.uniform(-0.4f, 0.4f);
        }
        const float init[5] = {0.5f, 0.3f, 0.05f, 12.0f, 0.0f};
        scalar_kernels().rollout(
            bicycle, init, b.accel.data(), b.rate.data(),
            {b.x.data(), b.y.data(), b.heading.data(), b.speed.data(), b.steering.data()}, n, steps,
            stride);
        if (n >= 9) {
          for (int k = 10; k <= steps; ++k) b.x[k * stride + 3] = std::nanf("");
        }
        TrackingParams p = default_params();
        p.prev_accel = 0.3f;
        p.prev_steering_rate = -0.05f;
        p.s_init = 0.5f;
        Block ref = b;
        ref.run(scalar_kernels(), p, path.view());
        b.run(*t, p, path.view());
        for (int i = 0; i < n; ++i) {
          ASSERT_TRUE(testing::same_bits(b.speed_cost[i], ref.speed_cost[i])) << i;
          ASSERT_TRUE(testing::same_bits(b.effort[i], ref.effort[i])) << i;
          if (std::isnan(ref.tracking[i])) {
            ASSERT_TRUE(std::isnan(b.tracking[i]) && std::isnan(b.terminal[i])) << i;
            continue;
          }
          ASSERT_TRUE(testing::same_bits(b.scratch[i], ref.scratch[i])) << i;
          ASSERT_NEAR(b.tracking[i], ref.tracking[i], 1e-4f + 1e-6f * ref.tracking[i]) << i;
          ASSERT_NEAR(b.terminal[i], ref.terminal[i], 2e-5f + 1e-6f * ref.terminal[i]) << i;
        }
        EXPECT_TRUE(b.guards_intact());
      }
    }
  }
}

}  // namespace
}  // namespace aimppi::kernels
