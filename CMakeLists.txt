cmake_minimum_required(VERSION 3.22)
project(aimppi VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Active interaction-aware MPPI planning engine")

# Options are on only when aimppi is the top-level project, so that a parent
# project embedding aimppi with add_subdirectory gets the library alone.
set(_aimppi_top OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(_aimppi_top ON)
endif()
option(AIMPPI_BUILD_TESTS "Build the test suite" ${_aimppi_top})
option(AIMPPI_BUILD_BENCH "Build the benchmarks" ${_aimppi_top})
option(AIMPPI_BUILD_APPS "Build the aimppi command-line program" ${_aimppi_top})
option(AIMPPI_INSTALL "Generate install rules and the CMake package" ${_aimppi_top})
option(AIMPPI_SIMD "Build the xsimd kernel variants (off: scalar kernels only)" ON)
option(AIMPPI_SUMO "Build the SUMO bridge (aimppi sumo) when libsumo is installed" ${_aimppi_top})
option(AIMPPI_BUILD_PYTHON "Build the Python module aimppi._core (needs pybind11-dev)" ${_aimppi_top})

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(AimppiDependencies)
include(AimppiTargets)

add_subdirectory(kernels)
add_subdirectory(engine)
add_subdirectory(planner)
add_subdirectory(graph)
add_subdirectory(sim)
set(AIMPPI_HAVE_SUMO OFF)
if(AIMPPI_SUMO)
  # Debian's sumo package ships libsumo's headers and library, no CMake config.
  find_path(AIMPPI_LIBSUMO_INCLUDE_DIR libsumo/libsumo.h)
  find_library(AIMPPI_LIBSUMO_LIBRARY sumocpp)
  if(AIMPPI_LIBSUMO_INCLUDE_DIR AND AIMPPI_LIBSUMO_LIBRARY)
    set(AIMPPI_HAVE_SUMO ON)
    add_subdirectory(sim/sumo)
  else()
    message(STATUS "aimppi: libsumo not found: the SUMO bridge and its tests are left out "
                   "(scripts/setup.sh --with-sumo installs it)")
  endif()
endif()

# The umbrella target users link: aimppi::aimppi.
add_library(aimppi INTERFACE)
add_library(aimppi::aimppi ALIAS aimppi)
target_link_libraries(aimppi INTERFACE aimppi_graph)

if(AIMPPI_BUILD_APPS OR AIMPPI_BUILD_TESTS OR AIMPPI_BUILD_BENCH OR AIMPPI_BUILD_PYTHON)
  # What the CLI's bench, the benchmarks and the tests share beyond the
  # public API (bench/support/gemm_rate.hpp).
  add_subdirectory(bench/support)
endif()
if(AIMPPI_BUILD_APPS OR AIMPPI_BUILD_PYTHON)
  add_subdirectory(apps)
endif()
if(AIMPPI_BUILD_PYTHON)
  # Debian's interpreter, the one with python3-numpy and python3-torch.
  set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python of the module")
  find_package(pybind11 CONFIG REQUIRED)
  # Where `cmake --install` puts the package: <prefix>/lib/python3.X/dist-packages,
  # which Debian's python3 searches for the prefixes /usr and /usr/local.
  execute_process(COMMAND ${PYTHON_EXECUTABLE} -c
                  "import sys; print('lib/python%d.%d/dist-packages' % sys.version_info[:2])"
                  OUTPUT_VARIABLE _aimppi_pydir OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(AIMPPI_PYTHON_INSTALL_DIR "${_aimppi_pydir}" CACHE STRING
      "Install folder of the Python package, relative to the prefix")
  add_subdirectory(python/core)
endif()
if(AIMPPI_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(fuzz)
endif()
if(AIMPPI_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(AIMPPI_INSTALL)
  include(AimppiInstall)
endif()
