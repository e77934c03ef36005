// Agents of the simulator: the Intelligent Driver Model (IDM) along a lane
// path plus an MR-IDM-like interaction model (a stand-in: MR-IDM's own
// equations are not public) in which a driver's hidden cooperativeness c
// decides how it answers the ego's intent. The equations are written out in
// docs/simulator.md, section 2; in short:
//
//   a_IDM(v, s, v_l) = a [1 - (v/v0)^delta - (s*/s)^2],
//   s* = s0 + max(0, v T + v (v - v_l) / (2 sqrt(a b)))          (s floored at 0.1 m)
//
// * Physical rule (every driver, whatever c): a vehicle ahead whose box
//   intrudes the lane corridor is a leader. Other agents lead at once (they
//   are already followed; emergency braking up to max_decel). The ego counts
//   only after it has been in the corridor ahead for perception_time, then
//   with braking bounded by cut_in_decel until it has led for follow_time.
// * Intent cues: the ego indicates (lateral merge), pulls up to the edge of
//   the agent's lane (within intent_distance of entering it along its route),
//   or approaches it on a path that reaches the lane within projection_time.
//   A driver sees the cue intent_reaction_time late.
// * Response: a driver answers cues iff c > response_threshold (theta, drawn
//   once per agent): it yields (the ego becomes a virtual leader, braking at
//   most yield_decel) while the cue lasts and yield_release_time after.
//   Drivers that do not answer ignore the cue; those with c below
//   block_threshold close the gap to their own leader (block).
// * Before any cue, drivers of every c drive alike: c acts only through the
//   response to a cue.
//
// Units: metres, seconds, m/s, m/s^2. Thread-safety: pure functions on values.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "aimppi/sim/geometry.hpp"
#include "aimppi/sim/road.hpp"
#include "aimppi/status.hpp"

namespace aimppi::sim {

struct IdmParams {
  double desired_speed = 8.0;      // v0, m/s, > 0
  double time_headway = 1.5;       // T, s, >= 0
  double min_gap = 2.0;            // s0, m, >= 0
  double max_accel = 1.5;          // a, m/s^2, > 0
  double comfortable_decel = 2.0;  // b, m/s^2, > 0
  double exponent = 4.0;           // delta, > 0
  Status validate() const;
};

inline constexpr double kIdmMinGap =
    0.1;  // m: gaps below this are treated as this (no division by 0)

// IDM acceleration behind a leader at bumper-to-bumper `gap` driving at
// `v_lead` (pass gap = +infinity for a free road). Not clamped.
double idm_accel(const IdmParams& p, double v, double gap, double v_lead);
// The free-road term a [1 - (v/v0)^delta].
double idm_free_accel(const IdmParams& p, double v);

// Per-agent parameters, sampled per agent from the scenario's ranges
// (AgentRanges); none of them depends on the cooperativeness.
struct AgentParams {
  IdmParams idm;
  double cooperativeness = 0.5;       // c in [0, 1], hidden from the ego
  double response_threshold = 0.5;    // theta in [0, 1]: answers intent cues iff c > theta
  double intent_reaction_time = 0.5;  // s, [0, 2]: the intent rule sees the ego this late
  double perception_time = 0.7;       // s, [0, 2]: the ego newly in the lane ahead leads
                                      // only after this long
  double yield_decel = 1.5;           // m/s^2, (0, 10]: strongest braking when yielding
  double cut_in_decel = 3.0;          // m/s^2, (0, 12]: strongest braking for the ego newly
                                      // in the lane ahead (until it has led follow_time);
                                      // yield_decel <= cut_in_decel <= max_decel
  double max_decel = 7.0;             // m/s^2, (0, 12]: emergency braking for a vehicle it
                                      // already follows (other agents, the ego after follow_time)
  double length = 4.8;                // m
  double width = 2.0;                 // m
  Status validate() const;
};

// Constants of the interaction model shared by all agents (scenario JSON
// "model"): defaults here, bounds and units in kModelFields.
struct MrIdmModel {
  double lateral_intrusion = 0.5;     // m: a box this far inside the corridor is physically there
                                      // (about where it enters the path a 2 m wide car sweeps)
  double attention_distance = 40.0;   // m: cues count while the ego is this close to the
                                      // conflict point (lateral merge: to the agent)
  double intent_gap = 0.6;            // m: lateral merge: the ego's box this close to the lane
                                      // boundary is a cue (indicating)
  double intent_lateral_speed = 0.2;  // m/s: lateral merge: moving toward the lane this fast
  double intent_distance = 1.0;       // m: merge, crossing: the ego this close along its route
                                      // to entering the corridor is a cue (pulled up at the edge)
  double projection_time = 3.0;       // s: approach cue: the ego's path at constant
                                      // acceleration reaches the corridor within this time
  double speed_floor = 0.1;           // m/s: floor of speeds in times to the conflict
  double merger_accel = 1.5;          // m/s^2: the ego's time to the conflict assumes it
                                      // speeds up at this rate
  double merge_slack = 1.5;           // s: merge: yield only if t_ego < t_self + slack
  double yield_release_time = 1.5;    // s: a yielding driver goes on yielding this long after
                                      // the cue was last seen
  double block_threshold = 0.2;       // c below this: close the gap to the own leader while
                                      // cued (merges), time headway scaled by block_headway_scale
  double block_headway_scale = 0.6;   // (0, 1]
  double cross_clearance = 2.0;       // m: a yielding crossing driver stops this far (plus
                                      // half the ego width) before the crossing
  double perception_range = 100.0;    // m: vehicles farther along the lane are ignored
  double follow_time = 2.0;           // s: after leading this long the ego is an established
                                      // leader (emergency braking applies)
  Status validate() const;
};

// One row of the model's field table: JSON name, member, default, bounds
// (closed unless `open_lo`), unit. validate(), the scenario JSON reader and
// writer and docs/simulator.md use it.
struct ModelField {
  const char* name;
  double MrIdmModel::*member;
  double lo, hi;
  bool open_lo;
  const char* unit;
};
extern const ModelField kModelFields[15];

// What an agent does with respect to the ego at one step (logged per step; a
// label for analysis, never shown to the ego's controller).
enum class AgentMode : std::uint8_t {
  kFree = 0,       // the ego plays no role
  kYield = 1,      // answers a cue: the ego is a virtual leader
  kFollowEgo = 2,  // the ego is a physical leader (in the lane ahead, perceived)
  kBlock = 3,      // cued, does not answer, closes the gap (c < block_threshold)
  kIgnore = 4,     // cued, does not answer
};

// Ids: the ego is 0, agents are >= 1, static obstacle b (a barrier) is
// kBarrierId0 - b; -1 means "none".
inline constexpr std::int32_t kBarrierId0 = -100;

// A vehicle as the agents perceive it.
struct VehicleSnapshot {
  std::int32_t id = 0;
  Box box;
  double speed = 0.0;  // m/s along box.heading
};

// The ego as one agent's intent rule sees it (delayed by intent_reaction_time).
struct EgoView {
  Box box;                 // at t - intent_reaction_time
  Box box_before;          // up to 0.3 s earlier still (lateral speed, speed change)
  double before_dt = 0.3;  // s from box_before to box (> 0; shorter at the start)
  double speed = 0.0;      // m/s
  double accel = 0.0;      // m/s^2, speed change over before_dt
  double route_s = 0.0;    // arc length of the box centre along the ego's route
  bool cleared = false;    // the ego has passed the conflict with its whole box
};

// The ego's conflict with one agent's path, fixed by the scenario.
struct EgoConflict {
  ConflictKind kind = ConflictKind::kNone;
  double s_agent = 0.0;  // arc length of the conflict point along the agent's path
  double s_route = 0.0;  // ... along the ego's route
  double s_entry = 0.0;  // route s at which the ego's box first enters the agent's corridor
};

// An agent's motion state and what it remembers between steps.
struct AgentState {
  double s = 0.0;  // arc length of the box centre along the agent's path
  double v = 0.0;  // m/s
  double a = 0.0;  // m/s^2 applied over the last step
  AgentMode mode = AgentMode::kFree;
  int ego_ahead_steps = 0;  // consecutive steps the ego has been in the corridor ahead
  int cue_off_steps = 0;    // steps since a cue was last seen (while yielding)
  bool yielding = false;
};

struct AgentDecision {
  double accel = 0.0;
  AgentMode mode = AgentMode::kFree;
  std::int32_t leader_id = -1;  // physical leader acted on (-1: none; 0: the ego)
  bool cued = false;            // an intent cue was seen this step
  int ego_ahead_steps = 0;      // memory for the next step (see AgentState)
  int cue_off_steps = 0;
  bool yielding = false;
};

// Whether `view` shows the ego signalling the intent to enter `lane` (the
// cue of docs/simulator.md section 2), for an agent whose box centre is at
// arc length `agent_s`. Whether the agent answers is decide_agent's matter.
bool intent_cue(const SimLane& lane, const MrIdmModel& model, const EgoView& view,
                const EgoConflict& conflict, double agent_s, double agent_half_length);

// What one agent perceives of the ego at a step. The intent rule decides on
// the picture intent_reaction_time old (the ego then, and the agent itself
// then); the virtual leader it then follows, and the physical rule, use the
// ego now.
struct EgoPerception {
  VehicleSnapshot now;       // the ego's box and speed now (physical rule)
  EgoView view;              // the ego now (virtual-leader geometry)
  EgoView seen;              // the ego intent_reaction_time ago (intent rule)
  double self_s_seen = 0.0;  // this agent's box centre arc length then
  double self_v_seen = 0.0;  // its speed then, m/s
};

// One agent's acceleration for the next step, and its memory.
// `others` holds the other agents and the static obstacles (entries with
// id == self_id are skipped); `ego` is null when there is no ego. dt is the
// step, s.
AgentDecision decide_agent(const SimLane& lane, const AgentParams& p, const AgentState& st,
                           const MrIdmModel& model, const std::vector<VehicleSnapshot>& others,
                           std::int32_t self_id, const EgoPerception* ego,
                           const EgoConflict& conflict, double dt);

// The physical-leader search: nearest box ahead on `lane` (intruding by more
// than `intrusion`; a crossing or opposing box, more than 30 degrees off the
// lane, only once its centre is past our front bumper) within `range` of the
// position s_center; returns its id (-1: none) and fills the bumper gap and
// the leader's speed along the lane.
std::int32_t find_leader(const SimLane& lane, double s_center, double half_length,
                         const std::vector<VehicleSnapshot>& others, std::int32_t self_id,
                         double intrusion, double range, double* gap, double* v_lead);

// Signed lateral clearance of `box` to the corridor of `lane` (|d| < w/2):
// > 0 outside (metres to the boundary), < 0 inside by that much.
double corridor_clearance(const SimLane& lane, const Box& box);

// How an agent's merge gate estimates a merger's arrival: the time to cover
// d metres (clamped at 0) from speed v speeding up at `accel` (m/s^2,
// uncapped), or at max(v, speed_floor) when accel <= 0. Seconds.
double merger_arrival_time(double d, double v, double accel, double speed_floor);

}  // namespace aimppi::sim
