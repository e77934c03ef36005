// The planner's output: controls, the ego trajectory they produce, the
// status of the cycle and diagnostics. All vectors are sized at setup; a
// cycle only overwrites them.
#pragma once

#include <cstdint>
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

// Wall time per stage of the last cycle, in milliseconds.
struct StageTimes {
  double prepare_ms = 0.0;
  double rollout_ms = 0.0;  // perturb, rollout and cost of all samples
  double update_ms = 0.0;   // weights, weighted sum, shift, plan trajectory
  double total_ms = 0.0;
};

struct Diagnostics {
  std::uint64_t cycle = 0;  // cycles run since construction or reset
  double min_cost = 0.0;    // rho = min_i S(i)
  double mean_cost = 0.0;
  double effective_sample_size = 0.0;  // 1 / sum w_i^2, in [1, M]
  double temperature = 0.0;            // beta used by the update
  CostBreakdown chosen;                // cost of the returned plan
  StageTimes times;
};

struct Plan {
  Status status;                     // ok, or what went wrong (then fallback = true)
  bool fallback = false;             // true: a safe braking plan, not an optimised one
  std::vector<Control> controls;     // T controls, controls[0] is to be applied now
  std::vector<EgoState> trajectory;  // T + 1 states, trajectory[0] = measured state
  Diagnostics diagnostics;
};

}  // namespace aimppi
