"""Wall time per field evaluation: a control law in Python (qb.run(...,
controller=fn)) against the same law in C++ (docs/python.md, "A law of your
own").

    PYTHONPATH=python /usr/bin/python3 python/bench_law.py build/release/python/custom_controller [ROUNDS]

Each round runs, one after the other:
  cpp     examples/custom_controller (the C++ law) as a process;
  python  examples/python/custom_controller.py's main() (the same law in
          Python, the same runs: rk4 then rkmk45);
  floor   rk4 alone with a Python law that returns a constant (f, M): what
          the binding costs per call with next to no work in the law;
on helix with dt = 1e-4 (the scenario's rtol = atol = 1e-12 for rkmk45).
Per-evaluation time = wall time / field_evals_total of the runs; the C++
process time includes its start and the scenario's loading.  Prints the
median and range over the rounds, and the median of the per-round ratios.
"""
import importlib.util
import io
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import quadbench as qb

ROOT = pathlib.Path(__file__).resolve().parents[1]


def load_example():
    spec = importlib.util.spec_from_file_location("custom_controller",
                                                  ROOT / "examples" / "python" / "custom_controller.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def bench_scenario(directory):
    text = (ROOT / "scenarios" / "helix.toml").read_text().replace("dt = 1e-3 ", "dt = 1e-4 ")
    assert "dt = 1e-4" in text
    path = pathlib.Path(directory) / "helix_bench.toml"
    path.write_text(text)
    return str(path)


def field_evals(text):
    total = 0
    for line in text.splitlines():
        parts = line.split()
        if parts and parts[0] in ("rk4", "rkmk45"):
            total += int(parts[3])
    return total


def main(binary, rounds=3):
    example = load_example()
    times = {"cpp": [], "python": [], "floor": []}
    with tempfile.TemporaryDirectory() as tmp:
        scenario = bench_scenario(tmp)
        for _ in range(int(rounds)):
            start = time.perf_counter()
            out = subprocess.run([binary, scenario], check=True, capture_output=True, text=True).stdout
            times["cpp"].append((time.perf_counter() - start) / field_evals(out))

            buffer = io.StringIO()
            start = time.perf_counter()
            example.main(scenario, "3.0", buffer)
            elapsed = time.perf_counter() - start
            assert buffer.getvalue().splitlines()[1:4] == out.splitlines()[1:4], "not the C++ example's numbers"
            times["python"].append(elapsed / field_evals(buffer.getvalue()))

            hover = (0.5 * 9.81, np.zeros(3))
            start = time.perf_counter()
            r = qb.run(scenario, integrator="rk4", controller=lambda t, x, ref: hover)
            times["floor"].append((time.perf_counter() - start) / r.counters["field_evals_total"])
    print(f"helix, dt = 1e-4, {rounds} interleaved rounds; wall time per field evaluation:")
    for name, values in times.items():
        us = [v * 1e6 for v in values]
        print(f"  {name:7s} median {statistics.median(us):8.3f} us  (range {min(us):.3f} .. {max(us):.3f})  "
              f"rounds: {', '.join(f'{u:.3f}' for u in us)}")
    for name in ("python", "floor"):
        ratios = [p / c for p, c in zip(times[name], times["cpp"])]
        print(f"  {name} / cpp: median {statistics.median(ratios):.1f} (range {min(ratios):.1f} .. {max(ratios):.1f})")
    overhead = [(p - c) * 1e6 for p, c in zip(times["python"], times["cpp"])]
    print(f"  python - cpp: median {statistics.median(overhead):.3f} us per evaluation")


if __name__ == "__main__":
    main(*sys.argv[1:])
