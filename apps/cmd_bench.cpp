// `aimppi bench`: times planning cycles on a workload of DESIGN.md §6 and
// reports the median and 99th percentile in milliseconds, the time per
// stage, the predictor's counted FLOPs, the achieved rate and, measured in
// the same run, the machine's float matrix-product rate (the engine's
// dispatched Eigen product on one core).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "aimppi/aimppi.hpp"
#include "commands.hpp"
#include "planner_args.hpp"
#include "support/gemm_rate.hpp"
#include "workloads.hpp"

namespace aimppi::cli {

// apps/workloads.cpp: keeps the n nearest agents of the workload, or adds
// agents along the lanes by the workload's recipe, and predicts all n
// (prediction.max_agents = n). False, with the reason, when the lanes have
// no room for n. (Declared here, not in workloads.hpp: only the bench uses it.)
bool set_workload_agents(Workload& w, int n, std::string* why);

namespace {

const char* kBenchHelp = R"(aimppi bench - times planning cycles on a benchmark workload

usage: aimppi bench [options]

  --workload NAME   tracking (default; MPPI core, path-tracking costs only),
                    W-ref (M 1024, C 8, B 16, 8 agents, 5 lanes) or
                    W-large (M 2048, C 16, B 32, 16 agents, 10 lanes)
  --agents N        agents around the ego, all of them predicted
                    (prediction.max_agents = N; W-ref/W-large), 1..64:
                    N below the workload's count keeps the N nearest to the
                    ego; above it, agents are added by the workload's recipe
                    (a = 8, 9, ... on W-ref: lanes other than the ego's,
                    x = -32 + 8 ((5a) mod 9) m, 6 + 0.4 (a mod 5) m/s),
                    skipping taken slots: at most 36 on W-ref (64 on W-large)
  --cycles N        timed cycles (default 100)
  --warmup N        untimed cycles first (default 5)
  --json            one JSON object: median_ms, p99_ms, stage_median_ms,
                    predictor_flops, gemm_gflops_per_s_one_core, agents,
                    floor_ms, median_over_floor (and the bf16 ones),
                    clusters, rollouts, chosen_tracking_median,
                    chosen_risk_median, largest_cluster_share_median, ...

The workload runs closed loop on its own plans (agents at constant speed)
and starts again when the ego passes x = 150 m. The planner options below
change the workload's (--samples, --clusters, --rollouts, --method, --fp32:
"bf16_active" in the JSON says whether bf16 products ran).
)";

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5));
  return v[i];
}

// The rates of gemm_gflops measured before and after the timed cycles (the
// best of the two: the machine's load changes within a run).
struct Rates {
  double one = 0, all = 0, bf16_one = 0, bf16_all = 0;
  const char* isa = "";
  const char* bf16_isa = "";
  void measure(bool products, bool bf16, int threads) {
    if (!products) return;
    one = std::max(one, bench_support::gemm_gflops(&isa, false, 1));
    all = std::max(all, bench_support::gemm_gflops(&isa, false, threads));
    if (bf16) {
      bf16_one = std::max(bf16_one, bench_support::gemm_gflops(&bf16_isa, true, 1));
      bf16_all = std::max(bf16_all, bench_support::gemm_gflops(&bf16_isa, true, threads));
    }
  }
};

// Per-cycle stage series: the seven spans of StageTimes (prepare, rollout,
// cluster, predict, risk, update, encode), then the work of predict and risk.
constexpr int kStageSeries = 9;

// Timed cycles of the planner on the workload, closed loop on its own
// plans; false (said on stderr) when the planner falls back.
struct CycleSamples {
  std::vector<double> ms, stage[kStageSeries], flops, risk_flops, chosen_tracking, chosen_risk,
      largest_cluster;
};

bool time_cycles(Planner& planner, Workload& w, const std::string& name, const Args& args,
                 int agents, int warmup, int cycles, CycleSamples* out) {
  const PlannerOptions& opt = planner.options();
  std::vector<double>& ms = out->ms;
  auto& stage = out->stage;
  auto& flops = out->flops;
  auto& risk_flops = out->risk_flops;
  auto& chosen_tracking = out->chosen_tracking;
  auto& chosen_risk = out->chosen_risk;
  auto& largest_cluster = out->largest_cluster;
  ms.reserve(cycles);
  for (int c = 0; c < warmup + cycles; ++c) {
    const auto t0 = std::chrono::steady_clock::now();
    const Plan& plan = planner.plan(w.scene);
    const auto t1 = std::chrono::steady_clock::now();
    if (!plan.usable()) {
      std::cerr << "aimppi bench: planner fell back: " << plan.status.message() << "\n";
      return false;
    }
    if (c >= warmup) {
      ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      const auto& t = plan.diagnostics.times;
      const double v[kStageSeries] = {t.prepare_ms, t.rollout_ms,      t.cluster_ms,
                                      t.predict_ms, t.risk_ms,         t.update_ms,
                                      t.encode_ms,  t.predict_work_ms, t.risk_work_ms};
      for (int i = 0; i < kStageSeries; ++i) stage[i].push_back(v[i]);
      flops.push_back(plan.diagnostics.counted_flops);
      risk_flops.push_back(plan.diagnostics.counted_risk_flops);
      // The chosen plan's cost (for comparing plan quality with another
      // implementation) and how evenly k-means split the samples.
      const auto& ch = plan.diagnostics.chosen;
      chosen_tracking.push_back(ch.tracking + ch.speed + ch.effort + ch.terminal);
      chosen_risk.push_back(ch.risk);
      int largest = 0;
      for (int n : plan.diagnostics.cluster_sizes) largest = std::max(largest, n);
      largest_cluster.push_back(static_cast<double>(largest) / opt.mppi.samples);
    }
    // Closed loop on the plan so that the warm start evolves as in use;
    // start again before the road ends.
    advance_workload(w, plan.controls[0]);
    if (w.scene.ego.x > 150.0) {
      const std::string model = opt.prediction.model_path;
      Workload again;
      make_workload(name, model, &again);
      if (args.has("agents")) {
        std::string why;
        set_workload_agents(again, agents, &why);
      }
      w.map = std::move(again.map);
      w.scene = std::move(again.scene);
    }
  }
  return true;
}

// The interaction-aware part of the report: stage medians, counted FLOPs,
// the matrix-product rates and the floors they give.
void report_products(const PlannerOptions& opt, const Workload& w, const CycleSamples& cs,
                     const Rates& rates, bool bf16_active, int threads, double median,
                     nlohmann::json& j, std::ostringstream& t) {
  const auto& stage = cs.stage;
  const char* names[7] = {"prepare", "rollout", "cluster", "predict", "risk", "update", "encode"};
  const double flop = quantile(cs.flops, 0.5);
  const double predict_ms = quantile(stage[3], 0.5);
  const char* gemm_isa = rates.isa;
  const double gemm = rates.one;
  const char* gemm_bf16_isa = rates.bf16_isa;
  const double gemm_bf16 = rates.bf16_one;
  const auto& largest_cluster = cs.largest_cluster;
  const auto& risk_flops = cs.risk_flops;
  nlohmann::json st;
  t << "  stage medians [ms]:";
  for (int i = 0; i < 7; ++i) {
    st[names[i]] = quantile(stage[i], 0.5);
    t << " " << names[i] << " " << quantile(stage[i], 0.5);
  }
  t << "\n  work of the overlapping stages [thread-ms]: predict " << quantile(stage[7], 0.5)
    << " risk " << quantile(stage[8], 0.5) << "\n";
  j["stage_median_ms"] = st;
  j["stage_work_median_ms"] = {{"predict", quantile(stage[7], 0.5)},
                               {"risk", quantile(stage[8], 0.5)}};
  j["clusters"] = opt.prediction.clusters;
  j["rollouts"] = opt.prediction.rollouts;
  j["agents"] = static_cast<int>(w.scene.agents.size());
  j["largest_cluster_share_median"] = quantile(largest_cluster, 0.5);
  j["predictor_flops"] = flop;
  // The risk rate over the stage's work (thread-ms), not its span, which
  // overlaps the predictor's.
  const double rflop = quantile(risk_flops, 0.5), risk_ms = quantile(stage[8], 0.5);
  j["risk_flops"] = rflop;
  j["risk_gflops_per_s"] = risk_ms > 0 ? rflop / (risk_ms * 1e-3) / 1e9 : 0.0;
  j["cycle_flops"] = flop + rflop;
  j["predictor_gflops_per_s"] = predict_ms > 0 ? flop / (predict_ms * 1e-3) / 1e9 : 0.0;
  j["gemm_gflops_per_s_one_core"] = gemm;
  j["gemm_isa"] = gemm_isa;
  // The counted-FLOP floor: the cycle's FLOPs at the one-core float32
  // product rate on every thread; with bf16 products also at the bf16
  // rate (a lower floor than the cycle can reach: only the dense products
  // run bf16).
  const double floor_ms = gemm > 0 ? (flop + rflop) / (gemm * 1e9 * threads) * 1e3 : 0.0;
  j["floor_ms"] = floor_ms;
  j["median_over_floor"] = floor_ms > 0 ? median / floor_ms : 0.0;
  const double floor_bf16_ms =
      gemm_bf16 > 0 ? (flop + rflop) / (gemm_bf16 * 1e9 * threads) * 1e3 : 0.0;
  // The same FLOPs at the rate the threads reach together (measured, not
  // threads x one core).
  const double floor_all_ms = rates.all > 0 ? (flop + rflop) / (rates.all * 1e9) * 1e3 : 0.0;
  const double floor_bf16_all_ms =
      rates.bf16_all > 0 ? (flop + rflop) / (rates.bf16_all * 1e9) * 1e3 : 0.0;
  j["gemm_gflops_per_s_all_threads"] = rates.all;
  j["floor_all_threads_ms"] = floor_all_ms;
  j["median_over_floor_all_threads"] = floor_all_ms > 0 ? median / floor_all_ms : 0.0;
  if (bf16_active) {
    j["gemm_bf16_gflops_per_s_one_core"] = gemm_bf16;
    j["gemm_bf16_isa"] = gemm_bf16_isa;
    j["floor_bf16_ms"] = floor_bf16_ms;
    j["median_over_floor_bf16"] = floor_bf16_ms > 0 ? median / floor_bf16_ms : 0.0;
    j["gemm_bf16_gflops_per_s_all_threads"] = rates.bf16_all;
    j["floor_bf16_all_threads_ms"] = floor_bf16_all_ms;
    j["median_over_floor_bf16_all_threads"] =
        floor_bf16_all_ms > 0 ? median / floor_bf16_all_ms : 0.0;
  }
  t << "  predictor: " << flop / 1e9 << " GFLOP counted, "
    << (predict_ms > 0 ? flop / (predict_ms * 1e-3) / 1e9 : 0.0) << " GFLOP/s achieved over "
    << threads << " thread(s); matrix product on one core (" << gemm_isa << "): " << gemm
    << " GFLOP/s" << (bf16_active ? ", bf16 " + std::to_string(gemm_bf16) + " GFLOP/s" : "") << "\n"
    << "  risk: " << rflop / 1e9 << " GFLOP counted ("
    << (risk_ms > 0 ? rflop / (risk_ms * 1e-3) / 1e9 : 0.0) << " GFLOP/s over the stage's work)\n"
    << "  floor (cycle FLOPs at the float32 product rate x threads): " << floor_ms
    << " ms, median / floor " << (floor_ms > 0 ? median / floor_ms : 0.0) << "\n"
    << "  matrix product on " << threads << " thread(s) at once: " << rates.all << " GFLOP/s"
    << (bf16_active ? ", bf16 " + std::to_string(rates.bf16_all) + " GFLOP/s" : "")
    << "; floor at that float32 rate " << floor_all_ms << " ms, median / floor "
    << (floor_all_ms > 0 ? median / floor_all_ms : 0.0) << "\n";
  if (bf16_active) {
    t << "  floor at the bf16 product rate: " << floor_bf16_ms << " ms (x threads), median / floor "
      << (floor_bf16_ms > 0 ? median / floor_bf16_ms : 0.0) << "; at the " << threads
      << "-thread bf16 rate " << floor_bf16_all_ms << " ms, median / floor "
      << (floor_bf16_all_ms > 0 ? median / floor_bf16_all_ms : 0.0) << "\n";
  }
}

}  // namespace

int bench(const Args& args) {
  if (args.flag("help")) {
    std::cout << kBenchHelp << planner_options_help();
    return 0;
  }
  std::vector<std::string> known = {"workload", "cycles", "json", "warmup", "agents", "help"};
  known.insert(known.end(), planner_option_names().begin(), planner_option_names().end());
  args.reject_unknown(known);
  const std::string name = args.get_string("workload", "tracking");
  Workload w;
  if (!make_workload(name, args.get_string("model", default_model_path()), &w)) {
    throw UsageError{"--workload " + name + ": unknown (known: tracking, W-ref, W-large)"};
  }
  PlannerOptions& opt = w.options;
  const bool interaction = name != "tracking";
  for (const char* o : {"clusters", "rollouts", "agents"}) {
    if (args.has(o) && !interaction) {
      throw UsageError{std::string("--") + o + ": only for the W-ref and W-large workloads"};
    }
  }
  apply_planner_args(args, &opt);  // the workload's options, then the flags
  const bool bf16_active = opt.prediction.precision == Precision::kBf16 && interaction &&
                           opt.method != Method::kTrackingOnly &&
                           bench_support::bf16_products_available();
  const int agents = static_cast<int>(args.get_int("agents", 0, 1, 64));
  if (args.has("agents")) {
    std::string why;
    if (!set_workload_agents(w, agents, &why)) throw UsageError{why};
  }
  const int cycles = static_cast<int>(args.get_int("cycles", 100, 1, 1000000));
  const int warmup = static_cast<int>(args.get_int("warmup", 5, 0, 1000000));
  const int threads = opt.execution.threads > 0
                          ? opt.execution.threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));

  Planner planner(opt);
  if (!planner.setup_status()) {
    std::cerr << "aimppi bench: " << planner.setup_status().message() << "\n";
    return 1;
  }
  const bool products = opt.method != Method::kTrackingOnly;
  Rates rates;
  rates.measure(products, bf16_active, threads);
  CycleSamples cs;
  if (!time_cycles(planner, w, name, args, agents, warmup, cycles, &cs)) return 1;
  rates.measure(products, bf16_active, threads);
  const double median = quantile(cs.ms, 0.5), p99 = quantile(cs.ms, 0.99);
  const double steps = static_cast<double>(opt.mppi.samples) * opt.mppi.steps;
  const double rate = steps / (median * 1e-3);

  nlohmann::json j;
  j["workload"] = name;
  j["method"] = std::string(to_string(opt.method));
  j["samples"] = opt.mppi.samples;
  j["steps"] = opt.mppi.steps;
  j["threads"] = threads;
  j["kernel_isa"] = planner.kernel_isa();
  j["precision"] = opt.prediction.precision == Precision::kBf16 ? "bf16" : "float32";
  j["bf16_active"] = bf16_active;
  j["cycles"] = cycles;
  j["median_ms"] = median;
  j["p99_ms"] = p99;
  j["rollout_steps_per_s"] = rate;
  j["rollout_steps_per_s_per_core"] = rate / threads;
  j["chosen_tracking_median"] = quantile(cs.chosen_tracking, 0.5);
  j["chosen_risk_median"] = quantile(cs.chosen_risk, 0.5);
  std::ostringstream t;
  t << "workload " << name << " (" << to_string(opt.method) << "): " << opt.mppi.samples
    << " samples x " << opt.mppi.steps << " steps, " << threads << " thread(s), kernels "
    << planner.kernel_isa() << (bf16_active ? ", predictor products bf16" : "") << "\n"
    << "  cycle median " << median << " ms, p99 " << p99 << " ms over " << cycles << " cycles\n";
  if (opt.method == Method::kTrackingOnly) {
    t << "  " << rate / 1e6 << " M rollout-steps/s (" << rate / threads / 1e6 << " M per core)\n";
  } else {
    report_products(opt, w, cs, rates, bf16_active, threads, median, j, t);
  }
  emit(args, j, t.str());
  return 0;
}

}  // namespace aimppi::cli
