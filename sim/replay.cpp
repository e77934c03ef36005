#include "aimppi/sim/replay.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "aimppi/sim/metrics.hpp"

namespace aimppi::sim {

namespace {

class SwitchController final : public EgoController {
 public:
  SwitchController(std::unique_ptr<EgoController> first, std::unique_ptr<EgoController> second,
                   int switch_step)
      : first_(std::move(first)), second_(std::move(second)), switch_step_(switch_step) {}

  std::string name() const override { return first_->name() + ">" + second_->name(); }
  std::vector<std::string> report_channels() const override { return first_->report_channels(); }
  int plan_points() const override { return first_->plan_points(); }
  Status reset(const EgoTask& task, std::uint64_t seed) override {
    if (first_->report_channels() != second_->report_channels() ||
        first_->plan_points() != second_->plan_points()) {
      return Status(StatusCode::kInvalidInput,
                    "switch controller: the two controllers report different channels");
    }
    if (Status s = first_->reset(task, seed); !s) return s;
    return second_->reset(task, seed);
  }
  Status act(const Observation& obs, Control* control, ControllerReport* report) override {
    return (obs.step < switch_step_ ? first_ : second_)->act(obs, control, report);
  }
  std::string describe_json() const override {
    return "{\"first\":" + first_->describe_json() + ",\"second\":" + second_->describe_json() +
           ",\"switch_step\":" + std::to_string(switch_step_) + "}";
  }

 private:
  std::unique_ptr<EgoController> first_, second_;
  int switch_step_;
};

int channel_index(const EpisodeLog& log, const char* name) {
  const auto it = std::find(log.report_channels.begin(), log.report_channels.end(), name);
  return it == log.report_channels.end() ? -1 : static_cast<int>(it - log.report_channels.begin());
}

}  // namespace

std::unique_ptr<EgoController> make_switch_controller(std::unique_ptr<EgoController> first,
                                                      std::unique_ptr<EgoController> second,
                                                      int switch_step) {
  return std::make_unique<SwitchController>(std::move(first), std::move(second), switch_step);
}

Status situation_from_log(const ScenarioConfig& config, PolicyKind policy,
                          const PolicyOptions& options, const EpisodeLog& log, Situation* out) {
  const int target_channel = channel_index(log, "target_id");
  int k0 = -1;
  for (int k = 0; k + 1 < log.num_steps && k0 < 0; ++k) {
    for (int i = 0; i < log.num_agents; ++i) {
      if (log.agent_cue[static_cast<std::size_t>(k) * log.num_agents + i]) k0 = k;
    }
  }
  if (k0 < 0) return Status(StatusCode::kInvalidInput, "situation: the ego never gave a cue");
  const double target =
      target_channel < 0 ? -1.0
                         : log.reports[static_cast<std::size_t>(k0) * log.report_channels.size() +
                                       static_cast<std::size_t>(target_channel)];
  if (!(target >= 0.0)) {
    return Status::format(StatusCode::kInvalidInput,
                          "situation: no target at the first cue (t = %.1f s)", k0 * log.dt);
  }
  Situation s;
  s.config = config;
  s.policy = policy;
  s.options = options;
  s.step = k0;
  s.target = static_cast<std::int32_t>(target);
  *out = s;
  return Status::ok();
}

Status find_cue_situation(const ScenarioConfig& config, PolicyKind policy,
                          const PolicyOptions& options, Situation* out, EpisodeLog* log_out) {
  Scenario sc;
  if (Status s = build_scenario(config, &sc); !s) return s;
  auto controller = make_policy(policy, options);
  EpisodeLog log;
  if (Status s = run_episode(sc, *controller, RunOptions(), config.seed, &log); !s) return s;
  if (Status s = situation_from_log(config, policy, options, log, out); !s) return s;
  if (log_out != nullptr) *log_out = std::move(log);
  return Status::ok();
}

Status replay(const Situation& s, PolicyKind plan, std::int32_t agent_id, double coop,
              ReplayOutcome* out, EpisodeLog* log_out, const RunOptions& run) {
  if (!run.coop_overrides.empty()) {
    return Status(StatusCode::kInvalidOption, "replay: run options carry coop_overrides");
  }
  Scenario sc;
  if (Status st = build_scenario(s.config, &sc); !st) return st;
  auto controller = make_switch_controller(make_policy(s.policy, s.options),
                                           make_policy(plan, default_policy_options(plan)), s.step);
  RunOptions ro = run;
  if (coop >= 0.0) ro.coop_overrides.push_back({agent_id, s.step, coop});
  EpisodeLog log;
  if (Status st = run_episode(sc, *controller, ro, s.config.seed, &log); !st) return st;
  if (s.step + 1 >= log.num_steps) {
    return Status::format(StatusCode::kInvalidInput,
                          "replay: the situation's step %d is not before the episode's end (%d "
                          "states)",
                          s.step, log.num_steps);
  }
  const Metrics m = compute_metrics(sc, log);
  out->went_first = went_first(sc, log, agent_id);
  out->collision = m.collision;
  out->task_done = m.task_done;
  out->contested_agent = m.contested_agent;
  if (log_out != nullptr) *log_out = std::move(log);
  return Status::ok();
}

std::int32_t replay_target(const Situation& s, PolicyKind plan, Status* status) {
  ReplayOutcome first;
  const Status st = replay(s, plan, -1, -1.0, &first);
  if (status != nullptr) *status = st;
  if (!st) return -1;
  return first.contested_agent >= 0 ? first.contested_agent : s.target;
}

}  // namespace aimppi::sim
