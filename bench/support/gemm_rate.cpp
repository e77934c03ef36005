// The matrix-product rate of the predictor's dense kernels, for the
// benchmarks' floors (aimppi bench, bench_engine).
#include "support/gemm_rate.hpp"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <functional>
#include <thread>
#include <vector>

#include "engine/dense.hpp"

namespace aimppi::bench_support {

bool bf16_products_available() {
  return engine::find_bf16_linear() != nullptr;
}

// Float matrix-product rate (GFLOP/s) of the engine's dense kernels (Eigen,
// dispatched to the CPU's widest instruction set) at the predictor's batched
// shape: rows = 128 rollouts x 9 agents, 64 -> 256 (the stacked
// query/key/value/gate projection), on `threads` threads at once (each its
// own product; the total rate), best of 5. bf16: the same product through
// the bf16 kernel (0 when the CPU has none). One thread gives the one-core
// rate; all threads what the cores deliver together on this machine, which
// on a shared host can be less than threads x the one-core rate.
double gemm_gflops(const char** isa, bool bf16, int threads) {
  const engine::DenseKernels& k = engine::best_dense_kernels();
  *isa = k.isa;
  const int n = 1152, in = 64, out = 256;
  const engine::Bf16LinearKernel* bk = bf16 ? engine::find_bf16_linear() : nullptr;
  if (bf16 && bk == nullptr) return 0.0;
  if (bk != nullptr) *isa = bk->isa;
  struct Job {
    std::vector<float> x, w, y;
    std::vector<std::uint16_t> wp;
  };
  // More threads than cores would only time-share them.
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::vector<Job> jobs(static_cast<std::size_t>(std::clamp(threads, 1, cores)));
  for (Job& jb : jobs) {
    jb.x.resize(static_cast<std::size_t>(n) * in);
    jb.w.resize(static_cast<std::size_t>(out) * in);
    jb.y.resize(static_cast<std::size_t>(n) * out);
    for (std::size_t i = 0; i < jb.x.size(); ++i)
      jb.x[i] = static_cast<float>((i * 7919) % 200) * 0.01f - 1.0f;
    for (std::size_t i = 0; i < jb.w.size(); ++i)
      jb.w[i] = static_cast<float>((i * 104729) % 200) * 0.01f - 1.0f;
    // The bf16 kernel on the same shape, with the weights packed once as
    // the predictor does.
    if (bk != nullptr) {
      jb.wp.assign(engine::bf16_packed_elements(out, in), 0);
      engine::pack_bf16_weights(jb.w.data(), out, in, jb.wp.data());
    }
  }
  const int iters = 50;
  auto run = [&](Job& jb) {
    for (int i = 0; i < iters; ++i) {
      if (bk != nullptr) {
        bk->linear(jb.x.data(), in, n, in, jb.wp.data(), nullptr, out, jb.y.data(), out,
                   engine::LinearMode::kSet);
      } else {
        k.linear(jb.x.data(), in, n, in, jb.w.data(), nullptr, out, jb.y.data(), out,
                 engine::LinearMode::kSet);
      }
    }
  };
  double best = 0.0;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::thread> pool;
    for (std::size_t t = 1; t < jobs.size(); ++t) pool.emplace_back(run, std::ref(jobs[t]));
    run(jobs[0]);
    for (auto& th : pool) th.join();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::max(best, 2.0 * n * in * out * iters * static_cast<double>(jobs.size()) / s / 1e9);
  }
  volatile float sink = jobs[0].y[0];
  (void)sink;
  return best;
}

}  // namespace aimppi::bench_support
