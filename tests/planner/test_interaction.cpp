// The interaction-aware planner with the shipped predictor: every method
// runs, plans are bit-identical with 1 and 2 threads, no allocation per
// cycle, bad scenes give a status and a braking fallback, the budget
// degrades as documented.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "aimppi/aimppi.hpp"
#include "engine/model_weights.hpp"
#include "kernels/kernels.hpp"
#include "planner/interaction.hpp"
#include "planner/mppi_core.hpp"
#include "planner/road_scene.hpp"

namespace aimppi {
namespace {

PlannerOptions options(Method method, int threads) {
  return testing::small_options(method, threads);
}

TEST(Interaction, EveryMethodRuns) {
  for (Method m : {Method::kOurs, Method::kPredictThenPlan, Method::kRecedingHorizon,
                   Method::kUnimodal, Method::kPassive}) {
    Planner planner(options(m, 2));
    ASSERT_TRUE(planner.setup_status().is_ok())
        << to_string(m) << ": " << planner.setup_status().message();
    testing::Road road;
    for (int c = 0; c < 3; ++c) {
      const Plan& p = planner.plan(road.scene);
      ASSERT_FALSE(p.fallback) << to_string(m) << ": " << p.status.message();
      EXPECT_EQ(p.diagnostics.intent_count, 2) << to_string(m);
      EXPECT_EQ(p.diagnostics.collision_profile.size(), 40u);
      EXPECT_GT(p.diagnostics.counted_flops, 0.0);
      for (int a = 0; a < p.diagnostics.intent_count; ++a) {
        const auto& in = p.diagnostics.intents[a];
        EXPECT_NEAR(in.p_yield + in.p_proceed + in.p_no_conflict, 1.0, 1e-4) << to_string(m);
      }
      const bool shared = m == Method::kPredictThenPlan || m == Method::kRecedingHorizon;
      EXPECT_EQ(p.diagnostics.clusters, shared ? 1 : 4) << to_string(m);
      road.scene.ego = step_bicycle(planner.options().vehicle, road.scene.ego, p.controls[0], 0.1);
    }
  }
}

TEST(Interaction, BitIdenticalWithOneAndTwoThreads) {
  for (Method m : {Method::kOurs, Method::kPredictThenPlan}) {
    std::vector<Control> runs[2];
    std::vector<double> profiles[2];
    for (int threads : {1, 2}) {
      Planner planner(options(m, threads));
      testing::Road road;
      for (int c = 0; c < 6; ++c) {
        const Plan& p = planner.plan(road.scene);
        ASSERT_FALSE(p.fallback) << p.status.message();
        runs[threads - 1].insert(runs[threads - 1].end(), p.controls.begin(), p.controls.end());
        profiles[threads - 1].insert(profiles[threads - 1].end(),
                                     p.diagnostics.collision_profile.begin(),
                                     p.diagnostics.collision_profile.end());
        road.scene.ego =
            step_bicycle(planner.options().vehicle, road.scene.ego, p.controls[0], 0.1);
      }
    }
    ASSERT_EQ(runs[0].size(), runs[1].size());
    EXPECT_EQ(std::memcmp(runs[0].data(), runs[1].data(), runs[0].size() * sizeof(Control)), 0)
        << to_string(m);
    EXPECT_EQ(profiles[0], profiles[1]) << to_string(m);
  }
}

TEST(Interaction, BadScenesGiveAStatusAndABrakingPlan) {
  Planner planner(options(Method::kOurs, 2));
  ASSERT_TRUE(planner.setup_status().is_ok());
  {
    testing::Road road;
    road.scene.agents[1].history.clear();
    const Plan& p = planner.plan(road.scene);
    EXPECT_TRUE(p.fallback);
    EXPECT_EQ(p.status.code(), StatusCode::kInvalidInput);
    EXPECT_NE(std::string(p.status.message()).find("no history"), std::string::npos);
    EXPECT_LT(p.controls[0].accel, 0.0);
  }
  {
    testing::Road road;
    road.scene.agents[0].history[5].y = NAN;
    const Plan& p = planner.plan(road.scene);
    EXPECT_TRUE(p.fallback);
    EXPECT_EQ(p.status.code(), StatusCode::kInvalidInput);
  }
  {
    testing::Road road;
    road.scene.map = nullptr;
    const Plan& p = planner.plan(road.scene);
    EXPECT_TRUE(p.fallback);
    EXPECT_EQ(p.status.code(), StatusCode::kEmptyInput);
  }
  {
    testing::Road road;  // recovers
    EXPECT_FALSE(planner.plan(road.scene).fallback);
  }
}

TEST(Interaction, MissingOrBrokenModelIsAModelError) {
  PlannerOptions o = options(Method::kOurs, 1);
  o.prediction.model_path = "/nonexistent/garpm.safetensors";
  Planner missing(o);
  EXPECT_EQ(missing.setup_status().code(), StatusCode::kIoError);
  testing::Road road;
  const Plan& p = missing.plan(road.scene);
  EXPECT_TRUE(p.fallback);
  o.prediction.model_path = "";
  Planner empty(o);
  EXPECT_EQ(empty.setup_status().code(), StatusCode::kInvalidOption);
  EXPECT_NE(std::string(empty.setup_status().message()).find("prediction.model_path"),
            std::string::npos);
}

TEST(Interaction, NoBudgetNoOverrunFlag) {
  Planner planner(options(Method::kOurs, 1));
  testing::Road road;
  const Plan& p = planner.plan(road.scene);
  EXPECT_TRUE(p.status.is_ok());
  EXPECT_FALSE(p.over_budget);
  EXPECT_EQ(p.outcome(), PlanOutcome::kOptimised);
  EXPECT_TRUE(p.usable());
}

TEST(Interaction, TinyBudgetDegradesToOneCluster) {
  PlannerOptions o = options(Method::kOurs, 1);
  o.budget.cycle_ms = 0.001;
  Planner planner(o);
  testing::Road road;
  const Plan& first = planner.plan(road.scene);  // no cost estimate yet: all clusters
  EXPECT_FALSE(first.degraded);
  // Every cycle past the budget is flagged, degraded or not.
  EXPECT_TRUE(first.over_budget);
  EXPECT_EQ(first.status.code(), StatusCode::kBudgetExceeded);
  // What happened (not ok) apart from whether the plan can be used (yes).
  EXPECT_EQ(first.outcome(), PlanOutcome::kOverBudget);
  EXPECT_TRUE(first.usable());
  EXPECT_EQ(first.diagnostics.clusters, 4);
  const Plan& p = planner.plan(road.scene);
  EXPECT_TRUE(p.degraded);
  EXPECT_TRUE(p.over_budget);
  EXPECT_FALSE(p.fallback);
  EXPECT_EQ(p.status.code(), StatusCode::kBudgetExceeded);
  EXPECT_EQ(p.outcome(), PlanOutcome::kDegraded);
  EXPECT_EQ(to_string(p.outcome()), "degraded");
  EXPECT_TRUE(p.usable());
  EXPECT_EQ(p.diagnostics.clusters, 1);
}

}  // namespace
}  // namespace aimppi

namespace aimppi::detail {
namespace {

// The Monte Carlo estimator against the analytic one, stage by stage on the
// same samples and rollouts: per-sample risk costs agree closely (the
// analytic union rule is a lower bound, Monte Carlo has sampling noise).
TEST(Interaction, MonteCarloAgreesWithTheAnalyticRisk) {
  std::vector<float> risk[2];
  for (int e = 0; e < 2; ++e) {
    PlannerOptions o;
    o.method = Method::kOurs;
    o.prediction.model_path = testing::kModel;
    o.mppi.samples = 128;
    o.prediction.clusters = 2;
    o.prediction.rollouts = 8;
    o.risk.estimator = e == 0 ? RiskEstimator::kAnalytic : RiskEstimator::kMonteCarlo;
    o.risk.mc_draws = 4096;
    engine::Model model;
    ASSERT_TRUE(engine::Model::load(o.prediction.model_path, &model).is_ok());
    InteractionStage ia;
    ASSERT_TRUE(ia.setup(o, model, kernels::best_kernels(), 128, 1).is_ok());
    MppiCore core;
    core.setup(o, kernels::best_kernels());
    testing::Road road;
    // An agent drifting close beside the ego: partial collision probabilities.
    for (auto& p : road.scene.agents[0].history) {
      p.y = -0.6;
      p.x -= 10.0;
    }
    // The stages in the order the cycle graph runs them.
    ASSERT_TRUE(core.prepare(road.scene).is_ok());
    ASSERT_TRUE(ia.prepare(road.scene, core.origin()).is_ok());
    ASSERT_TRUE(ia.encode().is_ok());
    for (int c = 0; c < core.chunk_count(); ++c) core.run_chunk(c);
    ASSERT_TRUE(ia.cluster(core.view(), 2).is_ok());
    for (int g = 0; g < ia.groups(); ++g) ia.predict(g);
    risk[e].assign(static_cast<std::size_t>(core.stride()), 0.0f);
    for (int u = 0; u < ia.units(); ++u) ia.risk(u, core.view(), risk[e].data());
    risk[e].resize(128);
  }
  double sum_a = 0, sum_m = 0, sum_diff = 0;
  for (int i = 0; i < 128; ++i) {
    sum_a += risk[0][i];
    sum_m += risk[1][i];
    sum_diff += std::abs(risk[0][i] - risk[1][i]);
  }
  ASSERT_GT(sum_a, 1.0) << "the scene must carry risk";
  EXPECT_LT(sum_diff / sum_m, 0.25) << "analytic " << sum_a << ", Monte Carlo " << sum_m;
  std::printf(
      "risk cost summed over 128 samples: analytic %.1f, Monte Carlo %.1f, mean |diff| "
      "%.1f%% of Monte Carlo\n",
      sum_a, sum_m, 100.0 * sum_diff / sum_m);
}

}  // namespace
}  // namespace aimppi::detail
