// The three scenario families of the paper as seeded, parameterised builders,
// their JSON descriptions and the standard 20-run sets.
//
//   adjacent-merge  the ego drives in a lane that ends and must move into the
//                   occupied lane to its right (target lane, y = 0, +x).
//   onramp-merge    the ego comes down a ramp that joins the main lane at the
//                   merge point (origin) with main-lane vehicles approaching.
//   left-turn       the ego turns left at an intersection (centre at the
//                   origin) across a lane of oncoming traffic.
//
// Frames: a local world frame in metres. Agents drive along lane centrelines.
// Every random draw comes from Rng(config.seed) in a fixed order, so the same
// config gives the same scenario bit for bit.
// Thread-safety: functions are pure; Scenario is a value.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "aimppi/dynamics.hpp"
#include "aimppi/sim/agent.hpp"
#include "aimppi/sim/geometry.hpp"
#include "aimppi/sim/road.hpp"
#include "aimppi/status.hpp"

namespace aimppi::sim {

enum class ScenarioKind : std::uint8_t { kAdjacentMerge = 0, kOnrampMerge = 1, kLeftTurn = 2 };

// "adjacent-merge", "onramp-merge", "left-turn".
std::string_view to_string(ScenarioKind kind);
std::optional<ScenarioKind> parse_scenario_kind(std::string_view name);

// A closed interval sampled uniformly; lo == hi is a fixed value.
struct Range {
  double lo = 0.0;
  double hi = 0.0;
};

// Ranges of the per-agent parameters (see AgentParams), sampled per agent
// and independently of each other: the cooperativeness does not change how a
// driver drives before it is cued. Allowed bounds and units: kAgentFields.
struct AgentRanges {
  Range desired_speed{5.0, 8.0};         // m/s
  Range time_headway{1.0, 2.0};          // s
  Range min_gap{1.5, 3.0};               // m
  Range max_accel{1.0, 2.0};             // m/s^2
  Range comfortable_decel{1.5, 2.5};     // m/s^2
  Range cooperativeness{0.0, 1.0};       // c
  Range response_threshold{0.4, 0.6};    // theta: answers cues iff c > theta
  Range intent_reaction_time{0.3, 0.8};  // s
  Range perception_time{0.4, 1.0};       // s
  Range yield_decel{1.0, 2.0};           // m/s^2
  Range cut_in_decel{2.0, 4.0};          // m/s^2
  Range max_decel{6.0, 8.0};             // m/s^2
  Range length{4.3, 5.2};                // m
  Range width{1.8, 2.1};                 // m
};

// One row of the agents' field table: JSON name (scenario "agents"), member,
// allowed bounds (closed unless open_lo), unit. Drawn in this order.
struct AgentField {
  const char* name;
  Range AgentRanges::*member;
  double lo, hi;
  bool open_lo;
  const char* unit;
};
extern const AgentField kAgentFields[14];

struct TrafficOptions {
  int count = 4;                    // agents, 1..12
  Range gap{8.0, 14.0};             // m, bumper-to-bumper spacing at start, within [2, 200]
  Range lead_offset{8.0, 16.0};     // adjacent merge: front-most agent's centre ahead of the
                                    // ego's box centre, m, within [-100, 100]
  Range arrival_offset{-1.0, 1.0};  // on-ramp / left turn: front-most agent's arrival at the
                                    // conflict point minus the ego's nominal arrival, s, [-10, 10]
  Range initial_speed_ratio{0.8,
                            1.0};  // agents start at this fraction of their desired speed, [0, 1.5]
};

struct EgoOptions {
  double initial_speed = 4.0;  // m/s, [0, 20]
  double target_speed = 6.0;   // m/s, (0, 25]
};

struct GeometryOptions {
  double lane_width = 3.5;        // m, [2.8, 4.5]
  double ego_lane_length = 70.0;  // adjacent merge: ego start to the end of its lane, m, [20, 300]
  double ramp_length = 40.0;  // on-ramp: ego start to the merge point along the ramp, m, [15, 200]
  double ramp_angle = 25.0;   // on-ramp: angle of the ramp to the main lane, degrees, [5, 60]
  double ramp_radius = 30.0;  // on-ramp: radius of the arc joining the main lane, m, [10, 200]
  double approach_length = 25.0;  // left turn: ego start to the stop line, m, [-20, 150];
                                  // negative: past it along the turn, facing north, and the
                                  // start box must be outside the oncoming lane
  double turn_radius = 9.0;       // left turn: radius of the turn, m, [1.5 lane_width, 40]
  // On-ramp and left turn, along the ego's route before the point where its
  // box enters the conflict lane's corridor: a waiting ego holds hold_distance
  // before it, m, [0, 50], more than model.intent_distance (waiting is not a
  // cue); a probing one creeps to edge_distance before it, m, [0, 20], less
  // than model.intent_distance (pulled up at the edge: a cue).
  double hold_distance = 3.0;
  double edge_distance = 0.5;
};

struct ScenarioConfig {
  ScenarioKind kind = ScenarioKind::kAdjacentMerge;
  std::uint64_t seed = 1;
  double time_limit = 20.0;  // s, [1, 300]
  GeometryOptions geometry;
  TrafficOptions traffic;
  AgentRanges agents;
  EgoOptions ego;
  MrIdmModel model;
  Status validate() const;
};

// The documented defaults of each family (time limits, speeds, counts differ;
// see docs/simulator.md). `seed` is left at 1.
ScenarioConfig default_config(ScenarioKind kind);

// The standard 20-run set: default geometry, seeds base_seed + i, and every
// agent's cooperativeness fixed at c_i = 1 - i/19 (run 0 fully cooperative,
// run 19 fully non-cooperative), as in the paper's evaluation.
std::vector<ScenarioConfig> standard_runs(ScenarioKind kind, std::uint64_t base_seed = 1000,
                                          int runs = 20);
// The drawn sets: `base` at seeds base_seed + i with every agent's
// cooperativeness drawn on its own from base's range (default U[0, 1]). The
// reported sets use seeds 3000-3099 (docs/simulator.md); tuning used others.
inline constexpr std::uint64_t kDrawnBaseSeed = 3000;
std::vector<ScenarioConfig> drawn_runs(const ScenarioConfig& base,
                                       std::uint64_t base_seed = kDrawnBaseSeed, int runs = 100);

struct AgentSpec {
  std::int32_t id = 1;       // ego is 0
  std::int32_t lane_id = 0;  // the lane it follows
  AgentParams params;
  double s0 = 0.0;       // initial arc length of its box centre along the lane
  double v0 = 0.0;       // initial speed
  EgoConflict conflict;  // the ego's conflict with this agent's lane
};

// What counts as the task done.
enum class TaskKind : std::uint8_t { kMerge = 0, kTurn = 1 };

// A built scenario: everything the world, the ego's controllers and the
// metrics need. Route arc lengths refer to the ego's *box centre* projected on
// ego_route.
struct Scenario {
  ScenarioConfig config;
  VehicleParams vehicle;  // the ego's geometry and limits
  Road road;
  std::vector<Box> barriers;  // static obstacles (the end of the ego's lane)
  std::vector<AgentSpec> agents;
  EgoState ego_start;
  Path ego_route;  // the ego's target path (what a planner tracks)
  std::int32_t ego_start_lane = 0;
  std::int32_t target_lane = 0;    // lane the ego must end up in
  std::int32_t conflict_lane = 0;  // lane whose traffic the ego interacts with
  TaskKind task = TaskKind::kMerge;
  double start_offset = 0.0;  // lateral offset of the ego's start lane from ego_route, m
  double conflict_s = 0.0;    // route s of the conflict point (adjacent merge: lane end)
  double hold_s = 0.0;        // route s where a waiting ego's box stays clear of the conflict lane
                              // (geometry.hold_distance; adjacent merge: 12 m before the lane end)
  double edge_s = 0.0;        // route s geometry.edge_distance before entry_s (the probe's
                              // creep target; adjacent merge: the lane end)
  double entry_s = 0.0;       // route s where the box first enters the conflict lane's corridor
  double clear_s = 0.0;       // left turn: route s beyond which the box is clear of it
  double lane_end_s = 0.0;    // adjacent merge: route s of the end of the ego's lane
  double merge_s = 0.0;       // merges: route s from which the ego may count as merged
  double ego_nominal_arrival = 0.0;  // s, the ego's nominal time to the conflict point
};

// Builds the scenario of `config` (validated first; an invalid config, or a
// geometry the family cannot place, such as a left-turn start inside the
// oncoming lane, yields a status naming it and leaves *out untouched).
Status build_scenario(const ScenarioConfig& config, Scenario* out,
                      const VehicleParams& vehicle = VehicleParams());

// JSON description (see scenarios/*.json). Every field is optional and
// defaults to default_config(kind); unknown fields, wrong types and values out
// of range are errors that name the field (e.g. "geometry.lane_width") and the
// constraint. Ranges are written as [lo, hi] or as one number (fixed value).
Status scenario_from_json(std::string_view text, ScenarioConfig* out);
// `base` supplies the defaults; the JSON's "scenario" field, when present,
// must name base.kind.
Status scenario_from_json(std::string_view text, const ScenarioConfig& base, ScenarioConfig* out);
std::string scenario_to_json(const ScenarioConfig& config);

}  // namespace aimppi::sim
