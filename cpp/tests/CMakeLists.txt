# ctest suite: the core, the OpenMesh and CGAL adapters against the C ABI, and the examples.
if(BELTRAMI_SANITIZE)
    set(_san -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
endif()

function(beltrami_test name)
    cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
    add_executable(${name} ${T_SOURCES})
    target_link_libraries(${name} PRIVATE ${T_LIBS})
    # OpenMesh's VectorT leaves its default-constructed storage uninitialised on purpose, which
    # GCC reports from inside OpenMesh's property arrays.
    target_compile_options(${name} PRIVATE -Wall -Wextra -Werror -Wno-maybe-uninitialized ${_san})
    target_link_options(${name} PRIVATE ${_san})
    target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
    add_test(NAME ${name} COMMAND ${name})
endfunction()

beltrami_test(test_core SOURCES test_core.cpp LIBS beltrami::core)

add_executable(c_smoke "${BELTRAMI_REPO}/tests/c/smoke.c")
set_target_properties(c_smoke PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_link_libraries(c_smoke PRIVATE beltrami_c m)
target_include_directories(c_smoke PRIVATE "${BELTRAMI_REPO}/include")
# The C smoke program always runs under AddressSanitizer.
target_compile_options(c_smoke PRIVATE -Wall -Wextra -Werror -fsanitize=address,undefined -fno-omit-frame-pointer)
target_link_options(c_smoke PRIVATE -fsanitize=address,undefined)
add_test(NAME c_smoke COMMAND c_smoke)

if(BELTRAMI_HAVE_OPENMESH)
    beltrami_test(test_openmesh SOURCES test_openmesh.cpp LIBS beltrami::openmesh)
    beltrami_test(example_openmesh SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/../examples/openmesh_curvature.cpp" LIBS beltrami::openmesh)
    add_executable(bench_overhead "${CMAKE_CURRENT_SOURCE_DIR}/../bench/overhead.cpp")
    target_link_libraries(bench_overhead PRIVATE beltrami::openmesh)
    target_include_directories(bench_overhead PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
endif()
if(BELTRAMI_HAVE_CGAL)
    beltrami_test(test_cgal SOURCES test_cgal.cpp LIBS beltrami::cgal)
    beltrami_test(example_cgal SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/../examples/cgal_curvature.cpp" LIBS beltrami::cgal)
endif()
