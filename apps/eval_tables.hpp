// Per-scenario summaries of `aimppi eval` records and their tables in the
// paper's format: mean (population std) over the runs, rates in percent.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace aimppi::cli {

// records: the JSON lines of runs.jsonl. The result holds, per scenario and
// method, the number of runs, mean/std of mean_velocity, task_time (done runs
// only), gap_after_merge, travelled_distance and plan_ms_mean (mean_velocity
// and task_time also with "ci", the percentile-bootstrap 95 % interval of the
// mean, null without values), the success, collision and deadlock rates with
// their counts (success, collisions, deadlocks) and Wilson 95 % intervals
// (success_ci, collision_ci, deadlock_ci: [lo, hi] fractions), and
// "complete": every (scenario, method) has `runs` records and none failed.
nlohmann::json summarize_records(const std::vector<nlohmann::json>& records,
                                 const std::vector<std::string>& scenarios,
                                 const std::vector<std::string>& methods, int runs);

// Markdown: one table per scenario, the paper's four columns first, then the
// other rates (so nothing that happened is left out of the table), then the
// 95 % intervals of the rates, the task time and the velocity.
std::string format_tables(const nlohmann::json& summary);

// "Ours", "Baseline N", "Tracking only", else the name itself.
std::string method_label(const std::string& method);

}  // namespace aimppi::cli
