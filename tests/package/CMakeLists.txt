# Installs aimppi into a scratch prefix and builds examples/consumer against
# the installed package with find_package(aimppi), then runs it.
if(AIMPPI_INSTALL)
  set(_prefix ${CMAKE_CURRENT_BINARY_DIR}/prefix)
  set(_consumer ${CMAKE_CURRENT_BINARY_DIR}/consumer)
  add_test(NAME package_install
           COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${_prefix})
  add_test(NAME package_consumer_configure
           COMMAND ${CMAKE_COMMAND} -S ${PROJECT_SOURCE_DIR}/examples/consumer -B ${_consumer}
                   -G ${CMAKE_GENERATOR} -DCMAKE_PREFIX_PATH=${_prefix}
                   -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE}
                   -DCMAKE_CXX_FLAGS=${CMAKE_CXX_FLAGS}
                   -DCMAKE_EXE_LINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS})
  add_test(NAME package_consumer_build COMMAND ${CMAKE_COMMAND} --build ${_consumer})
  add_test(NAME package_consumer_run COMMAND ${_consumer}/consumer)
  set_tests_properties(package_install PROPERTIES FIXTURES_SETUP aimppi_installed)
  set_tests_properties(package_consumer_configure PROPERTIES FIXTURES_REQUIRED aimppi_installed
                       FIXTURES_SETUP aimppi_consumer_configured)
  set_tests_properties(package_consumer_build PROPERTIES FIXTURES_REQUIRED aimppi_consumer_configured
                       FIXTURES_SETUP aimppi_consumer_built)
  set_tests_properties(package_consumer_run PROPERTIES FIXTURES_REQUIRED aimppi_consumer_built)
  set(_package_tests package_install package_consumer_configure package_consumer_build
                     package_consumer_run)
  if(TARGET aimppi_python)
    # The installed Python package alone (no source tree on the path) imports,
    # finds the installed model and plans with it.
    set(_pydir ${_prefix}/${AIMPPI_PYTHON_INSTALL_DIR})
    add_test(NAME package_python_import
             COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${_pydir}
                     /usr/bin/python3 -c "import aimppi, aimppi.sim, numpy as np; \
assert aimppi.__file__.startswith('${_pydir}'), aimppi.__file__; \
r = np.stack([np.linspace(0, 50, 51), np.zeros(51)], 1); \
p = aimppi.Planner(method='ours').plan(aimppi.Scene([0, 0, 0, 5], r, lanes=[r])); \
assert p.usable and p.controls.shape[1] == 2, p.message; \
m = aimppi.options_to_dict()['prediction']['model_path']; \
assert m.startswith('${_prefix}'), m; print('installed', aimppi.__file__, m)")
    set_tests_properties(package_python_import PROPERTIES FIXTURES_REQUIRED aimppi_installed)
    list(APPEND _package_tests package_python_import)
  endif()
  set_tests_properties(${_package_tests} PROPERTIES LABELS package RUN_SERIAL TRUE)
endif()
