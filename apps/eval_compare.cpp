#include "eval_compare.hpp"

#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "cli.hpp"
#include "eval_records.hpp"
#include "eval_stats.hpp"
#include "eval_tables.hpp"

namespace aimppi::cli {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Leaves of `j` as "a.b.c" -> value.
void flatten(const json& j, const std::string& prefix, std::map<std::string, json>* out) {
  if (j.is_object() && !j.empty()) {
    for (const auto& [k, v] : j.items()) flatten(v, prefix.empty() ? k : prefix + "." + k, out);
  } else {
    (*out)[prefix] = j;
  }
}

// The keys that must agree for the rows to be paired.
void check_paired(const json& ref, const json& s, const std::string& dir) {
  for (const char* key : {"set", "base_seed", "runs"}) {
    if (s.value(key, json()) != ref.value(key, json())) {
      throw UsageError{"--rows: " + dir + " has " + key + " " + s.value(key, json()).dump() +
                       " but the first row's folder " + ref.value(key, json()).dump() +
                       "; rows must run the same seeds"};
    }
  }
}

// "k/n [lo, hi]" of a rate with its Wilson interval in percent.
std::string count_cell(const json& s, const char* count, const char* ci) {
  std::string cell =
      std::to_string(s[count].get<int>()) + "/" + std::to_string(s["runs"].get<int>());
  if (s[ci].is_array()) {
    cell += " [" + format_fixed(100.0 * s[ci][0].get<double>(), 0) + ", " +
            format_fixed(100.0 * s[ci][1].get<double>(), 0) + "]";
  }
  return cell;
}

std::string time_cell(const json& t) {
  if (t["mean"].is_null()) return "-";
  std::string cell = format_fixed(t["mean"].get<double>(), 2);
  if (t["ci"].is_array()) {
    cell += " [" + format_fixed(t["ci"][0].get<double>(), 2) + ", " +
            format_fixed(t["ci"][1].get<double>(), 2) + "]";
  }
  return cell;
}

// "ref_only / other_only, Holm p" of a McNemar test, or the median time
// difference (ref - row) and its Holm p of a Wilcoxon test.
std::string test_cell(const json& t, bool wilcoxon) {
  if (wilcoxon) {
    if (t["median_difference"].is_null()) return "-";
    return format_fixed(t["median_difference"].get<double>(), 2) + ", " +
           format_fixed(t["p_holm"].get<double>(), 3);
  }
  return std::to_string(t["ref_only"].get<int>()) + " / " +
         std::to_string(t["other_only"].get<int>()) + ", " +
         format_fixed(t["p_holm"].get<double>(), 3);
}

// One line per scenario and row: the three rates and the time with their
// intervals, then the row against the reference (Holm-corrected).
std::string format_compact(const json& summary) {
  const std::string ref = summary["rows"][0]["name"].get<std::string>();
  std::ostringstream o;
  o << "| Scenario | Row | Task [95%] | Collision [95%] | Deadlock [95%] | Time [s] [95%] | vs "
    << ref
    << ": task (only ref / only row, Holm p) | collision | time (median ref - row, Holm p) |\n"
    << "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& sc_name : summary["scenario_order"]) {
    const std::string sc = sc_name.get<std::string>();
    for (const auto& me_name : summary["method_order"]) {
      const std::string me = me_name.get<std::string>();
      const json& s = summary["scenarios"][sc][me];
      o << "| " << sc << " | " << me << " | " << count_cell(s, "success", "success_ci") << " | "
        << count_cell(s, "collisions", "collision_ci") << " | "
        << count_cell(s, "deadlocks", "deadlock_ci") << " | " << time_cell(s["task_time"]) << " | ";
      const json& paired = summary.contains("paired") ? summary["paired"][sc]["methods"] : json();
      if (me == ref || !paired.contains(me)) {
        o << "- | - | - |\n";
      } else {
        o << test_cell(paired[me]["success"], false) << " | "
          << test_cell(paired[me]["collision"], false) << " | "
          << test_cell(paired[me]["task_time"], true) << " |\n";
      }
    }
  }
  return o.str();
}

}  // namespace

CompareRow parse_compare_row(const std::string& spec) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size()) {
    throw UsageError{"--rows: '" + spec + "' is not NAME=DIR or NAME=DIR:METHOD"};
  }
  CompareRow row;
  row.name = spec.substr(0, eq);
  row.dir = spec.substr(eq + 1);
  const auto colon = row.dir.rfind(':');
  if (colon != std::string::npos) {
    row.method = row.dir.substr(colon + 1);
    row.dir = row.dir.substr(0, colon);
    if (row.method.empty() || row.dir.empty()) {
      throw UsageError{"--rows: '" + spec + "' has an empty folder or method"};
    }
  }
  return row;
}

EvalFolder read_eval_folder(const std::string& dir) {
  const fs::path settings_file = fs::path(dir) / "eval.json";
  const fs::path records_file = fs::path(dir) / "runs.jsonl";
  if (!fs::exists(settings_file)) throw UsageError{"--rows: " + dir + " has no eval.json"};
  EvalFolder f;
  f.settings = json::parse(read_text_file(settings_file.string(), "rows"), nullptr, false);
  if (f.settings.is_discarded() || !f.settings.is_object() || !f.settings.contains("base_seed") ||
      !f.settings["base_seed"].is_number_unsigned()) {
    throw UsageError{"--rows: " + settings_file.string() +
                     " is not an evaluation's settings (no base_seed)"};
  }
  const std::string text =
      fs::exists(records_file) ? read_text_file(records_file.string(), "rows") : "";
  RecordScan scan =
      scan_records(text, settings_id(f.settings), f.settings["base_seed"].get<std::uint64_t>());
  f.records = std::move(scan.records);
  f.dropped = static_cast<int>(scan.dropped.size());
  return f;
}

std::vector<std::string> settings_differences(const json& ref, const json& s) {
  std::map<std::string, json> a, b;
  flatten(ref, "", &a);
  flatten(s, "", &b);
  std::set<std::string> keys;
  for (const auto& [k, v] : a) keys.insert(k);
  for (const auto& [k, v] : b) keys.insert(k);
  std::vector<std::string> out;
  for (const auto& k : keys) {
    const json va = a.count(k) ? a[k] : json("(absent)");
    const json vb = b.count(k) ? b[k] : json("(absent)");
    if (va != vb) out.push_back(k + ": " + vb.dump() + " (ref " + va.dump() + ")");
  }
  return out;
}

json compare_rows(const std::vector<CompareRow>& rows, const std::vector<EvalFolder>& folders,
                  const std::vector<std::string>& scenarios) {
  if (rows.size() < 2 || rows.size() != folders.size()) {
    throw UsageError{"--rows: at least two rows (the reference first)"};
  }
  std::vector<std::string> names;
  std::vector<json> records;
  json row_info = json::array();
  const json& ref = folders[0].settings;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (const auto& n : names) {
      if (n == rows[i].name) throw UsageError{"--rows: the name '" + n + "' is used twice"};
    }
    names.push_back(rows[i].name);
    check_paired(ref, folders[i].settings, rows[i].dir);
    int taken = 0;
    for (json r : folders[i].records) {
      if (r.value("method", "") != rows[i].method) continue;
      r["method"] = rows[i].name;
      records.push_back(std::move(r));
      ++taken;
    }
    if (taken == 0) {
      throw UsageError{"--rows: " + rows[i].dir + " holds no records of method '" + rows[i].method +
                       "'"};
    }
    row_info.push_back({{"name", rows[i].name},
                        {"dir", rows[i].dir},
                        {"method", rows[i].method},
                        {"records", taken},
                        {"dropped_lines", folders[i].dropped},
                        {"settings_differences", settings_differences(ref, folders[i].settings)}});
  }
  json summary = summarize_records(records, scenarios, names, ref.value("runs", 0));
  summary["set"] = ref.value("set", "");
  summary["rows"] = row_info;
  add_paired_tests(records, names[0], &summary);
  return summary;
}

std::string format_compare(const json& summary) {
  std::ostringstream o;
  o << "| Row | Folder | Method | Records | Settings that differ from the first row |\n"
    << "|---|---|---|---|---|\n";
  for (const auto& r : summary["rows"]) {
    std::string diff;
    for (const auto& d : r["settings_differences"]) {
      diff += (diff.empty() ? "" : "; ") + d.get<std::string>();
    }
    o << "| " << r["name"].get<std::string>() << " | " << r["dir"].get<std::string>() << " | "
      << r["method"].get<std::string>() << " | " << r["records"].get<int>() << " | "
      << (diff.empty() ? "-" : diff) << " |\n";
  }
  o << "\n"
    << format_compact(summary) << "\n"
    << format_tables(summary) << "\n"
    << format_paired_tables(summary);
  return o.str();
}

}  // namespace aimppi::cli
