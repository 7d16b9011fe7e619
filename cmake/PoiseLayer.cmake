# poise_layer(NAME [DEPS targets...] [TEST_DEPS targets...])
#
# Defines the library poise_<NAME> (alias poise::<NAME>) from src/<NAME>/*.cc without the
# *_test.cc files, public headers in include/poise/<NAME>/, and, when tests are on, the test
# program poise_<NAME>_tests from src/<NAME>/*_test.cc. DEPS are the layers (and external
# libraries) this layer may use: a layer links only the layers before it.
function(poise_layer NAME)
  cmake_parse_arguments(ARG "" "" "DEPS;TEST_DEPS" ${ARGN})
  file(GLOB _all CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
  set(_srcs ${_all})
  if(_tests)
    list(REMOVE_ITEM _srcs ${_tests})
  endif()
  file(GLOB _hdrs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/poise/${NAME}/*.h)
  if(_srcs)
    add_library(poise_${NAME} STATIC ${_srcs} ${_hdrs})
    set(_scope PUBLIC)
  else()
    add_library(poise_${NAME} INTERFACE)
    set(_scope INTERFACE)
  endif()
  add_library(poise::${NAME} ALIAS poise_${NAME})
  # Installed and exported as poise::<NAME> (cmake/poiseConfig.cmake.in).
  set_target_properties(poise_${NAME} PROPERTIES EXPORT_NAME ${NAME})
  install(TARGETS poise_${NAME} EXPORT poiseTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  target_include_directories(poise_${NAME} ${_scope}
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
  target_link_libraries(poise_${NAME} ${_scope} ${ARG_DEPS})
  if(POISE_BUILD_TESTS AND _tests)
    add_executable(poise_${NAME}_tests ${_tests})
    target_link_libraries(poise_${NAME}_tests PRIVATE poise_${NAME} ${ARG_TEST_DEPS}
                          GTest::gtest GTest::gtest_main)
    target_compile_definitions(poise_${NAME}_tests PRIVATE
      POISE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" POISE_BINARY_DIR="${PROJECT_BINARY_DIR}")
    gtest_discover_tests(poise_${NAME}_tests DISCOVERY_TIMEOUT 60
                         PROPERTIES LABELS ${NAME})
  endif()
endfunction()
