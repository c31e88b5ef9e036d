# A project outside the source tree that finds an installed beltrami and links every target.
cmake_minimum_required(VERSION 3.16)
project(beltrami_consumer LANGUAGES C CXX)
find_package(beltrami REQUIRED COMPONENTS core openmesh cgal)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE beltrami::openmesh beltrami::cgal)
