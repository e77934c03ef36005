// SIMD mixture_risk, lanes over ego poses (the samples of one cluster at one
// step). Each mixture component is broadcast. With the disk table, lanes
// beyond the table's reach of the whole mixture are culled first (they get
// exactly 0) and the rest are evaluated packed (simd_mixture_risk); without
// it, or with a non-finite component, every lane goes through risk_batch
// (which, with the table, still skips the components beyond a batch's
// reach). The probability is evaluated from the rim offset
// t = (d - R) / sigma (kernels.hpp).
#pragma once

#include <cmath>
#include <type_traits>

#include "kernels/kernels.hpp"
#include "kernels/simd_common.hpp"
#include "kernels/simd_disk.hpp"

namespace aimppi::kernels::detail {

// The table's reach (m, between an ego and an agent circle centre): from it
// on the disk probability is the table's tail, exactly 0. With a margin for
// the rounding of d, t and q.
template <class A>
inline float table_reach(const RiskGeometry& g) {
  const double t_end = static_cast<double>(g.table_size - 1 - g.table_rim) / g.table_inv_step;
  return static_cast<float>((g.ego_radius + g.agent_radius + t_end * g.sigma) * 1.001 + 1e-3);
}

// table[j] and table[j + 1] for the lanes of j (p0, p1). On AVX2 and
// AVX-512 one 64-bit gather per four (eight) lanes fetches both entries
// (unaligned pairs): half the element loads of two float gathers, and
// xsimd 8's float gather there goes through a per-lane fallback (16 scalar
// loads and inserts on AVX-512). Other ISAs use xsimd's gather. The values
// are the table's, so every variant gives the same bits.
template <class A>
inline void gather_pair(const float* table, const xsimd::batch<std::int32_t, A>& j, Floats<A>* p0,
                        Floats<A>* p1) {
  if constexpr (std::is_base_of_v<xsimd::avx2, A> && !std::is_base_of_v<xsimd::avx512f, A>) {
    const __m256i idx = j;
    const auto* base = reinterpret_cast<const double*>(table);
    // The masked form with every lane on: GCC 12 warns that the unmasked
    // one reads an uninitialised source.
    const __m256d none = _mm256_setzero_pd();
    const __m256d all = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
    const __m256 lo =
        _mm256_castpd_ps(_mm256_mask_i32gather_pd(none, base, _mm256_castsi256_si128(idx), all, 4));
    const __m256 hi = _mm256_castpd_ps(
        _mm256_mask_i32gather_pd(none, base, _mm256_extracti128_si256(idx, 1), all, 4));
    // Within each 128-bit half: lanes (0, 1) of lo, then (4, 5) of hi, etc.;
    // the 64-bit permute puts the lanes back in order.
    const __m256 even = _mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(2, 0, 2, 0));
    const __m256 odd = _mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(3, 1, 3, 1));
    *p0 = _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(even), _MM_SHUFFLE(3, 1, 2, 0)));
    *p1 = _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(odd), _MM_SHUFFLE(3, 1, 2, 0)));
  } else if constexpr (std::is_base_of_v<xsimd::avx512f, A>) {
    const __m512i idx = j;
    const auto* base = reinterpret_cast<const double*>(table);
    const __m512d none = _mm512_setzero_pd();  // masked form: see the AVX2 case
    const __m512 lo = _mm512_castpd_ps(
        _mm512_mask_i32gather_pd(none, 0xff, _mm512_castsi512_si256(idx), base, 4));
    const __m512 hi = _mm512_castpd_ps(
        _mm512_mask_i32gather_pd(none, 0xff, _mm512_extracti64x4_epi64(idx, 1), base, 4));
    // lo holds (p0, p1) of lanes 0-7 interleaved, hi those of lanes 8-15.
    const __m512i even =
        _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
    *p0 = _mm512_permutex2var_ps(lo, even, hi);
    *p1 = _mm512_permutex2var_ps(lo, _mm512_add_epi32(even, _mm512_set1_epi32(1)), hi);
  } else {
    *p0 = Floats<A>::gather(table, j);
    *p1 = Floats<A>::gather(table + 1, j);
  }
}

// Linear interpolation in the geometry's disk table at the rim offset t
// (see RiskGeometry): lanes beyond the table give 0, lanes below it the
// first entry. The index is split into the rim's integer index plus floor(t
// * per_sigma), so its fraction keeps the precision of t.
template <class A>
inline Floats<A> table_lerp(const RiskGeometry& g, const Floats<A>& t) {
  using F = Floats<A>;
  using I = xsimd::batch<std::int32_t, A>;
  const F end(static_cast<float>(g.table_size - 1 - g.table_rim));
  const F q = t * F(g.table_inv_step);
  // q is clamped into [first entry, end]: below, j = 0 with f = 0 gives the
  // first entry; at or beyond the end, j = the last but one with f = 1
  // gives last + (0 - last) = +0 exactly, as the table's tail. A NaN lane
  // reads a valid entry and is given its NaN back at the end.
  const F first(-static_cast<float>(g.table_rim));  // the first entry's offset, in entries
  const F qc = xsimd::min(xsimd::max(q, first), end);
  const F fl = xsimd::min(xsimd::floor(qc), end - F(1.0f));
  const I j = xsimd::batch_cast<std::int32_t>(fl) + I(g.table_rim);
  const F f = qc - fl;
  F p0, p1;
  gather_pair<A>(g.table, j, &p0, &p1);
  return xsimd::select(xsimd::isnan(t), t, xsimd::fma(f, p1 - p0, p0));
}

// table_lerp, with no lookup at all when every lane is beyond the table.
template <class A>
inline Floats<A> table_batch(const RiskGeometry& g, const Floats<A>& t) {
  using F = Floats<A>;
  const F end(static_cast<float>(g.table_size - 1 - g.table_rim));
  if (!xsimd::any(t * F(g.table_inv_step) < end)) {
    return xsimd::select(xsimd::isnan(t), t, F(0.0f));
  }
  return table_lerp<A>(g, t);
}

// The ego's circle centres in each lane (m): fixed over a mixture's
// components, so formed once per batch.
template <class A>
struct EgoCircles {
  Floats<A> x[RiskGeometry::kMaxCircles], y[RiskGeometry::kMaxCircles];
};

template <class A>
inline EgoCircles<A> ego_circles(const RiskGeometry& g, const Floats<A>& x, const Floats<A>& y,
                                 const Floats<A>& c, const Floats<A>& s) {
  using F = Floats<A>;
  EgoCircles<A> ec;
  for (int e = 0; e < g.ego_circles; ++e) {
    ec.x[e] = x + F(g.ego_offsets[e]) * c;
    ec.y[e] = y + F(g.ego_offsets[e]) * s;
  }
  return ec;
}

template <class A, class Io>
inline void risk_batch(const RiskGeometry& g, const float* ex, const float* ey, const float* ec,
                       const float* es, const float* ax, const float* ay, const float* ac,
                       const float* as, const float* w, int hyps, float* p, float* survival,
                       const Io& io) {
  using F = Floats<A>;
  const F x = io.load(ex), y = io.load(ey), c = io.load(ec), s = io.load(es);
  const EgoCircles<A> circles = ego_circles<A>(g, x, y, c, s);
  const F* cx = circles.x;
  const F* cy = circles.y;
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
    const float reach = table_reach<A>(g);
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

// Ego poses within the table's reach of a mixture, compacted: the lanes of a
// block of kCullBlock samples whose ego circles come within reach of the box
// around every component's agent circles. The others would add exactly 0 to
// every component's term (p = 0, survival unchanged), so they are written
// directly and never evaluated.
inline constexpr int kCullBlock = 256;

// The agent circle centres of every component of a mixture ([circle][h],
// as risk_batch forms them), computed once per call for all its batches.
inline constexpr int kCullMaxHyps = 256;  // prediction.rollouts' bound
struct MixtureCircles {
  alignas(64) float x[RiskGeometry::kMaxCircles][kCullMaxHyps];
  alignas(64) float y[RiskGeometry::kMaxCircles][kCullMaxHyps];
};

// risk_batch for one packed batch of lanes already culled to the mixture's
// reach (aligned, full): every component is evaluated (one far from all
// these lanes adds exactly 0, as its test in risk_batch would have skipped
// it), from the precomputed centres. In two passes over chunks of
// components, the rim offsets first and then the table lookups: the
// lookup's chain (floor, convert, gather) is long, and short independent
// iterations let the core overlap many of them. Same operations, same
// order of the sum as risk_batch.
inline constexpr int kRimChunk = 32;

template <class A>
inline void near_batch(const RiskGeometry& g, const float* ex, const float* ey, const float* ec,
                       const float* es, const MixtureCircles& mc, const float* w, int hyps,
                       float* p, float* survival) {
  using F = Floats<A>;
  const EgoCircles<A> circles = ego_circles<A>(g, F::load_aligned(ex), F::load_aligned(ey),
                                               F::load_aligned(ec), F::load_aligned(es));
  const F* cx = circles.x;
  const F* cy = circles.y;
  const F inv_sigma(static_cast<float>(1.0 / g.sigma));
  const F r_pair(g.ego_radius + g.agent_radius);
  F acc(0.0f);
  F t[kRimChunk];
  for (int h0 = 0; h0 < hyps; h0 += kRimChunk) {
    const int len = hyps - h0 < kRimChunk ? hyps - h0 : kRimChunk;
    for (int k = 0; k < len; ++k) {
      const int h = h0 + k;
      F d2_min(INFINITY);
      for (int a = 0; a < g.agent_circles; ++a) {
        const F mx(mc.x[a][h]), my(mc.y[a][h]);
        for (int e = 0; e < g.ego_circles; ++e) {
          const F dx = mx - cx[e], dy = my - cy[e];
          d2_min = xsimd::min(dx * dx + dy * dy, d2_min);
        }
      }
      t[k] = (xsimd::sqrt(d2_min) - r_pair) * inv_sigma;
    }
    for (int k = 0; k < len; ++k) acc = xsimd::fma(F(w[h0 + k]), table_lerp<A>(g, t[k]), acc);
  }
  acc = xsimd::min(acc, F(1.0f));
  acc.store_aligned(p);
  (F::load_aligned(survival) * (F(1.0f) - acc)).store_aligned(survival);
}

struct CullBox {
  float x0, x1, y0, y1;  // m, the box around every agent circle centre of the mixture
};

// The box around the mixture's agent circle centres; false when a pose or a
// weight is not finite (then nothing is culled, so that it propagates as
// without culling).
template <class A>
inline bool mixture_box(const RiskGeometry& g, const float* ax, const float* ay, const float* ac,
                        const float* as, const float* w, int hyps, CullBox* box,
                        MixtureCircles* mc) {
  using F = Floats<A>;
  constexpr int kW = kLanes<A>;
  F nx(INFINITY), xx(-INFINITY), ny(INFINITY), xy(-INFINITY);
  auto finite = xsimd::isfinite(F(0.0f));
  for (int h = 0; h < hyps; h += kW) {
    // A tail repeats the last component: the box and the test are unchanged
    // (the circle arrays hold kCullMaxHyps, a multiple of the lanes).
    const int rem = hyps - h < kW ? hyps - h : kW;
    const TailIo<A> tail{rem};
    const bool full = rem == kW;
    const F x = full ? F::load_unaligned(ax + h) : tail.load(ax + h);
    const F y = full ? F::load_unaligned(ay + h) : tail.load(ay + h);
    const F c = full ? F::load_unaligned(ac + h) : tail.load(ac + h);
    const F s = full ? F::load_unaligned(as + h) : tail.load(as + h);
    finite = finite && xsimd::isfinite(full ? F::load_unaligned(w + h) : tail.load(w + h));
    for (int a = 0; a < g.agent_circles; ++a) {
      const F mx = x + F(g.agent_offsets[a]) * c, my = y + F(g.agent_offsets[a]) * s;
      mx.store_aligned(&mc->x[a][h]);
      my.store_aligned(&mc->y[a][h]);
      finite = finite && xsimd::isfinite(mx) && xsimd::isfinite(my);
      nx = xsimd::min(nx, mx);
      xx = xsimd::max(xx, mx);
      ny = xsimd::min(ny, my);
      xy = xsimd::max(xy, my);
    }
  }
  if (!xsimd::all(finite)) return false;
  *box = {reduce_min<A>(nx, INFINITY), reduce_max<A>(xx, -INFINITY), reduce_min<A>(ny, INFINITY),
          reduce_max<A>(xy, -INFINITY)};
  return true;
}

// The lanes of a mask as bits (lane l: bit l).
template <class A>
inline unsigned lane_bits(const xsimd::batch_bool<float, A>& m) {
  if constexpr (std::is_base_of_v<xsimd::avx512f, A>) {
    return static_cast<unsigned>(static_cast<__mmask16>(m));  // the mask register itself
  } else if constexpr (std::is_base_of_v<xsimd::avx, A>) {
    return static_cast<unsigned>(_mm256_movemask_ps(m));
  } else if constexpr (std::is_base_of_v<xsimd::sse2, A>) {
    return static_cast<unsigned>(_mm_movemask_ps(m));
  } else {
    alignas(64) float buf[kLanes<A>];
    xsimd::select(m, Floats<A>(1.0f), Floats<A>(0.0f)).store_aligned(buf);
    unsigned bits = 0;
    for (int l = 0; l < kLanes<A>; ++l) bits |= buf[l] != 0.0f ? 1u << l : 0u;
    return bits;
  }
}

// Lanes of one batch that must be evaluated: a lane is near when its ego
// circles' box comes within `reach` of the mixture's box, or when its pose
// is not finite. Returns the near lanes as bits (lane l: bit l).
template <class A, class Io>
inline unsigned near_lanes(const RiskGeometry& g, const CullBox& box, float reach2, const float* ex,
                           const float* ey, const float* ec, const float* es, const Io& io) {
  using F = Floats<A>;
  const F x = io.load(ex), y = io.load(ey), c = io.load(ec), s = io.load(es);
  const EgoCircles<A> circles = ego_circles<A>(g, x, y, c, s);
  F lx(INFINITY), hx(-INFINITY), ly(INFINITY), hy(-INFINITY);
  for (int e = 0; e < g.ego_circles; ++e) {
    lx = xsimd::min(lx, circles.x[e]);
    hx = xsimd::max(hx, circles.x[e]);
    ly = xsimd::min(ly, circles.y[e]);
    hy = xsimd::max(hy, circles.y[e]);
  }
  const F zero(0.0f);
  const F dx = xsimd::max(xsimd::max(F(box.x0) - hx, lx - F(box.x1)), zero);
  const F dy = xsimd::max(xsimd::max(F(box.y0) - hy, ly - F(box.y1)), zero);
  const auto finite =
      xsimd::isfinite(x) && xsimd::isfinite(y) && xsimd::isfinite(c) && xsimd::isfinite(s);
  return lane_bits<A>(!finite || (dx * dx + dy * dy < F(reach2)));
}

// One block of at most kCullBlock lanes: the near ones are packed, evaluated
// by near_batch, and written back; the others get p = 0.
template <class A>
void culled_block(const RiskGeometry& g, const CullBox& box, float reach2, const float* ex,
                  const float* ey, const float* ec, const float* es, int n,
                  const MixtureCircles& mc, const float* w, int hyps, float* p, float* survival) {
  constexpr int kW = kLanes<A>;
  alignas(64) float px[kCullBlock], py[kCullBlock], pc[kCullBlock], ps[kCullBlock];
  alignas(64) float pp[kCullBlock], pv[kCullBlock];
  int idx[kCullBlock];
  int m = 0;
  for (int i = 0; i < n; i += kW) {
    const int rem = n - i < kW ? n - i : kW;
    unsigned bits =
        rem == kW ? near_lanes<A>(g, box, reach2, ex + i, ey + i, ec + i, es + i, FullIo<A>{})
                  : near_lanes<A>(g, box, reach2, ex + i, ey + i, ec + i, es + i, TailIo<A>{rem});
    // Far lanes get p = 0 (their survival * (1 - 0) is unchanged); the near
    // ones are overwritten below.
    if (rem == kW) {
      Floats<A>(0.0f).store_unaligned(p + i);
    } else {
      bits &= (1u << rem) - 1u;
      for (int l = 0; l < rem; ++l) p[i + l] = 0.0f;
    }
    for (; bits != 0u; bits &= bits - 1u) idx[m++] = i + __builtin_ctz(bits);
  }
  for (int j = 0; j < m; ++j) {
    px[j] = ex[idx[j]];
    py[j] = ey[idx[j]];
    pc[j] = ec[idx[j]];
    ps[j] = es[idx[j]];
    pv[j] = survival[idx[j]];
  }
  // Padded to whole batches with copies of the last lane (kCullBlock is a
  // multiple of the lanes); the copies are evaluated and not written back.
  const int padded = m == 0 ? 0 : (m + kW - 1) / kW * kW;
  for (int j = m; j < padded; ++j) {
    px[j] = px[m - 1];
    py[j] = py[m - 1];
    pc[j] = pc[m - 1];
    ps[j] = ps[m - 1];
    pv[j] = pv[m - 1];
  }
  for (int j = 0; j < padded; j += kW) {
    near_batch<A>(g, px + j, py + j, pc + j, ps + j, mc, w, hyps, pp + j, pv + j);
  }
  for (int k = 0; k < m; ++k) {
    p[idx[k]] = pp[k];
    survival[idx[k]] = pv[k];
  }
}

template <class A>
void simd_mixture_risk(const RiskGeometry& g, const float* ex, const float* ey, const float* ec,
                       const float* es, int n, const float* ax, const float* ay, const float* ac,
                       const float* as, const float* w, int hyps, float* p, float* survival) {
  constexpr int kW = kLanes<A>;
  // With the table, lanes beyond its reach of the whole mixture are culled
  // first (each lane's result depends on its own pose alone, so the packed
  // evaluation gives every lane the bits it would get unpacked).
  CullBox box{};
  MixtureCircles mc;
  if (g.table != nullptr && hyps <= kCullMaxHyps &&
      mixture_box<A>(g, ax, ay, ac, as, w, hyps, &box, &mc)) {
    const float reach = table_reach<A>(g);
    for (int b = 0; b < n; b += kCullBlock) {
      const int len = n - b < kCullBlock ? n - b : kCullBlock;
      culled_block<A>(g, box, reach * reach, ex + b, ey + b, ec + b, es + b, len, mc, w, hyps,
                      p + b, survival + b);
    }
    return;
  }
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
