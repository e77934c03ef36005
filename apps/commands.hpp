// The aimppi subcommands. Each returns the process exit status; usage errors
// are thrown as cli::UsageError and reported by main().
#pragma once

#include <string>
#include <vector>

#include "aimppi/sim/episode.hpp"
#include "aimppi/sim/metrics.hpp"
#include "aimppi/sim/scenario.hpp"
#include "cli.hpp"

namespace aimppi::cli {

// `aimppi run`: the path-tracking demo (scenario "path-tracking").
int run_path_tracking(const Args& args);
// `aimppi run --scenario NAME ...`: a closed-loop simulator episode.
int run_scenario(const Args& args);
// Its scenario settings: the family's defaults, --config, --seed, --coop.
sim::ScenarioConfig scenario_config(const Args& args, sim::ScenarioKind kind);
// Its text report of one episode's metrics.
std::string metrics_text(const std::string& name, const std::string& policy,
                         const sim::ScenarioConfig& config, const sim::EpisodeLog& log,
                         const sim::Metrics& m, double mean_coop);
// `aimppi gen-data`: a training data set from the simulator.
int gen_data(const Args& args);

// `aimppi score-set`: the predictor's scoring situations with the replay's truth.
int score_set(const Args& args);
// `aimppi bench`: the planning-cycle benchmark.
int bench(const Args& args);
int eval(const Args& args);
// `aimppi eval-compare`: rows of several eval folders side by side (ablations).
int eval_compare(const Args& args);
// `aimppi panel`: the scripted policy panel of the simulator.
int panel(const Args& args);
// `aimppi replay`: the counterfactual replay of one situation.
int replay(const Args& args);
// `aimppi options`: the planner's option table (--json: with the defaults).
int options(const Args& args);
int plan(const Args& args);
// `aimppi sumo`: the SUMO bridge (apps/sumo; without libsumo it says so).
int sumo(const std::vector<std::string>& argv);

}  // namespace aimppi::cli
