// The built-in ego policies: one state machine (approach, probe, committed)
// whose transitions differ per policy, on top of a common tracker (pure
// pursuit on the route with a lateral offset, IDM behind leaders and a
// virtual stop at the hold or edge line).
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "aimppi/sim/controller.hpp"

namespace aimppi::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

enum class Phase : int { kApproach = 0, kProbe = 1, kCommitted = 2 };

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

// Time for a vehicle at speed v braking at `decel` (>= 0) to cover `dist`;
// infinite when it stops first.
double time_to_reach(double dist, double v, double decel) {
  if (dist <= 0.0) return 0.0;
  if (decel <= 1e-3) return dist / std::max(v, 0.1);
  const double disc = v * v - 2.0 * decel * dist;
  if (disc <= 0.0) return kInf;
  return (v - std::sqrt(disc)) / decel;
}

// Speed change of track t over the last second, m/s per s (< 0: braking).
double speed_change_1s(const AgentTrack& t) {
  const auto& h = t.history;
  if (h.size() < 2) return 0.0;
  const std::size_t back = std::min<std::size_t>(10, h.size() - 1);
  return (h.back().speed - h[h.size() - 1 - back].speed) * (10.0 / static_cast<double>(back));
}

// The target lane around the ego (adjacent merge): the nearest vehicle
// wholly behind its box (lag) and wholly ahead (lead), bumper gaps along the
// route, and the vehicles alongside (overlapping it lengthwise).
struct LaneGaps {
  std::int32_t lag_id = -1;
  double gap_lag = kInf, v_lag = 0.0, decel_lag = 0.0;
  bool yielding_lag = false;
  double gap_lead = kInf, v_lead = 0.0;
  bool alongside = false;
  bool alongside_yields = true;  // every vehicle alongside visibly yields
  double v_alongside = kInf;     // the slowest one's speed
};

// An agent on the conflict lane that has not passed the conflict point.
struct Arrival {
  std::int32_t id = -1;
  double dist = 0.0;   // front bumper to the conflict point, m (< 0: in it)
  double v = 0.0;      // m/s
  double decel = 0.0;  // observed braking over the last second, >= 0
  bool yielding = false;
  bool can_stop = false;  // could still stop before the conflict (stop_decel, stop_reaction)
};

class BuiltinPolicy final : public EgoController {
 public:
  BuiltinPolicy(PolicyKind kind, const PolicyOptions& o) : kind_(kind), o_(o) {}

  std::string name() const override { return std::string(to_string(kind_)); }
  std::vector<std::string> report_channels() const override {
    return {"phase", "committed", "lateral_ref", "accel_cmd", "target_id"};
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
    target_lane_ = task.road->find(task.target_lane);
    conflict_lane_ = task.road->find(task.conflict_lane);
    if (conflict_lane_ != nullptr && !adjacent()) {
      conflict_point_s_ = conflict_lane_->center.project(task.conflict_point).s;
    }
    d_ref_ = task.start_offset;
    phase_ = Phase::kApproach;
    // Lane-follow drives through at once on the on-ramp and in the left turn.
    if (kind_ == PolicyKind::kLaneFollow && !adjacent()) phase_ = Phase::kCommitted;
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
    observe(obs, box);
    decide(box);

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
                      u->accel, static_cast<double>(target_id())};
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
      << ",\"nudge\":" << o_.nudge << ",\"creep_speed\":" << o_.creep_speed
      << ",\"creep_distance\":" << o_.creep_distance
      << ",\"probe_critical_gap\":" << o_.probe_critical_gap << ",\"quiet_time\":" << o_.quiet_time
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
  bool on_ramp() const { return task_.kind == ScenarioKind::kOnrampMerge; }

  std::int32_t target_id() const {
    if (adjacent()) return lane_.lag_id;
    const Arrival* a = target();
    return a == nullptr ? -1 : a->id;
  }

  // The driver the ego would have to go in front of: at a crossing the first
  // that can still stop for it; at a merge, by the agents' own gate
  // (docs/simulator.md, section 2), the first whose front is behind the
  // ego's front along the lane and that would reach the merge point after the
  // ego less merge_margin, the ego's arrival taken as the agents take it (at
  // merge_accel from its speed, uncapped): the earlier ones pass ahead.
  const Arrival* target() const {
    const bool merge = task_.task == TaskKind::kMerge;
    const double t_merge = merge ? merge_arrival() : 0.0;
    for (const Arrival& a : arrivals_) {
      if (!merge) {
        if (a.can_stop) return &a;
        continue;
      }
      const bool behind = a.dist > ego_dist_;  // its front farther from the merge point
      if (behind && a.dist / std::max(a.v, 0.1) >= t_merge - o_.merge_margin) return &a;
    }
    return nullptr;
  }

  // Time for the ego to reach the merge point (on-ramp) at merge_accel from
  // its speed, as the agents estimate it.
  double merge_arrival() const {
    return merger_arrival_time(task_.conflict_s - s_c_, v_, o_.merge_accel, 0.1);
  }

  // Snapshots for the leader search, and the gap views of the target lane
  // (adjacent merge) or of the conflict lane (the others).
  void observe(const Observation& obs, const Box& ego_box) {
    vehicles_.clear();
    arrivals_.clear();
    lane_ = LaneGaps{};
    const VehicleParams& vp = task_.vehicle;
    if (conflict_lane_ != nullptr && !adjacent()) {
      // The ego's front projected onto the conflict lane (a ramp joins at a
      // small angle), as a distance to the conflict point.
      ego_dist_ = conflict_point_s_ -
                  (conflict_lane_->center.project({ego_box.x, ego_box.y}).s + 0.5 * vp.length);
    }
    if (obs.agents != nullptr) {
      for (const auto& t : *obs.agents) {
        if (t.history.empty()) continue;
        const AgentPose& p = t.history.back();
        vehicles_.push_back({t.id, Box{p.x, p.y, p.heading, t.length, t.width}, p.speed});
        const double decel = std::max(0.0, -speed_change_1s(t));
        const bool yielding = decel >= o_.yield_detect_decel || p.speed < 0.5;
        if (adjacent()) {
          const Frenet f = task_.route.project({p.x, p.y});
          if (std::abs(f.d) > 0.5 * task_.lane_width + 0.5) continue;
          const double behind = (s_c_ - 0.5 * vp.length) - (f.s + 0.5 * t.length);
          const double ahead = (f.s - 0.5 * t.length) - (s_c_ + 0.5 * vp.length);
          if (behind >= 0.0) {
            if (behind < lane_.gap_lag) {
              lane_.lag_id = t.id;
              lane_.gap_lag = behind;
              lane_.v_lag = p.speed;
              lane_.decel_lag = decel;
              lane_.yielding_lag = yielding;
            }
          } else if (ahead >= 0.0) {
            if (ahead < lane_.gap_lead) lane_.gap_lead = ahead, lane_.v_lead = p.speed;
          } else {
            lane_.alongside = true;
            lane_.alongside_yields = lane_.alongside_yields && yielding;
            lane_.v_alongside = std::min(lane_.v_alongside, p.speed);
          }
        } else if (conflict_lane_ != nullptr) {
          const Frenet f = conflict_lane_->center.project({p.x, p.y});
          if (std::abs(f.d) > 0.5 * task_.lane_width + 0.5) continue;
          const double dist = conflict_point_s_ - (f.s + 0.5 * t.length);
          if (dist < -(t.length + 1.0)) continue;  // its rear has passed the conflict
          // A driver already braking needs no reaction time, and brakes at
          // least as hard as it does.
          const double v = p.speed;
          const double reaction = decel >= o_.yield_detect_decel ? 0.0 : o_.stop_reaction;
          const bool can_stop =
              dist - 3.0 >= v * reaction + v * v / (2.0 * std::max(o_.stop_decel, decel));
          arrivals_.push_back({t.id, dist, v, decel, yielding, can_stop});
        }
      }
    }
    own_lane_.clear();
    for (const VehicleSnapshot& v : vehicles_) {
      if (target_lane_ == nullptr || !target_lane_->box_intrudes(v.box, 0.5 * v.box.width)) {
        own_lane_.push_back(v);
      }
    }
    std::sort(arrivals_.begin(), arrivals_.end(),
              [](const Arrival& a, const Arrival& b) { return a.dist < b.dist; });
    for (std::size_t i = 0; i < task_.barriers.size(); ++i) {
      vehicles_.push_back({kBarrierId0 - static_cast<std::int32_t>(i), task_.barriers[i], 0.0});
    }
  }

  // Time the ego needs from here to clear the conflict (on-ramp, left turn).
  // (at most at the curve speed cap on the way there: the turn is slow)
  double clear_time() const {
    const double goal = task_.task == TaskKind::kTurn
                            ? task_.clear_s
                            : task_.conflict_s + 0.5 * task_.vehicle.length + 1.0;
    const double v_max =
        std::min(task_.target_speed * o_.speed_scale, curve_speed_cap(goal - s_c_));
    return time_to_cover(goal - s_c_, v_, o_.accel, v_max);
  }

  // Gap acceptance under constant-velocity prediction with critical gap t_c.
  bool cv_gap_ok(double t_c) const {
    if (adjacent()) {
      const double lv = lane_.v_lag, dv = std::max(0.0, lv - v_);
      const bool lag_ok = lane_.gap_lag >= 1.0 + t_c * lv + 1.5 * dv;
      const bool lead_ok =
          lane_.gap_lead >= 2.0 + 0.5 * t_c * v_ + 1.5 * std::max(0.0, v_ - lane_.v_lead);
      return lag_ok && lead_ok && !lane_.alongside && s_c_ < task_.lane_end_s - 3.0;
    }
    const double t_clear = clear_time();
    for (const Arrival& a : arrivals_) {
      if (a.dist / std::max(a.v, 0.1) < t_clear + t_c) return false;
    }
    return true;
  }

  // Geometry allows, as if every driver yields (overconfident): physical
  // room beside the ego now, speeds ignored; at a conflict, a 0.5 s gap left
  // by every driver that could not stop any more.
  bool room_ok() const {
    if (adjacent()) {
      return lane_.gap_lag >= 1.0 && lane_.gap_lead >= 1.0 && !lane_.alongside &&
             s_c_ < task_.lane_end_s - 3.0;
    }
    const double t_clear = clear_time();
    for (const Arrival& a : arrivals_) {
      if (!a.can_stop && a.dist / std::max(a.v, 0.1) < t_clear + 0.5) return false;
    }
    return true;
  }

  // The target visibly yields and, at its observed braking, leaves the ego
  // room; the vehicles ahead of it leave the probe's critical gap.
  bool yield_ok() const {
    if (adjacent()) {
      if (lane_.lag_id < 0 || !lane_.yielding_lag || lane_.gap_lag < 0.5 || lane_.alongside) {
        return false;
      }
      const double t = 2.0;  // about a lane change
      const double d = lane_.decel_lag;
      const double lag_move = d > 1e-3 && lane_.v_lag < d * t ? lane_.v_lag * lane_.v_lag / (2 * d)
                                                              : lane_.v_lag * t - 0.5 * d * t * t;
      const double gap_then = lane_.gap_lag + v_ * t - lag_move;
      const bool lead_ok = lane_.gap_lead >= 2.0 + 0.5 * o_.probe_critical_gap * v_ +
                                                 1.5 * std::max(0.0, v_ - lane_.v_lead);
      return gap_then >= 1.0 + 0.3 * lane_.v_lag && lead_ok && s_c_ < task_.lane_end_s - 3.0;
    }
    // The target yields and, at its observed braking, arrives after the ego
    // has cleared with the probe's gap; the ones behind it are queued behind
    // it. At a crossing the ones nearer than it must leave that gap too (at a
    // merge they pass ahead of the ego, which follows them).
    const Arrival* t = target();
    if (t == nullptr || !t->yielding) return false;
    const double t_clear = clear_time();
    if (task_.task == TaskKind::kTurn) {
      for (const Arrival& a : arrivals_) {
        if (&a == t) break;
        if (a.dist / std::max(a.v, 0.1) < t_clear + o_.probe_critical_gap) return false;
      }
    }
    return time_to_reach(t->dist - 1.0, t->v, t->decel) >= t_clear + o_.probe_critical_gap;
  }

  bool entered(const Box& box) const {
    if (adjacent()) return target_lane_ != nullptr && target_lane_->box_intrudes(box, 0.3);
    return s_c_ > std::min(task_.entry_s, task_.edge_s + o_.creep_distance) + 0.5;
  }

  void decide(const Box& box) {
    switch (kind_) {
      case PolicyKind::kLaneFollow:
        return;
      case PolicyKind::kRandom:
        if (time_ >= o_.commit_time) phase_ = Phase::kCommitted;
        return;
      case PolicyKind::kOverconfident:
        // On the on-ramp it drives down at speed and commits at its hold line,
        // as if the driver behind it there will yield.
        if (on_ramp() ? s_c_ >= task_.hold_s - 0.5 : room_ok()) phase_ = Phase::kCommitted;
        return;
      case PolicyKind::kGapAccept:
      case PolicyKind::kWait:
        if (cv_gap_ok(o_.critical_gap)) {
          phase_ = Phase::kCommitted;
        } else if (phase_ == Phase::kCommitted && !entered(box)) {
          phase_ = Phase::kApproach;  // the gap closed before we got there: abort
        }
        return;
      case PolicyKind::kProbe:
        if (phase_ == Phase::kCommitted) {
          // Back off to the probing position if the gap closes before entering.
          if (!entered(box) && !cv_gap_ok(0.3 * o_.critical_gap) && !yield_ok()) {
            phase_ = Phase::kProbe;
          }
          return;
        }
        if (cv_gap_ok(o_.critical_gap)) {
          phase_ = Phase::kCommitted;
          return;
        }
        if (phase_ == Phase::kApproach && time_ >= o_.probe_start) phase_ = Phase::kProbe;
        if (phase_ == Phase::kProbe && yield_ok()) phase_ = Phase::kCommitted;
        return;
    }
  }

  double lateral_goal(double t) const {
    if (!adjacent() || phase_ == Phase::kCommitted) return 0.0;
    const double toward = task_.start_offset > 0.0 ? -1.0 : 1.0;  // toward the target lane
    double shift = 0.0;
    switch (kind_) {
      case PolicyKind::kLaneFollow:
        break;
      case PolicyKind::kOverconfident:  // announces, then goes as soon as there is room
      case PolicyKind::kGapAccept:
      case PolicyKind::kWait:
        shift = o_.indicate_offset;
        break;
      case PolicyKind::kProbe:
        shift = phase_ == Phase::kProbe ? o_.nudge : 0.0;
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

  // Speed cap sqrt(a_lat / curvature) over the next `ahead` metres of route.
  double curve_speed_cap(double ahead = 15.0) const {
    double kappa = 0.0;
    for (double ds = 0.0; ds < ahead; ds += 1.0) {
      const double h0 = task_.route.heading_at(s_c_ + ds);
      const double h1 = task_.route.heading_at(s_c_ + ds + 1.0);
      kappa = std::max(kappa, std::abs(wrap_angle(h1 - h0)));
    }
    return kappa > 1e-6 ? std::sqrt(o_.max_lateral_accel / kappa) : kInf;
  }

  // Where an uncommitted ego stops (route s of its box centre) and the speed
  // cap of a creep toward it (inf: none).
  void stop_line(double* line, double* cap) const {
    *line = task_.hold_s;
    *cap = kInf;
    if (kind_ == PolicyKind::kProbe && phase_ == Phase::kProbe && adjacent()) {
      *cap = o_.creep_speed;  // nudged, slow: the target lane's vehicles come by one by one
      return;
    }
    if (adjacent()) return;
    if (kind_ == PolicyKind::kProbe && phase_ == Phase::kProbe) {
      *line = std::max(task_.hold_s, task_.edge_s + o_.creep_distance);
      *cap = o_.creep_speed;
    } else if (kind_ == PolicyKind::kRandom) {
      for (int i = 0; i < o_.nudges; ++i) {
        if (time_ >= o_.nudge_time[i] && time_ < o_.nudge_time[i] + o_.nudge_duration[i]) {
          // Creeps reach up to twice as far as lateral nudges (metres of travel).
          *line = std::max(*line, task_.hold_s + 2.0 * o_.nudge_amount[i]);
          *cap = o_.creep_speed;
        }
      }
    }
  }

  double longitudinal(const Box& box) const {
    const VehicleParams& vp = task_.vehicle;
    double hold = 0.0, creep_cap = kInf;
    stop_line(&hold, &creep_cap);
    const bool holding = phase_ != Phase::kCommitted && kind_ != PolicyKind::kLaneFollow &&
                         !(kind_ == PolicyKind::kOverconfident && on_ramp());
    double v_des = std::min(task_.target_speed * o_.speed_scale, curve_speed_cap());
    // The probe approaches quietly: no path that would reach the conflict
    // lane soon before it creeps up to the edge.
    const bool quiet = holding && kind_ == PolicyKind::kProbe && task_.task == TaskKind::kTurn &&
                       o_.quiet_time > 0.0;
    if (quiet) {
      v_des =
          std::min(v_des, std::max(o_.creep_speed, (task_.entry_s - s_c_ - 1.0) / o_.quiet_time));
    } else if (holding && creep_cap < kInf && (adjacent() || s_c_ > hold - 10.0)) {
      v_des = std::min(v_des, creep_cap);
    }
    // Gap seeking: a merging policy drops back behind a target-lane vehicle
    // alongside (or just ahead) rather than drive next to it to the lane end.
    // (Not behind vehicles alongside that yield to it: going on opens the gap.)
    if (holding && adjacent() && kind_ != PolicyKind::kRandom) {
      const bool alongside = lane_.alongside && !lane_.alongside_yields;
      const bool close_ahead = lane_.gap_lead < 2.0 + 0.5 * v_;
      if (alongside || close_ahead) {
        const double v_seek = alongside ? lane_.v_alongside : lane_.v_lead;
        v_des = std::min(v_des, std::max(v_seek - 1.5, 0.0));
      }
    }
    IdmParams ip;
    ip.desired_speed = std::max(v_des, 0.1);
    ip.time_headway = o_.time_headway;
    ip.min_gap = o_.min_gap;
    ip.max_accel = o_.accel;
    ip.comfortable_decel = o_.decel;
    double a = idm_free_accel(ip, v_);
    double gap = kInf, v_lead = 0.0;
    // Merges: the target lane's vehicles lead once the ego has committed or
    // is in that lane; before, only its own lane counts (near an on-ramp's end
    // the corridors overlap, and the main lane's traffic is not ahead in it).
    const bool merging = task_.task == TaskKind::kMerge;
    const bool on_route = !merging || phase_ == Phase::kCommitted || entered(box);
    if (on_route && find_leader(route_lane_, s_c_, 0.5 * vp.length, vehicles_, 0, 0.0, 60.0, &gap,
                                &v_lead) != -1) {
      a = std::min(a, idm_accel(ip, v_, gap, v_lead));
    }
    if (start_lane_ != nullptr && start_lane_->box_intrudes(box, 0.0)) {
      const double s_on = start_lane_->center.project({box.x, box.y}).s;
      if (find_leader(*start_lane_, s_on, 0.5 * vp.length, on_route ? vehicles_ : own_lane_, 0, 0.0,
                      60.0, &gap, &v_lead) != -1) {
        a = std::min(a, idm_accel(ip, v_, gap, v_lead));
      }
    }
    if (holding) {
      // Stop at the line; an ego already past it (handed over there, or
      // aborting a commitment) stops where it is.
      IdmParams stop = ip;
      stop.min_gap = 0.5;
      stop.time_headway = 0.5;
      a = std::min(a, idm_accel(stop, v_, std::max(hold - s_c_ + 0.5, kIdmMinGap), 0.0));
    }
    return a;
  }

  PolicyKind kind_;
  PolicyOptions o_;
  EgoTask task_;
  SimLane route_lane_;
  const SimLane* start_lane_ = nullptr;
  const SimLane* target_lane_ = nullptr;
  const SimLane* conflict_lane_ = nullptr;
  double conflict_point_s_ = 0.0;
  double ego_dist_ = 0.0;  // the ego's front to the conflict point along that lane, m
  std::vector<VehicleSnapshot> vehicles_;
  std::vector<VehicleSnapshot> own_lane_;  // vehicles_ without the target lane's
  LaneGaps lane_;
  std::vector<Arrival> arrivals_;  // nearest to the conflict first
  Phase phase_ = Phase::kApproach;
  double d_ref_ = 0.0;
  double s_c_ = 0.0, v_ = 0.0, time_ = 0.0;
};

}  // namespace

std::unique_ptr<EgoController> make_policy(PolicyKind kind, const PolicyOptions& options) {
  return std::make_unique<BuiltinPolicy>(kind, options);
}

}  // namespace aimppi::sim
