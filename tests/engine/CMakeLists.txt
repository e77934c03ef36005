aimppi_test(test_engine_loader SOURCES test_loader.cpp
  LIBS aimppi_engine nlohmann_json::nlohmann_json)
aimppi_test(test_engine_sampler SOURCES test_sampler.cpp
  LIBS aimppi_engine nlohmann_json::nlohmann_json TBB::tbb)
target_include_directories(test_engine_sampler PRIVATE ${AIMPPI_RANDOM123_INCLUDE_DIR})
# Its own executable: it replaces the global allocation functions to count.
aimppi_test(test_engine_allocations SOURCES test_allocations.cpp
  LIBS aimppi_engine nlohmann_json::nlohmann_json TBB::tbb)
aimppi_test(test_engine_tokens SOURCES test_tokens.cpp
  LIBS aimppi_engine nlohmann_json::nlohmann_json)
aimppi_test(test_engine_dense SOURCES test_dense.cpp LIBS aimppi_engine)
aimppi_test(test_engine_parity SOURCES test_parity.cpp
  LIBS aimppi_engine nlohmann_json::nlohmann_json)
target_compile_definitions(test_engine_parity PRIVATE AIMPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Parity also on a fixture generated at test time by python/aimppi/model's
# own exporter (export.fixture_case) from a synthetic scene and a random
# model, so that it runs without the trained model and the dataset. Needs
# Debian's python3-torch; not registered without it.
execute_process(COMMAND /usr/bin/python3 -c "import torch, numpy"
                RESULT_VARIABLE _aimppi_no_torch OUTPUT_QUIET ERROR_QUIET)
if(_aimppi_no_torch EQUAL 0)
  set(_fx ${CMAKE_CURRENT_BINARY_DIR}/parity_fixtures)
  add_test(NAME engine_parity_generated_fixtures
           COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_SOURCE_DIR}/python
                   /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/make_parity_fixture.py --out ${_fx})
  add_test(NAME engine_parity_generated
           COMMAND ${CMAKE_COMMAND} -E env AIMPPI_FIXTURES_DIR=${_fx} AIMPPI_PARITY_REQUIRED=1
                   $<TARGET_FILE:test_engine_parity>)
  set_tests_properties(engine_parity_generated_fixtures PROPERTIES
    FIXTURES_SETUP engine_parity LABELS python TIMEOUT 300)
  set_tests_properties(engine_parity_generated PROPERTIES
    FIXTURES_REQUIRED engine_parity LABELS unit TIMEOUT 120)
endif()
