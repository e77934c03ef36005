// CycleGraph: the MPPI core and the interaction stage side by side, wired
// only by the graph. The public Planner is this graph and nothing more (the
// same plans bit for bit), the graph's result does not depend on its thread
// count, the risk row the graph carries reaches the core's update, and a
// scene the core refuses stops the cycle at prepare().
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <memory>

#include "aimppi/aimppi.hpp"
#include "engine/model_weights.hpp"
#include "graph/cycle_graph.hpp"
#include "kernels/kernels.hpp"
#include "planner/interaction.hpp"
#include "planner/mppi_core.hpp"
#include "planner/road_scene.hpp"

namespace aimppi::detail {
namespace {

PlannerOptions options(Method method) {
  return testing::small_options(method, 0);
}

// The stages and their graph, as Planner::Impl holds them.
struct Cycle {
  engine::Model model;
  InteractionStage interaction;
  MppiCore core;
  std::unique_ptr<CycleGraph> graph;
  Plan plan;

  Cycle(const PlannerOptions& o, int threads) {
    InteractionStage* ia = nullptr;
    if (o.method != Method::kTrackingOnly) {
      EXPECT_TRUE(engine::Model::load(o.prediction.model_path, &model).is_ok());
      EXPECT_TRUE(
          interaction.setup(o, model, kernels::best_kernels(), round_up16(o.mppi.samples), threads)
              .is_ok());
      ia = &interaction;
      plan.diagnostics.intents.assign(o.prediction.max_agents, AgentIntent{});
      plan.diagnostics.collision_profile.assign(o.mppi.steps, 0.0);
      plan.diagnostics.cluster_sizes.assign(o.prediction.clusters, 0);
    }
    core.setup(o, kernels::best_kernels());
    graph = std::make_unique<CycleGraph>(core, ia, o, threads);
    plan.controls.assign(o.mppi.steps, Control{});
    plan.trajectory.assign(o.mppi.steps + 1, EgoState{});
  }
  Status run(const Scene& scene) {
    if (Status s = graph->prepare(scene); !s) return s;
    return graph->run(plan, std::chrono::steady_clock::now());
  }
};

void expect_same(const Plan& a, const Plan& b) {
  ASSERT_EQ(a.controls.size(), b.controls.size());
  for (std::size_t k = 0; k < a.controls.size(); ++k) {
    EXPECT_EQ(a.controls[k].accel, b.controls[k].accel) << k;
    EXPECT_EQ(a.controls[k].steering_rate, b.controls[k].steering_rate) << k;
  }
}

TEST(CycleGraph, IsWhatThePlannerRuns) {
  for (Method m : {Method::kTrackingOnly, Method::kOurs}) {
    SCOPED_TRACE(std::string(to_string(m)));
    const PlannerOptions o = options(m);
    testing::Road road;
    Cycle cycle(o, 1);
    PlannerOptions po = o;
    po.execution.threads = 1;
    Planner planner(po);
    for (int c = 0; c < 3; ++c) {
      ASSERT_TRUE(cycle.run(road.scene).is_ok());
      const Plan& p = planner.plan(road.scene);
      ASSERT_TRUE(p.usable());
      expect_same(cycle.plan, p);
      EXPECT_EQ(cycle.plan.diagnostics.chosen.risk, p.diagnostics.chosen.risk);
    }
  }
}

TEST(CycleGraph, ThreadCountDoesNotChangeThePlan) {
  const PlannerOptions o = options(Method::kOurs);
  testing::Road road;
  Cycle one(o, 1), two(o, 2);
  for (int c = 0; c < 3; ++c) {
    ASSERT_TRUE(one.run(road.scene).is_ok());
    ASSERT_TRUE(two.run(road.scene).is_ok());
    expect_same(one.plan, two.plan);
  }
  const auto& t = two.plan.diagnostics.times;
  EXPECT_GT(t.encode_ms, 0.0);
  EXPECT_GT(t.predict_ms, 0.0);
  EXPECT_GT(t.risk_ms, 0.0);
  // The work is the tasks' summed durations: within the span times the
  // threads (a microsecond of rounding per task allowed).
  EXPECT_GT(t.predict_work_ms, 0.0);
  EXPECT_GT(t.risk_work_ms, 0.0);
  EXPECT_LE(t.predict_work_ms, 2.0 * t.predict_ms + 0.1);
  EXPECT_LE(t.risk_work_ms, 2.0 * t.risk_ms + 0.1);
}

// The plan's risk is the risk cost (w_soft p + w_hard [p > threshold])
// of its collision profile, which the interaction stage fills after the
// core's update; with an agent on the ego's path it is not zero.
TEST(CycleGraph, TheRiskRowReachesTheUpdate) {
  PlannerOptions o = options(Method::kOurs);
  testing::Road road;
  for (auto& p : road.scene.agents[0].history) {
    p = {20.0, -3.5, 0.0, 0.0};  // stopped 20 m ahead, in the ego's lane
  }
  Cycle cycle(o, 1);
  ASSERT_TRUE(cycle.run(road.scene).is_ok());
  const Diagnostics& d = cycle.plan.diagnostics;
  double risk = 0.0;
  for (double p : d.collision_profile) {
    risk += o.risk.w_soft * p + (p > o.risk.threshold ? o.risk.w_hard : 0.0);
  }
  EXPECT_GT(risk, 0.0);
  EXPECT_DOUBLE_EQ(d.chosen.risk, risk);
  // Without the risk row (path tracking on the same scene, the same samples)
  // the plan keeps its speed towards the agent; with it, it brakes harder.
  Cycle blind(options(Method::kTrackingOnly), 1);
  ASSERT_TRUE(blind.run(road.scene).is_ok());
  double with_risk = 0.0, without = 0.0;
  for (int k = 0; k < o.mppi.steps; ++k) {
    with_risk += cycle.plan.controls[k].accel;
    without += blind.plan.controls[k].accel;
  }
  EXPECT_LT(with_risk, without);
}

TEST(CycleGraph, APlanThatCannotStartStopsAtPrepare) {
  Cycle cycle(options(Method::kOurs), 1);
  testing::Road road;
  road.scene.ego.speed = std::nan("");
  const Status s = cycle.graph->prepare(road.scene);
  EXPECT_EQ(s.code(), StatusCode::kInvalidInput);
  EXPECT_NE(std::string(s.message()).find("scene.ego"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace aimppi::detail
