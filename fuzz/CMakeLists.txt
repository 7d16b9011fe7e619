# Fuzz targets (make fuzz, preset "fuzz": clang with libFuzzer, ASan and UBSan): one program
# fuzz_<reader> per reader of outside data (readers.h), and fuzz_make_seeds, which writes the seed
# corpus with the project's own writers. docs/hardening.md.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "POISE_FUZZ needs clang (libFuzzer): configure with the preset 'fuzz'")
endif()
set(POISE_FUZZ_READERS mat_record csv_record config model_json model_mat frf_json frf_mat frf_uff
    observer_json observer_mat excitation_json position_model_json position_model_mat
    scheduled_observer_json scheduled_observer_mat)
foreach(reader ${POISE_FUZZ_READERS})
  add_executable(fuzz_${reader} fuzz_reader.cc)
  target_compile_definitions(fuzz_${reader} PRIVATE POISE_FUZZ_READER="${reader}")
  target_link_libraries(fuzz_${reader} PRIVATE poise_io)
  target_link_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer)
endforeach()
add_executable(fuzz_make_seeds make_seeds.cc)
target_link_libraries(fuzz_make_seeds PRIVATE poise_io)
