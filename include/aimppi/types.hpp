// Public value types of a scene: ego state, controls, agents, map and route.
//
// Units: metres, seconds, radians, m/s, m/s^2, rad/s. Angles are measured
// counter-clockwise from the world x axis. All types are plain aggregates; the
// planner copies what it needs into buffers sized at setup, so a Scene may be
// modified or destroyed once Planner::plan() has returned.
#pragma once

#include <cstdint>
#include <vector>

namespace aimppi {

struct Point2 {
  double x = 0.0;
  double y = 0.0;
};

// Ego vehicle state, referenced at the centre of the rear axle.
struct EgoState {
  double x = 0.0;         // m
  double y = 0.0;         // m
  double heading = 0.0;   // rad
  double speed = 0.0;     // m/s, >= 0 (the vehicle never reverses)
  double steering = 0.0;  // front-wheel steering angle, rad
};

// Ego control input, held constant over one time step.
struct Control {
  double accel = 0.0;          // longitudinal acceleration, m/s^2
  double steering_rate = 0.0;  // rad/s
};

// Pose and speed of another traffic participant, referenced at its box centre.
struct AgentPose {
  double x = 0.0;
  double y = 0.0;
  double heading = 0.0;
  double speed = 0.0;
};

enum class AgentType : std::uint8_t {
  kVehicle = 0,
  kCyclist = 1,
  kPedestrian = 2,
  // A standing obstacle given as a track (e.g. a lane-end barrier): predicted
  // like any agent, but left out of the training-range check
  // (docs/planner.md, "Outside the training ranges"): the training data hold
  // such obstacles apart from the agents, so neither their number nor their
  // distance to passing traffic was ever measured.
  kStatic = 3,
};
// The names of the agent types, in enum order (the JSON and Python forms).
inline constexpr const char* kAgentTypeNames[] = {"vehicle", "cyclist", "pedestrian", "static"};

// An observed agent: its recent history at a fixed 0.1 s spacing, oldest first;
// history.back() is the current pose.
struct AgentTrack {
  std::int32_t id = 0;
  AgentType type = AgentType::kVehicle;
  double length = 4.8;  // m
  double width = 2.0;   // m
  std::vector<AgentPose> history;
};

enum class LaneType : std::uint8_t { kMain = 0, kRamp = 1, kTurn = 2, kOncoming = 3 };
// The names of the lane types, in enum order (logs, the JSON and Python forms).
inline constexpr const char* kLaneTypeNames[] = {"main", "ramp", "turn", "oncoming"};

// One lane of the lane-level map: its centreline as a polyline in driving
// direction, a constant width and the lanes it leads into.
struct Lane {
  std::int32_t id = 0;
  LaneType type = LaneType::kMain;
  double width = 3.5;         // m
  double speed_limit = 13.9;  // m/s
  std::vector<Point2> centerline;
  std::vector<std::int32_t> successors;
};

struct Map {
  std::vector<Lane> lanes;
};

// What the ego should follow: a reference path (polyline in driving direction)
// and a target speed along it.
struct Route {
  std::vector<Point2> path;
  double target_speed = 10.0;  // m/s
};

// Everything the planner observes at one instant.
struct Scene {
  double time = 0.0;  // s, monotonic
  EgoState ego;       // measured ego state
  // Optional ego history at 0.1 s, oldest first, ending one step before
  // `ego`; when shorter than the predictor needs, the planner extends it
  // backwards at constant speed and heading.
  std::vector<EgoState> ego_history;
  std::vector<AgentTrack> agents;  // surrounding agents
  const Map* map = nullptr;        // lane-level map (may be null for path tracking)
  Route route;                     // reference to track
};

}  // namespace aimppi
