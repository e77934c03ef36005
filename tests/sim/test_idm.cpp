// IDM acceleration against hand-computed values.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "aimppi/sim/agent.hpp"

namespace aimppi::sim {
namespace {

IdmParams params() {
  IdmParams p;
  p.desired_speed = 10.0;
  p.time_headway = 1.5;
  p.min_gap = 2.0;
  p.max_accel = 1.0;
  p.comfortable_decel = 2.0;
  p.exponent = 4.0;
  return p;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(Idm, FreeRoad) {
  // a [1 - (5/10)^4] = 0.9375
  EXPECT_DOUBLE_EQ(idm_accel(params(), 5.0, kInf, 0.0), 0.9375);
  EXPECT_DOUBLE_EQ(idm_free_accel(params(), 5.0), 0.9375);
  EXPECT_DOUBLE_EQ(idm_accel(params(), 10.0, kInf, 0.0), 0.0);
  // Above the desired speed the free term brakes: 1 - 2^4 = -15.
  EXPECT_DOUBLE_EQ(idm_free_accel(params(), 20.0), -15.0);
}

TEST(Idm, ClosingOnALeader) {
  // v = 10, v_lead = 8, s = 20: s* = 2 + 10*1.5 + 10*2/(2 sqrt(1*2)) = 24.0710678...
  // a = 1 [1 - 1 - (s*/20)^2] = -1.4485407640...
  EXPECT_NEAR(idm_accel(params(), 10.0, 20.0, 8.0), -1.4485407640085655, 1e-12);
}

TEST(Idm, OpeningGapClampsTheDynamicTermAtZero) {
  // v = 5, v_lead = 10, s = 10: v T + v dv / (2 sqrt(ab)) = 7.5 - 8.84 < 0, so s* = s0 = 2
  // and a = 1 - 0.5^4 - 0.2^2 = 0.8975.
  EXPECT_NEAR(idm_accel(params(), 5.0, 10.0, 10.0), 0.8975, 1e-12);
}

TEST(Idm, StandstillAtTheMinimumGapHoldsStill) {
  EXPECT_NEAR(idm_accel(params(), 0.0, 2.0, 0.0), 0.0, 1e-12);
  // Closer than s0 pushes back: (2/1)^2 = 4.
  EXPECT_NEAR(idm_accel(params(), 0.0, 1.0, 0.0), -3.0, 1e-12);
}

TEST(Idm, GapIsFlooredSoOverlapsStayFinite) {
  const double a0 = idm_accel(params(), 5.0, 0.0, 0.0);
  const double a_neg = idm_accel(params(), 5.0, -3.0, 0.0);
  EXPECT_TRUE(std::isfinite(a0));
  EXPECT_DOUBLE_EQ(a0, a_neg);
  EXPECT_DOUBLE_EQ(a0, idm_accel(params(), 5.0, kIdmMinGap, 0.0));
}

TEST(Idm, ValidateNamesTheField) {
  IdmParams p = params();
  p.comfortable_decel = 0.0;
  const Status s = p.validate();
  EXPECT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("idm.comfortable_decel"), std::string_view::npos);
  EXPECT_TRUE(params().validate().is_ok());
}

}  // namespace
}  // namespace aimppi::sim
