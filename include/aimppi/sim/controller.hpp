// The ego's controller interface and the built-in behaviour policies.
//
// Every step the world hands a controller an Observation (the ego's state,
// the other vehicles' tracks, the task geometry) and applies the Control it
// returns to the kinematic bicycle (aimppi::step_bicycle). Controllers never
// see the agents' parameters (their cooperativeness in particular): only
// their observed motion.
//
// Built-in policies (names for make_policy; docs/simulator.md section 3):
//   lane-follow    follows its lane at the target speed behind physical
//                  leaders; never changes lane (adjacent merge) and never
//                  yields at the conflict (on-ramp, left turn).
//   overconfident  commits as soon as geometry allows, as if every driver
//                  yields: adjacent merge, as soon as the target lane has
//                  physical room beside it (1 m to each box, speeds ignored,
//                  indicating meanwhile); on-ramp and left turn, as soon as
//                  every driver that could not stop for it any more
//                  (stop_decel, stop_reaction) leaves a 0.5 s gap. Once
//                  committed, brakes only for physical leaders.
//   gap-accept     indicates (a small lateral offset toward the target lane)
//                  and commits when the gaps exceed a critical time gap.
//   wait           cautious: no cue (no offset, waits at the hold line,
//                  geometry.hold_distance before entering the conflict lane) and
//                  commits only on a long critical gap under constant-velocity
//                  prediction.
//   probe          from probe_start on nudges toward the target lane
//                  (slowing to creep_speed), drives down the ramp toward the
//                  edge of the main lane, or creeps to the edge of the
//                  oncoming lane after a quiet approach (each a cue), watches
//                  the target agent (the lag vehicle; the first driver behind
//                  the ego to reach the merge point after it less merge_margin; the first
//                  that can still stop), commits when it visibly yields and the others leave
//                  room (or an ordinary gap opens), backs off to the probing
//                  position if a commitment's gap closes before entering.
//   random         manoeuvre drawn from the seed alone (commit time, nudges,
//                  creeps, speed, assertiveness), independent of the agents;
//                  brakes only for physical leaders.
//
// Every built-in policy reports the channels phase, committed, lateral_ref,
// accel_cmd and target_id (the agent its gap logic watches: the lag vehicle in
// the adjacent merge, the next to arrive at the conflict otherwise; -1: none).
//
// Thread-safety: a controller instance is used by one episode at a time.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "aimppi/dynamics.hpp"
#include "aimppi/sim/random.hpp"
#include "aimppi/sim/scenario.hpp"
#include "aimppi/status.hpp"
#include "aimppi/types.hpp"

namespace aimppi::sim {

// What the ego knows about its task: the scenario without the agents.
struct EgoTask {
  ScenarioKind kind = ScenarioKind::kAdjacentMerge;
  TaskKind task = TaskKind::kMerge;
  const Road* road = nullptr;  // owned by the world; valid during the episode
  const Map* map = nullptr;    // the same road as an aimppi::Map
  Path route;                  // target path
  double target_speed = 6.0;   // m/s
  std::int32_t start_lane = 0, target_lane = 0, conflict_lane = 0;
  double lane_width = 3.5;
  double start_offset = 0.0;  // see Scenario
  double conflict_s = 0.0, hold_s = 0.0, clear_s = 0.0, lane_end_s = 0.0, merge_s = 0.0;
  double edge_s = 0.0, entry_s = 0.0;  // see Scenario
  Point2 conflict_point;               // on the conflict lane (on-ramp, left turn)
  std::vector<Box> barriers;
  VehicleParams vehicle;
  double dt = 0.1;
  double time_limit = 20.0;
};

EgoTask make_ego_task(const Scenario& scenario, const Road* road, const Map* map);

struct Observation {
  int step = 0;
  double time = 0.0;
  EgoState ego;
  // Tracks of every agent: 21 poses at 0.1 s, oldest first, back() = now.
  // Before 2 s of history exist, the oldest poses are back-extrapolated at
  // constant velocity.
  const std::vector<AgentTrack>* agents = nullptr;
};

// What a controller reports per step: values of its scalar channels (in the
// order of report_channels()) and optionally its planned path.
struct ControllerReport {
  std::vector<double> values;
  std::vector<Point2> plan;
};

class EgoController {
 public:
  virtual ~EgoController() = default;
  virtual std::string name() const = 0;
  // Names of the scalar channels act() reports; fixed once reset() returned.
  virtual std::vector<std::string> report_channels() const { return {}; }
  // Number of planned-path points act() reports (0: none).
  virtual int plan_points() const { return 0; }
  virtual Status reset(const EgoTask& task, std::uint64_t seed) = 0;
  virtual Status act(const Observation& obs, Control* control, ControllerReport* report) = 0;
  // The controller's (drawn) parameters as a JSON object, for the episode metadata.
  virtual std::string describe_json() const { return "{}"; }
  // True when the manoeuvre (timing, nudges) does not depend on the agents'
  // observed motion; recorded per episode so that the predictor's learned
  // conditioning can be measured on such episodes.
  virtual bool agent_independent() const { return false; }
};

// controller.act(), with a failure or a non-finite control named by the
// controller and the time (what a world does with its controller each step).
Status act_checked(EgoController& controller, const Observation& obs, Control* control,
                   ControllerReport* report);

enum class PolicyKind : std::uint8_t {
  kLaneFollow,
  kGapAccept,
  kProbe,
  kWait,
  kRandom,
  kOverconfident
};
std::string_view to_string(PolicyKind kind);
std::optional<PolicyKind> parse_policy_kind(std::string_view name);
// True for the policies whose manoeuvre is drawn independently of the agents.
bool is_agent_independent(PolicyKind kind);

// Parameters of the built-in policies. Fields apply to the policies named.
struct PolicyOptions {
  // Path and speed tracking (all policies).
  double min_lookahead = 5.0;      // m, pure-pursuit lookahead floor, > 0
  double lookahead_time = 1.0;     // s, lookahead = max(min, time * speed), >= 0
  double lateral_rate = 0.8;       // m/s, rate of the lateral reference during lane changes, > 0
  double max_lateral_accel = 2.0;  // m/s^2, curve speed cap, > 0
  double speed_scale = 1.0;        // desired speed = scale * task target speed, (0, 2]
  double time_headway = 1.0;       // s, ego IDM T, >= 0
  double min_gap = 2.0;            // m, ego IDM s0, >= 0
  double accel = 2.0;              // m/s^2, ego IDM a (go assertiveness), > 0
  double decel = 2.5;              // m/s^2, ego IDM b, > 0
  // Gap acceptance (gap-accept, wait, and the ordinary gap of probe).
  double critical_gap = 1.5;     // s, >= 0 (wait: 3.5)
  double indicate_offset = 0.2;  // m toward the target lane while wanting to merge, >= 0
                                 // (wait: 0, no cue)
  // Probing (probe).
  double probe_start = 1.0;         // s after the start, >= 0
  double nudge = 0.8;               // m toward the target lane (adjacent merge), >= 0
  double creep_speed = 1.5;         // m/s (on-ramp, left turn), > 0
  double creep_distance = 0.0;      // m past the edge line (geometry.edge_distance before
                                    // entering the conflict lane) the probe creeps to, >= 0
  double probe_critical_gap = 0.8;  // s, the gap the others must leave while a yielding
                                    // target is passed in front of, >= 0
  double yield_detect_decel = 0.6;  // m/s^2 over the last 1 s that counts as yielding, > 0
  // Overconfident and probe (left turn): a driver "can still stop" for the
  // ego when its distance to the conflict point exceeds 3 m plus its reaction
  // distance (none if it is braking already) and its braking distance at
  // these values (or at its observed braking if harder); the overconfident
  // ego waits only for drivers that cannot, the probe watches the first
  // driver that can.
  double stop_decel = 2.0;     // m/s^2, > 0
  double stop_reaction = 0.5;  // s, >= 0
  // On-ramp: the target is the first driver behind the ego's front (along
  // the lane) to reach the merge point less than merge_margin before the ego
  // or after it (the ones earlier pass ahead), the ego's arrival taken at
  // merge_accel from its speed, uncapped, as the agents' gate takes it
  // (model.merger_accel, merge_slack).
  double merge_margin = 1.5;  // s, >= 0
  double merge_accel = 1.5;   // m/s^2, > 0
  double quiet_time = 3.3;    // s: left turn, the probe approaches no faster
                              // than its distance to the conflict lane over this time (a
                              // path that would reach the lane soon is a cue), >= 0; 0: off
  // Randomised (random): the schedule drawn by draw_random_schedule().
  double commit_time = 5.0;  // s
  int nudges = 0;            // lateral nudges / creeps before the commit, 0..4
  double nudge_time[4] = {0, 0, 0, 0};
  double nudge_duration[4] = {0, 0, 0, 0};
  double nudge_amount[4] = {0, 0, 0, 0};  // m (adjacent) or m past the hold line (others)
  Status validate() const;
};

// Documented defaults of each policy (wait: critical_gap 3.5 s, indicate_offset 0).
PolicyOptions default_policy_options(PolicyKind kind);
// Draws a policy's parameters from `rng` (data generation): timing,
// assertiveness and nudges from the seed alone.
PolicyOptions draw_policy_options(PolicyKind kind, double time_limit, Rng& rng);

std::unique_ptr<EgoController> make_policy(PolicyKind kind, const PolicyOptions& options);

}  // namespace aimppi::sim
