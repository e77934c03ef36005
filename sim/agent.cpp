#include "aimppi/sim/agent.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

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
}  // namespace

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
  if (!(cooperativeness >= 0.0 && cooperativeness <= 1.0))
    return Status::format(StatusCode::kInvalidOption,
                          "agent.cooperativeness = %g: must be in [0, 1]", cooperativeness);
  if (!(reaction_time >= 0.0 && reaction_time <= 2.0))
    return Status::format(StatusCode::kInvalidOption, "agent.reaction_time = %g: must be in [0, 2]",
                          reaction_time);
  if (!finite_pos(max_decel))
    return Status::format(StatusCode::kInvalidOption, "agent.max_decel = %g: must be > 0",
                          max_decel);
  if (!finite_pos(yield_decel))
    return Status::format(StatusCode::kInvalidOption, "agent.yield_decel = %g: must be > 0",
                          yield_decel);
  if (!(length > 0.5 && length < 30.0))
    return Status::format(StatusCode::kInvalidOption, "agent.length = %g: must be in (0.5, 30)",
                          length);
  if (!(width > 0.3 && width < 5.0))
    return Status::format(StatusCode::kInvalidOption, "agent.width = %g: must be in (0.3, 5)",
                          width);
  return Status::ok();
}

Status MrIdmModel::validate() const {
  const struct {
    const char* name;
    double v;
  } nonneg[] = {{"lateral_intrusion", lateral_intrusion},
                {"attention_distance", attention_distance},
                {"intent_gap", intent_gap},
                {"intent_lateral_speed", intent_lateral_speed},
                {"yield_hysteresis", yield_hysteresis},
                {"block_threshold", block_threshold},
                {"cross_clearance", cross_clearance},
                {"merger_accel", merger_accel}};
  for (const auto& f : nonneg) {
    if (!finite_nonneg(f.v))
      return Status::format(StatusCode::kInvalidOption, "model.%s = %g: must be >= 0", f.name, f.v);
  }
  if (!finite_pos(lateral_speed_floor))
    return Status::format(StatusCode::kInvalidOption, "model.lateral_speed_floor = %g: must be > 0",
                          lateral_speed_floor);
  if (!finite_pos(speed_floor))
    return Status::format(StatusCode::kInvalidOption, "model.speed_floor = %g: must be > 0",
                          speed_floor);
  if (!(block_headway_scale > 0.0 && block_headway_scale <= 1.0))
    return Status::format(StatusCode::kInvalidOption,
                          "model.block_headway_scale = %g: must be in (0, 1]", block_headway_scale);
  if (!finite_pos(perception_range))
    return Status::format(StatusCode::kInvalidOption, "model.perception_range = %g: must be > 0",
                          perception_range);
  return Status::ok();
}

std::int32_t find_leader(const SimLane& lane, double s_center, double half_length,
                         const std::vector<VehicleSnapshot>& others, std::int32_t self_id,
                         double intrusion, double range, double* gap, double* v_lead) {
  std::int32_t best = -1;
  *gap = kInf;
  *v_lead = 0.0;
  for (const auto& o : others) {
    if (o.id == self_id) continue;
    const Frenet f = lane.center.project({o.box.x, o.box.y});
    if (f.s <= s_center || f.s - s_center > range) continue;
    double half_lon = 0.0, half_lat = 0.0;
    half_extents(o.box, f.heading, &half_lon, &half_lat);
    if (std::abs(f.d) - half_lat >= 0.5 * lane.width - intrusion) continue;
    // A crossing or opposing vehicle leads only once its centre is past our
    // front bumper: otherwise two vehicles side by side in a crossing would
    // each wait for the other forever.
    if (std::cos(o.box.heading - f.heading) < 0.866 && f.s <= s_center + half_length) continue;
    const double g = f.s - half_lon - (s_center + half_length);
    if (g < *gap) {
      *gap = g;
      *v_lead = std::max(0.0, o.speed * std::cos(o.box.heading - f.heading));
      best = o.id;
    }
  }
  return best;
}

AgentDecision decide_agent(const SimLane& lane, const AgentParams& p, const AgentState& st,
                           const MrIdmModel& model, const std::vector<VehicleSnapshot>& vehicles,
                           std::int32_t self_id, std::int32_t ego_id, const EgoView* ego,
                           const EgoConflict& conflict) {
  AgentDecision out;
  const double half_len = 0.5 * p.length;
  const double front = st.s + half_len;
  const double v = st.v;
  IdmParams idm = p.idm;

  // The cooperativeness rule: times to the conflict for the ego (t_ego) and
  // this agent (t_self), and where the virtual leader stands if it yields.
  double a_virtual = kInf;
  if (ego != nullptr && conflict.kind != ConflictKind::kNone && !ego->cleared) {
    bool candidate = false;
    double t_ego = kInf, t_self = kInf, gap_v = kInf, v_virtual = 0.0;
    if (conflict.kind == ConflictKind::kLateral) {
      const Frenet fe = lane.center.project({ego->box.x, ego->box.y});
      const Frenet fb = lane.center.project({ego->box_before.x, ego->box_before.y});
      double lon = 0.0, lat = 0.0, lon_b = 0.0, lat_b = 0.0;
      half_extents(ego->box, fe.heading, &lon, &lat);
      half_extents(ego->box_before, fb.heading, &lon_b, &lat_b);
      const double g = std::abs(fe.d) - lat - 0.5 * lane.width;  // > 0: outside the lane
      const double g_before = std::abs(fb.d) - lat_b - 0.5 * lane.width;
      const double v_lat = (g_before - g) / 0.3;  // toward the lane
      const double gap_front = fe.s + lon - front;
      candidate = (g < model.intent_gap || v_lat > model.intent_lateral_speed) &&
                  std::abs(fe.s - st.s) < model.attention_distance && gap_front > 0.0;
      if (candidate) {
        t_ego = std::max(g, 0.0) / std::max(v_lat, model.lateral_speed_floor);
        t_self = gap_front / std::max(v, model.speed_floor);
        gap_v = fe.s - lon - front;
        v_virtual = std::max(0.0, ego->speed * std::cos(ego->box.heading - fe.heading));
      }
    } else {
      const double dist_e = conflict.s_route - ego->route_s;
      const double dist_a = conflict.s_agent - front;
      candidate = dist_e < model.attention_distance && dist_a > 0.0 &&
                  dist_a < model.attention_distance + model.perception_range;
      if (candidate) {
        // Time to cover dist_e speeding up at merger_accel from the ego's speed.
        const double d = std::max(dist_e, 0.0);
        const double ve = std::max(ego->speed, 0.0);
        t_ego = model.merger_accel > 0.0
                    ? (std::sqrt(ve * ve + 2.0 * model.merger_accel * d) - ve) / model.merger_accel
                    : d / std::max(ve, model.speed_floor);
        t_self = dist_a / std::max(v, model.speed_floor);
        if (conflict.kind == ConflictKind::kMerge) {
          gap_v = conflict.s_agent - dist_e - 0.5 * ego->box.length - front;
          v_virtual = ego->speed;
        } else {
          const double s_stop = conflict.s_agent - 0.5 * ego->box.width - model.cross_clearance;
          gap_v = s_stop - front;
          v_virtual = 0.0;
          // An agent that cannot stop comfortably before the crossing goes on
          // (unless it is already yielding): yielding would only park it in the
          // conflict zone.
          const bool feasible = gap_v > 0.0 && (v * v / (2.0 * gap_v) <= p.yield_decel ||
                                                st.mode == AgentMode::kYield);
          if (!feasible) t_self = 0.0;
        }
      }
    }
    if (candidate) {
      const double h = st.mode == AgentMode::kYield ? 1.0 + model.yield_hysteresis : 1.0;
      if (t_ego < p.cooperativeness * t_self * h) {
        a_virtual = std::max(idm_accel(idm, v, gap_v, v_virtual), -p.yield_decel);
        out.mode = AgentMode::kYield;
      } else if (conflict.kind == ConflictKind::kLateral &&
                 p.cooperativeness < model.block_threshold) {
        idm.time_headway *= model.block_headway_scale;
        out.mode = AgentMode::kBlock;
      } else {
        out.mode = AgentMode::kIgnore;
      }
    }
  }

  double gap = kInf, v_lead = 0.0;
  out.leader_id = find_leader(lane, st.s, half_len, vehicles, self_id, model.lateral_intrusion,
                              model.perception_range, &gap, &v_lead);
  if (out.leader_id == ego_id && out.leader_id >= 0 && out.mode != AgentMode::kYield) {
    out.mode = AgentMode::kFollowEgo;
  }
  const double a_lead = std::max(idm_accel(idm, v, gap, v_lead), -p.max_decel);
  out.accel = std::clamp(std::min(a_lead, a_virtual), -p.max_decel, p.idm.max_accel);
  return out;
}

}  // namespace aimppi::sim
