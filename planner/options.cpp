#include "aimppi/options.hpp"

#include <cmath>
#include <string>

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
  if (!(s = check_range("mppi.ood_stop_fraction", ood_stop_fraction, 0.0, 0.5))) return s;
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

std::string_view to_string(Method method) {
  switch (method) {
    case Method::kTrackingOnly:
      return "tracking";
    case Method::kOurs:
      return "ours";
    case Method::kPredictThenPlan:
      return "b1";
    case Method::kRecedingHorizon:
      return "b2";
    case Method::kUnimodal:
      return "b3";
    case Method::kPassive:
      return "b4";
  }
  return "unknown";
}

bool parse_method(std::string_view name, Method* out) {
  const struct {
    const char* name;
    Method method;
  } names[] = {{"tracking", Method::kTrackingOnly},
               {"ours", Method::kOurs},
               {"b1", Method::kPredictThenPlan},
               {"predict-then-plan", Method::kPredictThenPlan},
               {"b2", Method::kRecedingHorizon},
               {"receding-horizon", Method::kRecedingHorizon},
               {"b3", Method::kUnimodal},
               {"unimodal", Method::kUnimodal},
               {"b4", Method::kPassive},
               {"passive", Method::kPassive}};
  for (const auto& n : names) {
    if (name == n.name) {
      *out = n.method;
      return true;
    }
  }
  return false;
}

Status PredictionOptions::validate() const {
  Status s;
  if (model_path.empty()) {
    return Status(StatusCode::kInvalidOption,
                  "prediction.model_path is empty: the interaction-aware methods need a model");
  }
  if (!(s = check_range("prediction.clusters", clusters, 1, 64))) return s;
  if (!(s = check_range("prediction.rollouts", rollouts, 1, 256))) return s;
  if (!(s = check_range("prediction.max_agents", max_agents, 1, 64))) return s;
  if (!(s = check_range("prediction.agent_radius", agent_radius, 1e-3, 500.0))) return s;
  if (!(s = check_range("prediction.max_map_segments", max_map_segments, 1, 4096))) return s;
  if (!(s = check_range("prediction.map_radius", map_radius, 1e-3, 1000.0))) return s;
  if (!(s = check_range("prediction.top_k", top_k, 0, 4096))) return s;
  if (!(s = check_range("prediction.temperature", temperature, 1e-3, 100.0))) return s;
  if (!(s = check_range("prediction.kmeans_iterations", kmeans_iterations, 0, 100))) return s;
  if (precision != Precision::kFloat32 && precision != Precision::kBf16) {
    return Status(StatusCode::kInvalidOption, "prediction.precision: unknown value");
  }
  return Status::ok();
}

Status RiskOptions::validate() const {
  Status s;
  if (!(s = check_range("risk.sigma", sigma, 0.01, 20.0))) return s;
  if (!(s = check_nonnegative("risk.w_soft", w_soft))) return s;
  if (!(s = check_nonnegative("risk.w_hard", w_hard))) return s;
  if (!(s = check_range("risk.threshold", threshold, 1e-9, 1.0 - 1e-9))) return s;
  if (!(s = check_range("risk.circles", circles, 1, 4))) return s;
  if (!(s = check_range("risk.ood_sigma_scale", ood_sigma_scale, 1.0, 20.0))) return s;
  // The widened sigma obeys sigma's own upper bound.
  if (sigma * ood_sigma_scale > 20.0) {
    return Status::format(
        StatusCode::kInvalidOption,
        "risk.ood_sigma_scale = %g: risk.sigma * ood_sigma_scale = %g * %g = %g m "
        "must be <= 20 m, the bound of risk.sigma",
        ood_sigma_scale, sigma, ood_sigma_scale, sigma * ood_sigma_scale);
  }
  return check_range("risk.mc_draws", mc_draws, 16, 65536);
}

Status BudgetOptions::validate() const {
  if (cycle_ms == 0.0) return Status::ok();
  return check_range("budget.cycle_ms", cycle_ms, 1e-3, 10000.0);
}

Status PlannerOptions::validate() const {
  Status s;
  if (!(s = vehicle.validate())) return s;
  if (!(s = mppi.validate())) return s;
  if (!(s = cost.validate())) return s;
  if (!(s = execution.validate())) return s;
  if (!(s = fallback.validate())) return s;
  if (method == Method::kTrackingOnly) return Status::ok();
  if (static_cast<int>(method) > static_cast<int>(Method::kPassive)) {
    return Status::format(StatusCode::kInvalidOption, "method = %d: unknown",
                          static_cast<int>(method));
  }
  if (!(s = prediction.validate())) return s;
  // The predictor's time grid (kPredictorDt, kStepsPerToken).
  if (mppi.steps % kStepsPerToken != 0) {
    return Status::format(StatusCode::kInvalidOption,
                          "mppi.steps = %d: must be a multiple of %d (0.5 s tokens) for method %s",
                          mppi.steps, kStepsPerToken, std::string(to_string(method)).c_str());
  }
  if (std::abs(mppi.dt - kPredictorDt) > 1e-9) {
    return Status::format(StatusCode::kInvalidOption,
                          "mppi.dt = %g: the predictor works at %g s steps (method %s)", mppi.dt,
                          kPredictorDt, std::string(to_string(method)).c_str());
  }
  if (prediction.clusters > mppi.samples) {
    // Was clamped silently: say so instead (each cluster needs a sample).
    return Status::format(StatusCode::kInvalidOption,
                          "prediction.clusters = %d: must be <= mppi.samples = %d",
                          prediction.clusters, mppi.samples);
  }
  if (!(s = risk.validate())) return s;
  return budget.validate();
}

}  // namespace aimppi
