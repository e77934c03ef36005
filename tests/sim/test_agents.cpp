// The MR-IDM-like agents react to the ego: a cooperative agent (c = 1) opens a
// gap for a merging or turning ego, a non-cooperative one (c = 0) does not,
// in both merge scenarios and the left turn. The ego's manoeuvre is fixed
// (independent of the agents), so any difference comes from c alone.
#include <gtest/gtest.h>

#include <cmath>

#include "aimppi/sim/episode.hpp"

namespace aimppi::sim {
namespace {

// Every range fixed: the only random draws left do not matter.
ScenarioConfig fixed_config(ScenarioKind kind, double coop) {
  ScenarioConfig c = default_config(kind);
  c.seed = 42;
  auto fix = [](Range& r, double v) { r = {v, v}; };
  fix(c.agents.time_headway, 1.5);
  fix(c.agents.min_gap, 2.0);
  fix(c.agents.max_accel, 1.5);
  fix(c.agents.comfortable_decel, 2.0);
  fix(c.agents.yield_decel, 3.0);
  fix(c.agents.max_decel, 7.0);
  fix(c.agents.reaction_time, 0.3);
  fix(c.agents.length, 4.8);
  fix(c.agents.width, 2.0);
  fix(c.agents.cooperativeness, coop);
  fix(c.traffic.initial_speed_ratio, 1.0);
  return c;
}

EpisodeLog run(const ScenarioConfig& c, PolicyKind kind, const PolicyOptions& po, Scenario* sc,
               const RunOptions& ro = RunOptions()) {
  EXPECT_TRUE(build_scenario(c, sc).is_ok());
  auto policy = make_policy(kind, po);
  EpisodeLog log;
  const Status s = run_episode(*sc, *policy, ro, c.seed, &log);
  EXPECT_TRUE(s.is_ok()) << s.message();
  return log;
}

int count_mode(const EpisodeLog& log, int agent, AgentMode mode, int k_end) {
  int n = 0;
  for (int k = 0; k < std::min(k_end, log.num_steps); ++k) {
    n += log.agent_mode[static_cast<std::size_t>(k) * log.num_agents + agent] ==
         static_cast<std::uint8_t>(mode);
  }
  return n;
}

// First step at which the ego's box is partly inside `lane_id` (num_steps if never).
int first_intrusion(const Scenario& sc, const EpisodeLog& log, std::int32_t lane_id) {
  const SimLane* lane = sc.road.find(lane_id);
  for (int k = 0; k < log.num_steps; ++k) {
    if (lane->box_intrudes(ego_box(sc.vehicle, log.ego[k]), 0.0)) return k;
  }
  return log.num_steps;
}

struct AdjacentResult {
  double gap_at_4s;  // ego rear bumper to agent 2's front bumper
  int yield_steps;
  double min_speed;
};

AdjacentResult adjacent(double coop) {
  ScenarioConfig c = fixed_config(ScenarioKind::kAdjacentMerge, coop);
  c.time_limit = 8.0;
  c.geometry.ego_lane_length = 150.0;
  c.traffic.count = 3;
  c.traffic.gap = {10.0, 10.0};
  c.traffic.lead_offset = {4.0, 4.0};  // agent 1 alongside, agent 2 ~11 m behind
  c.agents.desired_speed = {6.0, 6.0};
  c.ego = {6.0, 6.0};
  // The ego indicates by a 0.5 m lateral nudge toward the target lane for the
  // whole episode and never commits: a manoeuvre fixed in advance.
  PolicyOptions po = default_policy_options(PolicyKind::kRandom);
  po.commit_time = 1000.0;
  po.nudges = 1;
  po.nudge_time[0] = 0.0;
  po.nudge_duration[0] = 1000.0;
  po.nudge_amount[0] = 0.5;
  Scenario sc;
  const EpisodeLog log = run(c, PolicyKind::kRandom, po, &sc);
  EXPECT_GE(log.num_steps, 41);
  EXPECT_EQ(first_intrusion(sc, log, sc.target_lane), log.num_steps);  // indicates, never enters
  const int k = 40;
  const Box eb = ego_box(sc.vehicle, log.ego[k]);
  const AgentPose& a2 = log.agent(k, 1);
  AdjacentResult r;
  r.gap_at_4s = (eb.x - 0.5 * eb.length) - (a2.x + 2.4);
  r.yield_steps = count_mode(log, 1, AgentMode::kYield, log.num_steps);
  r.min_speed = 1e9;
  for (int j = 0; j <= k; ++j) r.min_speed = std::min(r.min_speed, log.agent(j, 1).speed);
  return r;
}

TEST(Cooperativeness, AdjacentMergeCooperativeAgentOpensAGap) {
  const AdjacentResult coop = adjacent(1.0);
  const AdjacentResult selfish = adjacent(0.0);
  EXPECT_GT(coop.yield_steps, 10);
  EXPECT_EQ(selfish.yield_steps, 0);
  EXPECT_LT(coop.min_speed, 5.0);                      // it brakes for the indicating ego
  EXPECT_GT(selfish.min_speed, coop.min_speed + 1.0);  // it does not (beyond car following)
  EXPECT_GT(coop.gap_at_4s, 9.0);                      // room for the ego (4.8 m) and two gaps
  EXPECT_GT(coop.gap_at_4s, selfish.gap_at_4s + 3.0);
}

struct CrossingResult {
  double speed_drop;  // agent 1's speed at start minus its speed when the ego enters its lane
  int yield_steps;
  bool collision;
};

CrossingResult crossing(ScenarioKind kind, double coop) {
  ScenarioConfig c = fixed_config(kind, coop);
  c.traffic.count = 1;
  c.agents.desired_speed = {8.0, 8.0};
  // The agent would reach the conflict point 0.5 s after the ego's nominal arrival.
  c.traffic.arrival_offset = {0.5, 0.5};
  c.ego = {6.0, 6.0};
  // lane-follow drives through at its target speed whatever the agents do.
  Scenario sc;
  const EpisodeLog log =
      run(c, PolicyKind::kLaneFollow, default_policy_options(PolicyKind::kLaneFollow), &sc);
  const int k_in = first_intrusion(sc, log, sc.conflict_lane);
  EXPECT_LT(k_in, log.num_steps);
  EXPECT_GT(k_in, 10);
  CrossingResult r;
  r.speed_drop = log.agent(0, 0).speed - log.agent(std::min(k_in, log.num_steps - 1), 0).speed;
  r.yield_steps = count_mode(log, 0, AgentMode::kYield, k_in);
  r.collision = log.collision_step >= 0;
  return r;
}

TEST(Cooperativeness, OnrampMergeCooperativeAgentOpensAGap) {
  const CrossingResult coop = crossing(ScenarioKind::kOnrampMerge, 1.0);
  const CrossingResult selfish = crossing(ScenarioKind::kOnrampMerge, 0.0);
  EXPECT_GT(coop.yield_steps, 10);
  EXPECT_EQ(selfish.yield_steps, 0);
  EXPECT_GT(coop.speed_drop, 1.0);
  EXPECT_LT(std::abs(selfish.speed_drop), 0.1);
  EXPECT_FALSE(coop.collision);
}

TEST(Cooperativeness, LeftTurnCooperativeAgentOpensAGap) {
  const CrossingResult coop = crossing(ScenarioKind::kLeftTurn, 1.0);
  const CrossingResult selfish = crossing(ScenarioKind::kLeftTurn, 0.0);
  EXPECT_GT(coop.yield_steps, 10);
  EXPECT_EQ(selfish.yield_steps, 0);
  EXPECT_GT(coop.speed_drop, 1.0);
  EXPECT_LT(std::abs(selfish.speed_drop), 0.1);
  EXPECT_FALSE(coop.collision);
}

// A non-yielding agent that brakes at most 2 m/s^2 cannot stop for an ego
// that drives through the turn: the episode ends at the contact, or, with
// post_collision_time, goes on that long with the vehicles overlapping (the
// same states up to the contact).
TEST(Cooperativeness, WeakBrakerCollidesAndTheLogCanGoOn) {
  ScenarioConfig c = fixed_config(ScenarioKind::kLeftTurn, 0.0);
  c.traffic.count = 1;
  c.agents.desired_speed = {8.0, 8.0};
  c.agents.max_decel = {2.0, 2.0};
  c.agents.yield_decel = {2.0, 2.0};
  c.traffic.arrival_offset = {0.3, 0.3};
  c.ego = {6.0, 6.0};
  c.time_limit = 30.0;
  const PolicyOptions po = default_policy_options(PolicyKind::kLaneFollow);
  Scenario sc;
  const EpisodeLog cut = run(c, PolicyKind::kLaneFollow, po, &sc);
  ASSERT_GE(cut.collision_step, 0) << "the weak braker should not stop in time";
  EXPECT_EQ(cut.termination, Termination::kCollision);
  EXPECT_EQ(cut.num_steps, cut.collision_step + 1);
  RunOptions ro;
  ro.post_collision_time = 1.5;
  const EpisodeLog longer = run(c, PolicyKind::kLaneFollow, po, &sc, ro);
  EXPECT_EQ(longer.collision_step, cut.collision_step);
  EXPECT_EQ(longer.termination, Termination::kCollision);
  EXPECT_EQ(longer.num_steps, cut.collision_step + 1 + 15);
  for (int k = 0; k < cut.num_steps; ++k) {
    EXPECT_EQ(longer.agent(k, 0).x, cut.agent(k, 0).x);
    EXPECT_EQ(longer.agent(k, 0).y, cut.agent(k, 0).y);
  }
  ro.post_collision_time = -1.0;
  EXPECT_FALSE(ro.validate().is_ok());
}

TEST(Cooperativeness, IntermediateCooperativenessDependsOnTiming) {
  // t_ego < c t_self: the same situation flips from ignore to yield as c grows.
  SimLane lane;
  lane.width = 3.5;
  lane.center = Path({{-200, 0}, {200, 0}});
  AgentParams p;
  p.length = 4.8;
  AgentState st{-40.0, 8.0, 0.0, AgentMode::kFree};  // front bumper 37.6 m before the conflict
  EgoConflict conflict{ConflictKind::kMerge, 0.0, 50.0};
  EgoView ego;
  ego.box = Box{-20.0, -10.0, 0.3, 4.8, 2.0};
  ego.box_before = ego.box;
  ego.speed = 6.0;
  ego.route_s = 30.0;  // 20 m to go: t_ego = (sqrt(36 + 60) - 6) / 1.5 = 2.53 s
  const std::vector<VehicleSnapshot> vehicles{{0, ego.box, 6.0}};
  // t_self = 37.6 / 8 = 4.7 s: yields iff c > 2.53 / 4.7 = 0.54.
  for (double c : {0.0, 0.3, 0.5}) {
    p.cooperativeness = c;
    EXPECT_EQ(decide_agent(lane, p, st, MrIdmModel(), vehicles, 1, 0, &ego, conflict).mode,
              AgentMode::kIgnore)
        << c;
  }
  for (double c : {0.6, 0.8, 1.0}) {
    p.cooperativeness = c;
    const AgentDecision d = decide_agent(lane, p, st, MrIdmModel(), vehicles, 1, 0, &ego, conflict);
    EXPECT_EQ(d.mode, AgentMode::kYield) << c;
    EXPECT_LT(d.accel, 0.0) << c;
  }
}

TEST(LateralAwareness, AnEgoPartlyInTheLaneLeadsEvenANonCooperativeAgent) {
  SimLane lane;
  lane.width = 3.5;
  lane.center = Path({{-200, 0}, {200, 0}});
  AgentParams p;
  p.cooperativeness = 0.0;
  const AgentState st{200.0, 8.0, 0.0, AgentMode::kFree};  // at x = 0
  const EgoConflict none;
  // Ego 15 m ahead, its box 0.5 m inside the lane (edge at 1.25 < 1.75).
  const std::vector<VehicleSnapshot> in{{0, Box{15.0, 2.25, 0.0, 4.8, 2.0}, 4.0}};
  const AgentDecision d = decide_agent(lane, p, st, MrIdmModel(), in, 1, 0, nullptr, none);
  EXPECT_EQ(d.mode, AgentMode::kFollowEgo);
  EXPECT_EQ(d.leader_id, 0);
  EXPECT_LT(d.accel, -1.0);
  // 0.1 m inside: below the 0.2 m intrusion threshold, not a leader.
  const std::vector<VehicleSnapshot> edge{{0, Box{15.0, 2.65, 0.0, 4.8, 2.0}, 4.0}};
  const AgentDecision e = decide_agent(lane, p, st, MrIdmModel(), edge, 1, 0, nullptr, none);
  EXPECT_EQ(e.leader_id, -1);
  EXPECT_EQ(e.mode, AgentMode::kFree);
}

}  // namespace
}  // namespace aimppi::sim
