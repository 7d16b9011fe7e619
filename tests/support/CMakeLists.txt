# Test-support systems written for the tests, independent of the stage simulator: the free
# beam (beam_system.h, header-only), the program that writes its experiment records, and the
# tests of the system itself.
add_executable(poise_make_beam_records make_beam_records.cc)
target_link_libraries(poise_make_beam_records PRIVATE poise_io)

add_executable(poise_beam_system_tests beam_system_test.cc)
target_link_libraries(poise_beam_system_tests PRIVATE poise_io GTest::gtest GTest::gtest_main)
target_compile_definitions(poise_beam_system_tests PRIVATE
  POISE_BINARY_DIR="${PROJECT_BINARY_DIR}")
gtest_discover_tests(poise_beam_system_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS support)

# The program runs and writes the four files a CLI test reads.
add_test(NAME beam_records_written
         COMMAND poise_make_beam_records ${CMAKE_CURRENT_BINARY_DIR}/beam_records --scenarios)
set_tests_properties(beam_records_written PROPERTIES LABELS support)
