// Scalar reference of mixture_risk (see kernels.hpp): per ego pose and
// mixture component, the least distance between an ego circle centre and
// the component's mean agent circle centre gives the pair disk nearest the
// mean; its probability comes from the disk kernel's reference.
#include <algorithm>
#include <cmath>

#include "kernels/scalar.hpp"

namespace aimppi::kernels {

int disk_table_size(float b, int per_sigma) {
  return static_cast<int>(std::ceil((std::max(b, 0.0f) + 6.5f) * per_sigma)) + 2;
}

void build_disk_table(float b, int per_sigma, float* table, int size) {
  for (int j = 0; j < size; ++j) {
    table[j] = static_cast<float>(
        detail::disk_probability_reference(static_cast<double>(j) / per_sigma, b));
  }
  if (size > 0) table[size - 1] = 0.0f;
}

}  // namespace aimppi::kernels

namespace aimppi::kernels::detail {

double disk_table_lookup(const RiskGeometry& g, double a) {
  const double x = a * g.table_inv_step;
  if (!(x < static_cast<double>(g.table_size - 1))) return x == x ? 0.0 : NAN;
  const int j = static_cast<int>(x);
  const double f = x - j;
  return g.table[j] + f * (static_cast<double>(g.table[j + 1]) - g.table[j]);
}

void scalar_mixture_risk(const RiskGeometry& g, const float* ex, const float* ey, const float* ec,
                         const float* es, int n, const float* ax, const float* ay, const float* ac,
                         const float* as, const float* w, int hyps, float* p, float* survival) {
  const float inv_sigma = 1.0f / g.sigma;
  const float b_norm = (g.ego_radius + g.agent_radius) * inv_sigma;
  for (int i = 0; i < n; ++i) {
    double acc = 0.0;
    for (int h = 0; h < hyps; ++h) {
      float d2_min = INFINITY;
      for (int e = 0; e < g.ego_circles; ++e) {
        const float cx = ex[i] + g.ego_offsets[e] * ec[i];
        const float cy = ey[i] + g.ego_offsets[e] * es[i];
        for (int a = 0; a < g.agent_circles; ++a) {
          const float dx = ax[h] + g.agent_offsets[a] * ac[h] - cx;
          const float dy = ay[h] + g.agent_offsets[a] * as[h] - cy;
          const float d2 = dx * dx + dy * dy;
          d2_min = d2 < d2_min ? d2 : d2_min;
        }
      }
      const double a_norm = std::sqrt(static_cast<double>(d2_min)) * inv_sigma;
      acc += static_cast<double>(w[h]) * (g.table != nullptr
                                              ? disk_table_lookup(g, a_norm)
                                              : disk_probability_reference(a_norm, b_norm));
    }
    const float pi = static_cast<float>(acc > 1.0 ? 1.0 : acc);
    p[i] = pi;
    survival[i] *= 1.0f - pi;
  }
}

}  // namespace aimppi::kernels::detail
