// Minimal embedding of aimppi: plan once on a straight route and print the
// first control. Exits non-zero if the plan is not usable (a fallback).
#include <aimppi/aimppi.hpp>
#include <cstdio>

int main() {
  aimppi::PlannerOptions options;
  options.mppi.samples = 256;
  aimppi::Planner planner(options);
  if (!planner.setup_status()) return 1;

  aimppi::Scene scene;
  for (int i = 0; i <= 60; ++i) scene.route.path.push_back({i * 1.0, 0.0});
  scene.route.target_speed = 8.0;
  scene.ego = {0.0, 1.0, 0.0, 5.0, 0.0};  // 1 m left of the route

  const aimppi::Plan& plan = planner.plan(scene);
  std::printf("aimppi %s: status %s, outcome %s, accel %.3f m/s^2, steering rate %.3f rad/s\n",
              aimppi::kVersionString, std::string(aimppi::to_string(plan.status.code())).c_str(),
              std::string(aimppi::to_string(plan.outcome())).c_str(), plan.controls[0].accel,
              plan.controls[0].steering_rate);
  return plan.usable() ? 0 : 1;
}
