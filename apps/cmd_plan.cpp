// `aimppi plan`: plans one scene given as JSON (scene_json.hpp) and prints
// the plan: what a program embedding the library would get back, and what
// the Python module's Planner.plan is checked against.
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "aimppi/planner.hpp"
#include "commands.hpp"
#include "metrics_json.hpp"
#include "planner_args.hpp"
#include "scene_json.hpp"

namespace aimppi::cli {

namespace {

const char* kPlanHelp =
    R"(usage: aimppi plan --scene FILE.json [--cycles N] [planner options] [--json]

Plans the scene of FILE.json (the JSON form of docs/python.md, which the
Python module's Scene.to_json writes) N times in a row (default 1) with one
planner, as a caller replanning on an unchanged scene would, and prints the
last plan: status, controls, trajectory, costs and intents.
)";

const auto num = number_or_null;

nlohmann::json plan_json(const Plan& plan) {
  nlohmann::json j;
  j["status"] = std::string(to_string(plan.status.code()));
  j["message"] = std::string(plan.status.message());
  j["outcome"] = std::string(to_string(plan.outcome()));
  j["fallback"] = plan.fallback;
  j["controls"] = nlohmann::json::array();
  for (const auto& u : plan.controls) j["controls"].push_back({num(u.accel), num(u.steering_rate)});
  j["trajectory"] = nlohmann::json::array();
  for (const auto& s : plan.trajectory) {
    j["trajectory"].push_back({num(s.x), num(s.y), num(s.heading), num(s.speed), num(s.steering)});
  }
  const Diagnostics& d = plan.diagnostics;
  j["costs"] = {{"tracking", num(d.chosen.tracking)}, {"speed", num(d.chosen.speed)},
                {"effort", num(d.chosen.effort)},     {"terminal", num(d.chosen.terminal)},
                {"risk", num(d.chosen.risk)},         {"total", num(d.chosen.total())}};
  j["intents"] = nlohmann::json::array();
  for (int a = 0; a < d.intent_count; ++a) {
    const AgentIntent& i = d.intents[static_cast<std::size_t>(a)];
    j["intents"].push_back({{"id", i.id},
                            {"p_yield", num(i.p_yield)},
                            {"p_proceed", num(i.p_proceed)},
                            {"p_no_conflict", num(i.p_no_conflict)},
                            {"ood", i.ood}});
  }
  j["collision_profile"] = nlohmann::json::array();
  for (double p : d.collision_profile) j["collision_profile"].push_back(num(p));
  j["total_ms"] = d.times.total_ms;
  return j;
}

}  // namespace

int plan(const Args& args) {
  if (args.flag("help")) {
    std::cout << kPlanHelp << planner_options_help();
    return 0;
  }
  std::vector<std::string> known = {"scene", "cycles", "json", "help"};
  known.insert(known.end(), planner_option_names().begin(), planner_option_names().end());
  args.reject_unknown(known);
  if (!args.has("scene")) throw UsageError{"--scene FILE.json is required"};
  const std::string text = read_text_file(args.get_string("scene", ""), "--scene");
  Scene scene;
  Map map;
  if (Status s = scene_from_json(text, &scene, &map); !s) {
    throw UsageError{"--scene: " + std::string(s.message())};
  }
  const int cycles = static_cast<int>(args.get_int("cycles", 1, 1, 100000));
  Planner planner(planner_options(args));
  if (!planner.setup_status()) {
    std::cerr << "aimppi plan: " << planner.setup_status().message() << "\n";
  }
  const Plan* last = nullptr;
  for (int c = 0; c < cycles; ++c) last = &planner.plan(scene);
  const nlohmann::json j = plan_json(*last);
  std::string text_out =
      "status " + j["status"].get<std::string>() + " (" + j["outcome"].get<std::string>() + ")";
  if (!last->controls.empty()) {
    text_out += ", first control accel " + std::to_string(last->controls[0].accel) +
                " m/s^2, steering rate " + std::to_string(last->controls[0].steering_rate) +
                " rad/s";
  }
  emit(args, j, text_out + "\n");
  return last->fallback ? 1 : 0;
}

}  // namespace aimppi::cli
