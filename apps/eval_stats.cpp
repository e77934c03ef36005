#include "eval_stats.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <sstream>

#include "aimppi/sim/stats.hpp"

namespace aimppi::cli {

namespace {

using nlohmann::json;

// What the tables read of one run.
struct Outcome {
  bool done = false, collision = false, deadlock = false;
  double task_time = std::nan("");  // NaN unless done
  double velocity = std::nan("");
};

// (scenario, method) -> seed -> outcome, runs with an error left out.
using Runs = std::map<std::string, std::map<std::uint64_t, Outcome>>;

std::string key(const std::string& scenario, const std::string& method) {
  return scenario + "/" + method;
}

double number_or_nan(const json& j, const char* k) {
  return j.contains(k) && j[k].is_number() ? j[k].get<double>() : std::nan("");
}

Runs collect(const std::vector<json>& records) {
  Runs runs;
  for (const auto& r : records) {
    if (r.contains("error") || !r.contains("metrics")) continue;
    const json& m = r["metrics"];
    Outcome o;
    o.done = m.value("task_done", false);
    o.collision = m.value("collision", false);
    o.deadlock = m.value("deadlock", false);
    if (o.done) o.task_time = number_or_nan(m, "task_time");
    o.velocity = number_or_nan(m, "mean_velocity");
    runs[key(r.value("scenario", ""), r.value("method", ""))].emplace(
        r["seed"].get<std::uint64_t>(), o);
  }
  return runs;
}

// Reference event without the other's, and the reverse, over common seeds.
template <class Event>
json mcnemar(const std::map<std::uint64_t, Outcome>& ref,
             const std::map<std::uint64_t, Outcome>& other, Event event) {
  int b = 0, c = 0;
  for (const auto& [seed, o] : other) {
    const auto it = ref.find(seed);
    if (it == ref.end()) continue;
    b += event(it->second) && !event(o);
    c += !event(it->second) && event(o);
  }
  return {{"ref_only", b}, {"other_only", c}, {"p", sim::mcnemar_p(b, c)}};
}

template <class Value>
json wilcoxon(const std::map<std::uint64_t, Outcome>& ref,
              const std::map<std::uint64_t, Outcome>& other, Value value) {
  std::vector<double> d;
  for (const auto& [seed, o] : other) {
    const auto it = ref.find(seed);
    if (it == ref.end()) continue;
    const double x = value(it->second) - value(o);
    if (std::isfinite(x)) d.push_back(x);
  }
  json out = {{"pairs", static_cast<int>(d.size())}, {"p", sim::wilcoxon_p(d)}};
  if (d.empty()) {
    out["median_difference"] = nullptr;
  } else {
    std::sort(d.begin(), d.end());
    const std::size_t h = d.size() / 2;
    out["median_difference"] = d.size() % 2 ? d[h] : 0.5 * (d[h - 1] + d[h]);
  }
  return out;
}

const char* kMeasures[] = {"success", "collision", "deadlock", "task_time", "mean_velocity"};

}  // namespace

void add_paired_tests(const std::vector<json>& records, const std::string& reference,
                      json* summary) {
  const auto& order = (*summary)["method_order"];
  if (std::find(order.begin(), order.end(), reference) == order.end() || order.size() < 2) return;
  const Runs runs = collect(records);
  static const std::map<std::uint64_t, Outcome> kNone;
  const auto find = [&](const std::string& sc, const std::string& me) -> const auto& {
    const auto it = runs.find(key(sc, me));
    return it == runs.end() ? kNone : it->second;
  };
  json paired = json::object();
  for (const auto& sc_name : (*summary)["scenario_order"]) {
    const std::string sc = sc_name.get<std::string>();
    const auto& ref = find(sc, reference);
    json methods = json::object();
    std::vector<std::string> others;
    for (const auto& me_name : order) {
      const std::string me = me_name.get<std::string>();
      if (me == reference) continue;
      const auto& other = find(sc, me);
      others.push_back(me);
      methods[me] = {
          {"success", mcnemar(ref, other, [](const Outcome& o) { return o.done; })},
          {"collision", mcnemar(ref, other, [](const Outcome& o) { return o.collision; })},
          {"deadlock", mcnemar(ref, other, [](const Outcome& o) { return o.deadlock; })},
          {"task_time", wilcoxon(ref, other, [](const Outcome& o) { return o.task_time; })},
          {"mean_velocity", wilcoxon(ref, other, [](const Outcome& o) { return o.velocity; })}};
    }
    // Holm within each measure of this scenario, over the compared methods.
    for (const char* measure : kMeasures) {
      std::vector<double> p;
      for (const auto& me : others) p.push_back(methods[me][measure]["p"].get<double>());
      const std::vector<double> adjusted = sim::holm(p);
      for (std::size_t i = 0; i < others.size(); ++i) {
        methods[others[i]][measure]["p_holm"] = adjusted[i];
      }
    }
    paired[sc] = {{"reference", reference}, {"methods", methods}};
  }
  (*summary)["paired"] = paired;
}

std::string format_fixed(double v, int precision) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(precision);
  o << v;
  return o.str();
}

namespace {

std::string p_cell(const json& t) {
  return "p " + format_fixed(t["p"].get<double>(), 3) + ", Holm " +
         format_fixed(t["p_holm"].get<double>(), 3);
}

std::string mcnemar_cell(const json& t) {
  return std::to_string(t["ref_only"].get<int>()) + " / " +
         std::to_string(t["other_only"].get<int>()) + ", " + p_cell(t);
}

std::string wilcoxon_cell(const json& t) {
  if (t["median_difference"].is_null()) return "- (no pairs)";
  return format_fixed(t["median_difference"].get<double>(), 2) + " (" +
         std::to_string(t["pairs"].get<int>()) + "), " + p_cell(t);
}

}  // namespace

std::string format_paired_tables(const json& summary) {
  if (!summary.contains("paired")) return {};
  std::ostringstream o;
  for (const auto& sc_name : summary["scenario_order"]) {
    const std::string sc = sc_name.get<std::string>();
    const json& p = summary["paired"][sc];
    o << "#### " << sc << ": " << p["reference"].get<std::string>()
      << " against each method, paired on the common seeds\n\n"
      << "| Method | Success: only ref / only it | Collision: only ref / only it | "
         "Deadlock: only ref / only it | Time: median ref - it [s] (pairs) | "
         "Vel.: median ref - it [m/s] (pairs) |\n"
      << "|---|---|---|---|---|---|\n";
    for (const auto& [me, t] : p["methods"].items()) {
      o << "| " << me << " | " << mcnemar_cell(t["success"]) << " | "
        << mcnemar_cell(t["collision"]) << " | " << mcnemar_cell(t["deadlock"]) << " | "
        << wilcoxon_cell(t["task_time"]) << " | " << wilcoxon_cell(t["mean_velocity"]) << " |\n";
    }
    o << "\n";
  }
  o << "(McNemar exact for the rates, Wilcoxon signed-rank for time (seeds where both finished) "
       "and velocity; Holm over the methods within each scenario and measure)\n";
  return o.str();
}

}  // namespace aimppi::cli
