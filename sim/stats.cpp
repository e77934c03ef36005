#include "aimppi/sim/stats.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "aimppi/sim/random.hpp"

namespace aimppi::sim {

namespace {
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
}  // namespace

Interval wilson(int k, int n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double p = static_cast<double>(k) / n;
  const double z2 = z * z;
  const double denom = 1.0 + z2 / n;
  const double centre = (p + z2 / (2.0 * n)) / denom;
  const double half = z * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n)) / denom;
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

double auc(const std::vector<double>& score, const std::vector<bool>& label) {
  if (score.size() != label.size()) return kNan;
  // Rank-sum with average ranks for ties: O(n log n).
  std::vector<std::size_t> order(score.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return score[a] < score[b]; });
  double rank_sum = 0.0;
  std::size_t pos = 0, neg = 0;
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j < order.size() && score[order[j]] == score[order[i]]) ++j;
    const double rank = 0.5 * static_cast<double>(i + j + 1);  // ranks i+1 .. j averaged
    for (std::size_t t = i; t < j; ++t) {
      if (label[order[t]]) {
        rank_sum += rank;
        ++pos;
      } else {
        ++neg;
      }
    }
    i = j;
  }
  if (pos == 0 || neg == 0) return kNan;
  const double np = static_cast<double>(pos), nn = static_cast<double>(neg);
  return (rank_sum - np * (np + 1.0) / 2.0) / (np * nn);
}

Interval auc_bootstrap(const std::vector<double>& score, const std::vector<bool>& label,
                       int resamples, std::uint64_t seed, double level) {
  const std::size_t n = score.size();
  if (n == 0 || n != label.size() || resamples < 1) return {kNan, kNan};
  Rng rng(seed);
  std::vector<double> values, s(n);
  std::vector<bool> l(n);
  for (int r = 0; r < resamples; ++r) {
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = rng.index(static_cast<std::uint32_t>(n));
      s[i] = score[j];
      l[i] = label[j];
    }
    const double a = auc(s, l);
    if (!std::isnan(a)) values.push_back(a);
  }
  if (values.empty()) return {kNan, kNan};
  std::sort(values.begin(), values.end());
  const auto at = [&](double q) {
    const double x = q * static_cast<double>(values.size() - 1);
    const std::size_t i = static_cast<std::size_t>(x);
    const double f = x - static_cast<double>(i);
    return i + 1 < values.size() ? values[i] * (1.0 - f) + values[i + 1] * f : values[i];
  };
  return {at(0.5 * (1.0 - level)), at(0.5 * (1.0 + level))};
}

}  // namespace aimppi::sim
