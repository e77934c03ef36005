// The safe plan returned whenever the planner cannot optimise: brake at the
// fallback deceleration (never beyond the vehicle's limit) with the steering
// held, until stopped.
#pragma once

#include "aimppi/options.hpp"
#include "aimppi/plan.hpp"

namespace aimppi::detail {

// Fills plan.controls and plan.trajectory (already sized to steps and
// steps + 1) and flags the plan. A non-finite ego state cannot be rolled out:
// the trajectory then holds the state with every non-finite field set to 0
// (position unknown), and the controls still brake.
void make_fallback_plan(const VehicleParams& vehicle, const FallbackOptions& fallback, double dt,
                        const EgoState& ego, const Status& why, Plan& plan);

}  // namespace aimppi::detail
