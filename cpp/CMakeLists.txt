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
set(BELTRAMI_LIB_NAME "${CMAKE_SHARED_LIBRARY_PREFIX}beltrami${CMAKE_SHARED_LIBRARY_SUFFIX}")
set(BELTRAMI_RUST_DIR "${BELTRAMI_CARGO_TARGET_DIR}/release")
set(BELTRAMI_RUST_LIB "${BELTRAMI_RUST_DIR}/${BELTRAMI_LIB_NAME}")
# The SONAME crates/beltrami-ffi/build.rs gives the library on ELF platforms (as cargo-c does):
# MAJOR.MINOR while the major version is 0, MAJOR after.
if(UNIX AND NOT APPLE)
    if(PROJECT_VERSION_MAJOR EQUAL 0)
        set(BELTRAMI_SOVERSION "${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}")
    else()
        set(BELTRAMI_SOVERSION "${PROJECT_VERSION_MAJOR}")
    endif()
    set(BELTRAMI_SONAME "${BELTRAMI_LIB_NAME}.${BELTRAMI_SOVERSION}")
    # Programs record the SONAME, so the loader looks for that name beside the library.
    set(_soname_link COMMAND ${CMAKE_COMMAND} -E create_symlink ${BELTRAMI_LIB_NAME}
                             "${BELTRAMI_RUST_DIR}/${BELTRAMI_SONAME}")
else()
    set(BELTRAMI_SONAME "")
    set(_soname_link "")
endif()
separate_arguments(_cargo_flags UNIX_COMMAND "${BELTRAMI_CARGO_FLAGS}")
# Always run cargo: it knows when the library is up to date.
add_custom_target(beltrami_cargo ALL
    COMMAND ${CMAKE_COMMAND} -E env CARGO_TARGET_DIR=${BELTRAMI_CARGO_TARGET_DIR}
            ${CARGO} build --release -p beltrami-ffi ${_cargo_flags}
    ${_soname_link}
    WORKING_DIRECTORY "${BELTRAMI_REPO}"
    BYPRODUCTS "${BELTRAMI_RUST_LIB}"
    COMMENT "cargo build --release -p beltrami-ffi"
    USES_TERMINAL VERBATIM)

add_library(beltrami_c SHARED IMPORTED GLOBAL)
set_target_properties(beltrami_c PROPERTIES IMPORTED_LOCATION "${BELTRAMI_RUST_LIB}")
if(BELTRAMI_SONAME)
    set_target_properties(beltrami_c PROPERTIES IMPORTED_SONAME "${BELTRAMI_SONAME}")
else()
    set_target_properties(beltrami_c PROPERTIES IMPORTED_NO_SONAME TRUE)
endif()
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

# --- install: library, headers, a package config and a pkg-config file -------------------------
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
if(BELTRAMI_SONAME)
    # libbeltrami.so -> libbeltrami.so.MAJOR.MINOR (the SONAME) -> libbeltrami.so.X.Y.Z (the file).
    set(BELTRAMI_REAL_NAME "${BELTRAMI_LIB_NAME}.${PROJECT_VERSION}")
    set(_links "${CMAKE_CURRENT_BINARY_DIR}/install-links")
    file(MAKE_DIRECTORY "${_links}")
    file(CREATE_LINK "${BELTRAMI_REAL_NAME}" "${_links}/${BELTRAMI_SONAME}" SYMBOLIC)
    file(CREATE_LINK "${BELTRAMI_SONAME}" "${_links}/${BELTRAMI_LIB_NAME}" SYMBOLIC)
    install(FILES "${BELTRAMI_RUST_LIB}" DESTINATION ${CMAKE_INSTALL_LIBDIR}
            RENAME "${BELTRAMI_REAL_NAME}"
            PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                        WORLD_READ WORLD_EXECUTE)
    install(FILES "${_links}/${BELTRAMI_SONAME}" "${_links}/${BELTRAMI_LIB_NAME}"
            DESTINATION ${CMAKE_INSTALL_LIBDIR})
else()
    install(FILES "${BELTRAMI_RUST_LIB}" DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()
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
# beltrami.pc is written at install time, when the prefix (`cmake --install --prefix`) is known.
install(CODE "
    set(BELTRAMI_PC_PREFIX \"\${CMAKE_INSTALL_PREFIX}\")
    set(BELTRAMI_PC_LIBDIR \"${CMAKE_INSTALL_LIBDIR}\")
    set(BELTRAMI_PC_INCLUDEDIR \"${CMAKE_INSTALL_INCLUDEDIR}\")
    set(BELTRAMI_PC_VERSION \"${PROJECT_VERSION}\")
    set(_pc \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/pkgconfig/beltrami.pc\")
    message(STATUS \"Installing: \${_pc}\")
    configure_file(\"${CMAKE_CURRENT_SOURCE_DIR}/cmake/beltrami.pc.in\" \"\${_pc}\" @ONLY)
")

# --- tests -----------------------------------------------------------------------------------
if(BELTRAMI_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
endif()
