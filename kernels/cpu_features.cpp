// Compiled without ISA flags: it must run on every CPU it is asked about.
#include "kernels/cpu_features.hpp"

namespace aimppi::cpu {

namespace {

struct Features {
  bool sse2 = false, avx2 = false, avx512 = false, avx512_bf16 = false;
};

#if defined(__x86_64__) || defined(__i386__)
void cpuid(unsigned leaf, unsigned sub, unsigned r[4]) {
  __asm__("cpuid" : "=a"(r[0]), "=b"(r[1]), "=c"(r[2]), "=d"(r[3]) : "a"(leaf), "c"(sub));
}

Features detect() {
  Features f;
  __builtin_cpu_init();
  f.sse2 = __builtin_cpu_supports("sse2");
  unsigned r[4] = {};
  cpuid(1, 0, r);
  if (((r[2] >> 27) & 1u) == 0) return f;  // no OSXSAVE: XGETBV would fault
  unsigned lo = 0, hi = 0;
  __asm__("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
  const unsigned long long xcr0 = (static_cast<unsigned long long>(hi) << 32) | lo;
  const bool os_avx = (xcr0 & 0x6) == 0x6;       // XMM and YMM state
  const bool os_avx512 = (xcr0 & 0xe6) == 0xe6;  // plus opmask, ZMM_Hi256, Hi16_ZMM
  f.avx2 = os_avx && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  f.avx512 = f.avx2 && os_avx512 && __builtin_cpu_supports("avx512f") &&
             __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl");
  if (f.avx512) {
    // AVX512_BF16: CPUID.(EAX=7, ECX=1):EAX bit 5 (leaf 7 must exist).
    cpuid(0, 0, r);
    if (r[0] >= 7) {
      cpuid(7, 1, r);
      f.avx512_bf16 = ((r[0] >> 5) & 1u) != 0;
    }
  }
  return f;
}
#else
Features detect() {
  return {};
}
#endif

const Features& features() {
  static const Features kFeatures = detect();
  return kFeatures;
}

}  // namespace

bool parse(std::string_view text, Isa* out) {
  for (Isa isa : {Isa::kScalar, Isa::kSse2, Isa::kAvx2, Isa::kAvx512}) {
    if (text == name(isa)) {
      *out = isa;
      return true;
    }
  }
  return false;
}

bool supported(Isa isa) {
  const Features& f = features();
  switch (isa) {
    case Isa::kScalar:
      return true;
    case Isa::kSse2:
      return f.sse2;
    case Isa::kAvx2:
      return f.avx2;
    case Isa::kAvx512:
      return f.avx512;
  }
  return false;
}

bool has_avx512_bf16() {
  return features().avx512_bf16;
}

}  // namespace aimppi::cpu
