#include "aimppi/options.hpp"

#include <cmath>
#include <string>

#include "aimppi/option_fields.hpp"

namespace aimppi {

// Each struct's fields are checked against the option table
// (option_fields.cpp: the bounds), then what the table cannot say.
namespace {
template <typename S>
Status check_struct(S PlannerOptions::*group, const S& value, const char* name) {
  PlannerOptions o;
  o.*group = value;
  return check_group(o, name);
}
}  // namespace

Status MppiOptions::validate() const {
  return check_struct(&PlannerOptions::mppi, *this, "mppi");
}

Status CostOptions::validate() const {
  return check_struct(&PlannerOptions::cost, *this, "cost");
}

Status ExecutionOptions::validate() const {
  if (Status s = check_struct(&PlannerOptions::execution, *this, "execution"); !s) return s;
  if (chunk_samples % 16 != 0) {
    return Status::format(StatusCode::kInvalidOption,
                          "execution.chunk_samples = %d: must be a multiple of 16", chunk_samples);
  }
  return Status::ok();
}

Status FallbackOptions::validate() const {
  return check_struct(&PlannerOptions::fallback, *this, "fallback");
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
  if (model_path.empty()) {
    return Status(StatusCode::kInvalidOption,
                  "prediction.model_path is empty: the interaction-aware methods need a model");
  }
  return check_struct(&PlannerOptions::prediction, *this, "prediction");
}

Status RiskOptions::validate() const {
  if (Status s = check_struct(&PlannerOptions::risk, *this, "risk"); !s) return s;
  // The widened sigma obeys sigma's own upper bound.
  const double sigma_max = find_option("risk.sigma")->max;
  if (sigma * ood_sigma_scale > sigma_max) {
    return Status::format(
        StatusCode::kInvalidOption,
        "risk.ood_sigma_scale = %g: risk.sigma * ood_sigma_scale = %g * %g = %g m "
        "must be <= %g m, the bound of risk.sigma",
        ood_sigma_scale, sigma, ood_sigma_scale, sigma * ood_sigma_scale, sigma_max);
  }
  return Status::ok();
}

Status BudgetOptions::validate() const {
  return check_struct(&PlannerOptions::budget, *this, "budget");
}

Status PlannerOptions::validate() const {
  Status s;
  if (!(s = vehicle.validate())) return s;
  if (!(s = mppi.validate())) return s;
  if (!(s = cost.validate())) return s;
  if (!(s = execution.validate())) return s;
  if (!(s = fallback.validate())) return s;
  if (Status m = check_group(*this, ""); !m) return m;  // the method
  if (method == Method::kTrackingOnly) return Status::ok();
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
