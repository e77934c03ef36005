// k-means of the control sequences and the per-step mixture weights.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "planner/clustering.hpp"
#include "planner/interaction.hpp"

namespace aimppi::detail {
namespace {

TEST(Clustering, SeparatesObviousGroupsDeterministically) {
  // 60 samples, 4 steps: three groups of accelerations around -2, 0, +2.
  const int n = 60, steps = 4, stride = 64;
  std::vector<float> a(steps * stride), r(steps * stride, 0.0f);
  for (int i = 0; i < n; ++i) {
    const float centre = (i % 3 - 1) * 2.0f;
    for (int t = 0; t < steps; ++t) a[t * stride + i] = centre + 0.01f * ((i * 7 + t) % 5);
  }
  KMeans km;
  km.setup(n, 2 * steps, 3);
  km.cluster(a.data(), r.data(), stride, steps, 1.0f, 1.0f, 3, 5);
  ASSERT_EQ(km.clusters(), 3);
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(km.assignment(i), km.assignment(i % 3)) << i;  // same group, same cluster
  }
  EXPECT_NE(km.assignment(0), km.assignment(1));
  EXPECT_NE(km.assignment(1), km.assignment(2));
  int total = 0;
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(km.size(c), 20);
    total += km.size(c);
    for (int j = km.begin(c); j + 1 < km.end(c); ++j) EXPECT_LT(km.order()[j], km.order()[j + 1]);
    EXPECT_EQ(km.assignment(km.medoid(c)), c);
  }
  EXPECT_EQ(total, n);
  // Sample 0 seeds cluster 0.
  EXPECT_EQ(km.assignment(0), 0);
  // Deterministic: the same input gives the same clusters.
  KMeans again;
  again.setup(n, 2 * steps, 3);
  again.cluster(a.data(), r.data(), stride, steps, 1.0f, 1.0f, 3, 5);
  for (int i = 0; i < n; ++i) EXPECT_EQ(again.assignment(i), km.assignment(i));
}

TEST(Clustering, FewerActiveClustersThanCapacity) {
  const int n = 10, steps = 2, stride = 16;
  std::vector<float> a(steps * stride), r(steps * stride);
  for (int i = 0; i < n; ++i) a[i] = a[stride + i] = static_cast<float>(i);
  KMeans km;
  km.setup(n, 2 * steps, 8);
  km.cluster(a.data(), r.data(), stride, steps, 1.0f, 1.0f, 2, 3);
  EXPECT_EQ(km.clusters(), 2);
  EXPECT_EQ(km.size(0) + km.size(1), n);
}

TEST(MixtureWeights, HandComputedCase) {
  // Two tokens, three rollouts.
  const float ll[] = {std::log(0.5f), std::log(0.25f), std::log(0.25f),  // step 0
                      std::log(0.1f), std::log(0.8f),  std::log(0.8f)};  // step 1
  float running[3], w[6];
  mixture_weights(ll, 2, 3, false, running, w);
  // Step 0: pi = 0.5, 0.25, 0.25 -> 0.5, 0.25, 0.25.
  EXPECT_NEAR(w[0], 0.5f, 1e-6);
  EXPECT_NEAR(w[1], 0.25f, 1e-6);
  EXPECT_NEAR(w[2], 0.25f, 1e-6);
  // Step 1: pi = 0.05, 0.2, 0.2 -> 0.05/0.45, 0.2/0.45, 0.2/0.45.
  EXPECT_NEAR(w[3], 0.05f / 0.45f, 1e-6);
  EXPECT_NEAR(w[4], 0.2f / 0.45f, 1e-6);
  EXPECT_NEAR(w[5], 0.2f / 0.45f, 1e-6);
  // Frozen (baseline 4): step 1 repeats step 0.
  mixture_weights(ll, 2, 3, true, running, w);
  EXPECT_NEAR(w[3], 0.5f, 1e-6);
  EXPECT_NEAR(w[4], 0.25f, 1e-6);
}

TEST(MixtureWeights, NoUnderflowAndMinusInfinity) {
  // Likelihoods far below float range after accumulation: log-sum-exp keeps them.
  const float ll[] = {-500.0f, -501.0f, -INFINITY, -500.0f, -500.0f, -INFINITY};
  float running[3], w[6];
  mixture_weights(ll, 2, 3, false, running, w);
  EXPECT_NEAR(w[0], 1.0f / (1.0f + std::exp(-1.0f)), 1e-6);
  EXPECT_EQ(w[2], 0.0f);
  EXPECT_NEAR(w[3] + w[4], 1.0f, 1e-6);
  const float all_inf[] = {-INFINITY, -INFINITY};
  float w2[2], run2[2];
  mixture_weights(all_inf, 1, 2, false, run2, w2);
  EXPECT_NEAR(w2[0], 0.5f, 1e-6);
}

}  // namespace
}  // namespace aimppi::detail
