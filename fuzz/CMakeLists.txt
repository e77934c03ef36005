# Fuzzing (docs/reliability.md): the model loader (engine/safetensors.cpp,
# engine/model_weights.cpp), the scenario JSON parser, the eval record
# reader, the .npz reader and the planner's scene input.
#
# fuzz_loader_replay: a deterministic mutation driver built with any
# compiler; CTest runs it briefly (label "fuzz"), and under the asan-ubsan
# preset it runs with the sanitizers.
#
# fuzz_loader: the libFuzzer target, built only with clang when
# -fsanitize=fuzzer links (Debian: clang-14 with libclang-rt-14-dev):
#   cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ \
#         -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAIMPPI_BUILD_BENCH=OFF
#   cmake --build build-fuzz --target fuzz_loader -j2
#   build-fuzz/fuzz/fuzz_loader_replay --iterations 0 --write-seeds <dir>
#   build-fuzz/fuzz/fuzz_loader -max_total_time=60 -rss_limit_mb=2048 <dir>
add_executable(fuzz_loader_replay replay.cpp fuzz_loader.cpp)
target_link_libraries(fuzz_loader_replay PRIVATE aimppi_engine nlohmann_json::nlohmann_json)
target_include_directories(fuzz_loader_replay PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/bench)
aimppi_warnings(fuzz_loader_replay)
add_dependencies(aimppi_test_programs fuzz_loader_replay)
if(AIMPPI_BUILD_TESTS)
  add_test(NAME fuzz_loader_replay COMMAND fuzz_loader_replay --iterations 3000)
  set_tests_properties(fuzz_loader_replay PROPERTIES LABELS "fuzz" TIMEOUT 300)
endif()

if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer")
  check_cxx_source_compiles(
    "#include <cstdint>\n#include <cstddef>\nextern \"C\" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }"
    AIMPPI_HAVE_LIBFUZZER)
  unset(CMAKE_REQUIRED_FLAGS)
  if(AIMPPI_HAVE_LIBFUZZER)
    # The loader sources are compiled into the target with the fuzzer's
    # coverage instrumentation (the engine library itself is not).
    add_executable(fuzz_loader fuzz_loader.cpp
      ${PROJECT_SOURCE_DIR}/engine/safetensors.cpp
      ${PROJECT_SOURCE_DIR}/engine/model_weights.cpp
      ${PROJECT_SOURCE_DIR}/planner/status.cpp)
    target_include_directories(fuzz_loader PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/include)
    target_link_libraries(fuzz_loader PRIVATE nlohmann_json::nlohmann_json)
    target_compile_options(fuzz_loader PRIVATE -fsanitize=fuzzer,address,undefined -g)
    target_link_options(fuzz_loader PRIVATE -fsanitize=fuzzer,address,undefined)
  endif()
endif()

# The other targets: <name>_replay replays the committed corpus
# fuzz/corpus/<name> and seeded mutations of it (CTest, label "fuzz"); with
# libFuzzer, <name> is the fuzzer. For coverage inside the libraries,
# configure the whole tree instrumented (docs/reliability.md):
#   cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ \
#         -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAIMPPI_BUILD_BENCH=OFF \
#         -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined"
#   cmake --build build-fuzz --target fuzz_scene -j2
#   build-fuzz/fuzz/fuzz_scene -runs=1000000 -max_len=2048 <corpus copy>
function(aimppi_fuzz_target name)
  cmake_parse_arguments(ARG "" "ITERATIONS" "SOURCES;LIBS;INCLUDES" ${ARGN})
  add_executable(${name}_replay replay_corpus.cpp ${ARG_SOURCES})
  target_link_libraries(${name}_replay PRIVATE ${ARG_LIBS})
  target_include_directories(${name}_replay PRIVATE ${ARG_INCLUDES})
  aimppi_warnings(${name}_replay)
  add_dependencies(aimppi_test_programs ${name}_replay)
  add_test(NAME ${name}_replay
           COMMAND ${name}_replay --iterations ${ARG_ITERATIONS}
                   ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(${name}_replay PROPERTIES LABELS "fuzz" TIMEOUT 300)
  if(AIMPPI_HAVE_LIBFUZZER)
    add_executable(${name} ${ARG_SOURCES})
    target_link_libraries(${name} PRIVATE ${ARG_LIBS})
    target_include_directories(${name} PRIVATE ${ARG_INCLUDES})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -g)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  endif()
endfunction()

aimppi_fuzz_target(fuzz_scenario SOURCES fuzz_scenario.cpp LIBS aimppi_sim ITERATIONS 20000)
aimppi_fuzz_target(fuzz_eval_records
  SOURCES fuzz_eval_records.cpp ${PROJECT_SOURCE_DIR}/apps/eval_records.cpp
  LIBS nlohmann_json::nlohmann_json INCLUDES ${PROJECT_SOURCE_DIR}/apps ITERATIONS 20000)
aimppi_fuzz_target(fuzz_npz SOURCES fuzz_npz.cpp LIBS aimppi_sim ITERATIONS 20000)
aimppi_fuzz_target(fuzz_scene SOURCES fuzz_scene.cpp
  LIBS aimppi_graph nlohmann_json::nlohmann_json INCLUDES ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/bench
  ITERATIONS 3000)
