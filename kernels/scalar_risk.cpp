// Scalar reference of mixture_risk (see kernels.hpp): per ego pose and
// mixture component, the least distance between an ego circle centre and
// the component's mean agent circle centre gives the pair disk nearest the
// mean; its probability comes from the disk kernel's reference (or the
// table), evaluated from the rim offset t = (d - R) / sigma.
#include <algorithm>
#include <cmath>

#include "kernels/disk_tables.hpp"
#include "kernels/scalar.hpp"

namespace aimppi::kernels {

int disk_table_rim(double b, int per_sigma) {
  const double deep = std::min(std::max(b, 0.0), static_cast<double>(detail::kDiskHalfWidth));
  return static_cast<int>(std::ceil(deep * per_sigma)) + 1;
}

int disk_table_size(double b, int per_sigma) {
  return disk_table_rim(b, per_sigma) +
         static_cast<int>(std::ceil(detail::kDiskHalfWidth * per_sigma)) + 2;
}

void build_disk_table(double b, int per_sigma, float* table, int size) {
  const int rim = disk_table_rim(b, per_sigma);
  for (int j = 0; j < size; ++j) {
    const double t = static_cast<double>(j - rim) / per_sigma;
    // Below a = 0 (small b) the entries continue P's even extension in a.
    const double a = b + t;
    table[j] = static_cast<float>(a >= 0.0 ? detail::disk_probability_gap(a, -t)
                                           : detail::disk_probability_gap(-a, b + a));
  }
  if (size > 0) table[size - 1] = 0.0f;
}

void tabulate_disk(RiskGeometry& g, int per_sigma, std::vector<float>& table) {
  const double b = static_cast<double>(g.ego_radius + g.agent_radius) / g.sigma;
  table.assign(static_cast<std::size_t>(disk_table_size(b, per_sigma)), 0.0f);
  build_disk_table(b, per_sigma, table.data(), static_cast<int>(table.size()));
  g.table = table.data();
  g.table_size = static_cast<int>(table.size());
  g.table_rim = disk_table_rim(b, per_sigma);
  g.table_inv_step = static_cast<float>(per_sigma);
}

}  // namespace aimppi::kernels

namespace aimppi::kernels::detail {

double disk_table_lookup(const RiskGeometry& g, float t) {
  const float q = t * g.table_inv_step;
  const float end = static_cast<float>(g.table_size - 1 - g.table_rim);
  if (!(q < end)) return q == q ? 0.0 : NAN;
  const float fl = std::floor(q);
  const int j = g.table_rim + static_cast<int>(fl);
  if (j < 0) return g.table[0];
  const float f = q - fl;
  return g.table[j] + f * (static_cast<double>(g.table[j + 1]) - g.table[j]);
}

void scalar_mixture_risk(const RiskGeometry& g, const float* ex, const float* ey, const float* ec,
                         const float* es, int n, const float* ax, const float* ay, const float* ac,
                         const float* as, const float* w, int hyps, float* p, float* survival) {
  const float inv_sigma = static_cast<float>(1.0 / g.sigma);
  const float r_pair = g.ego_radius + g.agent_radius;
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
      // The rim offset from d - R (exact in float near the rim), not a - b.
      const float d = std::sqrt(d2_min);
      const float t = (d - r_pair) * inv_sigma;
      acc +=
          static_cast<double>(w[h]) *
          (g.table != nullptr ? disk_table_lookup(g, t) : disk_probability_gap(d * inv_sigma, -t));
    }
    const float pi = static_cast<float>(acc > 1.0 ? 1.0 : acc);
    p[i] = pi;
    survival[i] *= 1.0f - pi;
  }
}

}  // namespace aimppi::kernels::detail
