#include "eval_tables.hpp"

#include <cmath>
#include <sstream>

#include "aimppi/sim/metrics.hpp"
#include "aimppi/sim/stats.hpp"

namespace aimppi::cli {

namespace {

double value_or_nan(const nlohmann::json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_number()) return std::nan("");
  return j[key].get<double>();
}

nlohmann::json interval_json(const sim::Interval& i) {
  if (!std::isfinite(i.lo) || !std::isfinite(i.hi)) return nullptr;
  return nlohmann::json::array({i.lo, i.hi});
}

// Mean, population std, count and the bootstrap 95 % interval of the mean.
nlohmann::json stat(const std::vector<double>& v, bool with_ci = false) {
  const sim::MeanStd m = sim::mean_std(v);
  nlohmann::json j = m.count == 0
                         ? nlohmann::json{{"mean", nullptr}, {"std", nullptr}, {"count", 0}}
                         : nlohmann::json{{"mean", m.mean}, {"std", m.std}, {"count", m.count}};
  if (with_ci) j["ci"] = interval_json(sim::mean_bootstrap(v));
  return j;
}

// Wilson 95 % interval of k in n (null when n = 0).
nlohmann::json rate_ci(int k, int n) {
  return n == 0 ? nlohmann::json(nullptr) : interval_json(sim::wilson(k, n));
}

std::string mean_std_cell(const nlohmann::json& s, int precision) {
  if (s["mean"].is_null()) return "-";
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(precision);
  o << s["mean"].get<double>() << " (" << s["std"].get<double>() << ")";
  return o.str();
}

std::string rate_cell(double r) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(0);
  o << 100.0 * r << "%";
  return o.str();
}

// "[lo, hi]" of an interval [lo, hi] (fractions in percent when `percent`).
std::string interval_cell(const nlohmann::json& ci, bool percent, int precision) {
  if (!ci.is_array() || ci.size() != 2) return "-";
  const double f = percent ? 100.0 : 1.0;
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(precision);
  o << "[" << f * ci[0].get<double>() << ", " << f * ci[1].get<double>() << "]";
  return o.str();
}

std::string interval_columns(const nlohmann::json& s) {
  const nlohmann::json none;
  const auto get = [&](const char* k) -> const nlohmann::json& {
    return s.contains(k) ? s[k] : none;
  };
  const auto inner = [&](const char* k) -> const nlohmann::json& {
    return s.contains(k) && s[k].contains("ci") ? s[k]["ci"] : none;
  };
  std::ostringstream o;
  o << " " << interval_cell(get("success_ci"), true, 0) << " | "
    << interval_cell(get("collision_ci"), true, 0) << " | "
    << interval_cell(get("deadlock_ci"), true, 0) << " | "
    << interval_cell(inner("task_time"), false, 2) << " | "
    << interval_cell(inner("mean_velocity"), false, 2) << " |";
  return o.str();
}

}  // namespace

std::string method_label(const std::string& m) {
  if (m == "ours") return "Ours";
  if (m.size() == 2 && m[0] == 'b') return std::string("Baseline ") + m[1];
  if (m == "tracking") return "Tracking only";
  return m;
}

nlohmann::json summarize_records(const std::vector<nlohmann::json>& records,
                                 const std::vector<std::string>& scenarios,
                                 const std::vector<std::string>& methods, int runs) {
  nlohmann::json out = {{"runs_per_set", runs}, {"scenarios", nlohmann::json::object()}};
  bool complete = true;
  for (const auto& sc : scenarios) {
    nlohmann::json per_method = nlohmann::json::object();
    for (const auto& me : methods) {
      std::vector<double> vel, time, gap, dist, ms;
      int n = 0, ok = 0, col = 0, dl = 0, failed = 0, fallback = 0;
      for (const auto& r : records) {
        if (r.value("scenario", "") != sc || r.value("method", "") != me) continue;
        if (r.contains("error")) {
          ++failed;
          continue;
        }
        const auto& m = r["metrics"];
        ++n;
        vel.push_back(value_or_nan(m, "mean_velocity"));
        if (m.value("task_done", false)) time.push_back(value_or_nan(m, "task_time"));
        gap.push_back(value_or_nan(m, "gap_after_merge"));
        dist.push_back(value_or_nan(m, "travelled_distance"));
        ms.push_back(value_or_nan(r, "plan_ms_mean"));
        ok += m.value("task_done", false);
        col += m.value("collision", false);
        dl += m.value("deadlock", false);
        fallback += r.value("fallback_steps", 0) > 0;
      }
      if (n != runs || failed > 0) complete = false;
      const double d = n > 0 ? static_cast<double>(n) : 1.0;
      per_method[me] = {{"runs", n},
                        {"failed", failed},
                        {"mean_velocity", stat(vel, true)},
                        {"task_time", stat(time, true)},
                        {"gap_after_merge", stat(gap)},
                        {"travelled_distance", stat(dist)},
                        {"plan_ms", stat(ms)},
                        {"success_rate", ok / d},
                        {"collision_rate", col / d},
                        {"deadlock_rate", dl / d},
                        {"success", ok},
                        {"collisions", col},
                        {"deadlocks", dl},
                        {"success_ci", rate_ci(ok, n)},
                        {"collision_ci", rate_ci(col, n)},
                        {"deadlock_ci", rate_ci(dl, n)},
                        {"runs_with_fallback", fallback}};
    }
    out["scenarios"][sc] = per_method;
  }
  out["complete"] = complete;
  out["scenario_order"] = scenarios;  // JSON objects sort their keys; tables keep this order
  out["method_order"] = methods;
  return out;
}

std::string format_tables(const nlohmann::json& summary) {
  std::ostringstream o;
  for (const auto& sc_name : summary["scenario_order"]) {
    const std::string sc = sc_name.get<std::string>();
    const auto& per_method = summary["scenarios"][sc];
    const bool turn = sc == "left-turn";
    const bool adjacent = sc == "adjacent-merge";
    o << "### " << sc << " (" << summary["runs_per_set"].get<int>() << " runs per method)\n\n";
    // The paper's columns, then the 95 % intervals.
    const std::string task = turn ? "TR" : "MR";
    if (adjacent) {
      o << "| Approach | Vel. [m/s] | Time [s] | MR [%] | Dist. [m] | CR [%] | DL [%] |";
    } else if (turn) {
      o << "| Approach | Vel. [m/s] | Trav. Dist. [m] | CR [%] | DL [%] | Turn rate [%] | Time "
           "[s] |";
    } else {
      o << "| Approach | Vel. [m/s] | Time [s] | CR [%] | Dist. [m] | MR [%] | DL [%] |";
    }
    o << " " << task << " 95% | CR 95% | DL 95% | Time 95% [s] | Vel. 95% [m/s] |\n";
    o << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& me_name : summary["method_order"]) {
      const std::string me = me_name.get<std::string>();
      const auto& s = per_method[me];
      o << "| " << method_label(me) << " | " << mean_std_cell(s["mean_velocity"], 2) << " | ";
      const std::string time = mean_std_cell(s["task_time"], 2);
      const std::string gap = mean_std_cell(s["gap_after_merge"], 2);
      const std::string sr = rate_cell(s["success_rate"].get<double>());
      const std::string cr = rate_cell(s["collision_rate"].get<double>());
      const std::string dl = rate_cell(s["deadlock_rate"].get<double>());
      if (adjacent) {
        o << time << " | " << sr << " | " << gap << " | " << cr << " | " << dl << " |";
      } else if (turn) {
        o << mean_std_cell(s["travelled_distance"], 1) << " | " << cr << " | " << dl << " | " << sr
          << " | " << time << " |";
      } else {
        o << time << " | " << cr << " | " << gap << " | " << sr << " | " << dl << " |";
      }
      o << interval_columns(s) << "\n";
    }
    o << "\n";
  }
  if (!summary.value("complete", false)) o << "(incomplete: some runs are missing or failed)\n";
  return o.str();
}

}  // namespace aimppi::cli
