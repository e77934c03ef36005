// The interaction-aware planner (method "ours", the shipped model) in the
// simulator: facing an oncoming vehicle that reaches the conflict point 2 s
// before the ego, it lets a certainly non-yielding vehicle (c = 0) pass
// first and goes first when the vehicle certainly yields (c = 1), without
// colliding in either case.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "aimppi/sim/episode.hpp"
#include "aimppi/sim/metrics.hpp"
#include "aimppi/sim/planner_controller.hpp"
#include "aimppi/sim/scenario.hpp"

namespace aimppi::sim {
namespace {

struct Outcome {
  Metrics metrics;
  double agent_min_speed = 0.0;  // m/s, over the episode
};

Outcome run_left_turn(double cooperativeness, double arrival_offset) {
  ScenarioConfig cfg = default_config(ScenarioKind::kLeftTurn);
  cfg.seed = 7;
  cfg.traffic.count = 1;
  cfg.traffic.arrival_offset = {arrival_offset, arrival_offset};
  cfg.agents.desired_speed = {9.0, 9.0};
  cfg.agents.cooperativeness = {cooperativeness, cooperativeness};
  Scenario scenario;
  EXPECT_TRUE(build_scenario(cfg, &scenario).is_ok());
  PlannerOptions opt;
  opt.method = Method::kOurs;
  opt.prediction.model_path = std::string(AIMPPI_SOURCE_DIR) + "/models/garpm.safetensors";
  PlannerController controller(opt);
  EpisodeLog log;
  const Status s = run_episode(scenario, controller, RunOptions(), cfg.seed, &log);
  EXPECT_TRUE(s.is_ok()) << s.message();
  Outcome out;
  out.metrics = compute_metrics(scenario, log);
  out.agent_min_speed = 1e9;
  for (int k = 0; k < log.num_steps; ++k) {
    out.agent_min_speed = std::min(out.agent_min_speed, log.agent(k, 0).speed);
  }
  return out;
}

// One oncoming car at 9 m/s reaching the conflict 2 s before the ego's
// nominal arrival. Against c = 0 (never yields) the ego lets it pass: it
// clears the turn later and the car never has to brake; against c = 1 the
// car slows for the ego, which takes the gap earlier.
//
// Not asserted, because it does not hold (docs/evaluation.md, "The stop
// case"): a full stop for a non-yielding car arriving about when the ego
// does. There the planner holds or raises its speed and turns first; the car,
// which in this simulator brakes for any vehicle in its lane, has to brake,
// and one braking at most 2 m/s^2 is hit in 1 of the 64 runs of
// python/aimppi_tools/left_turn_grid.py (3 of 64 with the model before v2).
TEST(PlannerBehaviour, LetsANonYieldingAgentPassAndGoesWhenItYields) {
  const Outcome stubborn = run_left_turn(0.0, -2.0);
  const Outcome yielding = run_left_turn(1.0, -2.0);
  EXPECT_FALSE(stubborn.metrics.collision);
  EXPECT_FALSE(yielding.metrics.collision);
  ASSERT_TRUE(stubborn.metrics.task_done);
  ASSERT_TRUE(yielding.metrics.task_done);
  EXPECT_GT(stubborn.metrics.task_time, yielding.metrics.task_time + 0.3)
      << "c = 0: " << stubborn.metrics.task_time << " s, c = 1: " << yielding.metrics.task_time
      << " s";
  EXPECT_LT(stubborn.metrics.mean_velocity, yielding.metrics.mean_velocity);
  // The non-yielding car keeps (almost) its speed: the ego did not cut in.
  EXPECT_GT(stubborn.agent_min_speed, 8.0);
  // The yielding car did slow down for the ego.
  EXPECT_LT(yielding.agent_min_speed, 6.0);
}

}  // namespace
}  // namespace aimppi::sim
