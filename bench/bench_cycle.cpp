// Planning-cycle benchmark of the MPPI core with path-tracking costs:
// M = 1024, 4096, 8192 samples, T = 40 steps, on 1 and 2 threads. Each
// iteration is one full planning cycle (graph run included) on a fixed scene.
// After the Google Benchmark output, a table of ego rollout-steps per second
// (median cycle time) is printed.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include "aimppi/aimppi.hpp"

namespace {

struct Key {
  int samples, threads;
  bool operator<(const Key& o) const {
    return samples != o.samples ? samples < o.samples : threads < o.threads;
  }
};
std::map<Key, std::vector<double>> g_times;  // seconds per cycle
const char* g_isa = "";

aimppi::Scene scene() {
  aimppi::Scene s;
  for (int i = 0; i <= 200; ++i) s.route.path.push_back({i * 1.0, 3.0 * std::sin(i / 15.0)});
  s.route.target_speed = 10.0;
  s.ego = {0.0, 1.5, 0.1, 8.0, 0.0};
  return s;
}

void BM_Cycle(benchmark::State& state) {
  aimppi::PlannerOptions o;
  o.mppi.samples = static_cast<int>(state.range(0));
  o.mppi.steps = 40;
  o.execution.threads = static_cast<int>(state.range(1));
  aimppi::Planner planner(o);
  g_isa = planner.kernel_isa();
  const aimppi::Scene s = scene();
  for (int i = 0; i < 3; ++i) planner.plan(s);  // warm up threads and caches
  auto& times = g_times[{o.mppi.samples, o.execution.threads}];
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const aimppi::Plan& p = planner.plan(s);
    benchmark::DoNotOptimize(p.controls[0].accel);
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  const double steps = static_cast<double>(o.mppi.samples) * o.mppi.steps;
  state.counters["rollout_steps/s"] =
      benchmark::Counter(steps * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Cycle)
    ->ArgsProduct({{1024, 4096, 8192}, {1, 2}})
    ->ArgNames({"M", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::printf("\nMPPI core, path-tracking costs, T = 40, kernels %s (median cycle)\n", g_isa);
  std::printf("%8s %8s %12s %22s %22s\n", "M", "threads", "cycle [ms]", "M rollout-steps/s",
              "per core [M/s]");
  for (const auto& [k, v] : g_times) {
    const double t = median(v);
    const double rate = k.samples * 40.0 / t;
    std::printf("%8d %8d %12.3f %22.1f %22.1f\n", k.samples, k.threads, t * 1e3, rate / 1e6,
                rate / 1e6 / k.threads);
  }
  return 0;
}
