// `aimppi replay`: the counterfactual replay of one situation
// (sim/replay.hpp): the episode of a scenario and seed driven by a built-in
// policy up to its first cue (or a given step), then replayed under another
// plan with one agent's cooperativeness set to each value of a list.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "aimppi/sim/replay.hpp"
#include "commands.hpp"

namespace aimppi::cli {

namespace {

const char* kReplayHelp = R"(usage: aimppi replay --scenario NAME --seed N [options]

Counterfactual replay (docs/simulator.md, "Counterfactual replay"): runs the
episode with --policy up to the situation (its first cue, or --step), then
replays it from that very state with the ego switched to --plan and one
agent's cooperativeness set to each value of --coop (from the situation on;
everything before is the original run bit for bit). Prints, per value,
whether the ego went first in front of that agent, collided, did its task.
  --scenario NAME   adjacent-merge, onramp-merge or left-turn
  --seed N          episode seed
  --config FILE     scenario JSON (default: scenarios/eval/<scenario>.json of
                    the source tree when present)
  --policy NAME     the policy up to the situation (default probe)
  --step K          the situation's step (default: the policy's first cue)
  --plan NAME       the ego's plan from the situation on (default
                    overconfident: assertive; wait: passive)
  --agent ID        the agent whose c changes (default: the one the plan goes
                    in front of with the true c, Metrics::contested_agent)
  --coop LIST       values of c (default 0,0.1,...,1)
  --log-dir DIR     write each replay's log, DIR/replay_c<value>.npz
  --json            one JSON object
)";

sim::PolicyKind policy_arg(const Args& args, const char* name, const char* fallback) {
  const std::string v = args.get_string(name, fallback);
  const auto kind = sim::parse_policy_kind(v);
  if (!kind) throw UsageError{std::string("--") + name + " = '" + v + "': not a built-in policy"};
  return *kind;
}

}  // namespace

int replay(const Args& args) {
  if (args.flag("help")) {
    std::cout << kReplayHelp;
    return 0;
  }
  args.reject_unknown({"scenario", "seed", "config", "policy", "step", "plan", "agent", "coop",
                       "log-dir", "json", "help"});
  const std::string name = args.get_string("scenario", "");
  const auto kind = sim::parse_scenario_kind(name);
  if (!kind) throw UsageError{"--scenario = '" + name + "': not a simulator scenario"};
  if (!args.has("seed")) throw UsageError{"--seed N is required"};
  sim::ScenarioConfig config = sim::default_config(*kind);
  std::string config_file = args.get_string("config", "");
  if (config_file.empty()) {
    const auto p =
        std::filesystem::path(AIMPPI_SOURCE_DIR) / "scenarios" / "eval" / (name + ".json");
    if (std::filesystem::exists(p)) config_file = p.string();
  }
  if (!config_file.empty()) {
    if (Status s = sim::scenario_from_json(read_text_file(config_file, "config"), config, &config);
        !s) {
      throw UsageError{"--config " + config_file + ": " + std::string(s.message())};
    }
  }
  config.seed = static_cast<std::uint64_t>(args.get_int("seed", 1, 0, 1LL << 62));
  const sim::PolicyKind policy = policy_arg(args, "policy", "probe");
  const sim::PolicyKind plan = policy_arg(args, "plan", "overconfident");
  const std::vector<double> coops = args.get_double_list(
      "coop", {0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0}, 0.0, 1.0);

  sim::Situation situation;
  const sim::PolicyOptions po = sim::default_policy_options(policy);
  if (args.has("step")) {
    situation.config = config;
    situation.policy = policy;
    situation.options = po;
    situation.step = static_cast<int>(args.get_int("step", 0, 0, 1000000));
  } else if (Status s = sim::find_cue_situation(config, policy, po, &situation); !s) {
    std::cerr << "aimppi replay: " << s.message() << "\n";
    return 1;
  }
  std::int32_t agent = -1;
  if (args.has("agent")) {
    agent = static_cast<std::int32_t>(args.get_int("agent", 1, 1, 1 << 20));
  } else {
    Status st;
    agent = sim::replay_target(situation, plan, &st);
    if (!st) {
      std::cerr << "aimppi replay: " << st.message() << "\n";
      return 1;
    }
  }
  const std::string log_dir = args.get_string("log-dir", "");
  if (!log_dir.empty()) std::filesystem::create_directories(log_dir);

  nlohmann::json rows = nlohmann::json::array();
  std::ostringstream t;
  t << "scenario " << name << ", seed " << config.seed << ": " << sim::to_string(policy)
    << " until t = " << situation.step * 0.1 << " s (target " << situation.target << "), then "
    << sim::to_string(plan) << "; agent " << agent << "'s c varied\n"
    << "  c      went first  collision  task done\n";
  for (double c : coops) {
    sim::ReplayOutcome r;
    sim::EpisodeLog log;
    if (Status s = sim::replay(situation, plan, agent, c, &r, &log); !s) {
      std::cerr << "aimppi replay: " << s.message() << "\n";
      return 1;
    }
    if (!log_dir.empty()) {
      sim::Scenario sc;
      if (Status s = sim::build_scenario(config, &sc); !s)
        throw UsageError{std::string(s.message())};
      std::ostringstream f;
      f << log_dir << "/replay_c" << c << ".npz";
      if (Status s = sim::write_episode(f.str(), sc, log); !s) {
        std::cerr << "aimppi replay: " << s.message() << "\n";
        return 1;
      }
    }
    rows.push_back({{"coop", c},
                    {"went_first", r.went_first},
                    {"collision", r.collision},
                    {"task_done", r.task_done}});
    t << "  " << c << "\t " << (r.went_first ? "yes" : "no") << "\t     "
      << (r.collision ? "yes" : "no") << "\t" << (r.task_done ? "yes" : "no") << "\n";
  }
  const nlohmann::json j = {{"scenario", name},
                            {"seed", config.seed},
                            {"policy", std::string(sim::to_string(policy))},
                            {"step", situation.step},
                            {"target", situation.target},
                            {"plan", std::string(sim::to_string(plan))},
                            {"agent", agent},
                            {"outcomes", rows}};
  emit(args, j, t.str());
  return 0;
}

}  // namespace aimppi::cli
