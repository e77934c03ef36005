// Agents of the simulator: the Intelligent Driver Model (IDM) along a lane
// path plus an MR-IDM-like cooperativeness rule (a stand-in: MR-IDM's own
// equations are not public). The equations are written out in
// docs/simulator.md; in short:
//
//   a_IDM(v, s, v_l) = a [1 - (v/v0)^delta - (s*/s)^2],
//   s* = s0 + max(0, v T + v (v - v_l) / (2 sqrt(a b)))          (s floored at 0.1 m)
//
// Each agent follows the nearest leader on its lane: any vehicle whose box
// intrudes into the lane corridor by more than `lateral_intrusion` (lateral
// awareness: a vehicle partly in the lane counts), ahead of the agent. The
// ego, when it is a merger or turner (see MrIdmModel), becomes a *virtual*
// leader iff  t_ego < c * t_self  (times to the conflict point; c in [0, 1]
// is the agent's hidden cooperativeness): c = 0 never yields, c = 1 yields
// whenever the ego would get there first. The agent applies
// min(a_leader, a_virtual), clamped to [-max_decel, a] (the virtual part to
// [-yield_decel, a]); speed stays >= 0.
//
// Units: metres, seconds, m/s, m/s^2. Thread-safety: pure functions on values.
#pragma once

#include <cstdint>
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

// Per-agent parameters (sampled per agent from the scenario's ranges).
struct AgentParams {
  IdmParams idm;
  double cooperativeness = 0.5;  // c in [0, 1], hidden from the ego
  double reaction_time = 0.3;    // s, delay of the ego state the yield decision sees, [0, 2]
  double max_decel = 7.0;        // m/s^2, strongest braking for a physical leader, > 0
  double yield_decel = 3.0;      // m/s^2, strongest braking when yielding (virtual leader), > 0
  double length = 4.8;           // m
  double width = 2.0;            // m
  Status validate() const;
};

// Constants of the MR-IDM-like rule shared by all agents.
struct MrIdmModel {
  double lateral_intrusion = 0.2;  // m: a box this far inside the lane corridor is a leader
  double attention_distance =
      40.0;                 // m: the ego is a merger/turner when this close to the conflict
  double intent_gap = 0.6;  // m: an adjacent ego whose box edge is within this of the
                            // lane boundary indicates a lane change
  double intent_lateral_speed = 0.2;  // m/s: ... or that moves toward the lane at least this fast
  double lateral_speed_floor = 0.3;   // m/s: floor of the lateral speed in the time to enter
  double speed_floor = 0.1;           // m/s: floor of the agent's speed in its time to the conflict
  double merger_accel = 1.5;          // m/s^2: the ego's time to the conflict assumes it speeds up
                                      // at this rate (a waiting ego still "arrives" eventually)
  double yield_hysteresis = 0.25;     // keep yielding while t_ego < c t_self (1 + h)
  double block_threshold = 0.2;       // c below this: close the gap to the leader while the ego
                                      // indicates (time headway scaled by block_headway_scale)
  double block_headway_scale = 0.6;
  double cross_clearance = 2.0;     // m: stop this far (plus half the ego width) before a crossing
  double perception_range = 100.0;  // m: vehicles farther along the lane are ignored
  Status validate() const;
};

// What an agent does with respect to the ego at one step (logged per step; a
// label for analysis, never shown to the ego's controller).
enum class AgentMode : std::uint8_t {
  kFree = 0,       // the ego plays no role
  kYield = 1,      // the ego is a virtual leader by the cooperativeness rule
  kFollowEgo = 2,  // the ego is a physical leader (partly in the lane ahead)
  kBlock = 3,      // the ego indicates and the agent closes the gap (c < block_threshold)
  kIgnore = 4,     // the ego is a merger/turner but the agent does not yield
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

// The ego as one agent's yield decision sees it (delayed by reaction_time).
struct EgoView {
  Box box;               // at t - reaction_time
  Box box_before;        // 0.3 s earlier still (for the lateral speed)
  double speed = 0.0;    // m/s
  double route_s = 0.0;  // arc length of the box centre along the ego's route
  bool cleared = false;  // the ego has passed the conflict with its whole box
};

// The ego's conflict with one agent's path, fixed by the scenario.
struct EgoConflict {
  ConflictKind kind = ConflictKind::kNone;
  double s_agent = 0.0;  // arc length of the conflict point along the agent's path
  double s_route = 0.0;  // ... along the ego's route
};

struct AgentState {
  double s = 0.0;  // arc length of the box centre along the agent's path
  double v = 0.0;  // m/s
  double a = 0.0;  // m/s^2 applied over the last step
  AgentMode mode = AgentMode::kFree;
};

struct AgentDecision {
  double accel = 0.0;
  AgentMode mode = AgentMode::kFree;
  std::int32_t leader_id = -1;  // physical leader (-1: none)
};

// One agent's acceleration for the next step.
// `vehicles` holds every vehicle (this agent and the ego included, current
// state) and static obstacles (speed 0); entries with id == self_id are
// skipped. `ego` is null when the ego cannot be a merger/turner for this agent.
AgentDecision decide_agent(const SimLane& lane, const AgentParams& p, const AgentState& st,
                           const MrIdmModel& model, const std::vector<VehicleSnapshot>& vehicles,
                           std::int32_t self_id, std::int32_t ego_id, const EgoView* ego,
                           const EgoConflict& conflict);

// The physical-leader search: nearest box ahead on `lane` (intruding by more
// than `intrusion`; a crossing or opposing box, more than 30 degrees off the
// lane, only once its centre is past our front bumper)
// within `range` of the position s_center; returns its id
// (-1: none) and fills the bumper gap and the leader's speed along the lane.
std::int32_t find_leader(const SimLane& lane, double s_center, double half_length,
                         const std::vector<VehicleSnapshot>& others, std::int32_t self_id,
                         double intrusion, double range, double* gap, double* v_lead);

}  // namespace aimppi::sim
