// The baseline dense kernels, compiled for the project's baseline ISA (no
// extra flags): the fallback on any CPU.

// Rename Eigen for this TU alone (before any include), as the ISA variants
// do: each variant's Eigen instantiations then keep their own names.
#define Eigen aimppi_eigen_baseline

#include "engine/dense_impl.hpp"

namespace aimppi::engine::detail {

// Named as cpu::name(cpu::baseline()) names the compiler's baseline.
#if defined(__x86_64__)
constexpr const char* kBaselineName = "sse2";
#else
constexpr const char* kBaselineName = "scalar";
#endif

const DenseKernels& dense_kernels_baseline() {
  static constexpr DenseKernels kTable = make_dense_kernels(kBaselineName);
  return kTable;
}

}  // namespace aimppi::engine::detail
