// The scalar KernelTable.
#include "kernels/scalar.hpp"

namespace aimppi::kernels {

const KernelTable& scalar_kernels() {
  static constexpr KernelTable kTable{
      "scalar",
      &detail::scalar_gaussian_noise,
      &detail::scalar_rollout,
      &detail::scalar_polyline_distance,
      &detail::scalar_tracking_cost,
      &detail::scalar_importance_weights,
      &detail::scalar_weighted_sum,
      &detail::scalar_disk_probability,
      &detail::scalar_mixture_risk,
  };
  return kTable;
}

}  // namespace aimppi::kernels
