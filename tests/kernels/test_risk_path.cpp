// The risk path end to end (issue 15): from the pair distance d, the pair
// radius R and sigma to the probability mixture_risk gives, against an
// independent double-precision oracle (Boost.Math's non-central chi-squared
// CDF) evaluated at d / sigma and R / sigma formed in double from the same
// d, R and sigma - not at the float ratios the kernels see, which is what
// hid a 3.9e-6 error. d and R are the float values the planner holds (its
// positions and radii are float); sigma is the double option. Over the
// documented domain b = R / sigma in (0, 200]: near the rim (the hard part
// at large b), deep inside, and the far tail, with and without the table.
#include <gtest/gtest.h>

#include <boost/math/distributions/non_central_chi_squared.hpp>
#include <cmath>
#include <cstdio>
#include <vector>

#include "kernel_test_support.hpp"
#include "kernels/scalar.hpp"

namespace aimppi::kernels {
namespace {

double oracle(double a, double b) {
  if (a == 0.0) return 1.0 - std::exp(-0.5 * b * b);  // Rayleigh CDF
  boost::math::non_central_chi_squared_distribution<double> dist(2.0, a * a);
  return boost::math::cdf(dist, b * b);
}

// Rim offsets t = (d - R) / sigma to test at radius b (units of sigma).
std::vector<double> offsets(double b) {
  std::vector<double> t;
  for (double x = -3.0; x <= 3.0; x += 0.0125) t.push_back(x);  // the rim
  for (double x : {-6.6, -6.0, -5.0, -4.0, 3.5, 4.0, 5.0, 6.0, 6.4, 6.6, 7.0, 9.0, 30.0}) {
    t.push_back(x);  // shoulders, tails
  }
  for (double f : {1.0, 0.999, 0.9, 0.75, 0.5, 0.25}) t.push_back(-f * b);  // deep inside
  std::vector<double> kept;
  for (double x : t) {
    if (x >= -b) kept.push_back(x);  // d >= 0
  }
  return kept;
}

struct Worst {
  double error = 0.0, b = 0.0, t = 0.0;
};

// One circle each: the pair disk is the disk. Ego poses at x = -d (heading
// +x), the agent's mean at the origin, so the kernels' d is d exactly.
Worst worst_error(const KernelTable& k, float r_pair, bool tabulated) {
  Worst w;
  for (double b : {0.3, 1.0, 2.13, 4.27, 6.5, 9.0, 20.0, 35.0, 60.0, 100.0, 150.0, 200.0}) {
    RiskGeometry g;
    g.ego_circles = g.agent_circles = 1;
    g.ego_radius = 0.5f * r_pair;
    g.agent_radius = r_pair - g.ego_radius;
    const float r = g.ego_radius + g.agent_radius;  // the kernels' R
    g.sigma = static_cast<double>(r) / b;
    std::vector<float> table;
    if (tabulated) {
      table.assign(disk_table_size(b, 512), 0.0f);
      build_disk_table(b, 512, table.data(), static_cast<int>(table.size()));
      g.table = table.data();
      g.table_size = static_cast<int>(table.size());
      g.table_rim = disk_table_rim(b, 512);
      g.table_inv_step = 512.0f;
    }
    const std::vector<double> ts = offsets(b);
    const int n = static_cast<int>(ts.size());
    testing::Buffer<float> ex(n, 1), ey(n, 2, 0.0f), ec(n, 3, 1.0f), es(n, 0, 0.0f);
    std::vector<float> d(n);
    for (int i = 0; i < n; ++i) {
      d[i] = static_cast<float>(r + ts[i] * g.sigma);
      ex[i] = -d[i];
    }
    const float ax = 0.0f, ay = 0.0f, ac = 1.0f, as = 0.0f, one = 1.0f;
    testing::Buffer<float> p(n, 1), surv(n, 2, 1.0f);
    k.mixture_risk(g, ex.data(), ey.data(), ec.data(), es.data(), n, &ax, &ay, &ac, &as, &one, 1,
                   p.data(), surv.data());
    for (int i = 0; i < n; ++i) {
      const double o =
          oracle(static_cast<double>(d[i]) / g.sigma, static_cast<double>(r) / g.sigma);
      const double e = std::fabs(p[i] - o);
      if (e > w.error) w = {e, b, (static_cast<double>(d[i]) - r) / g.sigma};
    }
  }
  return w;
}

TEST(RiskPath, WithinOneMillionthOfTheDoubleOracle) {
  // 2.56 m: the default footprints (3 circles of 1.28 m each); 5.2 m: one
  // circle each; 0.9 m: small vehicles.
  for (float r_pair : {2.56f, 5.2f, 0.9f}) {
    for (const KernelTable* k : usable_kernels()) {
      for (bool tabulated : {false, true}) {
        const Worst w = worst_error(*k, r_pair, tabulated);
        std::printf(
            "risk path %-9s R = %.2f m %-10s worst |P - oracle| = %.2e (b = %g, t = %.3f)\n",
            k->isa, r_pair, tabulated ? "table" : "quadrature", w.error, w.b, w.t);
        EXPECT_LE(w.error, 1e-6) << k->isa << (tabulated ? " table" : " quadrature")
                                 << " R = " << r_pair << " worst at b = " << w.b << ", t = " << w.t;
      }
    }
  }
}

}  // namespace
}  // namespace aimppi::kernels
