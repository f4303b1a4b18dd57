"""A Lyapunov error-decay plot from `qb.lyapunov`.

    PYTHONPATH=python /usr/bin/python3 examples/python/lyapunov.py [SCENARIO] [OUT.png]

Runs SCENARIO (default `helix`) and its Lyapunov analysis, as `quadbench
lyapunov` does, and plots every Lyapunov function V(t) the law has (log
scale) with the exponential decay rate lyapunov.json fits to each; prints
the rates.
"""
import sys

import numpy as np

import quadbench as qb


def main(scenario="helix", out="lyapunov.png"):
    a = qb.lyapunov(scenario)
    assert a.status == "completed", a.reason
    t = a.columns["t"]
    names = [c for c in a.columns if c != "t" and not c.startswith("Vdot")]
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for name in names:
        v = a.columns[name]
        ax.semilogy(t, np.maximum(v, 1e-300), label=name)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("V(t)")
    ax.set_title("%s: Lyapunov functions" % scenario)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    rates = {}
    for name in a.json["functions"]:
        r = a.json["lyapunov"][name]["rate"]
        rates[name] = r["overall"]
        print("%-6s V(0) = %.3g, V(T) = %.3g, fitted decay rate %.4g 1/s (per event interval: %s)" % (
            name, a.json["lyapunov"][name]["V_initial"], a.json["lyapunov"][name]["V_final"], r["overall"],
            ", ".join("%.4g" % i["rate"] for i in r["intervals"])))
    print("wrote", out)
    return a, rates


if __name__ == "__main__":
    main(*sys.argv[1:])
