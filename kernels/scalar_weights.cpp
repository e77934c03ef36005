// Scalar references of importance_weights and weighted_sum. Sums run in
// double so the reference is accurate to a few float ulps.
#include <cmath>
#include <limits>

#include "kernels/scalar.hpp"

namespace aimppi::kernels::detail {

WeightsSummary scalar_importance_weights(const float* cost, int n, float temperature, float* w) {
  float rho = std::numeric_limits<float>::infinity();
  int finite = 0;
  for (int i = 0; i < n; ++i) {
    if (std::isfinite(cost[i])) {
      ++finite;
      if (cost[i] < rho) rho = cost[i];
    }
  }
  if (finite == 0) {
    // Nothing to prefer: uniform weights, rho = +inf, eta = 0, ess = n.
    for (int i = 0; i < n; ++i) w[i] = 1.0f / static_cast<float>(n);
    return {rho, 0.0f, static_cast<float>(n)};
  }
  // The argmin contributes exp(0) = 1, so eta >= 1 for any temperature.
  double eta = 0.0;
  for (int i = 0; i < n; ++i) {
    const float e = std::isfinite(cost[i]) ? std::exp((rho - cost[i]) / temperature) : 0.0f;
    w[i] = e;
    eta += e;
  }
  const float eta_f = static_cast<float>(eta);
  const float inv_eta = 1.0f / eta_f;
  double sum_w2 = 0.0;
  for (int i = 0; i < n; ++i) {
    w[i] *= inv_eta;
    sum_w2 += static_cast<double>(w[i]) * w[i];
  }
  return {rho, eta_f, static_cast<float>(1.0 / sum_w2)};
}

void scalar_weighted_sum(const float* w, const float* rows, int n, int row_count, int stride,
                         float* out) {
  for (int r = 0; r < row_count; ++r) {
    const float* row = rows + static_cast<long long>(r) * stride;
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += static_cast<double>(w[i]) * row[i];
    out[r] = static_cast<float>(sum);
  }
}

}  // namespace aimppi::kernels::detail
