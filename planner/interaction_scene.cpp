// The interaction stage's scene encoding: the agents chosen, checked and
// tokenised in the ego-centred frame, the map segmented (prepare), and the
// predictor's shared pass over them (encode).
#include <algorithm>
#include <cmath>
#include <limits>

#include "planner/interaction.hpp"
#include "planner/interaction_impl.hpp"
#include "planner/scene_checks.hpp"

namespace aimppi::detail {

namespace {

// Box centre of the ego from its rear-axle state.
engine::Pose ego_box(const EgoState& s, double offset, const Point2& origin) {
  return {static_cast<float>(s.x + offset * std::cos(s.heading) - origin.x),
          static_cast<float>(s.y + offset * std::sin(s.heading) - origin.y),
          static_cast<float>(wrap_angle(s.heading))};
}

}  // namespace

Status InteractionStage::Impl::select_agents(const Scene& scene, const Point2& origin) {
  candidates.clear();
  if (scene.agents.size() > candidates.capacity()) {
    return Status::format(StatusCode::kOversizedInput, "scene.agents has %d agents: at most %d",
                          static_cast<int>(scene.agents.size()),
                          static_cast<int>(candidates.capacity()));
  }
  if (Status s = check_unique_ids(scene.agents, ids); !s) return s;
  for (std::size_t h = 0; h < scene.ego_history.size(); ++h) {
    if (!is_finite(scene.ego_history[h])) {
      return Status::format(StatusCode::kInvalidInput,
                            "scene.ego_history[%d] is not finite or has negative speed",
                            static_cast<int>(h));
    }
  }
  overlapping = 0;
  for (std::size_t i = 0; i < scene.agents.size(); ++i) {
    const auto& a = scene.agents[i];
    if (!std::isfinite(a.length) || !std::isfinite(a.width) || a.length <= 0.0 || a.width <= 0.0) {
      return Status::format(StatusCode::kInvalidInput,
                            "scene.agents[%d] (id %d) size %g x %g m: must be finite and > 0",
                            static_cast<int>(i), a.id, a.length, a.width);
    }
    if (a.history.empty()) {
      return Status::format(StatusCode::kInvalidInput,
                            "scene.agents[%d] (id %d) has no history: at least the current pose "
                            "is needed",
                            static_cast<int>(i), a.id);
    }
    for (std::size_t h = 0; h < a.history.size(); ++h) {
      const auto& q = a.history[h];
      if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.heading) ||
          !std::isfinite(q.speed)) {
        return Status::format(StatusCode::kInvalidInput,
                              "scene.agents[%d] (id %d).history[%d] is not finite",
                              static_cast<int>(i), a.id, static_cast<int>(h));
      }
    }
    overlapping += boxes_overlap(opt.vehicle, scene.ego, a) ? 1 : 0;
    const auto& now = a.history.back();
    const double d = std::hypot(now.x - scene.ego.x, now.y - scene.ego.y);
    if (d <= opt.prediction.agent_radius) {
      candidates.emplace_back(d, static_cast<int>(i));
    }
  }
  const int keep = std::min<int>(max_agents, static_cast<int>(candidates.size()));
  std::partial_sort(candidates.begin(), candidates.begin() + keep, candidates.end());
  agents = keep + 1;

  // History of predictor agent a (0 = ego) as 11 poses at 0.1 s, extended
  // backwards at constant speed and heading where the observation is shorter.
  auto tokenize_agent = [&](int a) -> Status {
    int count = 0;
    if (Status s = engine::tokenize(*vocab, trajectory, trajectory_valid, 0, token_scratch,
                                    recon_scratch, valid_scratch, &count);
        !s) {
      return s;
    }
    for (int t = 0; t < kHistoryTokens; ++t) {
      const std::size_t at = static_cast<std::size_t>(t) * agents + a;
      history_tokens[at] = t < count ? token_scratch[t] : 0;
      history_poses[at] = t < count ? recon_scratch[t] : trajectory.back();
      history_valid[at] = t < count ? valid_scratch[t] : 0;
    }
    return Status::ok();
  };
  auto fill = [&](auto pose_at, int available, double speed) {
    // pose_at(j): j-th available pose from the newest (j = 0 current).
    for (int j = 0; j < kHistorySamples; ++j) {
      const int back = kHistorySamples - 1 - j;  // steps before now
      if (back < available) {
        trajectory[j] = pose_at(back);
      } else {
        const engine::Pose first = pose_at(available - 1);
        const float dt = 0.1f * static_cast<float>(back - (available - 1));
        trajectory[j] = {first.x - static_cast<float>(speed) * dt * std::cos(first.heading),
                         first.y - static_cast<float>(speed) * dt * std::sin(first.heading),
                         first.heading};
      }
    }
  };
  // The ego.
  const auto& eh = scene.ego_history;
  const int ego_avail = 1 + static_cast<int>(std::min<std::size_t>(eh.size(), kHistorySamples));
  fill(
      [&](int back) {
        const EgoState& s = back == 0 ? scene.ego : eh[eh.size() - back];
        return ego_box(s, center_offset, origin);
      },
      ego_avail, ego_avail > 1 ? eh[eh.size() - (ego_avail - 1)].speed : scene.ego.speed);
  agent_id[0] = -1;
  if (Status s = tokenize_agent(0); !s) return s;
  for (int k = 0; k < keep; ++k) {
    const auto& a = scene.agents[candidates[k].second];
    const int avail = static_cast<int>(std::min<std::size_t>(a.history.size(), kHistorySamples));
    const auto& h = a.history;
    fill(
        [&](int back) {
          const AgentPose& q = h[h.size() - 1 - back];
          return engine::Pose{static_cast<float>(q.x - origin.x),
                              static_cast<float>(q.y - origin.y),
                              static_cast<float>(wrap_angle(q.heading))};
        },
        avail, h[h.size() - avail].speed);
    agent_index[k + 1] = candidates[k].second;
    agent_id[k + 1] = a.id;
    if (Status s = tokenize_agent(k + 1); !s) return s;
  }
  return Status::ok();
}

Status InteractionStage::Impl::encode_map(const Scene& scene, const Point2& origin) {
  if (scene.map == nullptr || scene.map->lanes.empty()) {
    return Status(StatusCode::kEmptyInput,
                  "scene.map is empty: the interaction-aware methods need the lanes");
  }
  for (std::size_t l = 0; l < scene.map->lanes.size(); ++l) {
    const Lane& lane = scene.map->lanes[l];
    if (!std::isfinite(lane.width) || lane.width <= 0.0 || !std::isfinite(lane.speed_limit) ||
        lane.speed_limit < 0.0) {
      return Status::format(StatusCode::kInvalidInput,
                            "scene.map lane %d (id %d): width %g m must be finite and > 0, "
                            "speed limit %g m/s finite and >= 0",
                            static_cast<int>(l), lane.id, lane.width, lane.speed_limit);
    }
  }
  int count = 0;
  if (Status s = engine::segment_map(*scene.map, origin.x, origin.y, all_segments, &count); !s) {
    return s;
  }
  if (count == 0) {
    return Status::format(StatusCode::kEmptyInput,
                          "scene.map has %d lanes but no segment: every centreline has fewer "
                          "than 2 points or no length",
                          static_cast<int>(scene.map->lanes.size()));
  }
  // The nearest segments to the ego (middle points), within the radius.
  const float r2 = static_cast<float>(opt.prediction.map_radius * opt.prediction.map_radius);
  int n = 0;
  for (int i = 0; i < count; ++i) {
    const auto& sg = all_segments[i];
    const float d2 = sg.mid_x * sg.mid_x + sg.mid_y * sg.mid_y;
    if (d2 <= r2) segment_order[n++] = {d2, i};
  }
  const int keep = std::min<int>(n, static_cast<int>(segments.size()));
  std::partial_sort(segment_order.begin(), segment_order.begin() + keep, segment_order.begin() + n);
  for (int i = 0; i < keep; ++i) segments[i] = all_segments[segment_order[i].second];
  segment_count = keep;
  return Status::ok();
}

Status InteractionStage::prepare(const Scene& scene, const Point2& origin) {
  Impl& m = *impl_;
  if (Status s = m.encode_map(scene, origin); !s) return s;
  if (Status s = m.select_agents(scene, origin); !s) return s;
  // Predictor agent a >= 1 is scene agent agent_index[a].
  m.ood = m.range_check.check(scene, &m.agent_index[1], m.agents - 1, &m.agent_ood[1]);
  if (m.ood.agents > 0) m.worst_case.set(scene, &m.agent_index[1], m.agents - 1, origin);
  ++m.cycle;
  m.shared_status = Status(StatusCode::kInternal, "interaction: encode() did not run this cycle");
  return Status::ok();
}

Status InteractionStage::encode() {
  Impl& m = *impl_;
  engine::SamplerInput in;
  in.agents = m.agents;
  const std::size_t h = static_cast<std::size_t>(kHistoryTokens) * m.agents;
  in.history_tokens = {m.history_tokens.data(), h};
  in.history_poses = {m.history_poses.data(), h};
  in.history_valid = {m.history_valid.data(), h};
  in.map = {m.segments.data(), static_cast<std::size_t>(m.segment_count)};
  in.seed = m.opt.mppi.seed;
  in.cycle = m.cycle;
  m.shared_status = m.sampler->prepare_shared(in);
  return m.shared_status;
}

}  // namespace aimppi::detail
