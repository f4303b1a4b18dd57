#!/usr/bin/env bash
# Same-machine before/after of the field, the steps, the whole runs and the
# SUNDIALS overhead per evaluation (bench/before_after.py): builds BEFORE
# (default 38a088d, the code results/before/perf_issue6.json measured, before
# issue 9) in a detached worktree, then times its quadbench_bench against
# this checkout's build/release one, interleaved.  ~10 min build, ~5 min run.
#   bash bench/before_after.sh
#   BEFORE=<commit> ROUNDS=7 OUT=results/before/before_after.json bash bench/before_after.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BEFORE=${BEFORE:-38a088d}
ROUNDS=${ROUNDS:-7}
OUT=${OUT:-results/before/before_after.json}
TREE=${TREE:-${TMPDIR:-/tmp}/quadbench-before-$BEFORE}
if [ ! -d "$TREE" ]; then git worktree add --detach "$TREE" "$BEFORE"; fi
(cd "$TREE" && cmake --preset release >/dev/null && cmake --build build/release -j2 --target quadbench_bench)
cmake --preset release >/dev/null && cmake --build build/release -j2 --target quadbench_bench
python3 bench/before_after.py --before-bench "$TREE/build/release/bench/quadbench_bench" \
  --after-bench build/release/bench/quadbench_bench --before-commit "$(git -C "$TREE" rev-parse --short HEAD)" \
  --after-commit "$(git describe --always --dirty)" --rounds "$ROUNDS" --out "$OUT"
