// The ego vehicle model: a kinematic bicycle referenced at the rear axle.
//
// One step of length dt (forward Euler on the state, controls held constant):
//   a   = clamp(u.accel, -max_decel, max_accel)
//   r   = clamp(u.steering_rate, -max_steering_rate, max_steering_rate)
//   x'  = x + v cos(psi) dt
//   y'  = y + v sin(psi) dt
//   psi'= psi + v tan(delta) / wheelbase dt
//   v'  = clamp(v + a dt, 0, max_speed)
//   delta' = clamp(delta + r dt, -max_steering, max_steering)
// The *effective* control (what the clamped state change corresponds to) is
// (v' - v)/dt and (delta' - delta)/dt; the planner uses it for its update so
// the applied control sequence always matches the trajectory it scored.
//
// The planner's vectorised rollout kernels compute exactly this in float; this
// header is the double-precision reference used by the simulator and tests.
// Thread-safety: pure functions.
#pragma once

#include "aimppi/status.hpp"
#include "aimppi/types.hpp"

namespace aimppi {

// Limits and geometry of the ego vehicle. Defaults: a mid-size passenger car
// (bounds: the option table, aimppi/option_fields.hpp, group "vehicle").
struct VehicleParams {
  double wheelbase = 2.9;          // m
  double length = 4.8;             // m, bumper to bumper
  double width = 2.0;              // m
  double rear_overhang = 1.0;      // m, rear bumper to rear axle
  double max_steering = 0.6;       // rad (about 34 degrees)
  double max_steering_rate = 0.7;  // rad/s
  double max_accel = 3.0;          // m/s^2
  double max_decel = 6.0;          // m/s^2, magnitude of the strongest braking
  double max_speed = 30.0;         // m/s

  // Distance from the rear axle forward to the box centre.
  double center_offset() const { return 0.5 * length - rear_overhang; }

  Status validate() const;
};

// One step of the kinematic bicycle; `effective` (optional) receives the
// control that the clamped step actually applied.
EgoState step_bicycle(const VehicleParams& p, const EgoState& s, const Control& u, double dt,
                      Control* effective = nullptr);

// True when every field of the state is finite and speed >= 0.
bool is_finite(const EgoState& s);

}  // namespace aimppi
