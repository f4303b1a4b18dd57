"""The scenarios the seed paper simulates: their figures (the `[report]` table
of each scenario file names them) and the report section "Scenarios
reproduced" (what the scenario's `[expect]` table expects against what its
default run, runs/<scenario>/, shows).  A study module (scripts/qbstudies.py):
figures(F, plt, results), section(R, results).
"""

import math
import os
import sys

import numpy as np

import qbplot as qb
from qbplot import Ctx, DESIRED_STYLE, LIMIT_STYLE, REPO, err_text, simpson, table

fmt = qb.fmt
plt = None  # matplotlib.pyplot, set by figures()

SHADES = [  # column, label, colour: the windows shaded on every time plot of a run
    ("thrust_cut", "thrust cut off", "0.6"),
    ("sat_f", "thrust saturated", "C1"),
    ("sat_torque", "torque saturated", "C4"),
]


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


def figures(F, pyplot, results):
    global plt
    plt = pyplot
    paper_figures(F, results)


# ---------------------------------------------------------------------------
# The report section: each scenario's [expect] checks against its default run

def dist_to(traj, target, t=None):
    d = np.linalg.norm(traj.p - np.asarray(target, dtype=float), axis=1)
    return d if t is None else float(d[traj.index_at(t)])


def ex_norm(traj):
    return np.linalg.norm(traj.p - traj.xd, axis=1)


def roll_deg(traj, unwrap=False):
    r = traj.euler()[0]
    return np.degrees(np.unwrap(r) if unwrap else r)


def vq_series(traj, ctx):
    c = traj.c
    dot = np.abs(c["qw"] * c["qdw"] + c["qx"] * c["qdx"] + c["qy"] * c["qdy"] + c["qz"] * c["qdz"])
    w = traj.vec("wx", "wy", "wz")
    return 2 * ctx.kq * (1 - dot) + 0.5 * np.einsum("ni,ij,nj->n", w, ctx.J, w)


def window(traj, t0, t1):
    return (traj.t >= t0 - 1e-12) & (traj.t <= t1 + 1e-12)


def cut_window(traj, ctx):
    """The thrust cut-off window: the scenario's [cutoff], else the rows with thrust_cut = 1."""
    if ctx.cutoff:
        return ctx.cutoff
    w = traj.windows("thrust_cut")
    return w[0] if w else None


def qe_angle_deg(traj, k=-1):
    c = traj.c
    v = math.sqrt(c["qex"][k] ** 2 + c["qey"][k] ** 2 + c["qez"][k] ** 2)
    return math.degrees(2 * math.atan2(v, abs(c["qew"][k])))


def max_torque(traj):
    return float(np.max(np.abs(traj.vec("Mx", "My", "Mz"))))


def ex_decay_rate(traj, t0):
    """Decay rate of |ex| (1/s): log-linear fit over t >= t0."""
    sel = window(traj, t0, traj.t[-1]) & (ex_norm(traj) > 0)
    if sel.sum() < 2:
        return None
    return float(-np.polyfit(traj.t[sel], np.log(ex_norm(traj)[sel]), 1)[0])


def ballistic_residual(traj, ctx):
    w = cut_window(traj, ctx)
    if not w:
        return None
    i0, i1 = traj.index_at(w[0]), traj.index_at(w[1])
    T = traj.t[i1] - traj.t[i0]
    p0, v0 = traj.p[i0], traj.v[i0]
    pe = p0 + T * v0 - 0.5 * ctx.g * T * T * np.array([0, 0, 1.0])
    ve = v0 - ctx.g * T * np.array([0, 0, 1.0])
    return float(max(np.linalg.norm(traj.p[i1] - pe), np.linalg.norm(traj.v[i1] - ve)))


def z_drop(traj, ctx):
    w = cut_window(traj, ctx)
    if not w:
        return None
    return traj.at("pz", w[0]) - traj.at("pz", w[1])


def roll_range_after(traj, t0):
    r = roll_deg(traj, unwrap=True)[traj.t > t0]
    return float(r.max() - r.min()) if len(r) else None


def max_roll_lag(traj, t0, t1):
    act, des = qb.euler_deg(traj)
    sel = window(traj, t0, t1)
    return float(np.max(np.abs(act[0][sel] - des[0][sel]))) if sel.any() else None


# Each metric: value(traj, ctx, check) -> float; `check` is the [[expect.check]]
# entry (its t, window, point, z parameters), as list.json carries it.
def _t(e):
    return float(e["t"])


def _point(e):
    return e["point"]


def _window(e):
    return e["window"]


METRICS = {
    "ex_norm_initial": lambda T, c, e: float(ex_norm(T)[0]),
    "ex_norm_final": lambda T, c, e: float(ex_norm(T)[-1]),
    "ex_decay_rate": lambda T, c, e: ex_decay_rate(T, _t(e)),
    "roll_initial": lambda T, c, e: float(roll_deg(T)[0]),
    "roll_at": lambda T, c, e: float(roll_deg(T)[T.index_at(_t(e))]),
    "roll_turned": lambda T, c, e: float(roll_deg(T, True)[-1] - roll_deg(T, True)[0]),
    "roll_max_unwrapped": lambda T, c, e: float(roll_deg(T, True).max()),
    "roll_range_after": lambda T, c, e: roll_range_after(T, _t(e)),
    "roll_lag_max": lambda T, c, e: max_roll_lag(T, *_window(e)),
    "yaw_turned": lambda T, c, e: float(np.degrees(np.unwrap(T.euler()[2]))[-1] - np.degrees(T.euler()[2][0])),
    "z_at": lambda T, c, e: T.at("pz", _t(e)),
    "abs_y_at": lambda T, c, e: abs(T.at("py", _t(e))),
    "abs_x_max": lambda T, c, e: float(np.max(np.abs(T["px"]))),
    "altitude_lost": lambda T, c, e: float(float(e["z"]) - T["pz"].min()),
    "distance_at": lambda T, c, e: dist_to(T, _point(e), _t(e)),
    "distance_max": lambda T, c, e: float(dist_to(T, _point(e))[window(T, *_window(e))].max()),
    "z_drop_cutoff": lambda T, c, e: z_drop(T, c),
    "ballistic_residual": lambda T, c, e: ballistic_residual(T, c),
    "torque_max": lambda T, c, e: max_torque(T),
    "thrust_max": lambda T, c, e: float(T["f"].max()),
    "attitude_error_final": lambda T, c, e: qe_angle_deg(T),
    "vq_initial": lambda T, c, e: float(vq_series(T, c)[0]),
    "vq_final": lambda T, c, e: float(vq_series(T, c)[-1]),
    "vq_max_rise": lambda T, c, e: float(max(0.0, np.max(np.diff(vq_series(T, c))))),
    "vq_energy_residual": lambda T, c, e: float(vq_series(T, c)[0] - vq_series(T, c)[-1]
                                                - simpson(T.t, c.kOmega * np.sum(T.vec("wx", "wy", "wz") ** 2, axis=1))),
    "hysteresis_jumps": lambda T, c, e: float(len(hyst_jumps(T))),
    "hysteresis_jump_time": lambda T, c, e: hyst_jumps(T)[0],
    "completed": lambda T, c, e: 1.0 if T.summary.get("status") == "completed" else 0.0,
}


def agrees(e, v):
    """The check's predicate on v (scenarios/SCHEMA.md "Experiment"): True, False, or
    None when the check states no number."""
    tests = []
    if "value" in e:
        tests.append(abs(v - e["value"]) < e["tolerance"])
    if "below" in e:
        tests.append(v < e["below"])
    if "at_most" in e:
        tests.append(v <= e["at_most"] + e.get("tolerance", 0.0))
    if "at_least" in e:
        tests.append(v >= e["at_least"])
    return all(tests) if tests else None


# Each scenario's [expect] table (scenarios/SCHEMA.md "Experiment"), as
# `quadbench list --json` exports it into RESULTS/list.json: the scenario file
# is the one place saying which checks a scenario has and what docs/model.md expects;
# METRICS above computes them.
EXPECT = {}


def load_expectations(results):
    path = os.path.join(results, "list.json")
    if not os.path.exists(path):
        return  # load_registry has said so
    for s in qb.read_json(path)["scenarios"]:
        if "expect" not in s:
            continue
        unknown = [c["metric"] for c in s["expect"].get("checks", []) if c["metric"] not in METRICS]
        if unknown:
            sys.stderr.write("report.py: scenarios/%s.toml: [[expect.check]] metric %s is not one report.py "
                             "computes (known: %s)\n" % (s["name"], ", ".join(repr(u) for u in unknown),
                                                         ", ".join(sorted(METRICS))))
            sys.exit(2)
        EXPECT[s["name"]] = s["expect"]


def run_line(traj):
    s = traj.summary
    st = s.get("settings", {})
    integ = s.get("integrator", "?")
    setting = ("rtol = atol = %s" % fmt(st.get("rtol"))) if integ.startswith("cvode") else \
        ("dt = %s" % fmt(st.get("dt")))
    c = s.get("counters", {})
    return ("Run: %s, %s, events %s; status %s; %s steps, %s right-hand-side evaluations, %d events, "
            "%s s wall." % (integ, setting, st.get("events", "?"), s.get("status", "?"), c.get("steps", "?"),
                            c.get("field_evals_total", "?"), len(s.get("events", [])), fmt(s.get("wall_seconds"))))


def integration_error_note(R, scenario, traj, compares, failed_ex=False):
    """When a compare of this scenario ran the same integrator and setting as the default
    run, say how large the run's own integration error is (it bounds what the table can show)."""
    C = compares.get(scenario)
    if not C:
        return
    st = traj.summary.get("settings", {})
    integ = traj.summary.get("integrator")
    for r in C.located():
        same = r["integrator"] == integ and (
            (qb.is_fixed(r) and abs(r["dt"] - st.get("dt", -1)) <= 1e-15) or
            (not qb.is_fixed(r) and qb.finite(r.get("rtol")) and abs(r["rtol"] - st.get("rtol", -1)) <= 1e-20))
        if same and qb.finite(r.get(C.metric)):
            R.add("This run's own integration error, from the comparison against the reference "
                  "(compare/%s, %s at %s): %s %s %s." % (scenario, integ, qb.setting_label(r), C.metric_label
                                                       .replace(" (%s)" % C.metric_unit, ""),
                                                       err_text(C, r, C.metric), C.metric_unit))
            ef = r.get("err_pos_final")
            ex = float(ex_norm(traj)[-1]) if traj.is_full else 0.0
            if C.metric == "err_pos_max" and qb.finite(ef) and ef >= 0.01 * ex:
                R.add("Its position error at the final time is %s m, so the exact solution's |ex(T)| lies in "
                      "[%s, %s] m (this run shows %s m)%s." % (
                          fmt(ef), fmt(max(ex - ef, 0.0)), fmt(ex + ef), fmt(ex),
                          "; the ✗ on |ex| above may then be the integrator's, not the controller's"
                          if failed_ex and ef >= 0.1 * ex else ""))
            R.add()
            return


def scenarios_section(R, runs, compares):
    R.add("## Scenarios reproduced")
    R.add()
    R.add("Each table compares what docs/model.md §6 (and §3.1, §4) expects with what the default run of the scenario "
          "(runs/<scenario>/) shows. \"agrees\" is computed: ✓ within the stated value, ✗ outside it, — when "
          "docs/model.md states no number.")
    R.add()
    for scenario in sorted(set(list(runs) + list(EXPECT)), key=qb.scenario_key):
        if scenario not in runs:
            R.skip("scenario %s" % scenario, "no runs/%s/trajectory.csv" % scenario)
            continue
        traj = runs[scenario]
        ctx = Ctx(traj)
        R.add("### %s" % scenario)
        R.add()
        expect = EXPECT.get(scenario, {})
        if expect.get("text"):
            R.add(expect["text"])
            R.add()
        R.add(run_line(traj))
        R.add()
        rows = []
        for check in expect.get("checks", []):
            quantity, unit = check["quantity"], check.get("unit", "")
            try:
                v = METRICS[check["metric"]](traj, ctx, check)
            except (KeyError, IndexError, ValueError) as e:
                v = None
                R.skip("%s: %s" % (scenario, quantity), "cannot compute: %s" % e)
            ok = agrees(check, v) if v is not None else None
            verdict = "—" if ok is None else ("✓" if ok else "✗")
            rows.append((quantity, check["expected"], ("%s %s" % (fmt(v), unit)).strip() if v is not None else "n/a",
                         verdict))
        if rows:
            R.add(table(["quantity", "expected (docs/model.md)", "ours", "agrees"], rows))
            R.add()
        if not ctx.from_toml and any(c["metric"].startswith("vq_") for c in expect.get("checks", [])):
            R.add("(Gains and inertia: the scenario TOML could not be read; the paper's values (docs/model.md §6) were used.)")
            R.add()
        failed_ex = any(r[0].startswith("|ex") and r[3] == "✗" for r in rows)
        integration_error_note(R, scenario, traj, compares, failed_ex)
        R.embed("paper", scenario)
    R.embed("paper")  # what is left (the hybrid comparison when its scenario was not run)


def hyst_jumps(traj):
    return [t for t, n in traj.events("state") if n == "hysteresis_jump"]


def section(R, results):
    load_expectations(results)
    scenarios_section(R, R.runs, R.compares)
