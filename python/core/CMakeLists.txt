# aimppi._core, the compiled part of the Python package aimppi (pybind11 from
# Debian's pybind11-dev). It is built into <build>/python/aimppi/, so that
# PYTHONPATH=<source>/python:<build>/python imports the whole package from
# the build tree (python/aimppi/__init__.py joins the two folders).
add_library(aimppi_python MODULE
  module.cpp bind_options.cpp bind_scene.cpp bind_planner.cpp bind_sim.cpp bind_eval.cpp)
target_link_libraries(aimppi_python PRIVATE pybind11::module aimppi_cli_lib)
set_target_properties(aimppi_python PROPERTIES
  OUTPUT_NAME _core
  PREFIX "${PYTHON_MODULE_PREFIX}"
  SUFFIX "${PYTHON_MODULE_EXTENSION}"
  CXX_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/aimppi)
aimppi_warnings(aimppi_python)

if(AIMPPI_INSTALL)
  install(TARGETS aimppi_python LIBRARY DESTINATION ${AIMPPI_PYTHON_INSTALL_DIR}/aimppi)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/python/aimppi/ DESTINATION ${AIMPPI_PYTHON_INSTALL_DIR}/aimppi
          FILES_MATCHING PATTERN "*.py" PATTERN "*.pyi" PATTERN "py.typed"
          PATTERN "__pycache__" EXCLUDE)
endif()
