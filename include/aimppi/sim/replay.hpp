// Counterfactual replay: an episode run again from the state it reached at
// step k0, with the ego's controller switched to another plan and one
// agent's cooperativeness changed from k0 on. Episodes are deterministic, so
// every state before k0 equals the original run's bit for bit; only the
// simulator can give this truth (what this very driver would have done had
// the ego acted otherwise, or had the driver been another type).
//
// Thread-safety: pure functions (each call runs its own episodes).
#pragma once

#include <cstdint>
#include <memory>

#include "aimppi/sim/controller.hpp"
#include "aimppi/sim/episode.hpp"
#include "aimppi/sim/scenario.hpp"
#include "aimppi/status.hpp"

namespace aimppi::sim {

// A decision situation: the episode of `config` driven by `policy` up to
// `step`.
struct Situation {
  ScenarioConfig config;
  PolicyKind policy = PolicyKind::kProbe;
  PolicyOptions options = default_policy_options(PolicyKind::kProbe);
  int step = 0;              // k0, the decision step
  std::int32_t target = -1;  // the agent the policy watched at k0 (its target_id report)
};

// Runs `first` for the steps before `switch_step` and `second` from then on
// (both are reset at the start; their report channels must agree).
std::unique_ptr<EgoController> make_switch_controller(std::unique_ptr<EgoController> first,
                                                      std::unique_ptr<EgoController> second,
                                                      int switch_step);

// The situation of a policy's first cue: runs the episode and takes the
// first step at which the ego's state is an intent cue for some agent
// (EpisodeLog::agent_cue), with the policy's target then. A status names why
// there is none (no cue before the episode ended, or no target). The run's
// log is returned in *log when given.
Status find_cue_situation(const ScenarioConfig& config, PolicyKind policy,
                          const PolicyOptions& options, Situation* out, EpisodeLog* log = nullptr);

// The same from the log of a run of `config` with `policy` (no run).
Status situation_from_log(const ScenarioConfig& config, PolicyKind policy,
                          const PolicyOptions& options, const EpisodeLog& log, Situation* out);

struct ReplayOutcome {
  bool went_first = false;  // the ego did its task in front of the agent (see went_first)
  bool collision = false;
  bool task_done = false;
  std::int32_t contested_agent = -1;  // Metrics::contested_agent of the replay
};

// Replays `s` with the ego switched to the built-in `plan` (default options)
// at s.step and agent `agent_id`'s cooperativeness set to `coop` from then on
// (coop < 0: unchanged); the outcome is judged against `agent_id`. `run`
// sets how the replay ends (its coop_overrides must be empty: the override
// is added here); states before s.step are the original run's whatever it
// says, since it changes only what follows a collision or the task.
Status replay(const Situation& s, PolicyKind plan, std::int32_t agent_id, double coop,
              ReplayOutcome* out, EpisodeLog* log = nullptr, const RunOptions& run = RunOptions());

// The agent whose c a replay of `s` under `plan` varies: the one the plan goes
// in front of (or hits) with the true c (Metrics::contested_agent), else the
// situation's target; -1 with the status when the replay fails.
std::int32_t replay_target(const Situation& s, PolicyKind plan, Status* status = nullptr);

}  // namespace aimppi::sim
