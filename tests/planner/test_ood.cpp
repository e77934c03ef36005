// Scenes outside the predictor's training ranges (docs/planner.md, "Outside
// the training ranges"): which agents are flagged and why, that nothing is
// flagged (nor changed) when the ranges are absent, off or not exceeded, and
// that the widened mixtures of a flagged agent raise the risk the plan sees.
// The models are copies of the shipped one with chosen ranges
// (ranges_model.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "aimppi/aimppi.hpp"
#include "planner/ranges_model.hpp"
#include "planner/road_scene.hpp"

namespace aimppi {
namespace {

using testing::Ranges;
using testing::RangesModel;

const Method kPredictorMethods[] = {Method::kOurs, Method::kPredictThenPlan,
                                    Method::kRecedingHorizon, Method::kUnimodal, Method::kPassive};

PlannerOptions options(Method method, const std::string& model) {
  PlannerOptions o;
  o.method = method;
  o.prediction.model_path = model;
  o.mppi.samples = 256;
  o.prediction.clusters = 4;
  o.prediction.rollouts = 8;
  o.execution.threads = 1;
  o.execution.chunk_samples = 64;
  return o;
}

// The reasons of the agent with this id (-1: not among the intents).
long ood_of(const Plan& p, int id) {
  for (int a = 0; a < p.diagnostics.intent_count; ++a) {
    if (p.diagnostics.intents[a].id == id) return p.diagnostics.intents[a].ood;
  }
  return -1;
}

// One cycle of a new planner on `scene`; the plan is copied out.
Plan plan_once(const PlannerOptions& o, const Scene& scene) {
  Planner planner(o);
  EXPECT_TRUE(planner.setup_status().is_ok()) << planner.setup_status().message();
  return planner.plan(scene);
}

// The road scene: agent 10 ahead-left (12 m ahead, 12.5 m from the ego's
// rear axle), agent 11 behind-left (10.6 m), both at 7 m/s, 22 m apart; the
// ego at 7 m/s.
TEST(OutOfDistribution, InRangeSceneIsNotFlagged) {
  const RangesModel model(Ranges().json(), "in_range");
  ASSERT_FALSE(model.path.empty());
  testing::Road road;
  for (Method m : kPredictorMethods) {
    const Plan p = plan_once(options(m, model.path), road.scene);
    ASSERT_TRUE(p.status.is_ok()) << to_string(m) << ": " << p.status.message();
    const auto& d = p.diagnostics;
    EXPECT_TRUE(d.ranges_checked) << to_string(m);
    EXPECT_FALSE(d.out_of_distribution) << to_string(m);
    EXPECT_EQ(d.ood_agents, 0) << to_string(m);
    EXPECT_EQ(d.ood_reasons, 0u) << to_string(m);
    ASSERT_EQ(d.intent_count, 2) << to_string(m);
    EXPECT_EQ(ood_of(p, 10), 0) << to_string(m);
    EXPECT_EQ(ood_of(p, 11), 0) << to_string(m);
  }
}

// An agent at 30 m/s against a model whose agents drove at most 17 m/s: it
// alone is flagged, the plan is flagged and still an ordinary plan, for
// every method that uses the predictor; tracking ignores agents.
TEST(OutOfDistribution, FastAgentIsFlaggedAlone) {
  const RangesModel model(Ranges().json(), "fast_agent");
  ASSERT_FALSE(model.path.empty());
  testing::Road road;
  auto& h = road.scene.agents[0].history;  // id 10, now at x = 12
  for (int k = 0; k < static_cast<int>(h.size()); ++k) {
    h[k].x = 12.0 - 3.0 * (static_cast<int>(h.size()) - 1 - k);
    h[k].speed = 30.0;
  }
  for (Method m : kPredictorMethods) {
    const Plan p = plan_once(options(m, model.path), road.scene);
    EXPECT_TRUE(p.status.is_ok()) << to_string(m) << ": " << p.status.message();
    EXPECT_FALSE(p.fallback) << to_string(m);
    const auto& d = p.diagnostics;
    EXPECT_TRUE(d.ranges_checked) << to_string(m);
    EXPECT_TRUE(d.out_of_distribution) << to_string(m);
    EXPECT_EQ(d.ood_agents, 1) << to_string(m);
    EXPECT_EQ(d.ood_reasons, kOodAgentSpeed) << to_string(m);
    EXPECT_EQ(ood_of(p, 10), kOodAgentSpeed) << to_string(m);
    EXPECT_EQ(ood_of(p, 11), 0) << to_string(m);
  }
  const Plan t = plan_once(options(Method::kTrackingOnly, model.path), road.scene);
  EXPECT_TRUE(t.status.is_ok());
  EXPECT_FALSE(t.diagnostics.ranges_checked);
  EXPECT_FALSE(t.diagnostics.out_of_distribution);
  EXPECT_EQ(t.diagnostics.intent_count, 0);
}

// Each reason on its own, with the bits it must set on agents 10 and 11:
// scene-level ones (ego speed, agent count) on every predicted agent.
TEST(OutOfDistribution, EachReasonFlagsTheDocumentedAgents) {
  struct Case {
    const char* what;
    Ranges ranges;
    std::uint32_t agent10, agent11;
  };
  std::vector<Case> cases;
  Ranges r;
  r.ego_speed_lo = 8.0;  // the ego drives at 7 m/s
  cases.push_back({"ego speed", r, kOodEgoSpeed, kOodEgoSpeed});
  r = Ranges();
  r.agents_max = 1;  // two agents within 60 m
  cases.push_back({"agent count", r, kOodAgentCount, kOodAgentCount});
  r = Ranges();
  r.gap_min = 30.0;  // the agents are 22 m apart
  cases.push_back({"gap", r, kOodAgentGap, kOodAgentGap});
  r = Ranges();
  r.distance_max = 11.5;  // agent 10 is 12.5 m away, agent 11 10.6 m
  cases.push_back({"distance", r, kOodAgentDistance, 0});
  r = Ranges();
  r.agent_speed_lo = 8.0;  // both agents at 7 m/s
  cases.push_back({"agent speed low", r, kOodAgentSpeed, kOodAgentSpeed});
  r = Ranges();
  r.ego_speed_lo = 8.0;
  r.gap_min = 30.0;
  cases.push_back({"two reasons", r, kOodEgoSpeed | kOodAgentGap, kOodEgoSpeed | kOodAgentGap});
  testing::Road road;
  for (const Case& c : cases) {
    const RangesModel model(c.ranges.json(), "reason");
    ASSERT_FALSE(model.path.empty());
    const Plan p = plan_once(options(Method::kOurs, model.path), road.scene);
    EXPECT_TRUE(p.status.is_ok()) << c.what << ": " << p.status.message();
    EXPECT_TRUE(p.diagnostics.out_of_distribution) << c.what;
    EXPECT_EQ(ood_of(p, 10), c.agent10) << c.what;
    EXPECT_EQ(ood_of(p, 11), c.agent11) << c.what;
    EXPECT_EQ(p.diagnostics.ood_reasons, c.agent10 | c.agent11) << c.what;
    EXPECT_EQ(p.diagnostics.ood_agents, (c.agent10 != 0) + (c.agent11 != 0)) << c.what;
  }
}

// The agent count is taken within the model's agent_radius, not the
// planner's prediction.agent_radius: a third agent 40 m away, beyond the
// 20 m the planner predicts in, still counts against agents_max = 2 in a
// 60 m radius, and does not in an 11 m one (which holds only agent 11).
TEST(OutOfDistribution, AgentCountUsesTheModelsRadius) {
  testing::Road road;
  AgentTrack far = road.scene.agents[0];
  far.id = 12;
  for (auto& q : far.history) q.x += 28.0;  // now at x = 40
  road.scene.agents.push_back(far);
  for (double radius : {60.0, 11.0}) {
    Ranges r;
    r.radius = radius;
    r.agents_max = radius > 20.0 ? 2 : 1;
    const RangesModel model(r.json(), "count");
    ASSERT_FALSE(model.path.empty());
    PlannerOptions o = options(Method::kOurs, model.path);
    o.prediction.agent_radius = 20.0;
    const Plan p = plan_once(o, road.scene);
    ASSERT_EQ(p.diagnostics.intent_count, 2) << radius;  // agent 12 is not predicted
    const std::uint32_t want = radius > 20.0 ? kOodAgentCount : 0u;
    EXPECT_EQ(p.diagnostics.ood_reasons, want) << radius;
    EXPECT_EQ(ood_of(p, 10), want) << radius;
    EXPECT_EQ(ood_of(p, 11), want) << radius;
  }
}

// A standing obstacle (AgentType::kStatic, the simulator's lane-end
// barriers) 3 m beside agent 10 is neither a neighbour below the smallest
// gap, nor counted, nor flagged itself, though it stands still (speed 0,
// below the range's 1 m/s) inside a 60 m radius that allows two agents; the
// same track as a vehicle is all three.
TEST(OutOfDistribution, StaticTracksAreNotChecked) {
  for (AgentType type : {AgentType::kStatic, AgentType::kVehicle}) {
    testing::Road road;
    AgentTrack barrier;
    barrier.id = -100;
    barrier.type = type;
    barrier.history.assign(20, AgentPose{12.0, 3.0, 0.0, 0.0});
    road.scene.agents.push_back(barrier);
    Ranges r;
    r.agent_speed_lo = 1.0;
    r.gap_min = 5.0;
    r.agents_max = 2;
    const RangesModel model(r.json(), "static");
    ASSERT_FALSE(model.path.empty());
    const Plan p = plan_once(options(Method::kOurs, model.path), road.scene);
    ASSERT_TRUE(p.status.is_ok()) << p.status.message();
    ASSERT_EQ(p.diagnostics.intent_count, 3);
    if (type == AgentType::kStatic) {
      EXPECT_FALSE(p.diagnostics.out_of_distribution);
      EXPECT_EQ(ood_of(p, 10), 0);
      EXPECT_EQ(ood_of(p, -100), 0);
    } else {
      EXPECT_EQ(ood_of(p, 10), kOodAgentGap | kOodAgentCount);
      EXPECT_EQ(ood_of(p, -100), kOodAgentSpeed | kOodAgentGap | kOodAgentCount);
      EXPECT_EQ(ood_of(p, 11), kOodAgentCount);
    }
  }
}

// A scene-level reason with no agent to predict still flags the plan.
TEST(OutOfDistribution, SceneReasonWithoutAgents) {
  Ranges r;
  r.ego_speed_lo = 8.0;
  const RangesModel model(r.json(), "no_agents");
  ASSERT_FALSE(model.path.empty());
  testing::Road road;
  road.scene.agents.clear();
  const Plan p = plan_once(options(Method::kOurs, model.path), road.scene);
  EXPECT_TRUE(p.status.is_ok()) << p.status.message();
  EXPECT_TRUE(p.diagnostics.ranges_checked);
  EXPECT_TRUE(p.diagnostics.out_of_distribution);
  EXPECT_EQ(p.diagnostics.ood_agents, 0);
  EXPECT_EQ(p.diagnostics.ood_reasons, kOodEgoSpeed);
}

// Not checked: check_ranges = false, or a model file without ranges (older
// models). Nothing is flagged, and the plans are bit-identical to those of a
// checked in-range scene: the check changes nothing unless it flags.
TEST(OutOfDistribution, NotCheckedWhenOffOrWithoutRanges) {
  Ranges out;
  out.ego_speed_lo = 8.0;  // would flag every agent
  const RangesModel flagged(out.json(), "off"), none("", "none"), inside(Ranges().json(), "inside");
  ASSERT_FALSE(flagged.path.empty());
  ASSERT_FALSE(none.path.empty());
  ASSERT_FALSE(inside.path.empty());
  PlannerOptions off = options(Method::kOurs, flagged.path);
  off.prediction.check_ranges = false;
  std::vector<Control> controls[3];
  const PlannerOptions runs[3] = {off, options(Method::kOurs, none.path),
                                  options(Method::kOurs, inside.path)};
  for (int r = 0; r < 3; ++r) {
    Planner planner(runs[r]);
    ASSERT_TRUE(planner.setup_status().is_ok()) << planner.setup_status().message();
    testing::Road road;
    for (int c = 0; c < 3; ++c) {
      const Plan& p = planner.plan(road.scene);
      ASSERT_TRUE(p.status.is_ok()) << p.status.message();
      EXPECT_EQ(p.diagnostics.ranges_checked, r == 2) << r;
      EXPECT_FALSE(p.diagnostics.out_of_distribution) << r;
      EXPECT_EQ(p.diagnostics.ood_agents, 0) << r;
      EXPECT_EQ(p.diagnostics.ood_reasons, 0u) << r;
      for (int a = 0; a < p.diagnostics.intent_count; ++a) {
        EXPECT_EQ(p.diagnostics.intents[a].ood, 0u) << r;
      }
      controls[r].insert(controls[r].end(), p.controls.begin(), p.controls.end());
      road.scene.ego = step_bicycle(planner.options().vehicle, road.scene.ego, p.controls[0], 0.1);
    }
  }
  for (int r = 1; r < 3; ++r) {
    ASSERT_EQ(controls[r].size(), controls[0].size());
    EXPECT_EQ(
        std::memcmp(controls[r].data(), controls[0].data(), controls[0].size() * sizeof(Control)),
        0)
        << r;
  }
}

// The response is effective. One agent drives alongside the ego in the next
// lane (3.5 m between the lane centres, 7 m/s like the ego) and is flagged
// (agents drove at >= 8 m/s in "training"). The predictor keeps it in its
// lane, so its mixture is near the ego's path but not on it: every
// component's nearest pair disk (R = 2.56 m, two 1.28 m circles) is about
// 3.5 m from the ego's circles, and for a component at distance d from a
// disk of radius R the probability P(d; sigma) = 1 - Q1(d/sigma, R/sigma)
// grows from sigma = 0.6 m to 1.8 m for every d >= 2.8 m (at d = 3.5 m:
// 0.05 -> 0.20). Widening by 3 must therefore raise the plan's collision
// probability. The risk weights are 0 so that both runs choose the same
// plan (bit-identical, checked) and only the sigma differs.
TEST(OutOfDistribution, WideningRaisesTheRiskNearThePath) {
  Ranges r;
  r.agent_speed_lo = 8.0;
  const RangesModel model(r.json(), "widening");
  ASSERT_FALSE(model.path.empty());
  testing::Road road;
  road.scene.agents.resize(1);
  auto& h = road.scene.agents[0].history;  // id 10, alongside
  for (int k = 0; k < static_cast<int>(h.size()); ++k) {
    h[k].x = 1.5 - 0.7 * (static_cast<int>(h.size()) - 1 - k);
  }
  Plan plans[2];
  const double scales[2] = {1.0, 3.0};
  for (int i = 0; i < 2; ++i) {
    PlannerOptions o = options(Method::kOurs, model.path);
    o.risk.w_soft = 0.0;
    o.risk.w_hard = 0.0;
    o.risk.ood_sigma_scale = scales[i];
    plans[i] = plan_once(o, road.scene);
    ASSERT_TRUE(plans[i].status.is_ok()) << plans[i].status.message();
    ASSERT_EQ(ood_of(plans[i], 10), kOodAgentSpeed);
  }
  ASSERT_EQ(std::memcmp(plans[0].controls.data(), plans[1].controls.data(),
                        plans[0].controls.size() * sizeof(Control)),
            0)
      << "the two runs chose different plans";
  const auto& narrow = plans[0].diagnostics.collision_profile;
  const auto& wide = plans[1].diagnostics.collision_profile;
  ASSERT_EQ(narrow.size(), wide.size());
  for (std::size_t k = 0; k < narrow.size(); ++k) {
    EXPECT_GE(wide[k], narrow[k]) << "step " << k + 1;
  }
  const double narrow_max = *std::max_element(narrow.begin(), narrow.end());
  const double wide_max = *std::max_element(wide.begin(), wide.end());
  EXPECT_GT(wide_max, narrow_max);
  EXPECT_GT(wide_max, 1.5 * narrow_max);  // 0.05 -> 0.20 per component
}

// The Monte Carlo estimator draws a flagged agent's positions with the
// widened sigma too: the same scene's risk cost rises with the scale.
TEST(OutOfDistribution, MonteCarloUsesTheAgentsSigma) {
  Ranges r;
  r.agent_speed_lo = 8.0;
  const RangesModel model(r.json(), "mc");
  ASSERT_FALSE(model.path.empty());
  testing::Road road;
  road.scene.agents.resize(1);
  auto& h = road.scene.agents[0].history;
  for (int k = 0; k < static_cast<int>(h.size()); ++k) {
    h[k].x = 1.5 - 0.7 * (static_cast<int>(h.size()) - 1 - k);
  }
  double risk[2];
  for (int i = 0; i < 2; ++i) {
    PlannerOptions o = options(Method::kOurs, model.path);
    o.risk.estimator = RiskEstimator::kMonteCarlo;
    o.risk.mc_draws = 256;
    o.risk.ood_sigma_scale = i == 0 ? 1.0 : 3.0;
    o.mppi.samples = 64;
    o.prediction.clusters = 2;
    const Plan p = plan_once(o, road.scene);
    ASSERT_TRUE(p.status.is_ok()) << p.status.message();
    risk[i] = p.diagnostics.min_cost;
  }
  EXPECT_GT(risk[1], risk[0]);
}

}  // namespace
}  // namespace aimppi
