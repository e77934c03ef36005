#include "aimppi/sim/stats.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "aimppi/sim/random.hpp"

namespace aimppi::sim {

namespace {
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// The central `level` interval of `values` (sorted here; linear interpolation).
Interval percentile_interval(std::vector<double>* values, double level) {
  if (values->empty()) return {kNan, kNan};
  std::sort(values->begin(), values->end());
  const auto at = [&](double q) {
    const double x = q * static_cast<double>(values->size() - 1);
    const std::size_t i = static_cast<std::size_t>(x);
    const double f = x - static_cast<double>(i);
    return i + 1 < values->size() ? (*values)[i] * (1.0 - f) + (*values)[i + 1] * f : (*values)[i];
  };
  return {at(0.5 * (1.0 - level)), at(0.5 * (1.0 + level))};
}
}  // namespace

Interval wilson(int k, int n, double z) {
  if (n <= 0 || k < 0 || k > n) return {0.0, 1.0};
  const double p = static_cast<double>(k) / n;
  const double z2 = z * z;
  const double denom = 1.0 + z2 / n;
  const double centre = (p + z2 / (2.0 * n)) / denom;
  const double half = z * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n)) / denom;
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

double auc(const std::vector<double>& score, const std::vector<bool>& label) {
  if (score.size() != label.size()) return kNan;
  for (double x : score) {
    if (std::isnan(x)) return kNan;  // no order: the sort below needs one
  }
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
  return percentile_interval(&values, level);
}

Interval mean_bootstrap(const std::vector<double>& values, int resamples, std::uint64_t seed,
                        double level) {
  std::vector<double> v;
  for (double x : values) {
    if (!std::isnan(x)) v.push_back(x);
  }
  if (v.empty() || resamples < 1) return {kNan, kNan};
  Rng rng(seed);
  std::vector<double> means(static_cast<std::size_t>(resamples));
  for (double& m : means) {
    double sum = 0.0;
    for (std::size_t i = 0; i < v.size(); ++i)
      sum += v[rng.index(static_cast<std::uint32_t>(v.size()))];
    m = sum / static_cast<double>(v.size());
  }
  return percentile_interval(&means, level);
}

double mcnemar_p(int b, int c) {
  const int n = b + c;
  if (n <= 0) return 1.0;
  const int k = std::min(b, c);
  // P[X <= k] for X ~ Binomial(n, 1/2), summed in log space.
  double tail = 0.0;
  for (int i = 0; i <= k; ++i) {
    tail += std::exp(std::lgamma(n + 1.0) - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0) -
                     n * std::log(2.0));
  }
  return std::min(1.0, 2.0 * tail);
}

double wilcoxon_p(const std::vector<double>& differences) {
  std::vector<double> d;
  for (double x : differences) {
    if (!std::isnan(x) && x != 0.0) d.push_back(x);
  }
  const std::size_t n = d.size();
  if (n == 0) return 1.0;
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return std::abs(d[a]) < std::abs(d[b]); });
  // Doubled average ranks (integers even with ties) and the tie correction.
  std::vector<int> rank2(n);
  double tie_term = 0.0;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j < n && std::abs(d[order[j]]) == std::abs(d[order[i]])) ++j;
    const double t = static_cast<double>(j - i);
    tie_term += t * t * t - t;
    for (std::size_t k = i; k < j; ++k) rank2[order[k]] = static_cast<int>(i + j + 1);
    i = j;
  }
  int w_plus2 = 0, total2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    total2 += rank2[i];
    if (d[i] > 0.0) w_plus2 += rank2[i];
  }
  const int w2 = std::min(w_plus2, total2 - w_plus2);
  if (n <= 25) {
    // Number of sign patterns per doubled rank sum.
    std::vector<double> count(static_cast<std::size_t>(total2) + 1, 0.0);
    count[0] = 1.0;
    int reach = 0;
    for (std::size_t i = 0; i < n; ++i) {
      for (int s = reach; s >= 0; --s) {
        if (count[static_cast<std::size_t>(s)] != 0.0) {
          count[static_cast<std::size_t>(s + rank2[i])] += count[static_cast<std::size_t>(s)];
        }
      }
      reach += rank2[i];
    }
    double low = 0.0;
    for (int s = 0; s <= w2; ++s) low += count[static_cast<std::size_t>(s)];
    return std::min(1.0, 2.0 * low / std::ldexp(1.0, static_cast<int>(n)));
  }
  const double nn = static_cast<double>(n);
  const double mean = nn * (nn + 1.0) / 4.0;
  const double var = nn * (nn + 1.0) * (2.0 * nn + 1.0) / 24.0 - tie_term / 48.0;
  if (var <= 0.0) return 1.0;
  const double z = (std::abs(0.5 * w_plus2 - mean) - 0.5) / std::sqrt(var);
  return std::min(1.0, std::erfc(std::max(z, 0.0) / std::sqrt(2.0)));
}

std::vector<double> holm(const std::vector<double>& p) {
  const std::size_t m = p.size();
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p[a] < p[b]; });
  std::vector<double> out(m);
  double running = 0.0;
  for (std::size_t r = 0; r < m; ++r) {
    running = std::max(running, std::min(1.0, static_cast<double>(m - r) * p[order[r]]));
    out[order[r]] = running;
  }
  return out;
}

}  // namespace aimppi::sim
