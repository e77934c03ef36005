# Every dependency comes from Debian's packages (scripts/setup.sh installs them).
find_package(TBB 2021 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
# Debian's xsimd package exports a target with a bare "xtl" link item: the xtl
# package must be found first so that the name resolves to its target.
find_package(xtl REQUIRED)
find_package(xsimd 8 REQUIRED)
find_path(AIMPPI_RANDOM123_INCLUDE_DIR Random123/philox.h REQUIRED)
if(AIMPPI_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(AIMPPI_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
