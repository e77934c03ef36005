// The bf16 linear kernel (AVX512_BF16: vcvtne2ps2bf16, vdpbf16ps); this file
// alone gets -mavx512bf16 (engine/CMakeLists.txt) and runs only when
// find_bf16_linear() has seen the feature (dense_dispatch.cpp).
//
// y[r, c] = sum_k x[r, k] w[c, k]: a tile of R rows x 16 NV output columns
// keeps R x NV float32 accumulators in registers; per pair of inputs p it
// loads NV packed weight vectors (16 columns x the pair) and broadcasts each
// row's pair (two bf16 in 32 bits), one vdpbf16ps per accumulator. The rows
// of a tile are rounded to bf16 once into a stack buffer and reused for
// every column tile. Inputs longer than kMaxIn are summed in chunks through
// y (float32 partial sums). Summation order depends on the sizes only.
// norm_linear normalises the rows (layer norm) in that same rounding step.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <immintrin.h>

#include <cmath>
#include <cstdint>

#include "engine/dense.hpp"
#include "engine/layer_norm_row.hpp"

namespace aimppi::engine {
namespace {

constexpr int kRows = 6;      // rows per tile
constexpr int kMaxNv = 4;     // 16-column vectors per tile
constexpr int kMaxIn = 2048;  // inputs per chunk (even)
constexpr int kMaxPairs = kMaxIn / 2;

inline __m512bh as_bh(__m512i v) {
  return (__m512bh)v;
}

// Rounds x[r, k0 .. k0 + kin) of nr rows to bf16 pairs, zero padded to a
// multiple of 16 pairs: xb[r * kMaxPairs + p] = (x[2p], x[2p + 1]).
inline void convert_rows(const float* x, int ld_x, int nr, int k0, int kin, std::uint32_t* xb) {
  for (int r = 0; r < nr; ++r) {
    const float* xr = x + static_cast<long>(r) * ld_x + k0;
    std::uint32_t* dst = xb + r * kMaxPairs;
    for (int k = 0; k < kin; k += 32) {
      const int left = kin - k;
      __m512 lo, hi;
      if (left >= 32) {
        lo = _mm512_loadu_ps(xr + k);
        hi = _mm512_loadu_ps(xr + k + 16);
      } else {
        const __mmask16 mlo =
            left >= 16 ? static_cast<__mmask16>(0xffff) : static_cast<__mmask16>((1u << left) - 1u);
        const __mmask16 mhi = left > 16 ? static_cast<__mmask16>((1u << (left - 16)) - 1u)
                                        : static_cast<__mmask16>(0);
        lo = _mm512_maskz_loadu_ps(mlo, xr + k);
        hi = _mm512_maskz_loadu_ps(mhi, xr + k + 16);
      }
      // Low 16 bf16 from the second operand: x[k .. k + 31] in order.
      _mm512_storeu_si512(dst + k / 2, (__m512i)_mm512_cvtne2ps_pbh(hi, lo));
    }
  }
}

// The layer norm's statistics of one row: its mean and 1 / sqrt(var + 1e-5)
// (two float passes, the generic layer norm's formula).
struct RowStats {
  float mean, inv_std;
};

inline RowStats row_stats(const float* xr, int in) {
  float sum = 0.0f;
  for (int k = 0; k < in; ++k) sum += xr[k];
  const float inv_d = 1.0f / static_cast<float>(in);
  const float mean = sum * inv_d;
  float var = 0.0f;
  for (int k = 0; k < in; ++k) var += (xr[k] - mean) * (xr[k] - mean);
  return {mean, 1.0f / std::sqrt(var * inv_d + 1e-5f)};
}

// As convert_rows, of the rows normalised (gain g, bias beta): at the
// shipped width by the AVX-512 layer norm's own row (layer_norm_row.hpp),
// else from RowStats per element.
inline void convert_norm_rows(const float* x, int ld_x, int nr, int in, int k0, int kin,
                              const float* g, const float* beta, const RowStats* stats,
                              std::uint32_t* xb) {
  if (in == kNormRowWidth) {
    const NormRow64 p = load_norm_row64(g, beta);
    for (int r = 0; r < nr; ++r) {
      __m512 v[4];
      norm_row64(x + static_cast<long>(r) * ld_x, p, v);
      std::uint32_t* dst = xb + r * kMaxPairs;
      _mm512_storeu_si512(dst, (__m512i)_mm512_cvtne2ps_pbh(v[1], v[0]));
      _mm512_storeu_si512(dst + 16, (__m512i)_mm512_cvtne2ps_pbh(v[3], v[2]));
    }
    return;
  }
  alignas(64) float row[32];
  for (int r = 0; r < nr; ++r) {
    const float* xr = x + static_cast<long>(r) * ld_x + k0;
    std::uint32_t* dst = xb + r * kMaxPairs;
    for (int k = 0; k < kin; k += 32) {
      const int m = kin - k < 32 ? kin - k : 32;
      for (int c = 0; c < 32; ++c) {
        const int at = k0 + k + c;
        row[c] = c < m ? (xr[k + c] - stats[r].mean) * stats[r].inv_std * g[at] + beta[at] : 0.0f;
      }
      _mm512_storeu_si512(
          dst + k / 2, (__m512i)_mm512_cvtne2ps_pbh(_mm512_load_ps(row + 16), _mm512_load_ps(row)));
    }
  }
}

struct Epilogue {
  const float* bias;  // or null
  bool add;           // y += result
  bool relu;
};

template <int R, int NV>
void tile(const std::uint32_t* xb, int kp, const std::uint16_t* wp, long wstride, int c0, int out,
          float* y, int ld_y, Epilogue ep) {
  __m512 acc[R][NV];
  for (int r = 0; r < R; ++r) {
    for (int v = 0; v < NV; ++v) acc[r][v] = _mm512_setzero_ps();
  }
  for (int p = 0; p < kp; ++p) {
    __m512bh wv[NV];
    for (int v = 0; v < NV; ++v) {
      wv[v] = as_bh(_mm512_loadu_si512(wp + v * wstride + static_cast<long>(p) * 32));
    }
    for (int r = 0; r < R; ++r) {
      const __m512bh xv = as_bh(_mm512_set1_epi32(static_cast<int>(xb[r * kMaxPairs + p])));
      for (int v = 0; v < NV; ++v) acc[r][v] = _mm512_dpbf16_ps(acc[r][v], xv, wv[v]);
    }
  }
  for (int v = 0; v < NV; ++v) {
    const int c = c0 + 16 * v;
    const int left = out - c;
    const __mmask16 m =
        left >= 16 ? static_cast<__mmask16>(0xffff) : static_cast<__mmask16>((1u << left) - 1u);
    const __m512 bv =
        ep.bias != nullptr ? _mm512_maskz_loadu_ps(m, ep.bias + c) : _mm512_setzero_ps();
    for (int r = 0; r < R; ++r) {
      float* yp = y + static_cast<long>(r) * ld_y + c;
      __m512 t = _mm512_add_ps(acc[r][v], bv);
      if (ep.add) t = _mm512_add_ps(_mm512_maskz_loadu_ps(m, yp), t);
      if (ep.relu) t = _mm512_max_ps(t, _mm512_setzero_ps());
      _mm512_mask_storeu_ps(yp, m, t);
    }
  }
}

using TileFn = void (*)(const std::uint32_t*, int, const std::uint16_t*, long, int, int, float*,
                        int, Epilogue);

template <int R>
constexpr TileFn tile_for(int nv) {
  return nv == 1 ? &tile<R, 1> : nv == 2 ? &tile<R, 2> : nv == 3 ? &tile<R, 3> : &tile<R, 4>;
}

TileFn pick(int nr, int nv) {
  switch (nr) {
    case 1:
      return tile_for<1>(nv);
    case 2:
      return tile_for<2>(nv);
    case 3:
      return tile_for<3>(nv);
    case 4:
      return tile_for<4>(nv);
    case 5:
      return tile_for<5>(nv);
    default:
      return tile_for<6>(nv);
  }
}

// Both products: norm == nullptr rounds x as it is, else the layer norm
// (gain norm[0], bias norm[1]) of each row.
void product_bf16(const float* x, int ld_x, int n, int in, const float* const* norm,
                  const std::uint16_t* wp, const float* b, int out, float* y, int ld_y,
                  LinearMode mode) {
  if (n <= 0 || out <= 0) return;
  alignas(64) std::uint32_t xb[kRows * kMaxPairs];
  RowStats stats[kRows];
  const int kpt = (in + 1) / 2;                      // pairs in all
  const long wstride = static_cast<long>(kpt) * 32;  // bf16 per 16-column block
  const int chunks = in > 0 ? (in + kMaxIn - 1) / kMaxIn : 1;
  for (int r0 = 0; r0 < n; r0 += kRows) {
    const int nr = n - r0 < kRows ? n - r0 : kRows;
    const float* xr = x + static_cast<long>(r0) * ld_x;
    float* yr = y + static_cast<long>(r0) * ld_y;
    if (norm != nullptr && in != kNormRowWidth) {
      for (int r = 0; r < nr; ++r) stats[r] = row_stats(xr + static_cast<long>(r) * ld_x, in);
    }
    for (int ci = 0; ci < chunks; ++ci) {
      const int k0 = ci * kMaxIn;
      const int kin = in - k0 < kMaxIn ? in - k0 : kMaxIn;
      const int kp = kin > 0 ? (kin + 1) / 2 : 0;
      if (kin > 0) {
        if (norm == nullptr) {
          convert_rows(xr, ld_x, nr, k0, kin, xb);
        } else {
          convert_norm_rows(xr, ld_x, nr, in, k0, kin, norm[0], norm[1], stats, xb);
        }
      }
      const Epilogue ep{ci == 0 ? b : nullptr, ci > 0 || mode == LinearMode::kAdd,
                        ci == chunks - 1 && mode == LinearMode::kSetRelu};
      for (int c0 = 0; c0 < out; c0 += 16 * kMaxNv) {
        const int nvec = (out - c0 + 15) / 16;
        const int nv = nvec < kMaxNv ? nvec : kMaxNv;
        pick(nr, nv)(xb, kp, wp + (c0 / 16) * wstride + static_cast<long>(k0 / 2) * 32, wstride, c0,
                     out, yr, ld_y, ep);
      }
    }
  }
}

void linear_bf16(const float* x, int ld_x, int n, int in, const std::uint16_t* wp, const float* b,
                 int out, float* y, int ld_y, LinearMode mode) {
  product_bf16(x, ld_x, n, in, nullptr, wp, b, out, y, ld_y, mode);
}

void norm_linear_bf16(const float* x, int ld_x, int n, int in, const float* g, const float* beta,
                      const std::uint16_t* wp, const float* b, int out, float* y, int ld_y,
                      LinearMode mode) {
  const float* const norm[2] = {g, beta};
  product_bf16(x, ld_x, n, in, norm, wp, b, out, y, ld_y, mode);
}

}  // namespace

namespace detail {

const Bf16LinearKernel& bf16_linear_avx512() {
  static constexpr Bf16LinearKernel kKernel{"avx512bf16", &linear_bf16, &norm_linear_bf16};
  return kKernel;
}

}  // namespace detail
}  // namespace aimppi::engine
