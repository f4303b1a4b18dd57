"""qb.run against `quadbench run` on a 1e6-row run (docs/python.md,
"Performance"): attitude_regulation with rk4 at dt = 0.01 s to t = 1e4 s,
a row every 0.01 s (1,000,001 rows).  Interleaved rounds, the median of
each; prints both and the ratio.

    PYTHONPATH=python /usr/bin/python3 python/bench_run.py [build/release/src/quadbench] [rounds]
"""
import statistics
import subprocess
import sys
import tempfile
import time

import quadbench as qb

cli = sys.argv[1] if len(sys.argv) > 1 else "build/release/src/quadbench"
rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 3
args = dict(integrator="rk4", dt=0.01, set={"simulation.t_final": 1e4, "simulation.output_step": 0.01})
cli_args = ["--integrator", "rk4", "--dt", "0.01", "--set", "simulation.t_final=1e4",
            "--set", "simulation.output_step=0.01"]
t_cli, t_py = [], []
with tempfile.TemporaryDirectory() as out:
    for _ in range(rounds):
        t0 = time.perf_counter()
        subprocess.run([cli, "run", "scenarios/attitude_regulation.toml", *cli_args, "--out", out],
                       check=True, stdout=subprocess.DEVNULL)
        t_cli.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        r = qb.run("scenarios/attitude_regulation.toml", **args)
        t_py.append(time.perf_counter() - t0)
        assert r.status == "completed"
        rows = len(r)
        del r
a, b = statistics.median(t_cli), statistics.median(t_py)
print(f"{rows} rows: quadbench run {a:.3f} s (writes trajectory.csv), qb.run {b:.3f} s "
      f"(numpy columns), ratio qb.run / CLI = {b / a:.2f}  [rounds: CLI {t_cli}, qb.run {t_py}]")
