# An out-of-tree project using an installed quadbench (docs/library.md,
# "The example"):
#   cmake -S examples/custom_controller -B build/example -DCMAKE_PREFIX_PATH=<quadbench prefix>
#   cmake --build build/example && build/example/custom_controller scenarios/helix.toml
cmake_minimum_required(VERSION 3.25)
project(custom_controller LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(quadbench 0.1 REQUIRED)

add_executable(custom_controller main.cpp)
target_link_libraries(custom_controller PRIVATE quadbench::core)
target_compile_options(custom_controller PRIVATE -Wall -Wextra -Wpedantic)
