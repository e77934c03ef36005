// The kinematic bicycle against steps computed by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "aimppi/dynamics.hpp"

namespace aimppi {
namespace {

TEST(Dynamics, StraightAcceleration) {
  VehicleParams p;
  const EgoState s{1.0, 2.0, 0.0, 10.0, 0.0};
  Control eff;
  const EgoState n = step_bicycle(p, s, {2.0, 0.0}, 0.1, &eff);
  EXPECT_DOUBLE_EQ(n.x, 2.0);  // 1 + 10 * cos(0) * 0.1
  EXPECT_DOUBLE_EQ(n.y, 2.0);
  EXPECT_DOUBLE_EQ(n.heading, 0.0);
  EXPECT_DOUBLE_EQ(n.speed, 10.2);
  EXPECT_NEAR(eff.accel, 2.0, 1e-12);
}

TEST(Dynamics, TurningStep) {
  VehicleParams p;
  p.wheelbase = 2.5;
  const EgoState s{0.0, 0.0, M_PI / 2, 5.0, 0.2};
  const EgoState n = step_bicycle(p, s, {0.0, 0.5}, 0.1);
  EXPECT_NEAR(n.x, 5.0 * std::cos(M_PI / 2) * 0.1, 1e-12);
  EXPECT_NEAR(n.y, 0.5, 1e-12);
  // heading' = pi/2 + 5 tan(0.2) / 2.5 * 0.1 = pi/2 + 0.0405420...
  EXPECT_NEAR(n.heading, M_PI / 2 + 5.0 * std::tan(0.2) / 2.5 * 0.1, 1e-12);
  EXPECT_NEAR(n.heading - M_PI / 2, 0.04054201, 1e-7);
  EXPECT_NEAR(n.steering, 0.25, 1e-12);
}

TEST(Dynamics, LimitsAreApplied) {
  VehicleParams p;  // max_accel 3, max_decel 6, max_steering 0.6, rate 0.7
  Control eff;
  // Braking harder than the limit, and the speed floor at zero.
  EgoState n = step_bicycle(p, {0, 0, 0, 0.3, 0.59}, {-50.0, 5.0}, 0.1, &eff);
  EXPECT_DOUBLE_EQ(n.speed, 0.0);       // 0.3 - 0.6 clamped to 0
  EXPECT_NEAR(eff.accel, -3.0, 1e-12);  // effective: (0 - 0.3) / 0.1
  EXPECT_DOUBLE_EQ(n.steering, 0.6);    // 0.59 + 0.07 clamped to 0.6
  EXPECT_NEAR(eff.steering_rate, 0.1, 1e-12);
  // Acceleration beyond the limit.
  n = step_bicycle(p, {0, 0, 0, 10.0, 0.0}, {9.0, 0.0}, 0.1, &eff);
  EXPECT_DOUBLE_EQ(n.speed, 10.3);
  EXPECT_NEAR(eff.accel, 3.0, 1e-12);
  // Top speed.
  n = step_bicycle(p, {0, 0, 0, 29.9, 0.0}, {3.0, 0.0}, 0.1, &eff);
  EXPECT_DOUBLE_EQ(n.speed, 30.0);
}

TEST(Dynamics, FiniteCheck) {
  EXPECT_TRUE(is_finite(EgoState{1, 2, 3, 4, 0.1}));
  EXPECT_FALSE(is_finite(EgoState{NAN, 0, 0, 0, 0}));
  EXPECT_FALSE(is_finite(EgoState{0, 0, INFINITY, 0, 0}));
  EXPECT_FALSE(is_finite(EgoState{0, 0, 0, -1.0, 0}));
}

}  // namespace
}  // namespace aimppi
