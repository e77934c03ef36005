#include "workloads.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace aimppi::cli {

namespace {
constexpr double kLaneWidth = 3.5;
constexpr double kLaneLength = 400.0;

// Agent a of the recipe: spread over the lanes around the ego (lane
// lanes / 2), 8 m apart, ahead and behind, 6 to 7.6 m/s, 2 s of history.
AgentTrack recipe_agent(int a, int lanes) {
  const int ego_lane = lanes / 2;
  const int lane = (a % lanes == ego_lane) ? (a + 1) % lanes : a % lanes;
  const double y = (lane - ego_lane) * kLaneWidth;
  const double x = -32.0 + 8.0 * ((a * 5) % 9);
  const double v = 6.0 + 0.4 * (a % 5);
  AgentTrack t;
  t.id = 100 + a;
  for (int h = 0; h < 20; ++h) t.history.push_back({x - v * 0.1 * (19 - h), y, 0.0, v});
  return t;
}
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
  for (int a = 0; a < agents; ++a) w.scene.agents.push_back(recipe_agent(a, lanes));
  return true;
}

bool set_workload_agents(Workload& w, int n, std::string* why) {
  const int lanes = static_cast<int>(w.map ? w.map->lanes.size() : 0);
  if (w.scene.map == nullptr || lanes < 2) {
    *why = "workload " + w.name + " has no agents to vary";
    return false;
  }
  auto& agents = w.scene.agents;
  const int have = static_cast<int>(agents.size());
  if (n <= have) {
    // The n nearest to the ego (ties: recipe order), in recipe order.
    std::vector<std::pair<double, int>> d(have);
    for (int i = 0; i < have; ++i) {
      const AgentPose& p = agents[i].history.back();
      d[i] = {std::hypot(p.x - w.scene.ego.x, p.y - w.scene.ego.y), i};
    }
    std::stable_sort(d.begin(), d.end());
    std::vector<bool> keep(have, false);
    for (int i = 0; i < n; ++i) keep[d[i].second] = true;
    std::vector<AgentTrack> kept;
    for (int i = 0; i < have; ++i) {
      if (keep[i]) kept.push_back(agents[i]);
    }
    agents = std::move(kept);
  } else {
    // The recipe continued (a = have, have + 1, ...), skipping the slots
    // (lane, x) already taken: 9 positions in each lane but the ego's.
    auto slot = [](const AgentTrack& t) {
      const AgentPose& p = t.history.back();
      return std::make_pair(std::lround(p.y / kLaneWidth), std::lround(p.x));
    };
    std::vector<std::pair<long, long>> used;
    for (const auto& t : agents) used.push_back(slot(t));
    const int slots = 9 * (lanes - 1);
    for (int a = have; static_cast<int>(agents.size()) < n && a < have + 9 * lanes * 2; ++a) {
      AgentTrack t = recipe_agent(a, lanes);
      const auto s = slot(t);
      if (std::find(used.begin(), used.end(), s) != used.end()) continue;
      used.push_back(s);
      agents.push_back(std::move(t));
    }
    if (static_cast<int>(agents.size()) < n) {
      *why = "--agents " + std::to_string(n) + ": workload " + w.name + " has room for " +
             std::to_string(static_cast<int>(agents.size())) + " agents (" + std::to_string(slots) +
             " slots)";
      return false;
    }
  }
  w.options.prediction.max_agents = n;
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
