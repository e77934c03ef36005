// The avx2 dense kernels; this file alone gets the matching ISA flags
// (engine/CMakeLists.txt).
#if defined(__GNUC__) && !defined(__clang__)
// GCC 12 reports the deliberate self-initialisation inside _mm512_undefined_*
// as uninitialised use once inlined (GCC bug 105593).
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

// Rename Eigen for this TU alone (before any include): Eigen's templates are
// instantiated here with this TU's ISA flags, and under one shared name the
// linker would keep a single copy for every variant, which could run AVX-512
// code on a CPU without it.
#define Eigen aimppi_eigen_avx2

#include "engine/dense_impl.hpp"

namespace aimppi::engine::detail {

const DenseKernels& dense_kernels_avx2() {
  static constexpr DenseKernels kTable = make_dense_kernels("avx2");
  return kTable;
}

}  // namespace aimppi::engine::detail
