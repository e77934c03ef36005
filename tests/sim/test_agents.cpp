// The interaction model of the agents (docs/simulator.md, section 2), rule by
// rule on hand-built states (decide_agent, intent_cue), then in episodes:
// the type is hidden until the ego's first cue, a cooperative driver answers
// within its reaction time, a cut-in close in front of a non-cooperative one
// ends in a collision, and agents never hit each other.
#include <gtest/gtest.h>

#include <cmath>

#include "aimppi/sim/episode.hpp"

namespace aimppi::sim {
namespace {

constexpr double kDt = 0.1;

SimLane straight_lane() {
  SimLane lane;
  lane.width = 3.5;
  lane.center = Path({{0, 0}, {600, 0}});  // arc length = x
  return lane;
}

AgentParams params(double coop, double theta = 0.5) {
  AgentParams p;
  p.cooperativeness = coop;
  p.response_threshold = theta;
  p.intent_reaction_time = 0.5;
  p.perception_time = 0.7;
  p.yield_decel = 1.5;
  p.cut_in_decel = 3.0;
  p.max_decel = 7.0;
  return p;
}

// An ego beside the lane (lateral merge), box centre at (x, y), moving at v
// along +x; the same picture now and "seen".
EgoPerception lateral_ego(double x, double y, double y_before, double v) {
  EgoPerception e;
  e.now = VehicleSnapshot{0, Box{x, y, 0.0, 4.8, 2.0}, v};
  e.view.box = e.now.box;
  e.view.box_before = Box{x - 0.3 * v, y_before, 0.0, 4.8, 2.0};
  e.view.speed = v;
  e.seen = e.view;
  return e;
}

AgentState state_at(double s, double v) {
  AgentState st;
  st.s = s;
  st.v = v;
  return st;
}

TEST(IntentCue, LateralIndicatingOrMovingTowardTheLane) {
  const SimLane lane = straight_lane();
  const EgoConflict lateral{ConflictKind::kLateral, 0.0, 0.0, 0.0};
  const MrIdmModel m;
  // Box edge at y = 3.5 - 1.0 = 2.5, 0.75 m from the boundary (1.75): no cue;
  // 0.3 m nearer: within intent_gap (0.6 m).
  EXPECT_FALSE(intent_cue(lane, m, lateral_ego(200, 3.5, 3.5, 5).view, lateral, 190, 2.4));
  EXPECT_TRUE(intent_cue(lane, m, lateral_ego(200, 3.2, 3.2, 5).view, lateral, 190, 2.4));
  // Moving toward the lane at 0.1 m / 0.3 s = 0.33 m/s (> 0.2): a cue.
  EXPECT_TRUE(intent_cue(lane, m, lateral_ego(200, 3.5, 3.6, 5).view, lateral, 190, 2.4));
  // Beyond attention_distance (40 m) along the lane: none.
  EXPECT_FALSE(intent_cue(lane, m, lateral_ego(200, 3.2, 3.2, 5).view, lateral, 150, 2.4));
  EgoView cleared = lateral_ego(200, 3.2, 3.2, 5).view;
  cleared.cleared = true;
  EXPECT_FALSE(intent_cue(lane, m, cleared, lateral, 190, 2.4));
}

TEST(IntentCue, PulledUpAtTheEdgeOrApproachingOnAPathThatReachesTheLane) {
  const SimLane lane = straight_lane();
  // The ego's route enters the corridor at route s 50 and meets the lane at
  // route s 60; the agent's conflict point is at s 200 on its lane.
  const EgoConflict cross{ConflictKind::kCross, 200.0, 60.0, 50.0};
  const MrIdmModel m;
  EgoView v;
  v.box = Box{0, -20, 1.57, 4.8, 2.0};  // far from the lane: no lateral clearance cue
  v.box_before = v.box;
  const auto cue = [&](double route_s, double speed, double accel) {
    v.route_s = route_s;
    v.speed = speed;
    v.accel = accel;
    return intent_cue(lane, m, v, cross, 150.0, 2.4);
  };
  EXPECT_TRUE(cue(49.5, 0.0, 0.0));    // 0.5 m before the entry (< intent_distance 1 m)
  EXPECT_FALSE(cue(47.0, 0.0, 0.0));   // waiting 3 m before it
  EXPECT_TRUE(cue(40.0, 4.0, 0.0));    // 10 m away at 4 m/s: 12 m within 3 s
  EXPECT_FALSE(cue(40.0, 4.0, -1.0));  // ... braking to stop within 8 m
  EXPECT_FALSE(cue(40.0, 2.0, 0.0));   // 6 m within 3 s: not yet
  EXPECT_TRUE(cue(40.0, 2.0, 1.0));    // ... but speeding up: 10.5 m
  EXPECT_FALSE(cue(15.0, 8.0, 0.0));   // 45 m from the conflict point (> attention_distance)
  // The agent already past the conflict point: not its business.
  v.route_s = 49.5;
  EXPECT_FALSE(intent_cue(lane, m, v, cross, 199.0, 2.4));
}

// The lag agent 8 m behind an indicating ego alongside the lane: what it does
// depends only on c against its threshold.
AgentDecision lag_decision(double coop, double theta, const AgentState& st) {
  const SimLane lane = straight_lane();
  const EgoConflict lateral{ConflictKind::kLateral, 0.0, 0.0, 0.0};
  EgoPerception e = lateral_ego(212.0, 3.2, 3.2, 5.0);
  e.self_s_seen = st.s;
  e.self_v_seen = st.v;
  const std::vector<VehicleSnapshot> leader{{2, Box{235.0, 0.0, 0.0, 4.8, 2.0}, 6.0}};
  return decide_agent(lane, params(coop, theta), st, MrIdmModel(), leader, 1, &e, lateral, kDt);
}

TEST(Response, OnlyADriverAboveItsThresholdYieldsAndItShowsAtOnce) {
  const AgentState st = state_at(200.0, 6.0);  // front at 202.4, ego rear at 209.6
  const AgentDecision yes = lag_decision(0.7, 0.5, st);
  EXPECT_TRUE(yes.cued);
  EXPECT_EQ(yes.mode, AgentMode::kYield);
  EXPECT_TRUE(yes.yielding);
  // The room is not open yet (7.2 m < s0 + v T = 2 + 9 m): it brakes at least
  // at yield_decel, at most at it here (a comfortable approach suffices).
  EXPECT_LE(yes.accel, -1.5 + 1e-9);
  EXPECT_GE(yes.accel, -1.5 - 1e-9);
  // The same c below another driver's threshold: no answer.
  const AgentDecision no = lag_decision(0.7, 0.8, st);
  EXPECT_EQ(no.mode, AgentMode::kIgnore);
  EXPECT_FALSE(no.yielding);
  EXPECT_GT(no.accel, -0.5);
}

TEST(Response, ACrossingDriverStopsIfItStillCanBrakingAtLeastAtItsYieldDecel) {
  const SimLane lane = straight_lane();
  // The conflict point 30 m ahead of the agent's front; the ego pulled up at
  // the edge (0.5 m before entering the corridor along its route).
  const EgoConflict cross{ConflictKind::kCross, 232.4, 60.0, 50.0};
  EgoPerception e;
  e.now = VehicleSnapshot{0, Box{240.0, -8.0, 1.57, 4.8, 2.0}, 0.0};
  e.view.box = e.now.box;
  e.view.box_before = e.now.box;
  e.view.route_s = 49.5;
  e.seen = e.view;
  e.self_s_seen = 200.0;
  e.self_v_seen = 9.0;
  const auto decide = [&](double coop, double front_to_conflict) {
    AgentState st = state_at(232.4 - front_to_conflict - 2.4, 9.0);
    e.self_s_seen = st.s;
    return decide_agent(lane, params(coop), st, MrIdmModel(), {}, 1, &e, cross, kDt);
  };
  const AgentDecision yes = decide(0.9, 30.0);
  EXPECT_EQ(yes.mode, AgentMode::kYield);
  EXPECT_LE(yes.accel, -1.5 + 1e-9);  // not yet slow enough to stop at half its yield_decel
  EXPECT_GE(yes.accel, -3.0 - 1e-9);  // within the cut-in bound
  // 12 m from the stop point at 9 m/s needs 3.4 m/s^2 > cut_in_decel: it goes on.
  EXPECT_EQ(decide(0.9, 12.0 + 1.0 + 2.0).mode, AgentMode::kIgnore);
  EXPECT_EQ(decide(0.1, 30.0).mode, AgentMode::kIgnore);  // no block at a crossing
}

// On-ramp: the merger's box projected onto the main lane. An answering
// driver behind it yields when the merger would reach the merge point before
// it or within merge_slack after; one whose front is ahead of the merger's
// projected front lets it merge behind.
TEST(Response, AMergeIsYieldedToByTheDriverItWouldGoInFrontOf) {
  const SimLane lane = straight_lane();
  const EgoConflict merge{ConflictKind::kMerge, 250.0, 60.0, 45.0};
  EgoPerception e;
  e.now = VehicleSnapshot{0, Box{230.0, -4.0, 0.3, 4.8, 2.0}, 5.0};  // on the ramp beside x 230
  e.view.box = e.now.box;
  e.view.box_before = e.now.box;
  e.view.speed = 5.0;
  e.view.route_s = 40.0;  // 20 m before the merge point: t_ego = 2.86 s at 1.5 m/s^2 from 5 m/s
  e.seen = e.view;
  const auto decide = [&](double s_agent, double v) {
    AgentState st = state_at(s_agent, v);
    e.self_s_seen = s_agent;
    e.self_v_seen = v;
    return decide_agent(lane, params(0.9), st, MrIdmModel(), {}, 1, &e, merge, kDt);
  };
  // 225 m: front 227.4 behind the merger's projected front 232.4, t_self =
  // 22.6 / 8 = 2.8 s > 2.86 - 1.5: yields, and the gap is not open yet.
  const AgentDecision behind = decide(225.0, 8.0);
  EXPECT_EQ(behind.mode, AgentMode::kYield);
  EXPECT_LE(behind.accel, -1.5 + 1e-9);
  // 231 m: front 233.4 ahead of the merger's front: it goes on.
  EXPECT_EQ(decide(231.0, 8.0).mode, AgentMode::kIgnore);
  // 150 m: t_self = 97.6 / 8 = 12.2 s: the merger is there long before; the
  // room is open (t_self >= t_ego + merge_slack), so no forced braking.
  const AgentDecision far = decide(150.0, 8.0);
  EXPECT_EQ(far.mode, AgentMode::kYield);
  EXPECT_GT(far.accel, -1.5);
}

TEST(Response, TheLowestDriversCloseTheGapToTheirLeader) {
  const AgentState st = state_at(200.0, 6.0);
  const AgentDecision block = lag_decision(0.1, 0.5, st);   // c < block_threshold 0.2
  const AgentDecision ignore = lag_decision(0.3, 0.5, st);  // not answering, not blocking
  EXPECT_EQ(block.mode, AgentMode::kBlock);
  EXPECT_EQ(ignore.mode, AgentMode::kIgnore);
  EXPECT_GT(block.accel, ignore.accel + 0.05);  // a shorter headway to its leader
}

TEST(Response, YieldingGoesOnForTheReleaseTimeAfterTheCueEnds) {
  const SimLane lane = straight_lane();
  const EgoConflict lateral{ConflictKind::kLateral, 0.0, 0.0, 0.0};
  AgentState st = state_at(200.0, 6.0);
  st.yielding = true;
  EgoPerception e = lateral_ego(212.0, 3.5, 3.5, 5.0);  // back in its lane: no cue
  e.self_s_seen = st.s;
  e.self_v_seen = st.v;
  const std::vector<VehicleSnapshot> none;
  st.cue_off_steps = 14;  // 1.5 s release: still yielding at the 15th step without a cue
  EXPECT_EQ(decide_agent(lane, params(0.9), st, MrIdmModel(), none, 1, &e, lateral, kDt).mode,
            AgentMode::kYield);
  st.cue_off_steps = 15;
  const AgentDecision d =
      decide_agent(lane, params(0.9), st, MrIdmModel(), none, 1, &e, lateral, kDt);
  EXPECT_FALSE(d.yielding);
  EXPECT_EQ(d.mode, AgentMode::kFree);
}

TEST(Physical, TheEgoLeadsAfterThePerceptionTimeWithBoundedBraking) {
  const SimLane lane = straight_lane();
  const EgoConflict none_conflict;
  const AgentParams p = params(0.0);  // perception 0.7 s, cut-in 3, emergency 7 m/s^2
  // The ego cut in 3 m ahead at 2 m/s, its box 1 m into the lane (> 0.5 m).
  EgoPerception e;
  e.now = VehicleSnapshot{0, Box{207.4, 1.75 + 1.0 - 1.0, 0.0, 4.8, 2.0}, 2.0};
  const std::vector<VehicleSnapshot> none;
  AgentState st = state_at(200.0, 6.0);
  int k = 0;
  std::vector<double> accel;
  for (; k < 40; ++k) {
    const AgentDecision d =
        decide_agent(lane, p, st, MrIdmModel(), none, 1, &e, none_conflict, kDt);
    accel.push_back(d.accel);
    st.ego_ahead_steps = d.ego_ahead_steps;
  }
  // 7 steps unseen (free road), then at most 3 m/s^2 for follow_time (2 s),
  // then emergency braking.
  for (int j = 0; j <= 6; ++j) EXPECT_GT(accel[j], 0.0) << j;
  for (int j = 7; j <= 26; ++j) EXPECT_NEAR(accel[j], -3.0, 1e-9) << j;
  for (int j = 27; j < 40; ++j) EXPECT_NEAR(accel[j], -7.0, 1e-9) << j;
}

TEST(Physical, OtherAgentsLeadAtOnceWithEmergencyBraking) {
  const SimLane lane = straight_lane();
  const std::vector<VehicleSnapshot> leader{{2, Box{206.0, 0.0, 0.0, 4.8, 2.0}, 0.0}};
  const AgentDecision d = decide_agent(lane, params(0.0), state_at(200.0, 8.0), MrIdmModel(),
                                       leader, 1, nullptr, EgoConflict(), kDt);
  EXPECT_EQ(d.leader_id, 2);
  EXPECT_NEAR(d.accel, -7.0, 1e-9);
}

TEST(LateralAwareness, AnEgoInTheCorridorLeadsEvenANonCooperativeAgent) {
  const SimLane lane = straight_lane();
  AgentState st = state_at(200.0, 8.0);
  st.ego_ahead_steps = 100;  // long perceived
  // Ego 15 m ahead, its box 0.6 m inside the lane (edge at 1.15 < 1.75 - 0.5).
  EgoPerception in;
  in.now = VehicleSnapshot{0, Box{215.0, 2.15, 0.0, 4.8, 2.0}, 4.0};
  const AgentDecision d =
      decide_agent(lane, params(0.0), st, MrIdmModel(), {}, 1, &in, EgoConflict(), kDt);
  EXPECT_EQ(d.mode, AgentMode::kFollowEgo);
  EXPECT_EQ(d.leader_id, 0);
  EXPECT_LT(d.accel, -1.0);
  // 0.3 m inside: below lateral_intrusion (0.5 m), not physically there.
  EgoPerception edge;
  edge.now = VehicleSnapshot{0, Box{215.0, 2.45, 0.0, 4.8, 2.0}, 4.0};
  const AgentDecision e =
      decide_agent(lane, params(0.0), st, MrIdmModel(), {}, 1, &edge, EgoConflict(), kDt);
  EXPECT_EQ(e.leader_id, -1);
  EXPECT_EQ(e.mode, AgentMode::kFree);
}

// ---- Episodes -------------------------------------------------------------

ScenarioConfig fixed(ScenarioKind kind, double coop) {
  ScenarioConfig c = default_config(kind);
  c.seed = 42;
  c.agents.cooperativeness = {coop, coop};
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

int first_cue(const EpisodeLog& log) {
  for (int k = 0; k < log.num_steps; ++k) {
    for (int i = 0; i < log.num_agents; ++i) {
      if (log.agent_cue[static_cast<std::size_t>(k) * log.num_agents + i]) return k;
    }
  }
  return log.num_steps;
}

// Every agent c = 0 against every agent c = 1, the probe starting late: the
// agents' motion is the same bit for bit until the first cue has reached them
// (the shortest intent reaction time is 0.3 s), and differs after.
TEST(HiddenType, DriversOfEveryCDriveAlikeUntilTheEgosCue) {
  for (auto kind :
       {ScenarioKind::kAdjacentMerge, ScenarioKind::kOnrampMerge, ScenarioKind::kLeftTurn}) {
    PolicyOptions po = default_policy_options(PolicyKind::kProbe);
    po.probe_start = 3.0;
    Scenario s0, s1;
    const EpisodeLog low = run(fixed(kind, 0.0), PolicyKind::kProbe, po, &s0);
    const EpisodeLog high = run(fixed(kind, 1.0), PolicyKind::kProbe, po, &s1);
    const int k_cue = std::min(first_cue(low), first_cue(high));
    SCOPED_TRACE(std::string(to_string(kind)) + ", first cue at step " + std::to_string(k_cue));
    ASSERT_GT(k_cue, 5);
    ASSERT_LT(k_cue + 40, std::min(low.num_steps, high.num_steps));
    for (int k = 0; k <= k_cue + 3; ++k) {
      for (int i = 0; i < low.num_agents; ++i) {
        ASSERT_EQ(low.agent(k, i).x, high.agent(k, i).x) << "step " << k << " agent " << i;
        ASSERT_EQ(low.agent(k, i).speed, high.agent(k, i).speed) << "step " << k;
      }
    }
    double diff = 0.0;
    for (int k = k_cue; k < k_cue + 40; ++k) {
      for (int i = 0; i < low.num_agents; ++i) {
        diff = std::max(diff, std::abs(low.agent(k, i).speed - high.agent(k, i).speed));
      }
    }
    EXPECT_GT(diff, 1.0) << "the type should show within 4 s of the cue";
  }
}

// Left turn, one oncoming car 20-50 m from its stop point when the ego,
// waiting at its hold line, starts to creep to the edge at t = 4 s (a
// scripted creep: the random policy with one creep and no commitment): a
// cooperative car (c = 1) answers exactly its intent reaction time (0.5 s)
// after the cue and slows within a second; a non-cooperative one (c = 0)
// keeps its speed.
TEST(Response, ACooperativeDriverAnswersTheCreepWithinItsReactionTime) {
  PolicyOptions po = default_policy_options(PolicyKind::kRandom);
  po.commit_time = 1000.0;
  po.nudges = 1;
  po.nudge_time[0] = 4.0;
  po.nudge_duration[0] = 1000.0;
  po.nudge_amount[0] = 1.4;  // creeps 2.8 m past the hold line: 0.2 m before the entry
  for (double coop : {0.0, 1.0}) {
    ScenarioConfig c = fixed(ScenarioKind::kLeftTurn, coop);
    c.traffic.count = 1;
    c.traffic.arrival_offset = {4.0, 4.0};
    c.ego.initial_speed = 0.0;
    {
      // At rest on the hold line (a start behind it would be a cue: the
      // ego speeding up toward the lane).
      Scenario probe;
      c.geometry.approach_length = 0.0;
      ASSERT_TRUE(build_scenario(c, &probe).is_ok());
      const Box b0 = ego_box(probe.vehicle, probe.ego_start);
      c.geometry.approach_length = -(probe.hold_s - probe.ego_route.project({b0.x, b0.y}).s);
    }
    c.agents.desired_speed = {9.0, 9.0};
    c.agents.intent_reaction_time = {0.5, 0.5};
    c.agents.yield_decel = {1.5, 1.5};
    c.traffic.initial_speed_ratio = {1.0, 1.0};
    Scenario sc;
    const EpisodeLog log = run(c, PolicyKind::kRandom, po, &sc);
    const int k_cue = first_cue(log);
    SCOPED_TRACE("c = " + std::to_string(coop) + ", cue at " + std::to_string(k_cue));
    ASSERT_GE(k_cue, 40);
    ASSERT_LT(k_cue + 30, log.num_steps);
    // The car's front 20-50 m before the conflict point then (it could stop).
    const SimLane* lane = sc.road.find(sc.conflict_lane);
    const AgentPose& at = log.agent(k_cue, 0);
    const double dist = sc.agents[0].conflict.s_agent - lane->center.project({at.x, at.y}).s -
                        0.5 * sc.agents[0].params.length;
    ASSERT_GT(dist, 20.0);
    ASSERT_LT(dist, 50.0);
    const double v0 = log.agent(k_cue + 5, 0).speed;
    const double v1 = log.agent(k_cue + 15, 0).speed;  // 1 s after the reaction time
    if (coop > 0.5) {
      EXPECT_EQ(log.agent_mode[static_cast<std::size_t>(k_cue + 4)], 0);
      EXPECT_EQ(log.agent_mode[static_cast<std::size_t>(k_cue + 5)],
                static_cast<std::uint8_t>(AgentMode::kYield));
      EXPECT_GT(v0 - v1, 1.2) << v0 << " -> " << v1;
    } else {
      EXPECT_LT(std::abs(v0 - v1), 0.1);
    }
  }
}

// Adjacent merge: the overconfident ego cuts in front of the lag vehicle.
// Against non-cooperative drivers that close in at 3 m/s and notice it late
// with bounded braking, that ends in a collision; cooperative ones, warned
// by its indicating, open the gap.
TEST(Physical, ACutInCloseInFrontOfANonCooperativeDriverCollides) {
  int collisions[2] = {0, 0};
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    for (int type = 0; type < 2; ++type) {
      ScenarioConfig c = fixed(ScenarioKind::kAdjacentMerge, type == 0 ? 0.0 : 1.0);
      c.seed = seed;
      Scenario sc;
      const EpisodeLog log = run(c, PolicyKind::kOverconfident,
                                 default_policy_options(PolicyKind::kOverconfident), &sc);
      collisions[type] += log.collision_step >= 0;
    }
  }
  EXPECT_GE(collisions[0], 6);
  EXPECT_EQ(collisions[1], 0);
}

// On-ramp: the overconfident ego commits at its hold line as if the driver
// it cuts in front of yields. That driver (its target at commitment) is, by
// the agents' own gate, the first whose front is behind the ego's and that
// reaches the merge point less than merge_margin before it; one alongside
// counts even though it would arrive first at the ego's capped speed. When
// the target is cooperative the cut-in is survived (seeds found on the
// tuning set: before, the driver alongside was skipped and these collided
// with it while the "target" behind it yielded).
TEST(Physical, OnrampOverconfidentTargetIsTheDriverItCutsInFrontOf) {
  int high = 0, high_collisions = 0;
  for (std::uint64_t seed = 5000; seed < 5060; ++seed) {
    ScenarioConfig c = default_config(ScenarioKind::kOnrampMerge);
    c.seed = seed;
    Scenario sc;
    const EpisodeLog log =
        run(c, PolicyKind::kOverconfident, default_policy_options(PolicyKind::kOverconfident), &sc);
    const int nc = static_cast<int>(log.report_channels.size());
    int committed = -1, target = -1;
    for (int j = 0; j < nc; ++j) {
      if (log.report_channels[j] == "committed") committed = j;
      if (log.report_channels[j] == "target_id") target = j;
    }
    ASSERT_GE(committed, 0);
    ASSERT_GE(target, 0);
    for (int k = 0; k < log.num_steps; ++k) {
      if (!(log.reports[static_cast<std::size_t>(k) * nc + committed] > 0.5)) continue;
      const auto id =
          static_cast<std::int32_t>(log.reports[static_cast<std::size_t>(k) * nc + target]);
      for (int i = 0; i < log.num_agents; ++i) {
        if (log.agent_ids[i] != id || log.agent_params[i].cooperativeness < 0.7) continue;
        ++high;
        high_collisions += log.collision_step >= 0;
        EXPECT_LT(log.collision_step, 0)
            << "seed " << seed << ": hit " << log.collision_with << ", target " << id;
      }
      break;
    }
  }
  EXPECT_GE(high, 10);  // the set has cooperative targets to judge
  EXPECT_EQ(high_collisions, 0);
}

// Agents never hit each other: every agent pair at every step of episodes of
// each family, cooperativeness drawn per agent, with policies that cut in,
// probe, wait and act at random.
TEST(Agents, NeverCollideWithEachOther) {
  int episodes = 0;
  for (auto kind :
       {ScenarioKind::kAdjacentMerge, ScenarioKind::kOnrampMerge, ScenarioKind::kLeftTurn}) {
    for (auto policy : {PolicyKind::kOverconfident, PolicyKind::kProbe, PolicyKind::kRandom}) {
      for (std::uint64_t seed = 100; seed < 106; ++seed) {
        ScenarioConfig c = default_config(kind);
        c.seed = seed;
        Rng rng(seed);
        Scenario sc;
        RunOptions ro;
        ro.post_collision_time = 3.0;  // agents go on after an ego collision too
        const EpisodeLog log =
            run(c, policy, draw_policy_options(policy, c.time_limit, rng), &sc, ro);
        ++episodes;
        for (int k = 0; k < log.num_steps; ++k) {
          for (int i = 0; i < log.num_agents; ++i) {
            for (int j = i + 1; j < log.num_agents; ++j) {
              const AgentPose& a = log.agent(k, i);
              const AgentPose& b = log.agent(k, j);
              const AgentParams& pa = log.agent_params[i];
              const AgentParams& pb = log.agent_params[j];
              ASSERT_FALSE(boxes_overlap(Box{a.x, a.y, a.heading, pa.length, pa.width},
                                         Box{b.x, b.y, b.heading, pb.length, pb.width}))
                  << to_string(kind) << " " << to_string(policy) << " seed " << seed << " step "
                  << k << " agents " << i << ", " << j;
            }
          }
        }
      }
    }
  }
  EXPECT_EQ(episodes, 54);
}

// A non-yielding car that brakes at most 2 m/s^2 for an intruder cannot stop
// for an ego that drives through the turn: the episode ends at the contact,
// or, with post_collision_time, goes on that long (the same states up to the
// contact).
TEST(Physical, WeakBrakerCollidesAndTheLogCanGoOn) {
  ScenarioConfig c = fixed(ScenarioKind::kLeftTurn, 0.0);
  c.traffic.count = 1;
  c.agents.desired_speed = {8.0, 8.0};
  c.agents.cut_in_decel = {2.0, 2.0};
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

TEST(Model, FieldTableValidatesEveryConstant) {
  MrIdmModel m;
  EXPECT_TRUE(m.validate().is_ok());
  m.projection_time = -1.0;
  const Status s = m.validate();
  EXPECT_FALSE(s.is_ok());
  EXPECT_NE(std::string(s.message()).find("model.projection_time"), std::string::npos);
  m = MrIdmModel();
  m.block_headway_scale = 0.0;  // (0, 1]
  EXPECT_FALSE(m.validate().is_ok());
  AgentParams p;
  p.cut_in_decel = 8.0;  // above max_decel 7
  EXPECT_NE(std::string(p.validate().message()).find("increasing order"), std::string::npos);
  p = AgentParams();
  p.response_threshold = 1.5;
  EXPECT_NE(std::string(p.validate().message()).find("agent.response_threshold"),
            std::string::npos);
}

}  // namespace
}  // namespace aimppi::sim
