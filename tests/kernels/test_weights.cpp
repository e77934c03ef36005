// importance_weights and weighted_sum: normalisation, the temperature limit,
// non-finite and extreme costs, SIMD against scalar.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "kernels/kernel_test_support.hpp"
#include "kernels/kernels.hpp"

namespace aimppi::kernels {
namespace {

using testing::Buffer;
using testing::TestRng;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

double sum_of(const Buffer<float>& w) {
  double s = 0.0;
  for (int i = 0; i < w.size(); ++i) s += w[i];
  return s;
}

// Weights are exp(-(S - rho)/beta) / eta (checked in double, 1e-5 relative),
// sum to 1 (1e-5) and the ESS is 1 / sum w^2, within [1, n].
TEST(Weights, NormalisedBoltzmannWeights) {
  TestRng rng(6);
  for (const KernelTable* t : usable_kernels()) {
    SCOPED_TRACE(t->isa);
    for (float temperature : {0.5f, 1.0f, 20.0f}) {
      const int n = 333;
      Buffer<float> cost(n), w(n);
      for (int i = 0; i < n; ++i) cost[i] = rng.uniform(10.0f, 60.0f);
      const WeightsSummary r = t->importance_weights(cost.data(), n, temperature, w.data());
      float rho = kInf;
      for (int i = 0; i < n; ++i) rho = std::min(rho, cost[i]);
      EXPECT_EQ(r.min_cost, rho);
      double eta = 0.0, w2 = 0.0;
      for (int i = 0; i < n; ++i) eta += std::exp(-(double(cost[i]) - rho) / temperature);
      EXPECT_NEAR(r.normalizer, eta, 1e-5 * eta);
      for (int i = 0; i < n; ++i) {
        const double expected = std::exp(-(double(cost[i]) - rho) / temperature) / eta;
        EXPECT_NEAR(w[i], expected, 1e-5 * expected + 1e-30);
        w2 += double(w[i]) * w[i];
      }
      EXPECT_NEAR(sum_of(w), 1.0, 1e-5);
      EXPECT_NEAR(r.ess, 1.0 / w2, 1e-5 / w2);
      EXPECT_GE(r.ess, 1.0f);
      EXPECT_LE(r.ess, n * (1 + 1e-5f));
    }
  }
}

// As the temperature goes to 0 all weight goes to the argmin (ESS -> 1),
// down to temperatures whose reciprocal overflows.
TEST(Weights, ConcentrateOnArgminAsTemperatureVanishes) {
  TestRng rng(7);
  for (const KernelTable* t : usable_kernels()) {
    SCOPED_TRACE(t->isa);
    const int n = 100;
    Buffer<float> cost(n), w(n);
    for (int i = 0; i < n; ++i) cost[i] = rng.uniform(1.0f, 2.0f);
    cost[37] = 0.5f;
    for (float temperature : {1e-2f, 1e-6f, 1e-30f, 1e-40f}) {
      const WeightsSummary r = t->importance_weights(cost.data(), n, temperature, w.data());
      EXPECT_EQ(w[37], 1.0f) << temperature;
      EXPECT_EQ(sum_of(w), 1.0) << temperature;
      EXPECT_EQ(r.ess, 1.0f);
      EXPECT_EQ(r.normalizer, 1.0f);
    }
    // Equal costs: uniform, ESS = n.
    for (int i = 0; i < n; ++i) cost[i] = 3.0f;
    const WeightsSummary r = t->importance_weights(cost.data(), n, 1e-6f, w.data());
    for (int i = 0; i < n; ++i) EXPECT_FLOAT_EQ(w[i], 0.01f);
    EXPECT_FLOAT_EQ(r.ess, 100.0f);
  }
}

// NaN and +-inf costs get weight 0; if nothing is finite, weights are
// uniform, rho = +inf, eta = 0 and ESS = n. Huge finite costs (up to
// +-3e38, whose differences overflow) are weighed normally.
TEST(Weights, NonFiniteAndExtremeCosts) {
  for (const KernelTable* t : usable_kernels()) {
    SCOPED_TRACE(t->isa);
    for (int n : {5, 21}) {
      Buffer<float> cost(n, 0, kNaN), w(n);
      for (int i = 0; i < n; ++i) cost[i] = i % 3 == 0 ? kNaN : (i % 3 == 1 ? kInf : -kInf);
      cost[n - 1] = 2.0f;
      cost[n - 2] = 3.0f;
      WeightsSummary r = t->importance_weights(cost.data(), n, 1.0f, w.data());
      EXPECT_EQ(r.min_cost, 2.0f);
      for (int i = 0; i < n - 2; ++i) EXPECT_EQ(w[i], 0.0f) << i;
      EXPECT_NEAR(w[n - 1], 1.0 / (1.0 + std::exp(-1.0)), 1e-6);
      EXPECT_NEAR(w[n - 2], std::exp(-1.0) / (1.0 + std::exp(-1.0)), 1e-6);

      for (int i = 0; i < n; ++i) cost[i] = i % 2 ? kNaN : kInf;
      r = t->importance_weights(cost.data(), n, 1.0f, w.data());
      EXPECT_EQ(r.min_cost, kInf);
      EXPECT_EQ(r.normalizer, 0.0f);
      EXPECT_EQ(r.ess, static_cast<float>(n));
      for (int i = 0; i < n; ++i) EXPECT_FLOAT_EQ(w[i], 1.0f / n);

      for (int i = 0; i < n; ++i) cost[i] = i % 2 ? 3e38f : 1e30f;
      cost[n / 2] = -3e38f;
      r = t->importance_weights(cost.data(), n, 1.0f, w.data());
      EXPECT_EQ(r.min_cost, -3e38f);
      EXPECT_EQ(w[n / 2], 1.0f);
      EXPECT_EQ(sum_of(w), 1.0);
      EXPECT_TRUE(w.guard_intact());
    }
  }
}

// SIMD against scalar: every size n >= 1, aligned and misaligned, costs
// spread over many temperatures with NaN/inf sprinkled in. rho exact;
// weights within 1e-6 relative (+1e-38 absolute: far-tail weights are
// subnormal, where float exp has no relative precision left); eta and ESS
// within 1e-6 relative (both variants sum with ~double accuracy).
TEST(Weights, SimdMatchesScalar) {
  TestRng rng(8);
  for (const KernelTable* t : testing::simd_variants()) {
    for (int n : testing::kSizes) {
      if (n == 0) continue;
      for (int offset : {0, 1}) {
        for (float temperature : {1e-3f, 1.0f, 30.0f}) {
          SCOPED_TRACE(std::string(t->isa) + " n=" + std::to_string(n) +
                       " offset=" + std::to_string(offset) + " T=" + std::to_string(temperature));
          Buffer<float> cost(n, offset), w(n, offset), rw(n);
          for (int i = 0; i < n; ++i) {
            cost[i] = rng.uniform(100.0f, 100.0f + 50.0f * temperature);
            const int kind = rng.index(40);
            if (kind == 0) cost[i] = kNaN;
            if (kind == 1) cost[i] = kInf;
            if (kind == 2) cost[i] = -kInf;
          }
          const WeightsSummary ref =
              scalar_kernels().importance_weights(cost.data(), n, temperature, rw.data());
          const WeightsSummary got = t->importance_weights(cost.data(), n, temperature, w.data());
          EXPECT_EQ(got.min_cost, ref.min_cost);
          EXPECT_NEAR(got.normalizer, ref.normalizer, 1e-6f * ref.normalizer);
          EXPECT_NEAR(got.ess, ref.ess, 1e-6f * ref.ess);
          for (int i = 0; i < n; ++i) {
            ASSERT_NEAR(w[i], rw[i], 1e-6f * rw[i] + 1e-38f) << i;
          }
          EXPECT_TRUE(w.guard_intact());
        }
      }
    }
  }
}

// weighted_sum against a double reference: |error| <= 1e-5 sum |w_i row_i|
// (the float accumulation bound for n <= 1000 split over >= 4 lanes), for
// every size, 0..7 rows, stride = n and n + 3, aligned and misaligned.
TEST(WeightedSum, MatchesDoubleReference) {
  TestRng rng(9);
  for (const KernelTable* t : usable_kernels()) {
    for (int n : testing::kSizes) {
      for (int offset : {0, 1}) {
        SCOPED_TRACE(std::string(t->isa) + " n=" + std::to_string(n) +
                     " offset=" + std::to_string(offset));
        const int rows = 7, stride = offset == 0 ? n : n + 3;
        Buffer<float> w(n, offset), data(rows * stride, offset, kNaN), out(rows, offset);
        double total = 0.0;
        for (int i = 0; i < n; ++i) total += (w[i] = rng.uniform01());
        for (int i = 0; i < n; ++i) w[i] = static_cast<float>(w[i] / total);
        for (int r = 0; r < rows; ++r) {
          for (int i = 0; i < n; ++i) data[r * stride + i] = rng.uniform(-5.0f, 5.0f);
        }
        for (int row_count : {0, 1, rows}) {
          t->weighted_sum(w.data(), data.data(), n, row_count, stride, out.data());
          for (int r = 0; r < row_count; ++r) {
            double ref = 0.0, bound = 0.0;
            for (int i = 0; i < n; ++i) {
              ref += double(w[i]) * data[r * stride + i];
              bound += std::fabs(double(w[i]) * data[r * stride + i]);
            }
            EXPECT_NEAR(out[r], ref, 1e-5 * bound + 1e-30) << r;
          }
        }
        EXPECT_TRUE(out.guard_intact());
      }
    }
  }
}

}  // namespace
}  // namespace aimppi::kernels
