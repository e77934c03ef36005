# aimppi_test(<name> SOURCES ... LIBS ...): one GoogleTest executable per unit,
# each test case registered with CTest.
include(GoogleTest)
# aimppi_test_programs: every unit-test and fuzz-replay program, without the
# apps, for the sanitizer passes of .ci/run (which run only those tests).
add_custom_target(aimppi_test_programs)
function(aimppi_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  # tests/ for the test helpers, bench/ for the shared fixtures (support/).
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/bench)
  aimppi_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
  add_dependencies(aimppi_test_programs ${name})
endfunction()

add_subdirectory(kernels)
add_subdirectory(engine)
add_subdirectory(planner)
add_subdirectory(graph)
add_subdirectory(sim)
add_subdirectory(sumo)
add_subdirectory(io)
add_subdirectory(package)
add_subdirectory(cli)
add_subdirectory(python)
add_subdirectory(python_model)
