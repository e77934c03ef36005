// disk_probability against a high-precision oracle: Boost.Math's
// non-central chi-squared CDF, since |X - c|^2 / sigma^2 is non-central
// chi-squared with 2 degrees of freedom and non-centrality a^2, so
// P = F(b^2; k = 2, lambda = a^2). Tolerance: 1e-6 absolute everywhere in
// the documented range a, b in [0, 200] (the kernel's contract); the double
// scalar reference is checked to 2e-7 (quadrature + fit error only).
#include <gtest/gtest.h>

#include <boost/math/distributions/non_central_chi_squared.hpp>
#include <cmath>

#include "kernel_test_support.hpp"
#include "kernels/disk_tables.hpp"
#include "kernels/scalar.hpp"

namespace aimppi::kernels {
namespace {

using testing::TestRng;

double oracle(double a, double b) {
  if (b <= 0.0) return 0.0;
  if (a == 0.0) return 1.0 - std::exp(-0.5 * b * b);  // Rayleigh CDF
  boost::math::non_central_chi_squared_distribution<double> dist(2.0, a * a);
  return boost::math::cdf(dist, b * b);
}

struct Case {
  double a, b;
};

std::vector<Case> grid_and_edges() {
  std::vector<Case> c;
  // Grid over the range, denser where the probability changes.
  for (double a = 0.0; a <= 40.0; a += 0.8) {
    for (double b = 0.0; b <= 40.0; b += 0.8) c.push_back({a, b});
  }
  for (double a : {60.0, 100.0, 150.0, 200.0}) {
    for (double db : {-9.0, -5.0, -2.0, -0.5, 0.0, 0.5, 2.0, 5.0, 9.0}) c.push_back({a, a + db});
  }
  // Edges named by the planner's use: d = 0, R << sigma, R >> sigma, d near R.
  for (double b : {1e-4, 1e-2, 0.1, 0.5, 1.0, 3.0, 10.0, 50.0, 200.0}) c.push_back({0.0, b});
  for (double a : {0.0, 0.5, 2.0, 5.0, 20.0}) {
    for (double b : {1e-4, 1e-3, 0.05}) c.push_back({a, b});    // R << sigma
    for (double b : {50.0, 120.0, 200.0}) c.push_back({a, b});  // R >> sigma
  }
  for (double r : {1.0, 3.0, 8.0, 28.0, 59.0, 150.0}) {
    for (double e : {-0.2, -0.05, -1e-3, 0.0, 1e-3, 0.05, 0.2}) c.push_back({r + e, r});  // d ~ R
  }
  // Just inside and outside the integration window of the kernel.
  for (double r : {2.0, 10.0}) {
    for (double e : {-0.1, 0.1}) {
      c.push_back({r + detail::kDiskHalfWidth + e, r});
      c.push_back({r, r + detail::kDiskHalfWidth + e});
    }
  }
  return c;
}

TEST(Disk, ReferenceMatchesBoost) {
  double worst = 0.0;
  for (const Case& c : grid_and_edges()) {
    const double p = detail::disk_probability_reference(c.a, c.b);
    const double o = oracle(c.a, c.b);
    worst = std::max(worst, std::abs(p - o));
    ASSERT_NEAR(p, o, 2e-7) << "a = " << c.a << ", b = " << c.b;
  }
  RecordProperty("worst_abs_error", std::to_string(worst));
}

TEST(Disk, EveryVariantMatchesBoost) {
  const auto cases = grid_and_edges();
  const int n = static_cast<int>(cases.size());
  for (const KernelTable* k : usable_kernels()) {
    testing::Buffer<float> a(n, 1), b(n, 3), p(n, 0);
    for (int i = 0; i < n; ++i) {
      a[i] = static_cast<float>(cases[i].a);
      b[i] = static_cast<float>(cases[i].b);
    }
    k->disk_probability(a.data(), b.data(), n, p.data());
    EXPECT_TRUE(p.guard_intact()) << k->isa;
    double worst = 0.0;
    for (int i = 0; i < n; ++i) {
      // The oracle is evaluated at the float inputs the kernel saw.
      const double o = oracle(a[i], b[i]);
      worst = std::max(worst, std::abs(p[i] - o));
      EXPECT_NEAR(p[i], o, 1e-6) << k->isa << " a = " << a[i] << ", b = " << b[i];
      EXPECT_GE(p[i], 0.0f);
      EXPECT_LE(p[i], 1.0f);
    }
    std::printf("disk_probability %-9s worst |P - boost| = %.2e over %d cases\n", k->isa, worst, n);
  }
}

TEST(Disk, RandomInputsAllSizes) {
  for (int n : testing::kSizes) {
    TestRng rng(1234 + n);
    testing::Buffer<float> a(n, 1), b(n, 2);
    for (int i = 0; i < n; ++i) {
      a[i] = rng.uniform(0.0f, 25.0f);
      b[i] = rng.uniform(0.0f, 25.0f);
    }
    testing::Buffer<float> ref(n), out(n, 1);
    scalar_kernels().disk_probability(a.data(), b.data(), n, ref.data());
    for (const KernelTable* k : testing::simd_variants()) {
      k->disk_probability(a.data(), b.data(), n, out.data());
      EXPECT_TRUE(out.guard_intact()) << k->isa << " n = " << n;
      for (int i = 0; i < n; ++i) {
        EXPECT_NEAR(out[i], ref[i], 1e-6) << k->isa << " n = " << n << " i = " << i;
      }
    }
  }
}

TEST(Disk, SpecialValues) {
  const float a[] = {NAN, 1.0f, -3.0f, 3.0f, 0.0f, 1.0f, 1e4f};
  const float b[] = {1.0f, NAN, 2.0f, 2.0f, 0.0f, -1.0f, 1.0f};
  for (const KernelTable* k : usable_kernels()) {
    float p[7];
    k->disk_probability(a, b, 7, p);
    EXPECT_TRUE(std::isnan(p[0])) << k->isa;
    EXPECT_TRUE(std::isnan(p[1])) << k->isa;
    EXPECT_FLOAT_EQ(p[2], p[3]) << k->isa;  // the sign of a does not matter
    EXPECT_EQ(p[4], 0.0f) << k->isa;        // empty disk
    EXPECT_EQ(p[5], 0.0f) << k->isa;
    EXPECT_EQ(p[6], 0.0f) << k->isa;  // far away
  }
}

TEST(Disk, MonotoneInDistanceAndRadius) {
  for (const KernelTable* k : usable_kernels()) {
    float prev = 2.0f;
    for (int i = 0; i <= 200; ++i) {
      const float a = 0.1f * i, b = 3.0f;
      float p;
      k->disk_probability(&a, &b, 1, &p);
      EXPECT_LE(p, prev + 1e-6f) << k->isa << " a = " << a;
      prev = p;
    }
    prev = -1.0f;
    for (int i = 0; i <= 200; ++i) {
      const float a = 4.0f, b = 0.1f * i;
      float p;
      k->disk_probability(&a, &b, 1, &p);
      EXPECT_GE(p, prev - 1e-6f) << k->isa << " b = " << b;
      prev = p;
    }
  }
}

}  // namespace
}  // namespace aimppi::kernels
