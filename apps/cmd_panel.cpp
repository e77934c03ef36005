// `aimppi panel`: the scripted policy panel (sim/panel.hpp) over the
// evaluation scenarios: rates with Wilson intervals, the hidden-then-revealed
// classifier and the counterfactual replay, as tables and JSON.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "aimppi/sim/panel.hpp"
#include "commands.hpp"

namespace aimppi::cli {

namespace {

namespace fs = std::filesystem;

const char* kPanelHelp = R"(usage: aimppi panel [options]

The scripted policy panel (docs/simulator.md, "The policy panel"): built-in
policies, no learned model, over each scenario's drawn set (seeds BASE + i,
every agent's c drawn on its own) and the standard 20-run sweep.
  --scenarios LIST   default adjacent-merge,onramp-merge,left-turn
  --policies LIST    default overconfident,wait,probe (also lane-follow,
                     gap-accept, random); the classifier and the replay need probe
  --runs N           drawn set size (default 100)
  --base-seed N      first seed of the drawn set (default 3000: the reported
                     sets; tune on others)
  --sweep-runs N     standard sweep size (default 20; 0: none)
  --coop-grid LIST   cooperativeness values of the replay (default 0,0.1,...,1)
  --config-dir DIR   scenario overrides DIR/<scenario>.json (default:
                     scenarios/eval of the source tree)
  --jobs N           threads (default: all cores)
  --out DIR          also write DIR/panel.json and DIR/panel.md
  --json             print the JSON instead of the tables
)";

}  // namespace

int panel(const Args& args) {
  if (args.flag("help")) {
    std::cout << kPanelHelp;
    return 0;
  }
  args.reject_unknown({"scenarios", "policies", "runs", "base-seed", "sweep-runs", "coop-grid",
                       "config-dir", "jobs", "out", "json", "help"});
  sim::PanelOptions o;
  const fs::path config_dir =
      args.get_string("config-dir", (fs::path(AIMPPI_SOURCE_DIR) / "scenarios" / "eval").string());
  if (args.has("config-dir") && !fs::is_directory(config_dir)) {
    throw UsageError{"--config-dir " + config_dir.string() + ": not a folder"};
  }
  for (const auto& name :
       args.get_list("scenarios", {"adjacent-merge", "onramp-merge", "left-turn"})) {
    const auto kind = sim::parse_scenario_kind(name);
    if (!kind) throw UsageError{"--scenarios: '" + name + "' is not a simulator scenario"};
    sim::ScenarioConfig c = sim::default_config(*kind);
    const fs::path file = config_dir / (name + ".json");
    if (fs::exists(file)) {
      if (Status s = sim::scenario_from_json(read_text_file(file.string(), "config-dir"), c, &c);
          !s) {
        throw UsageError{file.string() + ": " + std::string(s.message())};
      }
    }
    o.bases.push_back(c);
  }
  if (args.has("policies")) {
    o.policies.clear();
    for (const auto& name : args.get_list("policies", {})) {
      const auto kind = sim::parse_policy_kind(name);
      if (!kind) throw UsageError{"--policies: '" + name + "' is not a built-in policy"};
      o.policies.push_back(*kind);
    }
  }
  o.runs = static_cast<int>(args.get_int("runs", o.runs, 1, 10000));
  o.base_seed =
      static_cast<std::uint64_t>(args.get_int("base-seed", sim::kDrawnBaseSeed, 0, 1LL << 40));
  o.sweep_runs = static_cast<int>(args.get_int("sweep-runs", o.sweep_runs, 0, 1000));
  o.coop_grid = args.get_double_list("coop-grid", o.coop_grid, 0.0, 1.0);
  if (o.sweep_runs == 1) throw UsageError{"--sweep-runs = 1: must be 0 or at least 2"};
  o.threads = static_cast<int>(args.get_int("jobs", 0, 0, 256));
  if (Status s = o.validate(); !s) throw UsageError{std::string(s.message())};
  sim::PanelResult r;
  if (Status s = sim::run_panel(o, &r); !s) {
    std::cerr << "aimppi panel: " << s.message() << "\n";
    return 1;
  }
  const std::string json = r.to_json(), md = r.to_markdown();
  if (args.has("out")) {
    const fs::path out = args.get_string("out", "");
    std::error_code ec;
    fs::create_directories(out, ec);
    std::ofstream fj(out / "panel.json"), fm(out / "panel.md");
    fj << json << "\n";
    fm << md;
    if (ec || !fj || !fm) {
      std::cerr << "aimppi panel: --out " << out.string() << ": cannot write the files\n";
      return 1;
    }
  }
  std::cout << (args.flag("json") ? json + "\n" : md);
  return 0;
}

}  // namespace aimppi::cli
