// The attention kernel of the dense kernels: the per-head products, the
// scores, the softmax and the aggregation. Part of dense_impl.hpp, which
// includes it once per dense_<isa>.cpp after its own kernels (it uses
// linear_impl); the same internal linkage, so the per-ISA copies never meet
// at link time.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#if defined(__AVX2__) || defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "engine/dense.hpp"

namespace aimppi::engine {
namespace {

inline float dot(const float* a, const float* b, int n) {
  float s = 0.0f;
#pragma omp simd reduction(+ : s)
  for (int k = 0; k < n; ++k) s += a[k] * b[k];
  return s;
}

// sum_r a[r] b[r] + c[r] e[r] over 16 floats, reduced as a tree (the
// compiler's ordered reduction of a `simd` loop is a serial chain of adds).
inline float dot16x2(const float* a, const float* b, const float* c, const float* e) {
#if defined(__AVX512F__)
  const __m512 p = _mm512_fmadd_ps(_mm512_loadu_ps(c), _mm512_loadu_ps(e),
                                   _mm512_mul_ps(_mm512_loadu_ps(a), _mm512_loadu_ps(b)));
  return _mm512_reduce_add_ps(p);
#elif defined(__AVX2__) && defined(__FMA__)
  __m256 p = _mm256_mul_ps(_mm256_loadu_ps(a), _mm256_loadu_ps(b));
  p = _mm256_fmadd_ps(_mm256_loadu_ps(a + 8), _mm256_loadu_ps(b + 8), p);
  p = _mm256_fmadd_ps(_mm256_loadu_ps(c), _mm256_loadu_ps(e), p);
  p = _mm256_fmadd_ps(_mm256_loadu_ps(c + 8), _mm256_loadu_ps(e + 8), p);
  __m128 q = _mm_add_ps(_mm256_castps256_ps128(p), _mm256_extractf128_ps(p, 1));
  q = _mm_add_ps(q, _mm_movehl_ps(q, q));
  q = _mm_add_ss(q, _mm_shuffle_ps(q, q, 1));
  return _mm_cvtss_f32(q);
#else
  float s[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  for (int r = 0; r < 16; r += 4) {
    for (int k = 0; k < 4; ++k) s[k] += a[r + k] * b[r + k] + c[r + k] * e[r + k];
  }
  return (s[0] + s[2]) + (s[1] + s[3]);
#endif
}

#if defined(__AVX512F__)
// The sums of four 16-float vectors as the four floats of one 128-bit
// vector (a transposing tree: 13 instructions for what four separate
// horizontal sums do in about 36, and no serial chain).
inline __m128 sum4x16(__m512 p0, __m512 p1, __m512 p2, __m512 p3) {
  // Per 128-bit lane: [p0_0+p0_2, p1_0+p1_2, p0_1+p0_3, p1_1+p1_3], same for p2/p3.
  const __m512 s01 = _mm512_add_ps(_mm512_unpacklo_ps(p0, p1), _mm512_unpackhi_ps(p0, p1));
  const __m512 s23 = _mm512_add_ps(_mm512_unpacklo_ps(p2, p3), _mm512_unpackhi_ps(p2, p3));
  // Per 128-bit lane: the lane's sums of p0, p1, p2, p3.
  const __m512 t = _mm512_add_ps(
      _mm512_castpd_ps(_mm512_unpacklo_pd(_mm512_castps_pd(s01), _mm512_castps_pd(s23))),
      _mm512_castpd_ps(_mm512_unpackhi_pd(_mm512_castps_pd(s01), _mm512_castps_pd(s23))));
  const __m512 u = _mm512_add_ps(t, _mm512_shuffle_f32x4(t, t, _MM_SHUFFLE(1, 0, 3, 2)));
  const __m512 v = _mm512_add_ps(u, _mm512_shuffle_f32x4(u, u, _MM_SHUFFLE(2, 3, 0, 1)));
  return _mm512_castps512_ps128(v);
}
#endif

#if defined(__AVX512F__) || (defined(__AVX2__) && defined(__FMA__))
// A source's value row (64 floats) is read after the softmax: fetched while
// its scores are formed (its four cache lines otherwise stall the
// aggregation).
inline void prefetch_row64(const float* row) {
  const char* p = reinterpret_cast<const char*>(row);
  _mm_prefetch(p, _MM_HINT_T0);
  _mm_prefetch(p + 64, _MM_HINT_T0);
  _mm_prefetch(p + 128, _MM_HINT_T0);
  _mm_prefetch(p + 192, _MM_HINT_T0);
}
#endif

#if defined(__AVX512F__)
// One row of the four-head attention at the shipped widths (head and edge
// width 16), whole: the scores stored source-major (score[4 j + h]), so the
// softmax's maximum, sum and scaling run on the four heads at once, each
// lane summing its head's terms in source order; the exponentials are
// Eigen's AVX-512 exp for every score (all in 16-wide packets, whatever the
// count or the scratch's alignment); the aggregation reads the weights back
// by broadcast, all four heads per source.
inline void attention_row_h4(const AttentionArgs& a, const float* q, const float* qe,
                             const std::int32_t* src, const float* e, int m, float scale,
                             float* score, float* agg, float* eb) {
  const __m512 q0 = _mm512_loadu_ps(q), q1 = _mm512_loadu_ps(q + 16), q2 = _mm512_loadu_ps(q + 32),
               q3 = _mm512_loadu_ps(q + 48);
  const __m512 e0 = _mm512_loadu_ps(qe), e1 = _mm512_loadu_ps(qe + 16),
               e2 = _mm512_loadu_ps(qe + 32), e3 = _mm512_loadu_ps(qe + 48);
  const __m128 sc4 = _mm_set1_ps(scale);
  __m128 mx = _mm_setzero_ps();
  for (int j = 0; j < m; ++j) {
    const float* kj = a.keys + static_cast<long>(src[j]) * a.ld_kv;
    prefetch_row64(a.values + static_cast<long>(src[j]) * a.ld_kv);
    const __m512 ej = _mm512_loadu_ps(e + j * 16);
    const __m512 p0 = _mm512_fmadd_ps(e0, ej, _mm512_mul_ps(q0, _mm512_loadu_ps(kj)));
    const __m512 p1 = _mm512_fmadd_ps(e1, ej, _mm512_mul_ps(q1, _mm512_loadu_ps(kj + 16)));
    const __m512 p2 = _mm512_fmadd_ps(e2, ej, _mm512_mul_ps(q2, _mm512_loadu_ps(kj + 32)));
    const __m512 p3 = _mm512_fmadd_ps(e3, ej, _mm512_mul_ps(q3, _mm512_loadu_ps(kj + 48)));
    const __m128 s = _mm_mul_ps(sum4x16(p0, p1, p2, p3), sc4);
    _mm_storeu_ps(score + 4 * j, s);
    // s > mx ? s : mx, the scalar rule (a NaN score never becomes the maximum).
    mx = j == 0 ? s : _mm_max_ps(s, mx);
  }
  // exp(score - max) per head, 16 scores (four sources) at a time.
  const __m512 mx16 = _mm512_broadcast_f32x4(mx);
  const int total = 4 * m;
  for (int k = 0; k < total; k += 16) {
    const int left = total - k;
    const __mmask16 lanes =
        left >= 16 ? static_cast<__mmask16>(0xffff) : static_cast<__mmask16>((1u << left) - 1u);
    const __m512 x = _mm512_sub_ps(_mm512_maskz_loadu_ps(lanes, score + k), mx16);
    _mm512_mask_storeu_ps(score + k, lanes, Eigen::internal::pexp<Eigen::internal::Packet16f>(x));
  }
  __m128 z = _mm_setzero_ps();
  for (int j = 0; j < m; ++j) z = _mm_add_ps(z, _mm_loadu_ps(score + 4 * j));
  const __m512 inv = _mm512_broadcast_f32x4(_mm_div_ps(_mm_set1_ps(1.0f), z));
  for (int k = 0; k < total; k += 16) {
    const int left = total - k;
    const __mmask16 lanes =
        left >= 16 ? static_cast<__mmask16>(0xffff) : static_cast<__mmask16>((1u << left) - 1u);
    _mm512_mask_storeu_ps(score + k, lanes,
                          _mm512_mul_ps(_mm512_maskz_loadu_ps(lanes, score + k), inv));
  }
  // All four heads per source: eight independent accumulators (one chain of
  // FMAs per head would wait on its own latency).
  __m512 a0 = _mm512_setzero_ps(), a1 = a0, a2 = a0, a3 = a0;
  __m512 b0 = a0, b1 = a0, b2 = a0, b3 = a0;
  for (int j = 0; j < m; ++j) {
    const float* vj = a.values + static_cast<long>(src[j]) * a.ld_kv;
    const __m512 ej = _mm512_loadu_ps(e + j * 16);
    const float* wj = score + 4 * j;
    const __m512 p0 = _mm512_set1_ps(wj[0]), p1 = _mm512_set1_ps(wj[1]), p2 = _mm512_set1_ps(wj[2]),
                 p3 = _mm512_set1_ps(wj[3]);
    a0 = _mm512_fmadd_ps(p0, _mm512_loadu_ps(vj), a0);
    a1 = _mm512_fmadd_ps(p1, _mm512_loadu_ps(vj + 16), a1);
    a2 = _mm512_fmadd_ps(p2, _mm512_loadu_ps(vj + 32), a2);
    a3 = _mm512_fmadd_ps(p3, _mm512_loadu_ps(vj + 48), a3);
    b0 = _mm512_fmadd_ps(p0, ej, b0);
    b1 = _mm512_fmadd_ps(p1, ej, b1);
    b2 = _mm512_fmadd_ps(p2, ej, b2);
    b3 = _mm512_fmadd_ps(p3, ej, b3);
  }
  _mm512_storeu_ps(agg, a0);
  _mm512_storeu_ps(agg + 16, a1);
  _mm512_storeu_ps(agg + 32, a2);
  _mm512_storeu_ps(agg + 48, a3);
  _mm512_storeu_ps(eb, b0);
  _mm512_storeu_ps(eb + 16, b1);
  _mm512_storeu_ps(eb + 32, b2);
  _mm512_storeu_ps(eb + 48, b3);
}
#elif defined(__AVX2__) && defined(__FMA__)
// The sums of four 8-float vectors as the four floats of one 128-bit vector.
inline __m128 sum4x8(__m256 p0, __m256 p1, __m256 p2, __m256 p3) {
  // Per 128-bit half: the half's sums of p0, p1, p2, p3.
  const __m256 t = _mm256_hadd_ps(_mm256_hadd_ps(p0, p1), _mm256_hadd_ps(p2, p3));
  return _mm_add_ps(_mm256_castps256_ps128(t), _mm256_extractf128_ps(t, 1));
}

// Lanes [0, left) of an 8-float vector, as the mask of maskload/maskstore.
inline __m256i first_lanes8(int left) {
  return _mm256_cmpgt_epi32(_mm256_set1_epi32(left), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
}

// The AVX2 form of the four-head row above: the same layout and order of
// the softmax, Eigen's AVX exp on 8-wide packets, and the aggregation in
// two passes (values, then edges: eight accumulators each, which with the
// broadcasts fit the sixteen registers).
inline void attention_row_h4(const AttentionArgs& a, const float* q, const float* qe,
                             const std::int32_t* src, const float* e, int m, float scale,
                             float* score, float* agg, float* eb) {
  const __m128 sc4 = _mm_set1_ps(scale);
  __m128 mx = _mm_setzero_ps();
  for (int j = 0; j < m; ++j) {
    const float* kj = a.keys + static_cast<long>(src[j]) * a.ld_kv;
    prefetch_row64(a.values + static_cast<long>(src[j]) * a.ld_kv);
    const __m256 elo = _mm256_loadu_ps(e + j * 16), ehi = _mm256_loadu_ps(e + j * 16 + 8);
    auto head = [&](int h) {
      const float* qh = q + 16 * h;
      const float* eh = qe + 16 * h;
      const float* kh = kj + 16 * h;
      __m256 t = _mm256_mul_ps(_mm256_loadu_ps(qh), _mm256_loadu_ps(kh));
      t = _mm256_fmadd_ps(_mm256_loadu_ps(qh + 8), _mm256_loadu_ps(kh + 8), t);
      t = _mm256_fmadd_ps(_mm256_loadu_ps(eh), elo, t);
      return _mm256_fmadd_ps(_mm256_loadu_ps(eh + 8), ehi, t);
    };
    const __m128 s = _mm_mul_ps(sum4x8(head(0), head(1), head(2), head(3)), sc4);
    _mm_storeu_ps(score + 4 * j, s);
    mx = j == 0 ? s : _mm_max_ps(s, mx);  // s > mx ? s : mx
  }
  const __m256 mx8 = _mm256_set_m128(mx, mx);
  const int total = 4 * m;
  for (int k = 0; k < total; k += 8) {
    const __m256i lanes = first_lanes8(total - k);
    const __m256 x = _mm256_sub_ps(_mm256_maskload_ps(score + k, lanes), mx8);
    _mm256_maskstore_ps(score + k, lanes, Eigen::internal::pexp<Eigen::internal::Packet8f>(x));
  }
  __m128 z = _mm_setzero_ps();
  for (int j = 0; j < m; ++j) z = _mm_add_ps(z, _mm_loadu_ps(score + 4 * j));
  const __m128 inv4 = _mm_div_ps(_mm_set1_ps(1.0f), z);
  const __m256 inv = _mm256_set_m128(inv4, inv4);
  for (int k = 0; k < total; k += 8) {
    const __m256i lanes = first_lanes8(total - k);
    _mm256_maskstore_ps(score + k, lanes, _mm256_mul_ps(_mm256_maskload_ps(score + k, lanes), inv));
  }
  // Written out: with arrays GCC keeps the accumulators on the stack.
  __m256 v0 = _mm256_setzero_ps(), v1 = v0, v2 = v0, v3 = v0, v4 = v0, v5 = v0, v6 = v0, v7 = v0;
  for (int j = 0; j < m; ++j) {
    const float* vj = a.values + static_cast<long>(src[j]) * a.ld_kv;
    const float* wj = score + 4 * j;
    const __m256 p0 = _mm256_broadcast_ss(wj), p1 = _mm256_broadcast_ss(wj + 1);
    const __m256 p2 = _mm256_broadcast_ss(wj + 2), p3 = _mm256_broadcast_ss(wj + 3);
    v0 = _mm256_fmadd_ps(p0, _mm256_loadu_ps(vj), v0);
    v1 = _mm256_fmadd_ps(p0, _mm256_loadu_ps(vj + 8), v1);
    v2 = _mm256_fmadd_ps(p1, _mm256_loadu_ps(vj + 16), v2);
    v3 = _mm256_fmadd_ps(p1, _mm256_loadu_ps(vj + 24), v3);
    v4 = _mm256_fmadd_ps(p2, _mm256_loadu_ps(vj + 32), v4);
    v5 = _mm256_fmadd_ps(p2, _mm256_loadu_ps(vj + 40), v5);
    v6 = _mm256_fmadd_ps(p3, _mm256_loadu_ps(vj + 48), v6);
    v7 = _mm256_fmadd_ps(p3, _mm256_loadu_ps(vj + 56), v7);
  }
  _mm256_storeu_ps(agg, v0);
  _mm256_storeu_ps(agg + 8, v1);
  _mm256_storeu_ps(agg + 16, v2);
  _mm256_storeu_ps(agg + 24, v3);
  _mm256_storeu_ps(agg + 32, v4);
  _mm256_storeu_ps(agg + 40, v5);
  _mm256_storeu_ps(agg + 48, v6);
  _mm256_storeu_ps(agg + 56, v7);
  v0 = v1 = v2 = v3 = v4 = v5 = v6 = v7 = _mm256_setzero_ps();
  for (int j = 0; j < m; ++j) {
    const __m256 elo = _mm256_loadu_ps(e + j * 16), ehi = _mm256_loadu_ps(e + j * 16 + 8);
    const float* wj = score + 4 * j;
    const __m256 p0 = _mm256_broadcast_ss(wj), p1 = _mm256_broadcast_ss(wj + 1);
    const __m256 p2 = _mm256_broadcast_ss(wj + 2), p3 = _mm256_broadcast_ss(wj + 3);
    v0 = _mm256_fmadd_ps(p0, elo, v0);
    v1 = _mm256_fmadd_ps(p0, ehi, v1);
    v2 = _mm256_fmadd_ps(p1, elo, v2);
    v3 = _mm256_fmadd_ps(p1, ehi, v3);
    v4 = _mm256_fmadd_ps(p2, elo, v4);
    v5 = _mm256_fmadd_ps(p2, ehi, v5);
    v6 = _mm256_fmadd_ps(p3, elo, v6);
    v7 = _mm256_fmadd_ps(p3, ehi, v7);
  }
  _mm256_storeu_ps(eb, v0);
  _mm256_storeu_ps(eb + 8, v1);
  _mm256_storeu_ps(eb + 16, v2);
  _mm256_storeu_ps(eb + 24, v3);
  _mm256_storeu_ps(eb + 32, v4);
  _mm256_storeu_ps(eb + 40, v5);
  _mm256_storeu_ps(eb + 48, v6);
  _mm256_storeu_ps(eb + 56, v7);
}
#endif

// The per-row part of the attention: scores, softmax, value and edge
// aggregation. DH/EH > 0 fix the head and edge widths at compile time (the
// shipped 16/16 fill one AVX-512 register: one fused reduction per score).
template <int DH, int EH>
void attention_rows(const AttentionArgs& a) {
  const int H = a.heads;
  const int dh = DH > 0 ? DH : a.head_dim;
  const int eh = EH > 0 ? EH : a.edge_hidden;
  const int d = H * dh, he = H * eh;
  const float scale = 1.0f / std::sqrt(static_cast<float>(dh));
  float* score = a.scratch;  // [H, max_sources]
  for (int i = 0; i < a.n; ++i) {
    float* agg = a.agg + static_cast<long>(i) * a.ld_agg;
    float* eb = a.ebar + static_cast<long>(i) * he;
    const int m = a.counts[i];
    if (m == 0) {
      for (int k = 0; k < d; ++k) agg[k] = 0.0f;
      for (int c = 0; c < he; ++c) eb[c] = 0.0f;
      continue;
    }
    const float* q = a.q + static_cast<long>(i) * a.ld_q;
    const float* qe = a.qe + static_cast<long>(i) * he;
    const std::int32_t* src = a.sources + static_cast<long>(i) * a.max_sources;
    const float* e = a.edges + static_cast<long>(i) * a.max_sources * eh;
#if defined(__AVX512F__) || (defined(__AVX2__) && defined(__FMA__))
    if constexpr (DH == 16 && EH == 16) {
      if (H == 4) {
        attention_row_h4(a, q, qe, src, e, m, scale, score, agg, eb);
        continue;
      }
    }
#endif
    for (int j = 0; j < m; ++j) {
      const float* kj = a.keys + static_cast<long>(src[j]) * a.ld_kv;
      const float* ej = e + j * eh;
      for (int h = 0; h < H; ++h) {
        float sc;
        if constexpr (DH == 16 && EH == 16) {
          sc = dot16x2(q + h * 16, kj + h * 16, qe + h * 16, ej);
        } else {
          sc = dot(q + h * dh, kj + h * dh, dh) + dot(qe + h * eh, ej, eh);
        }
        score[h * m + j] = sc * scale;
      }
    }
    for (int h = 0; h < H; ++h) {
      float mx = score[h * m];
      for (int j = 1; j < m; ++j) mx = score[h * m + j] > mx ? score[h * m + j] : mx;
      for (int j = 0; j < m; ++j) score[h * m + j] -= mx;
    }
    MapArray sc(score, H * m);
    sc = sc.exp();
    for (int h = 0; h < H; ++h) {
      float z = 0.0f;
      for (int j = 0; j < m; ++j) z += score[h * m + j];
      const float inv = 1.0f / z;
      for (int j = 0; j < m; ++j) score[h * m + j] *= inv;
    }
#if defined(__AVX512F__)
    if constexpr (DH == 16 && EH == 16) {
      // Head-major, accumulating in registers.
      for (int h = 0; h < H; ++h) {
        __m512 acc = _mm512_setzero_ps(), eacc = _mm512_setzero_ps();
        for (int j = 0; j < m; ++j) {
          const __m512 p = _mm512_set1_ps(score[h * m + j]);
          acc = _mm512_fmadd_ps(
              p, _mm512_loadu_ps(a.values + static_cast<long>(src[j]) * a.ld_kv + h * 16), acc);
          eacc = _mm512_fmadd_ps(p, _mm512_loadu_ps(e + j * 16), eacc);
        }
        _mm512_storeu_ps(agg + h * 16, acc);
        _mm512_storeu_ps(eb + h * 16, eacc);
      }
      continue;
    }
#endif
    for (int k = 0; k < d; ++k) agg[k] = 0.0f;
    for (int c = 0; c < he; ++c) eb[c] = 0.0f;
    for (int j = 0; j < m; ++j) {
      const float* vj = a.values + static_cast<long>(src[j]) * a.ld_kv;
      const float* ej = e + j * eh;
      for (int h = 0; h < H; ++h) {
        const float p = score[h * m + j];
        float* ah = agg + h * dh;
        const float* vh = vj + h * dh;
#pragma omp simd
        for (int r = 0; r < dh; ++r) ah[r] += p * vh[r];
        float* ebh = eb + h * eh;
#pragma omp simd
        for (int c = 0; c < eh; ++c) ebh[c] += p * ej[c];
      }
    }
  }
}

// y[i, 0:16] (=|+=) x[i, 0:16] W for W [16 in][16 out] row-major (the
// weights transposed at setup): the per-head 16 x 16 products of the
// attention. Eigen's general product spends more on packing than on these.
#if defined(__AVX512F__)
template <bool kAdd>
void product16(const float* x, int ld_x, int n, const float* wt, float* y, int ld_y) {
  __m512 r[16];
  for (int k = 0; k < 16; ++k) r[k] = _mm512_loadu_ps(wt + k * 16);  // W in registers
  for (int i = 0; i < n; ++i) {
    const float* xi = x + static_cast<long>(i) * ld_x;
    float* yi = y + static_cast<long>(i) * ld_y;
    // Two chains of 8 FMAs (latency), summed at the end.
    __m512 a0 = _mm512_mul_ps(_mm512_set1_ps(xi[0]), r[0]);
    __m512 a1 = _mm512_mul_ps(_mm512_set1_ps(xi[1]), r[1]);
    for (int k = 2; k < 16; k += 2) {
      a0 = _mm512_fmadd_ps(_mm512_set1_ps(xi[k]), r[k], a0);
      a1 = _mm512_fmadd_ps(_mm512_set1_ps(xi[k + 1]), r[k + 1], a1);
    }
    __m512 acc = _mm512_add_ps(a0, a1);
    if constexpr (kAdd) acc = _mm512_add_ps(acc, _mm512_loadu_ps(yi));
    _mm512_storeu_ps(yi, acc);
  }
}
#elif defined(__AVX2__) && defined(__FMA__)
// W does not fit in sixteen 256-bit registers: four rows at a time share
// each loaded row of W (two loads, four broadcasts, eight FMAs per k).
template <bool kAdd, int R>
inline void product16_rows(const float* x, int ld_x, const float* wt, float* y, int ld_y) {
  __m256 lo[R], hi[R];
  for (int r = 0; r < R; ++r) lo[r] = hi[r] = _mm256_setzero_ps();
  for (int k = 0; k < 16; ++k) {
    const __m256 w0 = _mm256_loadu_ps(wt + k * 16), w1 = _mm256_loadu_ps(wt + k * 16 + 8);
    for (int r = 0; r < R; ++r) {
      const __m256 xk = _mm256_broadcast_ss(x + static_cast<long>(r) * ld_x + k);
      lo[r] = _mm256_fmadd_ps(xk, w0, lo[r]);
      hi[r] = _mm256_fmadd_ps(xk, w1, hi[r]);
    }
  }
  for (int r = 0; r < R; ++r) {
    float* yr = y + static_cast<long>(r) * ld_y;
    if constexpr (kAdd) {
      lo[r] = _mm256_add_ps(lo[r], _mm256_loadu_ps(yr));
      hi[r] = _mm256_add_ps(hi[r], _mm256_loadu_ps(yr + 8));
    }
    _mm256_storeu_ps(yr, lo[r]);
    _mm256_storeu_ps(yr + 8, hi[r]);
  }
}

template <bool kAdd>
void product16(const float* x, int ld_x, int n, const float* wt, float* y, int ld_y) {
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    product16_rows<kAdd, 4>(x + static_cast<long>(i) * ld_x, ld_x, wt,
                            y + static_cast<long>(i) * ld_y, ld_y);
  }
  for (; i < n; ++i) {
    product16_rows<kAdd, 1>(x + static_cast<long>(i) * ld_x, ld_x, wt,
                            y + static_cast<long>(i) * ld_y, ld_y);
  }
}
#endif

void attention_impl(const AttentionArgs& a) {
  const int H = a.heads, dh = a.head_dim, eh = a.edge_hidden, he = H * eh;
#if defined(__AVX512F__) || (defined(__AVX2__) && defined(__FMA__))
  if (dh == 16 && eh == 16 && a.ke_t16 != nullptr && a.ve_t16 != nullptr) {
    for (int h = 0; h < H; ++h) {
      product16<false>(a.q + h * 16, a.ld_q, a.n, a.ke_t16 + static_cast<long>(h) * 256,
                       a.qe + h * 16, he);
    }
    attention_rows<16, 16>(a);
    for (int h = 0; h < H; ++h) {
      product16<true>(a.ebar + h * 16, he, a.n, a.ve_t16 + static_cast<long>(h) * 256,
                      a.agg + h * 16, a.ld_agg);
    }
    return;
  }
#endif
  // qe_h = Wke_h^T q_h for every row: the edge part of the keys moved onto
  // the query (per head: [n, dh] x [dh, eh]).
  for (int h = 0; h < H; ++h) {
    linear_impl(a.q + h * dh, a.ld_q, a.n, dh, a.ke_wt + static_cast<long>(h) * eh * dh, nullptr,
                eh, a.qe + h * eh, he, LinearMode::kSet);
  }
  if (dh == 16 && eh == 16) {
    attention_rows<16, 16>(a);
  } else {
    attention_rows<0, 0>(a);
  }
  // agg_h += Wve_h ebar_h, ebar_h = sum_j a_hj e_ij (per head: [n, eh] x [eh, dh]).
  for (int h = 0; h < H; ++h) {
    linear_impl(a.ebar + h * eh, he, a.n, eh, a.ve_w + static_cast<long>(h) * dh * eh, nullptr, dh,
                a.agg + h * dh, a.ld_agg, LinearMode::kAdd);
  }
}

}  // namespace
}  // namespace aimppi::engine
