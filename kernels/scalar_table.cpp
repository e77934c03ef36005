// The scalar KernelTable.
#include "kernels/scalar.hpp"

namespace aimppi::kernels {

const KernelTable& scalar_kernels() {
  static constexpr KernelTable kTable{
      .isa = "scalar",
      .gaussian_noise = &detail::scalar_gaussian_noise,
      .rollout = &detail::scalar_rollout,
      .polyline_distance = &detail::scalar_polyline_distance,
      .tracking_cost = &detail::scalar_tracking_cost,
      .importance_weights = &detail::scalar_importance_weights,
      .weighted_sum = &detail::scalar_weighted_sum,
      .disk_probability = &detail::scalar_disk_probability,
      .mixture_risk = &detail::scalar_mixture_risk,
  };
  return kTable;
}

}  // namespace aimppi::kernels
