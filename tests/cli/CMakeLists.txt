# End-to-end checks of the aimppi program: help, JSON output of run and
# bench, and errors that name the bad argument with a non-zero exit status.
if(TARGET aimppi_cli)
  add_test(NAME cli_checks
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_cli.py
                   $<TARGET_FILE:aimppi_cli> ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(cli_checks PROPERTIES LABELS cli TIMEOUT 300)
endif()

# A smoke of `aimppi eval` (2 scenarios x 2 methods x 2 runs), its resume and
# its figures.
if(TARGET aimppi_cli)
  add_test(NAME eval_smoke
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_eval.py
                   $<TARGET_FILE:aimppi_cli> ${CMAKE_CURRENT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(eval_smoke PROPERTIES LABELS cli TIMEOUT 1200)
endif()

# A smoke of the scripted policy panel (a few runs) and of `aimppi replay`.
if(TARGET aimppi_cli)
  add_test(NAME panel_smoke
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_panel.py
                   $<TARGET_FILE:aimppi_cli> ${CMAKE_CURRENT_BINARY_DIR}/panel_smoke)
  set_tests_properties(panel_smoke PROPERTIES LABELS cli TIMEOUT 600)
endif()

# The record reader of `aimppi eval` resume, compiled from the program's source.
aimppi_test(test_eval_records SOURCES test_eval_records.cpp ${PROJECT_SOURCE_DIR}/apps/eval_records.cpp
  LIBS nlohmann_json::nlohmann_json)
target_include_directories(test_eval_records PRIVATE ${PROJECT_SOURCE_DIR}/apps)

# The intervals and paired tests of `aimppi eval`, from the program's source.
aimppi_test(test_eval_stats SOURCES test_eval_stats.cpp ${PROJECT_SOURCE_DIR}/apps/eval_stats.cpp
  ${PROJECT_SOURCE_DIR}/apps/eval_tables.cpp LIBS aimppi_sim nlohmann_json::nlohmann_json)
target_include_directories(test_eval_stats PRIVATE ${PROJECT_SOURCE_DIR}/apps)

# `aimppi eval-compare`'s rows and paired tests, from the program's source.
aimppi_test(test_eval_compare SOURCES test_eval_compare.cpp ${PROJECT_SOURCE_DIR}/apps/eval_compare.cpp
  ${PROJECT_SOURCE_DIR}/apps/cli.cpp
  ${PROJECT_SOURCE_DIR}/apps/eval_records.cpp ${PROJECT_SOURCE_DIR}/apps/eval_stats.cpp
  ${PROJECT_SOURCE_DIR}/apps/eval_tables.cpp LIBS aimppi_sim nlohmann_json::nlohmann_json)
target_include_directories(test_eval_compare PRIVATE ${PROJECT_SOURCE_DIR}/apps)
