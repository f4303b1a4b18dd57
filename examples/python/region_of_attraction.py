"""The region-of-attraction success curve from `qb.sweep`.

    PYTHONPATH=python /usr/bin/python3 examples/python/region_of_attraction.py [SAMPLES] [OUT.png]

Runs the shipped sweep scenarios/sweeps/region_of_attraction_gtc.toml (GTC
from uniformly random initial attitudes, certified) on SAMPLES samples
(default 2,000) and plots the certified success rate per initial-angle bin
with Wilson 95 % intervals, the numbers sweep.json's `bins` gives.  Prints
the bins and the certification's counts.
"""
import math
import sys

import numpy as np

import quadbench as qb

SWEEP = "scenarios/sweeps/region_of_attraction_gtc.toml"


def wilson(k, n, z=1.959963984540054):
    if n == 0:
        return 0.0, 1.0
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def main(samples="2000", out="region_of_attraction.png"):
    s = qb.sweep(SWEEP, samples=int(samples))
    angle = s.columns["initial.attitude.angle_deg"]
    success = s.columns["success"] == 1
    bins = s.json["overall"]["bins"]
    edges = np.array([b["from"] for b in bins] + [bins[-1]["to"]])
    rows = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (angle >= lo) & ((angle < hi) | ((hi == edges[-1]) & (angle == hi)))
        n, k = int(m.sum()), int(success[m].sum())
        rows.append((lo, hi, n, k) + wilson(k, n))
        print("%5.0f-%5.0f deg: %5d samples, %5d successful" % (lo, hi, n, k))
    c = s.json["certification"]
    print("certified: %d re-run by %s, %d verdicts changed, failure kinds %s" %
          (c["checked"], c["verifier"]["integrator"], c["verdict_changes"]["total"], c["failure_kinds"]))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 3))
    mid = [(lo + hi) / 2 for lo, hi, *_ in rows]
    rate = [k / n if n else np.nan for _, _, n, k, _, _ in rows]
    low = [max(0.0, r - row[4]) for r, row in zip(rate, rows)]
    high = [max(0.0, row[5] - r) for r, row in zip(rate, rows)]
    err = [low, high]
    ax.errorbar(mid, rate, yerr=err, fmt="o", capsize=2)
    ax.set_xlabel("initial attitude error (deg)")
    ax.set_ylabel("certified success rate")
    ax.set_ylim(-0.02, 1.05)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    print("wrote", out)
    return s, rows


if __name__ == "__main__":
    main(*sys.argv[1:])
