// The avx512 KernelTable (xsimd::avx512bw); this file alone is compiled with the
// matching ISA flags (kernels/CMakeLists.txt).
// GCC 12 reports the deliberate self-initialisation inside _mm512_undefined_*
// (avx512fintrin.h) as uninitialised use once inlined (GCC bug 105593).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

// Rename xsimd for this TU alone (before any include): xsimd has non-template
// inline functions (xsimd::detail::__kernel_rem_pio2, the large-argument
// sin/cos reduction) that every simd_<isa>.cpp would otherwise emit under one
// name, compiled with its own ISA flags; the linker keeps one copy for all
// variants, which could then run AVX-512 code on a CPU without it.
#define xsimd aimppi_xsimd_avx512bw

#include "kernels/simd.hpp"
#include "kernels/simd_table.hpp"

namespace aimppi::kernels::detail {

const KernelTable& simd_kernels_avx512() {
  static constexpr KernelTable kTable = make_simd_table<xsimd::avx512bw>("avx512");
  return kTable;
}

}  // namespace aimppi::kernels::detail
