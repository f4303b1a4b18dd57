#!/usr/bin/env bash
# The main job (README quick start, step 1): installs the Debian packages,
# builds the Release preset and regenerates results/:
#   1. the timing benchmarks against the peers (bench/quadbench_perf →
#      results/perf.json, results/PERF.md, results/figures/perf_*.png), skipped with --quick;
#   2. `quadbench reproduce`: every scenario, the comparisons, the Lyapunov
#      analysis, the figures and results/REPORT.md (which embeds PERF.md).
# Pass --quick for the CI smoke run.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release
# `import quadbench` for Debian's python3 from any directory (docs/python.md):
# a .pth in its site directory naming this checkout's python/ (where the
# build put the extension).  The last checkout to run this owns the name.
site=$(/usr/bin/python3 -c 'import site; print(site.getsitepackages()[0])')
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
$SUDO mkdir -p "$site"
echo "$(pwd)/python" | $SUDO tee "$site/quadbench.pth" >/dev/null
quick=0
for a in "$@"; do [ "$a" = "--quick" ] && quick=1; done
if [ "$quick" = "0" ] && [ -x build/release/bench/quadbench_perf ]; then
  ./build/release/bench/quadbench_perf --perf-out results/perf.json --md-out results/PERF.md \
    --figures-dir results/figures
fi
./build/release/src/quadbench reproduce --out results "$@"
