#include "aimppi/sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <string>

#include "aimppi/sim/random.hpp"

namespace aimppi::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;

Status check_value(const char* field, double v, double lo, double hi, bool open_lo = false) {
  const bool ok = std::isfinite(v) && (open_lo ? v > lo : v >= lo) && v <= hi;
  if (!ok) {
    return Status::format(StatusCode::kInvalidOption, "%s = %g: must be in %s%g, %g]", field, v,
                          open_lo ? "(" : "[", lo, hi);
  }
  return Status::ok();
}

Status check_range(const char* field, const Range& r, double lo, double hi, bool open_lo = false) {
  if (!(r.lo <= r.hi)) {
    return Status::format(StatusCode::kInvalidOption, "%s = [%g, %g]: lower bound exceeds upper",
                          field, r.lo, r.hi);
  }
  const bool ok = std::isfinite(r.lo) && std::isfinite(r.hi) &&
                  (open_lo ? r.lo > lo : r.lo >= lo) && r.hi <= hi;
  if (!ok) {
    return Status::format(StatusCode::kInvalidOption, "%s = [%g, %g]: must lie within %s%g, %g]",
                          field, r.lo, r.hi, open_lo ? "(" : "[", lo, hi);
  }
  return Status::ok();
}

double draw(Rng& rng, const Range& r) {
  return rng.uniform(r.lo, r.hi);
}

// Route arc length (box centre) where the ego's box first comes within
// `margin` of `lane`'s corridor, searching forward from s_from; NaN if never.
double first_intrusion(const Path& route, const VehicleParams& vp, const SimLane& lane,
                       double s_from, double s_to, double margin) {
  for (double s = s_from; s <= s_to; s += 0.05) {
    const Point2 c = route.point_at(s);
    const Box b{c.x, c.y, route.heading_at(s), vp.length, vp.width};
    if (lane.box_intrudes(b, -margin)) return s;
  }
  return std::nan("");
}

double first_clear(const Path& route, const VehicleParams& vp, const SimLane& lane, double s_from,
                   double s_to) {
  for (double s = s_from; s <= s_to; s += 0.05) {
    const Point2 c = route.point_at(s);
    const Box b{c.x, c.y, route.heading_at(s), vp.length, vp.width};
    if (!lane.box_intrudes(b, 0.0)) return s;
  }
  return std::nan("");
}

AgentParams draw_agent(Rng& rng, const AgentRanges& r) {
  double v[std::size(kAgentFields)];
  for (std::size_t i = 0; i < std::size(kAgentFields); ++i)
    v[i] = draw(rng, r.*kAgentFields[i].member);
  AgentParams p;
  p.idm.desired_speed = v[0];
  p.idm.time_headway = v[1];
  p.idm.min_gap = v[2];
  p.idm.max_accel = v[3];
  p.idm.comfortable_decel = v[4];
  p.cooperativeness = v[5];
  p.response_threshold = v[6];
  p.intent_reaction_time = v[7];
  p.perception_time = v[8];
  p.yield_decel = v[9];
  p.cut_in_decel = v[10];
  p.max_decel = v[11];
  p.length = v[12];
  p.width = v[13];
  return p;
}

SimLane make_lane(std::int32_t id, LaneType type, double width, double limit,
                  std::vector<Point2> pts, std::vector<std::int32_t> succ = {}) {
  SimLane l;
  l.id = id;
  l.type = type;
  l.width = width;
  l.speed_limit = limit;
  l.center = Path(std::move(pts));
  l.successors = std::move(succ);
  return l;
}

// Places a platoon on `lane`: agent 0 with its centre at s_front, the others
// behind it at the drawn bumper gaps.
void place_platoon(Rng& rng, const ScenarioConfig& c, const SimLane& lane, double s_front,
                   Scenario* sc) {
  double s = s_front;
  double prev_half = 0.0;
  for (int k = 0; k < c.traffic.count; ++k) {
    AgentSpec a;
    a.id = k + 1;
    a.lane_id = lane.id;
    a.params = draw_agent(rng, c.agents);
    const double gap = draw(rng, c.traffic.gap);
    const double ratio = draw(rng, c.traffic.initial_speed_ratio);
    if (k > 0) s -= prev_half + gap + 0.5 * a.params.length;
    a.s0 = s;
    a.v0 = ratio * a.params.idm.desired_speed;
    prev_half = 0.5 * a.params.length;
    sc->agents.push_back(a);
  }
}

double nominal_speed(const EgoOptions& e) {
  return std::max(0.5 * (e.initial_speed + e.target_speed), 0.5);
}

void build_adjacent(const ScenarioConfig& c, Rng& rng, Scenario* sc) {
  const double w = c.geometry.lane_width;
  const double x_end = c.geometry.ego_lane_length;
  const VehicleParams& vp = sc->vehicle;
  // Lane 1: the target lane; lane 2: the ego's lane, to the left, ending at x_end.
  sc->road.lanes.push_back(make_lane(1, LaneType::kMain, w, 13.9, {{-150.0, 0.0}, {400.0, 0.0}}));
  sc->road.lanes.push_back(make_lane(2, LaneType::kMain, w, 13.9, {{-150.0, w}, {x_end, w}}, {1}));
  sc->barriers.push_back(Box{x_end + 1.0, w, 0.0, 2.0, w});
  sc->ego_route = sc->road.lanes[0].center;
  sc->ego_start_lane = 2;
  sc->target_lane = 1;
  sc->conflict_lane = 1;
  sc->task = TaskKind::kMerge;
  sc->start_offset = w;
  sc->ego_start = EgoState{0.0, w, 0.0, c.ego.initial_speed, 0.0};
  const double x_center = vp.center_offset();
  sc->lane_end_s = sc->ego_route.project({x_end, 0.0}).s;
  sc->conflict_s = sc->lane_end_s;
  sc->merge_s = 0.0;
  // A waiting ego stops well before the lane end: changing lanes from
  // standstill takes some 10 m of travel.
  sc->hold_s = sc->lane_end_s - 12.0;
  sc->edge_s = sc->lane_end_s;
  sc->entry_s = 0.0;
  sc->clear_s = sc->lane_end_s;
  sc->ego_nominal_arrival = (x_end - x_center) / nominal_speed(c.ego);
  const double s_ego_center = sc->ego_route.project({x_center, 0.0}).s;
  place_platoon(rng, c, sc->road.lanes[0], s_ego_center + draw(rng, c.traffic.lead_offset), sc);
  for (auto& a : sc->agents) a.conflict = EgoConflict{ConflictKind::kLateral, 0.0, 0.0, 0.0};
}

void build_onramp(const ScenarioConfig& c, Rng& rng, Scenario* sc) {
  const double w = c.geometry.lane_width;
  const double th = c.geometry.ramp_angle * kPi / 180.0;
  const double rc = c.geometry.ramp_radius;
  const VehicleParams& vp = sc->vehicle;
  // Main lane along y = 0 (+x), merge point at the origin. The ramp comes from
  // below at angle th and joins tangentially through a right-hand arc.
  auto arc = arc_points({0.0, -rc}, rc, th, 0.0);
  const double arc_len = rc * th;
  const double straight = std::max(c.geometry.ramp_length - arc_len, 0.0) + 30.0;
  const Point2 a0 = arc.front();
  std::vector<Point2> ramp{{a0.x - straight * std::cos(th), a0.y - straight * std::sin(th)}};
  append_points(ramp, arc);
  sc->road.lanes.push_back(make_lane(1, LaneType::kMain, w, 13.9, {{-250.0, 0.0}, {250.0, 0.0}}));
  sc->road.lanes.push_back(make_lane(2, LaneType::kRamp, w, 11.1, ramp, {1}));
  std::vector<Point2> route = ramp;
  append_points(route, {{0.0, 0.0}, {250.0, 0.0}});
  sc->ego_route = Path(route);
  sc->ego_start_lane = 2;
  sc->target_lane = 1;
  sc->conflict_lane = 1;
  sc->task = TaskKind::kMerge;
  const double ramp_total = sc->road.lanes[1].center.length();
  sc->conflict_s = ramp_total;
  sc->merge_s = ramp_total;
  // The ego's box centre starts ramp_length before the merge point.
  const double s_center0 = ramp_total - c.geometry.ramp_length;
  const Point2 pc = sc->ego_route.point_at(s_center0);
  const double h0 = sc->ego_route.heading_at(s_center0);
  const double off = vp.center_offset();
  sc->ego_start =
      EgoState{pc.x - off * std::cos(h0), pc.y - off * std::sin(h0), h0, c.ego.initial_speed, 0.0};
  const double entry = first_intrusion(sc->ego_route, vp, sc->road.lanes[0], s_center0 - 60.0,
                                       ramp_total + 5.0, 0.0);
  sc->entry_s = std::isnan(entry) ? ramp_total : entry;
  sc->edge_s = sc->entry_s - c.geometry.edge_distance;
  sc->hold_s = sc->entry_s - c.geometry.hold_distance;
  sc->clear_s = ramp_total;
  sc->ego_nominal_arrival = c.geometry.ramp_length / nominal_speed(c.ego);
  // The front-most main-lane vehicle reaches the merge point arrival_offset
  // seconds after the ego's nominal arrival (front bumper at the merge point).
  const double merge_main = sc->road.lanes[0].center.project({0.0, 0.0}).s;
  const double offset = draw(rng, c.traffic.arrival_offset);
  place_platoon(rng, c, sc->road.lanes[0], 0.0, sc);
  const double shift_base = merge_main - sc->agents.front().s0;
  const double v_first = sc->agents.front().params.idm.desired_speed;
  const double shift = shift_base - v_first * std::max(sc->ego_nominal_arrival + offset, 0.0) -
                       0.5 * sc->agents.front().params.length;
  for (auto& a : sc->agents) {
    a.s0 += shift;
    a.conflict = EgoConflict{ConflictKind::kMerge, merge_main, sc->conflict_s, sc->entry_s};
  }
}

Status build_left_turn(const ScenarioConfig& c, Rng& rng, Scenario* sc) {
  const double w = c.geometry.lane_width;
  const double r = c.geometry.turn_radius;
  const double h = r - 0.5 * w;  // half size of the intersection box
  const VehicleParams& vp = sc->vehicle;
  const double far = 150.0;
  // 1 northbound approach (ends at the stop line y = -h), 2 southbound oncoming,
  // 3 left-turn connector, 4 westbound exit, 5 northbound through, 6 eastbound.
  sc->road.lanes.push_back(
      make_lane(1, LaneType::kMain, w, 13.9, {{0.5 * w, -h - far}, {0.5 * w, -h}}, {3, 5}));
  sc->road.lanes.push_back(
      make_lane(2, LaneType::kOncoming, w, 13.9, {{-0.5 * w, h + far}, {-0.5 * w, -h - far}}));
  auto arc = arc_points({-h, -h}, r, 0.5 * kPi, kPi);
  sc->road.lanes.push_back(make_lane(3, LaneType::kTurn, w, 8.3, arc, {4}));
  sc->road.lanes.push_back(
      make_lane(4, LaneType::kMain, w, 13.9, {{-h, 0.5 * w}, {-h - far, 0.5 * w}}));
  sc->road.lanes.push_back(
      make_lane(5, LaneType::kMain, w, 13.9, {{0.5 * w, -h}, {0.5 * w, h + far}}));
  sc->road.lanes.push_back(
      make_lane(6, LaneType::kMain, w, 13.9, {{-h - far, -0.5 * w}, {h + far, -0.5 * w}}));
  std::vector<Point2> route{{0.5 * w, -h - c.geometry.approach_length - 30.0}};
  append_points(route, arc);
  append_points(route, {{-h - far, 0.5 * w}});
  sc->ego_route = Path(route);
  sc->ego_start_lane = 1;
  sc->target_lane = 4;
  sc->conflict_lane = 2;
  sc->task = TaskKind::kTurn;
  const SimLane& oncoming = sc->road.lanes[1];
  const auto cp = find_conflict(sc->ego_route, oncoming.center);
  sc->conflict_s = cp ? cp->s_a : 0.0;
  // Ego's front bumper at the stop line minus approach_length.
  const double s_stop_center = sc->ego_route.project({0.5 * w, -h}).s - 0.5 * vp.length;
  const double s_center0 = s_stop_center - c.geometry.approach_length;
  const Point2 pc = sc->ego_route.point_at(s_center0);
  sc->ego_start = EgoState{pc.x, pc.y - vp.center_offset(), 0.5 * kPi, c.ego.initial_speed, 0.0};
  // A negative approach_length starts the ego inside the intersection (box
  // centre on the route, still facing north: pulled up to wait for a gap); it
  // must start outside the oncoming lane.
  const Box start_box{pc.x, pc.y, 0.5 * kPi, vp.length, vp.width};
  if (oncoming.box_intrudes(start_box, 0.0)) {
    return Status::format(StatusCode::kInvalidOption,
                          "geometry.approach_length = %g: the ego would start inside the "
                          "oncoming lane",
                          c.geometry.approach_length);
  }
  const double entry =
      first_intrusion(sc->ego_route, vp, oncoming, std::min(s_center0, s_stop_center) - 60.0,
                      sc->conflict_s + 1.0, 0.0);
  sc->entry_s = std::isnan(entry) ? sc->conflict_s : entry;
  sc->edge_s = sc->entry_s - c.geometry.edge_distance;
  // A waiting ego holds hold_distance before the entry, no farther than 2 m
  // past the stop line; an ego that starts past that point waits where it starts.
  const double hold = std::min(sc->entry_s - c.geometry.hold_distance, s_stop_center + 2.0);
  sc->hold_s = std::max(s_center0, hold);
  const double s_clr =
      first_clear(sc->ego_route, vp, oncoming, sc->conflict_s, sc->conflict_s + 30.0);
  sc->clear_s = std::isnan(s_clr) ? sc->conflict_s + vp.length : s_clr;
  sc->merge_s = sc->clear_s;
  sc->ego_nominal_arrival = (sc->conflict_s - s_center0) / nominal_speed(c.ego);
  const double s_conf_agent = cp ? cp->s_b : 0.0;
  const double offset = draw(rng, c.traffic.arrival_offset);
  place_platoon(rng, c, oncoming, 0.0, sc);
  const double v_first = sc->agents.front().params.idm.desired_speed;
  const double shift = s_conf_agent - sc->agents.front().s0 -
                       v_first * std::max(sc->ego_nominal_arrival + offset, 0.0) -
                       0.5 * sc->agents.front().params.length;
  for (auto& a : sc->agents) {
    a.s0 += shift;
    a.conflict = EgoConflict{ConflictKind::kCross, s_conf_agent, sc->conflict_s, sc->entry_s};
  }
  return Status::ok();
}

}  // namespace

const AgentField kAgentFields[14] = {
    {"desired_speed", &AgentRanges::desired_speed, 0.0, 40.0, true, "m/s"},
    {"time_headway", &AgentRanges::time_headway, 0.0, 5.0, false, "s"},
    {"min_gap", &AgentRanges::min_gap, 0.0, 10.0, false, "m"},
    {"max_accel", &AgentRanges::max_accel, 0.0, 6.0, true, "m/s^2"},
    {"comfortable_decel", &AgentRanges::comfortable_decel, 0.0, 6.0, true, "m/s^2"},
    {"cooperativeness", &AgentRanges::cooperativeness, 0.0, 1.0, false, ""},
    {"response_threshold", &AgentRanges::response_threshold, 0.0, 1.0, false, ""},
    {"intent_reaction_time", &AgentRanges::intent_reaction_time, 0.0, 2.0, false, "s"},
    {"perception_time", &AgentRanges::perception_time, 0.0, 2.0, false, "s"},
    {"yield_decel", &AgentRanges::yield_decel, 0.0, 10.0, true, "m/s^2"},
    {"cut_in_decel", &AgentRanges::cut_in_decel, 0.0, 12.0, true, "m/s^2"},
    {"max_decel", &AgentRanges::max_decel, 0.0, 12.0, true, "m/s^2"},
    {"length", &AgentRanges::length, 2.0, 20.0, false, "m"},
    {"width", &AgentRanges::width, 1.0, 3.5, false, "m"},
};

std::string_view to_string(ScenarioKind kind) {
  switch (kind) {
    case ScenarioKind::kAdjacentMerge:
      return "adjacent-merge";
    case ScenarioKind::kOnrampMerge:
      return "onramp-merge";
    case ScenarioKind::kLeftTurn:
      return "left-turn";
  }
  return "unknown";
}

std::optional<ScenarioKind> parse_scenario_kind(std::string_view name) {
  for (auto k :
       {ScenarioKind::kAdjacentMerge, ScenarioKind::kOnrampMerge, ScenarioKind::kLeftTurn}) {
    if (to_string(k) == name) return k;
  }
  return std::nullopt;
}

Status ScenarioConfig::validate() const {
  const auto& g = geometry;
  const auto& t = traffic;
  const auto& a = agents;
  Status s;
  if (!(s = check_value("time_limit", time_limit, 1.0, 300.0))) return s;
  if (!(s = check_value("geometry.lane_width", g.lane_width, 2.8, 4.5))) return s;
  if (!(s = check_value("geometry.ego_lane_length", g.ego_lane_length, 20.0, 300.0))) return s;
  if (!(s = check_value("geometry.ramp_length", g.ramp_length, 15.0, 200.0))) return s;
  if (!(s = check_value("geometry.ramp_angle", g.ramp_angle, 5.0, 60.0))) return s;
  if (!(s = check_value("geometry.ramp_radius", g.ramp_radius, 10.0, 200.0))) return s;
  if (!(s = check_value("geometry.approach_length", g.approach_length, -20.0, 150.0))) return s;
  if (!(s = check_value("geometry.turn_radius", g.turn_radius, 1.5 * g.lane_width, 40.0))) return s;
  if (!(s = check_value("geometry.hold_distance", g.hold_distance, 0.0, 50.0))) return s;
  if (!(s = check_value("geometry.edge_distance", g.edge_distance, 0.0, 20.0))) return s;
  if (!(g.hold_distance > model.intent_distance && g.edge_distance < model.intent_distance)) {
    return Status::format(StatusCode::kInvalidOption,
                          "geometry.hold_distance = %g, edge_distance = %g: must lie above and "
                          "below model.intent_distance = %g (a waiting ego gives no cue, one "
                          "pulled up at the edge does)",
                          g.hold_distance, g.edge_distance, model.intent_distance);
  }
  if (kind == ScenarioKind::kOnrampMerge &&
      g.ramp_radius * g.ramp_angle * kPi / 180.0 > g.ramp_length) {
    return Status::format(StatusCode::kInvalidOption,
                          "geometry.ramp_length = %g: must be >= the joining arc's length "
                          "ramp_radius * ramp_angle = %g m",
                          g.ramp_length, g.ramp_radius * g.ramp_angle * kPi / 180.0);
  }
  if (t.count < 1 || t.count > 12) {
    return Status::format(StatusCode::kInvalidOption, "traffic.count = %d: must be in [1, 12]",
                          t.count);
  }
  if (!(s = check_range("traffic.gap", t.gap, 2.0, 200.0))) return s;
  if (!(s = check_range("traffic.lead_offset", t.lead_offset, -100.0, 100.0))) return s;
  if (!(s = check_range("traffic.arrival_offset", t.arrival_offset, -10.0, 10.0))) return s;
  if (!(s = check_range("traffic.initial_speed_ratio", t.initial_speed_ratio, 0.0, 1.5))) return s;
  if (!(s = model.validate())) return s;
  for (const AgentField& f : kAgentFields) {
    const std::string name = std::string("agents.") + f.name;
    if (!(s = check_range(name.c_str(), a.*f.member, f.lo, f.hi, f.open_lo))) return s;
  }
  if (!(s = check_value("ego.initial_speed", ego.initial_speed, 0.0, 20.0))) return s;
  return check_value("ego.target_speed", ego.target_speed, 0.0, 25.0, true);
}

ScenarioConfig default_config(ScenarioKind kind) {
  // Contested by design (docs/simulator.md, section 4): dense target-lane
  // traffic in which a gap safe under constant-velocity prediction rarely
  // opens in time unless a driver yields.
  ScenarioConfig c;
  c.kind = kind;
  c.time_limit = 20.0;
  c.traffic.initial_speed_ratio = {0.9, 1.0};
  c.ego.initial_speed = 4.0;
  switch (kind) {
    case ScenarioKind::kAdjacentMerge:
      c.geometry.ego_lane_length = 60.0;
      c.traffic.count = 12;
      c.traffic.gap = {4.0, 9.0};
      c.traffic.lead_offset = {-2.0, 8.0};
      c.agents.desired_speed = {6.5, 8.0};
      c.agents.time_headway = {0.8, 1.4};
      c.ego.target_speed = 4.5;
      break;
    case ScenarioKind::kOnrampMerge:
      c.traffic.count = 10;
      c.traffic.gap = {4.0, 9.0};
      c.traffic.arrival_offset = {-4.0, -1.5};
      c.agents.desired_speed = {8.0, 10.0};
      c.agents.time_headway = {0.5, 0.9};
      c.agents.min_gap = {1.0, 2.0};
      c.ego.target_speed = 5.0;
      break;
    case ScenarioKind::kLeftTurn:
      c.geometry.approach_length = 15.0;
      c.traffic.count = 9;
      c.traffic.gap = {10.0, 25.0};
      c.traffic.arrival_offset = {-2.0, 0.0};
      c.agents.desired_speed = {8.0, 10.0};
      c.ego.target_speed = 6.0;
      break;
  }
  return c;
}

std::vector<ScenarioConfig> standard_runs(ScenarioKind kind, std::uint64_t base_seed, int runs) {
  std::vector<ScenarioConfig> out;
  for (int i = 0; i < runs; ++i) {
    ScenarioConfig c = default_config(kind);
    c.seed = base_seed + static_cast<std::uint64_t>(i);
    const double coop = runs > 1 ? 1.0 - static_cast<double>(i) / (runs - 1) : 1.0;
    c.agents.cooperativeness = {coop, coop};
    out.push_back(c);
  }
  return out;
}

std::vector<ScenarioConfig> drawn_runs(const ScenarioConfig& base, std::uint64_t base_seed,
                                       int runs) {
  std::vector<ScenarioConfig> out;
  for (int i = 0; i < runs; ++i) {
    ScenarioConfig c = base;
    c.seed = base_seed + static_cast<std::uint64_t>(i);
    out.push_back(c);
  }
  return out;
}

Status build_scenario(const ScenarioConfig& config, Scenario* out, const VehicleParams& vehicle) {
  if (Status s = config.validate(); !s) return s;
  if (Status s = vehicle.validate(); !s) return s;
  Scenario sc;
  sc.config = config;
  sc.vehicle = vehicle;
  Rng rng(mix_seed(config.seed, static_cast<std::uint64_t>(config.kind) + 1));
  switch (config.kind) {
    case ScenarioKind::kAdjacentMerge:
      build_adjacent(config, rng, &sc);
      break;
    case ScenarioKind::kOnrampMerge:
      build_onramp(config, rng, &sc);
      break;
    case ScenarioKind::kLeftTurn:
      if (Status s = build_left_turn(config, rng, &sc); !s) return s;
      break;
  }
  for (const auto& a : sc.agents) {
    if (Status s = a.params.validate(); !s) return s;
  }
  *out = std::move(sc);
  return Status::ok();
}

}  // namespace aimppi::sim
