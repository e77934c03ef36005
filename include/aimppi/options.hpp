// Options of the planner, one struct per component. Defaults live here and
// only here; every struct has validate(), which names the first violated
// field and constraint. Options are fixed at setup (Planner construction).
#pragma once

#include <cstdint>

#include "aimppi/dynamics.hpp"
#include "aimppi/status.hpp"

namespace aimppi {

// Sampling and update of the MPPI core.
struct MppiOptions {
  int samples = 1024;                    // M, control sequences per cycle, 1..65536
  int steps = 40;                        // T, horizon steps, 1..400
  double dt = 0.1;                       // s, step length, (0, 1]
  double noise_accel_std = 0.5;          // m/s^2, perturbation std of acceleration
  double noise_steering_rate_std = 0.2;  // rad/s, perturbation std of steering rate
  double temperature = 1.0;              // beta in exp(-(S - rho)/beta), > 0
  // When > 0, beta is instead chosen each cycle (bisection on log beta, 24
  // iterations, beta in [temperature * 1e-3, temperature * 1e6]) so that the
  // effective sample size 1/sum(w^2) is about this fraction of M; this keeps
  // the update's selectivity independent of the cost scale. 0 = fixed beta.
  double target_ess_fraction = 0.03;
  bool include_nominal_sample = true;  // sample 0 is the unperturbed warm start
  std::uint64_t seed = 0x5eed;         // Philox key; plans depend on it and on the cycle count
  Status validate() const;
};

// Path-tracking cost (all weights >= 0). Stage cost at every step k = 1..T:
//   w_lateral d^2 + w_heading (1 - cos(psi - psi_ref)) + w_speed (v - v_ref)^2
//   + w_accel a^2 + w_steering_rate r^2 + w_steering delta^2
//   + w_accel_change (a_k - a_{k-1})^2 + w_steering_rate_change (r_k - r_{k-1})^2
// and at k = T additionally the terminal terms with the w_terminal_* weights.
// d is the distance of the rear axle to the reference path, psi_ref the
// path's heading at the nearest point.
struct CostOptions {
  double w_lateral = 5.0;
  double w_heading = 50.0;
  double w_speed = 1.0;
  double w_accel = 0.05;
  double w_steering_rate = 0.05;
  double w_steering = 0.0;
  double w_accel_change = 0.05;
  double w_steering_rate_change = 0.05;
  double w_terminal_lateral = 10.0;
  double w_terminal_heading = 20.0;
  double w_terminal_speed = 2.0;
  double path_resolution = 1.0;  // m, the route is resampled at this spacing, (0.05, 10]
  Status validate() const;
};

// Execution resources.
struct ExecutionOptions {
  int threads = 0;              // worker threads of the planner's arena; 0 = all cores
  int chunk_samples = 256;      // samples per parallel task (multiple of 16), 16..65536
  int max_route_points = 4096;  // capacity of the resampled route
  Status validate() const;
};

// What the planner does when it cannot plan.
struct FallbackOptions {
  double decel = 3.0;  // m/s^2, braking of the fallback plan (clamped to max_decel)
  Status validate() const;
};

struct PlannerOptions {
  VehicleParams vehicle;
  MppiOptions mppi;
  CostOptions cost;
  ExecutionOptions execution;
  FallbackOptions fallback;
  Status validate() const;
};

}  // namespace aimppi
