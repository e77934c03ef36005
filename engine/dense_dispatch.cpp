// Run-time choice of the dense kernels (compiled for the baseline ISA).
#include <string_view>
#include <vector>

#include "engine/dense.hpp"

namespace aimppi::engine {
namespace {

#if defined(AIMPPI_ENGINE_X86_ISA)
struct Support {
  bool avx2 = false, avx512 = false;
};

// CPUID feature bits and, through XCR0, whether the OS saves the wider
// register state.
Support detect() {
  Support s;
  __builtin_cpu_init();
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  __asm__("cpuid" : "=a"(eax), "=b"(ebx), "=c"(ecx), "=d"(edx) : "a"(1), "c"(0));
  if (((ecx >> 27) & 1u) == 0) return s;  // no OSXSAVE
  unsigned lo = 0, hi = 0;
  __asm__("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
  const unsigned long long xcr = (static_cast<unsigned long long>(hi) << 32) | lo;
  const bool os_avx = (xcr & 0x6) == 0x6;
  const bool os_avx512 = (xcr & 0xe6) == 0xe6;
  s.avx2 = os_avx && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  s.avx512 = s.avx2 && os_avx512 && __builtin_cpu_supports("avx512f") &&
             __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512cd");
  return s;
}

const Support& support() {
  static const Support kSupport = detect();
  return kSupport;
}
#endif

}  // namespace

const DenseKernels* find_dense_kernels(std::string_view isa) {
  if (isa == "baseline") return &detail::dense_kernels_baseline();
#if defined(AIMPPI_ENGINE_X86_ISA)
  if (isa == "avx2" && support().avx2) return &detail::dense_kernels_avx2();
  if (isa == "avx512" && support().avx512) return &detail::dense_kernels_avx512();
#endif
  return nullptr;
}

const DenseKernels& best_dense_kernels() {
  static const DenseKernels* const kBest = [] {
    for (const char* isa : {"avx512", "avx2"}) {
      if (const DenseKernels* k = find_dense_kernels(isa)) return k;
    }
    return &detail::dense_kernels_baseline();
  }();
  return *kBest;
}

std::vector<const DenseKernels*> usable_dense_kernels() {
  std::vector<const DenseKernels*> out;
  for (const char* isa : {"baseline", "avx2", "avx512"}) {
    if (const DenseKernels* k = find_dense_kernels(isa)) out.push_back(k);
  }
  return out;
}

}  // namespace aimppi::engine
