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

}  // namespace
}  // namespace aimppi::sim
