#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz, clang-14, -fsanitize=fuzzer,
# address,undefined) in build/fuzz and runs each for SECONDS (default 60).
#   bash scripts/fuzz.sh [SECONDS]   fuzz; exit 1 if any target crashed
#   bash scripts/fuzz.sh --check     exit 0 if clang-14 + libFuzzer work, else say why
#   bash scripts/fuzz.sh --configure-only   configure the fuzz build and stop (the test
#                                    tests/fuzz/fresh_clone_test.cmake uses it)
# QUADBENCH_FUZZ_BUILD: the build folder (default build/fuzz); created with
# its parents, so a fresh clone without build/ works.
# Seeds: scenarios/*.toml (loader), tests/fuzz/corpus_set/* (--set); the
# growing corpora live in build/fuzz/corpus/<target>.  A crash input is
# copied to tests/fuzz/regressions/<target>/ so that
# tests/scenario/test_fuzz_regressions.cpp replays it in the normal test build.
# Runs under `nice -n 10`: the machine is shared.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

check() {
  if ! command -v clang++-14 >/dev/null 2>&1; then
    echo "fuzz: clang++-14 not found (apt-get install clang-14 libfuzzer-14-dev libclang-rt-14-dev)"
    return 1
  fi
  local tmp
  tmp=$(mktemp -d)
  printf '%s\n' '#include <cstddef>' '#include <cstdint>' \
    'extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }' >"$tmp/t.cpp"
  if ! clang++-14 -fsanitize=fuzzer,address,undefined "$tmp/t.cpp" -o "$tmp/t" >"$tmp/log" 2>&1; then
    echo "fuzz: clang++-14 cannot link -fsanitize=fuzzer,address,undefined (libfuzzer-14-dev / libclang-rt-14-dev missing?):"
    sed 's/^/  /' "$tmp/log" | head -5
    rm -rf "$tmp"
    return 1
  fi
  rm -rf "$tmp"
  return 0
}

if [ "${1:-}" = "--check" ]; then
  check
  exit $?
fi
configure_only=0
if [ "${1:-}" = "--configure-only" ]; then
  configure_only=1
  shift
fi
seconds=${1:-60}
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
  echo "usage: bash scripts/fuzz.sh [SECONDS] | --check" >&2
  exit 2
fi
check

build=${QUADBENCH_FUZZ_BUILD:-build/fuzz}
mkdir -p "$build"
# RelWithDebInfo without -DNDEBUG: toml++'s internal assertions stay on (an
# input that trips one is a crash), at -O1 for speed.
CC=clang-14 CXX=clang++-14 cmake -S . -B "$build" -DQUADBENCH_FUZZ=ON \
  -DQUADBENCH_BUILD_TESTS=OFF -DQUADBENCH_BUILD_BENCH=OFF \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" >"$build/configure.log" 2>&1 \
  || { cat "$build/configure.log"; exit 1; }
if [ "$configure_only" = "1" ]; then
  echo "fuzz: configured $build"
  exit 0
fi
nice -n 10 cmake --build "$build" -j2 --target fuzz_scenario_loader fuzz_set_override

status=0
for target in fuzz_scenario_loader fuzz_set_override; do
  corpus="$build/corpus/$target"
  artifacts="$build/artifacts/$target"
  mkdir -p "$corpus" "$artifacts"
  if [ "$target" = fuzz_scenario_loader ]; then seeds=(scenarios/*.toml); else seeds=(tests/fuzz/corpus_set/*); fi
  cp -n "${seeds[@]}" "$corpus"/ 2>/dev/null || true
  log="$build/$target.log"
  echo "== $target: ${seconds} s"
  set +e
  # -max_len 16384: room for deep nesting and long dotted keys, well below
  # the loader's 1 MiB cap (which the unit tests cover).  -timeout 10: a
  # single input taking 10 s is a hang (a bug).  -rss_limit_mb 2048: libFuzzer's default.
  # -close_fd_mask=1: the targets print nothing useful on stdout.
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    nice -n 10 "$build/tests/fuzz/$target" "$corpus" \
      -dict=tests/fuzz/toml.dict -max_total_time="$seconds" -max_len=16384 -timeout=10 \
      -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$artifacts/" -close_fd_mask=1 >"$log" 2>&1
  rc=$?
  set -e
  # Executions and coverage: the last status line (cov: edges, ft: features)
  # and the final stats.
  grep -E '^#[0-9]+' "$log" | tail -1 || true
  grep -E '^stat::(number_of_executed_units|average_exec_per_sec|peak_rss_mb)' "$log" || true
  crashes=$(find "$artifacts" -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' \) | sort)
  if [ "$rc" -ne 0 ] || [ -n "$crashes" ]; then
    status=1
    echo "!! $target: exit $rc; the report:"
    grep -E -A25 '^(==[0-9]+==ERROR|.*runtime error|.*Assertion|.*deadly signal|.*ALARM|.*out-of-memory)' "$log" | head -60 || tail -40 "$log"
    for f in $crashes; do
      mkdir -p "tests/fuzz/regressions/$target"
      cp "$f" "tests/fuzz/regressions/$target/"
      echo "!! saved $root/tests/fuzz/regressions/$target/$(basename "$f") (replayed by tests/scenario/test_fuzz_regressions.cpp)"
    done
  else
    echo "   $target: no crash"
  fi
done
exit $status
