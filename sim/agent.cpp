#include "aimppi/sim/agent.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace aimppi::sim {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

bool finite_pos(double v) {
  return std::isfinite(v) && v > 0.0;
}
bool finite_nonneg(double v) {
  return std::isfinite(v) && v >= 0.0;
}

// Half extents of a box in a frame rotated by `frame_heading`.
void half_extents(const Box& b, double frame_heading, double* half_lon, double* half_lat) {
  const double dh = b.heading - frame_heading;
  *half_lon = std::abs(0.5 * b.length * std::cos(dh)) + std::abs(0.5 * b.width * std::sin(dh));
  *half_lat = std::abs(0.5 * b.length * std::sin(dh)) + std::abs(0.5 * b.width * std::cos(dh));
}

Status check(const char* field, double v, double lo, double hi, bool open_lo = false) {
  const bool ok = std::isfinite(v) && (open_lo ? v > lo : v >= lo) && v <= hi;
  if (ok) return Status::ok();
  return Status::format(StatusCode::kInvalidOption, "%s = %g: must be in %s%g, %g]", field, v,
                        open_lo ? "(" : "[", lo, hi);
}

// Distance the ego covers within `t` at constant acceleration (stopping, not
// reversing, when braking): an ego that speeds up toward the lane, even from
// rest, shows its intent; one braking to stop short of it does not.
double projected_distance(double v, double a, double t) {
  v = std::max(v, 0.0);
  if (a < 0.0 && v < -a * t) return v * v / (-2.0 * a);
  return v * t + 0.5 * a * t * t;
}
}  // namespace

double merger_arrival_time(double d, double v, double accel, double speed_floor) {
  d = std::max(d, 0.0);
  v = std::max(v, 0.0);
  if (accel > 0.0) return (std::sqrt(v * v + 2.0 * accel * d) - v) / accel;
  return d / std::max(v, speed_floor);
}

const ModelField kModelFields[15] = {
    {"lateral_intrusion", &MrIdmModel::lateral_intrusion, 0.0, 1.0, false, "m"},
    {"attention_distance", &MrIdmModel::attention_distance, 0.0, 200.0, false, "m"},
    {"intent_gap", &MrIdmModel::intent_gap, 0.0, 3.0, false, "m"},
    {"intent_lateral_speed", &MrIdmModel::intent_lateral_speed, 0.0, 5.0, false, "m/s"},
    {"intent_distance", &MrIdmModel::intent_distance, 0.0, 20.0, false, "m"},
    {"projection_time", &MrIdmModel::projection_time, 0.0, 10.0, false, "s"},
    {"speed_floor", &MrIdmModel::speed_floor, 0.0, 5.0, true, "m/s"},
    {"merger_accel", &MrIdmModel::merger_accel, 0.0, 6.0, false, "m/s^2"},
    {"merge_slack", &MrIdmModel::merge_slack, -10.0, 10.0, false, "s"},
    {"yield_release_time", &MrIdmModel::yield_release_time, 0.0, 30.0, false, "s"},
    {"block_threshold", &MrIdmModel::block_threshold, 0.0, 1.0, false, ""},
    {"block_headway_scale", &MrIdmModel::block_headway_scale, 0.0, 1.0, true, ""},
    {"cross_clearance", &MrIdmModel::cross_clearance, 0.0, 20.0, false, "m"},
    {"perception_range", &MrIdmModel::perception_range, 0.0, 1000.0, true, "m"},
    {"follow_time", &MrIdmModel::follow_time, 0.0, 30.0, false, "s"},
};

Status IdmParams::validate() const {
  if (!finite_pos(desired_speed))
    return Status::format(StatusCode::kInvalidOption, "idm.desired_speed = %g: must be > 0",
                          desired_speed);
  if (!finite_nonneg(time_headway))
    return Status::format(StatusCode::kInvalidOption, "idm.time_headway = %g: must be >= 0",
                          time_headway);
  if (!finite_nonneg(min_gap))
    return Status::format(StatusCode::kInvalidOption, "idm.min_gap = %g: must be >= 0", min_gap);
  if (!finite_pos(max_accel))
    return Status::format(StatusCode::kInvalidOption, "idm.max_accel = %g: must be > 0", max_accel);
  if (!finite_pos(comfortable_decel))
    return Status::format(StatusCode::kInvalidOption, "idm.comfortable_decel = %g: must be > 0",
                          comfortable_decel);
  if (!finite_pos(exponent))
    return Status::format(StatusCode::kInvalidOption, "idm.exponent = %g: must be > 0", exponent);
  return Status::ok();
}

double idm_free_accel(const IdmParams& p, double v) {
  return p.max_accel * (1.0 - std::pow(std::max(v, 0.0) / p.desired_speed, p.exponent));
}

double idm_accel(const IdmParams& p, double v, double gap, double v_lead) {
  const double free = idm_free_accel(p, v);
  if (!(gap < kInf)) return free;
  const double dv = v - v_lead;
  const double s_star =
      p.min_gap + std::max(0.0, v * p.time_headway +
                                    v * dv / (2.0 * std::sqrt(p.max_accel * p.comfortable_decel)));
  const double s = std::max(gap, kIdmMinGap);
  return free - p.max_accel * (s_star / s) * (s_star / s);
}

Status AgentParams::validate() const {
  if (Status s = idm.validate(); !s) return s;
  Status s;
  if (!(s = check("agent.cooperativeness", cooperativeness, 0.0, 1.0))) return s;
  if (!(s = check("agent.response_threshold", response_threshold, 0.0, 1.0))) return s;
  if (!(s = check("agent.intent_reaction_time", intent_reaction_time, 0.0, 2.0))) return s;
  if (!(s = check("agent.perception_time", perception_time, 0.0, 2.0))) return s;
  if (!(s = check("agent.yield_decel", yield_decel, 0.0, 10.0, true))) return s;
  if (!(s = check("agent.cut_in_decel", cut_in_decel, 0.0, 12.0, true))) return s;
  if (!(s = check("agent.max_decel", max_decel, 0.0, 12.0, true))) return s;
  if (!(yield_decel <= cut_in_decel && cut_in_decel <= max_decel)) {
    return Status::format(StatusCode::kInvalidOption,
                          "agent.yield_decel = %g, cut_in_decel = %g, max_decel = %g: must be "
                          "in increasing order (comfortable, cut-in, emergency braking)",
                          yield_decel, cut_in_decel, max_decel);
  }
  if (!(s = check("agent.length", length, 0.5, 30.0, true))) return s;
  return check("agent.width", width, 0.3, 5.0, true);
}

Status MrIdmModel::validate() const {
  for (const ModelField& f : kModelFields) {
    const std::string name = std::string("model.") + f.name;
    if (Status s = check(name.c_str(), this->*f.member, f.lo, f.hi, f.open_lo); !s) return s;
  }
  return Status::ok();
}

double corridor_clearance(const SimLane& lane, const Box& box) {
  const Frenet f = lane.center.project({box.x, box.y});
  double half_lon = 0.0, half_lat = 0.0;
  half_extents(box, f.heading, &half_lon, &half_lat);
  return std::abs(f.d) - half_lat - 0.5 * lane.width;
}

namespace {
// Whether box `o` leads a vehicle at s_center on `lane` (see find_leader);
// fills the bumper gap and its speed along the lane.
bool leads(const SimLane& lane, double s_center, double half_length, const VehicleSnapshot& o,
           double intrusion, double range, double* gap, double* v_lead) {
  const Frenet f = lane.center.project({o.box.x, o.box.y});
  if (f.s <= s_center || f.s - s_center > range) return false;
  double half_lon = 0.0, half_lat = 0.0;
  half_extents(o.box, f.heading, &half_lon, &half_lat);
  if (std::abs(f.d) - half_lat >= 0.5 * lane.width - intrusion) return false;
  // A crossing or opposing vehicle leads only once its centre is past our
  // front bumper: otherwise two vehicles side by side in a crossing would
  // each wait for the other forever.
  if (std::cos(o.box.heading - f.heading) < 0.866 && f.s <= s_center + half_length) return false;
  *gap = f.s - half_lon - (s_center + half_length);
  *v_lead = std::max(0.0, o.speed * std::cos(o.box.heading - f.heading));
  return true;
}
}  // namespace

std::int32_t find_leader(const SimLane& lane, double s_center, double half_length,
                         const std::vector<VehicleSnapshot>& others, std::int32_t self_id,
                         double intrusion, double range, double* gap, double* v_lead) {
  std::int32_t best = -1;
  *gap = kInf;
  *v_lead = 0.0;
  for (const auto& o : others) {
    if (o.id == self_id) continue;
    double g = 0.0, vl = 0.0;
    if (leads(lane, s_center, half_length, o, intrusion, range, &g, &vl) && g < *gap) {
      *gap = g;
      *v_lead = vl;
      best = o.id;
    }
  }
  return best;
}

bool intent_cue(const SimLane& lane, const MrIdmModel& model, const EgoView& view,
                const EgoConflict& conflict, double agent_s, double agent_half_length) {
  if (conflict.kind == ConflictKind::kNone || view.cleared) return false;
  if (conflict.kind == ConflictKind::kLateral) {
    const Frenet fe = lane.center.project({view.box.x, view.box.y});
    if (std::abs(fe.s - agent_s) >= model.attention_distance) return false;
    const double g = corridor_clearance(lane, view.box);
    const double v_lat = (corridor_clearance(lane, view.box_before) - g) / view.before_dt;
    return g < model.intent_gap || v_lat > model.intent_lateral_speed;
  }
  // Merge or crossing: the ego near the conflict point, the agent before it.
  if (conflict.s_route - view.route_s >= model.attention_distance) return false;
  const double dist_a = conflict.s_agent - (agent_s + agent_half_length);
  if (!(dist_a > 0.0 && dist_a < model.perception_range)) return false;
  const double d_entry = conflict.s_entry - view.route_s;
  if (d_entry < model.intent_distance) return true;  // pulled up at (or into) the edge
  return projected_distance(view.speed, view.accel, model.projection_time) >= d_entry;
}

namespace {

// The gate of docs/simulator.md, on the delayed picture: yielding makes sense
// for an ego ahead in the lateral merge (its rear past our front), for a
// merger that would reach the merge point before us or within merge_slack
// after us, and for a crossing we can still stop for (or are stopping for).
bool yield_gate(const SimLane& lane, const AgentParams& p, const MrIdmModel& model,
                const EgoPerception& e, const AgentState& st, const EgoConflict& conflict) {
  const double front = e.self_s_seen + 0.5 * p.length;
  if (conflict.kind == ConflictKind::kLateral) {
    // Room is opened for an ego ahead (its rear past our front, 1 m of
    // hysteresis once yielding), and for one alongside but further ahead that
    // moves on or comes in; one alongside that stands is passed, since
    // stopping next to it would not let it in.
    const Frenet fe = lane.center.project({e.seen.box.x, e.seen.box.y});
    double lon = 0.0, lat = 0.0;
    half_extents(e.seen.box, fe.heading, &lon, &lat);
    if (fe.s - lon > front - (st.yielding ? 1.0 : 0.0)) return true;
    const double g = corridor_clearance(lane, e.seen.box);
    const double v_lat = (corridor_clearance(lane, e.seen.box_before) - g) / e.seen.before_dt;
    return fe.s + lon > front && (e.seen.speed > 1.0 || v_lat > model.intent_lateral_speed);
  }
  if (conflict.kind == ConflictKind::kMerge) {
    // Once yielding, go on while the merger (projected onto the lane) is
    // ahead of us, or alongside but moving on; one that stands alongside is
    // passed (stopping would not let it in).
    const double dist_e = std::max(conflict.s_route - e.seen.route_s, 0.0);
    const double ego_front =
        lane.center.project({e.seen.box.x, e.seen.box.y}).s + 0.5 * e.seen.box.length;
    const double ego_rear = ego_front - e.seen.box.length;
    if (st.yielding) return ego_rear > front - 1.0 || (ego_front > front && e.seen.speed > 1.0);
    const double t_ego =
        merger_arrival_time(dist_e, e.seen.speed, model.merger_accel, model.speed_floor);
    const double t_self = (conflict.s_agent - front) / std::max(e.self_v_seen, model.speed_floor);
    return ego_front > front && t_ego < t_self + model.merge_slack;
  }
  // Crossing: physics now (can it still stop before the crossing?).
  const double gap =
      conflict.s_agent - 0.5 * e.view.box.width - model.cross_clearance - (st.s + 0.5 * p.length);
  if (st.yielding) return gap > -0.5 * p.length;
  return gap > 0.0 && st.v * st.v <= 2.0 * p.cut_in_decel * gap;
}

// Where the yielding agent's virtual leader stands now (gap from its front
// bumper, speed) and the strongest braking it spends on it: yield_decel when
// that suffices to fall in behind it, else cut_in_decel.
// Also whether the room is open yet: until it is, the yielding driver brakes
// at least at yield_decel, so that its answer shows within about a second
// (lateral merge: the IDM gap behind the ego's rear; merge: it would reach
// the merge point merge_slack after the ego; crossing: it could stop at half
// its yield_decel).
void virtual_leader(const SimLane& lane, const AgentParams& p, const AgentState& st,
                    const MrIdmModel& model, const EgoView& ego, const EgoConflict& conflict,
                    double* gap, double* v_virtual, double* cap, bool* open) {
  const double front = st.s + 0.5 * p.length;
  const double v = st.v;
  if (conflict.kind == ConflictKind::kLateral) {
    const Frenet fe = lane.center.project({ego.box.x, ego.box.y});
    double lon = 0.0, lat = 0.0;
    half_extents(ego.box, fe.heading, &lon, &lat);
    *gap = fe.s - lon - front;
    *v_virtual = std::max(0.0, ego.speed * std::cos(ego.box.heading - fe.heading));
    *open = *gap >= p.idm.min_gap + v * p.idm.time_headway;
  } else if (conflict.kind == ConflictKind::kMerge) {
    // The merger where it is along the lane (a ramp joins at a small angle).
    const double dist_e = std::max(conflict.s_route - ego.route_s, 0.0);
    *gap = lane.center.project({ego.box.x, ego.box.y}).s - 0.5 * ego.box.length - front;
    *v_virtual = ego.speed;
    const double t_ego =
        merger_arrival_time(dist_e, ego.speed, model.merger_accel, model.speed_floor);
    *open =
        (conflict.s_agent - front) / std::max(v, model.speed_floor) >= t_ego + model.merge_slack;
  } else {
    *gap = conflict.s_agent - 0.5 * ego.box.width - model.cross_clearance - front;
    *v_virtual = 0.0;
    *open = *gap > 0.0 && v * v <= p.yield_decel * *gap;
  }
  const double dv = std::max(v - *v_virtual, 0.0);
  *cap = *gap > 0.0 && dv * dv <= 2.0 * p.yield_decel * *gap ? p.yield_decel : p.cut_in_decel;
}

}  // namespace

AgentDecision decide_agent(const SimLane& lane, const AgentParams& p, const AgentState& st,
                           const MrIdmModel& model, const std::vector<VehicleSnapshot>& others,
                           std::int32_t self_id, const EgoPerception* ego,
                           const EgoConflict& conflict, double dt) {
  AgentDecision out;
  const double half_len = 0.5 * p.length;
  const double v = st.v;
  IdmParams idm = p.idm;  // blocking shortens the headway to the own (agent) leader only

  // Intent: cue, response (c > theta, fixed per agent), and the yield state.
  double a_virtual = kInf;
  if (ego != nullptr) {
    out.cued = intent_cue(lane, model, ego->seen, conflict, ego->self_s_seen, half_len);
    const bool answers = p.cooperativeness > p.response_threshold;
    const int release_steps = static_cast<int>(std::llround(model.yield_release_time / dt));
    out.cue_off_steps = out.cued ? 0 : st.cue_off_steps + 1;
    const bool in_lane = corridor_clearance(lane, ego->seen.box) < 0.0;
    const bool want =
        answers && !ego->seen.cleared &&
        (out.cued || (st.yielding && (in_lane || out.cue_off_steps <= release_steps))) &&
        yield_gate(lane, p, model, *ego, st, conflict);
    if (want) {
      double gap_v = kInf, v_virtual = 0.0, cap = p.yield_decel;
      bool open = false;
      virtual_leader(lane, p, st, model, ego->view, conflict, &gap_v, &v_virtual, &cap, &open);
      // Once the ego it lets in is physically coming into its lane, a
      // yielding driver brakes as hard as it must.
      if (corridor_clearance(lane, ego->now.box) < 0.0) cap = p.max_decel;
      a_virtual = std::max(idm_accel(p.idm, v, gap_v, v_virtual), -cap);
      if (!open) a_virtual = std::min(a_virtual, -p.yield_decel);
      out.mode = AgentMode::kYield;
      out.yielding = true;
    } else if (out.cued && !answers && conflict.kind != ConflictKind::kCross &&
               p.cooperativeness < model.block_threshold) {
      idm.time_headway *= model.block_headway_scale;
      out.mode = AgentMode::kBlock;
    } else if (out.cued) {
      out.mode = AgentMode::kIgnore;
    }
  }

  // Physical leaders: other agents at once, the ego after perception_time.
  double gap = kInf, v_lead = 0.0;
  out.leader_id = find_leader(lane, st.s, half_len, others, self_id, model.lateral_intrusion,
                              model.perception_range, &gap, &v_lead);
  double a = std::max(idm_accel(idm, v, gap, v_lead), -p.max_decel);
  if (ego != nullptr) {
    double gap_e = kInf, v_e = 0.0;
    const bool ahead = leads(lane, st.s, half_len, ego->now, model.lateral_intrusion,
                             model.perception_range, &gap_e, &v_e);
    out.ego_ahead_steps = ahead ? st.ego_ahead_steps + 1 : 0;
    const int seen_after = static_cast<int>(std::llround(p.perception_time / dt));
    const int follow_steps = static_cast<int>(std::llround(model.follow_time / dt));
    if (ahead && out.ego_ahead_steps > seen_after && gap_e < gap) {
      const double bound =
          out.ego_ahead_steps > seen_after + follow_steps ? p.max_decel : p.cut_in_decel;
      a = std::min(a, std::max(idm_accel(p.idm, v, gap_e, v_e), -bound));
      out.leader_id = ego->now.id;
      if (out.mode != AgentMode::kYield) out.mode = AgentMode::kFollowEgo;
    }
  }
  out.accel = std::clamp(std::min(a, a_virtual), -p.max_decel, p.idm.max_accel);
  return out;
}

}  // namespace aimppi::sim
