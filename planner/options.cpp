#include "aimppi/options.hpp"

#include <cmath>
#include <iterator>
#include <span>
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

namespace {
// The methods' names, in enum order: the one list (the option table's
// choices, --method, --methods and the records all use it).
constexpr const char* kMethodNames[] = {"tracking", "ours", "b1", "b2", "b3", "b4"};
// Long names parse_method() also accepts, in enum order from kPredictThenPlan.
constexpr const char* kMethodAliases[] = {"predict-then-plan", "receding-horizon", "unimodal",
                                          "passive"};
}  // namespace

std::span<const char* const> method_names() {
  return kMethodNames;
}

std::string_view to_string(Method method) {
  const auto i = static_cast<std::size_t>(method);
  return i < std::size(kMethodNames) ? kMethodNames[i] : "unknown";
}

bool parse_method(std::string_view name, Method* out) {
  for (std::size_t i = 0; i < std::size(kMethodNames); ++i) {
    if (name == kMethodNames[i]) {
      *out = static_cast<Method>(i);
      return true;
    }
  }
  for (std::size_t i = 0; i < std::size(kMethodAliases); ++i) {
    if (name == kMethodAliases[i]) {
      *out = static_cast<Method>(i + static_cast<std::size_t>(Method::kPredictThenPlan));
      return true;
    }
  }
  return false;
}

std::string method_list() {
  std::string out;
  for (std::size_t i = 0; i < std::size(kMethodNames); ++i) {
    if (i > 0) out += i + 1 == std::size(kMethodNames) ? " or " : ", ";
    out += kMethodNames[i];
  }
  return out;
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
