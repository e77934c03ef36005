// Variant selection: names, lookup, the best variant, and the one module
// that says what the CPU supports (kernels/cpu_features.hpp).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "kernels/cpu_features.hpp"
#include "kernels/kernels.hpp"

namespace aimppi::kernels {
namespace {

TEST(Dispatch, UsableKernelsStartWithScalar) {
  const auto tables = usable_kernels();
  ASSERT_FALSE(tables.empty());
  EXPECT_EQ(tables.front(), &scalar_kernels());
  EXPECT_STREQ(tables.front()->isa, "scalar");
  for (const KernelTable* t : tables) {
    SCOPED_TRACE(t->isa);
    EXPECT_EQ(find_kernels(t->isa), t);
    EXPECT_NE(t->gaussian_noise, nullptr);
    EXPECT_NE(t->rollout, nullptr);
    EXPECT_NE(t->polyline_distance, nullptr);
    EXPECT_NE(t->tracking_cost, nullptr);
    EXPECT_NE(t->importance_weights, nullptr);
    EXPECT_NE(t->weighted_sum, nullptr);
  }
}

TEST(Dispatch, BestIsTheWidestUsable) {
  const auto tables = usable_kernels();
  EXPECT_EQ(&best_kernels(), tables.back());
  EXPECT_EQ(&best_kernels(), &best_kernels());
}

TEST(CpuFeatures, NamesRoundTrip) {
  for (cpu::Isa isa : {cpu::Isa::kScalar, cpu::Isa::kSse2, cpu::Isa::kAvx2, cpu::Isa::kAvx512}) {
    cpu::Isa back;
    ASSERT_TRUE(cpu::parse(cpu::name(isa), &back)) << cpu::name(isa);
    EXPECT_EQ(back, isa);
  }
  cpu::Isa out;
  EXPECT_FALSE(cpu::parse("avx512bw", &out));  // the one set of names
  EXPECT_FALSE(cpu::parse("baseline", &out));
}

// Wider sets imply the narrower ones, the baseline always runs, and a
// kernel table exists exactly for each supported set this build has.
TEST(CpuFeatures, SupportIsConsistent) {
  EXPECT_TRUE(cpu::supported(cpu::Isa::kScalar));
  EXPECT_TRUE(cpu::supported(cpu::baseline()));
  EXPECT_TRUE(!cpu::supported(cpu::Isa::kAvx512) || cpu::supported(cpu::Isa::kAvx2));
  EXPECT_TRUE(!cpu::supported(cpu::Isa::kAvx2) || cpu::supported(cpu::Isa::kSse2));
  EXPECT_TRUE(!cpu::has_avx512_bf16() || cpu::supported(cpu::Isa::kAvx512));
  for (cpu::Isa isa : {cpu::Isa::kScalar, cpu::Isa::kSse2, cpu::Isa::kAvx2, cpu::Isa::kAvx512}) {
    const KernelTable* t = find_kernels(cpu::name(isa));
    if (!cpu::supported(isa)) {
      EXPECT_EQ(t, nullptr) << cpu::name(isa);
    } else if (t != nullptr) {
      EXPECT_EQ(t->isa, cpu::name(isa));
    }
  }
  std::printf("this CPU: sse2 %d, avx2 %d, avx512 %d, avx512_bf16 %d; kernels: %s\n",
              cpu::supported(cpu::Isa::kSse2), cpu::supported(cpu::Isa::kAvx2),
              cpu::supported(cpu::Isa::kAvx512), cpu::has_avx512_bf16(), best_kernels().isa);
}

TEST(Dispatch, UnknownNames) {
  EXPECT_EQ(find_kernels("avx1024"), nullptr);
  EXPECT_EQ(find_kernels(""), nullptr);
  EXPECT_EQ(find_kernels("Scalar"), nullptr);
}

}  // namespace
}  // namespace aimppi::kernels
