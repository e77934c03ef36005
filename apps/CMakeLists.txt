# The aimppi command-line program: every apps/*.cpp is one piece of it. All
# but main.cpp form a static library that the Python module (python/core)
# also links, for the evaluation's tasks and records (eval_run.hpp).
file(GLOB _app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM _app_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(aimppi_cli_lib STATIC ${_app_sources})
target_include_directories(aimppi_cli_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(aimppi_cli_lib PUBLIC aimppi_graph aimppi_sim aimppi_bench_support
                                            nlohmann_json::nlohmann_json TBB::tbb)
target_compile_definitions(aimppi_cli_lib PRIVATE
  AIMPPI_SOURCE_PYTHON_DIR="${PROJECT_SOURCE_DIR}/python"
  AIMPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
aimppi_warnings(aimppi_cli_lib)
add_executable(aimppi_cli main.cpp)
set_target_properties(aimppi_cli PROPERTIES OUTPUT_NAME aimppi)
target_link_libraries(aimppi_cli PRIVATE aimppi_cli_lib)
if(AIMPPI_HAVE_SUMO)
  # `aimppi sumo`: only in the program (the Python module does without libsumo).
  file(GLOB _sumo_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sumo/*.cpp)
  target_sources(aimppi_cli PRIVATE ${_sumo_sources})
  target_link_libraries(aimppi_cli PRIVATE aimppi_sumo)
  target_compile_definitions(aimppi_cli PRIVATE AIMPPI_HAVE_SUMO=1)
endif()
aimppi_warnings(aimppi_cli)
if(AIMPPI_INSTALL)
  include(GNUInstallDirs)
  install(TARGETS aimppi_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/python/ DESTINATION ${CMAKE_INSTALL_DATADIR}/aimppi/python
          FILES_MATCHING PATTERN "*.py")
endif()
