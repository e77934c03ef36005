#include "aimppi/dynamics.hpp"

#include <algorithm>
#include <cmath>

#include "planner/validate.hpp"

namespace aimppi {

Status VehicleParams::validate() const {
  using detail::check_range;
  Status s;
  if (!(s = check_range("vehicle.wheelbase", wheelbase, 0.5, 20.0))) return s;
  if (!(s = check_range("vehicle.length", length, 0.5, 30.0))) return s;
  if (!(s = check_range("vehicle.width", width, 0.3, 5.0))) return s;
  if (!(s = check_range("vehicle.rear_overhang", rear_overhang, 0.0, length))) return s;
  if (!(s = check_range("vehicle.max_steering", max_steering, 0.01, 1.5))) return s;
  if (!(s = check_range("vehicle.max_steering_rate", max_steering_rate, 0.01, 10.0))) return s;
  if (!(s = check_range("vehicle.max_accel", max_accel, 0.01, 20.0))) return s;
  if (!(s = check_range("vehicle.max_decel", max_decel, 0.01, 20.0))) return s;
  if (!(s = check_range("vehicle.max_speed", max_speed, 0.1, 100.0))) return s;
  return Status::ok();
}

EgoState step_bicycle(const VehicleParams& p, const EgoState& s, const Control& u, double dt,
                      Control* effective) {
  const double a = std::clamp(u.accel, -p.max_decel, p.max_accel);
  const double r = std::clamp(u.steering_rate, -p.max_steering_rate, p.max_steering_rate);
  EgoState n;
  n.x = s.x + s.speed * std::cos(s.heading) * dt;
  n.y = s.y + s.speed * std::sin(s.heading) * dt;
  n.heading = s.heading + s.speed * std::tan(s.steering) / p.wheelbase * dt;
  n.speed = std::clamp(s.speed + a * dt, 0.0, p.max_speed);
  n.steering = std::clamp(s.steering + r * dt, -p.max_steering, p.max_steering);
  if (effective != nullptr) {
    effective->accel = (n.speed - s.speed) / dt;
    effective->steering_rate = (n.steering - s.steering) / dt;
  }
  return n;
}

bool is_finite(const EgoState& s) {
  return std::isfinite(s.x) && std::isfinite(s.y) && std::isfinite(s.heading) &&
         std::isfinite(s.speed) && std::isfinite(s.steering) && s.speed >= 0.0;
}

}  // namespace aimppi
