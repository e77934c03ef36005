// SIMD tracking_cost, lanes over samples. The loop is step-major because the
// segment window of step k depends on the whole block's arc lengths at step
// k - 1; within a step, each block of lanes searches the shared window with
// broadcast segment data and accumulates its four cost rows in memory.
// Operation order mirrors scalar_tracking.cpp.
#pragma once

#include <limits>

#include "kernels/kernels.hpp"
#include "kernels/simd_common.hpp"
#include "kernels/simd_polyline.hpp"
#include "kernels/window.hpp"

namespace aimppi::kernels::detail {

template <class A>
struct TrackingConstants {
  explicit TrackingConstants(const TrackingParams& p)
      : w_lateral(p.w_lateral),
        w_heading(p.w_heading),
        w_speed(p.w_speed),
        w_accel(p.w_accel),
        w_steering_rate(p.w_steering_rate),
        w_steering(p.w_steering),
        w_accel_change(p.w_accel_change),
        w_steering_rate_change(p.w_steering_rate_change),
        w_terminal_lateral(p.w_terminal_lateral),
        w_terminal_heading(p.w_terminal_heading),
        w_terminal_speed(p.w_terminal_speed),
        target_speed(p.target_speed),
        prev_accel(p.prev_accel),
        prev_steering_rate(p.prev_steering_rate) {}
  Floats<A> w_lateral, w_heading, w_speed;
  Floats<A> w_accel, w_steering_rate, w_steering;
  Floats<A> w_accel_change, w_steering_rate_change;
  Floats<A> w_terminal_lateral, w_terminal_heading, w_terminal_speed;
  Floats<A> target_speed, prev_accel, prev_steering_rate;
};

// Stage k of one block of lanes. `at` indexes state row k of the block's
// first lane, at - stride its control row k - 1; the control row k - 2 is
// read only when k > 1.
template <class A, class Io>
inline void tracking_stage(const TrackingConstants<A>& c, const PathView& path, SegmentWindow win,
                           const Io& io, ConstStateRows st, const float* accel, const float* rate,
                           int at, int stride, bool first, bool terminal, float* scratch_s,
                           CostRows out, Floats<A>& s_min, Floats<A>& s_max) {
  using F = Floats<A>;
  const NearestLanes<A> q =
      nearest_on_path<A>(path, win.lo, win.hi, io.load(st.x + at), io.load(st.y + at));
  s_min = xsimd::select(q.s < s_min, q.s, s_min);  // NaN never wins
  s_max = xsimd::select(q.s > s_max, q.s, s_max);

  const auto [sin_h, cos_h] = xsimd::sincos(io.load(st.heading + at));
  const F misalign = F(1.0f) - (cos_h * q.ux + sin_h * q.uy);
  const F speed_error = io.load(st.speed + at) - c.target_speed;
  const F speed_error2 = speed_error * speed_error;
  const int control = at - stride;
  const F a = io.load(accel + control);
  const F r = io.load(rate + control);
  const F a_prev = first ? c.prev_accel : io.load(accel + control - stride);
  const F r_prev = first ? c.prev_steering_rate : io.load(rate + control - stride);
  const F delta = io.load(st.steering + at);
  const F da = a - a_prev;
  const F dr = r - r_prev;

  // All loads of the block before its stores (see the 4K-aliasing note in
  // simd_rollout.hpp): the cost rows are read here, written below.
  const F tracking = io.load(out.tracking);
  const F speed = io.load(out.speed);
  const F effort = io.load(out.effort);
  io.store(scratch_s, q.s);
  io.store(out.tracking, tracking + (c.w_lateral * q.d2 + c.w_heading * misalign));
  io.store(out.speed, speed + c.w_speed * speed_error2);
  io.store(out.effort, effort + (c.w_accel * (a * a) + c.w_steering_rate * (r * r) +
                                 c.w_steering * (delta * delta) + c.w_accel_change * (da * da) +
                                 c.w_steering_rate_change * (dr * dr)));
  if (terminal) {
    io.store(out.terminal, c.w_terminal_lateral * q.d2 + c.w_terminal_heading * misalign +
                               c.w_terminal_speed * speed_error2);
  }
}

// flatten: xsimd's sincos otherwise calls its range reduction
// (trigo_reducer) out of line, the batches passed through memory.
template <class A>
[[gnu::flatten]] void simd_tracking_cost(const TrackingParams& p, const PathView& path,
                                         ConstStateRows states, const float* accel,
                                         const float* steering_rate, int n, int steps, int stride,
                                         float* scratch_s, CostRows out) {
  using F = Floats<A>;
  constexpr int kW = kLanes<A>;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  int main_end = 0;
  while (main_end + kW <= n) main_end += kW;
  // Zero the rows first; every step then accumulates, in the scalar order.
  const F zero(0.0f);
  for (int i = 0; i < main_end; i += kW) {
    zero.store_unaligned(out.tracking + i);
    zero.store_unaligned(out.speed + i);
    zero.store_unaligned(out.effort + i);
    zero.store_unaligned(out.terminal + i);
  }
  for (int i = main_end; i < n; ++i) {
    out.tracking[i] = out.speed[i] = out.effort[i] = out.terminal[i] = 0.0f;
  }
  if (n <= 0 || path.segments <= 0) return;

  const TrackingConstants<A> c(p);
  auto shifted_out = [&out](int i) {
    return CostRows{out.tracking + i, out.speed + i, out.effort + i, out.terminal + i};
  };
  auto shifted_states = [&states](int i) {
    return ConstStateRows{states.x + i, states.y + i, states.heading + i, states.speed + i,
                          states.steering + i};
  };
  float s_lo = p.s_init;
  float s_hi = p.s_init;
  for (int k = 1; k <= steps; ++k) {
    const SegmentWindow win = tracking_window(p, path.segments, s_lo, s_hi);
    const bool first = k == 1;
    const bool terminal = k == steps;
    const int at = k * stride;
    F s_min(kInf), s_max(-kInf);
    for (int i = 0; i < main_end; i += kW) {
      tracking_stage<A>(c, path, win, FullIo<A>{}, shifted_states(i), accel + i, steering_rate + i,
                        at, stride, first, terminal, scratch_s + i, shifted_out(i), s_min, s_max);
    }
    if (main_end < n) {
      const int i = main_end;
      tracking_stage<A>(c, path, win, TailIo<A>{n - i}, shifted_states(i), accel + i,
                        steering_rate + i, at, stride, first, terminal, scratch_s + i,
                        shifted_out(i), s_min, s_max);
    }
    s_lo = reduce_min<A>(s_min, kInf);
    s_hi = reduce_max<A>(s_max, -kInf);
  }
}

}  // namespace aimppi::kernels::detail
