// The baseline dense kernels, compiled for the project's baseline ISA (no
// extra flags): the fallback on any CPU.

// Rename Eigen for this TU alone (before any include), as the ISA variants
// do: each variant's Eigen instantiations then keep their own names.
#define Eigen aimppi_eigen_baseline

#include "engine/dense_impl.hpp"
#include "kernels/cpu_features.hpp"

namespace aimppi::engine::detail {

const DenseKernels& dense_kernels_baseline() {
  // Named after the compiler's baseline ISA (cpu::baseline(); literals are
  // null-terminated, so data() is a C string).
  static constexpr DenseKernels kTable = make_dense_kernels(cpu::name(cpu::baseline()).data());
  return kTable;
}

}  // namespace aimppi::engine::detail
