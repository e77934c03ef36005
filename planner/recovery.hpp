// Recovery from a stop off the path's heading (MppiOptions::recovery_*).
//
// Stopped at an angle to its path (after braking and swerving for a car, say),
// the ego sits in a local minimum of the path-tracking cost: any small
// forward motion first takes it farther from the path, and perturbations of
// a warm start at rest (noise_accel_std per step) never reach a sequence
// that drives on and steers back. A share of the samples is then drawn
// around the controls of a path-following feedback law instead: pure-pursuit
// steering with a proportional speed law, rolled out on the kinematic
// bicycle. The sampled cost (tracking and risk) still decides.
//
// Everything here works in the cycle's ego-centred frame (planner/route.hpp)
// and allocates nothing.
#pragma once

#include "aimppi/dynamics.hpp"
#include "aimppi/types.hpp"
#include "kernels/kernels.hpp"

namespace aimppi::detail {

// Projection of a point onto the path: the nearest point of any segment.
struct PathProjection {
  double s = 0.0;             // m, arc length of the nearest point
  double distance = 0.0;      // m, to the nearest point
  double ux = 1.0, uy = 0.0;  // the segment's unit direction there
};
PathProjection project_on_path(const kernels::PathView& path, double x, double y);

// The point at arc length s, the path continued straight past both ends.
Point2 path_point_at(const kernels::PathView& path, double s);

// Heading error (rad, in [0, pi]) of `state` against the path's direction
// at its projection.
double heading_error(const kernels::PathView& path, const EgoState& state);

// Controls (steps values each) of the feedback law from `start`: steering
// towards the path point one lookahead ahead of the projection (lookahead
// max(2 wheelbases, 1 s of travel)), the steering rate closing the steering
// error in 0.3 s; acceleration closing the speed error to target_speed in
// 1 s. Every control is within the vehicle's limits.
void pursuit_controls(const kernels::PathView& path, const VehicleParams& vehicle, double dt,
                      const EgoState& start, double target_speed, int steps, float* accel,
                      float* steering_rate);

}  // namespace aimppi::detail
