// One closed-loop episode: its run options, its log, and the log file.
//
// The log holds every vehicle's state per 0.1 s step plus what the ego's
// controller reported. Files are NumPy .npz archives (uncompressed zip of .npy
// arrays) that `numpy.load` reads directly; the arrays and the metadata are
// described in docs/simulator.md and python/aimppi/tools/episode.py.
//
// Thread-safety: values; write_episode() touches only its own file.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "aimppi/sim/agent.hpp"
#include "aimppi/sim/controller.hpp"
#include "aimppi/sim/scenario.hpp"
#include "aimppi/status.hpp"
#include "aimppi/types.hpp"

namespace aimppi::sim {

enum class Termination : std::uint8_t { kTaskDone = 0, kCollision = 1, kTimeLimit = 2 };
std::string_view to_string(Termination t);

struct RunOptions {
  double post_task_time = 2.0;  // s the episode goes on after the task is done, [0, 10]
  double history_time = 2.0;    // s of track history in each Observation, [0, 10]
  double merge_hold_time =
      1.0;  // s the ego must stay in the target lane to count as merged, [0, 5]
  // s the episode goes on after a collision, [0, 10]; 0 ends it there. The
  // simulator is kinematic, so the vehicles then overlap: training data keep
  // what an agent that cannot stop in time does (gen-data uses 3 s) instead of
  // ending every failed stop at the first contact.
  double post_collision_time = 0.0;
  // Counterfactual interventions (sim/replay): from `step` on, agent `agent_id`
  // has cooperativeness `cooperativeness` (everything before is unchanged).
  struct CoopOverride {
    std::int32_t agent_id = 1;
    int step = 0;                  // >= 0
    double cooperativeness = 0.0;  // [0, 1]
  };
  std::vector<CoopOverride> coop_overrides;
  Status validate() const;
};

struct EpisodeLog {
  ScenarioConfig config;
  std::string policy;               // controller name
  std::string policy_json;          // its parameters (EgoController::describe_json)
  bool policy_independent = false;  // the manoeuvre was drawn independently of the agents
  double dt = 0.1;
  int num_steps = 0;                      // K recorded states (t = 0 .. (K-1) dt)
  int num_agents = 0;                     // N
  std::vector<double> time;               // K
  std::vector<EgoState> ego;              // K, rear-axle states
  std::vector<Control> control;           // K, effective control applied after state k (last row 0)
  std::vector<AgentPose> agents;          // K*N, row-major (step, agent), box centres
  std::vector<std::uint8_t> agent_mode;   // K*N, AgentMode after state k (hidden label; the
                                          // last row repeats the one before: no decision)
  std::vector<std::uint8_t> agent_cue;    // K*N, 1: the ego's state k is an intent cue for
                                          // the agent (intent_cue, undelayed; hidden label)
  std::vector<std::int32_t> agent_ids;    // N
  std::vector<AgentParams> agent_params;  // N, at t = 0, including the hidden cooperativeness
  std::vector<RunOptions::CoopOverride> coop_overrides;  // the interventions applied
  std::vector<std::string> report_channels;              // C
  std::vector<double> reports;                           // K*C (NaN where nothing was reported)
  int plan_points = 0;                                   // P
  std::vector<Point2> plans;                             // K*P (NaN where absent)
  Termination termination = Termination::kTimeLimit;
  int task_step = -1;               // merge instant / turn cleared (-1: never)
  int collision_step = -1;          // first overlap (-1: none)
  std::int32_t collision_with = 0;  // agent id, or kBarrierId0 - b for barrier b

  const AgentPose& agent(int step, int index) const {
    return agents[static_cast<std::size_t>(step) * num_agents + index];
  }
};

// Runs one episode of `scenario` with `controller` (reset with `seed`) at
// dt = 0.1 s until the task is done (plus post_task_time), a collision, or
// the scenario's time limit. On error (a failing controller, non-finite
// controls) returns the status and leaves *log untouched: nothing half-run is
// ever reported.
Status run_episode(const Scenario& scenario, EgoController& controller, const RunOptions& options,
                   std::uint64_t seed, EpisodeLog* log);

// Writes the log (and the scenario geometry) to `path` as .npz.
// `extra_meta_json`, if not empty, is a JSON object merged into the metadata.
Status write_episode(const std::string& path, const Scenario& scenario, const EpisodeLog& log,
                     const std::string& extra_meta_json = "");

class NpzWriter;
// The same archive in memory (what write_episode writes; the Python module's
// episodes read it without a file). *out is replaced.
Status episode_archive(const Scenario& scenario, const EpisodeLog& log,
                       const std::string& extra_meta_json, NpzWriter* out);

// Geometry shared by the world and the metrics.
Box ego_box(const VehicleParams& vp, const EgoState& s);
// The merged criterion at one state: box centre past scenario.merge_s on the
// route, |lateral offset| < 0.5 m and |heading error| < 5 degrees.
bool in_target_lane(const Scenario& scenario, const EgoState& s);
// Left turn: the box centre is past clear_s along the route.
bool turn_cleared(const Scenario& scenario, const EgoState& s);
// The ego has passed the conflict with its whole box (agents stop treating it
// as a merger/turner).
bool conflict_cleared(const Scenario& scenario, const EgoState& s);

}  // namespace aimppi::sim
