# beltrami C++ shim: builds the Rust library with cargo, wraps its C ABI in header-only C++17
# targets, runs the tests with ctest and installs a CMake package.
#
#   beltrami::core      RAII handles over include/beltrami.h (MIT OR Apache-2.0)
#   beltrami::openmesh  OpenMesh property adapter (OpenMesh is BSD-3)
#   beltrami::cgal      CGAL-style free functions (CGAL's mesh packages are GPL: a program linking
#                       this target is bound by CGAL's licence; it is kept separate for that reason)
cmake_minimum_required(VERSION 3.16)

get_filename_component(BELTRAMI_REPO "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
file(STRINGS "${BELTRAMI_REPO}/Cargo.toml" _version_line REGEX "^version = \"[0-9.]+\"" LIMIT_COUNT 1)
string(REGEX REPLACE "^version = \"([0-9.]+)\"" "\\1" BELTRAMI_VERSION "${_version_line}")
project(beltrami VERSION ${BELTRAMI_VERSION} LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

option(BELTRAMI_BUILD_TESTS "Build the C++ tests, examples and benchmark" ON)
option(BELTRAMI_SANITIZE "Build tests with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
set(BELTRAMI_CARGO_TARGET_DIR "${BELTRAMI_REPO}/target" CACHE PATH "cargo's target directory")
set(BELTRAMI_CARGO_FLAGS "" CACHE STRING "extra flags for cargo build (e.g. --no-default-features)")

# --- the Rust library -------------------------------------------------------------------------
find_program(CARGO cargo HINTS "$ENV{HOME}/.cargo/bin" REQUIRED)
set(BELTRAMI_RUST_LIB "${BELTRAMI_CARGO_TARGET_DIR}/release/${CMAKE_SHARED_LIBRARY_PREFIX}beltrami${CMAKE_SHARED_LIBRARY_SUFFIX}")
separate_arguments(_cargo_flags UNIX_COMMAND "${BELTRAMI_CARGO_FLAGS}")
# Always run cargo: it knows when the library is up to date.
add_custom_target(beltrami_cargo ALL
    COMMAND ${CMAKE_COMMAND} -E env CARGO_TARGET_DIR=${BELTRAMI_CARGO_TARGET_DIR}
            ${CARGO} build --release -p beltrami-ffi ${_cargo_flags}
    WORKING_DIRECTORY "${BELTRAMI_REPO}"
    BYPRODUCTS "${BELTRAMI_RUST_LIB}"
    COMMENT "cargo build --release -p beltrami-ffi"
    USES_TERMINAL VERBATIM)

add_library(beltrami_c SHARED IMPORTED GLOBAL)
# The cdylib has no SONAME: link it by name (-lbeltrami), not by its build path.
set_target_properties(beltrami_c PROPERTIES
    IMPORTED_LOCATION "${BELTRAMI_RUST_LIB}"
    IMPORTED_NO_SONAME TRUE)
add_dependencies(beltrami_c beltrami_cargo)

add_library(beltrami_core INTERFACE)
add_library(beltrami::core ALIAS beltrami_core)
target_include_directories(beltrami_core INTERFACE
    "$<BUILD_INTERFACE:${BELTRAMI_REPO}/include>"
    "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>")
target_link_libraries(beltrami_core INTERFACE beltrami_c)
target_compile_features(beltrami_core INTERFACE cxx_std_17)

# OpenMesh ships no version file, so find_package(OpenMesh 9.0) fails; ask without a version.
find_package(OpenMesh QUIET)
if(OpenMesh_FOUND OR TARGET OpenMeshCore)
    add_library(beltrami_openmesh INTERFACE)
    add_library(beltrami::openmesh ALIAS beltrami_openmesh)
    target_link_libraries(beltrami_openmesh INTERFACE beltrami_core OpenMeshCore)
    # OpenMesh's headers need M_PI and friends.
    target_compile_definitions(beltrami_openmesh INTERFACE _USE_MATH_DEFINES)
    set(BELTRAMI_HAVE_OPENMESH ON)
else()
    message(STATUS "OpenMesh not found: beltrami::openmesh is not built")
endif()

find_package(CGAL QUIET)
if(CGAL_FOUND)
    add_library(beltrami_cgal INTERFACE)
    add_library(beltrami::cgal ALIAS beltrami_cgal)
    target_link_libraries(beltrami_cgal INTERFACE beltrami_core CGAL::CGAL)
    set(BELTRAMI_HAVE_CGAL ON)
else()
    message(STATUS "CGAL not found: beltrami::cgal is not built")
endif()

# --- install: library, headers, and a package config -------------------------------------------
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(FILES "${BELTRAMI_RUST_LIB}" DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES "${BELTRAMI_REPO}/include/beltrami.h" DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/beltrami DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(BELTRAMI_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/beltrami")
configure_package_config_file(cmake/beltramiConfig.cmake.in
    "${CMAKE_CURRENT_BINARY_DIR}/beltramiConfig.cmake"
    INSTALL_DESTINATION "${BELTRAMI_CMAKE_DIR}"
    PATH_VARS CMAKE_INSTALL_LIBDIR CMAKE_INSTALL_INCLUDEDIR)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/beltramiConfigVersion.cmake"
    COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/beltramiConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/beltramiConfigVersion.cmake"
        DESTINATION "${BELTRAMI_CMAKE_DIR}")

# --- tests -----------------------------------------------------------------------------------
if(BELTRAMI_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
endif()
