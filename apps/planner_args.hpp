// Planner options from the command line, shared by run, bench and eval:
//   --method NAME   tracking, ours (default), b1, b2, b3, b4
//   --model FILE    predictor weights (default: the shipped models/garpm.safetensors)
//   --samples M --clusters C --rollouts B --threads T --budget-ms X
//   --risk-exact --fp32 --w-soft W --w-hard W --risk-threshold P --sigma S
//   --ood-sigma-scale S   sigma factor of agents outside the training ranges
//   --no-range-check      do not check scenes against the training ranges
#pragma once

#include <string>
#include <vector>

#include "aimppi/options.hpp"
#include "cli.hpp"

namespace aimppi::cli {

// Option names planner_options() reads (for Args::reject_unknown).
const std::vector<std::string>& planner_option_names();

PlannerOptions planner_options(const Args& args, const std::string& default_method = "ours");

// The shipped model: $AIMPPI_MODEL, else <exe>/../share/aimppi/models/garpm.safetensors
// (installed), else the source tree's models/garpm.safetensors.
std::string default_model_path();

}  // namespace aimppi::cli
