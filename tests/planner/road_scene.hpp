// A small scene for the interaction-aware planner tests, and the shipped
// model's path.
#pragma once

#include <string>

#include "aimppi/options.hpp"
#include "aimppi/types.hpp"

namespace aimppi::testing {

inline const std::string kModel = std::string(AIMPPI_SOURCE_DIR) + "/models/garpm.safetensors";

// An interaction-aware planner small enough for many cycles in a test:
// 256 samples in chunks of 64, 4 clusters of 8 rollouts, the shipped model.
inline PlannerOptions small_options(Method method, int threads = 1) {
  PlannerOptions o;
  o.method = method;
  o.prediction.model_path = kModel;
  o.mppi.samples = 256;
  o.prediction.clusters = 4;
  o.prediction.rollouts = 8;
  o.execution.threads = threads;
  o.execution.chunk_samples = 64;
  return o;
}

// A two-lane road: the ego in the right lane (y = -3.5) following it, one
// agent ahead-left in the left lane and one behind-left.
struct Road {
  Road(const Road&) = delete;
  Map map;
  Scene scene;
  Road() {
    Lane right, left;
    right.id = 1;
    left.id = 2;
    for (int i = 0; i <= 60; ++i) {
      right.centerline.push_back({-50.0 + 5.0 * i, -3.5});
      left.centerline.push_back({-50.0 + 5.0 * i, 0.0});
    }
    map.lanes = {right, left};
    scene.map = &map;
    for (int i = 0; i <= 40; ++i) scene.route.path.push_back({-20.0 + 5.0 * i, -3.5});
    scene.route.target_speed = 8.0;
    scene.ego = {0.0, -3.5, 0.0, 7.0, 0.0};
    for (int a = 0; a < 2; ++a) {
      AgentTrack t;
      t.id = 10 + a;
      const double x0 = a == 0 ? 12.0 : -10.0;
      for (int h = 0; h < 20; ++h) {
        t.history.push_back({x0 - 0.7 * (19 - h), 0.0, 0.0, 7.0});
      }
      scene.agents.push_back(t);
    }
  }
};

}  // namespace aimppi::testing
