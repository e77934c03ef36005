// Checks and normalisations of a Scene's values that the planner applies
// before any float conversion: angle wrapping, agent id uniqueness and the
// ego/agent box overlap test. Pure functions, no allocation (the caller owns
// any scratch), safe from any thread.
#pragma once

#include <cstdint>
#include <vector>

#include "aimppi/dynamics.hpp"
#include "aimppi/status.hpp"
#include "aimppi/types.hpp"

namespace aimppi::detail {

// The angle in [-pi, pi] equal to `a` modulo 2 pi, computed in double
// (std::remainder is exact), so that a finite heading of any size casts to
// the float the kernels use without losing its fractional turn.
double wrap_angle(double a);

// kInvalidInput naming the first two agents that share an id (intents and
// diagnostics are reported per id). `ids` is scratch, its capacity reserved
// by the caller (no allocation when scene.agents fits it).
Status check_unique_ids(const std::vector<AgentTrack>& agents, std::vector<std::int32_t>& ids);

// True when the ego's box (rear-axle state, vehicle geometry) and the
// agent's box at its current pose overlap (separating-axis test on the two
// oriented rectangles; touching edges do not count).
bool boxes_overlap(const VehicleParams& vehicle, const EgoState& ego, const AgentTrack& agent);

}  // namespace aimppi::detail
