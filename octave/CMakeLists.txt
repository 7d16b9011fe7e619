# The Octave package and the MEX sources (docs/octave.md), on top of every layer like python/.
#
#   poise_octave          the functions on API-neutral values (src/value.h, functions.cc,
#                         convert.cc), a static library linking poise_io; shared by both gateways
#   poise_gateway_oct     build/octave/oct/poise_gateway.oct: oct_gateway.cc, compiled by mkoctfile
#   poise_gateway_mex     build/octave/mex/poise_gateway.mex: mex_gateway.cc on the R2018a
#                         interleaved-complex API, compiled by `mkoctfile --mex`
#   poise_octave_package  build/octave/poise-<version>.tar.gz for `pkg install`
#
# mkoctfile compiles the two gateway files (they see only Octave's or MATLAB's headers and
# value.h); CMake links them with poise_octave and the static layers (built with -fPIC,
# CMAKE_POSITION_INDEPENDENT_CODE) into the shared objects, with mkoctfile's -Wl,-Bsymbolic.
find_program(POISE_MKOCTFILE mkoctfile REQUIRED)
find_program(POISE_OCTAVE NAMES octave-cli octave REQUIRED)

file(GLOB _core_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/value.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/src/convert.cc ${CMAKE_CURRENT_SOURCE_DIR}/src/functions.cc)
add_library(poise_octave STATIC ${_core_srcs})
target_link_libraries(poise_octave PUBLIC poise_io)
target_include_directories(poise_octave PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)

set(POISE_OCTAVE_DIR ${PROJECT_BINARY_DIR}/octave)

# One gateway: KIND oct or mex; the object from mkoctfile, the module linked by CMake.
function(poise_octave_gateway KIND)
  set(_src ${CMAKE_CURRENT_SOURCE_DIR}/src/${KIND}_gateway.cc)
  set(_obj ${POISE_OCTAVE_DIR}/obj/${KIND}_gateway.o)
  set(_flags)
  if(KIND STREQUAL "mex")
    # mkoctfile's -R2018a adds a second source for the symbol that marks the API; with -c on
    # one file the gateway defines it itself (POISE_MEX_FOR_OCTAVE, mex_gateway.cc).
    set(_flags --mex -DMX_HAS_INTERLEAVED_COMPLEX=1 -DPOISE_MEX_FOR_OCTAVE=1)
  endif()
  add_custom_command(
    OUTPUT ${_obj}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${POISE_OCTAVE_DIR}/obj
    COMMAND ${POISE_MKOCTFILE} ${_flags} -c ${_src} -I${CMAKE_CURRENT_SOURCE_DIR}/src -o ${_obj}
    DEPENDS ${_src} ${CMAKE_CURRENT_SOURCE_DIR}/src/value.h
    COMMENT "mkoctfile -c ${KIND}_gateway.cc (${KIND})"
    VERBATIM)
  set_source_files_properties(${_obj} PROPERTIES EXTERNAL_OBJECT TRUE GENERATED TRUE)
  add_library(poise_gateway_${KIND} MODULE ${_obj})
  target_link_libraries(poise_gateway_${KIND} PRIVATE poise_octave)
  target_link_options(poise_gateway_${KIND} PRIVATE -Wl,-Bsymbolic)
  set_target_properties(poise_gateway_${KIND} PROPERTIES
    OUTPUT_NAME poise_gateway PREFIX "" SUFFIX ".${KIND}" LINKER_LANGUAGE CXX
    LIBRARY_OUTPUT_DIRECTORY ${POISE_OCTAVE_DIR}/${KIND})
endfunction()
poise_octave_gateway(oct)
poise_octave_gateway(mex)

# The package: DESCRIPTION, INDEX, COPYING, inst/ (the .m functions with their help and the
# oct-file), tarred as pkg install expects (one top-level folder).
set(_pkg ${POISE_OCTAVE_DIR}/pkg/poise)
set(POISE_OCTAVE_TARBALL ${POISE_OCTAVE_DIR}/poise-${PROJECT_VERSION}.tar.gz)
string(TIMESTAMP _date "%Y-%m-%d" UTC)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/DESCRIPTION.in ${POISE_OCTAVE_DIR}/DESCRIPTION @ONLY)
file(GLOB_RECURSE _m_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/inst/*.m)
add_custom_command(
  OUTPUT ${POISE_OCTAVE_TARBALL}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${POISE_OCTAVE_DIR}/pkg
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_pkg}
  COMMAND ${CMAKE_COMMAND} -E copy ${POISE_OCTAVE_DIR}/DESCRIPTION ${_pkg}/DESCRIPTION
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/INDEX ${_pkg}/INDEX
  COMMAND ${CMAKE_COMMAND} -E copy ${PROJECT_SOURCE_DIR}/LICENSE ${_pkg}/COPYING
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/inst ${_pkg}/inst
  COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:poise_gateway_oct> ${_pkg}/inst/
  COMMAND ${CMAKE_COMMAND} -E chdir ${POISE_OCTAVE_DIR}/pkg
          ${CMAKE_COMMAND} -E tar czf ${POISE_OCTAVE_TARBALL} poise
  DEPENDS poise_gateway_oct ${_m_files} ${POISE_OCTAVE_DIR}/DESCRIPTION
          ${CMAKE_CURRENT_SOURCE_DIR}/INDEX ${PROJECT_SOURCE_DIR}/LICENSE
  COMMENT "Octave package ${POISE_OCTAVE_TARBALL}"
  VERBATIM)
add_custom_target(poise_octave_package ALL DEPENDS ${POISE_OCTAVE_TARBALL})

if(POISE_BUILD_TESTS)
  # Every function against the CLI on the same records, the error identifiers, and the round
  # trip poise_fit → lsim; through the installed package (oct-file), then through the MEX file.
  add_test(NAME octave_tests
           COMMAND ${POISE_OCTAVE} --no-gui --norc --no-history --quiet
                   ${PROJECT_SOURCE_DIR}/tests/octave/run_tests.m
                   ${POISE_OCTAVE_TARBALL} ${POISE_OCTAVE_DIR}/mex
                   ${PROJECT_BINARY_DIR}/bin/poise ${PROJECT_BINARY_DIR}/octave-test)
  set_tests_properties(octave_tests PROPERTIES LABELS octave TIMEOUT 900)
endif()
