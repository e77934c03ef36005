// Scalar reference of rollout: aimppi/dynamics.hpp's bicycle step in float.
#include <cmath>

#include "kernels/scalar.hpp"

namespace aimppi::kernels::detail {

void scalar_rollout(const BicycleParams& p, const float init[5], float* accel, float* steering_rate,
                    StateRows states, int n, int steps, int stride) {
  // dt / wheelbase once: the SIMD variants use the same product.
  const float dt_over_wheelbase = p.dt / p.wheelbase;
  for (int i = 0; i < n; ++i) {
    states.x[i] = init[0];
    states.y[i] = init[1];
    states.heading[i] = init[2];
    states.speed[i] = init[3];
    states.steering[i] = init[4];
  }
  // Step-major, reading row k back: advancing one sample over all steps
  // instead makes loads follow stores with equal low 12 address bits when
  // the stride is a multiple of 4 KB (see simd_rollout.hpp), 4-5x slower.
  for (int k = 0; k < steps; ++k) {
    for (int i = 0; i < n; ++i) {
      const int at = k * stride + i;
      const float x = states.x[at], y = states.y[at], heading = states.heading[at];
      const float speed = states.speed[at], steering = states.steering[at];
      const float a = clamp_ps(accel[at], -p.max_decel, p.max_accel);
      const float r = clamp_ps(steering_rate[at], -p.max_steering_rate, p.max_steering_rate);
      // Forward Euler: position and heading use the speed, heading and
      // steering at the start of the step.
      const float next_speed = clamp_ps(speed + a * p.dt, 0.0f, p.max_speed);
      const float next_steering = clamp_ps(steering + r * p.dt, -p.max_steering, p.max_steering);
      accel[at] = (next_speed - speed) / p.dt;
      steering_rate[at] = (next_steering - steering) / p.dt;
      const int row = at + stride;
      states.x[row] = x + speed * std::cos(heading) * p.dt;
      states.y[row] = y + speed * std::sin(heading) * p.dt;
      states.heading[row] = heading + speed * std::tan(steering) * dt_over_wheelbase;
      states.speed[row] = next_speed;
      states.steering[row] = next_steering;
    }
  }
}

}  // namespace aimppi::kernels::detail
