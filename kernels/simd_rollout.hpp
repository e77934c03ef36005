// SIMD rollout: the bicycle step of aimppi/dynamics.hpp in float, lanes over
// samples. Per step and block of lanes: reads state row k and control row k,
// writes the effective controls to row k and state row k + 1.
#pragma once

#include "kernels/kernels.hpp"
#include "kernels/simd_common.hpp"

namespace aimppi::kernels::detail {

template <class A>
struct BicycleLanes {
  Floats<A> x, y, heading, speed, steering;
};

template <class A>
struct BicycleConstants {
  explicit BicycleConstants(const BicycleParams& p)
      : dt(p.dt),
        dt_over_wheelbase(p.dt / p.wheelbase),
        accel_lo(-p.max_decel),
        accel_hi(p.max_accel),
        rate_lo(-p.max_steering_rate),
        rate_hi(p.max_steering_rate),
        steering_lo(-p.max_steering),
        steering_hi(p.max_steering),
        speed_hi(p.max_speed) {}
  Floats<A> dt, dt_over_wheelbase;
  Floats<A> accel_lo, accel_hi, rate_lo, rate_hi, steering_lo, steering_hi, speed_hi;
};

// One step; accel and rate are replaced by the effective controls. Same
// operation order as scalar_rollout.cpp.
template <class A>
inline void bicycle_step(const BicycleConstants<A>& c, BicycleLanes<A>& s, Floats<A>& accel,
                         Floats<A>& rate) {
  using F = Floats<A>;
  const F a = clamp<A>(accel, c.accel_lo, c.accel_hi);
  const F r = clamp<A>(rate, c.rate_lo, c.rate_hi);
  const auto [sin_h, cos_h] = xsimd::sincos(s.heading);
  const F tan_d = xsimd::tan(s.steering);
  const F v = s.speed;
  const F delta = s.steering;
  s.x = s.x + v * cos_h * c.dt;
  s.y = s.y + v * sin_h * c.dt;
  s.heading = s.heading + v * tan_d * c.dt_over_wheelbase;
  s.speed = clamp<A>(v + a * c.dt, F(0.0f), c.speed_hi);
  s.steering = clamp<A>(delta + r * c.dt, c.steering_lo, c.steering_hi);
  accel = (s.speed - v) / c.dt;
  rate = (s.steering - delta) / c.dt;
}

// One block of lanes, step k -> k + 1. The loop over steps is outside the
// loop over blocks (step-major): consecutive loads and stores then differ in
// column, whereas advancing one block over all steps makes every load follow
// stores to addresses with the same low 12 bits whenever the row stride is a
// multiple of 4 KB and the arrays are page-aligned (4K aliasing: the load
// waits for those stores), which measured 2-3x slower.
template <class A, class Io>
inline void rollout_column(const BicycleConstants<A>& c, const Io& io, float* accel,
                           float* steering_rate, StateRows st, int k, int stride) {
  const int at = k * stride;
  BicycleLanes<A> s{io.load(st.x + at), io.load(st.y + at), io.load(st.heading + at),
                    io.load(st.speed + at), io.load(st.steering + at)};
  Floats<A> a = io.load(accel + at);
  Floats<A> r = io.load(steering_rate + at);
  bicycle_step<A>(c, s, a, r);
  io.store(accel + at, a);
  io.store(steering_rate + at, r);
  const int row = at + stride;
  io.store(st.x + row, s.x);
  io.store(st.y + row, s.y);
  io.store(st.heading + row, s.heading);
  io.store(st.speed + row, s.speed);
  io.store(st.steering + row, s.steering);
}

// flatten: xsimd's sincos otherwise calls its range reduction
// (trigo_reducer) out of line, the batches passed through memory.
template <class A>
[[gnu::flatten]] void simd_rollout(const BicycleParams& p, const float init[5], float* accel,
                                   float* steering_rate, StateRows states, int n, int steps,
                                   int stride) {
  using F = Floats<A>;
  constexpr int kW = kLanes<A>;
  const BicycleConstants<A> c(p);
  auto shifted = [&states](int i) {
    return StateRows{states.x + i, states.y + i, states.heading + i, states.speed + i,
                     states.steering + i};
  };
  int main_end = 0;
  while (main_end + kW <= n) main_end += kW;
  const TailIo<A> tail{n - main_end};
  for (int i = 0; i < main_end; i += kW) {
    const StateRows st = shifted(i);
    F(init[0]).store_unaligned(st.x);
    F(init[1]).store_unaligned(st.y);
    F(init[2]).store_unaligned(st.heading);
    F(init[3]).store_unaligned(st.speed);
    F(init[4]).store_unaligned(st.steering);
  }
  for (int i = main_end; i < n; ++i) {
    states.x[i] = init[0], states.y[i] = init[1], states.heading[i] = init[2];
    states.speed[i] = init[3], states.steering[i] = init[4];
  }
  for (int k = 0; k < steps; ++k) {
    for (int i = 0; i < main_end; i += kW) {
      rollout_column<A>(c, FullIo<A>{}, accel + i, steering_rate + i, shifted(i), k, stride);
    }
    if (main_end < n) {
      rollout_column<A>(c, tail, accel + main_end, steering_rate + main_end, shifted(main_end), k,
                        stride);
    }
  }
}

}  // namespace aimppi::kernels::detail
