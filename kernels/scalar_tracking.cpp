// Scalar reference of tracking_cost, and the segment window all variants use.
#include <cmath>
#include <limits>

#include "kernels/scalar.hpp"
#include "kernels/window.hpp"

namespace aimppi::kernels::detail {
namespace {

// floor(v) as an integer, saturated (NaN and -inf to the low end) so that
// the clipping below never sees an out-of-range conversion.
long long floor_index(float v) {
  constexpr float kLimit = 1.0e9f;
  const float f = std::floor(v);
  if (!(f > -kLimit)) return -static_cast<long long>(kLimit);
  if (f > kLimit) return static_cast<long long>(kLimit);
  return static_cast<long long>(f);
}

}  // namespace

SegmentWindow tracking_window(const TrackingParams& p, int segments, float s_min, float s_max) {
  const long long first = floor_index(s_min / p.resolution) - p.window_back;
  const long long last = floor_index(s_max / p.resolution) + p.window_ahead + 1;
  long long lo = first < 0 ? 0 : first;
  if (lo > segments - 1) lo = segments - 1;
  long long hi = last > segments ? segments : last;
  if (hi < lo + 1) hi = lo + 1;
  return {static_cast<int>(lo), static_cast<int>(hi)};
}

void scalar_tracking_cost(const TrackingParams& p, const PathView& path, ConstStateRows states,
                          const float* accel, const float* steering_rate, int n, int steps,
                          int stride, float* scratch_s, CostRows out) {
  for (int i = 0; i < n; ++i) {
    out.tracking[i] = 0.0f;
    out.speed[i] = 0.0f;
    out.effort[i] = 0.0f;
    out.terminal[i] = 0.0f;
  }
  if (n <= 0 || path.segments <= 0) return;
  // Step-major: the window of step k depends on every sample's arc length at
  // step k - 1. min/max ignore NaN (a NaN never compares less).
  float s_min = p.s_init;
  float s_max = p.s_init;
  for (int k = 1; k <= steps; ++k) {
    const SegmentWindow win = tracking_window(p, path.segments, s_min, s_max);
    float next_min = std::numeric_limits<float>::infinity();
    float next_max = -std::numeric_limits<float>::infinity();
    for (int i = 0; i < n; ++i) {
      const int at = k * stride + i;
      const int control = at - stride;  // control row k - 1 leads to state row k
      const NearestPoint q = nearest_on_path(path, win.lo, win.hi, states.x[at], states.y[at]);
      scratch_s[i] = q.s;
      if (q.s < next_min) next_min = q.s;
      if (q.s > next_max) next_max = q.s;

      const float heading = states.heading[at];
      const float misalign = 1.0f - (std::cos(heading) * q.ux + std::sin(heading) * q.uy);
      const float speed_error = states.speed[at] - p.target_speed;
      const float speed_error2 = speed_error * speed_error;
      const float a = accel[control];
      const float r = steering_rate[control];
      const float a_prev = k == 1 ? p.prev_accel : accel[control - stride];
      const float r_prev = k == 1 ? p.prev_steering_rate : steering_rate[control - stride];
      const float delta = states.steering[at];
      const float da = a - a_prev;
      const float dr = r - r_prev;

      out.tracking[i] += p.w_lateral * q.d2 + p.w_heading * misalign;
      out.speed[i] += p.w_speed * speed_error2;
      out.effort[i] += p.w_accel * (a * a) + p.w_steering_rate * (r * r) +
                       p.w_steering * (delta * delta) + p.w_accel_change * (da * da) +
                       p.w_steering_rate_change * (dr * dr);
      if (k == steps) {
        out.terminal[i] = p.w_terminal_lateral * q.d2 + p.w_terminal_heading * misalign +
                          p.w_terminal_speed * speed_error2;
      }
    }
    s_min = next_min;
    s_max = next_max;
  }
}

}  // namespace aimppi::kernels::detail
