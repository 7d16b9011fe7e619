find_package(CLI11 REQUIRED)
file(GLOB _cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(poise_cli ${_cli_srcs})
set_target_properties(poise_cli PROPERTIES OUTPUT_NAME poise)
target_link_libraries(poise_cli PRIVATE poise_io CLI11::CLI11)
target_compile_definitions(poise_cli PRIVATE POISE_VERSION="${PROJECT_VERSION}")
install(TARGETS poise_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Man pages (help2man, one per command) and a bash completion, generated from the binary's own
# help after it is built (scripts/make-cli-docs); installed with the binary and in the package.
find_program(POISE_HELP2MAN help2man)
if(POISE_HELP2MAN)
  set(_cli_docs ${PROJECT_BINARY_DIR}/cli-docs)
  add_custom_command(
    OUTPUT ${_cli_docs}/man1/poise.1 ${_cli_docs}/bash-completion/poise
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/make-cli-docs $<TARGET_FILE:poise_cli>
            ${_cli_docs} ${PROJECT_VERSION}
    DEPENDS poise_cli ${PROJECT_SOURCE_DIR}/scripts/make-cli-docs
    COMMENT "Generating the man pages and the bash completion of poise"
    VERBATIM)
  add_custom_target(poise_cli_docs ALL DEPENDS ${_cli_docs}/man1/poise.1 ${_cli_docs}/bash-completion/poise)
  install(DIRECTORY ${_cli_docs}/man1 DESTINATION ${CMAKE_INSTALL_MANDIR})
  install(FILES ${_cli_docs}/bash-completion/poise
          DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions)
else()
  message(STATUS "help2man not found: no man pages (scripts/install-deps installs it)")
endif()
