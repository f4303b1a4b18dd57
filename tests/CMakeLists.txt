find_package(GTest REQUIRED)
include(GoogleTest)

# The tests mirror src/: tests/<folder>/test_*.cpp tests src/<folder>/ (plus
# tests/bench/ for bench/'s peers); every one joins one GoogleTest
# executable, and ctest sees each TEST.  Shared helpers (test_support.hpp,
# fixtures.hpp) stay at the top.  The files compile in unity batches
# (QUADBENCH_UNITY): each file keeps its helpers and tests in a namespace
# named after it (test_sweep, quadbench::test_motors, ...), so a batch can
# hold two files that both define kBase or run().
file(GLOB QUADBENCH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
add_executable(quadbench_tests ${QUADBENCH_TEST_SOURCES} build_paths.cpp)
target_include_directories(quadbench_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(quadbench_tests PRIVATE quadbench_studies quadbench_core GTest::gtest_main quadbench_warnings)
quadbench_unity_build(quadbench_tests 12)
# GCC 12 at -O3 reports -Warray-bounds, -Wstringop-overflow, -overread and
# -Wrestrict inside libstdc++'s std::string once it is inlined into a large
# unity batch (vector<string>::push_back of a literal, "a" + std::string:
# GCC bugs 105329 and 105651, fixed in GCC 13).  Off for the tests only, where
# the dev preset's AddressSanitizer checks the same accesses at run time.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(quadbench_tests PRIVATE -Wno-array-bounds -Wno-stringop-overflow -Wno-stringop-overread
                                                 -Wno-restrict)
endif()
# The checkout's paths reach one file only (build_paths.hpp says why); every
# file sees the header, through the PCH when there is one (a PCH must be the
# first file included, so it carries the header rather than follow it).
if(QUADBENCH_PCH)
  quadbench_precompile_headers(quadbench_tests <gtest/gtest.h> ${CMAKE_CURRENT_SOURCE_DIR}/build_paths.hpp)
else()
  target_compile_options(quadbench_tests PRIVATE "SHELL:-include ${CMAKE_CURRENT_SOURCE_DIR}/build_paths.hpp")
endif()
set_source_files_properties(build_paths.cpp PROPERTIES COMPILE_DEFINITIONS
  "QB_SOURCE_DIR_VALUE=\"${PROJECT_SOURCE_DIR}\";QB_BINARY_VALUE=\"$<TARGET_FILE:quadbench>\"")
target_compile_definitions(quadbench_tests PRIVATE
  # Tests that wait on a running process scale their patience in the
  # Debug + ASan/UBSan build (tests/app/test_run_outputs.cpp).
  $<$<BOOL:${QUADBENCH_SANITIZE}>:QUADBENCH_SANITIZED_BUILD=1>)
# The tests run quadbench, so their link waits for it (LINK_DEPENDS); their
# files compile beside the library's instead of after it.
set_property(TARGET quadbench_tests APPEND PROPERTY LINK_DEPENDS $<TARGET_FILE:quadbench>)
gtest_discover_tests(quadbench_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)

# A 2-rank MPI sweep writes the same sweep.csv as the thread pool (docs/model.md §14).
# Open MPI refuses to run as root without the two variables (CI runs as root).
if(TARGET quadbench_mpi)
  # the test must not run a stale binary
  set_property(TARGET quadbench_tests APPEND PROPERTY LINK_DEPENDS $<TARGET_FILE:quadbench_mpi>)
  add_test(NAME SweepMpi.TwoRanksMatchThreads
           COMMAND ${CMAKE_COMMAND} -DQUADBENCH=$<TARGET_FILE:quadbench> -DQUADBENCH_MPI=$<TARGET_FILE:quadbench_mpi>
                   -DMPIEXEC=${MPIEXEC_EXECUTABLE}
                   -DSWEEP=${CMAKE_CURRENT_SOURCE_DIR}/sweep/coarse_certify.toml
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/sweep_mpi -P ${CMAKE_CURRENT_SOURCE_DIR}/sweep/sweep_mpi_test.cmake)
  set(mpi_test_environment "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
  if(QUADBENCH_SANITIZE)
    # LeakSanitizer reports Open MPI's own allocations at MPI_Init/Finalize
    # (libopen-pal, libmpi and the MCA components it loads and unloads; no
    # frame of quadbench in any of them, measured).  Leak checking is off
    # for this test only; ASan and UBSan stay on, and the sweep code it runs
    # is leak-checked in-process by the Sweep* tests.
    list(APPEND mpi_test_environment "LSAN_OPTIONS=detect_leaks=0")
  endif()
  set_tests_properties(SweepMpi.TwoRanksMatchThreads PROPERTIES TIMEOUT 300 ENVIRONMENT "${mpi_test_environment}")
endif()

# quadbench as a library (issue 10 item 6): `cmake --install` of this build
# into a prefix under the build tree, then examples/custom_controller
# configured, built and run against that prefix alone.
# The example gets plain ccache as its launcher: this build's may be the
# list `cmake -E env CCACHE_SLOPPINESS=… ccache` (for the precompiled
# headers), which does not pass through one -D argument.
if(QUADBENCH_INSTALL_TEST)
add_test(NAME Install.CustomControllerExample
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DEXAMPLE_DIR=${PROJECT_SOURCE_DIR}/examples/custom_controller
                 -DSCENARIO=${PROJECT_SOURCE_DIR}/scenarios/helix.toml -DOUT=${CMAKE_CURRENT_BINARY_DIR}/install_example
                 -DCXX=${CMAKE_CXX_COMPILER} -DLAUNCHER=${QUADBENCH_CCACHE}
                 "-DCXX_FLAGS=$<$<BOOL:${QUADBENCH_SANITIZE}>:-fsanitize=address,undefined>"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install/install_example_test.cmake)
set_tests_properties(Install.CustomControllerExample PROPERTIES TIMEOUT 600)
endif()

# scripts/fuzz.sh in a checkout that was never built (issue 27).
add_test(NAME Fuzz.ScriptConfiguresInAFreshCheckout
         COMMAND ${CMAKE_COMMAND} -DSOURCE=${PROJECT_SOURCE_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/fuzz_fresh
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fresh_clone_test.cmake)
set_tests_properties(Fuzz.ScriptConfiguresInAFreshCheckout PROPERTIES TIMEOUT 300 SKIP_REGULAR_EXPRESSION "fuzz-skip:")
