// Predictor engine at W-ref's batch: 8 groups x 16 rollouts = 128 rollouts,
// 8 agents + ego, 8 future token steps (4 s) from 2 history steps, ~200 map
// segments, on 1 and 2 threads. Each iteration is one sampler call
// (prepare + all groups). Counters: agent-tokens/s, the achieved GFLOP/s
// from the engine's counted FLOPs, and milliseconds per call.
//
// Beside it, in the same run: the machine's matrix-product rate through the
// same Eigen kernel the engine uses (the best ISA variant), at the engine's
// per-group shape and at 512^3; and, when AIMPPI_TORCH_BENCH=1, the PyTorch
// reference's time on the same batch (python/aimppi/reference/bench_engine.py).
//
// The model: models/garpm.safetensors when present (AIMPPI_MODEL overrides),
// otherwise a random model of the default architecture with 512 tokens.
// AIMPPI_ENGINE_ISA=sse2|avx2|avx512 runs the engine on that dense-kernel
// variant instead of the best one (the label says which ran).
#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "engine/dense.hpp"
#include "engine/model_weights.hpp"
#include "engine/sampler.hpp"
#include "support/engine_scene.hpp"
#include "support/model_writer.hpp"

#ifndef AIMPPI_SOURCE_DIR
#define AIMPPI_SOURCE_DIR "."
#endif

namespace {

using namespace aimppi::engine;

const Model& model() {
  static const Model kModel = [] {
    Model m;
    const char* env = std::getenv("AIMPPI_MODEL");
    const std::string path = env ? env : AIMPPI_SOURCE_DIR "/models/garpm.safetensors";
    if (Model::load(path, &m).is_ok()) return m;
    ModelArch a;
    a.vocab = 512;
    const auto bytes = test::random_model_bytes(a, 1);
    (void)Model::from_bytes(bytes.data(), bytes.size(), &m);
    return m;
  }();
  return kModel;
}

SamplerOptions wref() {
  SamplerOptions o;
  o.groups = 8;
  o.rollouts = 16;
  o.max_agents = 9;
  o.max_map_segments = 256;
  o.history_steps = 2;
  o.future_steps = 8;
  o.top_k = 8;
  o.workers = 2;
  if (const char* isa = std::getenv("AIMPPI_ENGINE_ISA")) o.isa = isa;
  return o;
}

// Three lanes and a ramp give ~130 segments; a second carriageway adds more
// to reach W-ref's ~200.
std::vector<MapSegment> wref_map() {
  std::vector<MapSegment> m = test::test_map(400);
  std::vector<MapSegment> out(400);
  int count = 0;
  for (int lane = 0; lane < 2; ++lane) {
    const double x[2] = {-60.0, 90.0}, y[2] = {12.0 + 3.5 * lane, 12.0 + 3.5 * lane};
    (void)segment_polyline(x, y, 2, 3, 0.0, 0.0, out, &count);
  }
  m.insert(m.end(), out.begin(), out.begin() + count);
  return m;
}

void BM_EngineWRef(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const Model& m = model();
  SamplerOptions o = wref();
  Sampler s(m, o);
  if (!s.setup_status()) {
    state.SkipWithError(std::string(s.setup_status().message()).c_str());
    return;
  }
  Vocabulary vocab;
  (void)Vocabulary::create(m.weights().vocab_poses, m.arch().vocab, m.arch().token_box_length,
                           m.arch().token_box_width, &vocab);
  test::TestScene sc = test::make_scene(vocab, 9, o.history_steps, o.future_steps, o.groups, 7);
  sc.map = wref_map();
  tbb::task_arena arena(threads);
  std::uint64_t seed = 1;
  auto call = [&] {
    (void)s.prepare(sc.input(seed++));
    arena.execute([&] { (void)s.run_parallel(); });
  };
  for (int i = 0; i < 3; ++i) call();
  double flops = 0.0;
  for (auto _ : state) {
    call();
    flops += s.counted_flops();
    benchmark::DoNotOptimize(s.output().tokens[0]);
  }
  const double calls = static_cast<double>(state.iterations());
  state.counters["agent_tokens/s"] = benchmark::Counter(
      static_cast<double>(s.agent_tokens()) * calls, benchmark::Counter::kIsRate);
  state.counters["GFLOP/s"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsRate);
  state.counters["GFLOP/call"] = flops / calls * 1e-9;
  state.counters["segments"] = static_cast<double>(sc.map.size());
  state.SetLabel(std::string(s.isa()) + ", V=" + std::to_string(m.arch().vocab));
}
// Process CPU time (all threads): on a machine shared with other work, CPU
// time per call divided by the threads estimates the unloaded wall time.
BENCHMARK(BM_EngineWRef)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

// The engine's dense product y = x w^T + b (Eigen, best ISA) on one thread.
void BM_EigenGemm(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0)), in = static_cast<int>(state.range(1)),
            out = static_cast<int>(state.range(2));
  const DenseKernels& k = best_dense_kernels();
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> x(static_cast<std::size_t>(n) * in), w(static_cast<std::size_t>(out) * in),
      y(static_cast<std::size_t>(n) * out);
  for (float& v : x) v = u(rng);
  for (float& v : w) v = u(rng);
  for (auto _ : state) {
    k.linear(x.data(), in, n, in, w.data(), nullptr, out, y.data(), out, LinearMode::kSet);
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * n * in * out * 1e-9 * state.iterations(),
                                                 benchmark::Counter::kIsRate);
  state.SetLabel(k.isa);
}
// 144 x 64 -> 256: one group's stacked q|k|v|gate projection; 512^3: peak.
BENCHMARK(BM_EigenGemm)
    ->Args({144, 64, 256})
    ->Args({512, 512, 512})
    ->ArgNames({"m", "k", "n"})
    ->UseRealTime();

// The packed float32 product (weights packed once, as the engine runs its
// float32 products) at the same shapes, on the best variant that has it.
void BM_PackedLinear(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0)), in = static_cast<int>(state.range(1)),
            out = static_cast<int>(state.range(2));
  const DenseKernels& k = best_dense_kernels();
  if (k.packed_linear == nullptr) {
    state.SkipWithError("these dense kernels have no packed product");
    return;
  }
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> x(static_cast<std::size_t>(n) * in), w(static_cast<std::size_t>(out) * in),
      y(static_cast<std::size_t>(n) * out), wp(f32_packed_elements(out, in));
  for (float& v : x) v = u(rng);
  for (float& v : w) v = u(rng);
  pack_f32_weights(w.data(), out, in, wp.data());
  for (auto _ : state) {
    k.packed_linear(x.data(), in, n, in, wp.data(), nullptr, out, y.data(), out, LinearMode::kSet);
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * n * in * out * 1e-9 * state.iterations(),
                                                 benchmark::Counter::kIsRate);
  state.SetLabel(k.isa);
}
BENCHMARK(BM_PackedLinear)
    ->Args({144, 64, 256})
    ->Args({512, 512, 512})
    ->ArgNames({"m", "k", "n"})
    ->UseRealTime();

// PyTorch reference on the same batch (opt-in: it needs Debian's python3-torch).
void BM_TorchReference(benchmark::State& state) {
  const char* on = std::getenv("AIMPPI_TORCH_BENCH");
  if (on == nullptr || std::string(on) != "1") {
    state.SkipWithError("set AIMPPI_TORCH_BENCH=1 to time the PyTorch reference");
    return;
  }
  const int threads = static_cast<int>(state.range(0));
  const std::string cmd =
      std::string("cd " AIMPPI_SOURCE_DIR "/python && ") +
      "env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE " +
      (std::getenv("AIMPPI_PYTHON") ? std::getenv("AIMPPI_PYTHON") : "/usr/bin/python3") +
      " -m aimppi.reference.bench_engine --threads " + std::to_string(threads) + " --repeat 5";
  double ms = -1.0;
  if (std::FILE* p = popen(cmd.c_str(), "r")) {
    char line[512];
    while (std::fgets(line, sizeof(line), p)) {
      const char* key = std::strstr(line, "\"median_ms\":");
      if (key) ms = std::atof(key + 12);
    }
    pclose(p);
  }
  if (ms <= 0.0) {
    state.SkipWithError("python/aimppi/reference/bench_engine.py failed");
    return;
  }
  for (auto _ : state) state.SetIterationTime(ms * 1e-3);
  state.counters["agent_tokens/s"] =
      benchmark::Counter(128.0 * 9 * 8 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TorchReference)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
