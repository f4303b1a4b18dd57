cmake_minimum_required(VERSION 3.25)
project(quadbench VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# ccache, when the machine has it, shortens rebuilds across build trees (a
# developer convenience; CI does not install it and builds without it).
find_program(QUADBENCH_CCACHE ccache)
if(QUADBENCH_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${QUADBENCH_CCACHE})
endif()

option(QUADBENCH_BUILD_TESTS "Build the GoogleTest suite" ON)
option(QUADBENCH_BUILD_BENCH "Build the Google Benchmark executable" ON)
option(QUADBENCH_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(QUADBENCH_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only)" OFF)
# The dev-fast preset turns these off: core, CLI and unit tests only.
option(QUADBENCH_BUILD_MPI "Build quadbench_mpi when an MPI is found" ON)
option(QUADBENCH_INSTALL_TEST "Test cmake --install with examples/custom_controller" ON)
# The Python module (python/, docs/python.md): ON when Debian's pybind11 and
# /usr/bin/python3 with numpy are found.
# Debian's interpreter, not a pyenv or venv one first on PATH: numpy, pandas
# and pytest are its apt packages.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3.11 COMPONENTS Interpreter Development.Module QUIET)
if(Python_FOUND)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.10 CONFIG QUIET)
endif()
# (QUADBENCH_PYTHON, without _MODULE, is bench/'s interpreter for the SciPy
# peer and the figure scripts.)
# Not in the sanitizer build: an ASan-instrumented extension cannot be loaded
# into Debian's uninstrumented interpreter.
if(pybind11_FOUND AND NOT QUADBENCH_SANITIZE)
  option(QUADBENCH_PYTHON_MODULE "Build the quadbench Python module (python/)" ON)
else()
  option(QUADBENCH_PYTHON_MODULE "Build the quadbench Python module (python/)" OFF)
endif()

# Every dependency is a Debian 12 package (scripts/setup.sh installs them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED)
find_package(tomlplusplus 3.3 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)

# Warnings live on an interface target, not in global flags.
add_library(quadbench_warnings INTERFACE)
target_compile_options(quadbench_warnings INTERFACE -Wall -Wextra -Wpedantic)
if(QUADBENCH_SANITIZE)
  target_compile_options(quadbench_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(quadbench_warnings INTERFACE -fsanitize=address,undefined)
endif()

# The version stamp (io/version.hpp) is written at build time
# (cmake/write_version.cmake, src/CMakeLists.txt).
find_package(Git QUIET)

add_subdirectory(src)

if(QUADBENCH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# (Guarded like bench/: tests/fuzz copies a checkout without python/.)
if(QUADBENCH_PYTHON_MODULE AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python/CMakeLists.txt)
  add_subdirectory(python)
endif()
if(QUADBENCH_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(QUADBENCH_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
