// The episode file (.npz): arrays of the log plus the scenario geometry and a
// JSON metadata member. Layout documented in docs/simulator.md.
#include <nlohmann/json.hpp>

#include "aimppi/sim/episode.hpp"
#include "aimppi/sim/npz.hpp"

namespace aimppi::sim {

namespace {

using nlohmann::json;

const char* const kAgentParamNames[] = {"desired_speed",
                                        "time_headway",
                                        "min_gap",
                                        "max_accel",
                                        "comfortable_decel",
                                        "exponent",
                                        "cooperativeness",
                                        "response_threshold",
                                        "intent_reaction_time",
                                        "perception_time",
                                        "yield_decel",
                                        "cut_in_decel",
                                        "max_decel",
                                        "length",
                                        "width"};

json vehicle_json(const VehicleParams& v) {
  return {{"wheelbase", v.wheelbase},
          {"length", v.length},
          {"width", v.width},
          {"rear_overhang", v.rear_overhang},
          {"max_steering", v.max_steering},
          {"max_steering_rate", v.max_steering_rate},
          {"max_accel", v.max_accel},
          {"max_decel", v.max_decel},
          {"max_speed", v.max_speed}};
}

}  // namespace

Status write_episode(const std::string& path, const Scenario& sc, const EpisodeLog& log,
                     const std::string& extra_meta_json) {
  NpzWriter w;
  if (Status st = episode_archive(sc, log, extra_meta_json, &w); !st) return st;
  return w.write(path);
}

Status episode_archive(const Scenario& sc, const EpisodeLog& log,
                       const std::string& extra_meta_json, NpzWriter* out) {
  NpzWriter& w = *out;
  w = NpzWriter();
  const std::size_t K = static_cast<std::size_t>(log.num_steps);
  const std::size_t N = static_cast<std::size_t>(log.num_agents);
  const std::size_t C = log.report_channels.size();
  const std::size_t P = static_cast<std::size_t>(log.plan_points);
  w.add_f64("time", {K}, log.time);

  std::vector<double> ego, box, ctrl;
  ego.reserve(K * 5);
  for (std::size_t k = 0; k < K; ++k) {
    const EgoState& e = log.ego[k];
    ego.insert(ego.end(), {e.x, e.y, e.heading, e.speed, e.steering});
    const Box b = ego_box(sc.vehicle, e);
    box.insert(box.end(), {b.x, b.y, b.heading});
    ctrl.insert(ctrl.end(), {log.control[k].accel, log.control[k].steering_rate});
  }
  w.add_f64("ego", {K, 5}, ego);
  w.add_f64("ego_box", {K, 3}, box);
  w.add_f64("ego_control", {K, 2}, ctrl);

  std::vector<float> agents;
  agents.reserve(K * N * 4);
  for (const auto& p : log.agents) {
    agents.insert(agents.end(), {static_cast<float>(p.x), static_cast<float>(p.y),
                                 static_cast<float>(p.heading), static_cast<float>(p.speed)});
  }
  w.add_f32("agents", {K, N, 4}, agents);
  w.add_u8("agent_mode", {K, N}, log.agent_mode);
  w.add_u8("agent_cue", {K, N}, log.agent_cue);
  w.add_i32("agent_ids", {N}, log.agent_ids);
  std::vector<double> params, coop;
  for (const auto& a : log.agent_params) {
    params.insert(params.end(),
                  {a.idm.desired_speed, a.idm.time_headway, a.idm.min_gap, a.idm.max_accel,
                   a.idm.comfortable_decel, a.idm.exponent, a.cooperativeness, a.response_threshold,
                   a.intent_reaction_time, a.perception_time, a.yield_decel, a.cut_in_decel,
                   a.max_decel, a.length, a.width});
    coop.push_back(a.cooperativeness);
  }
  w.add_f64("agent_params", {N, std::size(kAgentParamNames)}, params);
  w.add_f64("agent_coop", {N}, coop);
  w.add_f64("reports", {K, C}, log.reports);
  if (P > 0) {
    std::vector<float> plans;
    for (const auto& p : log.plans) {
      plans.push_back(static_cast<float>(p.x));
      plans.push_back(static_cast<float>(p.y));
    }
    w.add_f32("plans", {K, P, 2}, plans);
  }

  // Road: all centrelines concatenated, with offsets per lane.
  std::vector<double> pts, info;
  std::vector<std::int32_t> offsets{0};
  for (const auto& l : sc.road.lanes) {
    for (const auto& p : l.center.points()) pts.insert(pts.end(), {p.x, p.y});
    offsets.push_back(static_cast<std::int32_t>(pts.size() / 2));
    info.insert(info.end(),
                {static_cast<double>(l.id), static_cast<double>(l.type), l.width, l.speed_limit});
  }
  w.add_f64("lane_points", {pts.size() / 2, 2}, pts);
  w.add_i32("lane_offsets", {offsets.size()}, offsets);
  w.add_f64("lane_info", {sc.road.lanes.size(), 4}, info);
  std::vector<double> barriers, route;
  for (const auto& b : sc.barriers)
    barriers.insert(barriers.end(), {b.x, b.y, b.heading, b.length, b.width});
  w.add_f64("barriers", {sc.barriers.size(), 5}, barriers);
  for (const auto& p : sc.ego_route.points()) route.insert(route.end(), {p.x, p.y});
  w.add_f64("route", {route.size() / 2, 2}, route);

  json meta;
  meta["format"] = "aimppi-episode";
  meta["version"] = 2;
  meta["scenario"] = std::string(to_string(log.config.kind));
  meta["seed"] = log.config.seed;
  meta["config"] = json::parse(scenario_to_json(log.config), nullptr, false);
  meta["policy"] = log.policy;
  meta["policy_params"] = json::parse(log.policy_json, nullptr, false);
  meta["policy_independent"] = log.policy_independent;
  meta["dt"] = log.dt;
  meta["num_steps"] = log.num_steps;
  meta["num_agents"] = log.num_agents;
  meta["termination"] = std::string(to_string(log.termination));
  meta["task_step"] = log.task_step;
  meta["collision_step"] = log.collision_step;
  meta["collision_with"] = log.collision_with;
  meta["vehicle"] = vehicle_json(sc.vehicle);
  meta["report_channels"] = log.report_channels;
  meta["agent_param_names"] =
      std::vector<std::string>(std::begin(kAgentParamNames), std::end(kAgentParamNames));
  meta["coop_overrides"] = json::array();
  for (const auto& o : log.coop_overrides) {
    meta["coop_overrides"].push_back(
        {{"agent_id", o.agent_id}, {"step", o.step}, {"cooperativeness", o.cooperativeness}});
  }
  meta["agent_mode_names"] = {"free", "yield", "follow_ego", "block", "ignore"};
  meta["lane_type_names"] =
      std::vector<std::string>(std::begin(kLaneTypeNames), std::end(kLaneTypeNames));
  meta["task"] = sc.task == TaskKind::kTurn ? "turn" : "merge";
  meta["ego_start_lane"] = sc.ego_start_lane;
  meta["target_lane"] = sc.target_lane;
  meta["conflict_lane"] = sc.conflict_lane;
  meta["route_marks"] = {{"conflict_s", sc.conflict_s}, {"hold_s", sc.hold_s},
                         {"edge_s", sc.edge_s},         {"entry_s", sc.entry_s},
                         {"clear_s", sc.clear_s},       {"lane_end_s", sc.lane_end_s},
                         {"merge_s", sc.merge_s}};
  if (!extra_meta_json.empty()) {
    const json extra = json::parse(extra_meta_json, nullptr, false);
    if (extra.is_discarded() || !extra.is_object()) {
      return Status(StatusCode::kInvalidInput,
                    "write_episode: extra metadata is not a JSON object");
    }
    for (auto it = extra.begin(); it != extra.end(); ++it) meta[it.key()] = it.value();
  }
  // NaN is not JSON: nlohmann writes it as null, which Python reads as None.
  w.add_text("meta", meta.dump());
  return Status::ok();
}

}  // namespace aimppi::sim
