// One row of the layer norm at the shipped width (64 floats, four AVX-512
// registers), shared by the AVX-512 dense kernels (dense_impl.hpp) and the
// bf16 product that normalises its rows as it rounds them
// (dense_avx512bf16.cpp): one definition, so the two give the same bits.
//
// y = (x - mean) / sqrt(var + 1e-5) * g + b, biased variance. Included only
// by translation units built with AVX-512 flags; internal linkage, as for
// dense_impl.hpp, so copies built with different flags never meet.
#pragma once

#if defined(__AVX512F__)
#include <immintrin.h>

#include <cmath>

namespace aimppi::engine {
namespace {

constexpr int kNormRowWidth = 64;

// The gain and bias of one layer norm, loaded once per call.
struct NormRow64 {
  __m512 g0, g1, g2, g3, b0, b1, b2, b3;
};

inline NormRow64 load_norm_row64(const float* g, const float* b) {
  return {_mm512_loadu_ps(g),      _mm512_loadu_ps(g + 16), _mm512_loadu_ps(g + 32),
          _mm512_loadu_ps(g + 48), _mm512_loadu_ps(b),      _mm512_loadu_ps(b + 16),
          _mm512_loadu_ps(b + 32), _mm512_loadu_ps(b + 48)};
}

// The normalised row xi[0, 64) as y[0..3] (16 floats each).
inline void norm_row64(const float* xi, const NormRow64& p, __m512 y[4]) {
  constexpr float kInvD = 1.0f / kNormRowWidth;
  const __m512 x0 = _mm512_loadu_ps(xi), x1 = _mm512_loadu_ps(xi + 16),
               x2 = _mm512_loadu_ps(xi + 32), x3 = _mm512_loadu_ps(xi + 48);
  const float mean =
      _mm512_reduce_add_ps(_mm512_add_ps(_mm512_add_ps(x0, x1), _mm512_add_ps(x2, x3))) * kInvD;
  const __m512 m = _mm512_set1_ps(mean);
  const __m512 c0 = _mm512_sub_ps(x0, m), c1 = _mm512_sub_ps(x1, m), c2 = _mm512_sub_ps(x2, m),
               c3 = _mm512_sub_ps(x3, m);
  const __m512 q = _mm512_add_ps(_mm512_fmadd_ps(c0, c0, _mm512_mul_ps(c1, c1)),
                                 _mm512_fmadd_ps(c2, c2, _mm512_mul_ps(c3, c3)));
  const float rs = 1.0f / std::sqrt(_mm512_reduce_add_ps(q) * kInvD + 1e-5f);
  const __m512 r = _mm512_set1_ps(rs);
  y[0] = _mm512_fmadd_ps(_mm512_mul_ps(c0, r), p.g0, p.b0);
  y[1] = _mm512_fmadd_ps(_mm512_mul_ps(c1, r), p.g1, p.b1);
  y[2] = _mm512_fmadd_ps(_mm512_mul_ps(c2, r), p.g2, p.b2);
  y[3] = _mm512_fmadd_ps(_mm512_mul_ps(c3, r), p.g3, p.b3);
}

}  // namespace
}  // namespace aimppi::engine
#endif
