# Python tests of the simulator tools (python/tests/test_sim_*.py, unittest),
# run with Debian's interpreter, which has numpy and matplotlib. Tests that need the aimppi program find it through
# AIMPPI_EXE and are skipped when it is not built.
set(_aimppi_py_env PYTHONPATH=${PROJECT_SOURCE_DIR}/python MPLBACKEND=Agg)
if(TARGET aimppi_cli)
  list(APPEND _aimppi_py_env AIMPPI_EXE=$<TARGET_FILE:aimppi_cli>)
endif()
add_test(NAME python_sim
         COMMAND ${CMAKE_COMMAND} -E env ${_aimppi_py_env}
                 /usr/bin/python3 -m unittest discover -s ${PROJECT_SOURCE_DIR}/python/tests
                 -p "test_sim_*.py" -v)
set_tests_properties(python_sim PROPERTIES LABELS python TIMEOUT 300)

# The PyTorch reference of the planning cycle (python/aimppi/reference,
# python/tests/test_reference_*.py): needs torch, numpy and scipy from Debian's
# interpreter; its whole-cycle tests load models/garpm.safetensors.
add_test(NAME python_reference
         COMMAND ${CMAKE_COMMAND} -E env ${_aimppi_py_env}
                 /usr/bin/python3 -m unittest discover -s ${PROJECT_SOURCE_DIR}/python/tests
                 -p "test_reference_*.py" -v)
set_tests_properties(python_reference PROPERTIES LABELS python TIMEOUT 600)
