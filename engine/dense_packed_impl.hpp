// The float32 product from weights packed once (pack_f32_weights): part of
// dense_impl.hpp, included once per dense_<isa>.cpp; the same internal
// linkage. Only the AVX2 and AVX-512 variants have it (kPackedLinear is null
// in the baseline one, whose callers keep `linear`).
//
// y[r, c] = sum_k x[r, k] w[c, k]: a tile of R rows x NV blocks of 16 output
// columns keeps its accumulators in registers; per input k it loads the
// blocks' 16 weights and broadcasts each row's x[r, k] straight from x (no
// per-call packing of either operand, which is what Eigen's general product
// spends most of its overhead on at the predictor's shapes). Each output is
// one chain of fused multiply-adds over k in order, from 0, with the bias
// added after: the order depends on the sizes only.
#pragma once

#include <cstdint>
#if defined(__AVX2__) || defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "engine/dense.hpp"

namespace aimppi::engine {
namespace {

#if defined(__AVX512F__)
template <int R, int NV>
void packed_tile(const float* x, int ld_x, int in, const float* wp, long wstride, int c0, int out,
                 float* y, int ld_y, const float* bias, LinearMode mode) {
  __m512 acc[R][NV];
  for (int r = 0; r < R; ++r) {
    for (int v = 0; v < NV; ++v) acc[r][v] = _mm512_setzero_ps();
  }
  for (int k = 0; k < in; ++k) {
    __m512 wv[NV];
    for (int v = 0; v < NV; ++v)
      wv[v] = _mm512_loadu_ps(wp + v * wstride + static_cast<long>(k) * 16);
    for (int r = 0; r < R; ++r) {
      const __m512 xv = _mm512_set1_ps(x[static_cast<long>(r) * ld_x + k]);
      for (int v = 0; v < NV; ++v) acc[r][v] = _mm512_fmadd_ps(xv, wv[v], acc[r][v]);
    }
  }
  for (int v = 0; v < NV; ++v) {
    const int c = c0 + 16 * v;
    const int left = out - c;
    const __mmask16 m =
        left >= 16 ? static_cast<__mmask16>(0xffff) : static_cast<__mmask16>((1u << left) - 1u);
    const __m512 bv = bias != nullptr ? _mm512_maskz_loadu_ps(m, bias + c) : _mm512_setzero_ps();
    for (int r = 0; r < R; ++r) {
      float* yp = y + static_cast<long>(r) * ld_y + c;
      __m512 t = _mm512_add_ps(acc[r][v], bv);
      if (mode == LinearMode::kAdd) t = _mm512_add_ps(_mm512_maskz_loadu_ps(m, yp), t);
      if (mode == LinearMode::kSetRelu) t = _mm512_max_ps(t, _mm512_setzero_ps());
      _mm512_mask_storeu_ps(yp, m, t);
    }
  }
}
constexpr int kPackedRows = 6, kPackedBlocks = 4;  // 24 accumulators of 32
#elif defined(__AVX2__) && defined(__FMA__)
// One block of 16 columns is two 256-bit vectors; six rows of it are twelve
// accumulators, which with the two weight vectors and a broadcast fit the
// sixteen registers.
// A part block (fewer than 16 columns left): the epilogue lane by lane from
// the accumulators stored as [R][16].
inline void packed_part_epilogue(const float* acc, int rows, int cols, int c0, float* y, int ld_y,
                                 const float* bias, LinearMode mode) {
  for (int r = 0; r < rows; ++r) {
    float* yp = y + static_cast<long>(r) * ld_y + c0;
    for (int j = 0; j < cols; ++j) {
      float t = acc[r * 16 + j] + (bias != nullptr ? bias[c0 + j] : 0.0f);
      if (mode == LinearMode::kAdd) t = yp[j] + t;
      if (mode == LinearMode::kSetRelu) t = t > 0.0f ? t : 0.0f;
      yp[j] = t;
    }
  }
}

template <int R, int NV>
void packed_tile(const float* x, int ld_x, int in, const float* wp, long wstride, int c0, int out,
                 float* y, int ld_y, const float* bias, LinearMode mode) {
  static_assert(NV == 1);
  (void)wstride;
  __m256 acc[R][2];
  for (int r = 0; r < R; ++r) {
    for (int h = 0; h < 2; ++h) acc[r][h] = _mm256_setzero_ps();
  }
  for (int k = 0; k < in; ++k) {
    __m256 wv[2];
    for (int h = 0; h < 2; ++h) wv[h] = _mm256_loadu_ps(wp + static_cast<long>(k) * 16 + 8 * h);
    for (int r = 0; r < R; ++r) {
      const __m256 xv = _mm256_set1_ps(x[static_cast<long>(r) * ld_x + k]);
      for (int h = 0; h < 2; ++h) acc[r][h] = _mm256_fmadd_ps(xv, wv[h], acc[r][h]);
    }
  }
  const int cols = out - c0 < 16 ? out - c0 : 16;
  if (cols < 16) {
    // The accumulators leave the registers only here (storing them from the
    // loop above would keep GCC from holding them in registers there).
    alignas(32) float part[R * 16];
    for (int r = 0; r < R; ++r) {
      _mm256_store_ps(part + r * 16, acc[r][0]);
      _mm256_store_ps(part + r * 16 + 8, acc[r][1]);
    }
    packed_part_epilogue(part, R, cols, c0, y, ld_y, bias, mode);
    return;
  }
  const __m256 b0 = bias != nullptr ? _mm256_loadu_ps(bias + c0) : _mm256_setzero_ps();
  const __m256 b1 = bias != nullptr ? _mm256_loadu_ps(bias + c0 + 8) : _mm256_setzero_ps();
  for (int r = 0; r < R; ++r) {
    float* yp = y + static_cast<long>(r) * ld_y + c0;
    __m256 t0 = _mm256_add_ps(acc[r][0], b0), t1 = _mm256_add_ps(acc[r][1], b1);
    if (mode == LinearMode::kAdd) {
      t0 = _mm256_add_ps(_mm256_loadu_ps(yp), t0);
      t1 = _mm256_add_ps(_mm256_loadu_ps(yp + 8), t1);
    }
    if (mode == LinearMode::kSetRelu) {
      t0 = _mm256_max_ps(t0, _mm256_setzero_ps());
      t1 = _mm256_max_ps(t1, _mm256_setzero_ps());
    }
    _mm256_storeu_ps(yp, t0);
    _mm256_storeu_ps(yp + 8, t1);
  }
}
constexpr int kPackedRows = 6, kPackedBlocks = 1;
#endif

#if defined(__AVX512F__) || (defined(__AVX2__) && defined(__FMA__))
using PackedTileFn = void (*)(const float*, int, int, const float*, long, int, int, float*, int,
                              const float*, LinearMode);

template <int R>
constexpr PackedTileFn packed_tile_for(int nv) {
  if constexpr (kPackedBlocks == 1) {
    (void)nv;
    return &packed_tile<R, 1>;
  } else {
    return nv == 1   ? &packed_tile<R, 1>
           : nv == 2 ? &packed_tile<R, 2>
           : nv == 3 ? &packed_tile<R, 3>
                     : &packed_tile<R, 4>;
  }
}

PackedTileFn pick_packed(int nr, int nv) {
  switch (nr) {
    case 1:
      return packed_tile_for<1>(nv);
    case 2:
      return packed_tile_for<2>(nv);
    case 3:
      return packed_tile_for<3>(nv);
    case 4:
      return packed_tile_for<4>(nv);
    case 5:
      return packed_tile_for<5>(nv);
    default:
      return packed_tile_for<6>(nv);
  }
}

void packed_linear_impl(const float* x, int ld_x, int n, int in, const float* wp, const float* b,
                        int out, float* y, int ld_y, LinearMode mode) {
  if (n <= 0 || out <= 0) return;
  const long wstride = static_cast<long>(in) * 16;  // floats per 16-column block
  for (int r0 = 0; r0 < n; r0 += kPackedRows) {
    const int nr = n - r0 < kPackedRows ? n - r0 : kPackedRows;
    const float* xr = x + static_cast<long>(r0) * ld_x;
    float* yr = y + static_cast<long>(r0) * ld_y;
    for (int c0 = 0; c0 < out; c0 += 16 * kPackedBlocks) {
      const int nvec = (out - c0 + 15) / 16;
      const int nv = nvec < kPackedBlocks ? nvec : kPackedBlocks;
      pick_packed(nr, nv)(xr, ld_x, in, wp + (c0 / 16) * wstride, wstride, c0, out, yr, ld_y, b,
                          mode);
    }
  }
}
constexpr auto kPackedLinear = &packed_linear_impl;
#else
constexpr decltype(DenseKernels::packed_linear) kPackedLinear = nullptr;
#endif

}  // namespace
}  // namespace aimppi::engine
