#include "workloads.hpp"

#include <cmath>

namespace aimppi::cli {

namespace {
constexpr double kLaneWidth = 3.5;
constexpr double kLaneLength = 400.0;
}  // namespace

bool make_workload(const std::string& name, const std::string& model_path, Workload* out) {
  Workload& w = *out;
  w.name = name;
  w.options = PlannerOptions();
  int lanes = 0, agents = 0;
  if (name == "tracking") {
    w.options.mppi.samples = 4096;
  } else if (name == "W-ref") {
    w.options.method = Method::kOurs;
    w.options.mppi.samples = 1024;
    w.options.prediction.clusters = 8;
    w.options.prediction.rollouts = 16;
    w.options.prediction.max_agents = 8;
    w.options.prediction.max_map_segments = 200;
    lanes = 5;
    agents = 8;
  } else if (name == "W-large") {
    w.options.method = Method::kOurs;
    w.options.mppi.samples = 2048;
    w.options.prediction.clusters = 16;
    w.options.prediction.rollouts = 32;
    w.options.prediction.max_agents = 16;
    w.options.prediction.max_map_segments = 400;
    lanes = 10;
    agents = 16;
  } else {
    return false;
  }
  w.options.prediction.model_path = model_path;
  w.options.prediction.map_radius = 100.0;
  w.map = std::make_unique<Map>();
  const int ego_lane = lanes / 2;
  for (int l = 0; l < lanes; ++l) {
    Lane lane;
    lane.id = l + 1;
    const double y = (l - ego_lane) * kLaneWidth;
    for (double x = -kLaneLength / 2; x <= kLaneLength / 2 + 1e-9; x += 10.0) {
      lane.centerline.push_back({x, y});
    }
    w.map->lanes.push_back(lane);
  }
  w.scene = Scene{};
  w.scene.map = name == "tracking" ? nullptr : w.map.get();
  if (name == "tracking") {
    for (int i = 0; i <= 200; ++i) {
      const double x = i * 1.0;
      w.scene.route.path.push_back({x, 3.0 * std::sin(x / 15.0)});
    }
    w.scene.route.target_speed = 10.0;
    w.scene.ego = {0.0, 1.5, 0.1, 8.0, 0.0};
    return true;
  }
  for (double x = -50.0; x <= kLaneLength / 2; x += 5.0) w.scene.route.path.push_back({x, 0.0});
  w.scene.route.target_speed = 8.0;
  w.scene.ego = {0.0, 0.0, 0.0, 7.0, 0.0};
  for (int a = 0; a < agents; ++a) {
    // Spread over the lanes around the ego, 8 m apart, ahead and behind.
    const int lane = (a % lanes == ego_lane) ? (a + 1) % lanes : a % lanes;
    const double y = (lane - ego_lane) * kLaneWidth;
    const double x = -32.0 + 8.0 * ((a * 5) % 9);
    const double v = 6.0 + 0.4 * (a % 5);
    AgentTrack t;
    t.id = 100 + a;
    for (int h = 0; h < 20; ++h) t.history.push_back({x - v * 0.1 * (19 - h), y, 0.0, v});
    w.scene.agents.push_back(t);
  }
  return true;
}

void advance_workload(Workload& w, const Control& u) {
  w.scene.ego_history.push_back(w.scene.ego);
  if (w.scene.ego_history.size() > 10) w.scene.ego_history.erase(w.scene.ego_history.begin());
  w.scene.ego = step_bicycle(w.options.vehicle, w.scene.ego, u, 0.1);
  for (auto& t : w.scene.agents) {
    AgentPose p = t.history.back();
    p.x += p.speed * 0.1;
    t.history.erase(t.history.begin());
    t.history.push_back(p);
  }
}

}  // namespace aimppi::cli
