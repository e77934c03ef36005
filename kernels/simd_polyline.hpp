// SIMD nearest-point search on a polyline, lanes over query points. The
// segment data is the same for every lane and is broadcast; the loop has no
// per-lane branches (the running best is kept with min and selects). Same
// operation order as nearest_on_path in scalar.hpp, so results are
// bit-identical.
#pragma once

#include "kernels/kernels.hpp"
#include "kernels/simd_common.hpp"

namespace aimppi::kernels::detail {

template <class A>
struct NearestLanes {
  Floats<A> d2, ux, uy, s;
};

// The running minimum d2 is a min (minps semantics, d2 < best ? d2 : best,
// the scalar rule) rather than a select, which shortens the loop-carried
// dependency; the other fields are selected by the compare with the previous
// best, off that chain.
template <class A>
inline NearestLanes<A> nearest_on_path(const PathView& path, int lo, int hi, const Floats<A>& x,
                                       const Floats<A>& y) {
  using F = Floats<A>;
  const F zero(0.0f);
  // Distance to segment j (broadcast ux, uy) and the clamped projection t.
  auto to_segment = [&](int j, const F& ux, const F& uy, F& d2, F& t) {
    const F dx = x - F(path.px[j]);
    const F dy = y - F(path.py[j]);
    t = clamp<A>(dx * ux + dy * uy, zero, F(path.len[j]));
    const F ex = dx - t * ux;
    const F ey = dy - t * uy;
    d2 = ex * ex + ey * ey;
  };
  NearestLanes<A> best;
  {  // segment lo seeds the search, so a NaN point reports segment lo
    const F ux(path.ux[lo]), uy(path.uy[lo]);
    F d2, t;
    to_segment(lo, ux, uy, d2, t);
    best = {d2, ux, uy, F(path.s0[lo]) + t};
  }
  for (int j = lo + 1; j < hi; ++j) {
    const F ux(path.ux[j]), uy(path.uy[j]);
    F d2, t;
    to_segment(j, ux, uy, d2, t);
    const auto closer = d2 < best.d2;  // strict: ties keep the lower j
    best.d2 = xsimd::min(d2, best.d2);
    best.ux = xsimd::select(closer, ux, best.ux);
    best.uy = xsimd::select(closer, uy, best.uy);
    best.s = xsimd::select(closer, F(path.s0[j]) + t, best.s);
  }
  return best;
}

template <class A, class Io>
inline void polyline_block(const PathView& path, int lo, int hi, const Io& io, const float* x,
                           const float* y, float* d2, float* ux, float* uy, float* s) {
  const NearestLanes<A> q = nearest_on_path<A>(path, lo, hi, io.load(x), io.load(y));
  io.store(d2, q.d2);
  io.store(ux, q.ux);
  io.store(uy, q.uy);
  io.store(s, q.s);
}

template <class A>
void simd_polyline_distance(const PathView& path, int lo, int hi, const float* x, const float* y,
                            int n, float* d2, float* ux, float* uy, float* s) {
  constexpr int kW = kLanes<A>;
  int i = 0;
  for (; i + kW <= n; i += kW) {
    polyline_block<A>(path, lo, hi, FullIo<A>{}, x + i, y + i, d2 + i, ux + i, uy + i, s + i);
  }
  if (i < n) {
    polyline_block<A>(path, lo, hi, TailIo<A>{n - i}, x + i, y + i, d2 + i, ux + i, uy + i, s + i);
  }
}

}  // namespace aimppi::kernels::detail
