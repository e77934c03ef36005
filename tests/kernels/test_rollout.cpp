// rollout: hand-computed steps and clamping, the float scalar kernel against a
// double implementation of aimppi/dynamics.hpp, SIMD against scalar.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "aimppi/time_grid.hpp"
#include "kernels/kernel_test_support.hpp"
#include "kernels/kernels.hpp"

namespace aimppi::kernels {
namespace {

using testing::Buffer;
using testing::TestRng;

constexpr float kPad = -777.0f;  // fills cells the kernel must not touch

// A block in rows layout: controls steps x stride, states (steps + 1) x stride.
struct Block {
  Block(int n_, int steps_, int stride_, int offset = 0)
      : n(n_),
        steps(steps_),
        stride(stride_),
        accel(steps_ * stride_, offset, kPad),
        rate(steps_ * stride_, offset, kPad),
        x((steps_ + 1) * stride_, offset, kPad),
        y((steps_ + 1) * stride_, offset, kPad),
        heading((steps_ + 1) * stride_, offset, kPad),
        speed((steps_ + 1) * stride_, offset, kPad),
        steering((steps_ + 1) * stride_, offset, kPad) {}
  StateRows rows() { return {x.data(), y.data(), heading.data(), speed.data(), steering.data()}; }
  void run(const KernelTable& t, const BicycleParams& p, const float init[5]) {
    t.rollout(p, init, accel.data(), rate.data(), rows(), n, steps, stride);
  }
  // Padding between rows and the guard cells are untouched.
  bool untouched_outside() const {
    for (const Buffer<float>* b : {&accel, &rate, &x, &y, &heading, &speed, &steering}) {
      if (!b->guard_intact()) return false;
      for (int at = 0; at < b->size(); ++at) {
        if (at % stride >= n && (*b)[at] != kPad) return false;
      }
    }
    return true;
  }
  int n, steps, stride;
  Buffer<float> accel, rate, x, y, heading, speed, steering;
};

// One step from init {1, 2, 0.3, 10, 0.1} with a = 1, r = 0.2, dt = 0.1,
// wheelbase 2.9 (defaults), by hand:
//   x' = 1 + 10 cos(0.3) 0.1 = 1.9553365, y' = 2 + 10 sin(0.3) 0.1 = 2.2955202,
//   psi' = 0.3 + 10 tan(0.1) / 2.9 * 0.1 = 0.33459816, v' = 10.1, delta' = 0.12.
// Float rounding: states within 2e-6; effective controls within 1e-5
// ((10.1f - 10) / 0.1f carries the 4e-7 rounding of 10.1f, / dt).
TEST(Rollout, OneStepHandComputed) {
  const BicycleParams p = bicycle_params(VehicleParams(), kPredictorDt);
  const float init[5] = {1.0f, 2.0f, 0.3f, 10.0f, 0.1f};
  for (const KernelTable* t : usable_kernels()) {
    for (int n : {1, 3, 16, 17}) {
      SCOPED_TRACE(std::string(t->isa) + " n=" + std::to_string(n));
      Block b(n, 1, n);
      for (int i = 0; i < n; ++i) {
        b.accel[i] = 1.0f;
        b.rate[i] = 0.2f;
      }
      b.run(*t, p, init);
      for (int i = 0; i < n; ++i) {
        EXPECT_EQ(b.x[i], 1.0f);
        EXPECT_EQ(b.steering[i], 0.1f);
        EXPECT_NEAR(b.x[n + i], 1.9553365f, 2e-6f);
        EXPECT_NEAR(b.y[n + i], 2.2955202f, 2e-6f);
        EXPECT_NEAR(b.heading[n + i], 0.33459816f, 2e-6f);
        EXPECT_NEAR(b.speed[n + i], 10.1f, 2e-6f);
        EXPECT_NEAR(b.steering[n + i], 0.12f, 2e-6f);
        EXPECT_NEAR(b.accel[i], 1.0f, 1e-5f);
        EXPECT_NEAR(b.rate[i], 0.2f, 1e-5f);
      }
      EXPECT_TRUE(b.untouched_outside());
    }
  }
}

struct ClampCase {
  const char* name;
  float speed, steering, accel, rate;
  float next_speed, next_steering, effective_accel, effective_rate;
};

// Saturation of every limit (defaults: decel 6, accel 3, rate 0.7, steering
// 0.6, speed 30), including a NaN control, which clamps to the lower bound.
// Tolerance 1e-5 on effective controls (state rounding / dt).
TEST(Rollout, ClampsAndEffectiveControls) {
  const BicycleParams p = bicycle_params(VehicleParams(), kPredictorDt);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const ClampCase cases[] = {
      {"accel above max", 10.0f, 0.0f, 100.0f, 0.0f, 10.3f, 0.0f, 3.0f, 0.0f},
      {"decel below max", 10.0f, 0.0f, -100.0f, 0.0f, 9.4f, 0.0f, -6.0f, 0.0f},
      {"stop at zero speed", 0.2f, 0.0f, -6.0f, 0.0f, 0.0f, 0.0f, -2.0f, 0.0f},
      {"standstill braking", 0.0f, 0.0f, -3.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f},
      {"at max speed", 30.0f, 0.0f, 2.0f, 0.0f, 30.0f, 0.0f, 0.0f, 0.0f},
      {"steering rate clamp", 5.0f, 0.0f, 0.0f, 5.0f, 5.0f, 0.07f, 0.0f, 0.7f},
      {"steering saturates", 5.0f, 0.59f, 0.0f, 5.0f, 5.0f, 0.6f, 0.0f, 0.1f},
      {"steering saturates low", 5.0f, -0.6f, 0.0f, -0.3f, 5.0f, -0.6f, 0.0f, 0.0f},
      {"NaN controls", 10.0f, 0.0f, nan, nan, 9.4f, -0.07f, -6.0f, -0.7f},
  };
  for (const KernelTable* t : usable_kernels()) {
    for (const ClampCase& c : cases) {
      for (int n : {1, 17}) {
        SCOPED_TRACE(std::string(t->isa) + " " + c.name + " n=" + std::to_string(n));
        const float init[5] = {0.0f, 0.0f, 0.0f, c.speed, c.steering};
        Block b(n, 1, n);
        for (int i = 0; i < n; ++i) {
          b.accel[i] = c.accel;
          b.rate[i] = c.rate;
        }
        b.run(*t, p, init);
        for (int i = 0; i < n; ++i) {
          EXPECT_NEAR(b.speed[n + i], c.next_speed, 2e-6f);
          EXPECT_NEAR(b.steering[n + i], c.next_steering, 2e-6f);
          EXPECT_NEAR(b.accel[i], c.effective_accel, 1e-5f);
          EXPECT_NEAR(b.rate[i], c.effective_rate, 1e-5f);
          EXPECT_GE(b.speed[n + i], 0.0f);
          EXPECT_LE(std::fabs(b.steering[n + i]), p.max_steering);
        }
      }
    }
  }
}

// dynamics.hpp in double, for the float kernel to be checked against.
struct DoubleState {
  double x, y, heading, speed, steering;
};
DoubleState step_double(const BicycleParams& p, const DoubleState& s, double a, double r) {
  a = std::min(std::max(a, -double(p.max_decel)), double(p.max_accel));
  r = std::min(std::max(r, -double(p.max_steering_rate)), double(p.max_steering_rate));
  DoubleState n;
  n.x = s.x + s.speed * std::cos(s.heading) * p.dt;
  n.y = s.y + s.speed * std::sin(s.heading) * p.dt;
  n.heading = s.heading + s.speed * std::tan(s.steering) / p.wheelbase * p.dt;
  n.speed = std::min(std::max(s.speed + a * p.dt, 0.0), double(p.max_speed));
  n.steering =
      std::min(std::max(s.steering + r * p.dt, -double(p.max_steering)), double(p.max_steering));
  return n;
}

// Scalar float kernel against the double model over 40 steps: float
// rounding keeps positions within 1e-3 m (about 100 m travelled), heading,
// speed and steering within 1e-4.
TEST(Rollout, ScalarFollowsDoubleModel) {
  const BicycleParams p = bicycle_params(VehicleParams(), kPredictorDt);
  const int n = 64, steps = 40;
  TestRng rng(2);
  Block b(n, steps, n);
  for (int at = 0; at < n * steps; ++at) {
    b.accel[at] = rng.uniform(-8.0f, 5.0f);
    b.rate[at] = rng.uniform(-1.0f, 1.0f);
  }
  const Buffer<float> accel_in = b.accel, rate_in = b.rate;
  const float init[5] = {3.0f, -4.0f, 0.5f, 12.0f, -0.1f};
  b.run(scalar_kernels(), p, init);
  for (int i = 0; i < n; ++i) {
    DoubleState s{init[0], init[1], init[2], init[3], init[4]};
    for (int k = 0; k < steps; ++k) {
      const DoubleState next = step_double(p, s, accel_in[k * n + i], rate_in[k * n + i]);
      const int at = (k + 1) * n + i;
      ASSERT_NEAR(b.x[at], next.x, 1e-3);
      ASSERT_NEAR(b.y[at], next.y, 1e-3);
      ASSERT_NEAR(b.heading[at], next.heading, 1e-4);
      ASSERT_NEAR(b.speed[at], next.speed, 1e-4);
      ASSERT_NEAR(b.steering[at], next.steering, 1e-4);
      ASSERT_NEAR(b.accel[k * n + i], (next.speed - s.speed) / p.dt, 1e-3);
      s = next;
    }
  }
}

// SIMD against scalar over 40 steps on every size, aligned and misaligned,
// stride = n and stride > n, from standstill, top speed, saturated steering
// and a generic state, with controls reaching every clamp. Speed, steering
// and effective controls involve no transcendental function and are
// bit-identical; x, y within 1e-4 m + 1e-6 relative and heading within
// 1e-5 rad (xsimd's sincos/tan differ from libm by a few ulps per step).
TEST(Rollout, SimdMatchesScalar) {
  const BicycleParams p = bicycle_params(VehicleParams(), kPredictorDt);
  const float inits[][5] = {{0.0f, 0.0f, 0.0f, 0.0f, 0.0f},
                            {-50.0f, 20.0f, 3.0f, 30.0f, 0.0f},
                            {10.0f, 5.0f, -1.0f, 15.0f, 0.6f},
                            {1.5f, -2.5f, 0.7f, 8.0f, -0.2f}};
  const int steps = 40;
  TestRng rng(3);
  for (const KernelTable* t : testing::simd_variants()) {
    for (int n : testing::kSizes) {
      for (int offset : {0, 1}) {
        const int stride = offset == 0 ? n : n + 5;
        const float* init = inits[rng.index(4)];
        SCOPED_TRACE(std::string(t->isa) + " n=" + std::to_string(n) +
                     " offset=" + std::to_string(offset));
        Block ref(n, steps, stride), got(n, steps, stride, offset);
        for (int k = 0; k < steps; ++k) {
          for (int i = 0; i < n; ++i) {
            ref.accel[k * stride + i] = got.accel[k * stride + i] = rng.uniform(-10.0f, 6.0f);
            ref.rate[k * stride + i] = got.rate[k * stride + i] = rng.uniform(-1.5f, 1.5f);
          }
        }
        ref.run(scalar_kernels(), p, init);
        got.run(*t, p, init);
        for (int k = 0; k <= steps; ++k) {
          for (int i = 0; i < n; ++i) {
            const int at = k * stride + i;
            ASSERT_TRUE(testing::same_bits(got.speed[at], ref.speed[at])) << k << " " << i;
            ASSERT_TRUE(testing::same_bits(got.steering[at], ref.steering[at])) << k << " " << i;
            ASSERT_NEAR(got.x[at], ref.x[at], 1e-4f + 1e-6f * std::fabs(ref.x[at]));
            ASSERT_NEAR(got.y[at], ref.y[at], 1e-4f + 1e-6f * std::fabs(ref.y[at]));
            ASSERT_NEAR(got.heading[at], ref.heading[at], 1e-5f);
            if (k < steps) {
              ASSERT_TRUE(testing::same_bits(got.accel[at], ref.accel[at])) << k << " " << i;
              ASSERT_TRUE(testing::same_bits(got.rate[at], ref.rate[at])) << k << " " << i;
            }
          }
        }
        EXPECT_TRUE(got.untouched_outside());
      }
    }
  }
}

// steps = 0 writes row 0 only.
TEST(Rollout, ZeroStepsWritesInitialRow) {
  const BicycleParams p = bicycle_params(VehicleParams(), kPredictorDt);
  const float init[5] = {1.0f, 2.0f, 3.0f, 4.0f, 0.5f};
  for (const KernelTable* t : usable_kernels()) {
    SCOPED_TRACE(t->isa);
    Block b(19, 0, 19);
    b.run(*t, p, init);
    for (int i = 0; i < 19; ++i) {
      EXPECT_EQ(b.x[i], 1.0f);
      EXPECT_EQ(b.steering[i], 0.5f);
    }
    EXPECT_TRUE(b.x.guard_intact() && b.steering.guard_intact());
  }
}

}  // namespace
}  // namespace aimppi::kernels
