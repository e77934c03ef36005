// Statistics for evaluations: Wilson score intervals for rates, the area
// under the ROC curve of a score against binary labels (Mann-Whitney, ties
// counted half) with a seeded bootstrap interval.
// Thread-safety: pure functions.
#pragma once

#include <cstdint>
#include <vector>

namespace aimppi::sim {

struct Interval {
  double lo = 0.0;
  double hi = 0.0;
};

// Wilson score interval of k successes in n trials at normal quantile z
// (1.96: 95 %). n = 0 gives [0, 1].
Interval wilson(int k, int n, double z = 1.96);

// AUC of `score` for `label` (true = positive): the probability that a random
// positive scores higher than a random negative, ties counting one half.
// NaN when either class is empty. Sizes must match (else NaN).
double auc(const std::vector<double>& score, const std::vector<bool>& label);

// Percentile bootstrap interval of the AUC (resampling the pairs with
// replacement, `resamples` times, seeded); [NaN, NaN] when undefined.
Interval auc_bootstrap(const std::vector<double>& score, const std::vector<bool>& label,
                       int resamples = 1000, std::uint64_t seed = 1, double level = 0.95);

}  // namespace aimppi::sim
