// The SIMD kernel tables, one per translation unit simd_<isa>.cpp (private).
// Only call one after checking that the CPU supports its instructions.
#pragma once

#include "kernels/kernels.hpp"

namespace aimppi::kernels::detail {

const KernelTable& simd_kernels_sse2();
const KernelTable& simd_kernels_avx2();    // xsimd::fma3<xsimd::avx2>
const KernelTable& simd_kernels_avx512();  // xsimd::avx512bw: AVX-512 F, CD, DQ, BW, VL

}  // namespace aimppi::kernels::detail
