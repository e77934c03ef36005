// What the CPU can run, detected once, and one set of names for the
// instruction-set variants of every kernel family: the planner's kernels
// (kernels/dispatch.cpp: KernelTable) and the predictor's dense products
// (engine/dense_dispatch.cpp: DenseKernels) both dispatch through here.
//
// A variant is usable when the CPU reports its features (CPUID) and the
// operating system saves the register state they need (XCR0 through
// XGETBV): AVX2 needs the YMM state, AVX-512 also the opmask and ZMM state.
// Thread-safety: detection runs once, on first use (a function-local
// static); everything after reads constants.
#pragma once

#include <cstdint>
#include <string_view>

namespace aimppi::cpu {

enum class Isa : std::uint8_t {
  kScalar = 0,  // plain C++ (the kernels' reference)
  kSse2,        // the x86-64 baseline
  kAvx2,        // AVX2 + FMA
  kAvx512,      // AVX-512 F, CD, DQ, BW and VL
};

// "scalar", "sse2", "avx2", "avx512" (constexpr: kernel tables are named
// with it at compile time).
constexpr std::string_view name(Isa isa) {
  switch (isa) {
    case Isa::kScalar:
      return "scalar";
    case Isa::kSse2:
      return "sse2";
    case Isa::kAvx2:
      return "avx2";
    case Isa::kAvx512:
      return "avx512";
  }
  return "unknown";
}
// The variant of that name; false for any other name.
bool parse(std::string_view name, Isa* out);

// True when this CPU (and OS) can run code built for `isa`.
bool supported(Isa isa);
// AVX512_BF16 (the predictor's bf16 products), on top of kAvx512.
bool has_avx512_bf16();
// The instruction set the compiler's baseline flags target (what files
// without ISA flags run): kSse2 on x86-64, kScalar elsewhere.
constexpr Isa baseline() {
#if defined(__x86_64__)
  return Isa::kSse2;
#else
  return Isa::kScalar;
#endif
}

}  // namespace aimppi::cpu
