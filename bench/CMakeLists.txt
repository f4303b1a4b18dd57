# Benchmarks (issue 6): Google Benchmark timings of quadbench and of its peers
# (Boost.Odeint, GSL odeiv2, SciPy) on the same closed loop, the equal-accuracy
# driver that writes results/perf.json, and the tests that need their own
# executables (allocation counting, peers).
find_package(benchmark REQUIRED)
find_package(GSL REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only: odeint

set(QUADBENCH_PYTHON "/usr/bin/python3" CACHE FILEPATH "Interpreter with NumPy/SciPy for the SciPy peer")

# ---- peers: adapters usable by the benchmarks and the tests
add_library(quadbench_peers STATIC
  peers/peer.cpp
  peers/registry.cpp
  peers/odeint_peers.cpp
  peers/gsl_peers.cpp
  peers/scipy_peer.cpp
)
target_include_directories(quadbench_peers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(quadbench_peers
  PUBLIC quadbench_core
  PRIVATE Boost::headers GSL::gsl quadbench_warnings)
target_compile_definitions(quadbench_peers PRIVATE
  QUADBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  QUADBENCH_PYTHON="${QUADBENCH_PYTHON}")

string(TOUPPER "${CMAKE_BUILD_TYPE}" _qb_build_type)
set(_qb_cxx_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_qb_build_type}}")
string(STRIP "${_qb_cxx_flags}" _qb_cxx_flags)

# ---- what the benchmark and the perf driver share (scenarios, references,
# machine description, timing helpers)
add_library(quadbench_bench_support STATIC support.cpp)
target_include_directories(quadbench_bench_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(quadbench_bench_support PUBLIC quadbench_peers benchmark::benchmark PRIVATE quadbench_warnings)
target_compile_definitions(quadbench_bench_support PRIVATE
  QUADBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  QUADBENCH_CXX_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
  QUADBENCH_CXX_FLAGS="${_qb_cxx_flags}"
  QUADBENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}")

# ---- the Google Benchmark executable
add_executable(quadbench_bench bench_main.cpp)
target_link_libraries(quadbench_bench PRIVATE quadbench_bench_support quadbench::version quadbench_warnings)

# ---- the equal-accuracy driver: results/perf.json (+ PERF.md and figures
# through bench/peers/perf_figure.py)
add_executable(quadbench_perf perf_main.cpp)
target_link_libraries(quadbench_perf PRIVATE quadbench_bench_support quadbench::version CLI11::CLI11 quadbench_warnings)
target_compile_definitions(quadbench_perf PRIVATE
  QUADBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  QUADBENCH_PYTHON="${QUADBENCH_PYTHON}")

if(QUADBENCH_BUILD_TESTS)
  # Smoke: every benchmark group once with a tiny min time, so the benchmarks
  # keep building and running (about 5 s; the SciPy peers need /usr/bin/python3
  # with scipy, otherwise they report an error and the test still passes).
  add_test(NAME bench_smoke
    COMMAND quadbench_bench --benchmark_min_time=0.01
            "--benchmark_filter=^(VectorField/|Step/rk4/|Step/cf4/|Lie/|Scenario/helix/(rk4|cf4|cvode-adams)/(dt=0.01|tol=1e-06)$|Peer/[^/]+/helix/(dt=0.01|tol=1e-06)(/|$))")
  # A Debug + ASan/UBSan benchmark iteration costs ~1,000× a Release one:
  # the smoke run took longer than 120 s there.
  if(QUADBENCH_SANITIZE)
    set_tests_properties(bench_smoke PROPERTIES TIMEOUT 900 LABELS bench)
  else()
    set_tests_properties(bench_smoke PROPERTIES TIMEOUT 120 LABELS bench)
  endif()

  find_package(GTest REQUIRED)
  include(GoogleTest)

  # A counting replacement of global operator new/delete would interfere
  # with the main test binary and with ASan: its own executable, not built
  # under the sanitizers.
  if(NOT QUADBENCH_SANITIZE)
    add_executable(quadbench_alloc_tests ${PROJECT_SOURCE_DIR}/tests/sim/alloc_test.cpp)
    target_link_libraries(quadbench_alloc_tests PRIVATE quadbench_core GTest::gtest_main quadbench_warnings)
    target_compile_definitions(quadbench_alloc_tests PRIVATE QUADBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    gtest_discover_tests(quadbench_alloc_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS alloc)
  endif()

  add_executable(quadbench_peer_tests ${PROJECT_SOURCE_DIR}/tests/bench/peers_test.cpp)
  # quadbench_bench_support: the tests run the peers with the benchmark's settings_for.
  target_link_libraries(quadbench_peer_tests PRIVATE quadbench_bench_support GTest::gtest_main quadbench_warnings)
  target_compile_definitions(quadbench_peer_tests PRIVATE QUADBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(quadbench_peer_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS peers)
endif()

# ---- a profiling harness for the field (callgrind; see the file)
add_executable(quadbench_profile_field profile_field.cpp)
target_link_libraries(quadbench_profile_field PRIVATE quadbench_bench_support quadbench_warnings)
