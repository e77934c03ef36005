# Helpers shared by the folder targets.

# Warnings for project code only (never leaked to consumers).
function(aimppi_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
                                           -Wnon-virtual-dtor -Wno-unused-parameter)
endfunction()

# A static library of one folder. Include root is the repository root for
# internal headers ("kernels/...") and include/ for the public API ("aimppi/...").
function(aimppi_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPENDS;PRIVATE_DEPENDS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  add_library(aimppi::${name} ALIAS ${name})
  target_include_directories(${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:include>)
  target_link_libraries(${name} PUBLIC ${ARG_DEPENDS})
  foreach(dep IN LISTS ARG_PRIVATE_DEPENDS)
    # Header-only dependencies used inside the library only: keep them out of
    # the exported link interface.
    target_link_libraries(${name} PRIVATE $<BUILD_INTERFACE:${dep}>)
  endforeach()
  target_compile_features(${name} PUBLIC cxx_std_20)
  aimppi_warnings(${name})
  set_property(GLOBAL APPEND PROPERTY AIMPPI_INSTALL_TARGETS ${name})
endfunction()
