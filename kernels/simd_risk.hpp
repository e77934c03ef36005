// SIMD mixture_risk, lanes over ego poses (the samples of one cluster at one
// step). Each mixture component is broadcast; a component far from every
// lane (beyond the disk kernel's window) costs only the distance test, and
// with the disk table one beyond the table's reach from the box around the
// batch's ego circles is skipped (it would add exactly 0). The probability
// is evaluated from the rim offset t = (d - R) / sigma (kernels.hpp).
#pragma once

#include <cmath>

#include "kernels/kernels.hpp"
#include "kernels/simd_common.hpp"
#include "kernels/simd_disk.hpp"

namespace aimppi::kernels::detail {

// Linear interpolation in the geometry's disk table at the rim offset t
// (see RiskGeometry): lanes beyond the table give 0, lanes below it the
// first entry. The index is split into the rim's integer index plus floor(t
// * per_sigma), so its fraction keeps the precision of t.
template <class A>
inline Floats<A> table_batch(const RiskGeometry& g, const Floats<A>& t) {
  using F = Floats<A>;
  using I = xsimd::batch<std::int32_t, A>;
  const F end(static_cast<float>(g.table_size - 1 - g.table_rim));
  const F q = t * F(g.table_inv_step);
  const auto inside = q < end;  // false for NaN too
  const F outside = xsimd::select(xsimd::isnan(t), t, F(0.0f));
  if (!xsimd::any(inside)) return outside;
  const F qc = xsimd::select(inside, q, F(0.0f));
  const F fl = xsimd::floor(qc);
  const F first(-static_cast<float>(g.table_rim));  // the first entry's offset, in entries
  const auto below = fl < first;
  const I j = xsimd::batch_cast<std::int32_t>(xsimd::select(below, first, fl)) + I(g.table_rim);
  const F f = xsimd::select(below, F(0.0f), qc - fl);
  const F p0 = F::gather(g.table, j);
  const F p1 = F::gather(g.table + 1, j);
  const F p = xsimd::fma(f, p1 - p0, p0);
  return xsimd::select(inside, p, outside);
}

template <class A, class Io>
inline void risk_batch(const RiskGeometry& g, const float* ex, const float* ey, const float* ec,
                       const float* es, const float* ax, const float* ay, const float* ac,
                       const float* as, const float* w, int hyps, float* p, float* survival,
                       const Io& io) {
  using F = Floats<A>;
  const F x = io.load(ex), y = io.load(ey), c = io.load(ec), s = io.load(es);
  // Ego circle centres are fixed over the components.
  F cx[RiskGeometry::kMaxCircles], cy[RiskGeometry::kMaxCircles];
  for (int e = 0; e < g.ego_circles; ++e) {
    cx[e] = x + F(g.ego_offsets[e]) * c;
    cy[e] = y + F(g.ego_offsets[e]) * s;
  }
  const F inv_sigma(static_cast<float>(1.0 / g.sigma));
  const F r_pair(g.ego_radius + g.agent_radius);
  // With the table, a component whose agent circles are all beyond the
  // table's reach from the box around this batch's ego circle centres adds
  // exactly 0 (the table's tail) to every lane: it is skipped. The reach
  // carries a margin for rounding; a non-finite pose or weight disables the
  // skip so that it propagates as without it.
  bool skip_far = g.table != nullptr;
  float bx0 = 0, bx1 = 0, by0 = 0, by1 = 0, reach2 = 0;
  if (skip_far) {
    F nx(INFINITY), xx(-INFINITY), ny(INFINITY), xy(-INFINITY);
    for (int e = 0; e < g.ego_circles; ++e) {
      nx = xsimd::min(nx, cx[e]);
      xx = xsimd::max(xx, cx[e]);
      ny = xsimd::min(ny, cy[e]);
      xy = xsimd::max(xy, cy[e]);
    }
    skip_far = xsimd::all(xsimd::isfinite(x) && xsimd::isfinite(y) && xsimd::isfinite(c) &&
                          xsimd::isfinite(s));
    bx0 = reduce_min<A>(nx, INFINITY);
    bx1 = reduce_max<A>(xx, -INFINITY);
    by0 = reduce_min<A>(ny, INFINITY);
    by1 = reduce_max<A>(xy, -INFINITY);
    const double t_end = static_cast<double>(g.table_size - 1 - g.table_rim) / g.table_inv_step;
    const float reach =
        static_cast<float>((g.ego_radius + g.agent_radius + t_end * g.sigma) * 1.001 +
                           1e-3);  // m, between circle centres
    reach2 = reach * reach;
  }
  F acc(0.0f);
  for (int h = 0; h < hyps; ++h) {
    if (skip_far && std::isfinite(w[h])) {
      bool far = true;
      for (int a = 0; a < g.agent_circles && far; ++a) {
        const float mx = ax[h] + g.agent_offsets[a] * ac[h];
        const float my = ay[h] + g.agent_offsets[a] * as[h];
        const float dx = mx < bx0 ? bx0 - mx : (mx > bx1 ? mx - bx1 : 0.0f);
        const float dy = my < by0 ? by0 - my : (my > by1 ? my - by1 : 0.0f);
        far = std::isfinite(mx) && std::isfinite(my) && dx * dx + dy * dy >= reach2;
      }
      if (far) continue;
    }
    F d2_min(INFINITY);
    for (int a = 0; a < g.agent_circles; ++a) {
      const F mx(ax[h] + g.agent_offsets[a] * ac[h]);
      const F my(ay[h] + g.agent_offsets[a] * as[h]);
      for (int e = 0; e < g.ego_circles; ++e) {
        const F dx = mx - cx[e], dy = my - cy[e];
        d2_min = xsimd::min(dx * dx + dy * dy, d2_min);
      }
    }
    // The rim offset from d - R (exact in float near the rim), not a - b.
    const F d = xsimd::sqrt(d2_min);
    const F t = (d - r_pair) * inv_sigma;
    acc = xsimd::fma(
        F(w[h]), g.table != nullptr ? table_batch<A>(g, t) : disk_gap_batch<A>(d * inv_sigma, -t),
        acc);
  }
  acc = xsimd::min(acc, F(1.0f));
  io.store(p, acc);
  io.store(survival, io.load(survival) * (F(1.0f) - acc));
}

template <class A>
void simd_mixture_risk(const RiskGeometry& g, const float* ex, const float* ey, const float* ec,
                       const float* es, int n, const float* ax, const float* ay, const float* ac,
                       const float* as, const float* w, int hyps, float* p, float* survival) {
  constexpr int kW = kLanes<A>;
  int i = 0;
  for (; i + kW <= n; i += kW) {
    risk_batch<A>(g, ex + i, ey + i, ec + i, es + i, ax, ay, ac, as, w, hyps, p + i, survival + i,
                  FullIo<A>{});
  }
  if (i < n) {
    risk_batch<A>(g, ex + i, ey + i, ec + i, es + i, ax, ay, ac, as, w, hyps, p + i, survival + i,
                  TailIo<A>{n - i});
  }
}

}  // namespace aimppi::kernels::detail
