// `aimppi eval-compare`: rows taken from several `aimppi eval` folders (one
// method of each) put side by side in the evaluation's tables, with the
// paired tests of the first row against every other on the common seeds.
// This is how the ablations are tabulated: each variant is its own
// evaluation folder (its own settings), compared with the reference run.
// Thread-safety: pure functions, except read_eval_folder (reads files).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace aimppi::cli {

// One row: `name` labels it in the tables, `dir` is an eval output folder
// (eval.json, runs.jsonl), `method` the method of that folder it takes.
struct CompareRow {
  std::string name;
  std::string dir;
  std::string method = "ours";
};

// "NAME=DIR" or "NAME=DIR:METHOD". A UsageError naming the malformed part.
CompareRow parse_compare_row(const std::string& spec);

// An evaluation folder's settings and its valid records (those stamped with
// its settings, or unstamped ones that eval.json vouches for). A UsageError
// naming the folder when eval.json is missing or malformed; `dropped` counts
// the lines scan_records refused.
struct EvalFolder {
  nlohmann::json settings;
  std::vector<nlohmann::json> records;
  int dropped = 0;
};
EvalFolder read_eval_folder(const std::string& dir);

// The settings of `s` that differ from `ref`, as "key: value (ref value)"
// with nested keys joined by '.', in key order.
std::vector<std::string> settings_differences(const nlohmann::json& ref, const nlohmann::json& s);

// summarize_records and add_paired_tests over the rows (methods renamed to
// the row names, the first row the reference), plus "rows": per row its
// name, dir, method, records taken and settings differences against the
// first row's folder. Every folder must share the first one's run set, base
// seed and runs per set (a UsageError otherwise: the rows would not be
// paired); row names must be distinct.
nlohmann::json compare_rows(const std::vector<CompareRow>& rows,
                            const std::vector<EvalFolder>& folders,
                            const std::vector<std::string>& scenarios);

// Markdown: the rows and their settings; one line per scenario and row with
// the rates and the time, their intervals and the tests against the first
// row (the ablation table); then the evaluation's tables and paired tests.
std::string format_compare(const nlohmann::json& summary);

}  // namespace aimppi::cli
