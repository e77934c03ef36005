// The records of `aimppi eval` (OUT/runs.jsonl, one JSON object per run) and
// their checks on resume: every line is parsed and its fields checked for
// presence and type before a run counts as done, so a damaged or foreign
// record is run again with a message instead of being counted silently.
#pragma once

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace aimppi::cli {

// A digest of the evaluation's settings (eval.json), stored in every record
// so that a record's provenance can be checked without eval.json.
std::string settings_id(const nlohmann::json& settings);

// "scenario/method/seed" of a (valid) record or task.
std::string record_key(const std::string& scenario, const std::string& method, std::uint64_t seed);

// Empty when `r` is a well-formed record: scenario and method strings, run
// and seed non-negative integers with seed = base_seed + run, coop a number,
// and either an "error" string or "metrics" with the fields the tables read
// (numbers, booleans, task_time/gap_after_merge a number or null) plus
// plan_ms_mean, fallback_steps and degraded_steps (and ood_steps and
// recovery_steps, when present, integers >= 0: older records have none).
// Otherwise what is
// wrong, naming the field.
std::string check_record(const nlohmann::json& r, std::uint64_t base_seed);

struct DroppedLine {
  std::size_t line = 0;  // 1-based
  std::string reason;
  std::string text;  // the line as it was
};

struct RecordScan {
  std::vector<nlohmann::json> records;  // valid, the first record of each key, file order
  std::vector<DroppedLine> dropped;     // invalid, duplicate or from other settings
  int without_settings_id = 0;          // valid records written before settings ids existed
};

// Reads runs.jsonl text. A valid record whose settings_id differs from `id`
// is dropped as made with other settings; one without a settings_id is kept
// and counted (the caller decides whether eval.json vouches for it). Blank
// lines are skipped. Never throws.
RecordScan scan_records(std::string_view text, const std::string& id, std::uint64_t base_seed);

}  // namespace aimppi::cli

namespace aimppi::cli {

// Prepares OUT for a resumed evaluation: eval.json must equal `settings`
// (written when missing, unless runs.jsonl holds records that cannot be
// shown to come from these settings: then a UsageError); runs.jsonl is read
// with scan_records, every dropped line is named on `log` and moved to
// OUT/runs.rejected.jsonl, and runs.jsonl is rewritten with the valid
// records only. Returns the valid records (their runs are done).
// One difference is allowed: a drawn set (settings "set": "drawn") asked
// for more runs than eval.json holds grows. A drawn run depends on its seed
// alone, so the records of the old settings are re-stamped with the new
// settings id, eval.json is rewritten, and only the new runs remain to do.
// (A sweep cannot grow: its cooperativeness grid depends on the runs.)
std::vector<nlohmann::json> resume_folder(const std::string& out, const nlohmann::json& settings,
                                          std::uint64_t base_seed, std::ostream& log);

}  // namespace aimppi::cli
