// The benchmark workloads of DESIGN.md §6 as planner options and a scene:
//   tracking  MPPI core with path-tracking costs only
//   W-ref     M = 1024, T = 40, C = 8, B = 16, 8 agents + ego, about 200 map segments
//   W-large   M = 2048, T = 40, C = 16, B = 32, 16 agents + ego, about 400 map segments
// The scene is a straight multi-lane road, the ego in its middle lane, the
// agents in the lanes around it within 40 m, all with 2 s of history.
#pragma once

#include <memory>
#include <string>

#include "aimppi/aimppi.hpp"

namespace aimppi::cli {

struct Workload {
  std::string name;
  PlannerOptions options;
  std::unique_ptr<Map> map;  // the scene points to it
  Scene scene;
};

// nullptr name check: returns false for an unknown name.
bool make_workload(const std::string& name, const std::string& model_path, Workload* out);

// Advances the scene by one 0.1 s step: the ego by `u`, every agent at
// constant speed along its lane (keeping 2 s of history).
void advance_workload(Workload& w, const Control& u);

}  // namespace aimppi::cli
