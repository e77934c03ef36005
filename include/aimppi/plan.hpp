// The planner's output: controls, the ego trajectory they produce, the
// status of the cycle and diagnostics. All vectors are sized at setup; a
// cycle only overwrites them.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "aimppi/status.hpp"
#include "aimppi/types.hpp"

namespace aimppi {

// Cost of the chosen (weighted-average) control sequence, split by term.
struct CostBreakdown {
  double tracking = 0.0;  // lateral and heading terms
  double speed = 0.0;
  double effort = 0.0;  // control magnitude and rate terms
  double terminal = 0.0;
  double risk = 0.0;
  double total() const { return tracking + speed + effort + terminal + risk; }
};

// Wall time per stage of the last cycle, in milliseconds. Stages that run
// concurrently in the flow graph (prediction of one cluster beside the risk
// of another) are timed from the first start to the last end.
struct StageTimes {
  double prepare_ms = 0.0;  // scene checks, route, agent and map encoding
  double rollout_ms = 0.0;  // perturb, rollout and tracking cost of all samples
  double encode_ms = 0.0;   // the predictor's shared pass (map, history), beside the rollout
  double cluster_ms = 0.0;  // k-means, the ego plans and their forced tokens
  double predict_ms = 0.0;  // predictor rollouts of every cluster
  double risk_ms = 0.0;     // mixture weights and collision risk
  double update_ms = 0.0;   // weights, weighted sum, shift, plan trajectory
  double total_ms = 0.0;
  // The stages above are spans (first start to last end of their tasks), so
  // stages that overlap in the flow graph both count the shared time. The
  // work of the two largest is also given as thread-ms summed over their
  // tasks, which does not depend on the overlap.
  double predict_work_ms = 0.0;
  double risk_work_ms = 0.0;
};

// What the predictor expects of one interacting agent under the chosen plan:
// the mixture weight (at the horizon) of its rollouts in which it passes the
// point where its path meets the ego's after the ego (yields), before the ego
// (proceeds), or where the paths never come within reach (no conflict).
struct AgentIntent {
  std::int32_t id = 0;
  double p_yield = 0.0;
  double p_proceed = 0.0;
  double p_no_conflict = 0.0;
  std::uint32_t ood = 0;  // why the agent is outside the training ranges: kOod* bits, 0 = inside
};

// Reasons a scene is outside the predictor's training ranges (the model
// file's "training_ranges"; docs/planner.md, "Outside the training ranges").
// Per agent: its current speed (history.back().speed) outside the agents'
// speed range; its distance to the ego (rear axle to box centre) beyond the
// largest seen; another agent of the scene nearer to it than the smallest
// gap seen. Per scene, set on every predicted agent: the ego's speed outside
// its range; more agents within the model's agent_radius than ever seen.
// Tracks of type AgentType::kStatic are neither checked nor counted.
inline constexpr std::uint32_t kOodAgentSpeed = 1;
inline constexpr std::uint32_t kOodAgentDistance = 2;
inline constexpr std::uint32_t kOodAgentGap = 4;
inline constexpr std::uint32_t kOodEgoSpeed = 8;
inline constexpr std::uint32_t kOodAgentCount = 16;

struct Diagnostics {
  std::uint64_t cycle = 0;  // cycles run since construction or reset
  double min_cost = 0.0;    // rho = min_i S(i)
  double mean_cost = 0.0;
  double effective_sample_size = 0.0;  // 1 / sum w_i^2, in [1, M]
  double temperature = 0.0;            // beta used by the update
  CostBreakdown chosen;                // cost of the returned plan
  StageTimes times;
  // Samples drawn around the path-following recovery plan this cycle: the
  // ego was stopped off its path's heading (MppiOptions::recovery_*); 0 else.
  int recovery_samples = 0;
  // Interaction-aware methods only (sized at setup; `intent_count` valid):
  int clusters = 0;  // clusters predicted this cycle
  // Samples per predicted group (sized prediction.clusters; entries past
  // `clusters` are 0; the single-group baselines put every sample in group 0).
  std::vector<int> cluster_sizes;
  // Agents of the scene whose box overlaps the ego's at the measured state:
  // a contact now, which no plan can undo (its collision probability is 1).
  // The plan is still optimised (status ok); callers should treat > 0 as an
  // emergency. Interaction-aware methods only (tracking ignores agents).
  int overlapping_agents = 0;
  int intent_count = 0;
  std::vector<AgentIntent> intents;  // per predicted agent, nearest first
  // The scene against the model's training ranges (interaction-aware
  // methods with prediction.check_ranges and a model file that has them;
  // otherwise ranges_checked is false and nothing is flagged). A flag, not
  // an error: the status stays ok; flagged agents' risk is widened
  // (risk.ood_sigma_scale).
  bool ranges_checked = false;
  int ood_agents = 0;                // predicted agents with a kOod* reason
  std::uint32_t ood_reasons = 0;     // OR of every agent's and the scene's reasons (the
                                     // scene's also when no agent is predicted)
  bool out_of_distribution = false;  // any reason this cycle
  // Joint collision probability of the plan's trajectory at steps 1..T
  // against the predictions of the cluster carrying the most weight.
  std::vector<double> collision_profile;
  double counted_flops = 0.0;       // predictor FLOPs of the cycle (counted)
  double counted_risk_flops = 0.0;  // risk-stage FLOPs (analytic estimator; by formula per
                                    // risk term, planner/interaction.cpp); rollout and
                                    // tracking cost (~1 % of a W-ref cycle) are not counted
};

// What became of a cycle. Separate from whether its plan can be used (as
// Ceres separates the termination type from IsSolutionUsable()): a cycle
// past its budget did not go as asked - its status is not ok - but its plan
// is the optimiser's and should be followed.
enum class PlanOutcome : std::uint8_t {
  kOptimised = 0,  // every stage ran as configured, within the budget (status ok)
  kOverBudget,     // optimised as configured, but past budget.cycle_ms
  kDegraded,       // optimised with fewer clusters than configured, to keep the budget
  kFallback,       // not optimised: the braking plan; status says why
};
// "optimised", "over_budget", "degraded", "fallback".
std::string_view to_string(PlanOutcome outcome);

struct Plan {
  // What happened: ok, or what went wrong. Then either fallback = true (a
  // safe braking plan) or, for budget_exceeded, degraded = true (optimised
  // with fewer clusters than configured) and/or over_budget = true (the
  // cycle ran past its budget).
  Status status;
  bool fallback = false;
  bool degraded = false;
  // The cycle's total time (diagnostics.times.total_ms) exceeded
  // budget.cycle_ms. The plan is still the optimised one; when nothing else
  // went wrong the status is budget_exceeded naming the time.
  bool over_budget = false;
  std::vector<Control> controls;     // T controls, controls[0] is to be applied now
  std::vector<EgoState> trajectory;  // T + 1 states, trajectory[0] = measured state
  Diagnostics diagnostics;

  // Can I use it: true when the plan is the optimiser's (ok, degraded or
  // over budget); follow it. False for a fallback: the braking plan is still
  // safe to apply (a stop within the vehicle's limits), but the planner did
  // not plan, and status names why.
  bool usable() const { return !fallback; }
  // The one outcome of the cycle, the worst that applies.
  PlanOutcome outcome() const {
    if (fallback) return PlanOutcome::kFallback;
    if (degraded) return PlanOutcome::kDegraded;
    if (over_budget) return PlanOutcome::kOverBudget;
    return PlanOutcome::kOptimised;
  }
};

}  // namespace aimppi
