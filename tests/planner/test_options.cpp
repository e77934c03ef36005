// Invalid options and bad scenes give the documented status and a flagged
// braking fallback, never a crash.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "aimppi/aimppi.hpp"

namespace aimppi {
namespace {

Scene straight_scene() {
  Scene s;
  for (int i = 0; i <= 100; ++i) s.route.path.push_back({i * 1.0, 0.0});
  s.route.target_speed = 8.0;
  s.ego = {0.0, 0.5, 0.0, 6.0, 0.0};
  return s;
}

PlannerOptions small() {
  PlannerOptions o;
  o.mppi.samples = 64;
  o.mppi.steps = 20;
  o.execution.threads = 1;
  return o;
}

void expect_braking_fallback(const Plan& p, const EgoState& ego, const VehicleParams& v) {
  EXPECT_TRUE(p.fallback);
  EXPECT_FALSE(p.usable());
  EXPECT_EQ(p.outcome(), PlanOutcome::kFallback);
  ASSERT_FALSE(p.controls.empty());
  ASSERT_EQ(p.trajectory.size(), p.controls.size() + 1);
  for (const auto& u : p.controls) {
    EXPECT_LE(u.accel, 0.0);
    EXPECT_GE(u.accel, -v.max_decel - 1e-9);
    EXPECT_DOUBLE_EQ(u.steering_rate, 0.0);
  }
  for (std::size_t k = 1; k < p.trajectory.size(); ++k) {
    EXPECT_LE(p.trajectory[k].speed, p.trajectory[k - 1].speed + 1e-12);
    EXPECT_TRUE(is_finite(p.trajectory[k]));
  }
  if (is_finite(ego) && ego.speed > 0.0) {
    EXPECT_LT(p.controls[0].accel, 0.0);
  }
}

struct BadOption {
  const char* field;
  void (*apply)(PlannerOptions&);
};

TEST(Options, DefaultsAreValid) {
  EXPECT_TRUE(PlannerOptions().validate().is_ok());
}

TEST(Options, EachInvalidFieldIsNamed) {
  const BadOption cases[] = {
      {"mppi.samples", [](PlannerOptions& o) { o.mppi.samples = 0; }},
      {"mppi.steps", [](PlannerOptions& o) { o.mppi.steps = 100000; }},
      {"mppi.dt", [](PlannerOptions& o) { o.mppi.dt = -0.1; }},
      {"mppi.temperature", [](PlannerOptions& o) { o.mppi.temperature = 0.0; }},
      {"mppi.noise_accel_std", [](PlannerOptions& o) { o.mppi.noise_accel_std = NAN; }},
      {"mppi.ood_stop_fraction", [](PlannerOptions& o) { o.mppi.ood_stop_fraction = 0.6; }},
      {"mppi.ood_stop_fraction", [](PlannerOptions& o) { o.mppi.ood_stop_fraction = -0.1; }},
      {"mppi.recovery_fraction", [](PlannerOptions& o) { o.mppi.recovery_fraction = 0.7; }},
      {"mppi.recovery_speed", [](PlannerOptions& o) { o.mppi.recovery_speed = NAN; }},
      {"mppi.recovery_heading", [](PlannerOptions& o) { o.mppi.recovery_heading = -0.1; }},
      {"mppi.recovery_delay", [](PlannerOptions& o) { o.mppi.recovery_delay = INFINITY; }},
      {"cost.w_lateral", [](PlannerOptions& o) { o.cost.w_lateral = -1.0; }},
      {"cost.path_resolution", [](PlannerOptions& o) { o.cost.path_resolution = 0.0; }},
      {"vehicle.wheelbase", [](PlannerOptions& o) { o.vehicle.wheelbase = INFINITY; }},
      {"vehicle.max_decel", [](PlannerOptions& o) { o.vehicle.max_decel = 0.0; }},
      {"execution.chunk_samples", [](PlannerOptions& o) { o.execution.chunk_samples = 100; }},
      {"execution.threads", [](PlannerOptions& o) { o.execution.threads = -2; }},
      {"fallback.decel", [](PlannerOptions& o) { o.fallback.decel = 0.0; }},
  };
  for (const auto& c : cases) {
    PlannerOptions o = small();
    c.apply(o);
    const Status s = o.validate();
    EXPECT_EQ(s.code(), StatusCode::kInvalidOption) << c.field;
    EXPECT_NE(std::string(s.message()).find(c.field), std::string::npos)
        << c.field << " not named in: " << s.message();

    Planner planner(o);
    EXPECT_EQ(planner.setup_status().code(), StatusCode::kInvalidOption);
    const Scene scene = straight_scene();
    const Plan& p = planner.plan(scene);
    EXPECT_EQ(p.status.code(), StatusCode::kInvalidOption) << c.field;
    expect_braking_fallback(p, scene.ego, VehicleParams());
  }
}

// The interaction-aware methods plan on the predictor's time grid
// (aimppi/time_grid.hpp): validate() says so before any model is opened;
// path tracking may use any step within the bounds.
TEST(Options, InteractionAwareMethodsNeedThePredictorsTimeGrid) {
  const struct {
    const char* field;
    int steps;
    double dt;
  } cases[] = {{"mppi.steps", 42, kPredictorDt}, {"mppi.dt", 40, 0.05}, {"mppi.dt", 40, 0.1001}};
  for (const auto& c : cases) {
    PlannerOptions o = small();
    o.mppi.steps = c.steps;
    o.mppi.dt = c.dt;
    EXPECT_TRUE(o.validate().is_ok()) << "path tracking: " << c.field;
    o.method = Method::kOurs;
    o.prediction.model_path = "/nonexistent/garpm.safetensors";
    const Status s = o.validate();
    EXPECT_EQ(s.code(), StatusCode::kInvalidOption) << c.field;
    EXPECT_NE(std::string(s.message()).find(c.field), std::string::npos) << s.message();
    Planner planner(o);
    EXPECT_EQ(planner.setup_status().code(), StatusCode::kInvalidOption);
  }
  PlannerOptions o = small();
  o.method = Method::kOurs;
  o.prediction.model_path = "x";
  o.mppi.steps = 4 * kStepsPerToken;
  EXPECT_TRUE(o.validate().is_ok());
}

// The training-range options (docs/planner.md, "Outside the training
// ranges"): ood_sigma_scale in [1, 20] and sigma * ood_sigma_scale <= 20 m,
// sigma's own bound; check_ranges needs no check.
TEST(Options, OutOfDistributionOptions) {
  EXPECT_TRUE(PredictionOptions().check_ranges);
  EXPECT_DOUBLE_EQ(RiskOptions().ood_sigma_scale, 3.0);
  EXPECT_TRUE(RiskOptions().validate().is_ok());
  for (double scale : {1.0, 20.0}) {
    RiskOptions r;
    r.sigma = 0.5;
    r.ood_sigma_scale = scale;
    EXPECT_TRUE(r.validate().is_ok()) << scale;
  }
  for (double scale : {0.99, 20.5, -3.0, static_cast<double>(NAN), static_cast<double>(INFINITY)}) {
    RiskOptions r;
    r.ood_sigma_scale = scale;
    const Status s = r.validate();
    EXPECT_EQ(s.code(), StatusCode::kInvalidOption) << scale;
    EXPECT_NE(std::string(s.message()).find("risk.ood_sigma_scale"), std::string::npos)
        << s.message();
  }
  RiskOptions r;
  r.sigma = 10.0;
  r.ood_sigma_scale = 2.0;  // 20 m: the bound itself
  EXPECT_TRUE(r.validate().is_ok());
  r.ood_sigma_scale = 2.5;  // 25 m
  const Status s = r.validate();
  EXPECT_EQ(s.code(), StatusCode::kInvalidOption);
  EXPECT_NE(std::string(s.message()).find("risk.ood_sigma_scale"), std::string::npos);
  EXPECT_NE(std::string(s.message()).find("<= 20 m"), std::string::npos) << s.message();
  // Through the planner: an interaction-aware method validates the risk
  // options before it opens the model file.
  PlannerOptions o = small();
  o.method = Method::kOurs;
  o.prediction.model_path = "/nonexistent/garpm.safetensors";
  o.risk.ood_sigma_scale = 0.5;
  Planner planner(o);
  EXPECT_EQ(planner.setup_status().code(), StatusCode::kInvalidOption);
  EXPECT_NE(std::string(planner.setup_status().message()).find("risk.ood_sigma_scale"),
            std::string::npos);
  expect_braking_fallback(planner.plan(straight_scene()), straight_scene().ego, VehicleParams());
}

TEST(Options, NonFiniteEgoGivesInvalidInput) {
  Planner planner(small());
  ASSERT_TRUE(planner.setup_status().is_ok());
  for (double bad : {NAN, INFINITY, -INFINITY}) {
    for (int field = 0; field < 5; ++field) {
      Scene s = straight_scene();
      double* f[] = {&s.ego.x, &s.ego.y, &s.ego.heading, &s.ego.speed, &s.ego.steering};
      *f[field] = bad;
      const Plan& p = planner.plan(s);
      EXPECT_EQ(p.status.code(), StatusCode::kInvalidInput);
      EXPECT_NE(std::string(p.status.message()).find("scene.ego"), std::string::npos);
      expect_braking_fallback(p, s.ego, small().vehicle);
    }
  }
  // The planner recovers on the next good scene.
  const Plan& p = planner.plan(straight_scene());
  EXPECT_TRUE(p.status.is_ok()) << p.status.message();
  EXPECT_FALSE(p.fallback);
}

TEST(Options, BadRoutes) {
  PlannerOptions o = small();
  o.execution.max_route_points = 64;
  Planner planner(o);
  Scene s = straight_scene();
  s.route.path.clear();
  EXPECT_EQ(planner.plan(s).status.code(), StatusCode::kEmptyInput);
  EXPECT_TRUE(planner.plan(s).fallback);
  s.route.path = {{0, 0}};
  EXPECT_EQ(planner.plan(s).status.code(), StatusCode::kEmptyInput);
  s = straight_scene();
  s.route.path.resize(50);
  s.route.path[10].y = NAN;
  EXPECT_EQ(planner.plan(s).status.code(), StatusCode::kInvalidInput);
  s = straight_scene();  // 101 points > capacity 64
  EXPECT_EQ(planner.plan(s).status.code(), StatusCode::kOversizedInput);
  s.route.path = {{0, 0}, {0, 0}};
  EXPECT_EQ(planner.plan(s).status.code(), StatusCode::kInvalidInput);
  s = straight_scene();
  s.route.path.resize(50);
  s.route.target_speed = NAN;
  EXPECT_EQ(planner.plan(s).status.code(), StatusCode::kInvalidInput);
}

}  // namespace
}  // namespace aimppi
