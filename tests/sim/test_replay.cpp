// Counterfactual replay: the states before the situation are the original
// run's bit for bit; from it on, only the plan and the one agent's c differ.
#include <gtest/gtest.h>

#include <cstring>

#include "aimppi/sim/metrics.hpp"
#include "aimppi/sim/replay.hpp"

namespace aimppi::sim {
namespace {

TEST(Replay, StatesBeforeTheSituationAreTheOriginalRun) {
  ScenarioConfig c = default_config(ScenarioKind::kLeftTurn);
  c.seed = 3007;
  Situation s;
  EpisodeLog original;
  ASSERT_TRUE(find_cue_situation(c, PolicyKind::kProbe, default_policy_options(PolicyKind::kProbe),
                                 &s, &original)
                  .is_ok());
  ASSERT_GT(s.step, 5);
  ASSERT_GE(s.target, 1);
  for (double coop : {0.0, 1.0}) {
    ReplayOutcome out;
    EpisodeLog log;
    ASSERT_TRUE(replay(s, PolicyKind::kOverconfident, s.target, coop, &out, &log).is_ok());
    ASSERT_GT(log.num_steps, s.step);
    const std::size_t n = static_cast<std::size_t>(log.num_agents);
    // Up to and including the situation's state (its decisions are made with
    // the new c, so the next state may differ).
    EXPECT_EQ(std::memcmp(log.ego.data(), original.ego.data(), (s.step + 1) * sizeof(EgoState)), 0);
    EXPECT_EQ(std::memcmp(log.agents.data(), original.agents.data(),
                          (s.step + 1) * n * sizeof(AgentPose)),
              0);
    ASSERT_EQ(log.coop_overrides.size(), 1u);
    EXPECT_EQ(log.coop_overrides[0].step, s.step);
    int i = 0;
    while (log.agent_ids[static_cast<std::size_t>(i)] != s.target) ++i;
    EXPECT_DOUBLE_EQ(coop_at(log, i, s.step - 1), original.agent_params[i].cooperativeness);
    EXPECT_DOUBLE_EQ(coop_at(log, i, s.step), coop);
  }
}

TEST(Replay, TheSameSituationAndValueGiveTheSameOutcome) {
  ScenarioConfig c = default_config(ScenarioKind::kAdjacentMerge);
  c.seed = 3001;
  Situation s;
  ASSERT_TRUE(
      find_cue_situation(c, PolicyKind::kProbe, default_policy_options(PolicyKind::kProbe), &s)
          .is_ok());
  ReplayOutcome a, b;
  EpisodeLog la, lb;
  ASSERT_TRUE(replay(s, PolicyKind::kOverconfident, s.target, 0.3, &a, &la).is_ok());
  ASSERT_TRUE(replay(s, PolicyKind::kOverconfident, s.target, 0.3, &b, &lb).is_ok());
  EXPECT_EQ(a.went_first, b.went_first);
  EXPECT_EQ(a.collision, b.collision);
  ASSERT_EQ(la.num_steps, lb.num_steps);
  EXPECT_EQ(std::memcmp(la.agents.data(), lb.agents.data(), la.agents.size() * sizeof(AgentPose)),
            0);
}

TEST(Replay, BadInterventionsAndMismatchedControllersAreErrors) {
  ScenarioConfig c = default_config(ScenarioKind::kOnrampMerge);
  Scenario sc;
  ASSERT_TRUE(build_scenario(c, &sc).is_ok());
  EpisodeLog log;
  RunOptions ro;
  ro.coop_overrides.push_back({99, 0, 0.5});
  auto p = make_policy(PolicyKind::kWait, default_policy_options(PolicyKind::kWait));
  Status st = run_episode(sc, *p, ro, 1, &log);
  EXPECT_EQ(st.code(), StatusCode::kInvalidInput);
  EXPECT_NE(std::string(st.message()).find("agent 99"), std::string::npos) << st.message();
  ro.coop_overrides = {{1, -1, 0.5}};
  EXPECT_EQ(ro.validate().code(), StatusCode::kInvalidOption);
  ro.coop_overrides = {{1, 0, 1.5}};
  EXPECT_EQ(ro.validate().code(), StatusCode::kInvalidOption);

  // A controller reporting other channels cannot take over.
  class Silent final : public EgoController {
   public:
    std::string name() const override { return "silent"; }
    Status reset(const EgoTask&, std::uint64_t) override { return Status::ok(); }
    Status act(const Observation&, Control* u, ControllerReport*) override {
      *u = Control{};
      return Status::ok();
    }
  };
  auto sw = make_switch_controller(
      make_policy(PolicyKind::kWait, default_policy_options(PolicyKind::kWait)),
      std::make_unique<Silent>(), 10);
  st = run_episode(sc, *sw, RunOptions(), 1, &log);
  EXPECT_FALSE(st.is_ok());
  EXPECT_NE(std::string(st.message()).find("different channels"), std::string::npos);
}

}  // namespace
}  // namespace aimppi::sim
