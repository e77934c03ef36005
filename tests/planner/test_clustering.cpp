// k-means of the control sequences and the per-step mixture weights.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "planner/clustering.hpp"
#include "planner/interaction.hpp"

namespace aimppi::detail {
namespace {

// Fills KMeans features [dims][n] from f(i, d).
template <typename F>
void fill(KMeans& km, int n, int dims, F f) {
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < dims; ++d) km.features()[d * n + i] = f(i, d);
  }
}

TEST(Clustering, SeparatesObviousGroupsDeterministically) {
  // 60 samples, 8 dims: three groups around -2, 0, +2.
  const int n = 60, dims = 8;
  auto feature = [](int i, int d) { return (i % 3 - 1) * 2.0f + 0.01f * ((i * 7 + d) % 5); };
  KMeans km;
  km.setup(n, dims, 3);
  fill(km, n, dims, feature);
  km.cluster(3, 5, 42);
  ASSERT_EQ(km.clusters(), 3);
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(km.assignment(i), km.assignment(i % 3)) << i;  // same group, same cluster
  }
  EXPECT_NE(km.assignment(0), km.assignment(1));
  EXPECT_NE(km.assignment(1), km.assignment(2));
  EXPECT_NE(km.assignment(0), km.assignment(2));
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
  // Deterministic: the same input and seed give the same clusters.
  KMeans again;
  again.setup(n, dims, 3);
  fill(again, n, dims, feature);
  again.cluster(3, 5, 42);
  for (int i = 0; i < n; ++i) EXPECT_EQ(again.assignment(i), km.assignment(i));
}

TEST(Clustering, FewerActiveClustersThanCapacity) {
  const int n = 10, dims = 4;
  KMeans km;
  km.setup(n, dims, 8);
  fill(km, n, dims, [](int i, int) { return static_cast<float>(i); });
  km.cluster(2, 3, 1);
  EXPECT_EQ(km.clusters(), 2);
  EXPECT_EQ(km.size(0) + km.size(1), n);
}

TEST(Clustering, IdenticalSamplesStayFinite) {
  const int n = 16, dims = 4;
  KMeans km;
  km.setup(n, dims, 4);
  fill(km, n, dims, [](int, int) { return 3.0f; });
  km.cluster(4, 3, 7);
  int total = 0;
  for (int c = 0; c < km.clusters(); ++c) total += km.size(c);
  EXPECT_EQ(total, n);
}

// MPPI-like samples: a unicycle driven by white-noise accelerations and
// steering rates (the planner's default stds), clustered on its positions
// at the eight 0.5 s boundaries. Every cluster must carry a real share of
// the samples; the former control-space features with a farthest-point
// start left one cluster with ~99 % and C - 1 singletons.
TEST(Clustering, MppiTrajectoriesGiveBalancedClusters) {
  const int n = 1024, tokens = 8, clusters = 8;
  std::uint64_t state = 12345;
  auto normal = [&state]() {
    auto uniform = [&state]() {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      return (static_cast<double>(state >> 11) + 0.5) * 0x1.0p-53;
    };
    return std::sqrt(-2.0 * std::log(uniform())) * std::cos(6.283185307179586 * uniform());
  };
  KMeans km;
  km.setup(n, 2 * tokens, clusters);
  for (int i = 0; i < n; ++i) {
    double x = 0, y = 0, h = 0, v = 8.0, kappa = 0.0;
    for (int k = 1; k <= 5 * tokens; ++k) {
      const double a = i == 0 ? 0.0 : 0.5 * normal();
      const double dk = i == 0 ? 0.0 : 0.1 * normal();
      v = std::max(0.0, v + 0.1 * a);
      kappa += 0.1 * dk;
      h += 0.1 * v * kappa / 2.9;
      x += 0.1 * v * std::cos(h);
      y += 0.1 * v * std::sin(h);
      if (k % 5 == 0) {
        km.features()[(2 * (k / 5 - 1)) * n + i] = static_cast<float>(x);
        km.features()[(2 * (k / 5 - 1) + 1) * n + i] = static_cast<float>(y);
      }
    }
  }
  km.cluster(clusters, 4, 99);
  ASSERT_EQ(km.clusters(), clusters);
  for (int c = 0; c < clusters; ++c) {
    EXPECT_GE(km.size(c), n / 50) << "cluster " << c;  // at least 2 %
    EXPECT_LE(km.size(c), n / 2) << "cluster " << c;
  }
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
