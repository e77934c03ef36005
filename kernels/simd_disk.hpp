// SIMD disk_probability, lanes over independent (a, b) pairs. Same
// quadrature and Chebyshev fits as scalar_disk.cpp, in float. A batch whose
// lanes all lie beyond the integration window (P = 0: the common case of an
// agent far from the ego) costs a comparison; the two Chebyshev regions of
// S(t) are evaluated only when some lane needs them.
#pragma once

#include "kernels/disk_tables.hpp"
#include "kernels/kernels.hpp"
#include "kernels/simd_common.hpp"

namespace aimppi::kernels::detail {

template <class A, int N>
inline Floats<A> clenshaw_batch(const float (&c)[N], const Floats<A>& x) {
  using F = Floats<A>;
  F b1(0.0f), b2(0.0f);
  const F two_x = x + x;
  for (int k = N - 1; k >= 1; --k) {
    const F b0 = xsimd::fms(two_x, b1, b2) + F(c[k]);
    b2 = b1;
    b1 = b0;
  }
  return xsimd::fms(x, b1, b2) + F(c[0]);
}

// P from a >= 0 and the gap b - a (units of sigma): the window's upper end
// is the gap itself, so a gap formed without cancellation (from R - d, see
// RiskGeometry) keeps its precision at any a.
template <class A>
inline Floats<A> disk_gap_batch(const Floats<A>& a, const Floats<A>& gap) {
  using F = Floats<A>;
  const auto nan = xsimd::isnan(a) | xsimd::isnan(gap);
  // The window in u = x - a: computing u directly (not x - a at x ~ 100)
  // keeps the Gaussian factor exact to float precision for large a.
  const F half_width(kDiskHalfWidth);
  const F lo = xsimd::max(-half_width, -a);
  const F hi = xsimd::min(gap, half_width);
  const auto live = (hi > lo) & !nan;
  const F dead = xsimd::select(nan, a + gap, F(0.0f));
  if (!xsimd::any(live)) return dead;
  const F half = F(0.5f) * (hi - lo), mid = F(0.5f) * (hi + lo);
  F sum(0.0f);
  for (int j = 0; j < kDiskNodes; ++j) {
    const F u = xsimd::fma(half, F(kDiskGlNodes[j]), mid);
    const F x = a + u;
    const F g = xsimd::exp(F(-0.5f) * u * u);
    const F t = a * x;
    const auto low = t <= F(8.0f);
    F s;
    if (xsimd::all(low)) {
      s = clenshaw_batch<A>(kScaledI0Low, xsimd::fms(t, F(0.25f), F(1.0f)));
    } else {
      const F tt = xsimd::max(t, F(8.0f));  // keeps 16/t finite in low lanes
      const F high = clenshaw_batch<A>(kScaledI0High, F(16.0f) / tt - F(1.0f)) / xsimd::sqrt(tt);
      s = xsimd::any(low)
              ? xsimd::select(
                    low, clenshaw_batch<A>(kScaledI0Low, xsimd::fms(t, F(0.25f), F(1.0f))), high)
              : high;
    }
    sum = xsimd::fma(F(kDiskGlWeights[j]) * x * g, s, sum);
  }
  const F p = clamp<A>(half * sum, F(0.0f), F(1.0f));
  return xsimd::select(live, p, dead);
}

template <class A>
inline Floats<A> disk_batch(Floats<A> a, const Floats<A>& b) {
  a = xsimd::abs(a);
  // b - a is exact in float where it matters (Sterbenz: a, b within 2x).
  return disk_gap_batch<A>(a, b - a);
}

template <class A>
void simd_disk_probability(const float* a, const float* b, int n, float* p) {
  constexpr int kW = kLanes<A>;
  int i = 0;
  for (; i + kW <= n; i += kW) {
    disk_batch<A>(Floats<A>::load_unaligned(a + i), Floats<A>::load_unaligned(b + i))
        .store_unaligned(p + i);
  }
  if (i < n) {
    const int rem = n - i;
    store_partial<A>(
        p + i, disk_batch<A>(load_partial<A>(a + i, rem, 0.0f), load_partial<A>(b + i, rem, 0.0f)),
        rem);
  }
}

}  // namespace aimppi::kernels::detail
