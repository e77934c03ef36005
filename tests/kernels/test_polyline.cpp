// polyline_distance: a crafted L-shaped path with known answers (including
// ties), window limits, SIMD against scalar.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "kernels/kernel_test_support.hpp"
#include "kernels/kernels.hpp"

namespace aimppi::kernels {
namespace {

using testing::Buffer;
using testing::TestPath;
using testing::TestRng;

// (0,0) -> (10,0) -> (10,10) in 1 m segments: segments 0..9 along +x,
// 10..19 along +y. All coordinates are small integers, so every answer below
// is exact in float, ties included.
TestPath l_path() {
  TestPath p;
  p.add_edge(0, 0, 10, 0, 10);
  p.add_edge(10, 0, 10, 10, 10);
  return p;
}

struct Expected {
  float x, y, d2, ux, uy, s;
};

void expect_nearest(const KernelTable& t, const PathView& path, int lo, int hi,
                    const std::vector<Expected>& cases, int repeat) {
  // Repeat the cases so that the SIMD main loop and tail both see them.
  const int n = static_cast<int>(cases.size()) * repeat;
  Buffer<float> x(n), y(n), d2(n), ux(n), uy(n), s(n);
  for (int i = 0; i < n; ++i) {
    x[i] = cases[i % cases.size()].x;
    y[i] = cases[i % cases.size()].y;
  }
  t.polyline_distance(path, lo, hi, x.data(), y.data(), n, d2.data(), ux.data(), uy.data(),
                      s.data());
  for (int i = 0; i < n; ++i) {
    const Expected& e = cases[i % cases.size()];
    SCOPED_TRACE("point (" + std::to_string(e.x) + ", " + std::to_string(e.y) + ")");
    EXPECT_EQ(d2[i], e.d2);
    EXPECT_EQ(ux[i], e.ux);
    EXPECT_EQ(uy[i], e.uy);
    EXPECT_EQ(s[i], e.s);
  }
}

TEST(Polyline, LShapedPath) {
  const TestPath path = l_path();
  const std::vector<Expected> cases = {
      {5, 2, 4, 1, 0, 5},               // beside the first leg
      {12, 5, 4, 0, 1, 15},             // beside the second leg
      {-3, 0, 9, 1, 0, 0},              // before the start: clamped to (0, 0)
      {13, 14, 25, 0, 1, 20},           // past the end: clamped to (10, 10)
      {8, 1, 1, 1, 0, 8},               // inside the corner, nearer the first leg
      {12, -2, 8, 1, 0, 10},            // outside the corner: tie at the vertex, lowest j wins
      {9.5f, 0.5f, 0.25f, 1, 0, 9.5f},  // inside the corner on the bisector: tie, lowest j
      {3, 0, 0, 1, 0, 3},               // on the path
  };
  for (const KernelTable* t : usable_kernels()) {
    SCOPED_TRACE(t->isa);
    expect_nearest(*t, path.view(), 0, 20, cases, 5);
  }
}

TEST(Polyline, WindowRestrictsSegments) {
  const TestPath path = l_path();
  // Only the second leg: (5, 2) projects to (10, 2) instead of (5, 0).
  const std::vector<Expected> second_leg = {{5, 2, 25, 0, 1, 12}, {12, 5, 4, 0, 1, 15}};
  // A single segment, 3: [3, 4] x {0}.
  const std::vector<Expected> one_segment = {{5, 2, 5, 1, 0, 4}, {0, 0, 9, 1, 0, 3}};
  for (const KernelTable* t : usable_kernels()) {
    SCOPED_TRACE(t->isa);
    expect_nearest(*t, path.view(), 10, 20, second_leg, 9);
    expect_nearest(*t, path.view(), 3, 4, one_segment, 9);
  }
}

// SIMD against scalar: bit-identical d2, direction and arc length (same
// operation order, no FMA contraction), on points scattered around a curved
// path, random windows, every size, aligned and misaligned, with a NaN point.
TEST(Polyline, SimdMatchesScalarExactly) {
  const TestPath path = testing::curved_path(200);
  TestRng rng(4);
  for (const KernelTable* t : testing::simd_variants()) {
    for (int n : testing::kSizes) {
      for (int offset : {0, 1}) {
        SCOPED_TRACE(std::string(t->isa) + " n=" + std::to_string(n) +
                     " offset=" + std::to_string(offset));
        const int lo = rng.index(150);
        const int hi = lo + 1 + rng.index(40);
        Buffer<float> x(n, offset), y(n, offset);
        for (int i = 0; i < n; ++i) {
          const int j = rng.index(200);
          x[i] = path.px[j] + rng.uniform(-6.0f, 6.0f);
          y[i] = path.py[j] + rng.uniform(-6.0f, 6.0f);
        }
        if (n >= 9) x[n / 2] = std::numeric_limits<float>::quiet_NaN();
        Buffer<float> rd2(n), rux(n), ruy(n), rs(n);
        Buffer<float> d2(n, offset), ux(n, offset), uy(n, offset), s(n, offset);
        scalar_kernels().polyline_distance(path.view(), lo, hi, x.data(), y.data(), n, rd2.data(),
                                           rux.data(), ruy.data(), rs.data());
        t->polyline_distance(path.view(), lo, hi, x.data(), y.data(), n, d2.data(), ux.data(),
                             uy.data(), s.data());
        for (int i = 0; i < n; ++i) {
          const bool nan = std::isnan(rd2[i]);
          ASSERT_EQ(std::isnan(d2[i]), nan) << i;
          ASSERT_TRUE(nan || testing::same_bits(d2[i], rd2[i])) << i;
          ASSERT_TRUE(testing::same_bits(ux[i], rux[i])) << i;
          ASSERT_TRUE(testing::same_bits(uy[i], ruy[i])) << i;
          ASSERT_TRUE(testing::same_bits(s[i], rs[i])) << i;  // NaN point: t = 0, s = s0[lo]
        }
        EXPECT_TRUE(d2.guard_intact() && ux.guard_intact() && uy.guard_intact() &&
                    s.guard_intact());
      }
    }
  }
}

}  // namespace
}  // namespace aimppi::kernels
