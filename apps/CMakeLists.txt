# The aimppi command-line program: every apps/*.cpp is one piece of it.
file(GLOB _app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(aimppi_cli ${_app_sources})
set_target_properties(aimppi_cli PROPERTIES OUTPUT_NAME aimppi)
target_link_libraries(aimppi_cli PRIVATE aimppi_graph aimppi_sim aimppi_bench_support
                                         nlohmann_json::nlohmann_json TBB::tbb)
target_compile_definitions(aimppi_cli PRIVATE
  AIMPPI_SOURCE_PYTHON_DIR="${PROJECT_SOURCE_DIR}/python"
  AIMPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
aimppi_warnings(aimppi_cli)
if(AIMPPI_INSTALL)
  include(GNUInstallDirs)
  install(TARGETS aimppi_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/python/ DESTINATION ${CMAKE_INSTALL_DATADIR}/aimppi/python
          FILES_MATCHING PATTERN "*.py")
endif()
