#include "aimppi/sim/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace aimppi::sim {

namespace {

const double kNan = std::numeric_limits<double>::quiet_NaN();

// The ego's box at step k is queued behind a slow vehicle in its own lane.
bool blocked(const Scenario& sc, const EpisodeLog& log, int k, const MetricOptions& o) {
  const Box eb = ego_box(sc.vehicle, log.ego[k]);
  const SimLane* start = sc.road.find(sc.ego_start_lane);
  SimLane route_lane;
  route_lane.width = sc.config.geometry.lane_width;
  route_lane.center = sc.ego_route;
  const SimLane& own =
      (start != nullptr && start->box_intrudes(eb, 0.0) && sc.task == TaskKind::kMerge)
          ? *start
          : route_lane;
  std::vector<VehicleSnapshot> slow;
  for (int i = 0; i < log.num_agents; ++i) {
    const AgentPose& p = log.agent(k, i);
    if (p.speed >= 1.0) continue;
    slow.push_back({log.agent_ids[i],
                    Box{p.x, p.y, p.heading, log.agent_params[i].length, log.agent_params[i].width},
                    p.speed});
  }
  double gap = 0.0, v = 0.0;
  const double s_on = own.center.project({eb.x, eb.y}).s;
  return find_leader(own, s_on, 0.5 * eb.length, slow, -1000, 0.0, 100.0, &gap, &v) != -1 &&
         gap < o.blocked_distance;
}

}  // namespace

std::string_view to_string(DeadlockReason r) {
  switch (r) {
    case DeadlockReason::kNone:
      return "none";
    case DeadlockReason::kTimeLimit:
      return "time_limit";
    case DeadlockReason::kStopped:
      return "stopped";
  }
  return "unknown";
}

void ego_motion(const EpisodeLog& log, double* mean_velocity, double* travelled_distance) {
  const int K = log.num_steps;
  double vsum = 0.0, dist = 0.0;
  for (int k = 0; k < K; ++k) vsum += log.ego[k].speed;
  for (int k = 1; k < K; ++k) {
    dist += std::hypot(log.ego[k].x - log.ego[k - 1].x, log.ego[k].y - log.ego[k - 1].y);
  }
  *mean_velocity = K > 0 ? vsum / K : 0.0;
  *travelled_distance = dist;
}

Metrics compute_metrics(const Scenario& sc, const EpisodeLog& log, const MetricOptions& o) {
  Metrics m;
  const int K = log.num_steps;
  if (K <= 0) return m;
  const double dt = log.dt;
  m.duration = (K - 1) * dt;
  m.termination = log.termination;

  ego_motion(log, &m.mean_velocity, &m.travelled_distance);

  // Collision: the first step at which the ego's box overlaps an agent's or a barrier.
  int k_col = -1;
  for (int k = 0; k < K && k_col < 0; ++k) {
    const Box eb = ego_box(sc.vehicle, log.ego[k]);
    for (int i = 0; i < log.num_agents; ++i) {
      const AgentPose& p = log.agent(k, i);
      if (boxes_overlap(eb, Box{p.x, p.y, p.heading, log.agent_params[i].length,
                                log.agent_params[i].width})) {
        k_col = k;
        m.collided_with = log.agent_ids[i];
        break;
      }
    }
    for (std::size_t b = 0; b < sc.barriers.size() && k_col < 0; ++b) {
      if (boxes_overlap(eb, sc.barriers[b])) {
        k_col = k;
        m.collided_with = kBarrierId0 - static_cast<std::int32_t>(b);
      }
    }
  }
  m.collision = k_col >= 0;
  m.collision_time = m.collision ? k_col * dt : kNan;

  // Task: merge instant (first step of a stay in the target lane lasting
  // merge_hold_time) or the first step with the turn cleared.
  const int hold = static_cast<int>(std::llround(o.merge_hold_time / dt));
  int k_task = -1;
  if (sc.task == TaskKind::kTurn) {
    for (int k = 0; k < K && k_task < 0; ++k) {
      if (turn_cleared(sc, log.ego[k])) k_task = k;
    }
  } else {
    int run = 0;
    for (int k = 0; k < K && k_task < 0; ++k) {
      run = in_target_lane(sc, log.ego[k]) ? run + 1 : 0;
      if (run > hold) k_task = k - hold;
    }
  }
  if (k_task >= 0 && m.collision && k_col <= k_task + (sc.task == TaskKind::kTurn ? 0 : hold)) {
    k_task = -1;  // a collision before the task completed voids it
  }
  m.task_done = k_task >= 0;
  m.task_time = m.task_done ? k_task * dt : kNan;

  // Gap to the target vehicle: the nearest target-lane vehicle behind the ego
  // at the merge instant (else the nearest ahead), bumper to bumper along the
  // route, minimum over the gap window.
  m.gap_after_merge = kNan;
  if (m.task_done && sc.task == TaskKind::kMerge && log.num_agents > 0) {
    const double w = sc.config.geometry.lane_width;
    // Along the target lane (the route before the merge point is the ramp).
    const SimLane* target_lane = sc.road.find(sc.target_lane);
    const Path& lane = target_lane != nullptr ? target_lane->center : sc.ego_route;
    const auto along = [&](int k, int i, Frenet* f) {
      const AgentPose& p = log.agent(k, i);
      *f = lane.project({p.x, p.y});
      return std::abs(f->d) < 0.5 * w + 0.5;
    };
    const Box eb = ego_box(sc.vehicle, log.ego[k_task]);
    const double s_e = lane.project({eb.x, eb.y}).s;
    int behind = -1, ahead = -1;
    double s_behind = -std::numeric_limits<double>::infinity();
    double s_ahead = std::numeric_limits<double>::infinity();
    for (int i = 0; i < log.num_agents; ++i) {
      Frenet f;
      if (!along(k_task, i, &f)) continue;
      if (f.s < s_e && f.s > s_behind) s_behind = f.s, behind = i;
      if (f.s >= s_e && f.s < s_ahead) s_ahead = f.s, ahead = i;
    }
    const int target = behind >= 0 ? behind : ahead;
    if (target >= 0) {
      m.target_vehicle = log.agent_ids[target];
      const int k_end = std::min(K - 1, k_task + static_cast<int>(std::llround(o.gap_window / dt)));
      double best = std::numeric_limits<double>::infinity();
      for (int k = k_task; k <= k_end; ++k) {
        Frenet f;
        along(k, target, &f);
        const Box b = ego_box(sc.vehicle, log.ego[k]);
        const double se = lane.project({b.x, b.y}).s;
        const double half = 0.5 * (sc.vehicle.length + log.agent_params[target].length);
        best = std::min(best, target == behind ? se - f.s - half : f.s - se - half);
      }
      m.gap_after_merge = best;
    }
  }

  // Entry into the conflict lane, and the contested agent: the agent the ego
  // collided with, else the nearest agent upstream of its box centre along
  // the conflict lane at the task instant (the one it went in front of).
  m.entry_time = kNan;
  m.contested_coop = kNan;
  if (const SimLane* lane = sc.road.find(sc.conflict_lane); lane != nullptr) {
    for (int k = 0; k < K && std::isnan(m.entry_time); ++k) {
      if (lane->box_intrudes(ego_box(sc.vehicle, log.ego[k]), 0.0)) m.entry_time = k * dt;
    }
    if (m.collision && m.collided_with >= 0) {
      for (int i = 0; i < log.num_agents; ++i) {
        if (log.agent_ids[i] != m.collided_with) continue;
        m.contested_agent = m.collided_with;
        m.contested_coop = coop_at(log, i, k_col);
      }
    } else if (m.task_done) {
      const Box eb = ego_box(sc.vehicle, log.ego[k_task]);
      const double s_e = lane->center.project({eb.x, eb.y}).s;
      double best = -std::numeric_limits<double>::infinity();
      for (int i = 0; i < log.num_agents; ++i) {
        const AgentPose& p = log.agent(k_task, i);
        const Frenet f = lane->center.project({p.x, p.y});
        if (std::abs(f.d) >= 0.5 * lane->width || f.s >= s_e || f.s <= best) continue;
        best = f.s;
        m.contested_agent = log.agent_ids[i];
        m.contested_coop = coop_at(log, i, k_task);
      }
    }
  }

  // Deadlock: (a) the time limit without collision or task, or (b) stopped
  // longer than deadlock_stop_time before the task while not queued.
  if (!m.collision) {
    int run = 0, best = 0;
    const int k_last = m.task_done ? k_task : K;
    for (int k = 0; k < k_last; ++k) {
      const bool stopped = log.ego[k].speed < o.stop_speed && !blocked(sc, log, k, o);
      run = stopped ? run + 1 : 0;
      best = std::max(best, run);
    }
    m.max_stopped_time = best > 0 ? (best - 1) * dt : 0.0;
    if (!m.task_done && log.termination == Termination::kTimeLimit) {
      m.deadlock = true;
      m.deadlock_reason = DeadlockReason::kTimeLimit;
    } else if (m.max_stopped_time > o.deadlock_stop_time) {
      m.deadlock = true;
      m.deadlock_reason = DeadlockReason::kStopped;
    }
  }
  return m;
}

double coop_at(const EpisodeLog& log, int i, int k) {
  double c = log.agent_params[static_cast<std::size_t>(i)].cooperativeness;
  int at = -1;  // the latest override in effect at k
  for (const auto& o : log.coop_overrides) {
    if (o.agent_id == log.agent_ids[static_cast<std::size_t>(i)] && o.step <= k && o.step >= at) {
      c = o.cooperativeness;
      at = o.step;
    }
  }
  return c;
}

bool went_first(const Scenario& sc, const EpisodeLog& log, std::int32_t agent_id) {
  const Metrics m = compute_metrics(sc, log);
  if (!m.task_done || m.collision) return false;
  const int k = static_cast<int>(std::llround(m.task_time / log.dt));
  int i = -1;
  for (int j = 0; j < log.num_agents; ++j) i = log.agent_ids[j] == agent_id ? j : i;
  if (i < 0) return true;  // nobody to go in front of
  const AgentPose& p = log.agent(k, i);
  if (sc.task == TaskKind::kTurn) {
    const SimLane* lane = sc.road.find(sc.conflict_lane);
    if (lane == nullptr || sc.agents.empty()) return false;
    const double front = lane->center.project({p.x, p.y}).s + 0.5 * log.agent_params[i].length;
    return front < sc.agents[static_cast<std::size_t>(i)].conflict.s_agent;
  }
  const SimLane* lane = sc.road.find(sc.target_lane);
  const Path& path = lane != nullptr ? lane->center : sc.ego_route;
  const Box eb = ego_box(sc.vehicle, log.ego[k]);
  return path.project({p.x, p.y}).s < path.project({eb.x, eb.y}).s;
}

MeanStd mean_std(const std::vector<double>& values) {
  MeanStd r;
  double sum = 0.0;
  for (double v : values) {
    if (std::isnan(v)) continue;
    sum += v;
    ++r.count;
  }
  if (r.count == 0) {
    r.mean = r.std = kNan;
    return r;
  }
  r.mean = sum / r.count;
  double ss = 0.0;
  for (double v : values) {
    if (!std::isnan(v)) ss += (v - r.mean) * (v - r.mean);
  }
  r.std = std::sqrt(ss / r.count);
  return r;
}

MetricSummary summarize(const std::vector<Metrics>& runs) {
  MetricSummary s;
  s.runs = static_cast<int>(runs.size());
  if (runs.empty()) return s;
  std::vector<double> vel, tt, gap, dist;
  int ok = 0, col = 0, dl = 0;
  for (const auto& m : runs) {
    vel.push_back(m.mean_velocity);
    tt.push_back(m.task_time);
    gap.push_back(m.gap_after_merge);
    dist.push_back(m.travelled_distance);
    ok += m.task_done;
    col += m.collision;
    dl += m.deadlock;
  }
  s.mean_velocity = mean_std(vel);
  s.task_time = mean_std(tt);
  s.gap_after_merge = mean_std(gap);
  s.travelled_distance = mean_std(dist);
  s.success_rate = static_cast<double>(ok) / s.runs;
  s.collision_rate = static_cast<double>(col) / s.runs;
  s.deadlock_rate = static_cast<double>(dl) / s.runs;
  return s;
}

}  // namespace aimppi::sim
