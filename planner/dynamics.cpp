#include "aimppi/dynamics.hpp"

#include <algorithm>
#include <cmath>

#include "aimppi/option_fields.hpp"

namespace aimppi {

Status VehicleParams::validate() const {
  PlannerOptions o;
  o.vehicle = *this;
  if (Status s = check_group(o, "vehicle"); !s) return s;
  if (rear_overhang > length) {
    return Status::format(StatusCode::kInvalidOption,
                          "vehicle.rear_overhang = %g: must be <= vehicle.length = %g",
                          rear_overhang, length);
  }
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
