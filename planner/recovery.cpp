#include "planner/recovery.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "planner/scene_checks.hpp"

namespace aimppi::detail {
namespace {

constexpr double kSteeringTimeConstant = 0.3;  // s, steering error closed in this time
constexpr double kSpeedTimeConstant = 1.0;     // s, speed error closed in this time
constexpr double kLookaheadTime = 1.0;         // s of travel

}  // namespace

PathProjection project_on_path(const kernels::PathView& path, double x, double y) {
  PathProjection best;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int j = 0; j < path.segments; ++j) {
    const double px = path.px[j], py = path.py[j], ux = path.ux[j], uy = path.uy[j];
    const double t =
        std::clamp((x - px) * ux + (y - py) * uy, 0.0, static_cast<double>(path.len[j]));
    const double dx = x - (px + t * ux), dy = y - (py + t * uy);
    const double d2 = dx * dx + dy * dy;
    if (d2 < best_d2) {  // the first of equal distances: a fixed order
      best_d2 = d2;
      best = {path.s0[j] + t, std::sqrt(d2), ux, uy};
    }
  }
  return best;
}

Point2 path_point_at(const kernels::PathView& path, double s) {
  if (path.segments <= 0) return {};
  const int last = path.segments - 1;
  int j = 0;
  while (j < last && s > path.s0[j] + path.len[j]) ++j;
  // Before the first segment or past the last one: continued straight.
  const double t = s - path.s0[j];
  return {path.px[j] + t * path.ux[j], path.py[j] + t * path.uy[j]};
}

double heading_error(const kernels::PathView& path, const EgoState& state) {
  if (path.segments <= 0) return 0.0;
  const PathProjection q = project_on_path(path, state.x, state.y);
  return std::abs(wrap_angle(state.heading - std::atan2(q.uy, q.ux)));
}

void pursuit_controls(const kernels::PathView& path, const VehicleParams& vehicle, double dt,
                      const EgoState& start, double target_speed, int steps, float* accel,
                      float* steering_rate) {
  EgoState s = start;
  for (int t = 0; t < steps; ++t) {
    Control u;
    if (path.segments > 0) {
      const PathProjection q = project_on_path(path, s.x, s.y);
      const double lookahead = std::max(2.0 * vehicle.wheelbase, kLookaheadTime * s.speed);
      const Point2 goal = path_point_at(path, q.s + lookahead);
      const double dx = goal.x - s.x, dy = goal.y - s.y;
      const double dist = std::max(std::hypot(dx, dy), 1e-3);
      const double alpha = wrap_angle(std::atan2(dy, dx) - s.heading);
      const double want = std::clamp(std::atan(2.0 * vehicle.wheelbase * std::sin(alpha) / dist),
                                     -vehicle.max_steering, vehicle.max_steering);
      u.steering_rate = (want - s.steering) / kSteeringTimeConstant;
      // Not slowed for the misalignment: at a crawl the turn back takes
      // longer than the horizon, and the tracking cost piles up meanwhile.
      u.accel = (target_speed - s.speed) / kSpeedTimeConstant;
    }
    Control applied;
    s = step_bicycle(vehicle, s, u, dt, &applied);
    accel[t] = static_cast<float>(applied.accel);
    steering_rate[t] = static_cast<float>(applied.steering_rate);
  }
}

}  // namespace aimppi::detail
