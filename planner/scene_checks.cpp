#include "planner/scene_checks.hpp"

#include <algorithm>
#include <cmath>

namespace aimppi::detail {

double wrap_angle(double a) {
  return std::remainder(a, 2.0 * M_PI);
}

Status check_unique_ids(const std::vector<AgentTrack>& agents, std::vector<std::int32_t>& ids) {
  ids.clear();
  for (const auto& a : agents) ids.push_back(a.id);
  std::sort(ids.begin(), ids.end());
  const auto dup = std::adjacent_find(ids.begin(), ids.end());
  if (dup == ids.end()) return Status::ok();
  // Name the first two scene entries with that id (a second, O(n) pass).
  int first = -1, second = -1;
  for (std::size_t i = 0; i < agents.size() && second < 0; ++i) {
    if (agents[i].id != *dup) continue;
    (first < 0 ? first : second) = static_cast<int>(i);
  }
  return Status::format(StatusCode::kInvalidInput,
                        "scene.agents[%d] and scene.agents[%d] share id %d: ids must be unique",
                        first, second, *dup);
}

namespace {

struct Box {
  double cx, cy, ux, uy, half_length, half_width;
};

// Half extent of the box's projection onto the unit axis (nx, ny).
double radius_along(const Box& b, double nx, double ny) {
  return b.half_length * std::fabs(b.ux * nx + b.uy * ny) +
         b.half_width * std::fabs(-b.uy * nx + b.ux * ny);
}

}  // namespace

bool boxes_overlap(const VehicleParams& v, const EgoState& ego, const AgentTrack& agent) {
  const AgentPose& q = agent.history.back();
  const double ec = std::cos(ego.heading), es = std::sin(ego.heading);
  const Box e{ego.x + v.center_offset() * ec,
              ego.y + v.center_offset() * es,
              ec,
              es,
              0.5 * v.length,
              0.5 * v.width};
  const Box a{
      q.x, q.y, std::cos(q.heading), std::sin(q.heading), 0.5 * agent.length, 0.5 * agent.width};
  const double dx = a.cx - e.cx, dy = a.cy - e.cy;
  // The four edge normals of the two rectangles are the candidate axes.
  const double axes[4][2] = {{e.ux, e.uy}, {-e.uy, e.ux}, {a.ux, a.uy}, {-a.uy, a.ux}};
  for (const auto& n : axes) {
    const double gap = std::fabs(dx * n[0] + dy * n[1]);
    if (gap >= radius_along(e, n[0], n[1]) + radius_along(a, n[0], n[1])) return false;
  }
  return true;
}

}  // namespace aimppi::detail
