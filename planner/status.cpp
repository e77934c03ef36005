#include "aimppi/status.hpp"

#include "aimppi/plan.hpp"

namespace aimppi {

std::string_view to_string(PlanOutcome outcome) {
  switch (outcome) {
    case PlanOutcome::kOptimised:
      return "optimised";
    case PlanOutcome::kOverBudget:
      return "over_budget";
    case PlanOutcome::kDegraded:
      return "degraded";
    case PlanOutcome::kFallback:
      return "fallback";
  }
  return "unknown";
}

std::string_view to_string(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return "ok";
    case StatusCode::kInvalidOption:
      return "invalid_option";
    case StatusCode::kInvalidInput:
      return "invalid_input";
    case StatusCode::kEmptyInput:
      return "empty_input";
    case StatusCode::kOversizedInput:
      return "oversized_input";
    case StatusCode::kModelError:
      return "model_error";
    case StatusCode::kIoError:
      return "io_error";
    case StatusCode::kBudgetExceeded:
      return "budget_exceeded";
    case StatusCode::kInternal:
      return "internal";
    case StatusCode::kBusy:
      return "busy";
  }
  return "unknown";
}

}  // namespace aimppi
