#!/usr/bin/python3
"""Figures of the main job from the CSV/JSON files that `quadbench` writes.

    /usr/bin/python3 scripts/figures.py --results DIR [--quick]

Reads DIR/runs/*/, DIR/compare/*/, DIR/lyapunov/*/ and DIR/sweeps/*/ (whatever exists; a
missing input is reported as skipped) and writes DIR/figures/*.png plus
DIR/figures/figures.json, the manifest (name, group, scenario, caption) that
scripts/report.py embeds from.  Needs numpy and matplotlib (Debian:
python3-numpy, python3-matplotlib); exits 2 when matplotlib is missing.
"""

import argparse
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import qbdeps  # noqa: E402

qbdeps.require_matplotlib_and_numpy(__file__)
import numpy as np  # noqa: E402

import qbplot as qb  # noqa: E402
import qbsweeps  # noqa: E402

REPO = os.path.dirname(HERE)
plt = None  # set in main()

LIMIT_STYLE = {"color": "C3", "linestyle": ":", "linewidth": 0.9}
DESIRED_STYLE = {"color": "k", "linestyle": "--", "linewidth": 0.9}
SHADES = [  # column, label, colour: the windows shaded on every time plot of a run
    ("thrust_cut", "thrust cut off", "0.6"),
    ("sat_f", "thrust saturated", "C1"),
    ("sat_torque", "torque saturated", "C4"),
]


class Figures:
    """Collects the manifest entries of the figures written."""

    def __init__(self, results):
        self.results = results
        self.dir = os.path.join(results, "figures")
        os.makedirs(self.dir, exist_ok=True)
        self.entries = []

    def save(self, fig, name, group, scenario, caption):
        path = qb.fig_path(self.results, name)
        fig.savefig(path + ".tmp.png", dpi=qb.DPI)
        plt.close(fig)
        qb.compact_png(path + ".tmp.png")
        os.replace(path + ".tmp.png", path)
        self.add(name, group, scenario, caption)

    def add(self, name, group, scenario, caption):
        self.entries.append({"name": name, "group": group, "scenario": scenario, "caption": caption,
                             "order": len(self.entries)})
        qb.log("wrote %s" % qb.fig_path(self.results, name))

    def adopt(self, name, group, scenario, caption):
        """Register a PNG another script drew at fig_path(name)."""
        plt.close("all")
        qb.compact_png(qb.fig_path(self.results, name))
        self.add(name, group, scenario, caption)

    def write_manifest(self):
        import json
        path = os.path.join(self.dir, "figures.json")
        # Remove the figures of a previous manifest that this run did not redraw.
        if os.path.isfile(path):
            try:
                old = {e["name"] for e in qb.read_json(path).get("figures", [])}
            except (ValueError, KeyError, TypeError):
                old = set()
            for name in sorted(old - {e["name"] for e in self.entries}):
                stale = qb.fig_path(self.results, name)
                if os.path.isfile(stale):
                    os.remove(stale)
                    qb.log("removed stale %s" % stale)
        entries = sorted(self.entries, key=lambda e: e["name"])
        with open(path + ".tmp", "w", encoding="utf-8") as f:
            json.dump({"figures": entries}, f, indent=1, sort_keys=True)
            f.write("\n")
        os.replace(path + ".tmp", path)
        qb.log("wrote %s (%d figures)" % (path, len(entries)))


# ---------------------------------------------------------------------------
# Time-series building blocks

def run_windows(traj, exclude=()):
    """[(label, colour, [(t0, t1), ...])] of the shaded windows of a run."""
    out = []
    for col, label, colour in SHADES:
        if col in exclude:
            continue
        if col == "sat_torque":
            cols = [c for c in ("sat_mx", "sat_my", "sat_mz") if traj.has(c)]
            if not cols:
                continue
            any_sat = np.any(np.column_stack([traj[c] != 0 for c in cols]), axis=1).astype(float)
            traj.c["sat_torque"] = any_sat
        w = traj.windows(col)
        if w:
            out.append((label, colour, w))
    return out


def shade(ax, windows, with_labels):
    for label, colour, spans in windows:
        for j, (a, b) in enumerate(spans):
            ax.axvspan(a, b, color=colour, alpha=0.15, linewidth=0,
                       label=label if (with_labels and j == 0) else None)


def decorate_time_axes(axes, traj, windows):
    """Time events as dotted lines (state events show as shaded windows); windows shaded,
    the first axis carrying their labels."""
    events = traj.events("time")
    for k, ax in enumerate(axes):
        shade(ax, windows, k == 0)
        for time, _ in events:
            ax.axvline(time, color="0.55", linestyle=":", linewidth=0.7)
        ax.set_xlim(traj.t[0], traj.t[-1])
    axes[-1].set_xlabel("t (s)")


def time_figure(traj, panels, title, height=1.7, width=7.0, exclude=()):
    """One panel per entry of `panels`; each panel is a dict:
         ylabel, lines = [(label, y, style dict)], optional logy, hlines = [(y, style)],
         windows = extra shaded windows of this panel only.
    The run's windows (run_windows, less `exclude`) are shaded on every panel.  A
    figure-level legend under the plots collects the distinct labels, so no legend
    covers data."""
    n = len(panels)
    fig, axes = plt.subplots(n, 1, figsize=(width, 0.8 + height * n), sharex=True, squeeze=False)
    axes = axes[:, 0]
    for k, (ax, panel) in enumerate(zip(axes, panels)):
        shade(ax, panel.get("windows", []), True)
        for label, y, style in panel["lines"]:
            y = np.asarray(y, dtype=float)
            if panel.get("logy"):
                y = np.where(y > 0, y, np.nan)
            ax.plot(traj.t, y, label=label, **style)
        for y, style in panel.get("hlines", []):
            ax.axhline(y, **style)
        if panel.get("logy"):
            ax.set_yscale("log")
        ax.set_ylabel(panel["ylabel"])
        if panel.get("title"):
            ax.set_title(panel["title"], loc="left", fontsize=8)
    decorate_time_axes(axes, traj, run_windows(traj, exclude))
    handles, labels = {}, []
    for ax in axes:
        for h, l in zip(*ax.get_legend_handles_labels()):
            if l and not l.startswith("_") and l not in handles:
                handles[l] = h
                labels.append(l)
    fig.suptitle(title, fontsize=9)
    bottom = 0.0
    if labels:
        ncol = min(len(labels), 7)
        rows = -(-len(labels) // ncol)
        bottom = (0.12 + 0.16 * rows) / (0.8 + height * n)
        fig.legend([handles[l] for l in labels], labels, loc="lower center", ncol=ncol, fontsize=7,
                   frameon=False, bbox_to_anchor=(0.5, 0.0))
    fig.tight_layout(rect=(0, bottom, 1, 1))
    return fig


def vs_desired(ylabel, actual, desired, colour="C0"):
    """A "signal vs desired" panel: actual solid, desired dashed black."""
    return {"ylabel": ylabel, "lines": [("actual", actual, {"color": colour}),
                                        ("desired", desired, DESIRED_STYLE)]}


def components(ylabel, series, labels, logy=False, hlines=()):
    return {"ylabel": ylabel, "logy": logy, "hlines": list(hlines),
            "lines": [(l, s, {"color": "C%d" % k}) for k, (l, s) in enumerate(zip(labels, series))]}


# ---------------------------------------------------------------------------
# Paper figures

def fig_position(F, traj, figs, group):
    p, xd = traj.p, traj.xd
    panels = [vs_desired("%s (m)" % a, p[:, k], xd[:, k], "C%d" % k) for k, a in enumerate("xyz")]
    name = "%s_position" % traj.name
    F.save(time_figure(traj, panels, "%s: position vs desired%s" % (traj.name, figs)), name, group,
           traj.name, "%s: position x, y, z (solid) vs desired (dashed)%s." % (traj.name, figs))


def turns_offset(actual, desired):
    """A whole number of turns (deg) to add to an unwrapped desired angle so that it is drawn
    on top of the actual one: only for runs that start more than 90° away from the
    reference (the turn they end on is then a matter of unwrapping), taken at the end."""
    if abs(actual[0] - desired[0]) <= 90:
        return 0.0
    k = round((actual[-1] - desired[-1]) / 360.0)
    return 360.0 * k if abs(actual[-1] - desired[-1] - 360.0 * k) < 90 else 0.0


def fig_euler(F, traj, figs, group):
    act, des = qb.euler_deg(traj)
    names = ["roll φ (deg)", "pitch θ (deg)", "yaw ψ (deg)"]
    panels, shifted = [], []
    for k, (n, a, d) in enumerate(zip(names, act, des)):
        off = turns_offset(a, d) if k != 1 else 0.0
        panel = vs_desired(n, a, d + off, "C%d" % k)
        if off:
            panel["lines"][1] = ("desired %+g°" % off, d + off, DESIRED_STYLE)
            shifted.append("%s by %+g°" % (n.split(" ")[0], off))
        panels.append(panel)
    name = "%s_euler" % traj.name
    F.save(time_figure(traj, panels, "%s: Euler angles (Z-Y-X) vs desired%s" % (traj.name, figs)),
           name, group, traj.name,
           "%s: Euler angles Z-Y-X (roll and yaw unwrapped) vs desired (dashed, from the qd the "
           "attitude law used%s)%s." % (traj.name, "; desired %s, a whole turn, to overlay the actual angle "
                                        "the run ends on" % ", ".join(shifted) if shifted else "", figs))


def fig_errors(F, traj, figs, group):
    ex = traj.p - traj.xd
    ev = traj.v - traj.vd
    axes = ["x", "y", "z"]
    panels = [
        components("ex (m)", ex.T, ["ex_" + a for a in axes]),
        {"ylabel": "|ex| (m)", "logy": True, "lines": [("|ex|", np.linalg.norm(ex, axis=1), {"color": "k"})]},
        components("ev (m/s)", ev.T, ["ev_" + a for a in axes]),
        {"ylabel": "|ev| (m/s)", "logy": True,
         "lines": [("|ev|", np.linalg.norm(ev, axis=1), {"color": "0.3"})]},
    ]
    name = "%s_errors" % traj.name
    F.save(time_figure(traj, panels, "%s: tracking errors%s" % (traj.name, figs), height=1.5), name, group,
           traj.name, "%s: position error ex = p − xd and velocity error ev = v − ẋd (ẋd the reference's "
           "derivative the controller used), components and norms (log scale)%s." % (traj.name, figs))


def fig_path3d(F, traj, figs, group):
    fig = plt.figure(figsize=(5.5, 4.5))
    ax = fig.add_subplot(projection="3d")
    p, xd = traj.p, traj.xd
    ax.plot(xd[:, 0], xd[:, 1], xd[:, 2], label="desired xd", **DESIRED_STYLE)
    ax.plot(p[:, 0], p[:, 1], p[:, 2], color="C0", label="actual p")
    ax.scatter([p[0, 0]], [p[0, 1]], [p[0, 2]], color="C3", s=12, label="start")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(loc="upper left", fontsize=7)
    ax.set_title("%s: 3-D path%s" % (traj.name, figs), fontsize=9)
    fig.tight_layout()
    F.save(fig, "%s_path3d" % traj.name, group, traj.name,
           "%s: 3-D flight path p (solid) vs desired xd (dashed)%s." % (traj.name, figs))


def fig_quaternion_error(F, traj, figs, group):
    qe = traj.vec("qew", "qex", "qey", "qez")
    panels = [components("qe", qe.T, ["qe_w", "qe_x", "qe_y", "qe_z"]),
              {"ylabel": "|qe.xyz|", "logy": True,
               "lines": [("|qe.xyz|", np.linalg.norm(qe[:, 1:], axis=1), {"color": "k"})]}]
    F.save(time_figure(traj, panels, "%s: error quaternion qe = qd*⊗q%s" % (traj.name, figs), height=1.9),
           "%s_quaternion_error" % traj.name, group, traj.name,
           "%s: error quaternion qe = qd*⊗q, components and the magnitude of its vector part "
           "(log scale)%s." % (traj.name, figs))


def fig_quaternion_rates(F, traj, figs, group):
    q = traj.vec("qw", "qx", "qy", "qz")
    w = traj.vec("wx", "wy", "wz")
    panels = [components("q", q.T, ["q_w", "q_x", "q_y", "q_z"]),
              components("Ω (rad/s)", w.T, ["Ω_x", "Ω_y", "Ω_z"])]
    F.save(time_figure(traj, panels, "%s: attitude quaternion and body rates%s" % (traj.name, figs),
                       height=1.9),
           "%s_quaternion_rates" % traj.name, group, traj.name,
           "%s: attitude quaternion q (body→world, sign continuous) and body angular velocity Ω%s."
           % (traj.name, figs))


def torque_limits(traj):
    doc = qb.scenario_toml(traj.summary, REPO) or {}
    tm = ((doc.get("vehicle") or {}).get("saturation") or {}).get("torque_max")
    return tm  # None (no limits drawn) when unsaturated or the TOML cannot be read


def fig_torques(F, traj, figs, group):
    limits = torque_limits(traj)
    panels = []
    for k, a in enumerate("xyz"):
        h = []
        if limits:
            h = [(limits[k], LIMIT_STYLE), (-limits[k], LIMIT_STYLE)]
        sat = traj.windows("sat_m" + a)
        panels.append({"ylabel": "M%s (N·m)" % a, "hlines": h,
                       "windows": [("torque saturated", "C4", sat)] if sat else [],
                       "lines": [("M_%s" % a, traj["M" + a], {"color": "C%d" % k})]})
    if traj.is_full:
        panels.append({"ylabel": "f (N)", "lines": [("thrust f", traj["f"], {"color": "k"})]})
    lim = (" (dotted: ±%s N·m limits)" % qb.fmt(limits[0])) if limits else ""
    F.save(time_figure(traj, panels, "%s: control inputs%s%s" % (traj.name, lim, figs), height=1.4,
                       exclude=("sat_torque",)),
           "%s_torques" % traj.name, group, traj.name,
           "%s: body torques%s%s%s." % (traj.name, " and collective thrust" if traj.is_full else "",
                                       (", saturation limits ±%s N·m dotted" % qb.fmt(limits[0]))
                                       if limits else "", figs))


# The figures a scenario's [report] table can ask for (`kind`), each drawn
# from the default run's trajectory; the scenario files name them
# (scenarios/SCHEMA.md "Experiment"), check_layout() refuses others.
FIGURES = {
    "position": fig_position,
    "euler": fig_euler,
    "errors": fig_errors,
    "path3d": fig_path3d,
    "quaternion_error": fig_quaternion_error,
    "quaternion_rates": fig_quaternion_rates,
    "torques": fig_torques,
}


def check_layout():
    """Every figure kind of the scenarios' [report] tables (qb.LAYOUT) is one of FIGURES; exit 2 otherwise."""
    for name in qb.SCENARIOS:
        for i, f in enumerate(qb.LAYOUT[name].get("figures", [])):
            if f["kind"] not in FIGURES:
                sys.stderr.write("figures.py: scenarios/%s.toml: report.figures[%d].kind: %r is not a figure "
                                 "figures.py draws (known: %s)\n" % (name, i, f["kind"], ", ".join(FIGURES)))
                sys.exit(2)


def paper_figures(F, results):
    runs = {}
    for scenario in qb.SCENARIOS:
        figures = qb.LAYOUT[scenario].get("figures", [])
        if not figures and not qb.LAYOUT[scenario].get("z_comparison"):
            continue
        traj = qb.load_trajectory(results, scenario)
        if traj is None:
            qb.skip("paper figures of %s" % scenario, "no runs/%s/trajectory.csv" % scenario)
            continue
        runs[scenario] = traj
        for f in figures:
            FIGURES[f["kind"]](F, traj, " (paper %s)" % f["paper"] if "paper" in f else "", "paper")
    groups = {}
    for scenario in qb.SCENARIOS:
        if qb.LAYOUT[scenario].get("z_comparison"):
            groups.setdefault(qb.LAYOUT[scenario]["z_comparison"], []).append(scenario)
    for name, members in groups.items():
        z_comparison(F, name, [s for s in members if s in runs], runs)
    return runs


def z_comparison(F, name, present, runs):
    """Height and position error of the scenarios whose [report] names the comparison `name`."""
    if len(present) < 2:
        qb.skip("%s z comparison" % name, "fewer than two of its runs")
        return
    fig, axes = plt.subplots(2, 1, figsize=(7, 4.6), sharex=True)
    for k, s in enumerate(present):
        T = runs[s]
        axes[0].plot(T.t, T["pz"], color="C%d" % k, label=s)
        axes[1].semilogy(T.t, np.where(np.linalg.norm(T.p - T.xd, axis=1) > 0,
                                       np.linalg.norm(T.p - T.xd, axis=1), np.nan), color="C%d" % k)
    ref = runs[present[0]]
    axes[0].plot(ref.t, ref["zd"], label="desired zd", **DESIRED_STYLE)
    axes[0].set_ylabel("z (m)")
    axes[1].set_ylabel("|p − xd| (m)")
    decorate_time_axes(axes, ref, run_windows(ref))
    axes[0].set_xlim(0, max(runs[s].t[-1] for s in present))
    axes[1].set_xlim(0, max(runs[s].t[-1] for s in present))
    axes[0].legend(loc="lower left", fontsize=7)
    fig.suptitle("%s: altitude and position error (shaded: thrust cut off)" % ", ".join(present), fontsize=9)
    fig.tight_layout()
    F.save(fig, "%s_z_comparison" % name, "paper", present[0],
           "Altitude z(t) and position error |p − xd| (log) of %s; thrust cut-off shaded."
           % ", ".join(present))


# ---------------------------------------------------------------------------
# Integrator figures

def slope_guides(ax, xs, ys, slopes):
    """A fan of dotted grey lines C·h^p from one point at the smallest step (the geometric
    mean of the errors there), labelled at the right end where they are well apart."""
    xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    if len(xs) == 0 or xs.min() == xs.max():
        return
    x0, x1 = xs.min(), xs.max()
    y0 = math.exp(np.mean(np.log(ys[xs == x0])))
    for p in slopes:
        xx = np.array([x0, x1])
        yy = y0 * (xx / x0) ** p
        ax.plot(xx, yy, color="0.5", linestyle=":", linewidth=1.0, label="_")
        ax.annotate("slope %g" % p, xy=(x1, yy[1]), xytext=(-2, 2), textcoords="offset points",
                    fontsize=6.5, color="0.3", ha="right", va="bottom")


def uncertainty_band(ax, u, ys):
    if u is None or u <= 0:
        return
    lo = min([u] + [y for y in ys if y > 0]) / 10.0
    ax.axhspan(lo, u, color="0.85", zorder=0, label="reference uncertainty")
    ax.set_ylim(bottom=lo)


def series(C, rows, x):
    """(x, error) of the rows with a positive error, in the rows' order (coarsest setting
    first), so that a line joins neighbouring settings even when wall times are noisy."""
    pts = [(r[x], r[C.metric]) for r in sorted(rows, key=qb.row_key)
           if qb.finite(r.get(x)) and qb.finite(r.get(C.metric)) and r[C.metric] > 0]
    return [a for a, _ in pts], [b for _, b in pts]


def fig_work_precision(F, C):
    rows = C.located()
    if not rows:
        qb.skip("work-precision of %s" % C.scenario, "no completed located rows")
        return
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    allys = []
    for name in C.integrators(rows):
        mine = [r for r in rows if r["integrator"] == name]
        st = qb.integrator_style(name)
        for ax, x in zip(axes, ("wall_s", "field_evals_total")):
            xs, ys = series(C, mine, x)
            allys += ys
            ax.loglog(xs, ys, marker=st["marker"], color=st["color"], markersize=4, label=name)
    for ax, xl in zip(axes, ("wall time (s)", "right-hand-side evaluations")):
        uncertainty_band(ax, C.u(), allys)
        ax.set_xlabel(xl)
    axes[0].set_ylabel(C.metric_label)
    axes[1].legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=7)
    fig.suptitle("%s: work–precision (events located; grey band: reference uncertainty %s %s)"
                 % (C.scenario, qb.fmt(C.u()), C.metric_unit), fontsize=9)
    fig.tight_layout()
    F.save(fig, "%s_work_precision" % C.scenario, "integrators", C.scenario,
           "%s: %s vs wall time and vs right-hand-side evaluations, one line per integrator (events "
           "located); the grey band is the reference uncertainty, below which errors are not resolved."
           % (C.scenario, C.metric_label))


def fig_order(F, C):
    rows = [r for r in C.located() if qb.is_fixed(r)]
    if not rows:
        qb.skip("order plot of %s" % C.scenario, "no fixed-step rows")
        return
    fig, ax = plt.subplots(figsize=(7, 4.6))
    allx, ally = [], []
    starred = False
    for name in C.integrators(rows):
        xs, ys = series(C, [r for r in rows if r["integrator"] == name], "dt")
        o, star = qb.fit_order(C, name)
        starred |= bool(star)
        st = qb.integrator_style(name)
        ax.loglog(xs, ys, marker=st["marker"], color=st["color"], markersize=4,
                  label="%s: p = %s%s (nominal %s)" % (name, "%.2f" % o if o is not None else "n/a", star,
                                                    qb.NOMINAL_ORDER.get(name, "?")))
        allx += xs
        ally += ys
    slope_guides(ax, allx, ally, [1, 3, 4])
    uncertainty_band(ax, C.u(), ally)
    ax.set_xlabel("step dt (s)")
    ax.set_ylabel(C.metric_label)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=7)
    note = " (* fitted here from the attitude error)" if starred else ""
    ax.set_title("%s: observed order, fixed-step methods, events located%s" % (C.scenario, note), fontsize=9)
    fig.tight_layout()
    F.save(fig, "%s_order" % C.scenario, "integrators", C.scenario,
           "%s: %s vs step for the fixed-step methods, with guide slopes 1, 3, 4; legend: fitted "
           "observed orders%s." % (C.scenario, C.metric_label,
                                   " (*: fitted here from the attitude error, compare.json fits the "
                                   "position error)" if starred else " from compare.json"))


def pick_setting(settings, kind, target):
    """Among settings 'kind=value', the value closest (in log) to target."""
    vals = sorted({qb.setting_value(s)[1] for s in settings if qb.setting_value(s)[0] == kind})
    vals = [v for v in vals if v > 0]
    if not vals:
        return None
    return min(vals, key=lambda v: (abs(math.log(v / target)), v))


def common_setting(ts, methods, kind, target):
    """A setting value present for every method in `methods` (located), closest to target."""
    sets = None
    for m in methods:
        s = {k[1] for k in ts if k[0] == m and k[2] == "located" and qb.setting_value(k[1])[0] == kind}
        sets = s if sets is None else sets & s
    if not sets:
        return None
    v = pick_setting(sets, kind, target)
    return next(s for s in sorted(sets) if qb.setting_value(s)[1] == v)


def fig_drift(F, C, ts):
    fixed = sorted({k[0] for k in ts if qb.setting_value(k[1])[0] == "dt" and k[2] == "located"},
                   key=qb.integrator_key)
    cvode = sorted({k[0] for k in ts if qb.setting_value(k[1])[0] == "tol" and k[2] == "located"},
                   key=qb.integrator_key)
    chosen = []
    dt = common_setting(ts, fixed, "dt", 0.005) if fixed else None
    if dt:
        chosen += [(m, dt) for m in fixed]
    tol = common_setting(ts, cvode, "tol", 1e-8) if cvode else None
    if tol:
        chosen += [(m, tol) for m in cvode]
    if not chosen:
        qb.skip("drift plot of %s" % C.scenario, "no common setting in timeseries.csv")
        return
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.2), sharex=True)
    for m, s in chosen:
        d = ts[(m, s, "located")]
        st = qb.integrator_style(m)
        for ax, col in zip(axes, ("orth", "qnorm")):
            ax.semilogy(d["t"], np.maximum(d[col], qb.CLIP_FLOOR), color=st["color"],
                        label="%s %s" % (m, s))
    axes[0].set_ylabel("|RᵀR − I|_F")
    axes[1].set_ylabel("||q| − 1|")
    axes[1].set_xlabel("t (s)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="center right", fontsize=7)
    fig.suptitle("%s: drift off the manifold (exact zeros drawn at %g)" % (C.scenario, qb.CLIP_FLOOR),
                 fontsize=9)
    fig.tight_layout(rect=(0, 0, 0.76, 1))
    F.save(fig, "%s_drift" % C.scenario, "integrators", C.scenario,
           "%s: orthonormality error |RᵀR − I|_F and quaternion norm error ||q| − 1| over time, fixed-step "
           "methods at %s and CVODE at %s (events located); values of exactly 0 are clipped to %g for the "
           "log axis." % (C.scenario, dt or "—", tol or "—", qb.CLIP_FLOOR))


def fig_events_order(F, C):
    naive = [r for r in C.rows if r["events"] == "naive" and r["status"] == "completed" and qb.is_fixed(r)]
    if not naive:
        return
    rows = [r for r in C.located() if qb.is_fixed(r)] + naive
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    allx, ally = [], []
    for name in C.integrators(rows):
        st = qb.integrator_style(name)
        for ev, ls, mfc in (("located", "-", st["color"]), ("naive", "--", "none")):
            xs, ys = series(C, [r for r in rows if r["integrator"] == name and r["events"] == ev], "dt")
            if not xs:
                continue
            o = C.order(name, ev)
            ax.loglog(xs, ys, linestyle=ls, marker=st["marker"], color=st["color"], markerfacecolor=mfc,
                      markersize=4, label="%s %s (p = %s)" % (name, ev, "%.2f" % o if o is not None else "n/a"))
            allx += xs
            ally += ys
    slope_guides(ax, allx, ally, [1, 4])
    uncertainty_band(ax, C.u(), ally)
    ax.set_xlabel("step dt (s)")
    ax.set_ylabel(C.metric_label)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=6.5)
    ax.set_title("%s: events located (solid) vs naive (dashed, open markers)" % C.scenario, fontsize=9)
    fig.tight_layout()
    F.save(fig, "%s_located_vs_naive" % C.scenario, "events", C.scenario,
           "%s: %s vs step with the switches located as events (solid) or seen by the right-hand side "
           "inside a step (naive, dashed); legend: observed orders from compare.json." % (C.scenario,
                                                                                          C.metric_label))


def fig_events_timeseries(F, C, ts, results):
    method = (qb.fixed_step("flat", 4) or [None])[0]  # rk4: the registry's first flat 4th-order method
    keys = [k for k in ts if k[0] == method]
    naive = {k[1] for k in keys if k[2] == "naive"}
    located = {k[1] for k in keys if k[2] == "located"}
    both = naive & located
    if not both:
        if naive:
            qb.skip("located-vs-naive time series of %s" % C.scenario, "no rk4 setting run both ways")
        return
    v = pick_setting(both, "dt", 0.003)
    s = next(x for x in sorted(both) if qb.setting_value(x)[1] == v)
    fig, ax = plt.subplots(figsize=(7.5, 3.4))
    for ev, colour in (("located", "C0"), ("naive", "C3")):
        d = ts[(method, s, ev)]
        ax.semilogy(d["t"], np.maximum(d["err_pos" if C.metric == "err_pos_max" else "err_att"],
                                       qb.CLIP_FLOOR), color=colour, label="%s %s %s" % (method, s, ev))
    traj = qb.load_trajectory(results, C.scenario)
    switches = [t for t, _ in traj.events()] if traj else []
    for t in switches:
        ax.axvline(t, color="0.4", linestyle=":", linewidth=0.8)
        ax.annotate("t = %g s" % t, xy=(t, 1.0), xycoords=("data", "axes fraction"), fontsize=6.5,
                    ha="left", va="top", color="0.3")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("position error (m)" if C.metric == "err_pos_max" else "attitude error (rad)")
    ax.legend(loc="lower right", fontsize=7)
    ax.set_title("%s: error over time, %s at %s, events located vs naive%s" % (
        C.scenario, method, s, " (dotted: switch times)" if switches else ""), fontsize=9)
    fig.tight_layout()
    F.save(fig, "%s_located_vs_naive_t" % C.scenario, "events", C.scenario,
           "%s: error against the reference over time for %s at %s with the switches located vs naive%s; "
           "exact zeros drawn at %g." % (C.scenario, method, s, "; dotted lines: the switch times %s s" %
                                         ", ".join("%g" % t for t in switches) if switches else "", qb.CLIP_FLOOR))


def integrator_figures(F, results):
    compares = qb.load_compares(results)
    if not compares:
        qb.skip("integrator figures", "no compare/*/compare.csv")
    for C in compares:
        fig_work_precision(F, C)
        fig_order(F, C)
        ts = qb.read_timeseries(C.timeseries_path) if C.timeseries_path else {}
        if ts:
            fig_drift(F, C, ts)
        else:
            qb.skip("drift plot of %s" % C.scenario, "no timeseries.csv")
        fig_events_order(F, C)
        if ts:
            fig_events_timeseries(F, C, ts, results)


# ---------------------------------------------------------------------------
# Lyapunov figures (scripts/plot_lyapunov.py does the drawing)

def lyapunov_figures(F, results):
    dirs = qb.lyapunov_dirs(results)
    if not dirs:
        qb.skip("Lyapunov figures", "no lyapunov/*/lyapunov.csv")
        return
    try:
        import plot_lyapunov as pl
    except (ImportError, SystemExit) as e:
        qb.skip("Lyapunov figures", "scripts/plot_lyapunov.py not importable: %s" % e)
        return
    for scenario in sorted(dirs):
        base, variants = dirs[scenario]
        try:
            if base:
                run = pl.Run(base, None)
                if run.functions:
                    name = "lyapunov_%s" % scenario
                    pl.plot_single(run, run.functions, qb.fig_path(results, name))
                    F.adopt(name, "lyapunov", scenario,
                            "%s: Lyapunov functions %s — V(t) (log) with events dotted and the fitted "
                            "exponential decay per event interval (red dashed), and V̇(t) from the model "
                            "with V̇ > 0 shaded." % (scenario, ", ".join(run.functions)))
            runs = ([pl.Run(base, None)] if base else []) + [pl.Run(d, None) for _, d in variants]
            if len(runs) >= 2:
                common = [f for f in runs[0].functions if all(f in r.functions for r in runs)]
                if common:
                    name = "lyapunov_%s_integrators" % scenario
                    pl.plot_overlay(runs, common, qb.fig_path(results, name))
                    F.adopt(name, "lyapunov_overlay", scenario, "%s: the same Lyapunov functions under %s."
                            % (scenario, ", ".join(r.label for r in runs)))
        except SystemExit as e:  # plot_lyapunov exits on unreadable input
            plt.close("all")
            qb.skip("Lyapunov figures of %s" % scenario, str(e))


# ---------------------------------------------------------------------------
# GTC's heading singularity (issue 14): heading/<policy>/cvode-bdf/

def rd_first_column(traj):
    """b1d = Rd e1 from the desired quaternion columns (Hamilton, scalar first)."""
    w, x, y, z = (traj[k] for k in ("qdw", "qdx", "qdy", "qdz"))
    return np.array([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)])


def heading_figures(F, results):
    base = os.path.join(results, "heading")
    runs = {}
    for policy in ("fail", "hold"):
        d = os.path.join(base, policy, "cvode-bdf")
        if os.path.isfile(os.path.join(d, "trajectory.csv")):
            runs[policy] = qb.Trajectory(d)
    if "hold" not in runs:
        qb.skip("heading figure", "no heading/hold/cvode-bdf/trajectory.csv")
        return
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 5.4), sharex=True)
    for i, (ax, label) in enumerate(zip(axes, ("b1d,x", "b1d,y", "b1d,z"))):
        for policy, style in (("hold", "-"), ("fail", "--")):
            if policy not in runs:
                continue
            T = runs[policy]
            keep = T.t <= 1.5
            ax.plot(T.t[keep], rd_first_column(T)[i][keep], style, lw=1.2,
                    label="%s (%s)" % (policy, T.summary.get("status", "?")))
        for e in runs["hold"].summary.get("events", []):
            if e.get("time", 9) <= 1.5:
                ax.axvline(e["time"], color="0.6", lw=0.8, ls=":")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="best")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle("helix_fast_start (cvode-bdf): desired heading axis b1d = Rd e1", fontsize=10)
    fig.tight_layout()
    F.save(fig, "heading_fast_start", "heading", "helix_fast_start",
           "helix_fast_start, CVODE BDF at 1e-12: the first column of the desired attitude Rd under "
           "`fail` (dashed, ends at heading_singular) and `hold` (solid), heading events dotted "
           "(hold, release, end of the return turn). Rows every 0.01 s plus one per event.")


# Hysteretic sign rule (docs/model.md §10, issue 13): hysteresis/ from the main job

HYST_RULES = [("none", "none (s = 1)", "C2"), ("memoryless", "memoryless s = sign(qe.w)", "C1"),
              ("hysteresis", "hysteresis, memory h", "C0")]


def cumulative_rotation(traj):
    w = np.linalg.norm(traj.vec("wx", "wy", "wz"), axis=1)
    return np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(traj.t))])


def hysteresis_figures(F, results):
    base = os.path.join(results, "hysteresis")
    spath = os.path.join(base, "study.json")
    if not os.path.isfile(spath):
        qb.skip("hysteresis figures", "no hysteresis/study.json")
        return
    study = qb.read_json(spath)
    runs = {}
    for rule, _, _ in HYST_RULES:
        for key in (rule, "noise_" + rule):
            d = os.path.join(base, key)
            if os.path.isfile(os.path.join(d, "trajectory.csv")):
                runs[key] = qb.Trajectory(d)
    delta = study.get("delta")
    jump = None
    h = runs.get("hysteresis")
    if h is not None:
        ev = [t for t, n in h.events() if n == "hysteresis_jump"]
        jump = ev[0] if ev else None

    # (1) The three rules without noise: qe.w, the applied sign, the rotation traversed.
    if all(r in runs for r, _, _ in HYST_RULES):
        fig, axes = plt.subplots(3, 1, figsize=(7.0, 6.2), sharex=True)
        for rule, label, colour in HYST_RULES:
            T = runs[rule]
            axes[0].plot(T.t, T["qew"], color=colour, label=label, linewidth=1.1)
            axes[1].step(T.t, T["h"], where="post", color=colour, label=label, linewidth=1.1)
            axes[2].plot(T.t, cumulative_rotation(T), color=colour, label=label, linewidth=1.1)
        if delta:
            for y in (delta, -delta):
                axes[0].axhline(y, **LIMIT_STYLE)
        axes[0].axhline(0.0, color="0.5", linewidth=0.6)
        if jump is not None:
            for ax in axes:
                ax.axvline(jump, color="C0", linestyle=":", linewidth=0.9)
        axes[0].set_ylabel("qe.w (as written)")
        axes[1].set_ylabel("applied sign h")
        axes[1].set_ylim(-1.3, 1.3)
        axes[2].set_ylabel("∫|Ω| dt (rad)")
        axes[2].set_xlabel("t (s)")
        axes[0].legend(fontsize=7, loc="lower right")
        axes[0].set_xlim(0, min(6.0, float(runs["hysteresis"].t[-1])))
        axes[0].set_title("attitude_hysteresis: the three sign rules (dotted: ±δ and the jump)", fontsize=9)
        fig.tight_layout()
        F.save(fig, "hysteresis_rules", "hysteresis", "attitude_hysteresis",
               "attitude_hysteresis (docs/model.md §10 S6) under the three sign rules, first 6 s: qe.w as written "
               "(sign-continuous), the sign the law applies to qe.xyz, and the rotation traversed ∫|Ω|dt. "
               "The hysteretic rule keeps h = +1 through 180° until qe.w = −δ (one located jump, dotted), the "
               "memoryless rule switches at qe.w = 0, `none` never switches and unwinds.")
    else:
        qb.skip("figure hysteresis_rules", "hysteresis/<rule>/trajectory.csv missing")

    # (2) With noise: the memoryless rule chatters, the hysteretic one does not.
    nm, nh = runs.get("noise_memoryless"), runs.get("noise_hysteresis")
    if nm is not None and nh is not None:
        noise = study.get("noise", {})
        counts = {r: noise.get(r, {}).get("sign_switches_between_rows") for r in ("memoryless", "hysteresis")}
        # Zoom on the memoryless switches (where qe.w crosses 0).
        hm = nm["h"]
        idx = np.nonzero(np.diff(hm) != 0)[0]
        if len(idx):
            t0, t1 = float(nm.t[idx[0]]), float(nm.t[idx[-1] + 1])
            pad = max(0.05, 0.2 * (t1 - t0))
            lo, hi = max(0.0, t0 - pad), t1 + pad
        else:
            lo, hi = 0.0, 1.0
        fig, axes = plt.subplots(2, 1, figsize=(7.0, 4.6), sharex=True)
        axes[0].plot(nm.t, nm["qew"], color="C1", label="memoryless (measured qe.w)", linewidth=1.0)
        axes[0].plot(nh.t, nh["qew"], color="C0", label="hysteresis (measured qe.w)", linewidth=1.0)
        axes[0].axhline(0.0, color="0.5", linewidth=0.6)
        if delta:
            for y in (delta, -delta):
                axes[0].axhline(y, **LIMIT_STYLE)
        axes[1].step(nm.t, hm, where="post", color="C1",
                     label="memoryless: %s switches" % counts["memoryless"], linewidth=1.0)
        axes[1].step(nh.t, nh["h"] * 0.9, where="post", color="C0",
                     label="hysteresis: %s switches (drawn at ±0.9)" % counts["hysteresis"], linewidth=1.0)
        axes[0].set_ylabel("qe.w (measured)")
        axes[1].set_ylabel("applied sign")
        axes[1].set_ylim(-1.3, 1.3)
        axes[1].set_xlabel("t (s)")
        axes[0].set_xlim(lo, hi)
        axes[0].legend(fontsize=7, loc="best")
        axes[1].legend(fontsize=7, loc="best")
        axes[0].set_title("attitude_hysteresis with %s" % noise.get("sensor", "noise"), fontsize=8)
        fig.tight_layout()
        F.save(fig, "hysteresis_noise", "hysteresis", "attitude_hysteresis",
               "attitude_hysteresis with attitude measurement noise (%s): the measured qe.w near the 180° "
               "surface and the sign each rule applies; switch counts over the whole 20 s run, between 1 ms "
               "rows (hysteresis/study.json)." % noise.get("sensor", ""))
    else:
        qb.skip("figure hysteresis_noise", "hysteresis/noise_*/trajectory.csv missing")

    # (3) The jump time per integrator.
    jumps = [j for j in study.get("jumps", []) if qb.finite(j.get("minus_cvode_bdf"))
             and j.get("integrator") != "cvode-bdf"]
    if jumps:
        fig, ax = plt.subplots(figsize=(7.0, 2.8))
        names = [j["integrator"] for j in jumps]
        vals = [max(abs(j["minus_cvode_bdf"]), 1e-17) for j in jumps]
        ax.bar(range(len(vals)), vals, color=[qb.integrator_style(n).get("color", "C0") for n in names])
        ax.set_yscale("log")
        ax.set_xticks(range(len(vals)))
        ax.set_xticklabels(names, rotation=40, ha="right", fontsize=7)
        ax.set_ylabel("|t_jump − t_jump(cvode-bdf)| (s)")
        ax.set_title("hysteresis_jump located by every integrator (adaptive at 1e-12, fixed-step at dt = 1e-3 "
                     "s, first order 1e-4 s)", fontsize=8)
        fig.tight_layout()
        F.save(fig, "hysteresis_jump_times", "hysteresis", "attitude_hysteresis",
               "The hysteresis jump of attitude_hysteresis as each integrator locates it, against CVODE BDF at "
               "rtol = atol = 1e-12 (values below 1e-17 drawn at 1e-17).")


def main(argv):
    global plt
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--results", help="results directory (runs/, compare/, lyapunov/, list.json)")
    ap.add_argument("--quick", action="store_true", help="smoke run: same figures, from whatever exists")
    ap.add_argument("--kinds", action="store_true", help="print the figure kinds a [report] table may name, then exit")
    ap.add_argument("--check", action="store_true",
                    help="check RESULTS/list.json's [report] tables against the figure kinds, then exit")
    args = ap.parse_args(argv)
    if args.kinds:
        print("\n".join(FIGURES))
        return 0
    if not args.results:
        ap.error("--results is required")
    if not os.path.isdir(args.results):
        sys.stderr.write("figures.py: %s is not a directory\n" % args.results)
        return 2
    if args.check and not os.path.exists(os.path.join(args.results, "list.json")):
        sys.stderr.write("figures.py: no %s to check\n" % os.path.join(args.results, "list.json"))
        return 2
    qb.load_registry(args.results)
    check_layout()
    if args.check:
        return 0
    _, plt = qb.require_matplotlib("figures.py")
    F = Figures(args.results)
    paper_figures(F, args.results)
    integrator_figures(F, args.results)
    lyapunov_figures(F, args.results)
    qbsweeps.figures(F, plt, args.results)
    heading_figures(F, args.results)
    hysteresis_figures(F, args.results)
    F.write_manifest()
    total = sum(os.path.getsize(qb.fig_path(args.results, e["name"])) for e in F.entries)
    qb.log("figures.py: %d figures, %.2f MB%s" % (len(F.entries), total / 1e6, " (quick)" if args.quick else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
