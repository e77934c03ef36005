// mixture_risk: SIMD against the scalar reference, the mixture and survival
// algebra, and the union rule against Monte Carlo.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "kernel_test_support.hpp"
#include "kernels/scalar.hpp"

namespace aimppi::kernels {
namespace {

using testing::Buffer;
using testing::TestRng;

RiskGeometry car_geometry(float sigma) {
  RiskGeometry g;
  g.ego_circles = 3;  // a 4.8 m x 2.0 m car referenced at its rear axle
  g.ego_offsets[0] = 0.2f;
  g.ego_offsets[1] = 1.4f;
  g.ego_offsets[2] = 2.6f;
  g.ego_radius = 1.25f;
  g.agent_circles = 3;  // referenced at its box centre
  g.agent_offsets[0] = -1.6f;
  g.agent_offsets[1] = 0.0f;
  g.agent_offsets[2] = 1.6f;
  g.agent_radius = 1.25f;
  g.sigma = sigma;
  return g;
}

struct Mixture {
  std::vector<float> x, y, c, s, w;
};

Mixture random_mixture(TestRng& rng, int hyps, float spread) {
  Mixture m;
  float total = 0.0f;
  for (int h = 0; h < hyps; ++h) {
    const float th = rng.uniform(-3.1f, 3.1f);
    m.x.push_back(rng.uniform(-spread, spread));
    m.y.push_back(rng.uniform(-spread, spread));
    m.c.push_back(std::cos(th));
    m.s.push_back(std::sin(th));
    m.w.push_back(rng.uniform(0.01f, 1.0f));
    total += m.w.back();
  }
  for (float& w : m.w) w /= total;
  return m;
}

// n random ego poses (rear axle within +-spread m, any heading), misaligned.
struct EgoPoses {
  Buffer<float> x, y, c, s;
  EgoPoses(TestRng& rng, int n, float spread) : x(n, 1), y(n, 2), c(n, 3), s(n, 0) {
    for (int i = 0; i < n; ++i) {
      const float th = rng.uniform(-3.1f, 3.1f);
      x[i] = rng.uniform(-spread, spread);
      y[i] = rng.uniform(-spread, spread);
      c[i] = std::cos(th);
      s[i] = std::sin(th);
    }
  }
};

// g with the disk table of its own b at `per_sigma` entries per sigma.
RiskGeometry with_table(RiskGeometry g, int per_sigma, std::vector<float>* table) {
  tabulate_disk(g, per_sigma, *table);
  return g;
}

TEST(Risk, VariantsMatchScalar) {
  for (int n : testing::kSizes) {
    TestRng rng(77 + n);
    const RiskGeometry g = car_geometry(0.6f);
    EgoPoses e(rng, n, 8.0f);
    const float *ex = e.x.data(), *ey = e.y.data(), *ec = e.c.data(), *es = e.s.data();
    const Mixture m = random_mixture(rng, 16, 10.0f);
    Buffer<float> p_ref(n), s_ref(n, 0, 0.8f);
    scalar_kernels().mixture_risk(g, ex, ey, ec, es, n, m.x.data(), m.y.data(), m.c.data(),
                                  m.s.data(), m.w.data(), 16, p_ref.data(), s_ref.data());
    for (const KernelTable* k : testing::simd_variants()) {
      Buffer<float> p(n, 1), surv(n, 2, 0.8f);
      k->mixture_risk(g, ex, ey, ec, es, n, m.x.data(), m.y.data(), m.c.data(), m.s.data(),
                      m.w.data(), 16, p.data(), surv.data());
      EXPECT_TRUE(p.guard_intact() && surv.guard_intact()) << k->isa << " n = " << n;
      for (int i = 0; i < n; ++i) {
        // Disk probabilities agree to 1e-6 each; weights sum to one.
        EXPECT_NEAR(p[i], p_ref[i], 2e-6) << k->isa << " n = " << n << " i = " << i;
        EXPECT_NEAR(surv[i], s_ref[i], 2e-6) << k->isa << " n = " << n << " i = " << i;
      }
    }
  }
}

// The tabulated disk probability (RiskGeometry::table): the table against
// the exact reference at and between its nodes, and every variant's risk
// with the table against the exact scalar risk on random scenes.
TEST(Risk, TableMatchesTheExactIntegral) {
  for (float b : {0.5f, 2.0f, 4.2f, 9.0f, 60.0f}) {
    RiskGeometry unit;  // sigma 1, radii summing to b
    unit.sigma = 1.0;
    unit.ego_radius = unit.agent_radius = 0.5f * b;
    std::vector<float> table;
    const RiskGeometry g = with_table(unit, 512, &table);
    double worst = 0.0;
    for (int i = 0; i <= 200000; ++i) {
      // a from 0 (t = -b) to 8 sigma beyond the rim; the table is read at
      // the float t the kernels form.
      const float t = static_cast<float>(-b + (b + 8.0) * i / 200000.0);
      const double a = static_cast<double>(b) + t;
      worst = std::max(worst, std::fabs(detail::disk_table_lookup(g, t) -
                                        detail::disk_probability_gap(a, -static_cast<double>(t))));
    }
    EXPECT_LT(worst, 3e-7) << "b = " << b;
    EXPECT_EQ(detail::disk_table_lookup(g, 7.0f), 0.0);
    EXPECT_TRUE(std::isnan(detail::disk_table_lookup(g, NAN)));
  }
}

TEST(Risk, TabulatedVariantsMatchTheExactRisk) {
  const RiskGeometry exact = car_geometry(0.6f);
  std::vector<float> table;
  const RiskGeometry g = with_table(exact, 512, &table);
  for (int n : testing::kSizes) {
    TestRng rng(91 + n);
    EgoPoses e(rng, n, 6.0f);
    const float *ex = e.x.data(), *ey = e.y.data(), *ec = e.c.data(), *es = e.s.data();
    const Mixture m = random_mixture(rng, 16, 8.0f);
    Buffer<float> p_ref(n), s_ref(n, 0, 0.8f);
    scalar_kernels().mixture_risk(exact, ex, ey, ec, es, n, m.x.data(), m.y.data(), m.c.data(),
                                  m.s.data(), m.w.data(), 16, p_ref.data(), s_ref.data());
    for (const KernelTable* k : usable_kernels()) {
      Buffer<float> p(n, 1), surv(n, 2, 0.8f);
      k->mixture_risk(g, ex, ey, ec, es, n, m.x.data(), m.y.data(), m.c.data(), m.s.data(),
                      m.w.data(), 16, p.data(), surv.data());
      EXPECT_TRUE(p.guard_intact() && surv.guard_intact()) << k->isa << " n = " << n;
      for (int i = 0; i < n; ++i) {
        // Table error < 3e-7 per component plus float rounding (weights sum to 1).
        EXPECT_NEAR(p[i], p_ref[i], 2e-6) << k->isa << " n = " << n << " i = " << i;
        EXPECT_NEAR(surv[i], s_ref[i], 2e-6) << k->isa << " n = " << n << " i = " << i;
      }
    }
  }
}

// With the table, the SIMD kernels skip components beyond the table's reach
// from a batch's ego circles: near/far mixes agree with the exact scalar risk,
// an all-far mixture gives exactly 0 and leaves survival unchanged, and a NaN
// weight still reaches the sum.
TEST(Risk, FarComponentsAreSkippedExactly) {
  const RiskGeometry exact = car_geometry(0.6f);
  std::vector<float> table;
  const RiskGeometry g = with_table(exact, 512, &table);
  for (int n : testing::kSizes) {
    TestRng rng(191 + n);
    EgoPoses e(rng, n, 4.0f);
    const float *ex = e.x.data(), *ey = e.y.data(), *ec = e.c.data(), *es = e.s.data();
    // Components up to 40 m away: most far, some near.
    Mixture m = random_mixture(rng, 24, 40.0f);
    for (int h = 0; h < 4; ++h) m.x[h] = m.y[h] = 0.5f * h;
    Buffer<float> p_ref(n), s_ref(n, 0, 0.8f);
    scalar_kernels().mixture_risk(exact, ex, ey, ec, es, n, m.x.data(), m.y.data(), m.c.data(),
                                  m.s.data(), m.w.data(), 24, p_ref.data(), s_ref.data());
    Mixture far = m;
    for (int h = 0; h < 24; ++h) far.x[h] = 30.0f + static_cast<float>(h);
    for (const KernelTable* k : usable_kernels()) {
      Buffer<float> p(n, 1), surv(n, 2, 0.8f);
      k->mixture_risk(g, ex, ey, ec, es, n, m.x.data(), m.y.data(), m.c.data(), m.s.data(),
                      m.w.data(), 24, p.data(), surv.data());
      for (int i = 0; i < n; ++i) {
        EXPECT_NEAR(p[i], p_ref[i], 2e-6) << k->isa << " n = " << n << " i = " << i;
        EXPECT_NEAR(surv[i], s_ref[i], 2e-6) << k->isa << " n = " << n << " i = " << i;
      }
      Buffer<float> pf(n, 1), sf(n, 2, 0.8f);
      k->mixture_risk(g, ex, ey, ec, es, n, far.x.data(), far.y.data(), far.c.data(), far.s.data(),
                      far.w.data(), 24, pf.data(), sf.data());
      for (int i = 0; i < n; ++i) {
        EXPECT_EQ(pf[i], 0.0f) << k->isa << " n = " << n << " i = " << i;
        EXPECT_EQ(sf[i], 0.8f) << k->isa << " n = " << n << " i = " << i;
      }
      // A NaN weight is not skipped: it reaches the sum (which the kernels
      // then give as NaN or clamp to 1), it is not dropped as a far one.
      Mixture bad = far;
      bad.w[5] = NAN;
      Buffer<float> pb(n, 1), sb(n, 2, 0.8f);
      k->mixture_risk(g, ex, ey, ec, es, n, bad.x.data(), bad.y.data(), bad.c.data(), bad.s.data(),
                      bad.w.data(), 24, pb.data(), sb.data());
      for (int i = 0; i < n; ++i) {
        EXPECT_TRUE(std::isnan(pb[i]) || pb[i] == 1.0f) << k->isa << " i = " << i << ": " << pb[i];
      }
    }
  }
}

// With the table, the SIMD kernels first cull the ego poses beyond the
// table's reach of the box around the whole mixture, in blocks of 256
// lanes. Over a spread of ego poses (most far, some near, several blocks),
// every lane agrees with the scalar kernel on the same table, a lane the
// scalar kernel gives exactly 0 is exactly 0 with its survival unchanged,
// and a NaN pose among far lanes is evaluated as the scalar kernel does it
// (not culled). More components than
// the cull handles (256) take the unculled path and agree as well.
TEST(Risk, FarEgoPosesAreCulledExactly) {
  std::vector<float> table;
  const RiskGeometry g = with_table(car_geometry(0.6f), 512, &table);
  for (int n : {5, 64, 255, 256, 257, 700}) {
    for (int hyps : {1, 16, 300}) {
      TestRng rng(977 + n + hyps);
      EgoPoses e(rng, n, 60.0f);
      e.x[n / 2] = NAN;
      Mixture m = random_mixture(rng, hyps, 3.0f);
      for (int h = 0; h < hyps; ++h) m.x[h] += 10.0f;
      Buffer<float> p_ref(n), s_ref(n, 0, 0.7f);
      scalar_kernels().mixture_risk(g, e.x.data(), e.y.data(), e.c.data(), e.s.data(), n,
                                    m.x.data(), m.y.data(), m.c.data(), m.s.data(), m.w.data(),
                                    hyps, p_ref.data(), s_ref.data());
      int zeros = 0;
      for (const KernelTable* k : usable_kernels()) {
        Buffer<float> p(n, 3), surv(n, 1, 0.7f);
        k->mixture_risk(g, e.x.data(), e.y.data(), e.c.data(), e.s.data(), n, m.x.data(),
                        m.y.data(), m.c.data(), m.s.data(), m.w.data(), hyps, p.data(),
                        surv.data());
        for (int i = 0; i < n; ++i) {
          if (std::isnan(p_ref[i])) {
            EXPECT_TRUE(std::isnan(p[i])) << k->isa << " n = " << n << ": " << p[i];
            continue;
          }
          EXPECT_NEAR(p[i], p_ref[i], 2e-6) << k->isa << " n = " << n << " i = " << i;
          EXPECT_NEAR(surv[i], s_ref[i], 2e-6) << k->isa << " n = " << n << " i = " << i;
          if (p_ref[i] == 0.0f) {
            ++zeros;
            EXPECT_EQ(p[i], 0.0f) << k->isa << " n = " << n << " i = " << i;
            EXPECT_EQ(surv[i], 0.7f) << k->isa << " n = " << n << " i = " << i;
          }
        }
      }
      if (n >= 64) {
        EXPECT_GT(zeros, 0) << "n = " << n;  // the case culls something
      }
    }
  }
}

TEST(Risk, OneCircleEachIsTheDiskProbability) {
  RiskGeometry g;
  g.ego_circles = g.agent_circles = 1;
  g.ego_radius = 1.0f;
  g.agent_radius = 0.5f;
  g.sigma = 0.8;
  for (const KernelTable* k : usable_kernels()) {
    for (float d : {0.0f, 0.7f, 1.5f, 2.5f, 4.0f, 9.0f}) {
      const float ex = 0.0f, ey = 0.0f, ec = 1.0f, es = 0.0f;
      const float ax = d * 0.6f, ay = d * 0.8f, ac = 0.0f, as = 1.0f, w = 1.0f;
      float p, surv = 1.0f;
      k->mixture_risk(g, &ex, &ey, &ec, &es, 1, &ax, &ay, &ac, &as, &w, 1, &p, &surv);
      const double expect = detail::disk_probability_reference(d / 0.8, 1.5 / 0.8);
      EXPECT_NEAR(p, expect, 1e-6) << k->isa << " d = " << d;
      EXPECT_NEAR(surv, 1.0 - expect, 1e-6) << k->isa;
    }
  }
}

TEST(Risk, MixtureIsTheWeightedSumAndSurvivalMultiplies) {
  const RiskGeometry g = car_geometry(0.5f);
  TestRng rng(5);
  const Mixture m = random_mixture(rng, 5, 4.0f);
  const float ex = 0.3f, ey = -0.2f, ec = 1.0f, es = 0.0f;
  for (const KernelTable* k : usable_kernels()) {
    double expect = 0.0;
    for (int h = 0; h < 5; ++h) {
      float ph, s = 1.0f, one = 1.0f;
      k->mixture_risk(g, &ex, &ey, &ec, &es, 1, &m.x[h], &m.y[h], &m.c[h], &m.s[h], &one, 1, &ph,
                      &s);
      expect += m.w[h] * ph;
    }
    float p, surv = 0.5f;
    k->mixture_risk(g, &ex, &ey, &ec, &es, 1, m.x.data(), m.y.data(), m.c.data(), m.s.data(),
                    m.w.data(), 5, &p, &surv);
    EXPECT_NEAR(p, expect, 1e-6) << k->isa;
    EXPECT_NEAR(surv, 0.5 * (1.0 - expect), 1e-6) << k->isa;
  }
}

// The union rule against Monte Carlo: for random relative poses, the exact
// probability that some ego circle and some agent circle overlap, estimated
// with 200k draws of the agent's position, against the kernel's pair-disk
// value. The rule is a lower bound; the test records how far below it is.
TEST(Risk, UnionRuleAgainstMonteCarlo) {
  const RiskGeometry g = car_geometry(0.5f);
  const float r = g.ego_radius + g.agent_radius;
  TestRng rng(99);
  double worst_abs = 0.0, worst_ratio = 1.0;
  int informative = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const float th_e = rng.uniform(-3.1f, 3.1f), th_a = rng.uniform(-3.1f, 3.1f);
    const float ex = 0.0f, ey = 0.0f, ec = std::cos(th_e), es = std::sin(th_e);
    const float ax = rng.uniform(-6.0f, 6.0f), ay = rng.uniform(-6.0f, 6.0f);
    const float ac = std::cos(th_a), as = std::sin(th_a), w = 1.0f;
    float p, surv = 1.0f;
    scalar_kernels().mixture_risk(g, &ex, &ey, &ec, &es, 1, &ax, &ay, &ac, &as, &w, 1, &p, &surv);
    const int draws = 200000;
    int hits = 0;
    for (int d = 0; d < draws; ++d) {
      // Box-Muller from the test generator.
      const double u1 = (rng.bits() + 1.0) / 4294967297.0, u2 = rng.bits() / 4294967296.0;
      const double rad = std::sqrt(-2.0 * std::log(u1)) * g.sigma;
      const double px = ax + rad * std::cos(2 * M_PI * u2), py = ay + rad * std::sin(2 * M_PI * u2);
      bool hit = false;
      for (int e = 0; e < g.ego_circles && !hit; ++e) {
        for (int a = 0; a < g.agent_circles && !hit; ++a) {
          const double dx = px + g.agent_offsets[a] * ac - (ex + g.ego_offsets[e] * ec);
          const double dy = py + g.agent_offsets[a] * as - (ey + g.ego_offsets[e] * es);
          hit = dx * dx + dy * dy <= double(r) * r;
        }
      }
      hits += hit;
    }
    const double mc = static_cast<double>(hits) / draws;
    // Standard error, floored by the rule of three for trials without a hit.
    const double se = std::sqrt(mc * (1 - mc) / draws) + 3.0 / draws;
    EXPECT_LE(p, mc + 4 * se) << "the pair-disk rule is a lower bound; trial " << trial;
    worst_abs = std::max(worst_abs, mc - p);
    if (mc > 0.01) {
      ++informative;
      worst_ratio = std::min(worst_ratio, p / mc);
      // Measured: the nearest pair disk carries most of the union's mass.
      EXPECT_GT(p / mc, 0.5) << "trial " << trial << " mc " << mc << " rule " << p;
    }
  }
  std::printf(
      "union rule vs Monte Carlo: worst absolute shortfall %.3f, worst ratio %.2f (%d "
      "informative trials)\n",
      worst_abs, worst_ratio, informative);
  EXPECT_GT(informative, 10);
}

}  // namespace
}  // namespace aimppi::kernels
