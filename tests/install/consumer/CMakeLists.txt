# An out-of-tree user of an installed poise: find_package(poise CONFIG) and poise::poise.
cmake_minimum_required(VERSION 3.25)
project(poise_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(poise CONFIG REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE poise::poise)
