// `aimppi bench`: times planning cycles on a fixed workload and reports the
// median and 99th percentile in milliseconds. Workload "tracking" is the MPPI
// core with path-tracking costs (the interaction-aware workloads W-ref and
// W-large need the predictor and arrive with it).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <sstream>
#include <thread>
#include <vector>

#include "aimppi/aimppi.hpp"
#include "commands.hpp"

namespace aimppi::cli {

namespace {

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5));
  return v[i];
}

Scene tracking_scene() {
  Scene s;
  for (int i = 0; i <= 200; ++i) {
    const double x = i * 1.0;
    s.route.path.push_back({x, 3.0 * std::sin(x / 15.0)});
  }
  s.route.target_speed = 10.0;
  s.ego = {0.0, 1.5, 0.1, 8.0, 0.0};
  return s;
}

}  // namespace

int bench(const Args& args) {
  args.reject_unknown({"workload", "samples", "steps", "threads", "cycles", "json", "warmup"});
  const std::string workload = args.get_string("workload", "tracking");
  if (workload == "W-ref" || workload == "W-large") {
    throw UsageError{"--workload " + workload +
                     ": needs the interaction-aware planner, not built yet (use tracking)"};
  }
  if (workload != "tracking") {
    throw UsageError{"--workload " + workload + ": unknown (known: tracking)"};
  }
  PlannerOptions opt;
  opt.mppi.samples = static_cast<int>(args.get_int("samples", 4096, 1, 65536));
  opt.mppi.steps = static_cast<int>(args.get_int("steps", 40, 1, 400));
  opt.execution.threads = static_cast<int>(args.get_int("threads", 0, 0, 1024));
  const int cycles = static_cast<int>(args.get_int("cycles", 200, 1, 1000000));
  const int warmup = static_cast<int>(args.get_int("warmup", 10, 0, 1000000));
  const int threads = opt.execution.threads > 0
                          ? opt.execution.threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));

  Planner planner(opt);
  if (!planner.setup_status()) throw UsageError{std::string(planner.setup_status().message())};
  Scene scene = tracking_scene();
  std::vector<double> ms;
  ms.reserve(cycles);
  for (int c = 0; c < warmup + cycles; ++c) {
    const auto t0 = std::chrono::steady_clock::now();
    const Plan& plan = planner.plan(scene);
    const auto t1 = std::chrono::steady_clock::now();
    if (plan.fallback) {
      std::cerr << "aimppi bench: planner fell back: " << plan.status.message() << "\n";
      return 1;
    }
    if (c >= warmup) ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    // Closed loop on the plan so that the warm start evolves as in use.
    scene.ego = step_bicycle(opt.vehicle, scene.ego, plan.controls[0], opt.mppi.dt);
    if (scene.ego.x > 150.0) scene = tracking_scene();
  }
  const double median = quantile(ms, 0.5), p99 = quantile(ms, 0.99);
  const double steps = static_cast<double>(opt.mppi.samples) * opt.mppi.steps;
  const double rate = steps / (median * 1e-3);

  nlohmann::json j;
  j["workload"] = workload;
  j["samples"] = opt.mppi.samples;
  j["steps"] = opt.mppi.steps;
  j["threads"] = threads;
  j["kernel_isa"] = planner.kernel_isa();
  j["cycles"] = cycles;
  j["median_ms"] = median;
  j["p99_ms"] = p99;
  j["rollout_steps_per_s"] = rate;
  j["rollout_steps_per_s_per_core"] = rate / threads;
  std::ostringstream t;
  t << "workload " << workload << ": " << opt.mppi.samples << " samples x " << opt.mppi.steps
    << " steps, " << threads << " thread(s), kernels " << planner.kernel_isa() << "\n"
    << "  cycle median " << median << " ms, p99 " << p99 << " ms over " << cycles << " cycles\n"
    << "  " << rate / 1e6 << " M rollout-steps/s (" << rate / threads / 1e6 << " M per core)\n";
  emit(args, j, t.str());
  return 0;
}

}  // namespace aimppi::cli
