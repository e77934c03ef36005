#include "planner/ood.hpp"

#include <cmath>
#include <limits>

namespace aimppi::detail {

void RangeCheck::setup(const engine::TrainingRanges& ranges, bool enabled) {
  ranges_ = ranges;
  active_ = enabled && ranges.present;
}

RangeFlags RangeCheck::check(const Scene& scene, const int* scene_index, int count,
                             std::uint32_t* reasons) const {
  for (int j = 0; j < count; ++j) reasons[j] = 0;
  if (!active_) return {};
  const engine::TrainingRanges& r = ranges_;
  const EgoState& ego = scene.ego;
  std::uint32_t scene_bits = 0;
  if (ego.speed < r.ego_speed_lo || ego.speed > r.ego_speed_hi) scene_bits |= kOodEgoSpeed;
  // Counted in the radius the ranges were measured in (the model's), not
  // the planner's prediction.agent_radius: the figure is the training data's.
  const double r2 = r.agent_radius * r.agent_radius;
  int near = 0;
  for (const AgentTrack& a : scene.agents) {
    if (a.type == AgentType::kStatic) continue;
    const AgentPose& p = a.history.back();
    const double dx = p.x - ego.x, dy = p.y - ego.y;
    near += dx * dx + dy * dy <= r2 ? 1 : 0;
  }
  if (near > r.agents_max) scene_bits |= kOodAgentCount;

  RangeFlags found;
  found.reasons = scene_bits;
  const double gap2 = r.agent_gap_min * r.agent_gap_min;
  const auto agents = static_cast<int>(scene.agents.size());
  for (int j = 0; j < count; ++j) {
    const int i = scene_index[j];
    const AgentTrack& track = scene.agents[static_cast<std::size_t>(i)];
    if (track.type == AgentType::kStatic) continue;  // never measured: not checked
    const AgentPose& p = track.history.back();
    std::uint32_t bits = scene_bits;
    if (p.speed < r.agent_speed_lo || p.speed > r.agent_speed_hi) bits |= kOodAgentSpeed;
    if (std::hypot(p.x - ego.x, p.y - ego.y) > r.agent_distance_max) bits |= kOodAgentDistance;
    // Nearest other agent of the whole scene (an agent alone has no gap and
    // is not flagged, as in the training figure).
    double nearest2 = std::numeric_limits<double>::infinity();
    for (int k = 0; k < agents; ++k) {
      if (k == i || scene.agents[static_cast<std::size_t>(k)].type == AgentType::kStatic) continue;
      const AgentPose& q = scene.agents[static_cast<std::size_t>(k)].history.back();
      const double dx = q.x - p.x, dy = q.y - p.y;
      nearest2 = std::fmin(nearest2, dx * dx + dy * dy);
    }
    if (nearest2 < gap2) bits |= kOodAgentGap;
    reasons[j] = bits;
    found.reasons |= bits;
    found.agents += bits != 0 ? 1 : 0;
  }
  return found;
}

void report_ranges(const RangeCheck& check, const RangeFlags& found, Diagnostics& d) {
  d.ranges_checked = check.active();
  d.ood_agents = found.agents;
  d.ood_reasons = found.reasons;
  d.out_of_distribution = found.reasons != 0;
}

kernels::RiskGeometry widened_geometry(const kernels::RiskGeometry& base, double scale,
                                       int per_sigma, std::vector<float>& table) {
  kernels::RiskGeometry g = base;
  g.sigma = base.sigma * scale;
  if (base.table != nullptr) kernels::tabulate_disk(g, per_sigma, table);
  return g;
}

void ConstantVelocity::setup(int capacity) {
  const auto n = static_cast<std::size_t>(capacity);
  x_.assign(n, 0.0);
  y_.assign(n, 0.0);
  vx_.assign(n, 0.0);
  vy_.assign(n, 0.0);
  c_.assign(n, 1.0f);
  s_.assign(n, 0.0f);
}

void ConstantVelocity::set(const Scene& scene, const int* scene_index, int count,
                           const Point2& origin) {
  for (int a = 1; a <= count && a < static_cast<int>(x_.size()); ++a) {
    const AgentPose& p = scene.agents[static_cast<std::size_t>(scene_index[a - 1])].history.back();
    const double c = std::cos(p.heading), s = std::sin(p.heading);
    x_[a] = p.x - origin.x;
    y_[a] = p.y - origin.y;
    vx_[a] = p.speed * c;
    vy_[a] = p.speed * s;
    c_[a] = static_cast<float>(c);
    s_[a] = static_cast<float>(s);
  }
}

void ConstantVelocity::pose_at(int a, double t, float* x, float* y, float* c, float* s) const {
  *x = static_cast<float>(x_[a] + vx_[a] * t);
  *y = static_cast<float>(y_[a] + vy_[a] * t);
  *c = c_[a];
  *s = s_[a];
}

}  // namespace aimppi::detail
