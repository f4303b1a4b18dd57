# libFuzzer targets for the scenario loader and the --set override parser
# (tests/fuzz/README.md).  Configured only with -DQUADBENCH_FUZZ=ON and
# clang (scripts/fuzz.sh: CC=clang-14 CXX=clang++-14, build/fuzz).
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "QUADBENCH_FUZZ needs clang (libFuzzer); configure with CXX=clang++-14")
endif()

set(QUADBENCH_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer -g)

# toml++ is compiled into the target header-only (not Debian's shared
# libtomlplusplus.so, which is built with NDEBUG and without sanitizers):
# so the fuzzer sees coverage inside toml++ and its internal assertions fire
# as crashes.  Those assertions are what become undefined behaviour in NDEBUG
# builds, so an input that trips one is an input the pre-scanner must refuse.
# The loader's own sources (the schema table, the pre-scanner, the TOML
# reader and the [benchmark]/[expect] reader are part of what is fuzzed).
add_library(quadbench_fuzz_loader STATIC
  ${PROJECT_SOURCE_DIR}/src/scenario/loader.cpp
  ${PROJECT_SOURCE_DIR}/src/scenario/prescan.cpp
  ${PROJECT_SOURCE_DIR}/src/scenario/toml_errors.cpp
  ${PROJECT_SOURCE_DIR}/src/scenario/toml_reader.cpp
  ${PROJECT_SOURCE_DIR}/src/scenario/schema.cpp
  ${PROJECT_SOURCE_DIR}/src/scenario/experiment.cpp
  # controller.type's choices and each law's keys: the control-law registry.
  ${PROJECT_SOURCE_DIR}/src/control/registry.cpp
  ${PROJECT_SOURCE_DIR}/src/control/law.cpp
  ${PROJECT_SOURCE_DIR}/src/control/controllers.cpp
  # [vehicle.rotors]: the loader builds the mixer to check its geometry.
  ${PROJECT_SOURCE_DIR}/src/control/mixer.cpp
  ${PROJECT_SOURCE_DIR}/src/reference/profile.cpp)
file(GLOB _fuzz_control_laws CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/control/laws/*.cpp)
target_sources(quadbench_fuzz_loader PRIVATE ${_fuzz_control_laws})
target_include_directories(quadbench_fuzz_loader PUBLIC ${PROJECT_SOURCE_DIR}/src)
get_target_property(_toml_inc tomlplusplus::tomlplusplus INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(quadbench_fuzz_loader PRIVATE ${_toml_inc})
target_compile_definitions(quadbench_fuzz_loader PRIVATE TOML_HEADER_ONLY=1)
target_compile_options(quadbench_fuzz_loader PRIVATE ${QUADBENCH_FUZZ_FLAGS})
target_link_libraries(quadbench_fuzz_loader PUBLIC Eigen3::Eigen PRIVATE quadbench_warnings)

foreach(target fuzz_scenario_loader fuzz_set_override)
  add_executable(${target} ${target}.cpp)
  target_compile_options(${target} PRIVATE ${QUADBENCH_FUZZ_FLAGS})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_compile_definitions(${target} PRIVATE QUADBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(${target} PRIVATE quadbench_fuzz_loader quadbench_warnings)
endforeach()
