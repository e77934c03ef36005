// Intervals and paired tests of `aimppi eval` (docs/evaluation.md): Wilson
// 95 % intervals of the rates, percentile-bootstrap 95 % intervals of the
// mean velocity and task time, and, against a reference method (Ours), paired
// tests on the common seeds: exact McNemar for success, collision and
// deadlock, Wilcoxon signed-rank for task time (seeds where both finished)
// and mean velocity, each family (one measure in one scenario, over the
// compared methods) corrected by Holm.
// Thread-safety: pure functions.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace aimppi::cli {

// Adds to every per-method entry of `summary` (from summarize_records) the
// counts and intervals: success/collisions/deadlocks (k), success_ci,
// collision_ci, deadlock_ci ([lo, hi], fractions), and "ci" inside
// mean_velocity and task_time ([lo, hi], null without values). `records`
// are the runs.jsonl records the summary was made from.
void add_intervals(const std::vector<nlohmann::json>& records, nlohmann::json* summary);

// summary["paired"][scenario] = {"reference": ref, "methods": {m: tests}}
// for every other method m, where tests holds, per measure, McNemar
// ("ref_only", "other_only": runs where only the reference / only m had the
// event, "p", "p_holm") or Wilcoxon ("pairs", "median_difference" = ref - m,
// "p", "p_holm"). Pairs are the seeds both methods ran without error. No
// "paired" entry when `reference` is not among the methods or is alone.
void add_paired_tests(const std::vector<nlohmann::json>& records, const std::string& reference,
                      nlohmann::json* summary);

// Markdown: per scenario, the paired tests of the reference against each
// other method (empty when the summary has none).
std::string format_paired_tables(const nlohmann::json& summary);

}  // namespace aimppi::cli
