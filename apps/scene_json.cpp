#include "scene_json.hpp"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "metrics_json.hpp"

namespace aimppi::cli {

namespace {

using nlohmann::json;

const auto& kAgentTypes = kAgentTypeNames;
const auto& kLaneTypes = kLaneTypeNames;
const auto num = number_or_null;

json ego_json(const EgoState& e) {
  return json::array({num(e.x), num(e.y), num(e.heading), num(e.speed), num(e.steering)});
}

// Thrown inside scene_from_json for a malformed document; becomes a Status.
struct Bad {
  std::string what;
};

double get_num(const json& j, const std::string& where) {
  if (j.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (!j.is_number()) throw Bad{where + " must be a number"};
  return j.get<double>();
}

const json& get_array(const json& j, std::size_t n, const std::string& where) {
  if (!j.is_array() || (n != 0 && j.size() != n)) {
    throw Bad{where + " must be an array" + (n ? " of " + std::to_string(n) : std::string())};
  }
  return j;
}

EgoState read_ego(const json& j, const std::string& where) {
  get_array(j, 5, where);
  return {get_num(j[0], where), get_num(j[1], where), get_num(j[2], where), get_num(j[3], where),
          get_num(j[4], where)};
}

Point2 read_point(const json& j, const std::string& where) {
  get_array(j, 2, where);
  return {get_num(j[0], where), get_num(j[1], where)};
}

template <std::size_t N>
int read_name(const json& j, const char* const (&names)[N], const std::string& where) {
  if (j.is_string()) {
    for (std::size_t i = 0; i < N; ++i) {
      if (j.get<std::string>() == names[i]) return static_cast<int>(i);
    }
  }
  std::string list;
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) list += '|';
    list += names[i];
  }
  throw Bad{where + " must be one of " + list};
}

AgentTrack read_agent(const json& a, const std::string& where) {
  if (!a.is_object()) throw Bad{where + " must be an object"};
  AgentTrack t;
  t.id = a.value("id", 0);
  if (a.contains("type"))
    t.type = static_cast<AgentType>(read_name(a["type"], kAgentTypes, where + ".type"));
  if (a.contains("length")) t.length = get_num(a["length"], where + ".length");
  if (a.contains("width")) t.width = get_num(a["width"], where + ".width");
  const json h = a.value("history", json::array());
  get_array(h, 0, where + ".history");
  for (std::size_t k = 0; k < h.size(); ++k) {
    const std::string w = where + ".history[" + std::to_string(k) + "]";
    get_array(h[k], 4, w);
    t.history.push_back(
        {get_num(h[k][0], w), get_num(h[k][1], w), get_num(h[k][2], w), get_num(h[k][3], w)});
  }
  return t;
}

Lane read_lane(const json& l, const std::string& where) {
  if (!l.is_object()) throw Bad{where + " must be an object"};
  Lane lane;
  lane.id = l.value("id", 0);
  if (l.contains("type"))
    lane.type = static_cast<LaneType>(read_name(l["type"], kLaneTypes, where + ".type"));
  if (l.contains("width")) lane.width = get_num(l["width"], where + ".width");
  if (l.contains("speed_limit"))
    lane.speed_limit = get_num(l["speed_limit"], where + ".speed_limit");
  const json c = l.value("centerline", json::array());
  get_array(c, 0, where + ".centerline");
  for (std::size_t k = 0; k < c.size(); ++k) {
    lane.centerline.push_back(read_point(c[k], where + ".centerline[" + std::to_string(k) + "]"));
  }
  const json successors = l.value("successors", json::array());
  for (const json& s : get_array(successors, 0, where + ".successors")) {
    if (!s.is_number_integer()) throw Bad{where + ".successors must hold lane ids"};
    lane.successors.push_back(s.get<std::int32_t>());
  }
  return lane;
}

void read_scene(const json& j, Scene* scene, Map* map) {
  if (!j.is_object()) throw Bad{"scene must be a JSON object"};
  Scene s;
  s.time = get_num(j.value("time", json(0.0)), "time");
  if (!j.contains("ego")) throw Bad{"ego is missing"};
  s.ego = read_ego(j["ego"], "ego");
  const json hist = j.value("ego_history", json::array());
  get_array(hist, 0, "ego_history");
  for (std::size_t k = 0; k < hist.size(); ++k) {
    s.ego_history.push_back(read_ego(hist[k], "ego_history[" + std::to_string(k) + "]"));
  }
  const json route = j.value("route", json::object());
  if (!route.is_object()) throw Bad{"route must be an object"};
  const json path = route.value("path", json::array());
  get_array(path, 0, "route.path");
  for (std::size_t k = 0; k < path.size(); ++k) {
    s.route.path.push_back(read_point(path[k], "route.path[" + std::to_string(k) + "]"));
  }
  if (route.contains("target_speed")) {
    s.route.target_speed = get_num(route["target_speed"], "route.target_speed");
  }
  const json agents = j.value("agents", json::array());
  get_array(agents, 0, "agents");
  for (std::size_t a = 0; a < agents.size(); ++a) {
    s.agents.push_back(read_agent(agents[a], "agents[" + std::to_string(a) + "]"));
  }
  Map m;
  const json lanes = j.value("lanes", json::array());
  get_array(lanes, 0, "lanes");
  for (std::size_t l = 0; l < lanes.size(); ++l) {
    m.lanes.push_back(read_lane(lanes[l], "lanes[" + std::to_string(l) + "]"));
  }
  *map = std::move(m);
  s.map = map->lanes.empty() ? nullptr : map;
  *scene = std::move(s);
}

}  // namespace

std::string scene_to_json(const Scene& scene) {
  json j;
  j["time"] = num(scene.time);
  j["ego"] = ego_json(scene.ego);
  j["ego_history"] = json::array();
  for (const auto& e : scene.ego_history) j["ego_history"].push_back(ego_json(e));
  json path = json::array();
  for (const auto& p : scene.route.path) path.push_back({num(p.x), num(p.y)});
  j["route"] = {{"path", path}, {"target_speed", num(scene.route.target_speed)}};
  j["agents"] = json::array();
  for (const auto& a : scene.agents) {
    json h = json::array();
    for (const auto& p : a.history) h.push_back({num(p.x), num(p.y), num(p.heading), num(p.speed)});
    const auto type = static_cast<std::size_t>(a.type);
    j["agents"].push_back({{"id", a.id},
                           {"type", type < std::size(kAgentTypes) ? kAgentTypes[type] : "vehicle"},
                           {"length", num(a.length)},
                           {"width", num(a.width)},
                           {"history", h}});
  }
  j["lanes"] = json::array();
  if (scene.map != nullptr) {
    for (const auto& l : scene.map->lanes) {
      json c = json::array();
      for (const auto& p : l.centerline) c.push_back({num(p.x), num(p.y)});
      const auto type = static_cast<std::size_t>(l.type);
      j["lanes"].push_back({{"id", l.id},
                            {"type", type < std::size(kLaneTypes) ? kLaneTypes[type] : "main"},
                            {"width", num(l.width)},
                            {"speed_limit", num(l.speed_limit)},
                            {"centerline", c},
                            {"successors", l.successors}});
    }
  }
  return j.dump();
}

Status scene_from_json(std::string_view text, Scene* scene, Map* map) {
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded()) return Status(StatusCode::kInvalidInput, "scene: not valid JSON");
  try {
    read_scene(j, scene, map);
  } catch (const Bad& b) {
    return Status(StatusCode::kInvalidInput, "scene: " + b.what);
  } catch (const json::exception& e) {
    return Status(StatusCode::kInvalidInput, std::string("scene: ") + e.what());
  }
  return Status::ok();
}

}  // namespace aimppi::cli
