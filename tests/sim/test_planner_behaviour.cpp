// The interaction-aware planner (method "ours", the shipped model) in the
// simulator: facing an oncoming vehicle that reaches the conflict point 1 s
// before the ego, it lets a certainly non-yielding vehicle (c = 0) pass
// first and goes first when the vehicle certainly yields (c = 1), without
// colliding in either case.
#include <gtest/gtest.h>

#include <string>

#include "aimppi/sim/episode.hpp"
#include "aimppi/sim/metrics.hpp"
#include "aimppi/sim/planner_controller.hpp"
#include "aimppi/sim/scenario.hpp"

namespace aimppi::sim {
namespace {

Metrics run_left_turn(double cooperativeness, double arrival_offset) {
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
  return compute_metrics(scenario, log);
}

TEST(PlannerBehaviour, WaitsForANonYieldingAgentAndGoesWhenItYields) {
  const Metrics stubborn = run_left_turn(0.0, -1.0);
  const Metrics yielding = run_left_turn(1.0, -1.0);
  EXPECT_FALSE(stubborn.collision);
  EXPECT_FALSE(yielding.collision);
  ASSERT_TRUE(stubborn.task_done);
  ASSERT_TRUE(yielding.task_done);
  // Against c = 0 the ego gives way (clears the turn later); against c = 1
  // it takes the gap the agent opens.
  EXPECT_GT(stubborn.task_time, yielding.task_time + 0.5)
      << "c = 0: " << stubborn.task_time << " s, c = 1: " << yielding.task_time << " s";
  EXPECT_LT(stubborn.mean_velocity, yielding.mean_velocity);
}

}  // namespace
}  // namespace aimppi::sim
