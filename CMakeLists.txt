cmake_minimum_required(VERSION 3.25)
project(poise VERSION 0.1.0 DESCRIPTION "Point-of-interest state estimation for flexible motion systems"
        LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

set(POISE_TOP_LEVEL OFF)
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(POISE_TOP_LEVEL ON)
endif()
option(POISE_BUILD_TESTS "Build the tests" ${POISE_TOP_LEVEL})
option(POISE_BUILD_BENCH "Build the benchmarks" ${POISE_TOP_LEVEL})
option(POISE_BUILD_PYTHON "Build the Python module" ${POISE_TOP_LEVEL})
option(POISE_BUILD_OCTAVE
       "Build the Octave package and the MEX file (needs mkoctfile: POISE_DEPS=octave; docs/octave.md)"
       OFF)
option(POISE_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(POISE_NATIVE "Optimize for the build machine (-march=native)" ON)
option(POISE_NO_CUSTOM_KERNELS
       "Step the observer with the portable reference kernels only (src/observer/internal)" OFF)
option(POISE_FUZZ "Build the libFuzzer targets of fuzz/ (clang; the preset 'fuzz')" OFF)
option(POISE_UNITY_BUILD
       "Compile each target's sources as a few combined translation units (docs/benchmarks.md)" ON)

# A unity build parses the Eigen, CLI11 and toml++ headers once per batch of sources instead of
# once per file, and emits their shared template code once: it cuts the build's CPU time by more
# than half (docs/benchmarks.md, "Build time"). A file's internal names must therefore be unique
# within its target. The observer's step kernels are compiled on their own (src/observer).
set(CMAKE_UNITY_BUILD ${POISE_UNITY_BUILD})

if(POISE_NATIVE)
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-march=native>)
endif()
if(POISE_SANITIZE)
  # Every finding stops the program: UBSan does not recover, so a test fails on it. UBSan's
  # alignment, null, pointer-overflow and vptr checks are left out: on Eigen's code they double
  # the build time (docs/hardening.md), and ASan stops null and out-of-bounds accesses itself.
  set(_ubsan_off -fno-sanitize=alignment,null,pointer-overflow,vptr)
  add_compile_options(-fsanitize=address,undefined ${_ubsan_off} -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined ${_ubsan_off})
endif()
if(POISE_FUZZ)
  # ASan (crashes, overflows, leaks) and libFuzzer's coverage; UBSan is make sanitize's.
  add_compile_options(-fsanitize=fuzzer-no-link,address -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address)
endif()
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wall> $<$<COMPILE_LANGUAGE:CXX>:-Wextra>)
# GCC 12 reports false positives inside its own AVX-512 intrinsics when inlining Eigen, and in
# std::string's operator+ on a literal once inlined (-Wrestrict, GCC bug 105651).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wno-maybe-uninitialized>
                      $<$<COMPILE_LANGUAGE:CXX>:-Wno-restrict>)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
set(BLA_VENDOR OpenBLAS)
find_package(LAPACK REQUIRED)
# Boost.Random (header-only): the simulator's normal draws.
find_package(Boost 1.74 REQUIRED)

if(NOT DEFINED CMAKE_INSTALL_LIBDIR)
  set(CMAKE_INSTALL_LIBDIR lib)  # not Debian's multiarch folder: poise.pc finds its prefix from lib/pkgconfig
endif()
include(GNUInstallDirs)
include(cmake/PoiseLayer.cmake)

if(POISE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests/support)  # the beam test system (uses poise_io, defined below)
endif()

# Layers, in the order the data flows; each links only the layers before it.
add_subdirectory(src/core)
add_subdirectory(src/linalg)
add_subdirectory(src/stage)
add_subdirectory(src/ident)
add_subdirectory(src/lab)
add_subdirectory(src/observer)
add_subdirectory(src/validate)
add_subdirectory(src/control)
add_subdirectory(src/pipeline)
add_subdirectory(src/io)
add_subdirectory(src/cli)

# The HTML report's front end (npm) and its browser test.
if(EXISTS ${PROJECT_SOURCE_DIR}/report/CMakeLists.txt)
  add_subdirectory(report)
endif()

# poise::poise: every layer (poise_io links them all), for find_package(poise) users.
add_library(poise INTERFACE)
add_library(poise::poise ALIAS poise)
target_link_libraries(poise INTERFACE poise_io)
install(TARGETS poise EXPORT poiseTargets)
include(cmake/PoiseInstall.cmake)

if(POISE_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(POISE_BUILD_OCTAVE)
  add_subdirectory(octave)
endif()

# API documentation (`make docs`): Doxygen HTML of the public headers with docs/*.md as pages,
# into build/docs/html; any warning (an undocumented public symbol) fails it (docs/Doxyfile).
find_program(POISE_DOXYGEN doxygen)
if(POISE_DOXYGEN)
  add_custom_target(docs
    COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/docs
    COMMAND sh -c "{ cat docs/Doxyfile; echo 'OUTPUT_DIRECTORY = ${PROJECT_BINARY_DIR}/docs'; } | ${POISE_DOXYGEN} -"
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    COMMENT "Doxygen: the API documentation into ${PROJECT_BINARY_DIR}/docs/html"
    VERBATIM)
endif()
if(POISE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(POISE_FUZZ)
  add_subdirectory(fuzz)
endif()
if(POISE_BUILD_TESTS)
  # The layer rule from the includes and the CMake files (README "Layout").
  add_test(NAME layers COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/layers_test.py
                               ${PROJECT_SOURCE_DIR})
  set_tests_properties(layers PROPERTIES LABELS layers)
endif()
if(POISE_BUILD_TESTS AND NOT POISE_SANITIZE)
  # The demo's figures quoted in docs/method.md §6 against a fresh full demo (what make demo
  # runs: 4 s on the CI machine, 24 s on a loaded 2-core one), within their rounding
  # (scripts/doc-figures.py). Not in the sanitizer build: the figures are the release build's.
  add_test(NAME doc_figures
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/doc_figures_test.py
                   --poise $<TARGET_FILE:poise_cli> --source ${PROJECT_SOURCE_DIR}
                   --out ${PROJECT_BINARY_DIR}/doc-figures)
  set_tests_properties(doc_figures PROPERTIES LABELS docs TIMEOUT 300 COST 30)
endif()
if(POISE_BUILD_TESTS AND POISE_BUILD_PYTHON AND NOT POISE_SANITIZE)
  # (Not in the sanitizer build, whose libraries need the sanitizer runtimes in every consumer.)
  # Installs the build into a scratch prefix and builds and runs an out-of-tree consumer
  # against it, in C++ (find_package(poise CONFIG), pkg-config) and in Python.
  add_test(NAME install_consumer
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/install/install_test.py
                   --build ${PROJECT_BINARY_DIR} --source ${PROJECT_SOURCE_DIR}
                   --out ${PROJECT_BINARY_DIR}/install-test)
  set_tests_properties(install_consumer PROPERTIES LABELS install TIMEOUT 600)
endif()
