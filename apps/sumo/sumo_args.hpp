// The SUMO bridge's options on the command line: one flag per field of
// sim::sumo::kSumoFields (bounds and units from the table), plus the work
// folder, the netconvert program and extra SUMO arguments.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "aimppi/sim/sumo.hpp"
#include "cli.hpp"

namespace aimppi::cli {

std::vector<std::string> sumo_option_names();
// The options of `args` (a UsageError naming a bad one).
sim::sumo::SumoOptions sumo_options(const Args& args);
std::string sumo_options_help();
// The options as eval.json records them.
nlohmann::json sumo_options_json(const sim::sumo::SumoOptions& o);

}  // namespace aimppi::cli
