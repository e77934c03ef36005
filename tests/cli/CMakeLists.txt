# End-to-end checks of the aimppi program: help, JSON output of run and
# bench, and errors that name the bad argument with a non-zero exit status.
if(TARGET aimppi_cli)
  add_test(NAME cli_checks
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_cli.py
                   $<TARGET_FILE:aimppi_cli> ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(cli_checks PROPERTIES LABELS cli TIMEOUT 300)
endif()
