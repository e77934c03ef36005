// Run-time selection of a KernelTable (compiled for the baseline ISA).
#include <string_view>
#include <vector>

#include "kernels/kernels.hpp"

#if defined(AIMPPI_HAVE_X86_SIMD)
#include <xsimd/xsimd.hpp>

#include "kernels/simd.hpp"
#endif

namespace aimppi::kernels {
namespace {

#if defined(AIMPPI_HAVE_X86_SIMD)
// xsimd 8.1 reads the CPUID feature bits only; the OS must also save the
// YMM (and for AVX-512 the opmask and ZMM) state, which XCR0 reports.
unsigned long long xcr0() {
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  __asm__("cpuid" : "=a"(eax), "=b"(ebx), "=c"(ecx), "=d"(edx) : "a"(1), "c"(0));
  if (((ecx >> 27) & 1u) == 0) return 0;  // no OSXSAVE: XGETBV would fault
  unsigned lo = 0, hi = 0;
  __asm__("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
  return (static_cast<unsigned long long>(hi) << 32) | lo;
}

struct Support {
  bool sse2, avx2, avx512bw;
};

Support detect() {
  const auto cpu = xsimd::available_architectures();
  const unsigned long long xcr = xcr0();
  const bool os_avx = (xcr & 0x6) == 0x6;       // XMM and YMM state
  const bool os_avx512 = (xcr & 0xe6) == 0xe6;  // plus opmask, ZMM_Hi256, Hi16_ZMM
  return {cpu.sse2 != 0, os_avx && cpu.avx2 && cpu.fma3_avx2,
          os_avx512 && cpu.avx512f && cpu.avx512cd && cpu.avx512dq && cpu.avx512bw};
}

const Support& support() {
  static const Support kSupport = detect();
  return kSupport;
}
#endif

}  // namespace

const KernelTable* find_kernels(std::string_view isa) {
  if (isa == "scalar") return &scalar_kernels();
#if defined(AIMPPI_HAVE_X86_SIMD)
  const Support& s = support();
  if (isa == "sse2" && s.sse2) return &detail::simd_kernels_sse2();
  if (isa == "avx2" && s.avx2) return &detail::simd_kernels_avx2();
  if (isa == "avx512bw" && s.avx512bw) return &detail::simd_kernels_avx512bw();
#endif
  return nullptr;
}

const KernelTable& best_kernels() {
  static const KernelTable* const kBest = [] {
    for (const char* isa : {"avx512bw", "avx2", "sse2"}) {
      if (const KernelTable* t = find_kernels(isa)) return t;
    }
    return &scalar_kernels();
  }();
  return *kBest;
}

std::vector<const KernelTable*> usable_kernels() {
  std::vector<const KernelTable*> tables;
  for (const char* isa : {"scalar", "sse2", "avx2", "avx512bw"}) {
    if (const KernelTable* t = find_kernels(isa)) tables.push_back(t);
  }
  return tables;
}

}  // namespace aimppi::kernels
