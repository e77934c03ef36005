#include "eval_records.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "cli.hpp"

namespace aimppi::cli {

namespace {

using nlohmann::json;

bool is_number(const json& j) {
  return j.is_number();
}
bool is_count(const json& j) {
  return j.is_number_unsigned() || (j.is_number_integer() && j.get<std::int64_t>() >= 0);
}

// What is wrong with field `name` of `obj` (empty: fine).
template <typename Pred>
std::string need(const json& obj, const char* prefix, const char* name, Pred ok, const char* what) {
  const auto it = obj.find(name);
  if (it == obj.end()) return std::string(prefix) + name + " is missing";
  if (!ok(*it)) return std::string(prefix) + name + " = " + it->dump() + ": must be " + what;
  return {};
}

std::string check_metrics(const json& m) {
  if (!m.is_object()) return "metrics is not an object";
  const auto boolean = [](const json& j) { return j.is_boolean(); };
  const auto number_or_null = [](const json& j) { return j.is_number() || j.is_null(); };
  for (const char* f : {"mean_velocity", "travelled_distance", "duration", "max_stopped_time"}) {
    if (auto e = need(m, "metrics.", f, is_number, "a number"); !e.empty()) return e;
  }
  for (const char* f : {"task_done", "collision", "deadlock"}) {
    if (auto e = need(m, "metrics.", f, boolean, "true or false"); !e.empty()) return e;
  }
  for (const char* f : {"task_time", "gap_after_merge"}) {
    if (auto e = need(m, "metrics.", f, number_or_null, "a number or null"); !e.empty()) return e;
  }
  if (m["task_done"].get<bool>() && m["task_time"].is_null()) {
    return "metrics.task_time is null although metrics.task_done is true";
  }
  return {};
}

}  // namespace

std::string settings_id(const json& settings) {
  // FNV-1a over the canonical dump (objects sort their keys).
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const unsigned char c : settings.dump()) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string record_key(const std::string& scenario, const std::string& method, std::uint64_t seed) {
  return scenario + "/" + method + "/" + std::to_string(seed);
}

std::string check_record(const json& r, std::uint64_t base_seed) {
  if (!r.is_object()) return "not a JSON object";
  const auto string = [](const json& j) { return j.is_string(); };
  for (const char* f : {"scenario", "method"}) {
    if (auto e = need(r, "", f, string, "a string"); !e.empty()) return e;
  }
  for (const char* f : {"run", "seed"}) {
    if (auto e = need(r, "", f, is_count, "an integer >= 0"); !e.empty()) return e;
  }
  if (auto e = need(r, "", "coop", is_number, "a number"); !e.empty()) return e;
  const auto seed = r["seed"].get<std::uint64_t>(), run = r["run"].get<std::uint64_t>();
  if (seed != base_seed + run) {
    return "seed " + std::to_string(seed) + " is not base seed " + std::to_string(base_seed) +
           " + run " + std::to_string(run);
  }
  if (r.contains("settings_id") && !r["settings_id"].is_string()) {
    return "settings_id = " + r["settings_id"].dump() + ": must be a string";
  }
  if (r.contains("error")) {
    return r["error"].is_string() ? std::string()
                                  : "error = " + r["error"].dump() + ": must be a string";
  }
  if (!r.contains("metrics")) return "metrics is missing (and no error)";
  if (auto e = check_metrics(r["metrics"]); !e.empty()) return e;
  if (auto e = need(r, "", "plan_ms_mean", is_number, "a number"); !e.empty()) return e;
  for (const char* f : {"fallback_steps", "degraded_steps"}) {
    if (auto e = need(r, "", f, is_count, "an integer >= 0"); !e.empty()) return e;
  }
  // Optional: records made before the training-range check, or before the
  // recovery samples, have none.
  for (const char* f : {"ood_steps", "recovery_steps"}) {
    if (!r.contains(f)) continue;
    if (auto e = need(r, "", f, is_count, "an integer >= 0"); !e.empty()) return e;
  }
  return {};
}

RecordScan scan_records(std::string_view text, const std::string& id, std::uint64_t base_seed) {
  RecordScan out;
  std::set<std::string> seen;
  std::size_t line = 0;
  for (std::size_t pos = 0; pos < text.size();) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view raw = text.substr(pos, end - pos);
    pos = end + 1;
    ++line;
    if (raw.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    auto drop = [&](std::string why) {
      out.dropped.push_back({line, std::move(why), std::string(raw)});
    };
    json j = json::parse(raw, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded()) {
      drop(end == text.size() ? "not valid JSON (cut by an interruption?)" : "not valid JSON");
      continue;
    }
    if (std::string e = check_record(j, base_seed); !e.empty()) {
      drop(e);
      continue;
    }
    if (!j.contains("settings_id")) {
      ++out.without_settings_id;
    } else if (j["settings_id"].get<std::string>() != id) {
      drop("made with other settings (settings_id " + j["settings_id"].get<std::string>() +
           ", this evaluation " + id + ")");
      continue;
    }
    const std::string key =
        record_key(j["scenario"].get<std::string>(), j["method"].get<std::string>(),
                   j["seed"].get<std::uint64_t>());
    if (!seen.insert(key).second) {
      drop("a second record of " + key);
      continue;
    }
    out.records.push_back(std::move(j));
  }
  return out;
}

}  // namespace aimppi::cli

namespace aimppi::cli {

namespace {

namespace fs = std::filesystem;

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Writes `text` to `path` through a temporary file and a rename, so an
// interruption leaves either the old or the new file.
void replace_file(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << text;
    if (!f.flush()) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, path);
}

// True when `old` and `now` are settings of the same drawn set that differ
// in the number of runs alone, with more runs now. A drawn run is fixed by
// its seed (base_seed + run) and nothing else, so the runs already made are
// the first runs of the larger set and only their settings id changes.
bool grows_drawn_set(const json& old, const json& now) {
  if (!old.is_object() || !now.is_object()) return false;
  if (now.value("set", std::string()) != "drawn") return false;
  const auto runs = [](const json& j) {
    return j.contains("runs") && j["runs"].is_number_integer();
  };
  if (!runs(old) || !runs(now) || old["runs"].get<int>() >= now["runs"].get<int>()) return false;
  json a = old, b = now;
  a.erase("runs");
  b.erase("runs");
  return a == b;
}

}  // namespace

std::vector<nlohmann::json> resume_folder(const std::string& out_dir,
                                          const nlohmann::json& settings, std::uint64_t base_seed,
                                          std::ostream& log) {
  const fs::path out(out_dir);
  const fs::path settings_file = out / "eval.json", records_file = out / "runs.jsonl";
  const std::string id = settings_id(settings);
  std::string text = fs::exists(records_file) ? read_all(records_file) : "";
  if (fs::exists(settings_file)) {
    const auto old = nlohmann::json::parse(read_all(settings_file), nullptr, false);
    if (!old.is_discarded() && grows_drawn_set(old, settings)) {
      // More runs of the same drawn set: the records made under the old
      // settings are re-stamped, and eval.json says the new number.
      const RecordScan before = scan_records(text, settings_id(old), base_seed);
      log << "aimppi eval: " << out.string() << " grows from " << old["runs"].get<int>() << " to "
          << settings["runs"].get<int>() << " runs per cell; " << before.records.size()
          << " runs already made are kept\n";
      std::string restamped;
      for (json r : before.records) {
        if (r.contains("settings_id")) r["settings_id"] = id;
        restamped += r.dump() + "\n";
      }
      for (const auto& d : before.dropped) restamped += d.text + "\n";
      replace_file(records_file, restamped);
      replace_file(settings_file, settings.dump(2) + "\n");
      text = restamped;
    } else if (old.is_discarded() || old != settings) {
      throw UsageError{"--out " + out.string() +
                       " holds an evaluation with other settings; choose another folder"};
    }
  }
  RecordScan scan = scan_records(text, id, base_seed);
  if (!fs::exists(settings_file)) {
    // Without eval.json only records stamped with these settings count; any
    // other record (older, unstamped, or another evaluation's) would be
    // mixed into the tables under the new settings.
    int foreign = scan.without_settings_id;
    for (const auto& d : scan.dropped) foreign += d.reason.rfind("made with other", 0) == 0;
    if (foreign > 0) {
      throw UsageError{"--out " + out.string() + " has no eval.json but runs.jsonl holds " +
                       std::to_string(foreign) +
                       " records that these settings did not make; choose another folder or "
                       "restore its eval.json"};
    }
    std::ofstream(settings_file) << settings.dump(2) << "\n";
  }
  if (!scan.dropped.empty()) {
    for (const auto& d : scan.dropped) {
      log << "aimppi eval: " << records_file.string() << " line " << d.line
          << " dropped: " << d.reason << "\n";
    }
    std::ofstream rejected(out / "runs.rejected.jsonl", std::ios::app);
    for (const auto& d : scan.dropped) rejected << d.text << "\n";
    std::string kept;
    for (const auto& r : scan.records) kept += r.dump() + "\n";
    replace_file(records_file, kept);
    log << "aimppi eval: " << scan.dropped.size() << " lines moved to "
        << (out / "runs.rejected.jsonl").string() << "; their runs are run again\n";
  }
  return std::move(scan.records);
}

}  // namespace aimppi::cli
