// The dense kernels of the token choice: squared distances and the
// nearest map segments, and the top-K sampling of the next token from the
// logits (select). Part of dense_impl.hpp, which includes it once per
// dense_<isa>.cpp after its own kernels; the same internal linkage, so the
// per-ISA copies never meet at link time.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#if defined(__AVX2__) || defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "engine/dense.hpp"
#include "engine/nearest_insert.hpp"

namespace aimppi::engine {
namespace {

void squared_distance_impl(const float* px, const float* py, int n, float x, float y, float* out) {
#pragma omp simd
  for (int i = 0; i < n; ++i) out[i] = (px[i] - x) * (px[i] - x) + (py[i] - y) * (py[i] - y);
}

// Bit k set when v[k] <= thr, for a block of up to 16 values.
inline unsigned le_mask(const float* v, int nb, float thr) {
  unsigned mask = 0;
  if (nb == 16) {
#pragma omp simd reduction(| : mask)
    for (int k = 0; k < 16; ++k) mask |= (v[k] <= thr ? 1u : 0u) << k;
  } else {
    for (int k = 0; k < nb; ++k) mask |= (v[k] <= thr ? 1u : 0u) << k;
  }
  return mask;
}

// Bit k set when v[k] >= thr.
inline unsigned ge_mask(const float* v, int nb, float thr) {
  unsigned mask = 0;
  if (nb == 16) {
#pragma omp simd reduction(| : mask)
    for (int k = 0; k < 16; ++k) mask |= (v[k] >= thr ? 1u : 0u) << k;
  } else {
    for (int k = 0; k < nb; ++k) mask |= (v[k] >= thr ? 1u : 0u) << k;
  }
  return mask;
}

#if defined(__AVX512F__)
constexpr int kRankCap = 64;

// Top-K (K <= 16) of l[0, V) among the values >= lower, by value descending
// and index ascending, with no data-dependent branch in the ranking. The K-th largest of
// the 16 residue-class maxima (lane r: the maximum of l[j], j = r mod 16)
// bounds the top-K from below (K of those maxima are distinct elements at
// least as large); the values >= max(bound, lower) are compressed, in index
// order, into a candidate list and each one's place in the order is counted
// against the others; places below K are scattered to val/idx. The same
// result as an insertion sort. Returns the count kept (min(K, candidates)),
// or -1 for the caller to fall back: a NaN in l, or more than kRankCap
// candidates (many equal values).
inline int ranked_topk16(const float* l, int V, int K, float lower, float* val, std::int32_t* idx) {
  alignas(64) float cv[kRankCap];
  alignas(64) std::int32_t ci[kRankCap];
  const __m512 ninf = _mm512_set1_ps(-__builtin_inff());
  const __m512i ones = _mm512_set1_epi32(1);
  const __m512i lane = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
  __m512 mx = ninf;
  __mmask16 nan = 0;
  for (int j = 0; j < V; j += 16) {
    const int nb = V - j < 16 ? V - j : 16;
    const __mmask16 valid = static_cast<__mmask16>(nb == 16 ? 0xffffu : (1u << nb) - 1u);
    const __m512 x = _mm512_mask_loadu_ps(ninf, valid, l + j);
    nan |= _mm512_cmp_ps_mask(x, x, _CMP_UNORD_Q);
    mx = _mm512_max_ps(mx, x);
  }
  if (nan != 0) return -1;
  // The K-th largest lane maximum: max{m_r : #{s : m_s >= m_r} >= K}.
  alignas(64) float m[16];
  _mm512_store_ps(m, mx);
  __m512i cnt = _mm512_setzero_si512();
  for (int r = 0; r < 16; ++r) {
    cnt = _mm512_mask_add_epi32(cnt, _mm512_cmp_ps_mask(_mm512_set1_ps(m[r]), mx, _CMP_GE_OQ), cnt,
                                ones);
  }
  const __mmask16 enough = _mm512_cmp_epi32_mask(cnt, _mm512_set1_epi32(K), _MM_CMPINT_NLT);
  float floor_v = _mm512_mask_reduce_max_ps(enough, mx);
  if (!(lower <= floor_v)) floor_v = lower;  // a NaN lower bound selects nothing
  const __m512 fv = _mm512_set1_ps(floor_v);
  int c = 0;
  for (int j = 0; j < V; j += 16) {
    const int nb = V - j < 16 ? V - j : 16;
    const __mmask16 valid = static_cast<__mmask16>(nb == 16 ? 0xffffu : (1u << nb) - 1u);
    const __m512 x = _mm512_maskz_loadu_ps(valid, l + j);
    const __mmask16 k = valid & _mm512_cmp_ps_mask(x, fv, _CMP_GE_OQ);
    const int add = __builtin_popcount(k);
    if (c + add > kRankCap) return -1;
    _mm512_mask_compressstoreu_ps(cv + c, k, x);
    _mm512_mask_compressstoreu_epi32(ci + c, k, _mm512_add_epi32(lane, _mm512_set1_epi32(j)));
    c += add;
  }
  // Place of candidate p: #{q : v_q > v_p or (v_q == v_p and q < p)}
  // (candidates are in increasing index), a permutation of 0..c-1.
  for (int r0 = 0; r0 < c; r0 += 16) {
    const int nr = c - r0 < 16 ? c - r0 : 16;
    const __mmask16 valid = static_cast<__mmask16>(nr == 16 ? 0xffffu : (1u << nr) - 1u);
    const __m512 vr = _mm512_maskz_loadu_ps(valid, cv + r0);
    const __m512i pos = _mm512_add_epi32(lane, _mm512_set1_epi32(r0));
    __m512i place = _mm512_setzero_si512();
    for (int q = 0; q < c; ++q) {
      const __m512 vq = _mm512_set1_ps(cv[q]);
      const __mmask16 before = _mm512_cmp_ps_mask(vq, vr, _CMP_GT_OQ) |
                               (_mm512_cmp_ps_mask(vq, vr, _CMP_EQ_OQ) &
                                _mm512_cmp_epi32_mask(_mm512_set1_epi32(q), pos, _MM_CMPINT_LT));
      place = _mm512_mask_add_epi32(place, before, place, ones);
    }
    const __mmask16 keep =
        valid & _mm512_cmp_epi32_mask(place, _mm512_set1_epi32(K), _MM_CMPINT_LT);
    _mm512_mask_i32scatter_ps(val, keep, place, vr, 4);
    _mm512_mask_i32scatter_epi32(idx, keep, place, _mm512_maskz_loadu_epi32(valid, ci + r0), 4);
  }
  return c < K ? c : K;
}
#endif

int nearest_impl(const float* px, const float* py, int n, float x, float y, float r2, int cap,
                 float* dist, float* best_d, std::int32_t* best_i) {
  if (cap <= 0) return 0;
  squared_distance_impl(px, py, n, x, y, dist);
#if defined(__AVX512F__)
  // The cap largest negated distances >= -r2 are the cap nearest within the
  // radius (ties: lower index).
  if (cap <= 16 && n >= 16) {
    for (int i = 0; i < n; ++i) dist[i] = -dist[i];
    const int c = ranked_topk16(dist, n, cap, -r2, best_d, best_i);
    for (int i = 0; i < n; ++i) dist[i] = -dist[i];
    if (c >= 0) {
      for (int k = 0; k < c; ++k) best_d[k] = -best_d[k];
      return c;
    }
  }
#endif
  int cnt = 0;
  for (int b0 = 0; b0 < n; b0 += 16) {
    const int nb = n - b0 < 16 ? n - b0 : 16;
    // Candidates: within the radius and, once full, strictly nearer than the
    // current last (equal distances keep the lower index already held).
    unsigned mask = le_mask(dist + b0, nb, cnt == cap ? best_d[cap - 1] : r2);
    while (mask != 0) {
      const int k = __builtin_ctz(mask);
      mask &= mask - 1;
      cnt = insert_nearest(dist[b0 + k], b0 + k, cnt, cap, best_d, best_i);
    }
  }
  return cnt;
}

inline float block_max16(const float* v) {
#if defined(__AVX512F__)
  return _mm512_reduce_max_ps(_mm512_loadu_ps(v));
#else
  float m[4] = {v[0], v[1], v[2], v[3]};
  for (int k = 4; k < 16; k += 4) {
    for (int j = 0; j < 4; ++j) m[j] = v[k + j] > m[j] ? v[k + j] : m[j];
  }
  const float a = m[0] > m[1] ? m[0] : m[1], b = m[2] > m[3] ? m[2] : m[3];
  return a > b ? a : b;
#endif
}

inline float block_max(const float* v, int n) {
  return Eigen::Map<const Eigen::ArrayXf>(v, n).maxCoeff();
}

void select_impl(const SelectArgs& a) {
  constexpr int kBlock = 16;
  const int V = a.vocab;
  const bool full = a.greedy || a.top_k <= 0 || a.top_k >= V;
  const int K = full ? V : a.top_k;
  float* val = a.scratch;                          // [K] top values, descending
  std::int32_t* idx = a.index_scratch;             // [K]
  float* w = a.scratch + 2 * (full ? 0 : K) + 16;  // [V] weights (full vocabulary)
  for (int i = 0; i < a.n; ++i) {
    if (a.active != nullptr && a.active[i] == 0) continue;
    const float* l = a.logits + static_cast<long>(i) * a.ld;
    int token = 0;
    float ll = 0.0f;
    if (full) {
      const float mx = block_max(l, V);
      int arg = 0;
      while (l[arg] != mx) ++arg;  // first index of the maximum
      Eigen::Map<Eigen::ArrayXf> wm(w, V);
      wm = ((Eigen::Map<const Eigen::ArrayXf>(l, V) - mx) * a.inv_temperature).exp();
      const float z = wm.sum();
      token = arg;
      const int forced = a.forced != nullptr ? a.forced[i] : -1;
      if (forced >= 0) {
        token = forced;
      } else if (!a.greedy) {
        const float target = a.uniforms[i] * z;
        float acc = 0.0f;
        token = V - 1;
        for (int k = 0; k < V; ++k) {
          acc += w[k];
          if (target < acc) {
            token = k;
            break;
          }
        }
      }
      ll = (l[token] - mx) * a.inv_temperature - std::log(z);
    } else {
      // The top-K sorted by (logit desc, index asc). With AVX-512 and K <= 16
      // by ranking (ranked_topk16). Otherwise (or when that declines):
      // block maxima (vectorised), then the K blocks with the largest maxima
      // (ties: lower block): every top-K logit lies in one of them (a logit
      // in another block is preceded by the K blocks' maxima); the exact
      // top-K is then taken over those blocks only, by insertion (a strict
      // comparison keeps the lower index first among equal logits).
      bool ranked = false;
#if defined(__AVX512F__)
      ranked = K <= 16 && ranked_topk16(l, V, K, -__builtin_inff(), val, idx) == K;
#endif
      if (!ranked) {
        const int nblk = (V + kBlock - 1) / kBlock;
        float* bmax = val + 2 * K;     // [nblk]
        float* bval = bmax + nblk;     // [K]
        std::int32_t* bidx = idx + K;  // [K]
        for (int b = 0; b < nblk; ++b) {
          const int nb = V - b * kBlock < kBlock ? V - b * kBlock : kBlock;
          bmax[b] = nb == kBlock ? block_max16(l + b * kBlock) : block_max(l + b * kBlock, nb);
        }
        // Insertion into a list sorted by (value desc, index asc).
        auto insert = [](int cnt, int cap, float v, std::int32_t k, float* vals,
                         std::int32_t* ids) {
          if (cnt == cap && !(v > vals[cap - 1] || (v == vals[cap - 1] && k < ids[cap - 1])))
            return cnt;
          int p = cnt < cap ? cnt++ : cap - 1;
          while (p > 0 && (v > vals[p - 1] || (v == vals[p - 1] && k < ids[p - 1]))) {
            vals[p] = vals[p - 1];
            ids[p] = ids[p - 1];
            --p;
          }
          vals[p] = v;
          ids[p] = k;
          return cnt;
        };
        {
          const int kb = K < nblk ? K : nblk;
          int nbl = 0;
          for (int b = 0; b < nblk; ++b) nbl = insert(nbl, kb, bmax[b], b, bval, bidx);
          // The K block maxima are K logits >= bval[kb - 1], so no top-K logit
          // is below it: a vectorised comparison leaves few candidates per block.
          const float floor_v = nbl == K ? bval[K - 1] : -__builtin_inff();
          int cnt = 0;
          for (int c = 0; c < nbl; ++c) {
            const int b0 = bidx[c] * kBlock;
            const int nb = V - b0 < kBlock ? V - b0 : kBlock;
            unsigned mask = ge_mask(l + b0, nb, floor_v);
            while (mask != 0) {
              const int k = __builtin_ctz(mask);
              mask &= mask - 1;
              cnt = insert(cnt, K, l[b0 + k], b0 + k, val, idx);
            }
          }
        }
      }
      const float mx = val[0];
      token = idx[0];
      float* wk = val + K;
      float z = 0.0f;
      for (int p = 0; p < K; ++p) {
        wk[p] = std::exp((val[p] - mx) * a.inv_temperature);
        z += wk[p];
      }
      const int forced = a.forced != nullptr ? a.forced[i] : -1;
      if (forced >= 0) {
        bool inside = false;
        for (int p = 0; p < K; ++p) inside = inside || idx[p] == forced;
        a.tokens[i] = forced;
        a.log_lik[i] =
            inside ? (l[forced] - mx) * a.inv_temperature - std::log(z) : -__builtin_inff();
        continue;
      }
      {
        const float target = a.uniforms[i] * z;
        float acc = 0.0f;
        token = idx[K - 1];
        for (int p = 0; p < K; ++p) {
          acc += wk[p];
          if (target < acc) {
            token = idx[p];
            break;
          }
        }
      }
      ll = (l[token] - mx) * a.inv_temperature - std::log(z);
    }
    a.tokens[i] = token;
    a.log_lik[i] = ll;
  }
}

}  // namespace
}  // namespace aimppi::engine
