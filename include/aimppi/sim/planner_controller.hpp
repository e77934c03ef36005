// Drives the ego with aimppi::Planner: each step builds an aimppi::Scene
// (ego state, agent tracks with the last 2 s at 0.1 s, the map's lanes, the
// route = the ego's target path, the target speed) and applies the plan's
// first control.
//
// Reported channels: fallback (0/1), min_cost, mean_cost, effective_sample_size,
// cost_total, cost_risk, plan_ms, degraded (0/1), and for the interaction-
// aware methods the agent whose predicted rollouts conflict most with the
// plan (intent_agent: its id, -1 if none) with its p_yield and p_proceed, and
// risk_max, the plan's largest per-step joint collision probability;
// over_budget (0/1: the cycle ran past budget.cycle_ms); ood_agents (the
// predicted agents outside the model's training ranges, 0 when the ranges
// were not checked; docs/planner.md) and out_of_distribution (0/1: any
// reason, also a scene-level one with no agent predicted), recovery (0/1:
// samples were drawn around the path-following recovery plan,
// MppiOptions::recovery_fraction); plus the planned
// trajectory's rear-axle positions (plan_points() = horizon + 1).
//
// An optional *shadow* planner sees the same scenes but never drives; its
// intent probabilities for the same agent are reported as shadow_p_yield and
// shadow_p_proceed. With a baseline-1 shadow (the predictor not conditioned on
// the ego) this puts the ego-conditioned and the unconditioned model's beliefs
// side by side over one closed-loop run.
// Thread-safety: as aimppi::Planner (one episode at a time).
#pragma once

#include <memory>
#include <vector>

#include "aimppi/options.hpp"
#include "aimppi/planner.hpp"
#include "aimppi/sim/controller.hpp"

namespace aimppi::sim {

class PlannerController final : public EgoController {
 public:
  // options.vehicle is replaced by the scenario's vehicle at reset() so that
  // the planner's model is the simulated ego; options.mppi.seed is mixed with
  // the episode seed.
  explicit PlannerController(const PlannerOptions& options = PlannerOptions());
  // With a shadow planner (see above); shadow.vehicle and seed as for options.
  PlannerController(const PlannerOptions& options, const PlannerOptions& shadow);
  ~PlannerController() override;

  std::string name() const override { return "planner"; }
  std::vector<std::string> report_channels() const override;
  int plan_points() const override;
  Status reset(const EgoTask& task, std::uint64_t seed) override;
  Status act(const Observation& obs, Control* control, ControllerReport* report) override;
  std::string describe_json() const override;

 private:
  PlannerOptions options_;
  std::unique_ptr<Planner> planner_;
  bool has_shadow_ = false;
  PlannerOptions shadow_options_;
  std::unique_ptr<Planner> shadow_;
  EgoTask task_;
  Scene scene_;
  std::vector<AgentTrack> barrier_tracks_;  // the task's barriers as standing vehicles
  bool has_ego_ = false;
};

}  // namespace aimppi::sim
