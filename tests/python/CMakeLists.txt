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

# The compiled module aimppi._core and the Dask sweep (python/tests/test_core_*.py,
# pytest from Debian's python3-pytest): the package from the source tree with
# the module from the build tree; python/tests for the sweep test's helper
# module, which the Dask workers import.
if(TARGET aimppi_python AND TARGET aimppi_cli)
  add_test(NAME python_core
           COMMAND ${CMAKE_COMMAND} -E env
                   PYTHONPATH=${PROJECT_SOURCE_DIR}/python:${PROJECT_BINARY_DIR}/python:${PROJECT_SOURCE_DIR}/python/tests
                   AIMPPI_EXE=$<TARGET_FILE:aimppi_cli> MPLBACKEND=Agg
                   /usr/bin/python3 -m pytest -q -p no:cacheprovider -W ignore::DeprecationWarning
                   ${PROJECT_SOURCE_DIR}/python/tests/test_core_module.py
                   ${PROJECT_SOURCE_DIR}/python/tests/test_core_sweep.py)
  set_tests_properties(python_core PROPERTIES LABELS python TIMEOUT 900)
endif()
