// Co-simulation in Eclipse SUMO through libsumo (target aimppi_sumo, built
// when libsumo is installed): an ego driven by any EgoController (the planner
// with any method, or a built-in policy) through traffic whose drivers follow
// SUMO's car-following, lane-change and junction models.
//
// Each 0.1 s step the bridge reads every SUMO vehicle (position, heading,
// speed, length, width), hands the controller the tracks of those within
// observe_range of the ego (2 s of history, back-extrapolated at constant
// velocity before they were first seen), integrates the kinematic bicycle
// (the ego's true state) and moves the SUMO ego there with moveToXY
// (keepRoute 1: onto the nearest lane of its own route, its lateral offset
// kept by the sublane model; mapped onto any nearest lane, keepRoute 2, a
// turning ego landed on crossing lanes and SUMO reported junction collisions
// with drivers its box was metres clear of). The planner's map is built
// from the network's lanes (centrelines, widths, successors through the
// junctions' internal lanes, lane types): those within map_range of the
// ego's route are read at the start, and each step those passing within
// observe_range of the ego make the map. The route comes from the ego's SUMO
// route. Collisions come from the project's box test (the
// same as the own simulator's, what the metrics count) and from SUMO's
// collision detection (recorded beside it).
//
// Two ways in:
//   run_scenario  one of the project's scenarios (sim::Scenario): its road is
//                 written as a SUMO network (write_scenario_network), its
//                 agents become SUMO vehicles whose type parameters come from
//                 their cooperativeness c (driver_type), and the episode is
//                 scored by sim::compute_metrics like an own episode.
//   run_network   a network and route files of the user with a named ego
//                 vehicle; scored by network_metrics (no task geometry).
//
// libsumo holds one simulation per process: the functions here must not run
// concurrently in one process (run episodes in parallel as processes, as
// `aimppi sumo eval` does). While a simulation runs, the process's stdout and
// stderr go to SUMO's log file (SUMO writes to them; library code must not). Errors of SUMO (a
// missing or malformed network, an unknown ego, SUMO ending the simulation mid-episode) come back
// as a Status naming them; nothing is printed (SUMO's own messages go to the log file of the run's
// work folder, SumoEpisode::sumo_log). Units: metres, seconds, m/s.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "aimppi/sim/controller.hpp"
#include "aimppi/sim/episode.hpp"
#include "aimppi/sim/scenario.hpp"
#include "aimppi/status.hpp"
#include "aimppi/types.hpp"

namespace aimppi::sim::sumo {

// Options of the bridge; the numeric fields' bounds, units and help are
// written once in kSumoFields (validate() and the CLI flags read it).
struct SumoOptions {
  double observe_range = 80.0;      // m, vehicles this close to the ego are observed, (0, 1000]
  double map_range = 40.0;          // m, lanes this close to the ego's route are mapped, (0, 500]
  double lateral_resolution = 0.8;  // m, SUMO's sublane width: drivers perceive a vehicle that
                                    // occupies part of their lane; 0: the lane-based model, [0, 2]
  double driver_sigma = 0.2;     // SUMO's driver imperfection (Krauss sigma) of the agents, [0, 1]
  double depart_timeout = 30.0;  // s the ego of a user network may take to depart, [0, 3600]
  std::string netconvert = "netconvert";  // the program that builds networks (PATH searched)
  std::string work_dir;  // networks, routes and SUMO's log; "" = a new folder in the temp dir
  std::vector<std::string> extra_args;  // appended to SUMO's command line (e.g. "--end", "5")
  Status validate() const;
};

struct SumoField {
  const char* name;  // CLI flag without "--" (underscores as dashes)
  double SumoOptions::*member;
  double lo, hi;
  bool open_lo;
  const char* unit;
  const char* help;
};
extern const SumoField kSumoFields[5];

// The SUMO vehicle-type attributes of a driver of cooperativeness c in [0, 1]
// (docs/sumo.md has the table and why): the lane-change cooperation,
// assertiveness and impatience, the junction model's foe handling, reaction
// (action step) and braking. Car following (tau, minGap, speed, size,
// acceleration) comes from the agent's own drawn parameters and does not
// depend on c, so that c is not readable before the ego acts.
using Attributes = std::vector<std::pair<std::string, std::string>>;
Attributes driver_type(double c, const AgentParams& agent, double sigma);

struct NetworkFiles {
  std::string dir;     // the work folder
  std::string net;     // net.xml built by netconvert
  std::string routes;  // rou.xml: the ego's vType "ego", one vType per agent ("driver<id>")
                       // and the route "ego_route"
  std::vector<std::string> ego_edges;    // the ego's route, edge by edge
  std::vector<std::string> agent_edges;  // the edges of the agents' lane (they start on one)
};

// Writes the scenario's road as plain node/edge/connection XML, builds the
// network with netconvert (coordinates kept: no offset normalisation) and
// writes the route file. Fails with a named status when netconvert is
// missing or fails (its last message quoted).
Status write_scenario_network(const Scenario& sc, const SumoOptions& options, NetworkFiles* out);

// A user's network: files and the ego vehicle to take over.
struct NetworkRun {
  std::string net;     // .net.xml
  std::string routes;  // .rou.xml (may be empty: the ego must then come from extra_args)
  std::string ego_id = "ego";
  double time_limit = 60.0;    // s, (0, 3600]
  double target_speed = 10.0;  // m/s along the route, (0, 40]
};

struct SumoEpisode {
  EpisodeLog log;     // as far as it ran (also when the run failed mid-episode)
  Scenario scenario;  // run_scenario: the scenario with SUMO's route as ego_route and
                      // its route marks carried over; run_network: the lanes only
  Map map;            // every lane the planner may get: SUMO's lanes within map_range of the route
                      // (ids 1..); each step those passing within observe_range of the ego
  std::vector<std::string> lane_names;   // SUMO lane id of map lane i (id i + 1)
  std::vector<std::string> vehicle_ids;  // SUMO id of log agent i
  int sumo_collision_step = -1;          // first step SUMO reported a collision of the ego
  std::string sumo_collision_with;       // its SUMO id
  int sumo_collisions = 0;               // pairs of vehicles SUMO reported colliding (any)
  bool route_completed = false;          // run_network: the ego reached its route's end
  std::string sumo_log;                  // SUMO's message log
  std::string error;                     // the failure, when the run stopped early
};

// Runs one episode of `sc` in SUMO (network written into options.work_dir).
// Metrics: compute_metrics(out->scenario, out->log).
Status run_scenario(const Scenario& sc, EgoController& controller, const RunOptions& run,
                    const SumoOptions& options, std::uint64_t seed, SumoEpisode* out);

// Runs the user's network with `controller` driving run.ego_id.
Status run_network(const NetworkRun& net, EgoController& controller, const RunOptions& run,
                   const SumoOptions& options, std::uint64_t seed, SumoEpisode* out);

// What a network run is scored by (no task geometry).
struct NetworkMetrics {
  double duration = 0.0, mean_velocity = 0.0, travelled_distance = 0.0;
  double route_length = 0.0, route_progress = 0.0;  // m along the route, and the fraction
  bool route_completed = false;
  bool collision = false;  // the box test
  double collision_time = 0.0;
  std::int32_t collided_with = 0;
  bool sumo_collision = false;
};
NetworkMetrics network_metrics(const SumoEpisode& episode);

}  // namespace aimppi::sim::sumo
