// Statistics for evaluations: Wilson score intervals for rates, the area
// under the ROC curve of a score against binary labels (Mann-Whitney, ties
// counted half) with a seeded bootstrap interval, bootstrap intervals of a
// mean, and the paired tests of a comparison on common seeds (McNemar for
// rates, Wilcoxon signed-rank for times) with Holm's correction.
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
// (1.96: 95 %). n = 0 (or k outside [0, n]) gives [0, 1].
Interval wilson(int k, int n, double z = 1.96);

// AUC of `score` for `label` (true = positive): the probability that a random
// positive scores higher than a random negative, ties counting one half.
// NaN when either class is empty, a score is NaN or the sizes differ.
double auc(const std::vector<double>& score, const std::vector<bool>& label);

// Percentile bootstrap interval of the AUC (resampling the pairs with
// replacement, `resamples` times, seeded; resamples with an empty class are
// left out); [NaN, NaN] when undefined.
Interval auc_bootstrap(const std::vector<double>& score, const std::vector<bool>& label,
                       int resamples = 1000, std::uint64_t seed = 1, double level = 0.95);

// Percentile bootstrap interval of the mean of `values` (NaN entries
// skipped; [NaN, NaN] when none is left).
Interval mean_bootstrap(const std::vector<double>& values, int resamples = 2000,
                        std::uint64_t seed = 1, double level = 0.95);

// Exact two-sided McNemar test on the discordant pairs of a paired binary
// outcome: b runs where only the first method had the event, c where only the
// second had it; p = min(1, 2 P[Binomial(b + c, 1/2) <= min(b, c)]). 1 when b + c = 0.
double mcnemar_p(int b, int c);

// Two-sided Wilcoxon signed-rank test of paired differences (zeros dropped,
// tied absolute values ranked on average): exact over all 2^n sign patterns
// for n <= 25 (ties handled through doubled ranks), else the normal
// approximation with tie and continuity corrections. 1 when no difference is
// left.
double wilcoxon_p(const std::vector<double>& differences);

// Holm's step-down adjustment of a family of p-values (same order as given).
std::vector<double> holm(const std::vector<double>& p);

}  // namespace aimppi::sim
