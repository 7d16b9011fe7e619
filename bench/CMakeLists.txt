# poise_bench: one Google Benchmark program for every layer (bench/*.cc).
find_package(benchmark REQUIRED)
file(GLOB _bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(poise_bench ${_bench_srcs})
target_link_libraries(poise_bench PRIVATE poise_io benchmark::benchmark benchmark::benchmark_main)
