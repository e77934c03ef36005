// aimppi: the command-line front end of the planning engine.
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "aimppi/version.hpp"
#include "commands.hpp"
#include "planner_args.hpp"

namespace {

const char* kUsage = R"(aimppi - active interaction-aware MPPI planning engine

usage: aimppi <command> [options]

commands:
  run       one closed-loop episode and its metrics
              --scenario NAME   path-tracking (default), adjacent-merge,
                                onramp-merge, left-turn
              --seed N          episode seed (default 1)
              --plot FILE       write a PNG of the episode
              (aimppi run --scenario NAME --help lists the scenario options)
  gen-data  write a training data set from the simulator
              --out DIR --episodes N
  bench     the planning-cycle benchmark
              --workload NAME   tracking (default)
  eval      the paper's evaluation: scenarios x methods x 20 runs, tables
              --out DIR         resumable output folder (aimppi eval --help)
  eval-compare  rows of several eval folders side by side with paired tests
              --rows NAME=DIR[:METHOD],...  (aimppi eval-compare --help)
  panel     the scripted policy panel: built-in policies over the drawn and
            sweep sets, rates, hidden/revealed classifier, counterfactual replay
              (aimppi panel --help)
  replay    counterfactual replay of one situation: another ego plan, another
            cooperativeness of one agent, from the same state (aimppi replay --help)
  score-set the predictor's scoring situations: probing situations replayed
            under an assertive and a passive plan (aimppi score-set --help)
  plan      plans one scene given as JSON and prints the plan
              --scene FILE.json (aimppi plan --help)
  sumo      the ego through SUMO's traffic (libsumo): run, net, eval
              (aimppi sumo --help; docs/sumo.md)
  options   the planner's options: defaults, bounds, units, flags
              --json            as JSON (aimppi options --help)
  help      this text

common options:
  --json    print one JSON object on standard output instead of text
  --help    show help

Errors go to standard error with exit status 2 (usage) or 1 (failure).
)";

}  // namespace

int main(int argc, char** argv) {
  using namespace aimppi::cli;
  if (argc < 2) {
    std::cerr << kUsage;
    return 2;
  }
  const std::string cmd = argv[1];
  if (cmd == "help" || cmd == "--help" || cmd == "-h") {
    std::cout << kUsage;
    return 0;
  }
  if (cmd == "--version") {
    std::cout << "aimppi " << aimppi::kVersionString << "\n";
    return 0;
  }
  try {
    if (cmd == "sumo") {
#ifdef AIMPPI_HAVE_SUMO
      return sumo(std::vector<std::string>(argv + 2, argv + argc));
#else
      std::cerr << "aimppi sumo: this aimppi was built without SUMO: install it "
                   "(scripts/setup.sh --with-sumo) and rebuild\n";
      return 1;
#endif
    }
    const Args args = parse_command_args(std::vector<std::string>(argv + 2, argv + argc));
    if (cmd == "run") {
      const std::string scenario = args.get_string("scenario", "path-tracking");
      return scenario == "path-tracking" ? run_path_tracking(args) : run_scenario(args);
    }
    if (cmd == "gen-data") return gen_data(args);
    if (cmd == "bench") return bench(args);
    if (cmd == "eval") return eval(args);
    if (cmd == "eval-compare") return eval_compare(args);
    if (cmd == "panel") return panel(args);
    if (cmd == "replay") return replay(args);
    if (cmd == "score-set") return score_set(args);
    if (cmd == "options") return options(args);
    if (cmd == "plan") return plan(args);
    std::cerr << "aimppi: unknown command '" << cmd << "' (see aimppi --help)\n";
    return 2;
  } catch (const UsageError& e) {
    std::cerr << "aimppi " << cmd << ": " << e.message << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "aimppi " << cmd << ": " << e.what() << "\n";
    return 1;
  }
}
