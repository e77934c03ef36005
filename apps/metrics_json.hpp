// One episode's metrics (sim::Metrics) as JSON, shared by `aimppi run` and
// `aimppi eval`; undefined values (NaN) become null.
#pragma once

#include <nlohmann/json.hpp>

#include "aimppi/sim/metrics.hpp"

namespace aimppi::cli {

nlohmann::json metrics_json(const sim::Metrics& m);

// A number as JSON, null when it is NaN or infinite.
nlohmann::json number_or_null(double v);

}  // namespace aimppi::cli
