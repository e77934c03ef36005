// The parts of `aimppi sumo` (apps/sumo, built with the SUMO bridge).
#pragma once

#include <string>
#include <vector>

#include "cli.hpp"

namespace aimppi::cli {

// `aimppi sumo eval`: `raw` are its arguments as given (the children get them).
int sumo_eval(const Args& args, const std::vector<std::string>& raw);
// `aimppi sumo eval-task --task-index I ...`: one task's record on stdout.
int sumo_eval_task(const Args& args);

}  // namespace aimppi::cli
