// The predictor's scoring situations: probing situations with the truth of
// the counterfactual replay (sim/replay.hpp) under an assertive and a
// passive ego plan. A learned predictor is scored on them by
// `python3 -m aimppi.model.score` (docs/model_card.md): it sees the episode up
// to the situation's step and the ego's replayed future, and predicts whether
// the ego goes first in front of the agent; the simulator says whether it did.
//
// Thread-safety: pure functions (each call runs its own episodes).
#pragma once

#include <cstdint>
#include <string>

#include "aimppi/sim/episode.hpp"
#include "aimppi/sim/replay.hpp"
#include "aimppi/status.hpp"

namespace aimppi::sim {

struct ScoreSetOptions {
  double delay = 2.0;                // s of probing after the first cue, [0, 10]
  int token_steps = 5;               // the situation's step is a multiple of this, [1, 50]
  double post_collision_time = 3.0;  // s a replay goes on after a collision, [0, 10]
  Status validate() const;
};

// One plan's replay, judged against the situation's agent.
struct PlanTruth {
  ReplayOutcome outcome;  // went_first is the truth a predictor is scored against
  // The step at which the ego's task was done (Metrics::task_time / dt; -1:
  // not done), also after a collision: a predictor's rollouts are judged there.
  int task_step = -1;
};

struct ScoreSituation {
  std::string scenario;
  std::uint64_t seed = 0;
  int cue_step = -1;  // the probe's first cue
  int step = -1;      // the situation: cue_step + delay, rounded up to a token boundary
  std::int32_t agent_id = -1;
  int agent_index = -1;          // the agent's index in the episode log (0-based, ego excluded)
  double coop = 0.0;             // its true cooperativeness, hidden from the predictor
  double threshold = 0.0;        // its response threshold theta (it answers iff c > theta)
  std::int32_t judge_lane = -1;  // turn: the conflict lane; merges: the target lane
  double judge_s_agent = 0.0;    // turn: the conflict point's arc length along the agent's lane
  double agent_length = 0.0;     // m
  PlanTruth assertive, passive;  // the overconfident and the wait plan from `step` on
  std::string to_json() const;   // one object, the fields above
};

// The situation of `config` (its seed included): the probe policy's episode
// up to its first cue plus `options.delay`, replayed from there under both
// plans with the true cooperativeness. The agent is the one the assertive
// plan goes in front of or hits (replay_target). A status names why a seed
// has none (no cue, no target, the episode ended or the task was done or a
// collision happened before the step). The replays' logs are returned when
// asked for (for writing as episode files).
Status make_score_situation(const ScenarioConfig& config, const ScoreSetOptions& options,
                            ScoreSituation* out, EpisodeLog* assertive_log = nullptr,
                            EpisodeLog* passive_log = nullptr);

}  // namespace aimppi::sim
