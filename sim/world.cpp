// The episode runner: synchronous 0.1 s steps. At step k every participant
// decides from the state at k (agents see the ego delayed by their reaction
// time), then all move to k+1.
#include <algorithm>
#include <cmath>
#include <limits>

#include "aimppi/sim/episode.hpp"

namespace aimppi::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 0.1;

AgentPose agent_pose(const SimLane& lane, const AgentState& st) {
  const Point2 p = lane.center.point_at(st.s);
  return AgentPose{p.x, p.y, lane.center.heading_at(st.s), st.v};
}

// The ego as an agent's intent rule sees it at step k, `delay` steps late
// (the first recorded state before t = 0).
EgoView ego_view(const Scenario& sc, const EpisodeLog& log, int k, int delay) {
  const std::size_t now = static_cast<std::size_t>(std::max(k - delay, 0));
  const std::size_t before = static_cast<std::size_t>(std::max(k - delay - 3, 0));
  const EgoState& seen = log.ego[now];
  EgoView view;
  view.box = ego_box(sc.vehicle, seen);
  view.box_before = ego_box(sc.vehicle, log.ego[before]);
  view.speed = seen.speed;
  view.before_dt = now > before ? static_cast<double>(now - before) * kDt : 0.3;
  view.accel = now > before ? (seen.speed - log.ego[before].speed) / view.before_dt : 0.0;
  view.route_s = sc.ego_route.project({view.box.x, view.box.y}).s;
  view.cleared = conflict_cleared(sc, seen);
  return view;
}

}  // namespace

std::string_view to_string(Termination t) {
  switch (t) {
    case Termination::kTaskDone:
      return "task_done";
    case Termination::kCollision:
      return "collision";
    case Termination::kTimeLimit:
      return "time_limit";
  }
  return "unknown";
}

Status RunOptions::validate() const {
  if (!(post_task_time >= 0.0 && post_task_time <= 10.0))
    return Status::format(StatusCode::kInvalidOption, "run.post_task_time = %g: must be in [0, 10]",
                          post_task_time);
  if (!(history_time >= 0.0 && history_time <= 10.0))
    return Status::format(StatusCode::kInvalidOption, "run.history_time = %g: must be in [0, 10]",
                          history_time);
  if (!(merge_hold_time >= 0.0 && merge_hold_time <= 5.0))
    return Status::format(StatusCode::kInvalidOption, "run.merge_hold_time = %g: must be in [0, 5]",
                          merge_hold_time);
  if (!(post_collision_time >= 0.0 && post_collision_time <= 10.0))
    return Status::format(StatusCode::kInvalidOption,
                          "run.post_collision_time = %g: must be in [0, 10]", post_collision_time);
  for (const auto& o : coop_overrides) {
    if (o.step < 0 || !(o.cooperativeness >= 0.0 && o.cooperativeness <= 1.0)) {
      return Status::format(StatusCode::kInvalidOption,
                            "run.coop_overrides: agent %d at step %d, c = %g: the step must be "
                            ">= 0 and c in [0, 1]",
                            o.agent_id, o.step, o.cooperativeness);
    }
  }
  return Status::ok();
}

Box ego_box(const VehicleParams& vp, const EgoState& s) {
  const double off = vp.center_offset();
  return Box{s.x + off * std::cos(s.heading), s.y + off * std::sin(s.heading), s.heading, vp.length,
             vp.width};
}

bool in_target_lane(const Scenario& sc, const EgoState& s) {
  const Box b = ego_box(sc.vehicle, s);
  const Frenet f = sc.ego_route.project({b.x, b.y});
  return f.s >= sc.merge_s && std::abs(f.d) < 0.5 &&
         std::abs(wrap_angle(s.heading - f.heading)) < 5.0 * kPi / 180.0;
}

bool turn_cleared(const Scenario& sc, const EgoState& s) {
  const Box b = ego_box(sc.vehicle, s);
  return sc.ego_route.project({b.x, b.y}).s >= sc.clear_s;
}

bool conflict_cleared(const Scenario& sc, const EgoState& s) {
  const Box b = ego_box(sc.vehicle, s);
  switch (sc.config.kind) {
    case ScenarioKind::kAdjacentMerge: {
      const SimLane* start = sc.road.find(sc.ego_start_lane);
      return start != nullptr && !start->box_intrudes(b, 0.0);
    }
    case ScenarioKind::kOnrampMerge:
      return sc.ego_route.project({b.x, b.y}).s > sc.conflict_s + 0.5 * sc.vehicle.length;
    case ScenarioKind::kLeftTurn:
      return sc.ego_route.project({b.x, b.y}).s >= sc.clear_s;
  }
  return false;
}

namespace {

// The state of one running episode (run_episode): set up by start(), then
// per step k record() (the state at k, collision and task checks, the end),
// act() (the ego's observation and control), decide() (the agents' choices
// from the state at k) and advance() (everyone to k + 1).
struct Episode {
  const Scenario& sc;
  EgoController& controller;
  const RunOptions& options;
  Map map;  // the controller's task points into it: the episode must not move
  int n = 0;
  std::vector<const SimLane*> lanes;
  EpisodeLog log;
  std::vector<AgentParams> params;  // in effect (after interventions)
  std::size_t channels = 0, plan_points = 0;
  std::vector<AgentState> agents;
  EgoState ego;
  int max_steps = 0, hold_steps = 0, post_steps = 0, post_collision_steps = 0, history = 0;
  std::vector<AgentTrack> tracks;
  std::vector<VehicleSnapshot> others;
  std::vector<double> s_history, v_history;  // K*N: each agent's arc length and speed per step
  std::vector<AgentDecision> decisions;
  int in_lane_run = 0;
  int done_detected = -1;
  Box eb;     // the ego's box at k
  Control u;  // the ego's control at k
  const double nan = std::numeric_limits<double>::quiet_NaN();

  Episode(const Scenario& s, EgoController& c, const RunOptions& o)
      : sc(s), controller(c), options(o) {}
  Episode(const Episode&) = delete;
  Episode& operator=(const Episode&) = delete;

  Status start(std::uint64_t seed);
  bool record(int k);  // true: the episode ended at k
  Status act(int k);
  void decide(int k);
  Status advance(int k);
};

Status Episode::start(std::uint64_t seed) {
  map = sc.road.to_map();
  const EgoTask task = make_ego_task(sc, &sc.road, &map);
  if (Status s = controller.reset(task, seed); !s) {
    return Status::format(s.code(), "controller '%s': %s", controller.name().c_str(),
                          std::string(s.message()).c_str());
  }
  n = static_cast<int>(sc.agents.size());
  lanes.assign(n, nullptr);
  for (int i = 0; i < n; ++i) {
    lanes[i] = sc.road.find(sc.agents[i].lane_id);
    if (lanes[i] == nullptr) {
      return Status::format(StatusCode::kInvalidInput, "scenario: agent %d: lane %d does not exist",
                            sc.agents[i].id, sc.agents[i].lane_id);
    }
  }

  log.config = sc.config;
  log.policy = controller.name();
  log.policy_json = controller.describe_json();
  log.policy_independent = controller.agent_independent();
  log.dt = kDt;
  log.num_agents = n;
  for (const auto& a : sc.agents) {
    log.agent_ids.push_back(a.id);
    log.agent_params.push_back(a.params);
  }
  params = log.agent_params;  // in effect (after interventions)
  for (const auto& o : options.coop_overrides) {
    const bool known = std::any_of(sc.agents.begin(), sc.agents.end(),
                                   [&](const AgentSpec& a) { return a.id == o.agent_id; });
    if (!known) {
      return Status::format(StatusCode::kInvalidInput,
                            "run.coop_overrides: agent %d is not in the scenario", o.agent_id);
    }
  }
  log.coop_overrides = options.coop_overrides;
  log.report_channels = controller.report_channels();
  log.plan_points = controller.plan_points();
  channels = log.report_channels.size();
  plan_points = static_cast<std::size_t>(std::max(log.plan_points, 0));

  agents.assign(n, AgentState{});
  for (int i = 0; i < n; ++i) {
    agents[i] = AgentState{};
    agents[i].s = sc.agents[i].s0;
    agents[i].v = sc.agents[i].v0;
  }
  ego = sc.ego_start;

  max_steps = static_cast<int>(std::llround(sc.config.time_limit / kDt));
  hold_steps = static_cast<int>(std::llround(options.merge_hold_time / kDt));
  post_steps = static_cast<int>(std::llround(options.post_task_time / kDt));
  post_collision_steps = static_cast<int>(std::llround(options.post_collision_time / kDt));
  history = static_cast<int>(std::llround(options.history_time / kDt)) + 1;

  tracks.assign(n, AgentTrack{});
  for (int i = 0; i < n; ++i) {
    tracks[i].id = sc.agents[i].id;
    tracks[i].length = sc.agents[i].params.length;
    tracks[i].width = sc.agents[i].params.width;
  }
  decisions.assign(n, AgentDecision{});
  return Status::ok();
}

bool Episode::record(int k) {
  // Record the state at k.
  log.time.push_back(k * kDt);
  log.ego.push_back(ego);
  for (int i = 0; i < n; ++i) {
    log.agents.push_back(agent_pose(*lanes[i], agents[i]));
    s_history.push_back(agents[i].s);
    v_history.push_back(agents[i].v);
  }
  log.num_steps = k + 1;

  // Collision at k?
  eb = ego_box(sc.vehicle, ego);
  for (int i = 0; i < n && log.collision_step < 0; ++i) {
    const AgentPose& p = log.agent(k, i);
    if (boxes_overlap(
            eb, Box{p.x, p.y, p.heading, sc.agents[i].params.length, sc.agents[i].params.width})) {
      log.collision_step = k;
      log.collision_with = sc.agents[i].id;
    }
  }
  for (std::size_t b = 0; b < sc.barriers.size() && log.collision_step < 0; ++b) {
    if (boxes_overlap(eb, sc.barriers[b])) {
      log.collision_step = k;
      log.collision_with = kBarrierId0 - static_cast<std::int32_t>(b);
    }
  }
  // Task done at k?
  if (log.task_step < 0) {
    if (sc.task == TaskKind::kTurn) {
      if (turn_cleared(sc, ego)) log.task_step = k, done_detected = k;
    } else {
      in_lane_run = in_target_lane(sc, ego) ? in_lane_run + 1 : 0;
      if (in_lane_run > hold_steps) {
        log.task_step = k - hold_steps;
        done_detected = k;
      }
    }
  }
  const bool stop_collision =
      log.collision_step >= 0 && k >= log.collision_step + post_collision_steps;
  const bool stop_done = done_detected >= 0 && k >= done_detected + post_steps;
  const bool stop_time = k >= max_steps;
  if (stop_collision || stop_done || stop_time) {
    log.termination = log.collision_step >= 0 ? Termination::kCollision
                      : stop_done             ? Termination::kTaskDone
                                              : Termination::kTimeLimit;
    log.control.push_back(Control{});
    log.reports.insert(log.reports.end(), channels, nan);
    log.plans.insert(log.plans.end(), plan_points, Point2{nan, nan});
    const EgoView last = ego_view(sc, log, k, 0);
    for (int i = 0; i < n; ++i) {
      log.agent_mode.push_back(static_cast<std::uint8_t>(agents[i].mode));  // no new decision
      log.agent_cue.push_back(intent_cue(*lanes[i], sc.config.model, last, sc.agents[i].conflict,
                                         agents[i].s, 0.5 * params[i].length));
    }
    return true;
  }
  return false;
}

Status Episode::act(int k) {
  // Observation: tracks of the last `history` steps, back-extrapolated at
  // constant velocity before t = 0.
  for (int i = 0; i < n; ++i) {
    auto& h = tracks[i].history;
    h.clear();
    for (int j = history - 1; j >= 0; --j) {
      const int step = k - j;
      if (step >= 0) {
        h.push_back(log.agent(step, i));
      } else {
        AgentPose p = log.agent(0, i);
        const double back = step * kDt;  // negative time
        p.x += p.speed * std::cos(p.heading) * back;
        p.y += p.speed * std::sin(p.heading) * back;
        h.push_back(p);
      }
    }
  }
  Observation obs;
  obs.step = k;
  obs.time = k * kDt;
  obs.ego = ego;
  obs.agents = &tracks;
  ControllerReport report;
  if (Status s = act_checked(controller, obs, &u, &report); !s) return s;
  if (report.values.size() != channels) {
    return Status::format(StatusCode::kInternal,
                          "controller '%s': reported %zu values for %zu channels",
                          controller.name().c_str(), report.values.size(), channels);
  }
  log.reports.insert(log.reports.end(), report.values.begin(), report.values.end());
  for (std::size_t p = 0; p < plan_points; ++p) {
    log.plans.push_back(p < report.plan.size() ? report.plan[p] : Point2{nan, nan});
  }
  return Status::ok();
}

void Episode::decide(int k) {
  // Agents decide from the state at k (after this step's interventions).
  for (const auto& o : options.coop_overrides) {
    if (o.step != k) continue;
    for (int i = 0; i < n; ++i) {
      if (sc.agents[i].id == o.agent_id) params[i].cooperativeness = o.cooperativeness;
    }
  }
  others.clear();
  for (int i = 0; i < n; ++i) {
    const AgentPose& p = log.agent(k, i);
    others.push_back(
        {sc.agents[i].id,
         Box{p.x, p.y, p.heading, sc.agents[i].params.length, sc.agents[i].params.width}, p.speed});
  }
  for (std::size_t b = 0; b < sc.barriers.size(); ++b) {
    others.push_back({kBarrierId0 - static_cast<std::int32_t>(b), sc.barriers[b], 0.0});
  }
  EgoPerception perceived;
  perceived.now = VehicleSnapshot{0, eb, ego.speed};
  perceived.view = ego_view(sc, log, k, 0);
  for (int i = 0; i < n; ++i) {
    const AgentParams& ap = params[i];
    const int delay = static_cast<int>(std::llround(ap.intent_reaction_time / kDt));
    const std::size_t then = static_cast<std::size_t>(std::max(k - delay, 0));
    perceived.seen = ego_view(sc, log, k, delay);
    perceived.self_s_seen = s_history[then * n + i];
    perceived.self_v_seen = v_history[then * n + i];
    decisions[i] = decide_agent(*lanes[i], ap, agents[i], sc.config.model, others, sc.agents[i].id,
                                &perceived, sc.agents[i].conflict, kDt);
    log.agent_mode.push_back(static_cast<std::uint8_t>(decisions[i].mode));
    log.agent_cue.push_back(intent_cue(*lanes[i], sc.config.model, perceived.view,
                                       sc.agents[i].conflict, agents[i].s, 0.5 * ap.length));
  }
}

Status Episode::advance(int k) {
  // Everyone moves to k+1.
  Control applied;
  ego = step_bicycle(sc.vehicle, ego, u, kDt, &applied);
  if (!is_finite(ego)) {
    return Status::format(StatusCode::kInternal, "ego state became non-finite at t = %.1f s",
                          (k + 1) * kDt);
  }
  log.control.push_back(applied);
  for (int i = 0; i < n; ++i) {
    AgentState& st = agents[i];
    const double a = decisions[i].accel;
    const double v1 = st.v + a * kDt;
    if (v1 < 0.0) {
      st.s += a < 0.0 ? st.v * st.v / (-2.0 * a) : 0.0;  // stops within the step
      st.a = -st.v / kDt;
      st.v = 0.0;
    } else {
      st.s += 0.5 * (st.v + v1) * kDt;
      st.a = a;
      st.v = v1;
    }
    st.mode = decisions[i].mode;
    st.ego_ahead_steps = decisions[i].ego_ahead_steps;
    st.cue_off_steps = decisions[i].cue_off_steps;
    st.yielding = decisions[i].yielding;
  }
  return Status::ok();
}

}  // namespace

Status run_episode(const Scenario& sc, EgoController& controller, const RunOptions& options,
                   std::uint64_t seed, EpisodeLog* out) {
  if (Status s = options.validate(); !s) return s;
  Episode e(sc, controller, options);
  if (Status s = e.start(seed); !s) return s;
  for (int k = 0;; ++k) {
    if (e.record(k)) break;
    if (Status s = e.act(k); !s) return s;
    e.decide(k);
    if (Status s = e.advance(k); !s) return s;
  }
  *out = std::move(e.log);
  return Status::ok();
}

}  // namespace aimppi::sim
