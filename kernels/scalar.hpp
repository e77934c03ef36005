// Scalar reference kernels (private to aimppi_kernels).
//
// These define the results the SIMD variants are tested against. The order of
// float operations here is mirrored in the simd_*.hpp templates so that every
// result not involving a transcendental function (clamped speeds and steering,
// effective controls, polyline distances, arc lengths, hence the tracking
// window) is bit-identical across variants; the library is compiled with
// -ffp-contract=off so the compiler cannot fuse some of them into FMAs.
#pragma once

#include <cstdint>

#include "kernels/kernels.hpp"

namespace aimppi::kernels::detail {

// max/min with the semantics of x86 maxps/minps, which the SIMD variants
// use: when either operand is NaN the second one is returned. So a NaN
// control clamps to the lower bound in every variant.
inline float max_ps(float a, float b) {
  return a > b ? a : b;
}
inline float min_ps(float a, float b) {
  return a < b ? a : b;
}
inline float clamp_ps(float v, float lo, float hi) {
  return min_ps(max_ps(v, lo), hi);
}

// Nearest point of (x, y) on segments [lo, hi) of `path`, lo < hi.
struct NearestPoint {
  float d2;  // m^2
  float ux, uy;
  float s;  // m
};
inline NearestPoint nearest_on_path(const PathView& path, int lo, int hi, float x, float y) {
  NearestPoint best{};
  for (int j = lo; j < hi; ++j) {
    const float dx = x - path.px[j];
    const float dy = y - path.py[j];
    const float t = clamp_ps(dx * path.ux[j] + dy * path.uy[j], 0.0f, path.len[j]);
    const float ex = dx - t * path.ux[j];
    const float ey = dy - t * path.uy[j];
    const float d2 = ex * ex + ey * ey;
    // Strict '<' keeps the lowest j on ties; j == lo seeds the search so a
    // NaN point still reports segment lo.
    if (j == lo || d2 < best.d2) best = {d2, path.ux[j], path.uy[j], path.s0[j] + t};
  }
  return best;
}

void scalar_gaussian_noise(std::uint64_t seed, std::uint64_t cycle, std::uint32_t step,
                           std::uint32_t first_sample, int n, float* z0, float* z1,
                           std::uint32_t* bits0, std::uint32_t* bits1);
void scalar_rollout(const BicycleParams& p, const float init[5], float* accel, float* steering_rate,
                    StateRows states, int n, int steps, int stride);
void scalar_polyline_distance(const PathView& path, int lo, int hi, const float* x, const float* y,
                              int n, float* d2, float* ux, float* uy, float* s);
void scalar_tracking_cost(const TrackingParams& p, const PathView& path, ConstStateRows states,
                          const float* accel, const float* steering_rate, int n, int steps,
                          int stride, float* scratch_s, CostRows out);
WeightsSummary scalar_importance_weights(const float* cost, int n, float temperature, float* w);
void scalar_disk_probability(const float* a, const float* b, int n, float* p);
void scalar_mixture_risk(const RiskGeometry& g, const float* ex, const float* ey, const float* ec,
                         const float* es, int n, const float* ax, const float* ay, const float* ac,
                         const float* as, const float* w, int hyps, float* p, float* survival);
// The scalar disk probability in double (scalar_disk.cpp), for tests.
double disk_probability_reference(double a, double b);
// The same from a and the gap b - a (units of sigma), for a gap formed
// without cancellation; a >= 0 (negative a is taken as |a|).
double disk_probability_gap(double a, double gap);
// Linear interpolation in g.table at the rim offset t = a - b (units of
// sigma, float as the SIMD variants compute it); 0 beyond the table, the
// first entry below it, NaN for NaN.
double disk_table_lookup(const RiskGeometry& g, float t);
void scalar_weighted_sum(const float* w, const float* rows, int n, int row_count, int stride,
                         float* out);

}  // namespace aimppi::kernels::detail
