// Run-time choice of the dense kernels (compiled for the baseline ISA).
#include <cstdint>
#include <cstring>
#include <string_view>
#include <vector>

#include "engine/dense.hpp"
#include "kernels/cpu_features.hpp"

namespace aimppi::engine {

// What the CPU supports: kernels/cpu_features.hpp, shared with the planner's
// kernels; the names are cpu::name()'s.
const DenseKernels* find_dense_kernels(std::string_view name) {
  cpu::Isa isa;
  if (!cpu::parse(name, &isa) || !cpu::supported(isa)) return nullptr;
  if (isa == cpu::baseline()) return &detail::dense_kernels_baseline();
#if defined(AIMPPI_ENGINE_X86_ISA)
  if (isa == cpu::Isa::kAvx2) return &detail::dense_kernels_avx2();
  if (isa == cpu::Isa::kAvx512) return &detail::dense_kernels_avx512();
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

void pack_f32_weights(const float* w, int out, int in, float* wp) {
  for (int cb = 0; cb < (out + 15) / 16; ++cb) {
    for (int k = 0; k < in; ++k) {
      float* dst = wp + (static_cast<std::size_t>(cb) * in + k) * 16;
      for (int j = 0; j < 16; ++j) {
        const int o = cb * 16 + j;
        dst[j] = o < out ? w[static_cast<std::size_t>(o) * in + k] : 0.0f;
      }
    }
  }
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
  if (cpu::supported(cpu::Isa::kAvx512) && cpu::has_avx512_bf16()) {
    return &detail::bf16_linear_avx512();
  }
#endif
  return nullptr;
}

const DenseKernels& best_dense_kernels() {
  static const DenseKernels* const kBest = [] {
    for (cpu::Isa isa : {cpu::Isa::kAvx512, cpu::Isa::kAvx2}) {
      if (const DenseKernels* k = find_dense_kernels(cpu::name(isa))) return k;
    }
    return &detail::dense_kernels_baseline();
  }();
  return *kBest;
}

std::vector<const DenseKernels*> usable_dense_kernels() {
  std::vector<const DenseKernels*> out;
  for (cpu::Isa isa : {cpu::baseline(), cpu::Isa::kAvx2, cpu::Isa::kAvx512}) {
    if (const DenseKernels* k = find_dense_kernels(cpu::name(isa))) out.push_back(k);
  }
  return out;
}

}  // namespace aimppi::engine
