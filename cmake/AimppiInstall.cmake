include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

get_property(_targets GLOBAL PROPERTY AIMPPI_INSTALL_TARGETS)
install(TARGETS aimppi ${_targets} EXPORT aimppiTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/aimppi DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT aimppiTargets NAMESPACE aimppi:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/aimppi)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/aimppiConfig.cmake.in
  ${PROJECT_BINARY_DIR}/aimppiConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/aimppi)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/aimppiConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/aimppiConfig.cmake ${PROJECT_BINARY_DIR}/aimppiConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/aimppi)
if(EXISTS ${PROJECT_SOURCE_DIR}/models)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/aimppi/models)
endif()
