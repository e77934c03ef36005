// Wilson intervals and the AUC against values computed by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "aimppi/sim/stats.hpp"

namespace aimppi::sim {
namespace {

TEST(Stats, WilsonIntervals) {
  // 0/20: [0, 0.161]; 5/20: [0.112, 0.469]; 50/100: [0.404, 0.596].
  Interval a = wilson(0, 20);
  EXPECT_NEAR(a.lo, 0.0, 1e-12);
  EXPECT_NEAR(a.hi, 0.1611, 1e-4);
  a = wilson(5, 20);
  EXPECT_NEAR(a.lo, 0.1119, 1e-4);
  EXPECT_NEAR(a.hi, 0.4687, 1e-4);
  a = wilson(50, 100);
  EXPECT_NEAR(a.lo, 0.4038, 1e-4);
  EXPECT_NEAR(a.hi, 0.5962, 1e-4);
  a = wilson(20, 20);
  EXPECT_NEAR(a.hi, 1.0, 1e-12);
  EXPECT_NEAR(a.lo, 0.8389, 1e-4);
  a = wilson(0, 0);
  EXPECT_EQ(a.lo, 0.0);
  EXPECT_EQ(a.hi, 1.0);
}

TEST(Stats, AucCountsPairsAndTiesHalf) {
  EXPECT_DOUBLE_EQ(auc({1, 2, 3, 4}, {false, false, true, true}), 1.0);
  EXPECT_DOUBLE_EQ(auc({4, 3, 2, 1}, {false, false, true, true}), 0.0);
  // Positives {2, 3}, negatives {1, 3}: pairs (2>1), (2<3), (3>1), (3=3) -> 2.5/4.
  EXPECT_DOUBLE_EQ(auc({2, 3, 1, 3}, {true, true, false, false}), 0.625);
  // A binary score: TPR 0.8, FPR 0.1 -> 0.5 + (0.8 - 0.1)/2.
  std::vector<double> s;
  std::vector<bool> l;
  for (int i = 0; i < 10; ++i) s.push_back(i < 8 ? 1 : 0), l.push_back(true);
  for (int i = 0; i < 10; ++i) s.push_back(i < 1 ? 1 : 0), l.push_back(false);
  EXPECT_DOUBLE_EQ(auc(s, l), 0.85);
  EXPECT_TRUE(std::isnan(auc({1, 2}, {true, true})));
  EXPECT_TRUE(std::isnan(auc({1, 2}, {true})));
}

TEST(Stats, BootstrapIsSeededAndBracketsTheEstimate) {
  std::vector<double> s;
  std::vector<bool> l;
  for (int i = 0; i < 60; ++i) {
    s.push_back(std::sin(i * 1.7) + (i % 2 ? 0.8 : 0.0));
    l.push_back(i % 2 == 1);
  }
  const double a = auc(s, l);
  const Interval x = auc_bootstrap(s, l, 500, 7), y = auc_bootstrap(s, l, 500, 7);
  EXPECT_EQ(x.lo, y.lo);
  EXPECT_EQ(x.hi, y.hi);
  EXPECT_LT(x.lo, a);
  EXPECT_GT(x.hi, a);
  EXPECT_LT(x.hi - x.lo, 0.4);
}

TEST(Stats, McNemarIsTheExactBinomialOnDiscordantPairs) {
  // References: scipy.stats.binom, 2 P[X <= min(b, c)] for X ~ B(b + c, 1/2).
  EXPECT_NEAR(mcnemar_p(2, 9), 0.0654296875, 1e-12);
  EXPECT_NEAR(mcnemar_p(9, 2), 0.0654296875, 1e-12);
  EXPECT_NEAR(mcnemar_p(0, 5), 0.0625, 1e-12);
  EXPECT_DOUBLE_EQ(mcnemar_p(5, 5), 1.0);
  EXPECT_DOUBLE_EQ(mcnemar_p(0, 0), 1.0);
}

TEST(Stats, WilcoxonSignedRankExactAndApproximate) {
  // References: scipy.stats.wilcoxon (mode "exact"; mode "approx" with the
  // continuity correction, zeros dropped, ties in the variance).
  EXPECT_NEAR(wilcoxon_p({1.5, -0.2, 2.1, 0.9, -1.1, 3.0, 0.4, 1.7, -0.5, 2.6}), 0.064453125,
              1e-12);
  const std::vector<double> d = {2.4,  -2.2, 0.8, -0.2, -0.1, 0.2, -1.6, 0.2, -0.5, 3.7,
                                 0.6,  0.0,  0.1, -0.3, -0.7, 0.0, 0.9,  0.2, 1.4,  0.2,
                                 0.4,  1.9,  0.9, -0.1, 0.2,  0.9, 2.3,  0.1, 0.2,  1.4,
                                 -0.5, 0.1,  1.3, 1.0,  0.5,  1.1, -2.4, 1.4, -0.6, -1.3};
  EXPECT_NEAR(wilcoxon_p(d), 0.03992432107303385, 1e-6);
  EXPECT_DOUBLE_EQ(wilcoxon_p({0.0, 0.0}), 1.0);
  // Symmetric differences: no evidence either way.
  EXPECT_DOUBLE_EQ(wilcoxon_p({1.0, -1.0, 2.0, -2.0}), 1.0);
}

TEST(Stats, HolmAdjustsStepDownInTheGivenOrder) {
  const std::vector<double> adj = holm({0.01, 0.04, 0.03, 0.5});
  ASSERT_EQ(adj.size(), 4u);
  EXPECT_NEAR(adj[0], 0.04, 1e-12);
  EXPECT_NEAR(adj[1], 0.09, 1e-12);
  EXPECT_NEAR(adj[2], 0.09, 1e-12);
  EXPECT_NEAR(adj[3], 0.5, 1e-12);
  EXPECT_TRUE(holm({}).empty());
}

TEST(Stats, MeanBootstrapBracketsTheMean) {
  std::vector<double> v;
  for (int i = 0; i < 50; ++i) v.push_back(5.0 + std::sin(i * 0.9));
  v.push_back(std::nan(""));
  const Interval a = mean_bootstrap(v, 1000, 3), b = mean_bootstrap(v, 1000, 3);
  EXPECT_EQ(a.lo, b.lo);
  EXPECT_LT(a.lo, 5.05);
  EXPECT_GT(a.hi, 4.95);
  EXPECT_LT(a.hi - a.lo, 0.5);
  EXPECT_TRUE(std::isnan(mean_bootstrap({std::nan("")}).lo));
}

}  // namespace
}  // namespace aimppi::sim
