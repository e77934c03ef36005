// Run-time choice of the dense kernels (compiled for the baseline ISA).
#include <cstdint>
#include <cstring>
#include <string_view>
#include <vector>

#include "engine/dense.hpp"

namespace aimppi::engine {
namespace {

#if defined(AIMPPI_ENGINE_X86_ISA)
struct Support {
  bool avx2 = false, avx512 = false, avx512_bf16 = false;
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
  if (s.avx512) {
    // AVX512_BF16: CPUID.(EAX=7, ECX=1):EAX bit 5 (leaf 7 must exist).
    __asm__("cpuid" : "=a"(eax), "=b"(ebx), "=c"(ecx), "=d"(edx) : "a"(0), "c"(0));
    if (eax >= 7) {
      __asm__("cpuid" : "=a"(eax), "=b"(ebx), "=c"(ecx), "=d"(edx) : "a"(7), "c"(1));
      s.avx512_bf16 = ((eax >> 5) & 1u) != 0;
    }
  }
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

std::uint16_t float_to_bf16(float f) {
  std::uint32_t u = 0;
  std::memcpy(&u, &f, sizeof(u));
  if ((u & 0x7fffffffu) > 0x7f800000u) return static_cast<std::uint16_t>((u >> 16) | 0x40u);
  u += 0x7fffu + ((u >> 16) & 1u);
  return static_cast<std::uint16_t>(u >> 16);
}

void pack_bf16_weights(const float* w, int out, int in, std::uint16_t* wp) {
  const int kp = (in + 1) / 2;
  for (int cb = 0; cb < (out + 15) / 16; ++cb) {
    for (int p = 0; p < kp; ++p) {
      std::uint16_t* dst = wp + (static_cast<std::size_t>(cb) * kp + p) * 32;
      for (int j = 0; j < 16; ++j) {
        const int o = cb * 16 + j;
        for (int e = 0; e < 2; ++e) {
          const int k = 2 * p + e;
          dst[2 * j + e] =
              o < out && k < in ? float_to_bf16(w[static_cast<std::size_t>(o) * in + k]) : 0;
        }
      }
    }
  }
}

const Bf16LinearKernel* find_bf16_linear() {
#if defined(AIMPPI_ENGINE_X86_ISA)
  if (support().avx512_bf16) return &detail::bf16_linear_avx512();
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
