"""The integrators compared on each scenario (compare/<scenario>/: compare.csv,
compare.json, timeseries.csv): work–precision, observed order, drift off the
manifold, events located vs naive, and the report section "Integrators".
A study module (scripts/qbstudies.py): figures(F, plt, results),
section(R, results).
"""

import math

import numpy as np

import qbplot as qb
from qbplot import err_text, table

fmt = qb.fmt
plt = None  # matplotlib.pyplot, set by figures()
TARGETS = [1e-4, 1e-6, 1e-8]
SO3_TOL = 1e-12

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
    names = C.integrators(rows)
    panels = qb.work_precision_rows(names)
    columns = [("wall_s", "wall time (s)"), ("field_evals_total", "right-hand-side evaluations")]
    curves = {(n, x): series(C, [r for r in rows if r["integrator"] == n], x) for n in names for x, _ in columns}
    allys = [y for (_, _), (_, ys) in curves.items() for y in ys]
    fig = qb.work_precision_grid(
        plt, panels, curves, columns, C.metric_label,
        "%s: work–precision by family (events located; faint: the other rows; grey band: reference "
        "uncertainty %s %s)" % (C.scenario, qb.fmt(C.u()), C.metric_unit),
        markers={n: qb.integrator_style(n)["marker"] for n in names},
        decorate=lambda ax: uncertainty_band(ax, C.u(), allys))
    F.save(fig, "%s_work_precision" % C.scenario, "integrators", C.scenario,
           "%s: %s vs wall time (left) and vs right-hand-side evaluations (right), events located; one row per "
           "family of integrators (%s), each method named at its finest setting, the other rows' methods faint "
           "behind for comparison; the grey band is the reference uncertainty, below which errors are not "
           "resolved." % (C.scenario, C.metric_label, "; ".join(title for title, _ in panels)), octree=True)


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


def figures(F, pyplot, results):
    global plt
    plt = pyplot
    integrator_figures(F, results)


# ---------------------------------------------------------------------------
# The report section

def reached(C, target):
    """Located completed rows whose error is at most target (a row below the uncertainty
    reaches any target above the uncertainty)."""
    return [r for r in C.located() if qb.finite(r.get(C.metric)) and r[C.metric] <= target]


def describe(r, C, what):
    cost = ("%s evaluations" % int(r["field_evals_total"])) if what == "field_evals_total" else ("%s s" % fmt(r["wall_s"]))
    return "%s %s (%s, error %s %s)" % (r["integrator"], qb.setting_label(r), cost,
                                        err_text(C, r, C.metric), C.metric_unit)


def single_axis(traj):
    """'x', 'y' or 'z' when only that body-rate component is ever nonzero, else None."""
    if traj is None or not traj.has("wx", "wy", "wz"):
        return None
    nz = [a for a in "xyz" if np.any(traj["w" + a] != 0)]
    return nz[0] if len(nz) == 1 else None


def findings(R, C, runs):
    unit = C.metric_unit
    u = C.u()
    lines = []
    # 1. cheapest way to each accuracy target
    for target in TARGETS:
        label = "%s %s" % (fmt(target), unit)
        if u is not None and target <= u:
            lines.append("Accuracy %s: not resolvable here (the reference uncertainty is %s %s)."
                         % (label, fmt(u), unit))
            continue
        rows = reached(C, target)
        if not rows:
            lines.append("Accuracy %s: no run reached it." % label)
            continue
        by_evals = min(rows, key=lambda r: (r["field_evals_total"], r["wall_s"], qb.row_key(r)))
        by_wall = min(rows, key=lambda r: (r["wall_s"], r["field_evals_total"], qb.row_key(r)))
        lines.append("Accuracy %s: fewest right-hand-side evaluations: %s; least wall time: %s."
                     % (label, describe(by_evals, C, "field_evals_total"), describe(by_wall, C, "wall_s")))
    # 2. Lie-group 4th order vs flat rk4 at equal dt (from the registry: the
    # group methods of order 4 against the first flat one of order 4)
    fixed = [r for r in C.located() if qb.is_fixed(r)]
    flat4 = (qb.fixed_step("flat", 4) or [None])[0]
    rk4 = {r["dt"]: r for r in fixed if r["integrator"] == flat4 and C.resolved(r)}
    axis = single_axis(runs.get(C.scenario))
    for other in qb.fixed_step("group", 4):
        ratios = sorted(rk4[r["dt"]][C.metric] / r[C.metric] for r in fixed
                        if r["integrator"] == other and r["dt"] in rk4 and C.resolved(r) and r[C.metric] > 0)
        if ratios:
            med = float(np.median(ratios))
            same = 1 / 1.1 <= med <= 1.1
            lines.append("%s vs %s at equal dt: %s's error / %s's error has median %s over %d steps "
                         "(range %s–%s): %s is %s%s." % (
                             other, flat4, flat4, other, fmt(med), len(ratios), fmt(ratios[0]), fmt(ratios[-1]), other,
                             "as accurate (within 10%)" if same else
                             ("%s× more accurate" % fmt(med)) if med > 1 else
                             ("%s× less accurate" % fmt(1 / med)),
                             (" (in this scenario's default run only Ω_%s is ever nonzero: the rotation is about "
                              "one fixed body axis)" % axis) if axis and same else ""))
    # 3. staying on SO(3)
    worst = {}
    for r in C.located():
        if qb.finite(r.get("orth_max")):
            worst[r["integrator"]] = max(worst.get(r["integrator"], 0.0), r["orth_max"])
    on = [m for m in sorted(worst, key=qb.integrator_key) if worst[m] < SO3_TOL]
    off = [m for m in sorted(worst, key=qb.integrator_key) if worst[m] >= SO3_TOL]
    if worst:
        lines.append("On SO(3) (max |RᵀR − I|_F < %g over all their runs): %s. Off it: %s." % (
            SO3_TOL, ", ".join(on) or "none",
            ", ".join("%s (up to %s)" % (m, fmt(worst[m])) for m in off) or "none"))
    # the flat fixed-step methods of orders 1 and 4 (euler, rk4)
    for m in [(qb.fixed_step("flat", k) or [None])[0] for k in (1, 4)]:
        mine = [r for r in fixed if r["integrator"] == m and qb.finite(r.get("orth_max"))]
        if len(mine) >= 1:
            a, b = mine[0], mine[-1]  # coarsest, finest
            lines.append("%s drifts off SO(3) by max |RᵀR − I|_F = %s at dt = %g and %s at dt = %g; "
                         "||q| − 1| reaches %s and %s." % (m, fmt(a["orth_max"]), a["dt"], fmt(b["orth_max"]),
                                                          b["dt"], fmt(a["qnorm_max"]), fmt(b["qnorm_max"])))
    R.add("**Findings** (computed from compare.csv/compare.json):")
    R.add()
    for line in lines:
        R.add("- " + line)
    R.add()


def order_table(R, C):
    names = [m for m in C.integrators([r for r in C.rows if qb.is_fixed(r)])]
    if not names:
        return
    naive = any(r["events"] == "naive" for r in C.rows)
    rows = []
    for m in names:
        o, star = qb.fit_order(C, m)
        info = C.orders.get(m, {}) or {}
        nominal = qb.NOMINAL_ORDER.get(m)
        verdict = "—"
        if o is not None and nominal is not None:
            verdict = "as nominal" if abs(o - nominal) <= 0.3 else "differs by %s" % fmt(o - nominal)
        elif o is None:
            verdict = info.get("note", "not enough points in the asymptotic range") or "—"
        hr = info.get("h_range")
        row = [m, nominal if nominal is not None else "—", ("%.2f%s" % (o, star)) if o is not None else "n/a",
               info.get("points", "—"), ("%g–%g" % tuple(hr)) if hr else "—", verdict]
        if naive:
            on = C.order(m, "naive")
            row.append("%.2f" % on if on is not None else "n/a")
        rows.append(row)
    headers = ["integrator", "nominal order", "observed", "points", "dt range", "verdict"]
    if naive:
        headers.append("observed, naive events")
    R.add("Observed orders (compare.json: %s):" % C.meta.get("asymptotic_range", "see compare.json"))
    R.add()
    R.add(table(headers, rows))
    R.add()
    if any(qb.fit_order(C, m)[1] for m in names):
        R.add("*: compare.json fits the position error, which is zero in this attitude-only scenario; the "
              "order shown is fitted here from err_att_max by the same rule.")
        R.add()


def naive_findings(R, C):
    naive = [r for r in C.rows if r["events"] == "naive" and r["status"] == "completed"]
    if not naive:
        return
    located = {(r["integrator"], r["dt"] if qb.is_fixed(r) else r["rtol"]): r for r in C.located()}
    rows = []
    for m in C.integrators(naive):
        mine = [r for r in naive if r["integrator"] == m]
        common = [(r, located[(m, r["dt"] if qb.is_fixed(r) else r["rtol"])]) for r in mine
                  if (m, r["dt"] if qb.is_fixed(r) else r["rtol"]) in located]
        if not common:
            continue
        nr, lr = min(common, key=lambda p: p[0]["dt"] if qb.is_fixed(p[0]) else p[0]["rtol"])
        ratio = nr[C.metric] / lr[C.metric] if lr[C.metric] > 0 else float("inf")
        ol, on = C.order(m), C.order(m, "naive")
        rows.append([m, qb.setting_label(nr), err_text(C, lr, C.metric), err_text(C, nr, C.metric),
                     fmt(ratio) if C.resolved(lr) else "> %s" % fmt(nr[C.metric] / C.u()) if C.u() else "—",
                     "%.2f" % ol if ol is not None else "n/a", "%.2f" % on if on is not None else "n/a"])
    if not rows:
        return
    R.add("**Located vs naive events** (naive: the right-hand side switches inside a step, as the paper's "
          "Algorithm 4 does), at the smallest setting run both ways:")
    R.add()
    R.add(table(["integrator", "setting", "error located (%s)" % C.metric_unit,
                 "error naive (%s)" % C.metric_unit, "naive / located", "order located", "order naive"], rows))
    R.add()
    drops = [r for r in rows if r[5] != "n/a" and r[6] != "n/a"]
    if drops:
        R.add("In words: " + "; ".join("%s's observed order goes from %s (located) to %s (naive), and at %s its "
                                       "error is %s× larger" % (r[0], r[5], r[6], r[1], r[4]) for r in drops)
              + ".")
        R.add()


def compare_table(R, C):
    att_only = C.metric == "err_att_max"
    headers = ["integrator", "setting", "events"] + ([] if att_only else ["err_pos_max (m)"]) + \
        ["err_att_max (rad)", "orth_max", "qnorm_max", "wall_s", "field_evals_total", "steps", "observed order", "status"]
    rows = []
    shown = set()
    for r in C.rows:
        key = (r["integrator"], r["events"])
        order = ""
        if key not in shown and qb.is_fixed(r):
            shown.add(key)
            if r["events"] == "located":
                o, star = qb.fit_order(C, r["integrator"])
            else:
                o, star = C.order(r["integrator"], r["events"]), ""
            order = ("%.2f%s" % (o, star)) if o is not None else "n/a"
        status = r.get("status", "?")
        if status != "completed":
            status = "%s: %s" % (status, r.get("reason") or "no reason given")
        cells = [r["integrator"], qb.setting_label(r), r["events"]]
        if not att_only:
            cells.append(err_text(C, r, "err_pos_max"))
        cells += [err_text(C, r, "err_att_max"), fmt(r.get("orth_max")), fmt(r.get("qnorm_max")),
                  fmt(r.get("wall_s")), "%d" % r["field_evals_total"] if qb.finite(r.get("field_evals_total")) else "—",
                  "%d" % r["steps"] if qb.finite(r.get("steps")) else "—", order, status]
        rows.append(cells)
    R.add(table(headers, rows))
    R.add()
    R.add("\"< u\": below the reference uncertainty u, i.e. not resolved. orth_max = max |RᵀR − I|_F, "
          "qnorm_max = max ||q| − 1|. The observed order is given on the first row of each method.")
    R.add()


def integrators_section(R, compares, runs):
    R.add("## Integrators")
    R.add()
    if not compares:
        R.skip("integrators", "no compare/*/compare.csv")
        R.add("No comparison was run.")
        R.add()
        return
    for name in sorted(compares, key=qb.scenario_key):
        C = compares[name]
        R.add("### %s" % name)
        R.add()
        ref = C.meta.get("reference", {}) or {}
        cc = C.meta.get("cross_check", {}) or {}
        if not C.reference_available:
            R.add("No reference solution is available for this scenario (reference status: %s); errors are "
                  "not shown." % ref.get("status", "?"))
        else:
            R.add("Reference: %s at rtol = atol = %s, events %s (%s). Cross-check: %s at dt = %s (%s). Their "
                  "largest disagreement on the output grid is the reference uncertainty: position %s m, attitude "
                  "%s rad, velocity %s m/s; errors below it are printed as \"< u\"." % (
                      ref.get("integrator", "?"), fmt(ref.get("tol")), ref.get("events", "?"),
                      ref.get("status", "?"), cc.get("integrator", "?"), fmt(cc.get("dt")), cc.get("status", "?"),
                      fmt(C.uncertainty.get("err_pos_max")), fmt(C.uncertainty.get("err_att_max")),
                      fmt(C.uncertainty.get("err_vel_max"))))
        R.add()
        if C.metric == "err_att_max":
            R.add("Attitude-only scenario: accuracy is judged by the attitude error err_att_max (rad).")
            R.add()
        compare_table(R, C)
        failed = [r for r in C.rows if r.get("status") != "completed"]
        if failed:
            R.add("Failed runs: " + "; ".join("%s %s %s: %s" % (r["integrator"], qb.setting_label(r), r["events"],
                                                                 r.get("reason") or "no reason given")
                                               for r in failed) + ".")
            R.add()
        if C.reference_available:
            findings(R, C, runs)
            order_table(R, C)
            naive_findings(R, C)
        R.embed("integrators", name)
        R.embed("events", name)


def section(R, results):
    integrators_section(R, R.compares, R.runs)
