// Builds the KernelTable of one xsimd architecture. Include only from a
// simd_<isa>.cpp compiled with that architecture's flags.
#pragma once

#include "kernels/kernels.hpp"
#include "kernels/simd_disk.hpp"
#include "kernels/simd_noise.hpp"
#include "kernels/simd_polyline.hpp"
#include "kernels/simd_risk.hpp"
#include "kernels/simd_rollout.hpp"
#include "kernels/simd_tracking.hpp"
#include "kernels/simd_weights.hpp"

namespace aimppi::kernels::detail {

template <class A>
constexpr KernelTable make_simd_table(const char* isa) {
  return KernelTable{
      .isa = isa,
      .gaussian_noise = &simd_gaussian_noise<A>,
      .rollout = &simd_rollout<A>,
      .polyline_distance = &simd_polyline_distance<A>,
      .tracking_cost = &simd_tracking_cost<A>,
      .importance_weights = &simd_importance_weights<A>,
      .weighted_sum = &simd_weighted_sum<A>,
      .disk_probability = &simd_disk_probability<A>,
      .mixture_risk = &simd_mixture_risk<A>,
  };
}

}  // namespace aimppi::kernels::detail
