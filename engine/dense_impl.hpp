// Implementation of the dense kernels, included once by each dense_<isa>.cpp
// after it has renamed the Eigen namespace (see there). Everything here has
// internal linkage: the per-ISA copies never meet at link time.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#if defined(__AVX2__) || defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "engine/dense.hpp"
#include "engine/layer_norm_row.hpp"

namespace aimppi::engine {
namespace {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MapMat = Eigen::Map<RowMatrix, Eigen::Unaligned, Eigen::OuterStride<>>;
using MapConstMat = Eigen::Map<const RowMatrix, Eigen::Unaligned, Eigen::OuterStride<>>;
using MapConstRow = Eigen::Map<const Eigen::RowVectorXf>;
using MapArray = Eigen::Map<Eigen::ArrayXf>;

// Eigen's product packs blocks of kc x mc (lhs) and kc x nc (rhs) floats on
// the stack while they fit EIGEN_STACK_ALLOCATION_LIMIT (128 KiB) and on the
// heap beyond. Splitting rows and columns so that depth x chunk stays under
// that keeps every product allocation-free. The split depends on the sizes
// only, so results stay independent of the thread.
constexpr long kPackFloats = 24 * 1024;

void linear_impl(const float* x, int ld_x, int n, int in, const float* w, const float* b, int out,
                 float* y, int ld_y, LinearMode mode) {
  if (n <= 0 || out <= 0) return;
  const long depth = in > 0 ? in : 1;
  const int chunk = static_cast<int>(kPackFloats / depth > 16 ? kPackFloats / depth : 16);
  for (int c0 = 0; c0 < out; c0 += chunk) {
    const int nc = out - c0 < chunk ? out - c0 : chunk;
    const MapConstMat wt(w + static_cast<long>(c0) * in, nc, in, Eigen::OuterStride<>(in));
    for (int r0 = 0; r0 < n; r0 += chunk) {
      const int nr = n - r0 < chunk ? n - r0 : chunk;
      const MapConstMat xm(x + static_cast<long>(r0) * ld_x, nr, in, Eigen::OuterStride<>(ld_x));
      MapMat ym(y + static_cast<long>(r0) * ld_y + c0, nr, nc, Eigen::OuterStride<>(ld_y));
      // Set: start from the bias and accumulate (saves the product's own
      // zeroing pass and a separate bias pass).
      if (mode != LinearMode::kAdd) {
        for (int r = 0; r < nr; ++r) {
          float* yr = y + static_cast<long>(r0 + r) * ld_y + c0;
          if (b != nullptr) {
            for (int c = 0; c < nc; ++c) yr[c] = b[c0 + c];
          } else {
            for (int c = 0; c < nc; ++c) yr[c] = 0.0f;
          }
        }
      } else if (b != nullptr) {
        ym.rowwise() += MapConstRow(b + c0, nc);
      }
      ym.noalias() += xm * wt.transpose();
      if (mode == LinearMode::kSetRelu) ym = ym.cwiseMax(0.0f);
    }
  }
}

void layer_norm_impl(const float* x, int ld_x, int n, int d, const float* g, const float* b,
                     float* y, int ld_y) {
  const float inv_d = 1.0f / static_cast<float>(d);
#if defined(__AVX512F__)
  if (d == kNormRowWidth) {
    // The shipped width: a row in four registers, one pass over memory.
    const NormRow64 p = load_norm_row64(g, b);
    for (int i = 0; i < n; ++i) {
      float* yi = y + static_cast<long>(i) * ld_y;
      __m512 r[4];
      norm_row64(x + static_cast<long>(i) * ld_x, p, r);
      for (int v = 0; v < 4; ++v) _mm512_storeu_ps(yi + 16 * v, r[v]);
    }
    return;
  }
#endif
  for (int i = 0; i < n; ++i) {
    const float* xi = x + static_cast<long>(i) * ld_x;
    float* yi = y + static_cast<long>(i) * ld_y;
    float sum = 0.0f;
#pragma omp simd reduction(+ : sum)
    for (int k = 0; k < d; ++k) sum += xi[k];
    const float mean = sum * inv_d;
    float var = 0.0f;
#pragma omp simd reduction(+ : var)
    for (int k = 0; k < d; ++k) var += (xi[k] - mean) * (xi[k] - mean);
    const float rs = 1.0f / std::sqrt(var * inv_d + 1e-5f);
#pragma omp simd
    for (int k = 0; k < d; ++k) yi[k] = (xi[k] - mean) * rs * g[k] + b[k];
  }
}

void gate_impl(float* z, int ld_z, const float* agg, int ld_agg, int n, int d) {
  if (n <= 0) return;
  MapMat zm(z, n, d, Eigen::OuterStride<>(ld_z));
  const MapConstMat am(agg, n, d, Eigen::OuterStride<>(ld_agg));
  // sigmoid(z) = 1 / (1 + exp(-z)): exp overflows to inf for very negative z
  // and the quotient is then exactly 0, as it should be.
  zm.array() = am.array() / (1.0f + (-zm.array()).exp());
}

template <int EH>
void edge_encode_fixed(const float* f, int m, const float* wt, const float* b, float* e) {
  for (int j = 0; j < m; ++j) {
    const float* fj = f + j * 6;
    float acc[EH];
#pragma omp simd
    for (int c = 0; c < EH; ++c) acc[c] = b[c];
    for (int q = 0; q < 6; ++q) {
      const float fq = fj[q];
#pragma omp simd
      for (int c = 0; c < EH; ++c) acc[c] += fq * wt[q * EH + c];
    }
    float* ej = e + static_cast<long>(j) * EH;
#pragma omp simd
    for (int c = 0; c < EH; ++c) ej[c] = acc[c] > 0.0f ? acc[c] : 0.0f;
  }
}

void edge_encode_impl(const float* f, int m, const float* wt, const float* b, int eh, float* e) {
  if (eh == 16) {
    edge_encode_fixed<16>(f, m, wt, b, e);
    return;
  }
  for (int j = 0; j < m; ++j) {
    const float* fj = f + j * 6;
    float* ej = e + static_cast<long>(j) * eh;
#pragma omp simd
    for (int c = 0; c < eh; ++c) ej[c] = b[c];
    for (int q = 0; q < 6; ++q) {
      const float fq = fj[q];
      const float* wq = wt + q * eh;
#pragma omp simd
      for (int c = 0; c < eh; ++c) ej[c] += fq * wq[c];
    }
#pragma omp simd
    for (int c = 0; c < eh; ++c) ej[c] = ej[c] > 0.0f ? ej[c] : 0.0f;
  }
}

}  // namespace
}  // namespace aimppi::engine

#include "engine/dense_attention_impl.hpp"
#include "engine/dense_packed_impl.hpp"
#include "engine/dense_select_impl.hpp"

namespace aimppi::engine {
namespace {

constexpr DenseKernels make_dense_kernels(const char* isa) {
  return DenseKernels{.isa = isa,
                      .linear = &linear_impl,
                      .packed_linear = kPackedLinear,
                      .layer_norm = &layer_norm_impl,
                      .attention = &attention_impl,
                      .gate = &gate_impl,
                      .edge_encode = &edge_encode_impl,
                      .squared_distance = &squared_distance_impl,
                      .nearest = &nearest_impl,
                      .select = &select_impl};
}

}  // namespace
}  // namespace aimppi::engine
