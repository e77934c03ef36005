// One episode's metrics (sim::Metrics) as JSON, shared by `aimppi run` and
// `aimppi eval`; undefined values (NaN) become null.
#pragma once

#include <nlohmann/json.hpp>

#include "aimppi/sim/metrics.hpp"

namespace aimppi::cli {

nlohmann::json metrics_json(const sim::Metrics& m);

}  // namespace aimppi::cli
