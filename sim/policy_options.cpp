// Names, options, defaults and seeded draws of the built-in ego policies, and
// the task a controller is reset with.
#include <cmath>

#include "aimppi/sim/controller.hpp"

namespace aimppi::sim {

namespace {
constexpr PolicyKind kAllPolicies[] = {PolicyKind::kLaneFollow, PolicyKind::kGapAccept,
                                       PolicyKind::kProbe,      PolicyKind::kWait,
                                       PolicyKind::kRandom,     PolicyKind::kOverconfident};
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
    case PolicyKind::kOverconfident:
      return "overconfident";
  }
  return "unknown";
}

std::optional<PolicyKind> parse_policy_kind(std::string_view name) {
  for (auto k : kAllPolicies) {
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
           {"nudge", nudge, false},
           {"creep_speed", creep_speed, true},
           {"creep_distance", creep_distance, false},
           {"probe_critical_gap", probe_critical_gap, false},
           {"yield_detect_decel", yield_detect_decel, true},
           {"stop_decel", stop_decel, true},
           {"stop_reaction", stop_reaction, false},
           {"merge_margin", merge_margin, false},
           {"merge_accel", merge_accel, true},
           {"quiet_time", quiet_time, false},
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
  if (kind == PolicyKind::kWait) {
    o.critical_gap = 3.5;
    o.indicate_offset = 0.0;
  }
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
  const double indicate = rng.uniform(0.15, 0.4);
  if (kind != PolicyKind::kWait) o.indicate_offset = indicate;
  o.probe_start = rng.uniform(0.0, 0.5 * time_limit);
  o.nudge = rng.uniform(0.4, 1.4);
  o.creep_speed = rng.uniform(0.8, 2.5);
  o.creep_distance = rng.uniform(0.0, 1.5);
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
  t.edge_s = sc.edge_s;
  t.entry_s = sc.entry_s;
  t.conflict_point = sc.ego_route.point_at(sc.conflict_s);
  t.barriers = sc.barriers;
  t.vehicle = sc.vehicle;
  t.dt = 0.1;
  t.time_limit = sc.config.time_limit;
  return t;
}

Status act_checked(EgoController& controller, const Observation& obs, Control* u,
                   ControllerReport* report) {
  if (Status s = controller.act(obs, u, report); !s) {
    return Status::format(s.code(), "controller '%s' at t = %.1f s: %s", controller.name().c_str(),
                          obs.time, std::string(s.message()).c_str());
  }
  if (!std::isfinite(u->accel) || !std::isfinite(u->steering_rate)) {
    return Status::format(StatusCode::kInvalidInput,
                          "controller '%s' at t = %.1f s: non-finite control (%g, %g)",
                          controller.name().c_str(), obs.time, u->accel, u->steering_rate);
  }
  return Status::ok();
}

}  // namespace aimppi::sim
