"""Work–precision of three integrators on the helix, from Python.

    PYTHONPATH=python /usr/bin/python3 examples/python/work_precision.py [OUT.png]

Runs `helix` with RK4 at four steps, rkmk45 and CVODE Adams at four
tolerances, measures each run's maximum position error over the output grid
against CVODE Adams at 1e-12, and plots the error against the field
evaluations the run made (summary.json's `field_evals_total`).  Prints one
line per run.  The same numbers `quadbench compare helix` tabulates, here
from numpy arrays.
"""
import sys

import numpy as np

import quadbench as qb


def position(run):
    return np.stack([run.columns["px"], run.columns["py"], run.columns["pz"]], axis=1)


def main(out="work_precision.png"):
    reference = qb.run("helix", integrator="cvode-adams", rtol=1e-12, atol=1e-12)
    p_ref = position(reference)
    settings = [("rk4", dict(dt=dt)) for dt in (0.02, 0.01, 0.005, 0.0025)]
    for name in ("rkmk45", "cvode-adams"):
        settings += [(name, dict(rtol=tol, atol=tol)) for tol in (1e-4, 1e-6, 1e-8, 1e-10)]
    curves = {}
    for name, kw in settings:
        r = qb.run("helix", integrator=name, **kw)
        assert r.completed, r.reason
        assert np.array_equal(r.t, reference.t), "same output grid"
        err = float(np.max(np.linalg.norm(position(r) - p_ref, axis=1)))
        evals = r.counters["field_evals_total"]
        curves.setdefault(name, []).append((evals, err))
        print("%-12s %-22s %8d field evaluations  max |p - p_ref| = %.3e m" % (name, kw, evals, err))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for name, pts in curves.items():
        x, y = zip(*sorted(pts))
        ax.loglog(x, y, "o-", label=name)
    ax.set_xlabel("field evaluations")
    ax.set_ylabel("max position error (m)")
    ax.set_title("helix: work–precision")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    print("wrote", out)
    return curves


if __name__ == "__main__":
    main(*sys.argv[1:])
