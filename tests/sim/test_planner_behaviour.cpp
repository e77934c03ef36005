// The interaction-aware planner (method "ours", the shipped model) in the
// simulator, one oncoming car in a left turn. Waiting at the edge of the
// oncoming lane, it stops for a car that certainly does not yield (c = 0,
// braking at most 2 m/s^2) and goes first when the car certainly yields
// (c = 1). On the approach, it lets a non-yielding car that reaches the
// conflict point 2 s before the ego pass first and goes first when the car
// yields. No collision in any case.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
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
  // Ego's lowest speed within 0.5 s of the car's centre crossing the ego's
  // route (the car's nearest approach to the conflict point), m/s.
  double ego_speed_while_car_crosses = 0.0;
  double car_crossing_time = 0.0;  // s
};

struct LeftTurn {
  double cooperativeness = 0.0;
  double arrival_offset = -2.0;  // s, car's arrival minus the ego's nominal one
  double approach = 25.0;        // m, the scenario's default
  double ego_speed = 4.0;        // m/s, initial
  double car_max_decel = 0.0;    // m/s^2, 0: the scenario's default range
  std::uint64_t seed = 7;
};

Outcome run_left_turn(const LeftTurn& t) {
  ScenarioConfig cfg = default_config(ScenarioKind::kLeftTurn);
  cfg.seed = t.seed;
  cfg.geometry.approach_length = t.approach;
  cfg.ego.initial_speed = t.ego_speed;
  if (t.car_max_decel > 0.0) {
    cfg.agents.max_decel = {t.car_max_decel, t.car_max_decel};
    cfg.agents.yield_decel = {t.car_max_decel, t.car_max_decel};
  }
  const double arrival_offset = t.arrival_offset, cooperativeness = t.cooperativeness;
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
  const Point2 conflict = scenario.ego_route.point_at(scenario.conflict_s);
  int crossing = 0;
  for (int k = 0; k < log.num_steps; ++k) {
    out.agent_min_speed = std::min(out.agent_min_speed, log.agent(k, 0).speed);
    if (std::abs(log.agent(k, 0).y - conflict.y) < std::abs(log.agent(crossing, 0).y - conflict.y))
      crossing = k;
  }
  out.car_crossing_time = crossing * log.dt;
  out.ego_speed_while_car_crosses = 1e9;
  for (int k = std::max(crossing - 5, 0); k <= std::min(crossing + 5, log.num_steps - 1); ++k) {
    out.ego_speed_while_car_crosses = std::min(out.ego_speed_while_car_crosses, log.ego[k].speed);
  }
  return out;
}

// The ego at rest, pulled up to the edge of the oncoming lane (its box 6 m
// past the stop line, just outside the lane), a car at 9 m/s arriving 0.8 s
// after the ego's nominal arrival; seeds 1-9 (the car's length, start speed
// and reaction time, the planner's noise). A non-yielding car that cannot
// stop for it (c = 0, at most 2 m/s^2): the ego edges along the lane edge,
// stops as the car crosses and turns behind it, in every seed. A yielding
// car (c = 1, the default braking 6-8 m/s^2): the ego turns first and the
// car brakes for it, in 7 of the 9 seeds here (AVX-512 with bf16 products,
// and also with float32 ones; in seeds 5 and 7 it waits for the car as for
// the non-yielding one). Closed loops depend on the kernels' rounding, so
// the test asks for at least 5.
TEST(PlannerBehaviour, StopsForANonYieldingCarAndGoesFirstWhenItYields) {
  int went_first = 0;
  for (std::uint64_t seed = 1; seed <= 9; ++seed) {
    LeftTurn t;
    t.approach = -6.0;
    t.ego_speed = 0.0;
    t.arrival_offset = 0.8;
    t.seed = seed;
    LeftTurn stubborn_case = t, yielding_case = t;
    stubborn_case.cooperativeness = 0.0;
    stubborn_case.car_max_decel = 2.0;
    yielding_case.cooperativeness = 1.0;
    const Outcome stubborn = run_left_turn(stubborn_case);
    const Outcome yielding = run_left_turn(yielding_case);
    SCOPED_TRACE("seed " + std::to_string(seed));
    EXPECT_FALSE(stubborn.metrics.collision);
    EXPECT_FALSE(yielding.metrics.collision);
    EXPECT_TRUE(stubborn.metrics.task_done);
    EXPECT_TRUE(yielding.metrics.task_done);
    // Stopped (below 0.1 m/s) as the non-yielding car crossed, which did
    // not have to brake (it starts at 0.8-1 times its 9 m/s), and turned
    // after it.
    EXPECT_LT(stubborn.ego_speed_while_car_crosses, 0.1)
        << "car crossing at " << stubborn.car_crossing_time << " s";
    EXPECT_GT(stubborn.agent_min_speed, 7.0);
    EXPECT_GT(stubborn.metrics.task_time, stubborn.car_crossing_time);
    // Against the yielding car: turned first, and the car slowed for it.
    if (yielding.metrics.task_done && yielding.metrics.task_time < yielding.car_crossing_time &&
        yielding.agent_min_speed < 3.0 && yielding.ego_speed_while_car_crosses > 1.0) {
      ++went_first;
    }
  }
  EXPECT_GE(went_first, 5);
}

// On the approach, the planner does not stop for the non-yielding car: it
// times its arrival (slows so that the car passes first) where stopping is
// not needed, and with the car arriving about when it does it may turn first
// and make the car brake (docs/evaluation.md, "The stop case": with a car
// braking at most 2 m/s^2, 1 collision in the 64 runs of
// python/aimppi_tools/left_turn_grid.py, 3 of 64 with the model before v2).
TEST(PlannerBehaviour, LetsANonYieldingAgentPassAndGoesWhenItYields) {
  LeftTurn stubborn_case, yielding_case;
  stubborn_case.cooperativeness = 0.0;
  yielding_case.cooperativeness = 1.0;
  const Outcome stubborn = run_left_turn(stubborn_case);
  const Outcome yielding = run_left_turn(yielding_case);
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
