// The closed loop in SUMO: per step the state is recorded (collisions, the
// task), the controller acts on the observed tracks, the bicycle moves and
// SUMO's ego is moved with it before SUMO steps its own drivers.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "aimppi/sim/metrics.hpp"
#include "aimppi/sim/sumo.hpp"
#include "sim/sumo/sumo_session.hpp"

namespace aimppi::sim::sumo {

namespace {

constexpr double kDt = 0.1;
constexpr const char* kEgo = "ego";
const double kNan = std::numeric_limits<double>::quiet_NaN();

std::string agent_sumo_id(std::int32_t id) {
  std::string s = "a";
  s += std::to_string(id);
  return s;
}

// A scenario whose route is SUMO's: its route marks (arc lengths along the
// old route) are carried over by projecting their points onto the new one.
Scenario rebase(const Scenario& sc, const Path& route) {
  Scenario out = sc;
  const auto carry = [&](double s) { return route.project(sc.ego_route.point_at(s)).s; };
  for (double* s : {&out.conflict_s, &out.hold_s, &out.edge_s, &out.entry_s, &out.clear_s,
                    &out.lane_end_s, &out.merge_s}) {
    *s = carry(*s);
  }
  out.ego_route = route;
  return out;
}

struct Loop {
  Session& sim;
  EgoController& controller;
  const RunOptions& run;
  const SumoOptions& options;
  SumoEpisode& ep;
  const Scenario* sc = nullptr;  // the rebased scenario (null: a user network)
  std::string ego_id;
  VehicleParams vp;
  Path route;
  double time_limit = 0.0;
  EgoState ego;
  Control u;
  std::map<std::string, int> index;          // SUMO id -> log agent index
  std::vector<std::vector<AgentPose>> rows;  // per step, per agent index (NaN: absent)
  std::vector<AgentTrack> tracks;
  std::vector<std::pair<Lane, Path>> lanes;  // every mapped lane (near the route)
  Map step_map;  // the planner's map this step (the controller's task points here)
  std::vector<VehicleState> seen;
  std::vector<std::pair<std::string, std::string>> collisions;
  std::size_t channels = 0, plan_points = 0;
  int max_steps = 0, hold_steps = 0, post_steps = 0, history = 0;
  int in_lane_run = 0, done_detected = -1;

  Loop(Session& s, EgoController& c, const RunOptions& r, const SumoOptions& o, SumoEpisode& e)
      : sim(s), controller(c), run(r), options(o), ep(e) {}
  void add_agent(const std::string& sumo_id, std::int32_t id, const AgentParams& p);
  Status record(int k, bool* end);
  void refresh_map();
  Status act(int k);
  Status advance(int k);
  void finish();
};

Status ego_gone(const std::string& id, double t) {
  return Status::format(StatusCode::kInvalidInput,
                        "sumo: the ego '%s' left the simulation at t = %.1f s (SUMO removed it)",
                        id.c_str(), t);
}

// A log agent (index in order of registration; its rows NaN until seen).
void Loop::add_agent(const std::string& sumo_id, std::int32_t id, const AgentParams& p) {
  const int i = static_cast<int>(index.size());
  index[sumo_id] = i;
  for (auto& r : rows) r.resize(static_cast<std::size_t>(i) + 1, AgentPose{kNan, kNan, kNan, kNan});
  ep.log.agent_ids.push_back(id);
  ep.log.agent_params.push_back(p);
  ep.vehicle_ids.push_back(sumo_id);
}

Status Loop::record(int k, bool* end) {
  EpisodeLog& log = ep.log;
  if (!sim.has_vehicle(ego_id)) return ego_gone(ego_id, k * kDt);
  if (Status s = sim.read_vehicles(ego_id, &seen); !s) return s;
  rows.emplace_back(index.size(), AgentPose{kNan, kNan, kNan, kNan});
  for (const VehicleState& v : seen) {
    auto it = index.find(v.id);
    if (it == index.end()) {
      // A vehicle the bridge did not make (a user network's): ids from 1001.
      AgentParams p;
      p.cooperativeness = kNan;
      p.length = v.length;
      p.width = v.width;
      add_agent(v.id, 1001 + static_cast<std::int32_t>(index.size()), p);
      it = index.find(v.id);
    }
    rows.back()[it->second] = v.pose;
  }
  log.time.push_back(k * kDt);
  log.ego.push_back(ego);
  log.num_steps = k + 1;

  const Box eb = ego_box(vp, ego);
  for (std::size_t i = 0; i < rows.back().size() && log.collision_step < 0; ++i) {
    const AgentPose& p = rows.back()[i];
    const AgentParams& ap = log.agent_params[i];
    if (boxes_overlap(eb, Box{p.x, p.y, p.heading, ap.length, ap.width})) {
      log.collision_step = k;
      log.collision_with = log.agent_ids[i];
    }
  }
  if (sc != nullptr) {
    for (std::size_t b = 0; b < sc->barriers.size() && log.collision_step < 0; ++b) {
      if (boxes_overlap(eb, sc->barriers[b])) {
        log.collision_step = k;
        log.collision_with = kBarrierId0 - static_cast<std::int32_t>(b);
      }
    }
  }
  for (const auto& [a, b] : collisions) {
    ++ep.sumo_collisions;
    if (ep.sumo_collision_step < 0 && (a == ego_id || b == ego_id)) {
      ep.sumo_collision_step = k;
      ep.sumo_collision_with = a == ego_id ? b : a;
    }
  }
  if (log.task_step < 0) {
    bool done_now = false;
    if (sc == nullptr) {
      done_now = route.project({eb.x, eb.y}).s >= route.length() - 5.0;
      ep.route_completed = ep.route_completed || done_now;
      if (done_now) log.task_step = k, done_detected = k;
    } else if (sc->task == TaskKind::kTurn) {
      if (turn_cleared(*sc, ego)) log.task_step = k, done_detected = k;
    } else {
      in_lane_run = in_target_lane(*sc, ego) ? in_lane_run + 1 : 0;
      if (in_lane_run > hold_steps) {
        log.task_step = k - hold_steps;
        done_detected = k;
      }
    }
  }
  const int post_collision = static_cast<int>(std::llround(run.post_collision_time / kDt));
  const bool stop_collision = log.collision_step >= 0 && k >= log.collision_step + post_collision;
  const bool stop_done = done_detected >= 0 && k >= done_detected + post_steps;
  *end = stop_collision || stop_done || k >= max_steps;
  if (*end) {
    log.termination = log.collision_step >= 0 ? Termination::kCollision
                      : stop_done             ? Termination::kTaskDone
                                              : Termination::kTimeLimit;
  }
  return Status::ok();
}

// The planner's map this step: the mapped lanes that pass within
// observe_range of the ego.
void Loop::refresh_map() {
  step_map.lanes.clear();
  for (const auto& [lane, path] : lanes) {
    const Frenet f = path.project({ego.x, ego.y});
    const double beyond = std::max({-f.s, f.s - path.length(), 0.0});
    if (std::hypot(f.d, beyond) <= options.observe_range) step_map.lanes.push_back(lane);
  }
}

Status Loop::act(int k) {
  refresh_map();
  tracks.clear();
  for (const auto& [id, i] : index) {
    const AgentPose& now = rows[k][i];
    if (!std::isfinite(now.x) || std::hypot(now.x - ego.x, now.y - ego.y) > options.observe_range) {
      continue;
    }
    AgentTrack t;
    t.id = ep.log.agent_ids[i];
    t.length = ep.log.agent_params[i].length;
    t.width = ep.log.agent_params[i].width;
    // The oldest pose seen within the history window; before it, constant velocity.
    int first = k;
    while (first > 0 && first > k - (history - 1) && std::isfinite(rows[first - 1][i].x)) --first;
    for (int j = history - 1; j >= 0; --j) {
      const int step = k - j;
      AgentPose p = rows[std::max(step, first)][i];
      if (step < first) {
        const double back = (step - first) * kDt;
        p.x += p.speed * std::cos(p.heading) * back;
        p.y += p.speed * std::sin(p.heading) * back;
      }
      t.history.push_back(p);
    }
    tracks.push_back(std::move(t));
  }
  Observation obs;
  obs.step = k;
  obs.time = k * kDt;
  obs.ego = ego;
  obs.agents = &tracks;
  ControllerReport report;
  if (Status s = act_checked(controller, obs, &u, &report); !s) return s;
  report.values.resize(channels, kNan);
  ep.log.reports.insert(ep.log.reports.end(), report.values.begin(), report.values.end());
  for (std::size_t p = 0; p < plan_points; ++p) {
    ep.log.plans.push_back(p < report.plan.size() ? report.plan[p] : Point2{kNan, kNan});
  }
  return Status::ok();
}

Status Loop::advance(int k) {
  Control applied;
  ego = step_bicycle(vp, ego, u, kDt, &applied);
  if (!is_finite(ego)) {
    return Status::format(StatusCode::kInternal, "ego state became non-finite at t = %.1f s",
                          (k + 1) * kDt);
  }
  ep.log.control.push_back(applied);
  if (!sim.has_vehicle(ego_id)) return ego_gone(ego_id, k * kDt);
  if (Status s = sim.move(ego_id, vp, ego); !s) return s;
  return sim.step(&collisions);
}

// Pads the per-step arrays to num_steps (the last state has no control) and
// lays the agents out as K*N.
void Loop::finish() {
  EpisodeLog& log = ep.log;
  const std::size_t K = static_cast<std::size_t>(log.num_steps);
  log.control.resize(K, Control{});
  log.reports.resize(K * channels, kNan);
  log.plans.resize(K * plan_points, Point2{kNan, kNan});
  const std::size_t n = index.size();
  log.num_agents = static_cast<int>(n);
  log.agents.clear();
  for (std::size_t k = 0; k < K; ++k) {
    rows[k].resize(n, AgentPose{kNan, kNan, kNan, kNan});
    log.agents.insert(log.agents.end(), rows[k].begin(), rows[k].end());
  }
  // SUMO's drivers carry no labels of the own simulator's interaction model.
  log.agent_mode.assign(K * n, 0);
  log.agent_cue.assign(K * n, 0);
}

Status run_loop(Loop& L, const EgoTask& task, std::uint64_t seed) {
  EpisodeLog& log = L.ep.log;
  if (Status s = L.controller.reset(task, seed); !s) {
    return Status::format(s.code(), "controller '%s': %s", L.controller.name().c_str(),
                          std::string(s.message()).c_str());
  }
  log.policy = L.controller.name();
  log.policy_json = L.controller.describe_json();
  log.policy_independent = L.controller.agent_independent();
  log.dt = kDt;
  log.report_channels = L.controller.report_channels();
  log.plan_points = L.controller.plan_points();
  L.channels = log.report_channels.size();
  L.plan_points = static_cast<std::size_t>(std::max(log.plan_points, 0));
  L.max_steps = static_cast<int>(std::llround(L.time_limit / kDt));
  L.hold_steps = static_cast<int>(std::llround(L.run.merge_hold_time / kDt));
  L.post_steps = static_cast<int>(std::llround(L.run.post_task_time / kDt));
  L.history = static_cast<int>(std::llround(L.run.history_time / kDt)) + 1;
  for (const Lane& l : L.ep.map.lanes) L.lanes.push_back({l, Path(l.centerline)});
  Status s;
  for (int k = 0;; ++k) {
    bool end = false;
    if (s = L.record(k, &end); !s || end) break;
    if (s = L.act(k); !s) break;
    if (s = L.advance(k); !s) break;
  }
  if (log.num_steps > 0) L.finish();
  if (!s) L.ep.error = std::string(s.message());
  return s;
}

}  // namespace

Status run_scenario(const Scenario& sc, EgoController& controller, const RunOptions& run,
                    const SumoOptions& options, std::uint64_t seed, SumoEpisode* out) {
  *out = SumoEpisode{};
  if (Status s = run.validate(); !s) return s;
  if (Status s = options.validate(); !s) return s;
  NetworkFiles files;
  if (Status s = write_scenario_network(sc, options, &files); !s) return s;
  Session sim;
  Status started = sim.start(files.net, files.routes, options, seed, files.dir);
  out->sumo_log = sim.log_path();
  if (!started) {
    out->error = std::string(started.message());
    return started;
  }
  const VehicleParams& vp = sc.vehicle;
  const EgoState& e0 = sc.ego_start;
  const double front = vp.length - vp.rear_overhang;
  std::vector<std::pair<std::string, std::string>> collisions;
  Status s =
      sim.add_vehicle(kEgo, "ego", files.ego_edges,
                      {e0.x + front * std::cos(e0.heading), e0.y + front * std::sin(e0.heading)});
  Loop L(sim, controller, run, options, *out);
  for (const AgentSpec& a : sc.agents) {
    if (!s) break;
    const SimLane* lane = sc.road.find(a.lane_id);
    if (lane == nullptr) return Status(StatusCode::kInvalidInput, "sumo: an agent has no lane");
    const double s_front = a.s0 + 0.5 * a.params.length;
    const std::string id = agent_sumo_id(a.id);
    L.add_agent(id, a.id, a.params);  // the log keeps the scenario's order
    s = sim.add_vehicle(id, "driver" + std::to_string(a.id), files.agent_edges,
                        lane->center.point_at(s_front));
  }
  if (s) s = sim.move(kEgo, vp, e0);
  if (s) s = sim.step(&collisions);  // inserts them
  if (s && !sim.has_vehicle(kEgo)) {
    s = Status(StatusCode::kInvalidInput, "sumo: SUMO did not insert the ego at its start");
  }
  for (const AgentSpec& a : sc.agents) {
    if (!s) break;
    if (sim.has_vehicle(agent_sumo_id(a.id))) s = sim.set_speed(agent_sumo_id(a.id), a.v0);
  }
  if (s) s = sim.take_over(kEgo);
  Path route;
  if (s) s = sim.route_path(kEgo, &route);
  if (s && route.empty()) s = Status(StatusCode::kInvalidInput, "sumo: the ego's route is empty");
  if (s) s = sim.lane_map(route, options.map_range, &out->map, &out->lane_names);
  if (!s) {
    out->error = std::string(s.message());
    return s;
  }
  out->scenario = rebase(sc, route);
  out->log.config = sc.config;
  L.sc = &out->scenario;
  L.ego_id = kEgo;
  L.vp = vp;
  L.route = route;
  L.ego = e0;
  L.time_limit = sc.config.time_limit;
  L.collisions = collisions;
  EgoTask task = make_ego_task(out->scenario, &out->scenario.road, &L.step_map);
  return run_loop(L, task, seed);
}

Status run_network(const NetworkRun& net, EgoController& controller, const RunOptions& run,
                   const SumoOptions& options, std::uint64_t seed, SumoEpisode* out) {
  *out = SumoEpisode{};
  if (Status s = run.validate(); !s) return s;
  if (Status s = options.validate(); !s) return s;
  if (!(net.time_limit > 0.0 && net.time_limit <= 3600.0)) {
    return Status::format(StatusCode::kInvalidOption,
                          "sumo.time_limit = %g: must be in (0, 3600] s", net.time_limit);
  }
  if (!(net.target_speed > 0.0 && net.target_speed <= 40.0)) {
    return Status::format(StatusCode::kInvalidOption,
                          "sumo.target_speed = %g: must be in (0, 40] m/s", net.target_speed);
  }
  std::string dir;
  if (Status s = make_work_dir(options, &dir); !s) return s;
  Session sim;
  Status started = sim.start(net.net, net.routes, options, seed, dir);
  out->sumo_log = sim.log_path();
  if (!started) {
    out->error = std::string(started.message());
    return started;
  }
  VehicleParams vp;
  std::vector<std::pair<std::string, std::string>> collisions;
  Status s;
  const int wait_steps = static_cast<int>(std::llround(options.depart_timeout / kDt));
  for (int k = 0; s && !sim.has_vehicle(net.ego_id); ++k) {
    if (k > wait_steps) {
      s = Status::format(StatusCode::kInvalidInput,
                         "sumo: no vehicle '%s' departed within %g s (not in the route files?)",
                         net.ego_id.c_str(), options.depart_timeout);
      break;
    }
    s = sim.step(&collisions);
  }
  EgoState e0;
  if (s) s = sim.take_over(net.ego_id);
  // The bicycle has the size of the user's vehicle (the wheelbase shortened
  // for a small one); the rest are the defaults.
  if (s) s = sim.vehicle_size(net.ego_id, &vp.length, &vp.width);
  if (s && !(vp.length > 1.0 && vp.width > 0.5 && std::isfinite(vp.length + vp.width))) {
    s = Status::format(StatusCode::kInvalidInput, "sumo: the ego '%s' is %g m x %g m",
                       net.ego_id.c_str(), vp.length, vp.width);
  }
  if (s) {
    vp.rear_overhang = std::min(vp.rear_overhang, 0.2 * vp.length);
    vp.wheelbase = std::min(vp.wheelbase, vp.length - 2.0 * vp.rear_overhang);
  }
  if (s) s = sim.vehicle_state(net.ego_id, vp, &e0);
  Path route;
  if (s) s = sim.route_path(net.ego_id, &route);
  if (s && route.empty()) s = Status(StatusCode::kInvalidInput, "sumo: the ego's route is empty");
  if (s) s = sim.lane_map(route, options.map_range, &out->map, &out->lane_names);
  if (!s) {
    out->error = std::string(s.message());
    return s;
  }
  // The lanes as the scenario of the log (drawn by the episode tools).
  for (const Lane& l : out->map.lanes) {
    SimLane sl;
    sl.id = l.id;
    sl.type = l.type;
    sl.width = l.width;
    sl.speed_limit = l.speed_limit;
    sl.center = Path(l.centerline);
    sl.successors = l.successors;
    out->scenario.road.lanes.push_back(std::move(sl));
  }
  out->scenario.ego_route = route;
  out->scenario.ego_start = e0;
  out->scenario.vehicle = vp;
  out->scenario.config.time_limit = net.time_limit;
  out->log.config = out->scenario.config;
  Loop L(sim, controller, run, options, *out);
  L.ego_id = net.ego_id;
  L.vp = vp;
  L.route = route;
  L.ego = e0;
  L.time_limit = net.time_limit;
  L.collisions = collisions;
  EgoTask task;
  task.road = &out->scenario.road;
  task.map = &L.step_map;
  task.route = route;
  task.target_speed = net.target_speed;
  task.vehicle = vp;
  task.dt = kDt;
  task.time_limit = net.time_limit;
  return run_loop(L, task, seed);
}

NetworkMetrics network_metrics(const SumoEpisode& ep) {
  NetworkMetrics m;
  const EpisodeLog& log = ep.log;
  const int K = log.num_steps;
  m.collision_time = kNan;
  if (K == 0) return m;
  m.duration = (K - 1) * log.dt;
  ego_motion(log, &m.mean_velocity, &m.travelled_distance);
  const Path& route = ep.scenario.ego_route;
  m.route_length = route.length();
  const Box eb0 = ego_box(ep.scenario.vehicle, log.ego.front());
  const Box eb1 = ego_box(ep.scenario.vehicle, log.ego.back());
  const double s0 = route.project({eb0.x, eb0.y}).s, s1 = route.project({eb1.x, eb1.y}).s;
  m.route_progress =
      m.route_length > s0 ? std::clamp((s1 - s0) / (m.route_length - s0), 0.0, 1.0) : 0.0;
  m.route_completed = ep.route_completed;
  m.collision = log.collision_step >= 0;
  m.collision_time = m.collision ? log.collision_step * log.dt : kNan;
  m.collided_with = log.collision_with;
  m.sumo_collision = ep.sumo_collision_step >= 0;
  return m;
}

}  // namespace aimppi::sim::sumo
