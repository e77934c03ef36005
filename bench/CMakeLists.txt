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
  target_link_libraries(bench_engine PRIVATE aimppi_engine benchmark::benchmark TBB::tbb
                                             nlohmann_json::nlohmann_json)
  # Synthetic scene and random-model helpers shared with tests/engine.
  target_include_directories(bench_engine PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(bench_engine PRIVATE AIMPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  aimppi_warnings(bench_engine)
endif()
