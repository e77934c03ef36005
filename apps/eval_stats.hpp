// Paired tests of `aimppi eval` (docs/evaluation.md; the intervals are in
// summarize_records): a reference method (Ours) against each other one on
// the common seeds, exact McNemar for success, collision and deadlock,
// Wilcoxon signed-rank for task time (seeds where both finished) and mean
// velocity, each family (one measure in one scenario, over the
// compared methods) corrected by Holm.
// Thread-safety: pure functions.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace aimppi::cli {

// summary["paired"][scenario] = {"reference": ref, "methods": {m: tests}}
// for every other method m, where tests holds, per measure, McNemar
// ("ref_only", "other_only": runs where only the reference / only m had the
// event, "p", "p_holm") or Wilcoxon ("pairs", "median_difference" = ref - m,
// "p", "p_holm"). Pairs are the seeds both methods ran without error. No
// "paired" entry when `reference` is not among the methods or is alone.
void add_paired_tests(const std::vector<nlohmann::json>& records, const std::string& reference,
                      nlohmann::json* summary);

// `v` with `precision` digits after the point (the tables' number format).
std::string format_fixed(double v, int precision);

// Markdown: per scenario, the paired tests of the reference against each
// other method (empty when the summary has none).
std::string format_paired_tables(const nlohmann::json& summary);

}  // namespace aimppi::cli
