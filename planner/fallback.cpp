#include "planner/fallback.hpp"

#include <algorithm>
#include <cmath>

#include "aimppi/dynamics.hpp"

namespace aimppi::detail {

void make_fallback_plan(const VehicleParams& vehicle, const FallbackOptions& fallback, double dt,
                        const EgoState& ego, const Status& why, Plan& plan) {
  const double decel = std::min(fallback.decel, vehicle.max_decel);
  EgoState s = ego;
  auto clean = [](double v) { return std::isfinite(v) ? v : 0.0; };
  s.x = clean(s.x);
  s.y = clean(s.y);
  s.heading = clean(s.heading);
  s.speed = std::max(0.0, clean(s.speed));
  s.steering = std::clamp(clean(s.steering), -vehicle.max_steering, vehicle.max_steering);
  const std::size_t steps = plan.controls.size();
  plan.trajectory[0] = s;
  for (std::size_t t = 0; t < steps; ++t) {
    Control eff;
    plan.trajectory[t + 1] = step_bicycle(vehicle, plan.trajectory[t], {-decel, 0.0}, dt, &eff);
    plan.controls[t] = eff;
  }
  plan.status = why;
  plan.fallback = true;
  plan.degraded = false;
  plan.diagnostics.intent_count = 0;
  plan.diagnostics.overlapping_agents = 0;
  plan.diagnostics.ranges_checked = false;  // no scene was checked
  plan.diagnostics.ood_agents = 0;
  plan.diagnostics.ood_reasons = 0;
  plan.diagnostics.out_of_distribution = false;
  plan.diagnostics.chosen = {};
  plan.diagnostics.min_cost = plan.diagnostics.mean_cost = 0.0;
  plan.diagnostics.effective_sample_size = 0.0;
  plan.diagnostics.recovery_samples = 0;
}

}  // namespace aimppi::detail
