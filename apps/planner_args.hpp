// Planner options from the command line, shared by run, bench, eval and the
// path-tracking demo, all made from the option table (aimppi/
// option_fields.hpp): every field as --group.member VALUE (--mppi.samples
// 512, --risk.tabulated false), the common ones also by a short flag
// (--samples 512) or a switch (--risk-exact). `aimppi options` lists them.
#pragma once

#include <string>
#include <vector>

#include "aimppi/options.hpp"
#include "cli.hpp"

namespace aimppi::cli {

// Option names that take a value (for Args::reject_unknown), and the
// switches, which take none (for Args::parse).
const std::vector<std::string>& planner_option_names();
const std::vector<std::string>& planner_switch_names();

// Sets on `options` every planner option given in `args` (a value out of its
// bounds, an unknown choice or two switches of one field: a UsageError
// naming the flag). Fields not given keep their values.
void apply_planner_args(const Args& args, PlannerOptions* options);

// The defaults with the shipped model and `default_method`, then the args.
PlannerOptions planner_options(const Args& args, const std::string& default_method = "ours");

// Help lines of the short flags and switches, and the hint to the rest.
std::string planner_options_help();

// The shipped model: $AIMPPI_MODEL, else <exe>/../share/aimppi/models/garpm.safetensors
// (installed), else the source tree's models/garpm.safetensors.
std::string default_model_path();

}  // namespace aimppi::cli
