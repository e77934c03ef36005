# The SUMO bridge (target aimppi_sumo): built when libsumo (Debian's sumo
# package) is found. It links the simulator and libsumocpp; it is not part of
# the installed package, so that aimppi's CMake package does not require SUMO.
add_library(aimppi_sumo STATIC sumo_util.cpp sumo_network.cpp sumo_session.cpp sumo_episode.cpp)
add_library(aimppi::aimppi_sumo ALIAS aimppi_sumo)
target_include_directories(aimppi_sumo PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR})
target_include_directories(aimppi_sumo SYSTEM PRIVATE ${AIMPPI_LIBSUMO_INCLUDE_DIR})
target_link_libraries(aimppi_sumo PUBLIC aimppi_sim PRIVATE ${AIMPPI_LIBSUMO_LIBRARY})
target_compile_features(aimppi_sumo PUBLIC cxx_std_20)
aimppi_warnings(aimppi_sumo)
