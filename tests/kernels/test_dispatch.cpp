// Variant selection: names, lookup, the best variant.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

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

TEST(Dispatch, UnknownNames) {
  EXPECT_EQ(find_kernels("avx1024"), nullptr);
  EXPECT_EQ(find_kernels(""), nullptr);
  EXPECT_EQ(find_kernels("Scalar"), nullptr);
}

}  // namespace
}  // namespace aimppi::kernels
