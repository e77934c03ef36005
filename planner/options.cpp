#include "aimppi/options.hpp"

#include "planner/validate.hpp"

namespace aimppi {

using detail::check_nonnegative;
using detail::check_range;

Status MppiOptions::validate() const {
  Status s;
  if (!(s = check_range("mppi.samples", samples, 1, 65536))) return s;
  if (!(s = check_range("mppi.steps", steps, 1, 400))) return s;
  if (!(s = check_range("mppi.dt", dt, 1e-3, 1.0))) return s;
  if (!(s = check_range("mppi.noise_accel_std", noise_accel_std, 0.0, 20.0))) return s;
  if (!(s = check_range("mppi.noise_steering_rate_std", noise_steering_rate_std, 0.0, 10.0)))
    return s;
  if (!(s = check_range("mppi.temperature", temperature, 1e-6, 1e9))) return s;
  if (!(s = check_range("mppi.target_ess_fraction", target_ess_fraction, 0.0, 1.0))) return s;
  return Status::ok();
}

Status CostOptions::validate() const {
  const struct {
    const char* name;
    double value;
  } weights[] = {{"cost.w_lateral", w_lateral},
                 {"cost.w_heading", w_heading},
                 {"cost.w_speed", w_speed},
                 {"cost.w_accel", w_accel},
                 {"cost.w_steering_rate", w_steering_rate},
                 {"cost.w_steering", w_steering},
                 {"cost.w_accel_change", w_accel_change},
                 {"cost.w_steering_rate_change", w_steering_rate_change},
                 {"cost.w_terminal_lateral", w_terminal_lateral},
                 {"cost.w_terminal_heading", w_terminal_heading},
                 {"cost.w_terminal_speed", w_terminal_speed}};
  for (const auto& w : weights) {
    if (Status s = check_nonnegative(w.name, w.value); !s) return s;
  }
  return check_range("cost.path_resolution", path_resolution, 0.05, 10.0);
}

Status ExecutionOptions::validate() const {
  Status s;
  if (!(s = check_range("execution.threads", threads, 0, 1024))) return s;
  if (!(s = check_range("execution.chunk_samples", chunk_samples, 16, 65536))) return s;
  if (chunk_samples % 16 != 0) {
    return Status::format(StatusCode::kInvalidOption,
                          "execution.chunk_samples = %d: must be a multiple of 16", chunk_samples);
  }
  return check_range("execution.max_route_points", max_route_points, 16, 1 << 20);
}

Status FallbackOptions::validate() const {
  return check_range("fallback.decel", decel, 0.1, 20.0);
}

Status PlannerOptions::validate() const {
  Status s;
  if (!(s = vehicle.validate())) return s;
  if (!(s = mppi.validate())) return s;
  if (!(s = cost.validate())) return s;
  if (!(s = execution.validate())) return s;
  return fallback.validate();
}

}  // namespace aimppi
