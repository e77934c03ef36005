// The evaluation's setup, tasks and records (eval_run.hpp).
#include "eval_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include "aimppi/sim/episode.hpp"
#include "aimppi/sim/metrics.hpp"
#include "aimppi/sim/planner_controller.hpp"
#include "eval_records.hpp"
#include "eval_stats.hpp"
#include "eval_tables.hpp"
#include "metrics_json.hpp"
#include "planner_args.hpp"

namespace aimppi::cli {

namespace fs = std::filesystem;

std::string task_key(const std::string& scenario, const std::string& method, std::uint64_t seed) {
  return record_key(scenario, method, seed);
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

namespace {

// FNV-1a (64 bit) of a file's bytes, hex: tells two model files with the
// same name apart (an identity check for resuming, not a security hash).
std::string file_fingerprint(const fs::path& p) {
  std::uint64_t h = 1469598103934665603ull;
  for (const char c : read_text(p)) {
    h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// Mean and maximum of one logged channel, and how many steps it was nonzero.
struct ChannelStats {
  double mean = 0.0, max = 0.0;
  int nonzero = 0;
};
ChannelStats channel_stats(const sim::EpisodeLog& log, const std::string& name) {
  ChannelStats s;
  const auto& names = log.report_channels;
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end() || log.num_steps == 0) return s;
  const std::size_t c = static_cast<std::size_t>(it - names.begin());
  const std::size_t n = names.size();
  int count = 0;
  for (int k = 0; k + 1 < log.num_steps; ++k) {
    const double v = log.reports[static_cast<std::size_t>(k) * n + c];
    if (!std::isfinite(v)) continue;
    s.mean += v;
    s.max = std::max(s.max, v);
    s.nonzero += v != 0.0;
    ++count;
  }
  if (count > 0) s.mean /= count;
  return s;
}

}  // namespace

EvalSetup read_setup(const Args& args, const std::vector<std::string>& more_options) {
  std::vector<std::string> known = {"out",       "scenarios", "methods", "runs",
                                    "base-seed", "jobs",      "set",     "config-dir",
                                    "no-logs",   "no-shadow", "json",    "help"};
  known.insert(known.end(), planner_option_names().begin(), planner_option_names().end());
  known.insert(known.end(), more_options.begin(), more_options.end());
  args.reject_unknown(known);
  if (!args.has("out")) throw UsageError{"--out DIR is required"};
  EvalSetup e;
  e.out = args.get_string("out", "");
  e.scenarios = args.get_list("scenarios", {"adjacent-merge", "onramp-merge", "left-turn"});
  // Default: every method but path tracking.
  std::vector<std::string> interaction_methods;
  for (const char* m : method_names()) {
    if (std::string_view(m) != to_string(Method::kTrackingOnly)) interaction_methods.push_back(m);
  }
  e.methods = args.get_list("methods", interaction_methods);
  e.set_name = args.get_string("set", "sweep");
  if (e.set_name != "sweep" && e.set_name != "drawn") {
    throw UsageError{"--set: '" + e.set_name + "' must be sweep or drawn"};
  }
  e.drawn = e.set_name == "drawn";
  e.runs = static_cast<int>(args.get_int("runs", e.drawn ? 100 : 20, 1, 10000));
  e.base_seed = static_cast<std::uint64_t>(args.get_int(
      "base-seed", e.drawn ? static_cast<long long>(sim::kDrawnBaseSeed) : 1000, 0, 1LL << 40));
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  e.jobs = static_cast<int>(args.get_int("jobs", cores, 1, 256));
  e.keep_logs = !args.flag("no-logs");
  e.shadow = !args.flag("no-shadow");
  e.base = planner_options(args);
  if (!args.has("threads")) e.base.execution.threads = 1;
  for (const auto& m : e.methods) {
    Method parsed;
    if (!parse_method(m, &parsed)) {
      throw UsageError{"--methods: '" + m + "' must be " + method_list()};
    }
  }
  return e;
}

// The settings that make two evaluations the same (eval.json), but for the
// scenarios' overrides, which make_tasks adds.
nlohmann::json base_settings(const EvalSetup& e) {
  const PlannerOptions& base = e.base;
  const bool drawn = e.drawn, shadow = e.shadow;
  const int runs = e.runs;
  const std::uint64_t base_seed = e.base_seed;
  nlohmann::json settings = {
      {"runs", runs},
      {"base_seed", base_seed},
      {"samples", base.mppi.samples},
      {"clusters", base.prediction.clusters},
      {"rollouts", base.prediction.rollouts},
      {"budget_ms", base.budget.cycle_ms},
      {"risk_tabulated", base.risk.tabulated},
      {"risk",
       {{"w_soft", base.risk.w_soft},
        {"w_hard", base.risk.w_hard},
        {"threshold", base.risk.threshold},
        {"sigma", base.risk.sigma}}},
      {"precision",
       base.prediction.precision == Precision::kBf16 ? "bf16 where available" : "float32"},
      {"model", fs::path(base.prediction.model_path).filename().string()},
      {"model_fnv1a64", file_fingerprint(base.prediction.model_path)},
      {"shadow", shadow},
      {"scenarios", nlohmann::json::object()}};
  // (The sweep's settings carry no "set", so folders made before it resume.)
  if (drawn) settings["set"] = "drawn";
  // Likewise the training-range options, listed unless they are those of
  // the folders made before the worst case and the stop samples existed
  // (check on, sigma x3, neither), so that those folders resume only under
  // their own options.
  const PlannerOptions defaults;
  const bool response = base.risk.ood_worst_case || base.mppi.ood_stop_fraction > 0.0;
  if (base.prediction.check_ranges != defaults.prediction.check_ranges ||
      base.risk.ood_sigma_scale != defaults.risk.ood_sigma_scale || response) {
    settings["ood"] = {{"check_ranges", base.prediction.check_ranges},
                       {"sigma_scale", base.risk.ood_sigma_scale}};
    if (response) {
      settings["ood"]["worst_case"] = base.risk.ood_worst_case;
      settings["ood"]["stop_fraction"] = base.mppi.ood_stop_fraction;
    }
  }
  // The recovery samples (MppiOptions::recovery_*), listed unless off, as
  // in the folders made before they existed.
  if (base.mppi.recovery_fraction > 0.0) {
    settings["recovery"] = {{"fraction", base.mppi.recovery_fraction},
                            {"speed", base.mppi.recovery_speed},
                            {"heading", base.mppi.recovery_heading},
                            {"delay", base.mppi.recovery_delay}};
  }
  // And the risk estimator, listed when not the analytic default.
  if (base.risk.estimator == RiskEstimator::kMonteCarlo) {
    settings["risk"]["estimator"] = "monte_carlo";
    settings["risk"]["mc_draws"] = base.risk.mc_draws;
  }
  return settings;
}

// The tasks: every scenario's run set (with the overrides of --config-dir)
// x every method; e.settings gets the overrides.
void make_tasks(const Args& args, EvalSetup& e) {
  const fs::path config_dir =
      args.get_string("config-dir", (fs::path(AIMPPI_SOURCE_DIR) / "scenarios" / "eval").string());
  const bool drawn = e.drawn;
  const int runs = e.runs;
  const std::uint64_t base_seed = e.base_seed;
  std::vector<Task>& tasks = e.tasks;
  nlohmann::json settings = base_settings(e);
  for (const auto& name : e.scenarios) {
    const auto kind = sim::parse_scenario_kind(name);
    if (!kind) throw UsageError{"--scenarios: '" + name + "' is not a simulator scenario"};
    auto set = sim::standard_runs(*kind, base_seed, runs);
    const fs::path override_file = config_dir / (name + ".json");
    std::string override_text;
    if (fs::exists(override_file)) override_text = read_text(override_file);
    if (drawn) {
      // The scenario's settings (overrides on the family's defaults), drawn.
      sim::ScenarioConfig base_config = sim::default_config(*kind);
      if (!override_text.empty()) {
        if (Status s =
                sim::scenario_from_json(override_text, sim::default_config(*kind), &base_config);
            !s) {
          throw UsageError{override_file.string() + ": " + std::string(s.message())};
        }
      }
      set = sim::drawn_runs(base_config, base_seed, runs);
    } else if (!override_text.empty()) {
      for (auto& c : set) {
        const std::uint64_t seed = c.seed;
        const sim::Range coop = c.agents.cooperativeness;
        sim::ScenarioConfig merged;
        if (Status s = sim::scenario_from_json(override_text, c, &merged); !s) {
          throw UsageError{override_file.string() + ": " + std::string(s.message())};
        }
        c = merged;
        c.seed = seed;  // the run set fixes seeds and cooperativeness
        c.agents.cooperativeness = coop;
      }
    }
    settings["scenarios"][name] =
        override_text.empty() ? nlohmann::json(nullptr) : nlohmann::json::parse(override_text);
    for (const auto& m : e.methods) {
      for (int i = 0; i < runs; ++i)
        tasks.push_back({set[static_cast<std::size_t>(i)], name, m, i});
    }
  }

  e.settings = std::move(settings);
}

namespace {

// What every record of a task starts with (the drawn set's coop is replaced
// by the agents' mean once the scenario is built).
nlohmann::json record_header(const Task& t, const std::string& id) {
  return {{"scenario", t.scenario},
          {"method", t.method},
          {"run", t.run},
          {"seed", t.config.seed},
          {"coop", t.config.agents.cooperativeness.lo},
          {"settings_id", id}};
}

}  // namespace

nlohmann::json failed_record(const Task& t, const std::string& id, const std::string& error) {
  nlohmann::json rec = record_header(t, id);
  rec["error"] = error;
  rec["wall_s"] = 0.0;
  return rec;
}

std::unique_ptr<sim::EgoController> make_controller(const Task& t, const EvalSetup& e) {
  PlannerOptions opt = e.base;
  parse_method(t.method, &opt.method);
  if (e.shadow && opt.method == Method::kOurs) {
    PlannerOptions sh = opt;
    sh.method = Method::kPredictThenPlan;
    return std::make_unique<sim::PlannerController>(opt, sh);
  }
  return std::make_unique<sim::PlannerController>(opt);
}

nlohmann::json task_record(const Task& t, const std::string& id) {
  return record_header(t, id);
}

void set_drawn_coop(const sim::Scenario& scenario, const EvalSetup& e, nlohmann::json* rec) {
  if (!e.drawn || scenario.agents.empty()) return;
  // The agents' mean c (the sweep records the run's c).
  double c = 0.0;
  for (const auto& a : scenario.agents) c += a.params.cooperativeness;
  (*rec)["coop"] = c / static_cast<double>(scenario.agents.size());
}

Status add_episode(const Task& t, const EvalSetup& e, const sim::Scenario& scenario,
                   const sim::EpisodeLog& log, const nlohmann::json& extra_meta,
                   nlohmann::json* rec) {
  const sim::Metrics m = sim::compute_metrics(scenario, log);
  (*rec)["metrics"] = metrics_json(m);
  (*rec)["fallback_steps"] = channel_stats(log, "fallback").nonzero;
  (*rec)["degraded_steps"] = channel_stats(log, "degraded").nonzero;
  (*rec)["over_budget_steps"] = channel_stats(log, "over_budget").nonzero;
  (*rec)["ood_steps"] = channel_stats(log, "out_of_distribution").nonzero;
  (*rec)["recovery_steps"] = channel_stats(log, "recovery").nonzero;
  const ChannelStats ms = channel_stats(log, "plan_ms");
  (*rec)["plan_ms_mean"] = ms.mean;
  (*rec)["plan_ms_max"] = ms.max;
  if (!e.keep_logs) return Status::ok();
  const std::string file = t.scenario + "_" + t.method + "_" + std::to_string(t.run) + ".npz";
  nlohmann::json extra = extra_meta.is_object() ? extra_meta : nlohmann::json::object();
  extra["metrics"] = (*rec)["metrics"];
  (*rec)["log"] = "logs/" + file;
  return sim::write_episode((e.out / "logs" / file).string(), scenario, log, extra.dump());
}

nlohmann::json run_task(const Task& t, const EvalSetup& e, const std::string& id) {
  const auto start = std::chrono::steady_clock::now();
  nlohmann::json rec = record_header(t, id);
  std::unique_ptr<sim::EgoController> controller = make_controller(t, e);
  sim::Scenario scenario;
  sim::EpisodeLog log;
  Status s = sim::build_scenario(t.config, &scenario);
  if (s) set_drawn_coop(scenario, e, &rec);
  if (s) s = sim::run_episode(scenario, *controller, sim::RunOptions(), t.config.seed, &log);
  if (s) s = add_episode(t, e, scenario, log, nlohmann::json::object(), &rec);
  if (!s) rec["error"] = std::string(s.message());
  rec["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return rec;
}

std::vector<const Task*> pending_tasks(const EvalSetup& e, const std::string& id,
                                       std::ostream& log) {
  // Resume: the folder must hold the same settings; finished runs (valid
  // records, eval_records.cpp) are skipped, damaged ones run again.
  fs::create_directories(e.out);
  if (e.keep_logs) fs::create_directories(e.out / "logs");
  std::set<std::string> done;
  for (const auto& r : resume_folder(e.out.string(), e.settings, e.base_seed, log)) {
    done.insert(task_key(r["scenario"], r["method"], r["seed"].get<std::uint64_t>()));
  }
  std::vector<const Task*> todo;
  for (const auto& t : e.tasks) {
    if (!done.count(task_key(t.scenario, t.method, t.config.seed))) todo.push_back(&t);
  }
  return todo;
}

nlohmann::json finish_eval(const EvalSetup& e, const std::string& id, std::string* tables) {
  const std::vector<nlohmann::json> all =
      scan_records(read_text(e.out / "runs.jsonl"), id, e.base_seed).records;
  nlohmann::json summary = summarize_records(all, e.scenarios, e.methods, e.runs);
  summary["set"] = e.set_name;
  add_paired_tests(all, "ours", &summary);
  *tables = format_tables(summary) + "\n" + format_paired_tables(summary);
  std::ofstream(e.out / "summary.json") << summary.dump(2) << "\n";
  std::ofstream(e.out / "tables.md") << *tables;
  return summary;
}

}  // namespace aimppi::cli
