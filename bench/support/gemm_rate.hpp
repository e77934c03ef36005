// Support of the benchmarks (target aimppi_bench_support): what `aimppi
// bench` and the Google Benchmark programs need beyond the public API - the
// dense kernels' matrix-product rate here, synthetic models and scenes
// (model_writer.hpp, engine_scene.hpp) and allocation counting
// (alloc_counter.hpp), which the tests use as well.
#pragma once

namespace aimppi::bench_support {

// Float matrix-product rate (GFLOP/s) of the engine's dense kernels at the
// predictor's batched shape (see gemm_rate.cpp); *isa names the kernel.
// bf16: the bf16 kernel instead (0 when the CPU has none). threads: that
// many products at once, the total rate.
double gemm_gflops(const char** isa, bool bf16 = false, int threads = 1);
// True when the CPU runs the predictor's bf16 products (AVX512_BF16).
bool bf16_products_available();

}  // namespace aimppi::bench_support
