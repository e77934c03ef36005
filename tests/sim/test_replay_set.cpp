// The predictor's scoring situations (sim/replay_set.hpp): the probe's
// situation 2 s after its first cue, on a token boundary, and the truth of
// the two plans, which the agent's hidden type must decide.
#include <gtest/gtest.h>

#include <string>

#include "aimppi/sim/replay_set.hpp"

namespace aimppi::sim {
namespace {

ScenarioConfig with_coop(ScenarioKind kind, std::uint64_t seed, double c) {
  ScenarioConfig config = default_config(kind);
  config.seed = seed;
  config.agents.cooperativeness = {c, c};
  return config;
}

TEST(ScoreSet, TheSituationIsTheProbeTwoSecondsOnAtATokenBoundary) {
  const ScoreSetOptions o;
  int found = 0;
  for (auto kind :
       {ScenarioKind::kAdjacentMerge, ScenarioKind::kOnrampMerge, ScenarioKind::kLeftTurn}) {
    for (const auto& config : drawn_runs(default_config(kind), 7000, 8)) {
      ScoreSituation s;
      EpisodeLog a, p;
      if (!make_score_situation(config, o, &s, &a, &p).is_ok()) continue;
      ++found;
      EXPECT_EQ(s.step % o.token_steps, 0);
      EXPECT_GE(s.step, s.cue_step + 20);
      EXPECT_LT(s.step, s.cue_step + 20 + o.token_steps);
      ASSERT_GE(s.agent_index, 0);
      ASSERT_LT(s.agent_index, a.num_agents);
      EXPECT_EQ(a.agent_ids[static_cast<std::size_t>(s.agent_index)], s.agent_id);
      EXPECT_DOUBLE_EQ(a.agent_params[static_cast<std::size_t>(s.agent_index)].cooperativeness,
                       s.coop);
      for (const PlanTruth* t : {&s.assertive, &s.passive}) {
        if (t->outcome.went_first) {
          EXPECT_TRUE(t->outcome.task_done);
          EXPECT_FALSE(t->outcome.collision);
          EXPECT_GT(t->task_step, s.step);
        }
      }
      EXPECT_EQ(a.task_step, s.assertive.task_step);
      EXPECT_EQ(p.task_step, s.passive.task_step);
      // Both replays share the probe's run up to the situation.
      EXPECT_EQ(a.ego[static_cast<std::size_t>(s.step)].x,
                p.ego[static_cast<std::size_t>(s.step)].x);
    }
  }
  EXPECT_GE(found, 18);  // of 24 seeds
}

// A cooperative driver, cued for 2 s, lets the assertive ego in front; one
// that never answers does not. The passive ego stops cueing, and the
// cooperative driver goes on after its release time.
TEST(ScoreSet, TheHiddenTypeDecidesTheAssertiveOutcome) {
  for (auto kind :
       {ScenarioKind::kAdjacentMerge, ScenarioKind::kOnrampMerge, ScenarioKind::kLeftTurn}) {
    int n[2] = {0, 0}, assertive[2] = {0, 0}, passive_coop = 0;
    for (std::uint64_t seed = 7000; seed < 7016; ++seed) {
      for (int c = 0; c < 2; ++c) {
        ScoreSituation s;
        if (!make_score_situation(with_coop(kind, seed, c), ScoreSetOptions(), &s).is_ok()) {
          continue;
        }
        ++n[c];
        assertive[c] += s.assertive.outcome.went_first;
        if (c == 1) passive_coop += s.passive.outcome.went_first;
      }
    }
    const std::string name(to_string(kind));
    ASSERT_GE(n[0], 10) << name;
    ASSERT_GE(n[1], 10) << name;
    // Rates: the cooperative drivers let the assertive ego in far more often.
    EXPECT_GE(assertive[1] * n[0], 2 * assertive[0] * n[1] + n[0] * n[1] / 4)
        << name << ": assertive went first " << assertive[1] << "/" << n[1] << " (c = 1) vs "
        << assertive[0] << "/" << n[0] << " (c = 0)";
    EXPECT_LT(passive_coop, assertive[1]) << name;
  }
}

TEST(ScoreSet, BadOptionsAndInterventionsAreRefused) {
  ScoreSetOptions o;
  o.delay = -1.0;
  EXPECT_EQ(o.validate().code(), StatusCode::kInvalidOption);
  o = ScoreSetOptions();
  o.token_steps = 0;
  EXPECT_EQ(o.validate().code(), StatusCode::kInvalidOption);
  ScoreSituation s;
  EXPECT_EQ(make_score_situation(with_coop(ScenarioKind::kOnrampMerge, 1, 1.0), o, &s).code(),
            StatusCode::kInvalidOption);

  Situation situation;
  ScenarioConfig c = default_config(ScenarioKind::kOnrampMerge);
  c.seed = 7000;
  ASSERT_TRUE(find_cue_situation(c, PolicyKind::kProbe, default_policy_options(PolicyKind::kProbe),
                                 &situation)
                  .is_ok());
  RunOptions run;
  run.coop_overrides.push_back({1, 0, 0.5});
  ReplayOutcome out;
  EXPECT_EQ(replay(situation, PolicyKind::kWait, 1, -1.0, &out, nullptr, run).code(),
            StatusCode::kInvalidOption);
}

}  // namespace
}  // namespace aimppi::sim
