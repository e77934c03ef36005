# A program that uses an installed aimppi through its CMake package.
cmake_minimum_required(VERSION 3.22)
project(aimppi_consumer LANGUAGES CXX)
find_package(aimppi 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE aimppi::aimppi)
