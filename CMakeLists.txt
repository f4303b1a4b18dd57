cmake_minimum_required(VERSION 3.25)
project(quadbench VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Unity builds (quadbench_unity_build below): a target's files compiled a
# few at a time as one translation unit, so the headers they share (Eigen's
# expression templates, lie/so3.hpp, GoogleTest, CLI11) are parsed and
# instantiated once per batch instead of once per file (bench/README.md,
# "Build times").  OFF: one translation unit per file.
option(QUADBENCH_UNITY "Compile each target's files in unity batches" ON)

# ccache, when the machine has it, shortens rebuilds across build trees (a
# developer convenience; CI does not install it and builds without it).
find_program(QUADBENCH_CCACHE ccache)
# Precompiled headers (quadbench_precompile_headers below): Eigen,
# nlohmann/json and the standard library, parsed once per target instead of
# once per file.  A PCH belongs to one compiler and one set of flags; CMake
# builds one per target with that target's flags (-fPIC for the core when
# the Python module is on, the sanitizer flags in `dev`, clang's for the
# fuzz build).  OFF: every file parses its headers itself.
option(QUADBENCH_PCH "Precompile the external headers (Eigen, nlohmann/json, the standard library)" ON)
if(QUADBENCH_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  if(QUADBENCH_PCH)
    # ccache serves files built with a PCH only with this sloppiness
    # (ccache(1), "Precompiled headers"): it cannot see __TIME__ or a
    # #define through the PCH, and the .gch is a file newer than the
    # compilation that reads it.  ccache 4.7 takes settings from the
    # environment only, so the launcher sets it for this build's compiles.
    set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env
        CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime ${QUADBENCH_CCACHE})
  else()
    set(CMAKE_CXX_COMPILER_LAUNCHER ${QUADBENCH_CCACHE})
  endif()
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

# quadbench_precompile_headers(target [extra headers...]): the target's own
# PCH of the headers most of its files include, directly or through src/'s
# headers (measured with -H; bench/README.md, "Build times"), plus `extra`
# (CLI11 for the command line, GoogleTest for the tests).  A header with
# configuration macros a file sets first (toml++) stays out.
set(QUADBENCH_PCH_HEADERS
    <algorithm> <array> <cmath> <cstdint> <filesystem> <functional> <limits> <map> <memory>
    <optional> <sstream> <stdexcept> <string> <string_view> <utility> <vector>
    <Eigen/Core> <Eigen/Geometry> <Eigen/LU> <nlohmann/json.hpp>)
function(quadbench_precompile_headers target)
  if(NOT QUADBENCH_PCH)
    return()
  endif()
  target_precompile_headers(${target} PRIVATE ${QUADBENCH_PCH_HEADERS} ${ARGN})
  if(QUADBENCH_CCACHE AND CMAKE_CXX_COMPILER_LAUNCHER)
    # ccache(1), "Precompiled headers": GCC must name the PCH in its
    # preprocessed output for ccache to hash it; clang must not stamp it.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      target_compile_options(${target} PRIVATE -fpch-preprocess)
    elseif(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
      target_compile_options(${target} PRIVATE "SHELL:-Xclang -fno-pch-timestamp")
    endif()
  endif()
endfunction()

# quadbench_unity_build(target batch_size): the target's files joined
# batch_size at a time.  A file with SKIP_UNITY_BUILD_INCLUSION, or with
# per-file COMPILE_DEFINITIONS or COMPILE_OPTIONS, compiles on its own.  A file in a batch shares
# its anonymous namespace with the others: its file-local names must be
# unique within the target.
function(quadbench_unity_build target batch_size)
  if(NOT QUADBENCH_UNITY)
    return()
  endif()
  set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE BATCH UNITY_BUILD_BATCH_SIZE ${batch_size})
endfunction()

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
