#include "aimppi/sim/planner_controller.hpp"

#include <algorithm>
#include <sstream>

#include "aimppi/sim/agent.hpp"
#include "aimppi/sim/random.hpp"

namespace aimppi::sim {

PlannerController::PlannerController(const PlannerOptions& options) : options_(options) {}
PlannerController::PlannerController(const PlannerOptions& options, const PlannerOptions& shadow)
    : options_(options), has_shadow_(true), shadow_options_(shadow) {}
PlannerController::~PlannerController() = default;

std::vector<std::string> PlannerController::report_channels() const {
  std::vector<std::string> names = {"fallback",
                                    "min_cost",
                                    "mean_cost",
                                    "effective_sample_size",
                                    "cost_total",
                                    "cost_risk",
                                    "plan_ms",
                                    "degraded",
                                    "intent_agent",
                                    "p_yield",
                                    "p_proceed",
                                    "risk_max",
                                    "over_budget",
                                    "ood_agents",
                                    "out_of_distribution",
                                    "recovery"};
  if (has_shadow_) {
    names.emplace_back("shadow_p_yield");
    names.emplace_back("shadow_p_proceed");
  }
  return names;
}

int PlannerController::plan_points() const {
  return options_.mppi.steps + 1;
}

Status PlannerController::reset(const EgoTask& task, std::uint64_t seed) {
  task_ = task;
  PlannerOptions opt = options_;
  opt.vehicle = task.vehicle;
  opt.mppi.seed = mix_seed(options_.mppi.seed, seed);
  // A new planner per episode: its warm start and cycle counter (hence its
  // random streams) start afresh, which keeps episodes reproducible.
  planner_ = std::make_unique<Planner>(opt);
  if (!planner_->setup_status()) return planner_->setup_status();
  if (has_shadow_) {
    PlannerOptions sh = shadow_options_;
    sh.vehicle = task.vehicle;
    sh.mppi.seed = mix_seed(shadow_options_.mppi.seed ^ 0x5ad0u, seed);
    shadow_ = std::make_unique<Planner>(sh);
    if (!shadow_->setup_status()) return shadow_->setup_status();
  }
  // The scene has no static obstacles of its own: the end of a lane (a
  // barrier) is given to the planner as a vehicle standing still, which the
  // predictor keeps standing and the risk cost avoids. Built once here.
  barrier_tracks_.clear();
  for (std::size_t b = 0; b < task.barriers.size(); ++b) {
    const Box& box = task.barriers[b];
    AgentTrack t;
    t.id = kBarrierId0 - static_cast<std::int32_t>(b);
    t.type = AgentType::kStatic;
    t.length = box.length;
    t.width = box.width;
    t.history.assign(21, AgentPose{box.x, box.y, box.heading, 0.0});
    barrier_tracks_.push_back(std::move(t));
  }
  scene_ = Scene{};
  has_ego_ = false;
  scene_.map = task.map;
  scene_.route.path = task.route.points();
  scene_.route.target_speed = task.target_speed;
  return Status::ok();
}

Status PlannerController::act(const Observation& obs, Control* control, ControllerReport* report) {
  scene_.time = obs.time;
  if (has_ego_) {
    // The ego's own past at 0.1 s feeds the predictor's history (1 s).
    scene_.ego_history.push_back(scene_.ego);
    if (scene_.ego_history.size() > 10) scene_.ego_history.erase(scene_.ego_history.begin());
  }
  scene_.ego = obs.ego;
  has_ego_ = true;
  scene_.agents.clear();
  if (obs.agents != nullptr) scene_.agents = *obs.agents;
  scene_.agents.insert(scene_.agents.end(), barrier_tracks_.begin(), barrier_tracks_.end());
  const Plan& plan = planner_->plan(scene_);
  // A fallback plan is still a safe control (it brakes); only a plan without
  // controls is an error.
  if (plan.controls.empty()) {
    return Status::format(StatusCode::kInternal, "planner returned no controls: %s",
                          std::string(plan.status.message()).c_str());
  }
  *control = plan.controls.front();
  const auto& d = plan.diagnostics;
  // The most interacting agent: the one whose rollouts conflict most.
  int focus = -1;
  double best = 0.0;
  for (int a = 0; a < d.intent_count; ++a) {
    const double c = d.intents[a].p_yield + d.intents[a].p_proceed;
    if (c > best) {
      best = c;
      focus = a;
    }
  }
  double risk_max = 0.0;
  for (double p : d.collision_profile) risk_max = std::max(risk_max, p);
  report->values = {plan.fallback ? 1.0 : 0.0,
                    d.min_cost,
                    d.mean_cost,
                    d.effective_sample_size,
                    d.chosen.total(),
                    d.chosen.risk,
                    d.times.total_ms,
                    plan.degraded ? 1.0 : 0.0,
                    focus >= 0 ? static_cast<double>(d.intents[focus].id) : -1.0,
                    focus >= 0 ? d.intents[focus].p_yield : 0.0,
                    focus >= 0 ? d.intents[focus].p_proceed : 0.0,
                    risk_max,
                    plan.over_budget ? 1.0 : 0.0,
                    static_cast<double>(d.ood_agents),
                    d.out_of_distribution ? 1.0 : 0.0,
                    d.recovery_samples > 0 ? 1.0 : 0.0};
  if (has_shadow_) {
    // The shadow plans on the same scene; only its beliefs are kept.
    const Plan& sp = shadow_->plan(scene_);
    double sy = 0.0, sp_proceed = 0.0;
    if (focus >= 0) {
      for (int a = 0; a < sp.diagnostics.intent_count; ++a) {
        if (sp.diagnostics.intents[a].id == d.intents[focus].id) {
          sy = sp.diagnostics.intents[a].p_yield;
          sp_proceed = sp.diagnostics.intents[a].p_proceed;
        }
      }
    }
    report->values.push_back(sy);
    report->values.push_back(sp_proceed);
  }
  report->plan.clear();
  for (const auto& s : plan.trajectory) report->plan.push_back({s.x, s.y});
  return Status::ok();
}

std::string PlannerController::describe_json() const {
  std::ostringstream j;
  j << "{\"policy\":\"planner\",\"method\":\"" << to_string(options_.method)
    << "\",\"samples\":" << options_.mppi.samples << ",\"steps\":" << options_.mppi.steps
    << ",\"seed\":" << options_.mppi.seed << "}";
  return j.str();
}

}  // namespace aimppi::sim
