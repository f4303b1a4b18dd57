#!/usr/bin/python3
"""Plot the output of `quadbench lyapunov` (docs/model.md §8).

One run directory:
    plot_lyapunov.py results/lyapunov/helix --out helix_lyapunov.png
  one row per function: V(t) on a log axis with the events marked and the
  fitted exponential decay drawn per event interval, and V-dot(t) with the
  intervals where V-dot > 0 shaded.

Several run directories (the same scenario under several integrators or
steps):
    plot_lyapunov.py DIR1 DIR2 ... --label "cvode-bdf" --label "rk4 h=1e-3" --out cmp.png
  one row per function common to all runs: V(t) of every run overlaid.

Options: --function NAME (repeatable) restricts the functions plotted.
Reads DIR/lyapunov.csv and DIR/lyapunov.json; writes one PNG (dpi 100).
Needs matplotlib (Debian: python3-matplotlib) -- run it with /usr/bin/python3.
"""

import argparse
import csv
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit(
        "plot_lyapunov.py: matplotlib is not importable by %s.\n"
        "Install Debian's python3-matplotlib and run the script with /usr/bin/python3 "
        "(the first python3 on PATH may be another interpreter without it)." % sys.executable
    )

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import qbplot as qb  # noqa: E402

DERIVATIVE = {
    "V1": "Vdot1",
    "V2": "Vdot2",
    "V_gtc": "Vdot_gtc",
    "W_gtc": "Vdot_W_gtc",
    "V_q": "Vdot_q",
}


class Run:
    def __init__(self, directory, label):
        self.directory = directory
        csv_path = os.path.join(directory, "lyapunov.csv")
        json_path = os.path.join(directory, "lyapunov.json")
        for path in (csv_path, json_path):
            if not os.path.isfile(path):
                sys.exit("plot_lyapunov.py: %s not found (run `quadbench lyapunov ... --out %s`)"
                         % (path, directory))
        self.report = qb.read_json(json_path)  # "nan"/"inf" strings as floats (docs/outputs.md)
        with open(csv_path, newline="") as f:
            reader = csv.reader(f)
            header = next(reader)
            columns = [[] for _ in header]
            for row in reader:
                for k, value in enumerate(row):
                    columns[k].append(float(value))
        self.columns = dict(zip(header, columns))
        if "t" not in self.columns:
            sys.exit("plot_lyapunov.py: %s has no t column" % csv_path)
        self.t = self.columns["t"]
        self.functions = [name for name in header[1:] if name in DERIVATIVE]
        if label is None:
            s = self.report.get("settings", {})
            integrator = self.report.get("integrator", "?")
            if integrator.startswith("cvode"):
                label = "%s rtol=%g" % (integrator, s.get("rtol", float("nan")))
            else:
                label = "%s h=%g" % (integrator, s.get("dt", float("nan")))
        self.label = label
        if not self.report.get("complete", True):
            self.label += " (incomplete)"

    def events(self):
        return [(e["time"], e["name"]) for e in self.report.get("events", [])
                if isinstance(e.get("time"), (int, float))]

    def info(self, name):
        return self.report.get("lyapunov", {}).get(name, {})


def positive_part(t, v):
    """Points with V > 0 (a log axis cannot show the others)."""
    pts = [(a, b) for a, b in zip(t, v) if b > 0 and math.isfinite(b)]
    return [a for a, _ in pts], [b for _, b in pts]


def mark_events(ax, events, with_names):
    for time, name in events:
        ax.axvline(time, color="0.5", linestyle=":", linewidth=0.8)
        if with_names:
            ax.annotate(name, xy=(time, 1.0), xycoords=("data", "axes fraction"), rotation=90,
                        fontsize=6, va="top", ha="right", color="0.35")


def plot_single(run, functions, out):
    fig, axes = plt.subplots(len(functions), 2, figsize=(10, 2.6 * len(functions)), squeeze=False)
    for row, name in enumerate(functions):
        info = run.info(name)
        ax_v, ax_d = axes[row]
        t, v = positive_part(run.t, run.columns[name])
        ax_v.semilogy(t, v, color="C0", linewidth=1.0, label=name)
        for fit in info.get("rate", {}).get("intervals", []):
            rate = fit.get("rate")
            if not isinstance(rate, (int, float)):
                continue
            t0, t1, logv0 = fit["t_first"], fit["t_last"], fit["log_V_at_t_first"]
            ts = [t0, t1]
            ax_v.semilogy(ts, [math.exp(logv0 - rate * (x - t0)) for x in ts], color="C3",
                          linestyle="--", linewidth=1.0)
            ax_v.annotate("%.3g/s" % rate, xy=(0.5 * (t0 + t1), math.exp(logv0 - rate * 0.5 * (t1 - t0))),
                          fontsize=7, color="C3", ha="center", va="bottom")
        overall = info.get("rate", {}).get("overall")
        title = "%s  (fitted rate %s)" % (name, "%.4g 1/s" % overall if isinstance(overall, (int, float))
                                          else "n/a")
        ax_v.set_title(title, fontsize=9)
        ax_v.set_ylabel(name)
        mark_events(ax_v, run.events(), with_names=(row == 0))
        hyst = run.report.get("hysteresis")
        if name == "V_q" and hyst:
            # docs/model.md §10: each hysteresis jump lowers V by exactly 4 kq δ.
            for j in hyst.get("jumps", []):
                ax_v.annotate("jump: ΔV = %.6g\n(4kqδ = %.6g)" % (-j["drop"], hyst["expected_drop"]),
                              xy=(j["t"], j["V_after"]), xytext=(12, -4), textcoords="offset points",
                              fontsize=7, color="C3", arrowprops={"arrowstyle": "->", "color": "C3"})

        d = run.columns[DERIVATIVE[name]]
        ax_d.plot(run.t, d, color="C2", linewidth=1.0)
        finite = [abs(x) for x in d if math.isfinite(x)]
        peak = max(finite) if finite else 1.0
        if peak > 0:
            ax_d.set_yscale("symlog", linthresh=max(peak * 1e-6, 1e-300))
        for p in info.get("positive_derivative", {}).get("intervals", []):
            ax_d.axvspan(p["start"], p["end"], color="C1", alpha=0.2, linewidth=0)
        ax_d.axhline(0.0, color="0.3", linewidth=0.6)
        mark_events(ax_d, run.events(), with_names=False)
        fd = info.get("fd_check", {}).get("max_relative_mismatch")
        ax_d.set_title("%s  (shaded: V-dot > 0; max FD mismatch %s)"
                       % (DERIVATIVE[name], "%.2g" % fd if isinstance(fd, (int, float)) else "n/a"),
                       fontsize=9)
        ax_d.set_ylabel(DERIVATIVE[name])
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    fig.suptitle("%s: %s" % (run.report.get("scenario", "?"), run.label), fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def plot_overlay(runs, functions, out):
    fig, axes = plt.subplots(len(functions), 1, figsize=(8, 2.6 * len(functions)), squeeze=False)
    for row, name in enumerate(functions):
        ax = axes[row][0]
        for k, run in enumerate(runs):
            t, v = positive_part(run.t, run.columns[name])
            overall = run.info(name).get("rate", {}).get("overall")
            rate = " (%.4g/s)" % overall if isinstance(overall, (int, float)) else ""
            ax.semilogy(t, v, color="C%d" % (k % 10), linewidth=1.0, label=run.label + rate,
                        linestyle=["-", "--", "-.", ":"][k % 4])
        mark_events(ax, runs[0].events(), with_names=(row == 0))
        ax.set_ylabel(name)
        ax.set_title(name, fontsize=9)
        ax.legend(fontsize=7)
    axes[-1][0].set_xlabel("t (s)")
    fig.suptitle("%s: %d runs" % (runs[0].report.get("scenario", "?"), len(runs)), fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("runs", nargs="+", metavar="DIR", help="output directory of `quadbench lyapunov`")
    parser.add_argument("--label", action="append", default=[],
                        help="label of the next run directory (in order; default: integrator and step)")
    parser.add_argument("--function", action="append", default=[],
                        help="plot only this function (V1, V2, V_gtc, W_gtc, V_q); repeatable")
    parser.add_argument("--out", required=True, help="PNG file to write")
    args = parser.parse_args(argv)
    if len(args.label) > len(args.runs):
        parser.error("more --label values than run directories")
    labels = args.label + [None] * (len(args.runs) - len(args.label))
    runs = [Run(d, l) for d, l in zip(args.runs, labels)]
    common = [f for f in runs[0].functions if all(f in r.functions for r in runs)]
    functions = [f for f in common if not args.function or f in args.function]
    if not functions:
        parser.error("no function to plot (available: %s)" % ", ".join(common))
    out_dir = os.path.dirname(os.path.abspath(args.out))
    os.makedirs(out_dir, exist_ok=True)
    if len(runs) == 1:
        plot_single(runs[0], functions, args.out)
    else:
        plot_overlay(runs, functions, args.out)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
