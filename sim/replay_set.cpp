#include "aimppi/sim/replay_set.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

#include "aimppi/sim/metrics.hpp"

namespace aimppi::sim {

Status ScoreSetOptions::validate() const {
  if (!(delay >= 0.0 && delay <= 10.0)) {
    return Status::format(StatusCode::kInvalidOption, "score set: delay = %g s: must be in [0, 10]",
                          delay);
  }
  if (token_steps < 1 || token_steps > 50) {
    return Status::format(StatusCode::kInvalidOption,
                          "score set: token_steps = %d: must be in [1, 50]", token_steps);
  }
  if (!(post_collision_time >= 0.0 && post_collision_time <= 10.0)) {
    return Status::format(StatusCode::kInvalidOption,
                          "score set: post_collision_time = %g s: must be in [0, 10]",
                          post_collision_time);
  }
  return Status::ok();
}

std::string ScoreSituation::to_json() const {
  auto plan = [](const PlanTruth& p) {
    return nlohmann::json{{"went_first", p.outcome.went_first},
                          {"collision", p.outcome.collision},
                          {"task_done", p.outcome.task_done},
                          {"task_step", p.task_step}};
  };
  const nlohmann::json j = {{"scenario", scenario},
                            {"seed", seed},
                            {"cue_step", cue_step},
                            {"step", step},
                            {"agent_id", agent_id},
                            {"agent_index", agent_index},
                            {"coop", coop},
                            {"threshold", threshold},
                            {"judge_lane", judge_lane},
                            {"judge_s_agent", judge_s_agent},
                            {"agent_length", agent_length},
                            {"assertive", plan(assertive)},
                            {"passive", plan(passive)}};
  return j.dump();
}

namespace {

Status replay_plan(const Situation& s, PolicyKind plan, std::int32_t agent,
                   const ScoreSetOptions& o, PlanTruth* out, EpisodeLog* log_out) {
  RunOptions run;
  run.post_collision_time = o.post_collision_time;
  EpisodeLog log;
  if (Status st = replay(s, plan, agent, -1.0, &out->outcome, &log, run); !st) return st;
  out->task_step = log.task_step;
  if (log_out != nullptr) *log_out = std::move(log);
  return Status::ok();
}

}  // namespace

Status make_score_situation(const ScenarioConfig& config, const ScoreSetOptions& o,
                            ScoreSituation* out, EpisodeLog* assertive_log,
                            EpisodeLog* passive_log) {
  if (Status st = o.validate(); !st) return st;
  Situation s;
  EpisodeLog probe_log;
  const PolicyOptions probe = default_policy_options(PolicyKind::kProbe);
  if (Status st = find_cue_situation(config, PolicyKind::kProbe, probe, &s, &probe_log); !st) {
    return st;
  }
  ScoreSituation r;
  r.scenario = std::string(to_string(config.kind));
  r.seed = config.seed;
  r.cue_step = s.step;
  const int delay_steps = static_cast<int>(std::lround(o.delay / probe_log.dt));
  r.step = (s.step + delay_steps + o.token_steps - 1) / o.token_steps * o.token_steps;
  // The situation must be one the probe really reached: before the end of its
  // episode, its task and any collision.
  const int last = probe_log.num_steps - 1;
  const int done = probe_log.task_step < 0 ? last : probe_log.task_step;
  const int hit = probe_log.collision_step < 0 ? last : probe_log.collision_step;
  if (r.step >= std::min(done, hit)) {
    return Status::format(StatusCode::kInvalidInput,
                          "score set: the probe's episode reached step %d (%s) before the "
                          "situation's step %d",
                          std::min(done, hit),
                          hit <= done && probe_log.collision_step >= 0 ? "collision"
                          : probe_log.task_step >= 0                   ? "task done"
                                                                       : "end",
                          r.step);
  }
  s.step = r.step;
  Status st;
  r.agent_id = replay_target(s, PolicyKind::kOverconfident, &st);
  if (!st) return st;
  if (r.agent_id < 0) return Status(StatusCode::kInvalidInput, "score set: no target agent");

  Scenario sc;
  if (st = build_scenario(config, &sc); !st) return st;
  for (std::size_t i = 0; i < sc.agents.size(); ++i) {
    if (sc.agents[i].id != r.agent_id) continue;
    r.agent_index = static_cast<int>(i);
    r.coop = sc.agents[i].params.cooperativeness;
    r.threshold = sc.agents[i].params.response_threshold;
    r.agent_length = sc.agents[i].params.length;
    r.judge_s_agent = sc.agents[i].conflict.s_agent;
  }
  if (r.agent_index < 0) {
    return Status::format(StatusCode::kInvalidInput, "score set: agent %d is not in the scene",
                          r.agent_id);
  }
  r.judge_lane = sc.task == TaskKind::kTurn ? sc.conflict_lane : sc.target_lane;
  if (st = replay_plan(s, PolicyKind::kOverconfident, r.agent_id, o, &r.assertive, assertive_log);
      !st) {
    return st;
  }
  if (st = replay_plan(s, PolicyKind::kWait, r.agent_id, o, &r.passive, passive_log); !st) {
    return st;
  }
  *out = r;
  return Status::ok();
}

}  // namespace aimppi::sim
