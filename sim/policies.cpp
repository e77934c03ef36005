// The built-in ego policies: one state machine (approach, probe, committed,
// back-off) whose transitions differ per policy, on top of a common tracker
// (pure pursuit on the route with a lateral offset, IDM behind leaders and a
// virtual stop at the hold line).
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "aimppi/sim/controller.hpp"

namespace aimppi::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

enum class Phase : int { kApproach = 0, kProbe = 1, kCommitted = 2, kBackoff = 3 };

// Time for the ego to cover `dist` from speed v accelerating at a up to v_max.
double time_to_cover(double dist, double v, double a, double v_max) {
  if (dist <= 0.0) return 0.0;
  v_max = std::max(v_max, 0.1);
  if (v >= v_max) return dist / v;
  const double t_acc = (v_max - v) / a;
  const double d_acc = v * t_acc + 0.5 * a * t_acc * t_acc;
  if (dist <= d_acc) return (-v + std::sqrt(v * v + 2.0 * a * dist)) / a;
  return t_acc + (dist - d_acc) / v_max;
}

class BuiltinPolicy final : public EgoController {
 public:
  BuiltinPolicy(PolicyKind kind, const PolicyOptions& o) : kind_(kind), o_(o) {}

  std::string name() const override { return std::string(to_string(kind_)); }
  std::vector<std::string> report_channels() const override {
    return {"phase", "committed", "lateral_ref", "accel_cmd"};
  }

  Status reset(const EgoTask& task, std::uint64_t /*seed*/) override {
    if (Status s = o_.validate(); !s) return s;
    if (task.road == nullptr || task.route.empty()) {
      return Status(StatusCode::kInvalidInput, "policy: the task has no road or an empty route");
    }
    task_ = task;
    route_lane_ = SimLane{};
    route_lane_.width = task.lane_width;
    route_lane_.center = task.route;
    start_lane_ = task.road->find(task.start_lane);
    conflict_lane_ = task.road->find(task.conflict_lane);
    if (conflict_lane_ != nullptr && task.kind != ScenarioKind::kAdjacentMerge) {
      conflict_point_s_ = conflict_lane_->center.project(task.conflict_point).s;
    }
    d_ref_ = task.start_offset;
    phase_ = Phase::kApproach;
    probe_t0_ = -kInf;
    backoff_t0_ = -kInf;
    if (kind_ == PolicyKind::kLaneFollow && task.kind != ScenarioKind::kAdjacentMerge) {
      phase_ = Phase::kCommitted;
    }
    return Status::ok();
  }

  Status act(const Observation& obs, Control* u, ControllerReport* report) override {
    const VehicleParams& vp = task_.vehicle;
    const EgoState& e = obs.ego;
    const double off = vp.center_offset();
    const Box box{e.x + off * std::cos(e.heading), e.y + off * std::sin(e.heading), e.heading,
                  vp.length, vp.width};
    const Frenet fr = task_.route.project({box.x, box.y});
    s_c_ = fr.s;
    v_ = e.speed;
    time_ = obs.time;
    build_snapshots(obs);
    decide(obs, box);

    // Lateral reference and pure pursuit from the rear axle.
    const double d_goal = lateral_goal(obs.time);
    const double step = o_.lateral_rate * task_.dt;
    d_ref_ += std::clamp(d_goal - d_ref_, -step, step);
    const double ld = std::max(o_.min_lookahead, o_.lookahead_time * e.speed);
    const Point2 target = task_.route.to_world(fr.s + ld, d_ref_);
    const double alpha = std::atan2(target.y - e.y, target.x - e.x) - e.heading;
    const double dist = std::max(std::hypot(target.x - e.x, target.y - e.y), 1e-3);
    const double delta = std::clamp(std::atan(2.0 * vp.wheelbase * std::sin(alpha) / dist),
                                    -vp.max_steering, vp.max_steering);
    u->steering_rate =
        std::clamp((delta - e.steering) / task_.dt, -vp.max_steering_rate, vp.max_steering_rate);
    u->accel = std::clamp(longitudinal(box), -vp.max_decel, vp.max_accel);

    report->values = {static_cast<double>(phase_), phase_ == Phase::kCommitted ? 1.0 : 0.0, d_ref_,
                      u->accel};
    report->plan.clear();
    return Status::ok();
  }

  bool agent_independent() const override { return is_agent_independent(kind_); }

  std::string describe_json() const override {
    std::ostringstream j;
    j.precision(17);
    j << "{\"policy\":\"" << to_string(kind_) << "\",\"speed_scale\":" << o_.speed_scale
      << ",\"accel\":" << o_.accel << ",\"time_headway\":" << o_.time_headway
      << ",\"lateral_rate\":" << o_.lateral_rate << ",\"critical_gap\":" << o_.critical_gap
      << ",\"indicate_offset\":" << o_.indicate_offset << ",\"probe_start\":" << o_.probe_start
      << ",\"probe_duration\":" << o_.probe_duration << ",\"nudge\":" << o_.nudge
      << ",\"creep_speed\":" << o_.creep_speed << ",\"creep_distance\":" << o_.creep_distance
      << ",\"probe_critical_gap\":" << o_.probe_critical_gap
      << ",\"commit_time\":" << o_.commit_time << ",\"nudges\":[";
    for (int i = 0; i < o_.nudges; ++i) {
      j << (i ? "," : "") << "[" << o_.nudge_time[i] << "," << o_.nudge_duration[i] << ","
        << o_.nudge_amount[i] << "]";
    }
    j << "]}";
    return j.str();
  }

 private:
  bool adjacent() const { return task_.kind == ScenarioKind::kAdjacentMerge; }

  void build_snapshots(const Observation& obs) {
    vehicles_.clear();
    tracks_ = obs.agents;
    if (obs.agents != nullptr) {
      for (const auto& t : *obs.agents) {
        if (t.history.empty()) continue;
        const AgentPose& p = t.history.back();
        vehicles_.push_back({t.id, Box{p.x, p.y, p.heading, t.length, t.width}, p.speed});
      }
    }
    for (std::size_t i = 0; i < task_.barriers.size(); ++i) {
      vehicles_.push_back({kBarrierId0 - static_cast<std::int32_t>(i), task_.barriers[i], 0.0});
    }
  }

  // Change of speed of track t over the last second (negative: braking).
  static double speed_change_1s(const AgentTrack& t) {
    const auto& h = t.history;
    if (h.size() < 2) return 0.0;
    const std::size_t back = std::min<std::size_t>(10, h.size() - 1);
    return (h.back().speed - h[h.size() - 1 - back].speed) * (10.0 / static_cast<double>(back));
  }

  // Gap acceptance with critical time gap t_c; `skip_id` is left out (the
  // agent that has visibly yielded). *target receives the agent that matters
  // most (the lag vehicle, or the next to arrive at the conflict).
  bool gaps_ok(double t_c, std::int32_t skip_id, std::int32_t* target) {
    *target = -1;
    if (tracks_ == nullptr) return true;
    const VehicleParams& vp = task_.vehicle;
    if (adjacent()) {
      double lag_s = -kInf, lead_s = kInf, lag_v = 0.0, lead_v = 0.0, lag_half = 0.0,
             lead_half = 0.0;
      for (const auto& t : *tracks_) {
        const AgentPose& p = t.history.back();
        const Frenet f = task_.route.project({p.x, p.y});
        if (std::abs(f.d) > 0.5 * task_.lane_width + 0.5) continue;
        if (f.s < s_c_ && f.s > lag_s) {
          lag_s = f.s, lag_v = p.speed, lag_half = 0.5 * t.length, *target = t.id;
          if (t.id == skip_id) lag_s = -kInf;
        } else if (f.s >= s_c_ && f.s < lead_s) {
          lead_s = f.s, lead_v = p.speed, lead_half = 0.5 * t.length;
        }
      }
      const double half = 0.5 * vp.length;
      const double gap_lag = (s_c_ - half) - (lag_s + lag_half);
      const bool lag_ok =
          !(lag_s > -kInf) || gap_lag >= 1.0 + t_c * lag_v + 1.5 * std::max(0.0, lag_v - v_);
      const bool lead_ok =
          !(lead_s < kInf) || (lead_s - lead_half) - (s_c_ + half) >=
                                  2.0 + 0.5 * t_c * v_ + 1.5 * std::max(0.0, v_ - lead_v);
      // A vehicle alongside (the lag within a car length) or just ahead is
      // passed behind: slow to its speed minus a margin.
      seek_behind_ = !lead_ok || (!lag_ok && gap_lag < vp.length);
      seek_v_ = !lead_ok ? lead_v : lag_v;
      return lag_ok && lead_ok && s_c_ < task_.lane_end_s - 3.0;
    }
    if (conflict_lane_ == nullptr) return true;
    const double goal =
        task_.task == TaskKind::kTurn ? task_.clear_s : task_.conflict_s + 0.5 * vp.length + 1.0;
    const double t_clear =
        time_to_cover(goal - s_c_, v_, o_.accel, task_.target_speed * o_.speed_scale);
    bool ok = true;
    double best_t = kInf;
    for (const auto& t : *tracks_) {
      const AgentPose& p = t.history.back();
      const Frenet f = conflict_lane_->center.project({p.x, p.y});
      if (std::abs(f.d) > 0.5 * task_.lane_width + 0.5) continue;
      const double dist_a = conflict_point_s_ - (f.s + 0.5 * t.length);
      if (dist_a < -(t.length + 1.0)) continue;  // its rear has passed the conflict
      const double t_a = dist_a <= 0.0 ? 0.0 : dist_a / std::max(p.speed, 0.1);
      if (t_a < best_t) best_t = t_a, *target = t.id;
      if (t.id == skip_id) continue;
      if (t_a < t_clear + t_c) ok = false;
    }
    return ok;
  }

  bool yielding(std::int32_t id) const {
    if (tracks_ == nullptr || id < 0) return false;
    for (const auto& t : *tracks_) {
      if (t.id != id) continue;
      return speed_change_1s(t) <= -o_.yield_detect_decel || t.history.back().speed < 0.5;
    }
    return false;
  }

  bool box_in_target(const Box& box) const {
    const SimLane* tl = task_.road->find(task_.target_lane);
    return tl != nullptr && tl->box_intrudes(box, 0.3);
  }

  void commit() { phase_ = Phase::kCommitted; }

  void decide(const Observation& obs, const Box& box) {
    const double t = obs.time;
    std::int32_t target = -1;
    // Past the point of no return a commitment stands (the box is in the
    // target lane, or past the hold line toward the conflict).
    const bool entered =
        adjacent() ? box_in_target(box) : s_c_ > task_.hold_s + o_.creep_distance + 0.5;
    switch (kind_) {
      case PolicyKind::kLaneFollow:
        return;
      case PolicyKind::kRandom:
        if (t >= o_.commit_time) commit();
        return;
      case PolicyKind::kGapAccept:
      case PolicyKind::kWait: {
        const bool ok = gaps_ok(o_.critical_gap, -1, &target);
        if (ok) {
          commit();
        } else if (phase_ == Phase::kCommitted && !entered) {
          phase_ = Phase::kApproach;  // the gap closed before we got there: abort
        }
        return;
      }
      case PolicyKind::kProbe: {
        if (phase_ == Phase::kCommitted) {
          if (!entered && !gaps_ok(0.3 * o_.probe_critical_gap, -1, &target) && !yielding(target)) {
            phase_ = Phase::kBackoff;
            backoff_t0_ = t;
          }
          return;
        }
        if (gaps_ok(o_.critical_gap, -1, &target)) return commit();
        if (phase_ == Phase::kApproach && t >= o_.probe_start) {
          phase_ = Phase::kProbe;
          probe_t0_ = t;
        }
        if (phase_ == Phase::kBackoff && t - backoff_t0_ >= o_.probe_duration) {
          phase_ = Phase::kProbe;
          probe_t0_ = t;
        }
        if (phase_ == Phase::kProbe) {
          if (gaps_ok(o_.probe_critical_gap, -1, &target) ||
              (yielding(target) && gaps_ok(0.0, target, &target))) {
            return commit();
          }
          if (t - probe_t0_ >= o_.probe_duration) {
            phase_ = Phase::kBackoff;
            backoff_t0_ = t;
          }
        }
        return;
      }
    }
  }

  // Extra distance past the hold line and speed cap of the current creep (0, inf: none).
  void creep(double t, double* extra, double* cap) const {
    *extra = 0.0;
    *cap = kInf;
    if (kind_ == PolicyKind::kProbe && phase_ == Phase::kProbe) {
      *extra = o_.creep_distance;
      *cap = o_.creep_speed;
    } else if (kind_ == PolicyKind::kRandom) {
      for (int i = 0; i < o_.nudges; ++i) {
        if (t >= o_.nudge_time[i] && t < o_.nudge_time[i] + o_.nudge_duration[i]) {
          // Creeps reach up to twice as far as lateral nudges (metres of travel).
          *extra = std::max(*extra, 2.0 * o_.nudge_amount[i]);
          *cap = o_.creep_speed;
        }
      }
    }
  }

  double lateral_goal(double t) const {
    if (!adjacent()) return 0.0;
    if (phase_ == Phase::kCommitted) return 0.0;
    const double toward = task_.start_offset > 0.0 ? -1.0 : 1.0;  // toward the target lane
    double shift = 0.0;
    switch (kind_) {
      case PolicyKind::kLaneFollow:
        shift = 0.0;
        break;
      case PolicyKind::kGapAccept:
      case PolicyKind::kWait:
        shift = o_.indicate_offset;
        break;
      case PolicyKind::kProbe:
        shift = phase_ == Phase::kProbe ? o_.nudge : o_.indicate_offset;
        break;
      case PolicyKind::kRandom:
        for (int i = 0; i < o_.nudges; ++i) {
          if (t >= o_.nudge_time[i] && t < o_.nudge_time[i] + o_.nudge_duration[i]) {
            shift = std::max(shift, o_.nudge_amount[i]);
          }
        }
        break;
    }
    return task_.start_offset + toward * shift;
  }

  double curve_speed_cap() const {
    double kappa = 0.0;
    for (double ds = 0.0; ds < 15.0; ds += 1.0) {
      const double h0 = task_.route.heading_at(s_c_ + ds);
      const double h1 = task_.route.heading_at(s_c_ + ds + 1.0);
      kappa = std::max(kappa, std::abs(wrap_angle(h1 - h0)));
    }
    return kappa > 1e-6 ? std::sqrt(o_.max_lateral_accel / kappa) : kInf;
  }

  double longitudinal(const Box& box) const {
    const VehicleParams& vp = task_.vehicle;
    double extra = 0.0, creep_cap = kInf;
    creep(time_, &extra, &creep_cap);
    const double hold = task_.hold_s + extra;
    const bool holding = phase_ != Phase::kCommitted && kind_ != PolicyKind::kLaneFollow;
    double v_des = std::min(task_.target_speed * o_.speed_scale, curve_speed_cap());
    if (holding && creep_cap < kInf && s_c_ > hold - 10.0) v_des = std::min(v_des, creep_cap);
    // Gap seeking: a merging policy drops back behind a target-lane vehicle
    // alongside rather than drive next to it until the lane ends.
    if (holding && adjacent() && seek_behind_ && kind_ != PolicyKind::kRandom) {
      v_des = std::min(v_des, std::max(seek_v_ - 1.5, 0.0));
    }
    IdmParams ip;
    ip.desired_speed = std::max(v_des, 0.1);
    ip.time_headway = o_.time_headway;
    ip.min_gap = o_.min_gap;
    ip.max_accel = o_.accel;
    ip.comfortable_decel = o_.decel;
    double a = idm_free_accel(ip, v_);
    double gap = kInf, v_lead = 0.0;
    // In the adjacent merge the target lane's vehicles lead only once the box
    // is partly in that lane; before, only the own lane counts.
    const SimLane* target = task_.road->find(task_.target_lane);
    const bool on_route = !adjacent() || target == nullptr || target->box_intrudes(box, 0.0);
    if (on_route && find_leader(route_lane_, s_c_, 0.5 * vp.length, vehicles_, 0, 0.0, 60.0, &gap,
                                &v_lead) != -1) {
      a = std::min(a, idm_accel(ip, v_, gap, v_lead));
    }
    if (start_lane_ != nullptr && start_lane_->box_intrudes(box, 0.0)) {
      const double s_on = start_lane_->center.project({box.x, box.y}).s;
      if (find_leader(*start_lane_, s_on, 0.5 * vp.length, vehicles_, 0, 0.0, 60.0, &gap,
                      &v_lead) != -1) {
        a = std::min(a, idm_accel(ip, v_, gap, v_lead));
      }
    }
    if (holding && s_c_ < hold + 0.5) {
      IdmParams stop = ip;
      stop.min_gap = 0.5;
      stop.time_headway = 0.5;
      a = std::min(a, idm_accel(stop, v_, hold - s_c_ + 0.5, 0.0));
    }
    return a;
  }

  PolicyKind kind_;
  PolicyOptions o_;
  EgoTask task_;
  SimLane route_lane_;
  const SimLane* start_lane_ = nullptr;
  const SimLane* conflict_lane_ = nullptr;
  double conflict_point_s_ = 0.0;
  const std::vector<AgentTrack>* tracks_ = nullptr;
  std::vector<VehicleSnapshot> vehicles_;
  Phase phase_ = Phase::kApproach;
  double probe_t0_ = -kInf, backoff_t0_ = -kInf;
  double d_ref_ = 0.0;
  bool seek_behind_ = false;  // set by gaps_ok (adjacent merge)
  double seek_v_ = 0.0;
  double s_c_ = 0.0, v_ = 0.0, time_ = 0.0;
};

}  // namespace

std::string_view to_string(PolicyKind kind) {
  switch (kind) {
    case PolicyKind::kLaneFollow:
      return "lane-follow";
    case PolicyKind::kGapAccept:
      return "gap-accept";
    case PolicyKind::kProbe:
      return "probe";
    case PolicyKind::kWait:
      return "wait";
    case PolicyKind::kRandom:
      return "random";
  }
  return "unknown";
}

std::optional<PolicyKind> parse_policy_kind(std::string_view name) {
  for (auto k : {PolicyKind::kLaneFollow, PolicyKind::kGapAccept, PolicyKind::kProbe,
                 PolicyKind::kWait, PolicyKind::kRandom}) {
    if (to_string(k) == name) return k;
  }
  return std::nullopt;
}

bool is_agent_independent(PolicyKind kind) {
  return kind == PolicyKind::kRandom || kind == PolicyKind::kLaneFollow;
}

Status PolicyOptions::validate() const {
  const struct {
    const char* name;
    double v;
    bool strict;
  } f[] = {{"min_lookahead", min_lookahead, true},
           {"lookahead_time", lookahead_time, false},
           {"lateral_rate", lateral_rate, true},
           {"max_lateral_accel", max_lateral_accel, true},
           {"speed_scale", speed_scale, true},
           {"time_headway", time_headway, false},
           {"min_gap", min_gap, false},
           {"accel", accel, true},
           {"decel", decel, true},
           {"critical_gap", critical_gap, false},
           {"indicate_offset", indicate_offset, false},
           {"probe_start", probe_start, false},
           {"probe_duration", probe_duration, true},
           {"nudge", nudge, false},
           {"creep_speed", creep_speed, true},
           {"creep_distance", creep_distance, false},
           {"probe_critical_gap", probe_critical_gap, false},
           {"yield_detect_decel", yield_detect_decel, true},
           {"commit_time", commit_time, false}};
  for (const auto& x : f) {
    if (!std::isfinite(x.v) || (x.strict ? x.v <= 0.0 : x.v < 0.0)) {
      return Status::format(StatusCode::kInvalidOption, "policy.%s = %g: must be %s", x.name, x.v,
                            x.strict ? "> 0" : ">= 0");
    }
  }
  if (speed_scale > 2.0)
    return Status::format(StatusCode::kInvalidOption, "policy.speed_scale = %g: must be <= 2",
                          speed_scale);
  if (nudges < 0 || nudges > 4)
    return Status::format(StatusCode::kInvalidOption, "policy.nudges = %d: must be in [0, 4]",
                          nudges);
  return Status::ok();
}

PolicyOptions default_policy_options(PolicyKind kind) {
  PolicyOptions o;
  if (kind == PolicyKind::kWait) o.critical_gap = 3.5;
  return o;
}

PolicyOptions draw_policy_options(PolicyKind kind, double time_limit, Rng& rng) {
  PolicyOptions o = default_policy_options(kind);
  // Every policy draws the same number of values in the same order, so the
  // stream position after this call does not depend on the policy.
  o.speed_scale = rng.uniform(0.7, 1.25);
  o.accel = rng.uniform(1.2, 2.8);
  o.time_headway = rng.uniform(0.8, 1.6);
  o.lateral_rate = rng.uniform(0.5, 1.4);
  const double cg = rng.uniform(1.0, 2.5);
  const double cg_wait = rng.uniform(3.0, 5.0);
  o.critical_gap = kind == PolicyKind::kWait ? cg_wait : cg;
  o.indicate_offset = rng.uniform(0.15, 0.4);
  o.probe_start = rng.uniform(0.0, 0.5 * time_limit);
  o.probe_duration = rng.uniform(1.5, 4.0);
  o.nudge = rng.uniform(0.4, 1.4);
  o.creep_speed = rng.uniform(0.8, 2.5);
  o.creep_distance = rng.uniform(0.5, 3.0);
  o.probe_critical_gap = rng.uniform(0.5, 1.2);
  o.commit_time = rng.uniform(0.0, 0.75 * time_limit);
  o.nudges = static_cast<int>(rng.index(4));  // 0..3
  for (int i = 0; i < 4; ++i) {
    o.nudge_time[i] = rng.uniform(0.0, o.commit_time);
    o.nudge_duration[i] = rng.uniform(0.5, 2.5);
    o.nudge_amount[i] = rng.uniform(0.2, 1.4);
  }
  if (kind != PolicyKind::kRandom) o.nudges = 0;
  return o;
}

EgoTask make_ego_task(const Scenario& sc, const Road* road, const Map* map) {
  EgoTask t;
  t.kind = sc.config.kind;
  t.task = sc.task;
  t.road = road;
  t.map = map;
  t.route = sc.ego_route;
  t.target_speed = sc.config.ego.target_speed;
  t.start_lane = sc.ego_start_lane;
  t.target_lane = sc.target_lane;
  t.conflict_lane = sc.conflict_lane;
  t.lane_width = sc.config.geometry.lane_width;
  t.start_offset = sc.start_offset;
  t.conflict_s = sc.conflict_s;
  t.hold_s = sc.hold_s;
  t.clear_s = sc.clear_s;
  t.lane_end_s = sc.lane_end_s;
  t.merge_s = sc.merge_s;
  t.conflict_point = sc.ego_route.point_at(sc.conflict_s);
  t.barriers = sc.barriers;
  t.vehicle = sc.vehicle;
  t.dt = 0.1;
  t.time_limit = sc.config.time_limit;
  return t;
}

std::unique_ptr<EgoController> make_policy(PolicyKind kind, const PolicyOptions& options) {
  return std::make_unique<BuiltinPolicy>(kind, options);
}

}  // namespace aimppi::sim
