# Support of the benchmarks and the tests (bench/support/gemm_rate.hpp says
# what): a small library for `aimppi bench` and bench_engine, and header-only
# fixtures (synthetic models and scenes, allocation counting). Included with
# the bench/ folder as root: "support/model_writer.hpp".
add_library(aimppi_bench_support STATIC gemm_rate.cpp)
target_include_directories(aimppi_bench_support PUBLIC ${PROJECT_SOURCE_DIR}/bench)
target_link_libraries(aimppi_bench_support PUBLIC aimppi_engine nlohmann_json::nlohmann_json)
aimppi_warnings(aimppi_bench_support)
