// SIMD importance_weights and weighted_sum, lanes over samples.
//
// importance_weights sums with per-lane Kahan compensation and combines the
// lanes in double, so eta and the ESS agree with the double-precision scalar
// reference to a few ulps whatever the sample count. Tails are padded with
// values that contribute nothing (+inf cost, zero weight).
#pragma once

#include <limits>

#include "kernels/kernels.hpp"
#include "kernels/simd_common.hpp"

namespace aimppi::kernels::detail {

template <class A>
struct KahanLanes {
  Floats<A> sum = Floats<A>(0.0f);  // not {0.0f}: that is the lane-list constructor
  Floats<A> compensation = Floats<A>(0.0f);
  void add(const Floats<A>& v) {
    const Floats<A> y = v - compensation;
    const Floats<A> t = sum + y;
    compensation = (t - sum) - y;
    sum = t;
  }
  double total() const {
    alignas(64) float s[kLanes<A>], c[kLanes<A>];
    sum.store_aligned(s);
    compensation.store_aligned(c);
    double total = 0.0;
    for (int l = 0; l < kLanes<A>; ++l) total += static_cast<double>(s[l]) - c[l];
    return total;
  }
};

template <class A>
WeightsSummary simd_importance_weights(const float* cost, int n, float temperature, float* w) {
  using F = Floats<A>;
  constexpr int kW = kLanes<A>;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  int main_end = 0;
  while (main_end + kW <= n) main_end += kW;
  const int rem = n - main_end;
  auto cost_at = [&](int i) {
    return i < main_end ? F::load_unaligned(cost + i) : load_partial<A>(cost + i, rem, kInf);
  };

  F rho_lanes(kInf);
  for (int i = 0; i < n; i += kW) {
    const F c = cost_at(i);
    rho_lanes = xsimd::select(xsimd::isfinite(c) & (c < rho_lanes), c, rho_lanes);
  }
  const float rho = reduce_min<A>(rho_lanes, kInf);
  if (!(rho < kInf)) {
    // No finite cost: uniform weights, rho = +inf, eta = 0, ess = n.
    for (int i = 0; i < n; ++i) w[i] = 1.0f / static_cast<float>(n);
    return {kInf, 0.0f, static_cast<float>(n)};
  }

  const F rho_b(rho);
  const F temp(temperature);
  const F zero(0.0f);
  KahanLanes<A> eta_sum;
  for (int i = 0; i < n; i += kW) {
    const F c = cost_at(i);
    const F e = xsimd::select(xsimd::isfinite(c), xsimd::exp((rho_b - c) / temp), zero);
    eta_sum.add(e);
    if (i < main_end) {
      e.store_unaligned(w + i);
    } else {
      store_partial<A>(w + i, e, rem);
    }
  }
  const float eta = static_cast<float>(eta_sum.total());
  const F inv_eta(1.0f / eta);
  KahanLanes<A> w2_sum;
  for (int i = 0; i < n; i += kW) {
    if (i < main_end) {
      const F wi = F::load_unaligned(w + i) * inv_eta;
      wi.store_unaligned(w + i);
      w2_sum.add(wi * wi);
    } else {
      const F wi = load_partial<A>(w + i, rem, 0.0f) * inv_eta;
      store_partial<A>(w + i, wi, rem);
      w2_sum.add(wi * wi);
    }
  }
  return {rho, eta, static_cast<float>(1.0 / w2_sum.total())};
}

template <class A>
void simd_weighted_sum(const float* w, const float* rows, int n, int row_count, int stride,
                       float* out) {
  using F = Floats<A>;
  constexpr int kW = kLanes<A>;
  for (int r = 0; r < row_count; ++r) {
    const float* row = rows + static_cast<long long>(r) * stride;
    // Two accumulators hide the FMA latency.
    F acc0(0.0f), acc1(0.0f);
    int i = 0;
    for (; i + 2 * kW <= n; i += 2 * kW) {
      acc0 = xsimd::fma(F::load_unaligned(w + i), F::load_unaligned(row + i), acc0);
      acc1 = xsimd::fma(F::load_unaligned(w + i + kW), F::load_unaligned(row + i + kW), acc1);
    }
    if (i + kW <= n) {
      acc0 = xsimd::fma(F::load_unaligned(w + i), F::load_unaligned(row + i), acc0);
      i += kW;
    }
    if (i < n) {
      // Zero weights in the padding: the padded row values do not count.
      acc1 = xsimd::fma(load_partial<A>(w + i, n - i, 0.0f), load_partial<A>(row + i, n - i, 0.0f),
                        acc1);
    }
    out[r] = xsimd::hadd(acc0 + acc1);
  }
}

}  // namespace aimppi::kernels::detail
