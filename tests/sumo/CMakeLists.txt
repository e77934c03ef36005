# Tests of the SUMO bridge (label "sumo"): built with the bridge, i.e. when
# libsumo is installed. Not in aimppi_test_programs: the sanitizer passes of
# .ci/run leave them out, libsumo not being instrumented. Without libsumo a
# test reports itself skipped, saying how to install it.
if(TARGET aimppi_sumo)
  add_executable(test_sumo test_sumo.cpp)
  target_link_libraries(test_sumo PRIVATE aimppi_sumo ${AIMPPI_LIBSUMO_LIBRARY} GTest::gtest
                                          GTest::gtest_main)
  target_include_directories(test_sumo SYSTEM PRIVATE ${AIMPPI_LIBSUMO_INCLUDE_DIR})
  aimppi_warnings(test_sumo)
  gtest_discover_tests(test_sumo DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sumo)
  if(TARGET aimppi_cli)
    add_test(NAME sumo_cli
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_sumo_cli.py
                     $<TARGET_FILE:aimppi_cli> ${CMAKE_CURRENT_BINARY_DIR}/sumo_cli)
    set_tests_properties(sumo_cli PROPERTIES LABELS sumo TIMEOUT 600)
  endif()
else()
  add_test(NAME sumo_bridge
           COMMAND sh -c "echo 'SUMO (libsumo) is not installed: the SUMO bridge and its tests \
were not built; scripts/setup.sh --with-sumo installs it, then rebuild'; exit 77")
  set_tests_properties(sumo_bridge PROPERTIES LABELS sumo SKIP_RETURN_CODE 77)
endif()
