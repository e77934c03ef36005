// The avx2 KernelTable (xsimd::fma3<xsimd::avx2>); this file alone is compiled with the
// matching ISA flags (kernels/CMakeLists.txt).

// Rename xsimd for this TU alone (before any include): xsimd has non-template
// inline functions (xsimd::detail::__kernel_rem_pio2, the large-argument
// sin/cos reduction) that every simd_<isa>.cpp would otherwise emit under one
// name, compiled with its own ISA flags; the linker keeps one copy for all
// variants, which could then run AVX-512 code on a CPU without it.
#define xsimd aimppi_xsimd_avx2

#include "kernels/simd.hpp"
#include "kernels/simd_table.hpp"

namespace aimppi::kernels::detail {

const KernelTable& simd_kernels_avx2() {
  static constexpr KernelTable kTable = make_simd_table<xsimd::fma3<xsimd::avx2>>("avx2");
  return kTable;
}

}  // namespace aimppi::kernels::detail
