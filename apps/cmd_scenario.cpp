// `aimppi run --scenario adjacent-merge|onramp-merge|left-turn`: one
// closed-loop simulator episode with a chosen ego policy, its metrics, and
// optionally its log (.npz) and a PNG rendered by python/aimppi/tools.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "aimppi/sim/episode.hpp"
#include "aimppi/sim/metrics.hpp"
#include "aimppi/sim/planner_controller.hpp"
#include "commands.hpp"
#include "metrics_json.hpp"
#include "planner_args.hpp"

namespace aimppi::cli {

namespace {

std::string fmt(double v, const char* unit, int prec = 2) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(prec);
  s << v << unit;
  return s.str();
}

const char* kRunScenarioHelp = R"(usage: aimppi run --scenario NAME [options]

One closed-loop episode of the simulator (docs/simulator.md) and its metrics.
  --scenario NAME   adjacent-merge, onramp-merge or left-turn
  --policy NAME     the ego's controller: planner (default; the aimppi
                    planner), lane-follow, gap-accept, probe, wait, random
  --seed N          episode seed (default: the config's, else 1)
  --coop C          every agent's cooperativeness, in [0, 1] (default: drawn
                    per agent from the config's range)
  --config FILE     scenario JSON (see scenarios/*.json); its fields override
                    the family's defaults
  --log FILE        write the episode log (.npz, numpy.load reads it)
  --plot FILE       render the episode to a PNG (python/aimppi/tools)
  --json            one JSON object on standard output
)";

}  // namespace

// The scenario's settings: the family's defaults, --config, --seed, --coop.
sim::ScenarioConfig scenario_config(const Args& args, sim::ScenarioKind kind) {
  sim::ScenarioConfig config = sim::default_config(kind);
  if (args.has("config")) {
    const std::string path = args.get_string("config", "");
    if (Status s = sim::scenario_from_json(read_text_file(path, "config"), config, &config); !s) {
      throw UsageError{"--config " + path + ": " + std::string(s.message())};
    }
  }
  if (args.has("seed")) {
    config.seed = static_cast<std::uint64_t>(args.get_int("seed", 1, 0, 1LL << 62));
  }
  if (args.has("coop")) {
    const double c = args.get_double("coop", 0.5, 0.0, 1.0);
    config.agents.cooperativeness = {c, c};
  }
  return config;
}

std::string metrics_text(const std::string& name, const std::string& policy,
                         const sim::ScenarioConfig& config, const sim::EpisodeLog& log,
                         const sim::Metrics& m, double mean_coop) {
  std::ostringstream t;
  t << "scenario " << name << ", policy " << policy << ", seed " << config.seed << ", "
    << log.num_agents << " agents (mean cooperativeness " << fmt(mean_coop, "") << ")\n"
    << "  termination          " << sim::to_string(m.termination) << " after "
    << fmt(m.duration, " s", 1) << "\n"
    << "  task done            " << (m.task_done ? "yes" : "no") << "\n"
    << "  task time            " << fmt(m.task_time, " s", 1) << "\n"
    << "  mean velocity        " << fmt(m.mean_velocity, " m/s") << "\n"
    << "  travelled distance   " << fmt(m.travelled_distance, " m", 1) << "\n"
    << "  gap after merge      " << fmt(m.gap_after_merge, " m")
    << (m.target_vehicle >= 0 ? " (vehicle " + std::to_string(m.target_vehicle) + ")" : "") << "\n"
    << "  collision            "
    << (m.collision ? "yes, with " +
                          (m.collided_with >= 0 ? "vehicle " + std::to_string(m.collided_with)
                                                : std::string("the lane end")) +
                          " at " + fmt(m.collision_time, " s", 1)
                    : std::string("no"))
    << "\n"
    << "  deadlock             "
    << (m.deadlock ? std::string("yes (") + std::string(sim::to_string(m.deadlock_reason)) + ")"
                   : std::string("no"))
    << ", longest unresolved stop " << fmt(m.max_stopped_time, " s", 1) << "\n";
  return t.str();
}

int run_scenario(const Args& args) {
  if (args.flag("help")) {
    std::cout << kRunScenarioHelp << planner_options_help();
    return 0;
  }
  std::vector<std::string> known = {"scenario", "policy", "seed", "coop",  "plot",
                                    "log",      "config", "json", "quiet", "help"};
  known.insert(known.end(), planner_option_names().begin(), planner_option_names().end());
  args.reject_unknown(known);
  const std::string name = args.get_string("scenario", "");
  const auto kind = sim::parse_scenario_kind(name);
  if (!kind) {
    throw UsageError{"--scenario = '" + name +
                     "': must be path-tracking, adjacent-merge, onramp-merge or left-turn"};
  }
  const std::string policy_name = args.get_string("policy", "planner");
  const auto policy_kind = sim::parse_policy_kind(policy_name);
  if (!policy_kind && policy_name != "planner") {
    throw UsageError{"--policy = '" + policy_name +
                     "': must be planner, lane-follow, gap-accept, probe, wait or random"};
  }

  const sim::ScenarioConfig config = scenario_config(args, *kind);
  sim::Scenario scenario;
  if (Status s = sim::build_scenario(config, &scenario); !s) {
    throw UsageError{"scenario: " + std::string(s.message())};
  }

  std::unique_ptr<sim::EgoController> controller;
  if (policy_kind) {
    controller = sim::make_policy(*policy_kind, sim::default_policy_options(*policy_kind));
  } else {
    controller = std::make_unique<sim::PlannerController>(planner_options(args));
  }

  sim::EpisodeLog log;
  if (Status s = sim::run_episode(scenario, *controller, sim::RunOptions(), config.seed, &log);
      !s) {
    std::cerr << "aimppi run: " << s.message() << "\n";
    return 1;
  }
  const sim::Metrics m = sim::compute_metrics(scenario, log);

  const nlohmann::json metrics = metrics_json(m);

  // The log is needed for the plot too; without --log it goes to a temporary file.
  std::string log_path = args.get_string("log", "");
  const std::string plot = args.get_string("plot", "");
  bool temp_log = false;
  if (log_path.empty() && !plot.empty()) {
    log_path = (std::filesystem::temp_directory_path() /
                ("aimppi_run_" + std::to_string(::getpid()) + ".npz"))
                   .string();
    temp_log = true;
  }
  if (!log_path.empty()) {
    nlohmann::json extra;
    extra["metrics"] = metrics;
    if (Status s = sim::write_episode(log_path, scenario, log, extra.dump()); !s) {
      std::cerr << "aimppi run: --log: " << s.message() << "\n";
      return 1;
    }
  }
  int plot_status = 0;
  if (!plot.empty()) {
    plot_status = run_python_module("aimppi.tools.render_episode", {log_path, plot});
    if (temp_log) std::filesystem::remove(log_path);
    if (plot_status != 0) {
      std::cerr << "aimppi run: --plot " << plot << ": the renderer failed (exit status "
                << plot_status << ")\n";
      return 1;
    }
  }

  double mean_coop = 0.0;
  for (const auto& p : log.agent_params) mean_coop += p.cooperativeness;
  mean_coop /= std::max(1, log.num_agents);
  nlohmann::json j = {
      {"scenario", name},         {"policy", controller->name()},      {"seed", config.seed},
      {"agents", log.num_agents}, {"mean_cooperativeness", mean_coop}, {"steps", log.num_steps},
      {"metrics", metrics}};
  if (!log_path.empty() && !temp_log) j["log"] = log_path;
  if (!plot.empty()) j["plot"] = plot;

  std::ostringstream t;
  t << metrics_text(name, controller->name(), config, log, m, mean_coop);
  if (!log_path.empty() && !temp_log) t << "  log                  " << log_path << "\n";
  if (!plot.empty()) t << "  plot                 " << plot << "\n";
  emit(args, j, t.str());
  return 0;
}

}  // namespace aimppi::cli
