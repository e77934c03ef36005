#include "aimppi/sim/planner_controller.hpp"

#include <sstream>

#include "aimppi/sim/random.hpp"

namespace aimppi::sim {

PlannerController::PlannerController(const PlannerOptions& options) : options_(options) {}
PlannerController::~PlannerController() = default;

std::vector<std::string> PlannerController::report_channels() const {
  return {"fallback",   "min_cost",  "mean_cost", "effective_sample_size",
          "cost_total", "cost_risk", "plan_ms"};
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
  scene_ = Scene{};
  scene_.map = task.map;
  scene_.route.path = task.route.points();
  scene_.route.target_speed = task.target_speed;
  return Status::ok();
}

Status PlannerController::act(const Observation& obs, Control* control, ControllerReport* report) {
  scene_.time = obs.time;
  scene_.ego = obs.ego;
  scene_.agents.clear();
  if (obs.agents != nullptr) scene_.agents = *obs.agents;
  const Plan& plan = planner_->plan(scene_);
  // A fallback plan is still a safe control (it brakes); only a plan without
  // controls is an error.
  if (plan.controls.empty()) {
    return Status::format(StatusCode::kInternal, "planner returned no controls: %s",
                          std::string(plan.status.message()).c_str());
  }
  *control = plan.controls.front();
  const auto& d = plan.diagnostics;
  report->values = {plan.fallback ? 1.0 : 0.0, d.min_cost,       d.mean_cost,
                    d.effective_sample_size,   d.chosen.total(), d.chosen.risk,
                    d.times.total_ms};
  report->plan.clear();
  for (const auto& s : plan.trajectory) report->plan.push_back({s.x, s.y});
  return Status::ok();
}

std::string PlannerController::describe_json() const {
  std::ostringstream j;
  j << "{\"policy\":\"planner\",\"samples\":" << options_.mppi.samples
    << ",\"steps\":" << options_.mppi.steps << ",\"seed\":" << options_.mppi.seed << "}";
  return j.str();
}

}  // namespace aimppi::sim
