// JSON descriptions of scenarios. Parsing never throws: nlohmann's
// non-throwing parse is used and every access is type-checked first.
#include <nlohmann/json.hpp>
#include <string>

#include "aimppi/sim/scenario.hpp"

namespace aimppi::sim {

namespace {

using nlohmann::json;

Status type_error(const std::string& field, const char* expected) {
  return Status::format(StatusCode::kInvalidInput, "scenario JSON: %s: must be %s", field.c_str(),
                        expected);
}

// Rejects members of `obj` not listed in `known`.
Status check_known(const json& obj, const std::string& prefix,
                   std::initializer_list<const char*> known) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool found = false;
    for (const char* k : known) found = found || it.key() == k;
    if (!found) {
      return Status::format(StatusCode::kInvalidInput, "scenario JSON: unknown field '%s%s'",
                            prefix.c_str(), it.key().c_str());
    }
  }
  return Status::ok();
}

Status read_number(const json& obj, const std::string& prefix, const char* key, double* out) {
  const auto it = obj.find(key);
  if (it == obj.end()) return Status::ok();
  if (!it->is_number()) return type_error(prefix + key, "a number");
  *out = it->get<double>();
  return Status::ok();
}

Status read_int(const json& obj, const std::string& prefix, const char* key, int* out) {
  const auto it = obj.find(key);
  if (it == obj.end()) return Status::ok();
  if (!it->is_number_integer()) return type_error(prefix + key, "an integer");
  const auto v = it->get<long long>();
  if (v < -1000000 || v > 1000000) return type_error(prefix + key, "an integer in [-1e6, 1e6]");
  *out = static_cast<int>(v);
  return Status::ok();
}

Status read_range(const json& obj, const std::string& prefix, const char* key, Range* out) {
  const auto it = obj.find(key);
  if (it == obj.end()) return Status::ok();
  if (it->is_number()) {
    out->lo = out->hi = it->get<double>();
    return Status::ok();
  }
  if (it->is_array() && it->size() == 2 && (*it)[0].is_number() && (*it)[1].is_number()) {
    out->lo = (*it)[0].get<double>();
    out->hi = (*it)[1].get<double>();
    return Status::ok();
  }
  return type_error(prefix + key, "a number or an array [lo, hi] of two numbers");
}

Status read_object(const json& root, const char* key, const json** out) {
  *out = nullptr;
  const auto it = root.find(key);
  if (it == root.end()) return Status::ok();
  if (!it->is_object()) return type_error(key, "an object");
  *out = &*it;
  return Status::ok();
}

#define AIMPPI_TRY(expr)                    \
  do {                                      \
    if (Status s_ = (expr); !s_) return s_; \
  } while (0)

Status parse_into(const json& root, ScenarioConfig* c) {
  AIMPPI_TRY(check_known(root, "",
                         {"scenario", "seed", "time_limit", "geometry", "traffic", "agents", "ego",
                          "model", "description"}));
  if (const auto it = root.find("seed"); it != root.end()) {
    if (!it->is_number_unsigned() && !(it->is_number_integer() && it->get<long long>() >= 0)) {
      return type_error("seed", "a non-negative integer");
    }
    c->seed = it->get<std::uint64_t>();
  }
  if (const auto it = root.find("description"); it != root.end() && !it->is_string()) {
    return type_error("description", "a string");
  }
  AIMPPI_TRY(read_number(root, "", "time_limit", &c->time_limit));
  const json* o = nullptr;
  AIMPPI_TRY(read_object(root, "geometry", &o));
  if (o) {
    const std::string p = "geometry.";
    AIMPPI_TRY(
        check_known(*o, p,
                    {"lane_width", "ego_lane_length", "ramp_length", "ramp_angle", "ramp_radius",
                     "approach_length", "turn_radius", "hold_distance", "edge_distance"}));
    auto& g = c->geometry;
    AIMPPI_TRY(read_number(*o, p, "lane_width", &g.lane_width));
    AIMPPI_TRY(read_number(*o, p, "ego_lane_length", &g.ego_lane_length));
    AIMPPI_TRY(read_number(*o, p, "ramp_length", &g.ramp_length));
    AIMPPI_TRY(read_number(*o, p, "ramp_angle", &g.ramp_angle));
    AIMPPI_TRY(read_number(*o, p, "ramp_radius", &g.ramp_radius));
    AIMPPI_TRY(read_number(*o, p, "approach_length", &g.approach_length));
    AIMPPI_TRY(read_number(*o, p, "turn_radius", &g.turn_radius));
    AIMPPI_TRY(read_number(*o, p, "hold_distance", &g.hold_distance));
    AIMPPI_TRY(read_number(*o, p, "edge_distance", &g.edge_distance));
  }
  AIMPPI_TRY(read_object(root, "traffic", &o));
  if (o) {
    const std::string p = "traffic.";
    AIMPPI_TRY(check_known(
        *o, p, {"count", "gap", "lead_offset", "arrival_offset", "initial_speed_ratio"}));
    auto& t = c->traffic;
    AIMPPI_TRY(read_int(*o, p, "count", &t.count));
    AIMPPI_TRY(read_range(*o, p, "gap", &t.gap));
    AIMPPI_TRY(read_range(*o, p, "lead_offset", &t.lead_offset));
    AIMPPI_TRY(read_range(*o, p, "arrival_offset", &t.arrival_offset));
    AIMPPI_TRY(read_range(*o, p, "initial_speed_ratio", &t.initial_speed_ratio));
  }
  AIMPPI_TRY(read_object(root, "agents", &o));
  if (o) {
    const std::string p = "agents.";
    for (auto it = o->begin(); it != o->end(); ++it) {
      const AgentField* f = nullptr;
      for (const AgentField& x : kAgentFields) f = it.key() == x.name ? &x : f;
      if (f == nullptr) {
        return Status::format(StatusCode::kInvalidInput, "scenario JSON: unknown field '%s%s'",
                              p.c_str(), it.key().c_str());
      }
      AIMPPI_TRY(read_range(*o, p, f->name, &(c->agents.*f->member)));
    }
  }
  AIMPPI_TRY(read_object(root, "ego", &o));
  if (o) {
    const std::string p = "ego.";
    AIMPPI_TRY(check_known(*o, p, {"initial_speed", "target_speed"}));
    AIMPPI_TRY(read_number(*o, p, "initial_speed", &c->ego.initial_speed));
    AIMPPI_TRY(read_number(*o, p, "target_speed", &c->ego.target_speed));
  }
  AIMPPI_TRY(read_object(root, "model", &o));
  if (o) {
    const std::string p = "model.";
    for (auto it = o->begin(); it != o->end(); ++it) {
      const ModelField* f = nullptr;
      for (const ModelField& x : kModelFields) f = it.key() == x.name ? &x : f;
      if (f == nullptr) {
        return Status::format(StatusCode::kInvalidInput, "scenario JSON: unknown field '%s%s'",
                              p.c_str(), it.key().c_str());
      }
      AIMPPI_TRY(read_number(*o, p, f->name, &(c->model.*f->member)));
    }
  }
  return Status::ok();
}

json range_json(const Range& r) {
  return json::array({r.lo, r.hi});
}

}  // namespace

Status scenario_from_json(std::string_view text, const ScenarioConfig& base, ScenarioConfig* out) {
  const json root = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  if (root.is_discarded()) {
    return Status(StatusCode::kInvalidInput, "scenario JSON: not valid JSON");
  }
  if (!root.is_object()) return type_error("(top level)", "an object");
  if (const auto it = root.find("scenario"); it != root.end()) {
    if (!it->is_string()) return type_error("scenario", "a string");
    const auto kind = parse_scenario_kind(it->get<std::string>());
    if (!kind) {
      return Status::format(StatusCode::kInvalidInput,
                            "scenario JSON: scenario = '%s': must be adjacent-merge, onramp-merge "
                            "or left-turn",
                            it->get<std::string>().c_str());
    }
    if (*kind != base.kind) {
      return Status::format(StatusCode::kInvalidInput,
                            "scenario JSON: scenario = '%s': does not match the requested '%s'",
                            it->get<std::string>().c_str(),
                            std::string(to_string(base.kind)).c_str());
    }
  }
  ScenarioConfig c = base;
  AIMPPI_TRY(parse_into(root, &c));
  AIMPPI_TRY(c.validate());
  *out = c;
  return Status::ok();
}

Status scenario_from_json(std::string_view text, ScenarioConfig* out) {
  const json root = json::parse(text.begin(), text.end(), nullptr, false);
  if (root.is_discarded())
    return Status(StatusCode::kInvalidInput, "scenario JSON: not valid JSON");
  if (!root.is_object()) return type_error("(top level)", "an object");
  const auto it = root.find("scenario");
  if (it == root.end()) {
    return Status(StatusCode::kInvalidInput, "scenario JSON: scenario: missing (the family name)");
  }
  if (!it->is_string()) return type_error("scenario", "a string");
  const auto kind = parse_scenario_kind(it->get<std::string>());
  if (!kind) {
    return Status::format(StatusCode::kInvalidInput,
                          "scenario JSON: scenario = '%s': must be adjacent-merge, onramp-merge or "
                          "left-turn",
                          it->get<std::string>().c_str());
  }
  return scenario_from_json(text, default_config(*kind), out);
}

std::string scenario_to_json(const ScenarioConfig& c) {
  json j;
  j["scenario"] = std::string(to_string(c.kind));
  j["seed"] = c.seed;
  j["time_limit"] = c.time_limit;
  const auto& g = c.geometry;
  j["geometry"] = {{"lane_width", g.lane_width},      {"ego_lane_length", g.ego_lane_length},
                   {"ramp_length", g.ramp_length},    {"ramp_angle", g.ramp_angle},
                   {"ramp_radius", g.ramp_radius},    {"approach_length", g.approach_length},
                   {"turn_radius", g.turn_radius},    {"hold_distance", g.hold_distance},
                   {"edge_distance", g.edge_distance}};
  const auto& t = c.traffic;
  j["traffic"] = {{"count", t.count},
                  {"gap", range_json(t.gap)},
                  {"lead_offset", range_json(t.lead_offset)},
                  {"arrival_offset", range_json(t.arrival_offset)},
                  {"initial_speed_ratio", range_json(t.initial_speed_ratio)}};
  j["agents"] = json::object();
  for (const AgentField& f : kAgentFields) j["agents"][f.name] = range_json(c.agents.*f.member);
  j["ego"] = {{"initial_speed", c.ego.initial_speed}, {"target_speed", c.ego.target_speed}};
  j["model"] = json::object();
  for (const ModelField& f : kModelFields) j["model"][f.name] = c.model.*f.member;
  return j.dump(2);
}

}  // namespace aimppi::sim
