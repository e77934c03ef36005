// gaussian_noise: Philox bits against Random123's known answers, the
// documented counter layout, SIMD variants against the scalar reference, and
// the moments of the normals.
#include <Random123/philox.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>

#include "kernels/kernel_test_support.hpp"
#include "kernels/kernels.hpp"

namespace aimppi::kernels {
namespace {

using testing::Buffer;
using testing::kSizes;
using testing::TestRng;

// Random123's kat_vectors, "philox4x32 10": counter, key, expected words.
struct Kat {
  std::uint32_t ctr[4];
  std::uint32_t key[2];
  std::uint32_t out[4];
};
constexpr Kat kKats[] = {
    {{0, 0, 0, 0}, {0, 0}, {0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8}},
    {{0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff},
     {0xffffffff, 0xffffffff},
     {0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd}},
    {{0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344},
     {0xa4093822, 0x299f31d0},
     {0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1}},
};

// Every variant, with the KAT counter placed at lane `lane` of an n-sample
// call (first_sample = ctr[1] - lane): Philox bits are exact.
TEST(Noise, PhiloxKnownAnswersEveryVariant) {
  for (const KernelTable* t : usable_kernels()) {
    SCOPED_TRACE(t->isa);
    for (const Kat& kat : kKats) {
      const std::uint64_t seed = (std::uint64_t{kat.key[1]} << 32) | kat.key[0];
      const std::uint64_t cycle = (std::uint64_t{kat.ctr[3]} << 32) | kat.ctr[2];
      for (int n : {1, 5, 17, 40}) {
        for (int lane : {0, n / 2, n - 1}) {
          Buffer<float> z0(n), z1(n);
          Buffer<std::uint32_t> b0(n), b1(n);
          t->gaussian_noise(seed, cycle, kat.ctr[0], kat.ctr[1] - static_cast<std::uint32_t>(lane),
                            n, z0.data(), z1.data(), b0.data(), b1.data());
          EXPECT_EQ(b0[lane], kat.out[0]) << "n=" << n << " lane=" << lane;
          EXPECT_EQ(b1[lane], kat.out[1]) << "n=" << n << " lane=" << lane;
        }
      }
    }
  }
}

// The scalar kernel against a direct Random123 call with the documented
// layout key = {seed lo, seed hi}, counter = {step, first + i, cycle lo, hi},
// and the documented Box-Muller transform (computed in double: the float
// kernel is within 1e-5 absolute).
TEST(Noise, ScalarMatchesDocumentedLayout) {
  const std::uint64_t seed = 0x0123456789abcdefull;
  const std::uint64_t cycle = 0xfedcba9876543210ull;
  const std::uint32_t step = 7, first = 0xfffffff0u;  // wraps past 2^32
  const int n = 64;
  Buffer<float> z0(n), z1(n);
  Buffer<std::uint32_t> b0(n), b1(n);
  scalar_kernels().gaussian_noise(seed, cycle, step, first, n, z0.data(), z1.data(), b0.data(),
                                  b1.data());
  const r123::Philox4x32 philox;
  const r123::Philox4x32::key_type key = {{0x89abcdefu, 0x01234567u}};
  for (int i = 0; i < n; ++i) {
    const r123::Philox4x32::ctr_type ctr = {
        {step, first + static_cast<std::uint32_t>(i), 0x76543210u, 0xfedcba98u}};
    const auto r = philox(ctr, key);
    ASSERT_EQ(b0[i], r.v[0]);
    ASSERT_EQ(b1[i], r.v[1]);
    const double u0 = ((r.v[0] >> 8) + 1.0) * 0x1p-24;
    const double u1 = (r.v[1] >> 8) * 0x1p-24;
    const double radius = std::sqrt(-2.0 * std::log(u0));
    EXPECT_NEAR(z0[i], radius * std::cos(2.0 * std::numbers::pi * u1), 1e-5);
    EXPECT_NEAR(z1[i], radius * std::sin(2.0 * std::numbers::pi * u1), 1e-5);
  }
}

// SIMD against scalar on every size, at aligned and misaligned (+1 float)
// outputs, with and without the bit outputs. Bits exact; normals within
// 2e-6 absolute (|z| < 5.8 always: u0 >= 2^-24; xsimd's log, sqrt and
// sincos are within a few ulps, about 5e-7 at |z| = 5.8).
TEST(Noise, SimdMatchesScalar) {
  TestRng rng(1);
  for (const KernelTable* t : testing::simd_variants()) {
    SCOPED_TRACE(t->isa);
    for (int n : kSizes) {
      for (int offset : {0, 1}) {
        const std::uint64_t seed = (std::uint64_t{rng.bits()} << 32) | rng.bits();
        const std::uint64_t cycle = (std::uint64_t{rng.bits()} << 32) | rng.bits();
        const std::uint32_t step = rng.bits() % 400, first = rng.bits();
        Buffer<float> rz0(n), rz1(n), z0(n, offset), z1(n, offset);
        Buffer<std::uint32_t> rb0(n), rb1(n), b0(n, offset), b1(n, offset);
        scalar_kernels().gaussian_noise(seed, cycle, step, first, n, rz0.data(), rz1.data(),
                                        rb0.data(), rb1.data());
        t->gaussian_noise(seed, cycle, step, first, n, z0.data(), z1.data(), b0.data(), b1.data());
        for (int i = 0; i < n; ++i) {
          ASSERT_EQ(b0[i], rb0[i]) << "n=" << n << " i=" << i;
          ASSERT_EQ(b1[i], rb1[i]) << "n=" << n << " i=" << i;
          ASSERT_NEAR(z0[i], rz0[i], 2e-6f) << "n=" << n << " i=" << i;
          ASSERT_NEAR(z1[i], rz1[i], 2e-6f) << "n=" << n << " i=" << i;
        }
        EXPECT_TRUE(z0.guard_intact() && z1.guard_intact() && b0.guard_intact() &&
                    b1.guard_intact());
        // Without bit outputs the normals are the same.
        Buffer<float> y0(n, offset), y1(n, offset);
        t->gaussian_noise(seed, cycle, step, first, n, y0.data(), y1.data(), nullptr, nullptr);
        for (int i = 0; i < n; ++i) {
          ASSERT_TRUE(testing::same_bits(y0[i], z0[i]) && testing::same_bits(y1[i], z1[i]));
        }
      }
    }
  }
}

// Mean ~0 and variance ~1 over 100k draws of each output, z0 and z1
// uncorrelated. Bounds are about 6 standard errors (mean: 1/sqrt(1e5) =
// 0.0032; variance: sqrt(2/1e5) = 0.0045).
TEST(Noise, MomentsOfNormals) {
  constexpr int kN = 100000;
  for (const KernelTable* t : usable_kernels()) {
    SCOPED_TRACE(t->isa);
    Buffer<float> z0(kN), z1(kN);
    t->gaussian_noise(0x5eed, 3, 11, 0, kN, z0.data(), z1.data(), nullptr, nullptr);
    for (const Buffer<float>* z : {&z0, &z1}) {
      double sum = 0.0, sum2 = 0.0;
      for (int i = 0; i < kN; ++i) {
        ASSERT_TRUE(std::isfinite((*z)[i]));
        ASSERT_LT(std::fabs((*z)[i]), 5.8f);
        sum += (*z)[i];
        sum2 += double((*z)[i]) * (*z)[i];
      }
      const double mean = sum / kN;
      EXPECT_NEAR(mean, 0.0, 0.02);
      EXPECT_NEAR(sum2 / kN - mean * mean, 1.0, 0.03);
    }
    double cross = 0.0;
    for (int i = 0; i < kN; ++i) cross += double(z0[i]) * z1[i];
    EXPECT_NEAR(cross / kN, 0.0, 0.02);
  }
}

// Different steps, samples and cycles give different streams.
TEST(Noise, CountersSeparateStreams) {
  const KernelTable& t = scalar_kernels();
  const int n = 16;
  Buffer<float> a0(n), a1(n), b0(n), b1(n), c0(n), c1(n);
  t.gaussian_noise(1, 0, 0, 0, n, a0.data(), a1.data(), nullptr, nullptr);
  t.gaussian_noise(1, 0, 1, 0, n, b0.data(), b1.data(), nullptr, nullptr);
  t.gaussian_noise(1, 1, 0, 0, n, c0.data(), c1.data(), nullptr, nullptr);
  int same = 0;
  for (int i = 0; i < n; ++i) same += (a0[i] == b0[i]) + (a0[i] == c0[i]);
  EXPECT_EQ(same, 0);
}

}  // namespace
}  // namespace aimppi::kernels
