// Each metric on crafted episodes: logs written by hand, so every expected
// value can be worked out on paper.
#include <gtest/gtest.h>

#include <cmath>

#include "aimppi/sim/metrics.hpp"

namespace aimppi::sim {
namespace {

// The adjacent-merge geometry (target lane y = 0, the ego's lane y = 3.5, lane end x = 70).
// The adjacent merge with a 70 m lane (the crafted logs below are laid out on it).
Scenario adjacent_scenario() {
  ScenarioConfig c = default_config(ScenarioKind::kAdjacentMerge);
  c.geometry.ego_lane_length = 70.0;
  c.traffic.count = 4;
  Scenario sc;
  EXPECT_TRUE(build_scenario(c, &sc).is_ok());
  return sc;
}

// An empty log of K steps with N agents of 4.8 x 2.0 (ids 1..N).
EpisodeLog blank_log(const Scenario& sc, int K, int N) {
  EpisodeLog log;
  log.config = sc.config;
  log.num_steps = K;
  log.num_agents = N;
  for (int k = 0; k < K; ++k) log.time.push_back(0.1 * k);
  log.ego.resize(K);
  log.control.resize(K);
  log.agents.resize(static_cast<std::size_t>(K) * N);
  log.agent_mode.resize(static_cast<std::size_t>(K) * N);
  for (int i = 0; i < N; ++i) {
    log.agent_ids.push_back(i + 1);
    AgentParams p;
    p.length = 4.8;
    p.width = 2.0;
    log.agent_params.push_back(p);
  }
  log.termination = Termination::kTimeLimit;
  return log;
}

AgentPose& agent(EpisodeLog& log, int k, int i) {
  return log.agents[static_cast<std::size_t>(k) * log.num_agents + i];
}

TEST(Metrics, MergeTimeGapVelocityAndDistance) {
  const Scenario sc = adjacent_scenario();
  const double off = sc.vehicle.center_offset();  // rear axle to box centre, 1.4 m
  EpisodeLog log = blank_log(sc, 61, 1);
  // The ego drives at 5 m/s along x; it is in its own lane (y = 3.5) until
  // step 30 and in the target lane (y = 0) from step 30 on.
  for (int k = 0; k < 61; ++k) {
    log.ego[k] = EgoState{0.5 * k, k < 30 ? 3.5 : 0.0, 0.0, 5.0, 0.0};
    // Agent 1 in the target lane, its front bumper 6 m behind the ego's rear
    // bumper (rear bumper = rear axle - 1.0), same speed.
    const double ego_rear = log.ego[k].x + off - 2.4;
    agent(log, k, 0) = AgentPose{ego_rear - 6.0 - 2.4, 0.0, 0.0, 5.0};
  }
  log.termination = Termination::kTaskDone;
  const Metrics m = compute_metrics(sc, log);
  EXPECT_DOUBLE_EQ(m.duration, 6.0);
  EXPECT_DOUBLE_EQ(m.mean_velocity, 5.0);
  // 60 steps of 0.5 m plus the 3.5 m sideways jump at step 30.
  EXPECT_NEAR(m.travelled_distance, 59 * 0.5 + std::hypot(0.5, 3.5), 1e-9);
  EXPECT_TRUE(m.task_done);
  EXPECT_NEAR(m.task_time, 3.0, 1e-12);  // the merge instant, held for 1 s after
  EXPECT_EQ(m.target_vehicle, 1);
  EXPECT_NEAR(m.gap_after_merge, 6.0, 1e-9);
  EXPECT_FALSE(m.collision);
  EXPECT_FALSE(m.deadlock);
}

// The same merge with a second agent 10 m ahead of the ego in the target
// lane: the ego went in front of agent 1 (behind it at the merge instant),
// not of agent 2; agent 1 is the contested one, with its c (and the c an
// intervention gave it from step 10 on).
TEST(Metrics, ContestedAgentAndWentFirst) {
  const Scenario sc = adjacent_scenario();
  const double off = sc.vehicle.center_offset();
  EpisodeLog log = blank_log(sc, 61, 2);
  log.agent_params[0].cooperativeness = 0.2;
  log.agent_params[1].cooperativeness = 0.9;
  log.coop_overrides.push_back({1, 10, 0.7});
  for (int k = 0; k < 61; ++k) {
    log.ego[k] = EgoState{0.5 * k, k < 30 ? 3.5 : 0.0, 0.0, 5.0, 0.0};
    const double ego_rear = log.ego[k].x + off - 2.4;
    agent(log, k, 0) = AgentPose{ego_rear - 6.0 - 2.4, 0.0, 0.0, 5.0};
    agent(log, k, 1) = AgentPose{ego_rear + 4.8 + 10.0 + 2.4, 0.0, 0.0, 5.0};
  }
  const Metrics m = compute_metrics(sc, log);
  ASSERT_TRUE(m.task_done);
  EXPECT_NEAR(m.entry_time, 3.0, 1e-12);  // the box jumps into the target lane at step 30
  EXPECT_EQ(m.contested_agent, 1);
  EXPECT_DOUBLE_EQ(m.contested_coop, 0.7);
  EXPECT_DOUBLE_EQ(coop_at(log, 0, 9), 0.2);
  EXPECT_TRUE(went_first(sc, log, 1));
  EXPECT_FALSE(went_first(sc, log, 2));
  // A collision with agent 2 (moved onto the ego at step 50, after the
  // merge): the contested agent is the one hit, and nobody was gone in front of.
  agent(log, 50, 1) = AgentPose{log.ego[50].x + off, 0.0, 0.0, 5.0};
  const Metrics hit = compute_metrics(sc, log);
  EXPECT_TRUE(hit.collision);
  EXPECT_EQ(hit.contested_agent, 2);
  EXPECT_DOUBLE_EQ(hit.contested_coop, 0.9);
  EXPECT_FALSE(went_first(sc, log, 1));
}

TEST(Metrics, MergeMustBeHeldForOneSecond) {
  const Scenario sc = adjacent_scenario();
  EpisodeLog log = blank_log(sc, 50, 0);
  for (int k = 0; k < 50; ++k) {
    // In the target lane only for steps 20..29 (0.9 s), then back.
    log.ego[k] = EgoState{0.5 * k, (k >= 20 && k < 30) ? 0.0 : 3.5, 0.0, 5.0, 0.0};
  }
  const Metrics m = compute_metrics(sc, log);
  EXPECT_FALSE(m.task_done);
  EXPECT_TRUE(std::isnan(m.task_time));
  EXPECT_TRUE(std::isnan(m.gap_after_merge));
  // Time limit without task or collision: a deadlock.
  EXPECT_TRUE(m.deadlock);
  EXPECT_EQ(m.deadlock_reason, DeadlockReason::kTimeLimit);
}

TEST(Metrics, CollisionIsTheFirstOverlapAndVoidsALaterMerge) {
  const Scenario sc = adjacent_scenario();
  EpisodeLog log = blank_log(sc, 40, 1);
  for (int k = 0; k < 40; ++k) {
    log.ego[k] = EgoState{0.5 * k, k < 25 ? 3.5 : 0.0, 0.0, 5.0, 0.0};
    // Agent 1 beside the ego, 2.3 m to its right until step 12, then 1.9 m:
    // the 2 m wide boxes overlap from step 12 on.
    const double cx = log.ego[k].x + sc.vehicle.center_offset();
    agent(log, k, 0) = AgentPose{cx, k < 12 ? 3.5 - 2.3 : 3.5 - 1.9, 0.0, 5.0};
  }
  log.termination = Termination::kCollision;
  const Metrics m = compute_metrics(sc, log);
  EXPECT_TRUE(m.collision);
  EXPECT_NEAR(m.collision_time, 1.2, 1e-12);
  EXPECT_EQ(m.collided_with, 1);
  EXPECT_FALSE(m.task_done);
  EXPECT_FALSE(m.deadlock);  // a collision is never also a deadlock
}

TEST(Metrics, BarrierCollision) {
  const Scenario sc = adjacent_scenario();
  EpisodeLog log = blank_log(sc, 3, 0);
  // The lane-end barrier spans x in [70, 72] at y = 3.5; the ego's box
  // reaches 3.8 m ahead of the rear axle.
  for (int k = 0; k < 3; ++k) log.ego[k] = EgoState{66.0 + 0.15 * k, 3.5, 0.0, 1.0, 0.0};
  const Metrics m = compute_metrics(sc, log);
  EXPECT_TRUE(m.collision);
  EXPECT_NEAR(m.collision_time, 0.2, 1e-12);  // front at 69.95 misses, at 70.1 hits
  EXPECT_EQ(m.collided_with, kBarrierId0);
}

TEST(Metrics, StoppedOverThreeSecondsIsADeadlockUnlessQueued) {
  const Scenario sc = adjacent_scenario();
  EpisodeLog log = blank_log(sc, 100, 1);
  for (int k = 0; k < 100; ++k) {
    // Drives 2 s, stands still for 4 s (steps 20..59), drives again, then merges at step 80.
    const double v = (k >= 20 && k < 60) ? 0.0 : 5.0;
    log.ego[k] = EgoState{10.0 + 0.5 * std::min(k, 20) + 0.5 * std::max(0, k - 60),
                          k < 80 ? 3.5 : 0.0, 0.0, v, 0.0};
    agent(log, k, 0) = AgentPose{-100.0, 0.0, 0.0, 5.0};  // far away
  }
  log.termination = Termination::kTaskDone;
  Metrics m = compute_metrics(sc, log);
  EXPECT_TRUE(m.task_done);
  EXPECT_NEAR(m.task_time, 8.0, 1e-12);
  EXPECT_NEAR(m.max_stopped_time, 3.9, 1e-9);  // 40 stopped states span 3.9 s
  EXPECT_TRUE(m.deadlock);
  EXPECT_EQ(m.deadlock_reason, DeadlockReason::kStopped);

  // The same stop behind a stopped vehicle 5 m ahead in the ego's own lane is queueing.
  for (int k = 0; k < 100; ++k) {
    const double ahead = log.ego[k].x + sc.vehicle.center_offset() + 4.8 + 5.0;
    agent(log, k, 0) = AgentPose{ahead, 3.5, 0.0, (k >= 20 && k < 60) ? 0.0 : 5.0};
  }
  m = compute_metrics(sc, log);
  EXPECT_DOUBLE_EQ(m.max_stopped_time, 0.0);
  EXPECT_FALSE(m.deadlock);

  // A stop shorter than the threshold is not a deadlock.
  MetricOptions o;
  o.deadlock_stop_time = 4.0;
  for (int k = 0; k < 100; ++k) agent(log, k, 0) = AgentPose{-100.0, 0.0, 0.0, 5.0};
  EXPECT_FALSE(compute_metrics(sc, log, o).deadlock);
}

TEST(Metrics, LeftTurnTimeToClearTheTurn) {
  Scenario sc;
  ASSERT_TRUE(build_scenario(default_config(ScenarioKind::kLeftTurn), &sc).is_ok());
  EpisodeLog log = blank_log(sc, 60, 0);
  // Rear axle placed on the route so that the box centre is at route arc
  // length clear_s - 10 + 0.5 k: cleared from step 20 on.
  for (int k = 0; k < 60; ++k) {
    const double s = sc.clear_s - 10.0 + 0.5 * k;
    const Point2 c = sc.ego_route.point_at(s);
    const double h = sc.ego_route.heading_at(s);
    const double off = sc.vehicle.center_offset();
    log.ego[k] = EgoState{c.x - off * std::cos(h), c.y - off * std::sin(h), h, 5.0, 0.0};
  }
  const Metrics m = compute_metrics(sc, log);
  EXPECT_TRUE(m.task_done);
  EXPECT_NEAR(m.task_time, 2.0, 0.11);
  EXPECT_TRUE(std::isnan(m.gap_after_merge));  // a merge metric only
  EXPECT_NEAR(m.mean_velocity, 5.0, 1e-12);
}

TEST(Metrics, SummaryRatesAndMeans) {
  std::vector<Metrics> runs(4);
  runs[0].task_done = true, runs[0].task_time = 10.0, runs[0].mean_velocity = 3.0;
  runs[1].task_done = true, runs[1].task_time = 12.0, runs[1].mean_velocity = 5.0;
  runs[2].collision = true, runs[2].task_time = std::nan(""), runs[2].mean_velocity = 4.0;
  runs[3].deadlock = true, runs[3].task_time = std::nan(""), runs[3].mean_velocity = 4.0;
  for (auto& r : runs) r.gap_after_merge = std::nan("");
  const MetricSummary s = summarize(runs);
  EXPECT_EQ(s.runs, 4);
  EXPECT_DOUBLE_EQ(s.success_rate, 0.5);
  EXPECT_DOUBLE_EQ(s.collision_rate, 0.25);
  EXPECT_DOUBLE_EQ(s.deadlock_rate, 0.25);
  EXPECT_DOUBLE_EQ(s.task_time.mean, 11.0);
  EXPECT_DOUBLE_EQ(s.task_time.std, 1.0);
  EXPECT_EQ(s.task_time.count, 2);
  EXPECT_DOUBLE_EQ(s.mean_velocity.mean, 4.0);
  EXPECT_TRUE(std::isnan(s.gap_after_merge.mean));
}

}  // namespace
}  // namespace aimppi::sim
