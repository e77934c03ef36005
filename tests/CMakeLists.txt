# aimppi_test(<name> SOURCES ... LIBS ...): one GoogleTest executable per unit,
# each test case registered with CTest.
include(GoogleTest)
function(aimppi_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  aimppi_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endfunction()

add_subdirectory(kernels)
add_subdirectory(planner)
add_subdirectory(sim)
add_subdirectory(package)
add_subdirectory(cli)
add_subdirectory(python)
