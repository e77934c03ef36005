# Google Benchmark programs. Timings belong here, never in unit tests.
add_executable(bench_kernels bench_kernels.cpp)
target_link_libraries(bench_kernels PRIVATE aimppi_kernels benchmark::benchmark)
aimppi_warnings(bench_kernels)

add_executable(bench_cycle bench_cycle.cpp)
target_link_libraries(bench_cycle PRIVATE aimppi_graph benchmark::benchmark)
aimppi_warnings(bench_cycle)

# The predictor engine at W-ref's batch (engine/), beside the matrix-product
# rate and (AIMPPI_TORCH_BENCH=1) the PyTorch reference, in the same run.
if(TARGET aimppi_engine)
  add_executable(bench_engine bench_engine.cpp)
  # Synthetic scene and random-model fixtures: bench/support (shared with tests/engine).
  target_link_libraries(bench_engine PRIVATE aimppi_bench_support benchmark::benchmark TBB::tbb)
  target_compile_definitions(bench_engine PRIVATE AIMPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  aimppi_warnings(bench_engine)
endif()

# The soak (docs/reliability.md): W-ref over a moving scene for memory,
# allocations and latency drift; interposes the allocation functions to count.
add_executable(aimppi_soak soak.cpp)
target_link_libraries(aimppi_soak PRIVATE aimppi_graph aimppi_bench_support)
target_compile_definitions(aimppi_soak PRIVATE AIMPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
aimppi_warnings(aimppi_soak)
if(AIMPPI_BUILD_TESTS)
  # A short soak in the test suite: its invariants, never its timings.
  add_test(NAME soak_short COMMAND aimppi_soak --cycles 250 --warmup 100 --block 50 --check)
  set_tests_properties(soak_short PROPERTIES LABELS "soak" TIMEOUT 600)
endif()
