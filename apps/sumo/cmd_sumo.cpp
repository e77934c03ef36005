// `aimppi sumo run|net|eval`: the SUMO bridge on the command line.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "aimppi/sim/planner_controller.hpp"
#include "commands.hpp"
#include "metrics_json.hpp"
#include "planner_args.hpp"
#include "sumo/sumo_args.hpp"
#include "sumo/sumo_commands.hpp"

namespace aimppi::cli {

namespace {

namespace fs = std::filesystem;

const char* kSumoHelp = R"(usage: aimppi sumo <run|net|eval> [options]

Drives the ego through SUMO's traffic (libsumo; docs/sumo.md).
  run   one episode: --scenario NAME (the project's scenario as a SUMO network,
        its drivers' SUMO types from their cooperativeness), or --net FILE
        --routes FILE --ego ID (a network of your own); metrics, --log, --plot
  net   writes the SUMO network and routes of a scenario: --scenario NAME
        --out DIR (with --seed, --coop, --config as for run)
  eval  the evaluation of `aimppi eval` in SUMO: scenarios x methods x runs,
        episodes in parallel processes (aimppi sumo eval --help)
)";

const char* kRunHelp = R"(usage: aimppi sumo run --scenario NAME [options]
       aimppi sumo run --net FILE [--routes FILE] --ego ID [options]

One closed-loop episode in SUMO and its metrics (docs/sumo.md).
  --scenario NAME   adjacent-merge, onramp-merge or left-turn, written as a
                    SUMO network; --seed, --coop, --config as for aimppi run
  --net FILE        a SUMO network of your own (.net.xml), with
  --routes FILE     its route file(s), comma-separated, and
  --ego ID          the vehicle the controller drives (default ego)
  --time-limit S    network runs: seconds (default 60)
  --target-speed V  network runs: m/s along the route (default 10)
  --policy NAME     planner (default) or a built-in policy (scenario runs)
  --log FILE        the episode log (.npz, the format of the own simulator)
  --plot FILE       render the episode to a PNG
  --json            one JSON object on standard output
)";

std::unique_ptr<sim::EgoController> controller_of(const Args& args, bool network) {
  const std::string name = args.get_string("policy", "planner");
  if (name == "planner") return std::make_unique<sim::PlannerController>(planner_options(args));
  const auto kind = sim::parse_policy_kind(name);
  if (!kind) throw UsageError{"--policy = '" + name + "': must be planner or a built-in policy"};
  if (network) throw UsageError{"--policy " + name + ": network runs take the planner only"};
  return sim::make_policy(*kind, sim::default_policy_options(*kind));
}

// Writes the log (and the plot); returns an exit status.
int write_outputs(const Args& args, const sim::Scenario& sc, const sim::sumo::SumoEpisode& ep,
                  const nlohmann::json& meta, nlohmann::json* j) {
  std::string log_path = args.get_string("log", "");
  const std::string plot = args.get_string("plot", "");
  const bool temp = log_path.empty() && !plot.empty();
  if (temp) log_path = (fs::path(ep.sumo_log).parent_path() / "episode.npz").string();
  if (log_path.empty() || ep.log.num_steps == 0) return 0;
  if (Status s = sim::write_episode(log_path, sc, ep.log, meta.dump()); !s) {
    std::cerr << "aimppi sumo run: --log: " << s.message() << "\n";
    return 1;
  }
  if (!temp) (*j)["log"] = log_path;
  if (!plot.empty()) {
    if (run_python_module("aimppi.tools.render_episode", {log_path, plot}) != 0) {
      std::cerr << "aimppi sumo run: --plot " << plot << ": the renderer failed\n";
      return 1;
    }
    (*j)["plot"] = plot;
  }
  return 0;
}

// A work folder the run made itself goes once the run succeeded; one given
// with --work-dir, or that of a failed run (its SUMO log), stays.
void drop_work_dir(const Args& args, const sim::sumo::SumoEpisode& ep, const Status& s,
                   nlohmann::json* j) {
  if (args.has("work-dir") || !s || ep.sumo_log.empty()) return;
  std::error_code ec;
  fs::remove_all(fs::path(ep.sumo_log).parent_path(), ec);
  j->erase("sumo_log");
}

nlohmann::json sumo_json(const sim::sumo::SumoEpisode& ep) {
  return {{"sumo_collision", ep.sumo_collision_step >= 0},
          {"sumo_collision_time", ep.sumo_collision_step >= 0
                                      ? nlohmann::json(ep.sumo_collision_step * ep.log.dt)
                                      : nlohmann::json(nullptr)},
          {"sumo_collision_with", ep.sumo_collision_with},
          {"sumo_collisions", ep.sumo_collisions},
          {"sumo_log", ep.sumo_log}};
}

int run_network_cmd(const Args& args, const sim::sumo::SumoOptions& so) {
  sim::sumo::NetworkRun net;
  net.net = args.get_string("net", "");
  net.routes = args.get_string("routes", "");
  net.ego_id = args.get_string("ego", net.ego_id);
  net.time_limit = args.get_double("time-limit", net.time_limit, 0.1, 3600.0);
  net.target_speed = args.get_double("target-speed", net.target_speed, 0.1, 40.0);
  auto controller = controller_of(args, true);
  sim::sumo::SumoEpisode ep;
  const std::uint64_t seed = static_cast<std::uint64_t>(args.get_int("seed", 1, 0, 1LL << 62));
  const Status s = sim::sumo::run_network(net, *controller, sim::RunOptions(), so, seed, &ep);
  const sim::sumo::NetworkMetrics m = sim::sumo::network_metrics(ep);
  nlohmann::json j = {{"world", "sumo"},
                      {"net", net.net},
                      {"ego", net.ego_id},
                      {"steps", ep.log.num_steps},
                      {"vehicles", ep.log.num_agents},
                      {"metrics",
                       {{"duration", m.duration},
                        {"mean_velocity", m.mean_velocity},
                        {"travelled_distance", m.travelled_distance},
                        {"route_length", m.route_length},
                        {"route_progress", m.route_progress},
                        {"route_completed", m.route_completed},
                        {"collision", m.collision},
                        {"collision_time", number_or_null(m.collision_time)},
                        {"collided_with", m.collided_with}}}};
  j.update(sumo_json(ep));
  nlohmann::json meta = {{"scenario", "sumo-network"}, {"world", "sumo"}, {"net", net.net}};
  if (!s) j["error"] = meta["error"] = std::string(s.message());
  const int out = write_outputs(args, ep.scenario, ep, meta, &j);
  std::ostringstream t;
  t << "sumo network " << net.net << ", ego " << net.ego_id << ": " << ep.log.num_steps
    << " steps, " << ep.log.num_agents << " other vehicles\n"
    << "  route progress       " << m.route_progress * 100.0 << " % of " << m.route_length << " m"
    << (m.route_completed ? " (completed)" : "") << "\n"
    << "  mean velocity        " << m.mean_velocity << " m/s\n"
    << "  collision            " << (m.collision ? "yes" : "no")
    << " (SUMO: " << (ep.sumo_collision_step >= 0 ? "yes" : "no") << ")\n";
  if (!s)
    std::cerr << "aimppi sumo run: " << s.message() << " (SUMO's log: " << ep.sumo_log << ")\n";
  drop_work_dir(args, ep, s, &j);
  emit(args, j, t.str());
  return !s ? 1 : out;
}

int run_cmd(const Args& args) {
  if (args.flag("help")) {
    std::cout << kRunHelp << sumo_options_help() << planner_options_help();
    return 0;
  }
  std::vector<std::string> known = {"scenario", "policy", "seed",       "coop",         "config",
                                    "log",      "plot",   "json",       "help",         "net",
                                    "routes",   "ego",    "time-limit", "target-speed", "quiet"};
  for (const auto& n : sumo_option_names()) known.push_back(n);
  known.insert(known.end(), planner_option_names().begin(), planner_option_names().end());
  args.reject_unknown(known);
  const sim::sumo::SumoOptions so = sumo_options(args);
  if (args.has("net")) return run_network_cmd(args, so);
  for (const char* n : {"routes", "ego", "time-limit", "target-speed"}) {
    if (args.has(n)) {
      throw UsageError{std::string("--") + n +
                       " is for --net runs (a scenario's time limit is in its --config)"};
    }
  }
  const std::string name = args.get_string("scenario", "");
  const auto kind = sim::parse_scenario_kind(name);
  if (!kind) throw UsageError{"--scenario '" + name + "' or --net FILE is required"};
  const sim::ScenarioConfig config = scenario_config(args, *kind);
  sim::Scenario scenario;
  if (Status s = sim::build_scenario(config, &scenario); !s) {
    throw UsageError{"scenario: " + std::string(s.message())};
  }
  auto controller = controller_of(args, false);
  sim::sumo::SumoEpisode ep;
  const Status s =
      sim::sumo::run_scenario(scenario, *controller, sim::RunOptions(), so, config.seed, &ep);
  nlohmann::json j = {{"world", "sumo"},
                      {"scenario", name},
                      {"policy", controller->name()},
                      {"seed", config.seed},
                      {"agents", ep.log.num_agents},
                      {"steps", ep.log.num_steps}};
  j.update(sumo_json(ep));
  nlohmann::json meta = {{"world", "sumo"}};
  std::string text;
  if (ep.log.num_steps > 0) {
    const sim::Metrics m = sim::compute_metrics(ep.scenario, ep.log);
    j["metrics"] = meta["metrics"] = metrics_json(m);
    double c = 0.0;
    for (const auto& a : scenario.agents) c += a.params.cooperativeness;
    c /= std::max<std::size_t>(1, scenario.agents.size());
    j["mean_cooperativeness"] = c;
    text = metrics_text(name + " (SUMO)", controller->name(), config, ep.log, m, c);
    text += "  SUMO collision       " +
            (ep.sumo_collision_step >= 0 ? "yes, with " + ep.sumo_collision_with : "no") + "\n";
  }
  if (!s) {
    j["error"] = meta["error"] = std::string(s.message());
    std::cerr << "aimppi sumo run: " << s.message() << " (SUMO's log: " << ep.sumo_log << ")\n";
  }
  const int out =
      write_outputs(args, ep.scenario.road.lanes.empty() ? scenario : ep.scenario, ep, meta, &j);
  drop_work_dir(args, ep, s, &j);
  emit(args, j, text);
  return !s ? 1 : out;
}

int net_cmd(const Args& args) {
  args.reject_unknown(
      {"scenario", "seed", "coop", "config", "out", "json", "help", "netconvert", "driver-sigma"});
  const std::string name = args.get_string("scenario", "");
  const auto kind = sim::parse_scenario_kind(name);
  if (!kind) throw UsageError{"--scenario: '" + name + "' is not a simulator scenario"};
  if (!args.has("out")) throw UsageError{"--out DIR is required"};
  sim::Scenario scenario;
  if (Status s = sim::build_scenario(scenario_config(args, *kind), &scenario); !s) {
    throw UsageError{"scenario: " + std::string(s.message())};
  }
  sim::sumo::SumoOptions so = sumo_options(args);
  so.work_dir = args.get_string("out", "");
  sim::sumo::NetworkFiles files;
  if (Status s = sim::sumo::write_scenario_network(scenario, so, &files); !s) {
    std::cerr << "aimppi sumo net: " << s.message() << "\n";
    return 1;
  }
  const nlohmann::json j = {{"net", files.net}, {"routes", files.routes}};
  emit(args, j, "network " + files.net + "\nroutes  " + files.routes + "\n");
  return 0;
}

}  // namespace

int sumo(const std::vector<std::string>& argv) {
  if (argv.empty() || argv[0] == "--help" || argv[0] == "help") {
    std::cout << kSumoHelp;
    return argv.empty() ? 2 : 0;
  }
  const std::string sub = argv[0];
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  const Args args = parse_command_args(rest);
  if (sub == "run") return run_cmd(args);
  if (sub == "net") return net_cmd(args);
  if (sub == "eval") return sumo_eval(args, rest);
  if (sub == "eval-task") return sumo_eval_task(args);
  throw UsageError{"unknown subcommand '" + sub + "' (run, net or eval)"};
}

}  // namespace aimppi::cli
