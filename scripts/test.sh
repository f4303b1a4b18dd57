#!/usr/bin/env bash
# Builds quadbench and runs the whole test suite (README quick start, step 2).
#   Release build, then ctest through the workflow preset (fails when no test runs).
#   QUADBENCH_SANITIZE=1 also runs the suite in the Debug + ASan/UBSan preset.
#   CI=true also runs the libFuzzer targets for 30 s each (scripts/fuzz.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --workflow --preset release
if [ "${QUADBENCH_SANITIZE:-0}" = "1" ]; then
  cmake --workflow --preset dev
fi
# In CI (CI=true), also fuzz the scenario loader and the --set parser for
# 30 s each (tests/fuzz/README.md) when clang-14 and libFuzzer are present;
# scripts/fuzz.sh --check says what is missing otherwise.
if [ -n "${CI:-}" ] && [ "${CI}" != "false" ] && [ "${CI}" != "0" ]; then
  if reason=$(bash scripts/fuzz.sh --check); then
    bash scripts/fuzz.sh 30
  else
    echo "fuzzing skipped: ${reason}"
  fi
fi
