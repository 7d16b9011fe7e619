# The HTML report's front end: plotly.js from npm (package-lock.json pins it) and the page
# template are turned into a C++ source at build time and linked into poise_io, so the poise
# binary writes self-contained reports without any files at run time. See docs/report.md.
find_program(POISE_NPM npm REQUIRED)
find_program(POISE_NODE NAMES node nodejs REQUIRED)

set(_npm_dir ${CMAKE_CURRENT_BINARY_DIR}/npm)
set(_plotly ${_npm_dir}/node_modules/plotly.js-basic-dist-min/plotly-basic.min.js)
set(_assets ${CMAKE_CURRENT_BINARY_DIR}/report_assets.cc)

# npm ci installs exactly what package-lock.json lists, into the build tree only.
add_custom_command(
  OUTPUT ${_plotly}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_npm_dir}
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${_npm_dir}
  COMMAND ${POISE_NPM} ci --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${_plotly}
  WORKING_DIRECTORY ${_npm_dir}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "Installing plotly.js for the HTML report (npm ci)"
  VERBATIM)

add_custom_command(
  OUTPUT ${_assets}
  COMMAND ${POISE_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/embed.mjs
          ${CMAKE_CURRENT_SOURCE_DIR}/template.html ${CMAKE_CURRENT_SOURCE_DIR}/report.js
          ${_plotly} ${_assets}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/embed.mjs ${CMAKE_CURRENT_SOURCE_DIR}/template.html
          ${CMAKE_CURRENT_SOURCE_DIR}/report.js ${_plotly}
  COMMENT "Embedding the HTML report template and plotly.js"
  VERBATIM)

add_library(poise_report_assets STATIC ${_assets})
set_target_properties(poise_report_assets PROPERTIES EXPORT_NAME report_assets)
install(TARGETS poise_report_assets EXPORT poiseTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
target_link_libraries(poise_io PUBLIC poise_report_assets)

# The browser test: headless chromium renders a report of the sample data and checks that every
# plot drew and no script error occurred; the screenshot stays in report-test/ of the build dir.
if(POISE_BUILD_TESTS)
  find_program(POISE_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(NOT POISE_PYTHON3)
    set(POISE_PYTHON3 /usr/bin/python3)
  endif()
  add_test(NAME report_browser
           COMMAND ${POISE_PYTHON3} ${PROJECT_SOURCE_DIR}/tests/report/browser_test.py
                   --poise $<TARGET_FILE:poise_cli> --out ${PROJECT_BINARY_DIR}/report-test)
  # 88 s in the release build, 195 s under the sanitizers (docs/hardening.md, "CI's budget").
  set_tests_properties(report_browser PROPERTIES LABELS report SKIP_RETURN_CODE 77 TIMEOUT 600
                                                 COST 200)
  add_test(NAME report_cli_errors
           COMMAND ${POISE_PYTHON3} ${PROJECT_SOURCE_DIR}/tests/report/cli_test.py
                   --poise $<TARGET_FILE:poise_cli> --out ${PROJECT_BINARY_DIR}/report-test/cli)
  set_tests_properties(report_cli_errors PROPERTIES LABELS report TIMEOUT 120)
endif()

# The measured-data workflow through the command line (records → FRF → fits → observers →
# validation, report and exports) with the bad-input cases of those commands, the documentation's
# examples run as written (README.md and docs/cli.md, ```sh blocks), and mistyped commands and
# options refused by name (usage), input paths that are directories or unreadable (paths); real
# records and FRFs measured elsewhere (frfio: one period, accelerometers, records without a
# period, UFF 58, external MAT FRFs and their bad files).
if(POISE_BUILD_TESTS)
  foreach(_t IN ITEMS workflow readme usage docs paths frfio realdata moving)
    add_test(NAME cli_${_t}
             COMMAND ${POISE_PYTHON3} ${PROJECT_SOURCE_DIR}/tests/cli/${_t}_test.py
                     --poise $<TARGET_FILE:poise_cli> --source ${PROJECT_SOURCE_DIR}
                     --out ${PROJECT_BINARY_DIR}/cli-test/${_t})
    set_tests_properties(cli_${_t} PROPERTIES LABELS cli TIMEOUT 600)
  endforeach()
  # The end-to-end runs first, so that a parallel ctest does not end on them alone.
  set_tests_properties(cli_readme PROPERTIES COST 350)
  set_tests_properties(cli_workflow PROPERTIES COST 60)
endif()
