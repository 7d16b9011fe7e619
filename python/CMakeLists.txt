# The Python package: build/python/poise/ holds the pure-Python files and the compiled _poise
# module, so that PYTHONPATH=build/python /usr/bin/python3 -c "import poise" works.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
find_package(pybind11 CONFIG REQUIRED)
file(GLOB _bind_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
pybind11_add_module(_poise ${_bind_srcs})
target_link_libraries(_poise PRIVATE poise_io)
set(POISE_PY_DIR ${PROJECT_BINARY_DIR}/python/poise)
set_target_properties(_poise PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${POISE_PY_DIR})
file(GLOB _py_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/poise/*.py)
set(_py_out "")
foreach(f ${_py_files})
  get_filename_component(name ${f} NAME)
  add_custom_command(OUTPUT ${POISE_PY_DIR}/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy ${f} ${POISE_PY_DIR}/${name}
                     DEPENDS ${f})
  list(APPEND _py_out ${POISE_PY_DIR}/${name})
endforeach()
add_custom_target(poise_python_files ALL DEPENDS ${_py_out})
add_dependencies(_poise poise_python_files)
# Installed as P/lib/python3/dist-packages/poise (Debian's layout): importable with
# PYTHONPATH=P/lib/python3/dist-packages.
set(POISE_PY_INSTALL_DIR lib/python3/dist-packages/poise)
install(TARGETS _poise LIBRARY DESTINATION ${POISE_PY_INSTALL_DIR})
install(FILES ${_py_files} DESTINATION ${POISE_PY_INSTALL_DIR})

if(POISE_BUILD_TESTS)
  add_test(NAME python_tests
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python
           WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set(_py_env "PYTHONPATH=${PROJECT_BINARY_DIR}/python;POISE_BUILD_DIR=${PROJECT_BINARY_DIR};POISE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  if(POISE_SANITIZE)
    # The interpreter is not instrumented: the sanitizer runtimes are preloaded so that the
    # instrumented module can load; leaks of the interpreter itself are not the module's.
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                    OUTPUT_VARIABLE _asan OUTPUT_STRIP_TRAILING_WHITESPACE)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so
                    OUTPUT_VARIABLE _ubsan OUTPUT_STRIP_TRAILING_WHITESPACE)
    string(APPEND _py_env ";LD_PRELOAD=${_asan} ${_ubsan};ASAN_OPTIONS=detect_leaks=0")
  endif()
  set_tests_properties(python_tests PROPERTIES
    ENVIRONMENT "${_py_env}"
    LABELS python TIMEOUT 900
    COST 500)  # the longest test (544 s under the sanitizers): started first by a parallel ctest
endif()
