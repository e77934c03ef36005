// Run-time selection of a KernelTable (compiled for the baseline ISA); what
// the CPU supports comes from kernels/cpu_features.hpp.
#include <string_view>
#include <vector>

#include "kernels/cpu_features.hpp"
#include "kernels/kernels.hpp"

#if defined(AIMPPI_HAVE_X86_SIMD)
#include "kernels/simd.hpp"
#endif

namespace aimppi::kernels {

namespace {

// The table built for `isa`, whether or not this CPU can run it.
const KernelTable* table_of(cpu::Isa isa) {
  switch (isa) {
    case cpu::Isa::kScalar:
      return &scalar_kernels();
#if defined(AIMPPI_HAVE_X86_SIMD)
    case cpu::Isa::kSse2:
      return &detail::simd_kernels_sse2();
    case cpu::Isa::kAvx2:
      return &detail::simd_kernels_avx2();
    case cpu::Isa::kAvx512:
      return &detail::simd_kernels_avx512();
#endif
    default:
      return nullptr;
  }
}

constexpr cpu::Isa kWidestFirst[] = {cpu::Isa::kAvx512, cpu::Isa::kAvx2, cpu::Isa::kSse2,
                                     cpu::Isa::kScalar};

}  // namespace

const KernelTable* find_kernels(std::string_view name) {
  cpu::Isa isa;
  if (!cpu::parse(name, &isa) || !cpu::supported(isa)) return nullptr;
  return table_of(isa);
}

const KernelTable& best_kernels() {
  static const KernelTable* const kBest = [] {
    for (cpu::Isa isa : kWidestFirst) {
      if (const KernelTable* t = find_kernels(cpu::name(isa))) return t;
    }
    return &scalar_kernels();
  }();
  return *kBest;
}

std::vector<const KernelTable*> usable_kernels() {
  std::vector<const KernelTable*> tables;
  for (auto it = std::rbegin(kWidestFirst); it != std::rend(kWidestFirst); ++it) {
    if (const KernelTable* t = find_kernels(cpu::name(*it))) tables.push_back(t);
  }
  return tables;
}

}  // namespace aimppi::kernels
