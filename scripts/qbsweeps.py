"""Figures and the REPORT.md section of the sweeps (docs/model.md §14), from the files
`quadbench sweep` / `quadbench reproduce` write: DIR/sweeps/<name>/sweep.csv,
sweep.json, and DIR/sweeps/scaling.json (the thread-scaling measurement).

What is drawn follows the sweep's structure, not its name, so a new sweep
file gets the figures its design calls for without an edit here:
  - a `[bins]` table          -> success rate per bin with Wilson 95 % intervals;
  - a `uniform_so3` entry     -> the rotation axes of the failed samples;
  - an initial-angle grid     -> rotation traversed vs initial angle, one series
                                 per value of the other grid entries;
  - two numeric grid entries  -> a success map over the grid.
A study module (scripts/qbstudies.py): figures(F, plt, results), section(R, results),
headlines(results).
"""

import math
import os

import numpy as np

import qbplot as qb

ANGLE_COLUMN = "initial.attitude.angle_deg"  # written by the sweep runner for attitudes


class Sweep:
    def __init__(self, directory):
        self.dir = directory
        self.json = qb.read_json(os.path.join(directory, "sweep.json"))
        self.cols = qb.read_columns(os.path.join(directory, "sweep.csv"))
        self.name = self.json["sweep"]
        self.n = len(self.cols["index"])

    def vary(self, distribution):
        return [v for v in self.json["vary"] if v["distribution"] == distribution]

    def grids(self):
        return self.vary("grid")

    def success(self):
        return self.cols["success"] == 1.0

    def completed(self):
        return self.cols["status"] == "completed"


def load_sweeps(results):
    root = os.path.join(results, "sweeps")
    if not os.path.isdir(root):
        return []
    out = []
    for name in sorted(os.listdir(root)):
        d = os.path.join(root, name)
        if os.path.isfile(os.path.join(d, "sweep.json")) and os.path.isfile(os.path.join(d, "sweep.csv")):
            out.append(Sweep(d))
    return out


def label_of(values):
    return ", ".join("%s = %s" % (k.split(".")[-1], v) for k, v in values.items())


def is_numeric(values):
    try:
        [float(v) for v in values]
        return True
    except (TypeError, ValueError):
        return False


# ---------------------------------------------------------------------------
# Figures

def fig_bins(F, plt, S):
    bins = S.json["overall"].get("bins")
    if not bins:
        return
    groups = [("all samples", bins)]
    for c in S.json.get("cells", []):
        if c.get("bins"):
            groups.append((label_of(c["values"]), c["bins"]))
    fig, ax = plt.subplots(figsize=(6.5, 3.0))
    width = 0.8 / len(groups)
    for g, (label, bs) in enumerate(groups):
        x = np.arange(len(bs)) + (g - (len(groups) - 1) / 2) * width
        rate = np.array([b["rate"] if b["rate"] is not None else np.nan for b in bs], dtype=float)
        lo = np.array([b["wilson95"][0] for b in bs])
        hi = np.array([b["wilson95"][1] for b in bs])
        ax.errorbar(x, rate, yerr=[np.maximum(rate - lo, 0), np.maximum(hi - rate, 0)], fmt="o", ms=3,
                    capsize=2, label=label)
        if g == 0:
            for xi, b in zip(x, bs):
                ax.annotate("n=%d" % b["samples"], (xi, 0.0), textcoords="offset points", xytext=(0, 3),
                            ha="center", fontsize=6)
    ax.set_xticks(np.arange(len(bins)))
    ax.set_xticklabels(["%g–%g" % (b["from"], b["to"]) for b in bins], rotation=30)
    column = S.json.get("bins_column", ANGLE_COLUMN)
    ax.set_xlabel(column + " bin")
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.02, 1.05)
    if len(groups) > 1:
        ax.legend(loc="lower left")
    ax.set_title("%s: success rate per bin (Wilson 95 %% intervals)" % S.name)
    fig.tight_layout()
    F.save(fig, "sweep_%s_success" % S.name, "sweeps", S.name,
           "%s: success rate per bin of the initial error angle, with Wilson 95 %% intervals and the number "
           "of samples per bin; %d samples (%s)." % (S.name, S.n, S.json["description"]))


def fig_failure_axes(F, plt, S):
    if not S.vary("uniform_so3"):
        return
    key = S.vary("uniform_so3")[0]["key"]
    ax_cols = [key + ".axis." + c for c in "xyz"]
    if not all(c in S.cols for c in ax_cols) or ANGLE_COLUMN not in S.cols:
        return
    x, y, z = (S.cols[c] for c in ax_cols)
    angle = S.cols[ANGLE_COLUMN]
    failed = ~S.success()
    fig, axes = plt.subplots(1, 2, figsize=(7.0, 3.0))
    # The axis on the unit sphere as (azimuth, z): an equal-area projection
    # (Lambert cylindrical), so uniform axes fill the panel uniformly.
    az = np.degrees(np.arctan2(y, x))
    axes[0].scatter(az[~failed], z[~failed], s=1, c="0.8", label="success", rasterized=True)
    sc = axes[0].scatter(az[failed], z[failed], s=6, c=angle[failed], cmap="viridis", vmin=0, vmax=180,
                         label="failure")
    axes[0].set_xlabel("axis azimuth atan2(y, x) (deg)")
    axes[0].set_ylabel("axis z")
    axes[0].set_xlim(-180, 180)
    axes[0].set_ylim(-1, 1)
    axes[0].legend(loc="lower left", markerscale=2)
    fig.colorbar(sc, ax=axes[0], label="initial angle (deg)")
    axes[0].set_title("failed samples' rotation axes (%d of %d)" % (int(failed.sum()), S.n))
    edges = np.linspace(0, 180, 37)
    axes[1].hist(angle, bins=edges, color="0.7", label="all")
    axes[1].hist(angle[failed], bins=edges, color="C3", label="failed")
    theta = np.radians(edges)
    expected = np.diff(theta - np.sin(theta)) / math.pi * S.n  # density (1 − cos θ)/π on [0, π]
    axes[1].step(edges[1:], expected, where="pre", color="k", linewidth=0.8, label="uniform SO(3)")
    axes[1].set_yscale("log")
    axes[1].set_xlabel("initial error angle (deg)")
    axes[1].set_ylabel("samples per 5° bin")
    axes[1].legend(loc="upper left")
    fig.tight_layout()
    F.save(fig, "sweep_%s_failures" % S.name, "sweeps", S.name,
           "%s: left, the rotation axes of the initial attitudes (equal-area projection: azimuth vs axis "
           "z), failures coloured by their initial angle; right, the initial angles of all and of the "
           "failed samples against the uniform-SO(3) density (1 − cos θ)/π." % S.name)


def fig_rotation_vs_angle(F, plt, S):
    grids = S.grids()
    angle_grid = [g for g in grids if g["columns"][0] == ANGLE_COLUMN]
    if not angle_grid or "rotation_traversed" not in S.cols:
        return
    others = [g for g in grids if g["columns"][0] != ANGLE_COLUMN]
    angle = S.cols[ANGLE_COLUMN]
    rot = np.degrees(S.cols["rotation_traversed"])
    fig, ax = plt.subplots(figsize=(6.0, 3.4))
    keys = [g["columns"][0] for g in others]
    combos = sorted({tuple(str(S.cols[k][i]) for k in keys) for i in range(S.n)}) if keys else [()]
    for j, combo in enumerate(combos):
        mask = np.ones(S.n, dtype=bool)
        for k, v in zip(keys, combo):
            mask &= np.array([str(s) == v for s in S.cols[k]])
        label = ", ".join("%s = %s" % (k.split(".")[-1], v) for k, v in zip(keys, combo)) or "all"
        jitter = (j - (len(combos) - 1) / 2) * 1.2
        ax.scatter(angle[mask] + jitter, rot[mask], s=5, color="C%d" % j, label=label, alpha=0.6)
        med = [np.median(rot[mask & (angle == a)]) for a in np.unique(angle[mask])]
        ax.plot(np.unique(angle[mask]), med, color="C%d" % j, linewidth=0.8)
    a = np.linspace(0, 180, 50)
    a = np.linspace(0, max(180.0, float(np.nanmax(angle))), 100)
    ax.plot(a, np.minimum(a, 360 - a), "k--", linewidth=0.7, label="short way home, min(θ, 360° − θ)")
    ax.plot(a, a, "k:", linewidth=0.7, label="along the lift (θ)")
    ax.set_xlabel("initial error angle θ (deg)")
    ax.set_ylabel("rotation traversed ∫|Ω|dt (deg)")
    ax.legend(loc="upper left")
    ax.set_title("%s: rotation traversed vs initial angle" % S.name)
    fig.tight_layout()
    F.save(fig, "sweep_%s_rotation" % S.name, "sweeps", S.name,
           "%s: rotation traversed ∫|Ω|dt against the initial error angle, per %s (dots: samples with random "
           "axes, slightly offset per series; lines: medians). The dashed line is the short way home "
           "min(θ, 360° − θ), the dotted one the rotation along the lift, θ (unwinding when θ > 180°)." % (S.name, ", ".join(keys) or "sample"))


def grid_map(S):
    """(x values, y values, rate matrix, cells) of a sweep with exactly two numeric grid entries."""
    grids = S.grids()
    if len(grids) != 2 or not all(is_numeric(g["values"]) for g in grids) or "cells" not in S.json:
        return None
    xs = [float(v) for v in grids[0]["values"]]
    ys = [float(v) for v in grids[1]["values"]]
    kx, ky = grids[0]["columns"][0], grids[1]["columns"][0]
    rate = np.full((len(ys), len(xs)), np.nan)
    for c in S.json["cells"]:
        i = xs.index(float(c["values"][kx]))
        j = ys.index(float(c["values"][ky]))
        rate[j, i] = c["rate"] if c["rate"] is not None else np.nan
    return kx, ky, xs, ys, rate


def fig_grid_map(F, plt, S):
    g = grid_map(S)
    if g is None:
        return
    kx, ky, xs, ys, rate = g
    fig, axes = plt.subplots(1, 2, figsize=(7.0, 3.0))
    im = axes[0].imshow(rate, origin="lower", cmap="RdYlGn", vmin=0, vmax=1, aspect="auto",
                        extent=[xs[0] - (xs[1] - xs[0]) / 2, xs[-1] + (xs[1] - xs[0]) / 2,
                                ys[0] - (ys[1] - ys[0]) / 2, ys[-1] + (ys[1] - ys[0]) / 2])
    fig.colorbar(im, ax=axes[0], label="success rate")
    axes[0].set_xlabel(kx)
    axes[0].set_ylabel(ky)
    axes[0].set_title("success map")
    # The continuous measure behind the threshold: final position error per cell.
    X = S.cols[kx]
    Y = S.cols[ky]
    err = np.full((len(ys), len(xs)), np.nan)
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            m = (np.isclose(X, x)) & (np.isclose(Y, y)) & S.completed()
            if m.any():
                err[j, i] = np.median(S.cols["final_pos_err"][m])
    im2 = axes[1].imshow(np.log10(np.maximum(err, qb.CLIP_FLOOR)), origin="lower", cmap="magma_r",
                         aspect="auto", extent=axes[0].images[0].get_extent())
    fig.colorbar(im2, ax=axes[1], label="log10 final position error (m)")
    axes[1].set_xlabel(kx)
    axes[1].set_title("final position error")
    fig.tight_layout()
    F.save(fig, "sweep_%s_map" % S.name, "sweeps", S.name,
           "%s: left, success rate per grid cell (%s × %s); right, the median final position error per cell "
           "(log scale), the continuous quantity behind the success threshold." % (S.name, kx, ky))


def load_work_verdict(results):
    path = os.path.join(results, "sweeps", "work_verdict.json")
    return qb.read_json(path) if os.path.isfile(path) else None


def method_settings(sw):
    """{integrator: [rows in table order]} of one sweep's work-verdict table."""
    out = {}
    for r in sw["settings"]:
        out.setdefault(r["integrator"], []).append(r)
    return out


def fig_work_verdict(F, plt, W):
    """Misclassification rate against mean field evaluations a sample, one line
    per method, for every shipped sweep (one panel each)."""
    sweeps = W["sweeps"]
    fig, axes = plt.subplots(1, len(sweeps), figsize=(3.3 * len(sweeps), 3.2), squeeze=False)
    for ax, sw in zip(axes[0], sweeps):
        n = sw["samples"]
        floor = 0.5 / n  # zero misclassifications drawn here, with a hollow marker
        for k, (method, rows) in enumerate(method_settings(sw).items()):
            x = np.array([r["mean_field_evals"] for r in rows])
            y = np.array([max(r["rate"], floor) for r in rows])
            hi = np.array([r["wilson95"][1] for r in rows])
            zero = np.array([r["misclassified"] == 0 for r in rows])
            col = "C%d" % k
            ax.plot(x, y, "-", color=col, linewidth=1.0)
            ax.errorbar(x[~zero], y[~zero], yerr=[np.zeros((~zero).sum()), np.maximum(hi[~zero] - y[~zero], 0)],
                        fmt="o", ms=3, color=col, capsize=2)
            ax.plot(x[zero], y[zero], "o", ms=4, mfc="none", color=col)
            ax.annotate(method, (x[-1], y[-1]), textcoords="offset points", xytext=(4, 0), fontsize=7, color=col)
        ax.axhline(floor, color="0.6", linewidth=0.6, linestyle=":")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("field evaluations a sample (mean)")
        ax.set_title("%s (%d samples)" % (sw["sweep"], n), fontsize=8)
    axes[0][0].set_ylabel("misclassified fraction")
    fig.tight_layout()
    F.save(fig, "sweep_work_verdict", "work_verdict", None,
           "Work–verdict: the fraction of each sweep's samples whose verdict a fast setting gets wrong, against "
           "the verifier's verdicts, versus the field evaluations a sample costs; one line per method, steps "
           "halving (or tolerances falling) to the right; bars are Wilson 95 % upper limits; hollow markers "
           "on the dotted line are settings with no misclassification (drawn at 0.5/n).")


def figures(F, plt, results):
    sweeps = load_sweeps(results)
    if not sweeps:
        qb.skip("sweep figures", "no sweeps/*/sweep.json")
        return
    for S in sweeps:
        fig_bins(F, plt, S)
        fig_failure_axes(F, plt, S)
        fig_rotation_vs_angle(F, plt, S)
        fig_grid_map(F, plt, S)
    W = load_work_verdict(results)
    if W:
        fig_work_verdict(F, plt, W)
    else:
        qb.skip("work-verdict figure", "no sweeps/work_verdict.json")


# ---------------------------------------------------------------------------
# REPORT.md section

def pct(rate):
    return "—" if rate is None else "%.1f %%" % (100.0 * rate)


def wilson(g):
    lo, hi = g["wilson95"]
    return "%s [%s, %s]" % (pct(g["rate"]), pct(lo), pct(hi))


def status_text(g):
    return ", ".join("%s %d" % (k, v) for k, v in sorted(g["status"].items()))


def bins_table(R, table, S):
    bins = S.json["overall"]["bins"]
    rows = [["%g–%g" % (b["from"], b["to"]), str(b["samples"]), str(b["successes"]), wilson(b)] for b in bins]
    R.add(table(["initial angle (deg)", "samples", "successes", "success rate [Wilson 95 %]"], rows))
    R.add()


def rotation_table(R, table, S):
    grids = S.grids()
    others = [g["columns"][0] for g in grids if g["columns"][0] != ANGLE_COLUMN]
    if len(grids) == len(others) or "rotation_traversed" not in S.cols:
        return
    angle = S.cols[ANGLE_COLUMN]
    rot = np.degrees(S.cols["rotation_traversed"])
    combos = sorted({tuple(str(S.cols[k][i]) for k in others) for i in range(S.n)})
    headers = ["θ (deg)"] + ["median ∫|Ω|dt, %s (deg)" % ", ".join("%s = %s" % (k.split(".")[-1], v)
                                                                 for k, v in zip(others, c)) for c in combos]
    masks = []
    for combo in combos:
        m = np.ones(S.n, dtype=bool)
        for k, v in zip(others, combo):
            m &= np.array([str(s) == v for s in S.cols[k]])
        masks.append(m)
    rows = []
    medians = []
    for a in np.unique(angle):
        med = [float(np.median(rot[m & (angle == a)])) if (m & (angle == a)).any() else math.nan for m in masks]
        medians.append(med)
        rows.append([qb.fmt(a)] + [qb.fmt(v) for v in med])
    R.add(table(headers, rows))
    R.add()
    # Findings computed from the table: how far each rule is from the
    # shortest rotation, and how far the rules are from each other.
    medians = np.array(medians)
    angles = np.unique(angle)
    # Past 180° on the lift the short way home is 360° − θ: the ratio of the
    # rotation traversed to it tells the unwinding rule (≈ θ/(360° − θ) plus
    # overshoot) from the ones that turn the short way (≈ 1 plus overshoot).
    far = (angle > 180.0) & (angle < 360.0)
    ratios = [float(np.median(rot[m & far] / (360.0 - angle[m & far]))) if (m & far).any() else math.nan
              for m in masks]
    text = ["For 180° < θ < 360°, the median of rotation traversed / the short way home (360° − θ): %s." % ", ".join(
        "%s %s" % (", ".join("%s = %s" % (k.split(".")[-1], v) for k, v in zip(others, c)), qb.fmt(r))
        for c, r in zip(combos, ratios))]
    if len(masks) >= 2:
        d = np.abs(medians[:, 0] - medians[:, 1])
        k = int(np.nanargmax(d))
        text.append("The largest difference between the first two series' medians is %s° (at θ = %s°)." %
                    (qb.fmt(float(d[k])), qb.fmt(float(angles[k]))))
    R.add(" ".join(text))
    R.add()


def map_table(R, table, S):
    g = grid_map(S)
    if g is None:
        return
    kx, ky, xs, ys, rate = g
    headers = ["%s \\ %s" % (ky, kx)] + [qb.fmt(x) for x in xs]
    rows = [[qb.fmt(y)] + [("%d %%" % round(100 * rate[j, i])) if not math.isnan(rate[j, i]) else "—"
                           for i in range(len(xs))] for j, y in enumerate(ys)]
    R.add("Success rate per cell:")
    R.add()
    R.add(table(headers, rows))
    R.add()
    # Which grid axis the final position error follows: the spread of the
    # per-cell medians along each axis, the other held fixed.
    X, Y = S.cols[kx], S.cols[ky]
    err = np.full((len(ys), len(xs)), np.nan)
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            m = np.isclose(X, x) & np.isclose(Y, y) & S.completed()
            if m.any():
                err[j, i] = np.median(S.cols["final_pos_err"][m])
    if np.isfinite(err).any():
        along_x = np.nanmax(np.nanmax(err, axis=1) - np.nanmin(err, axis=1))
        along_y = np.nanmax(np.nanmax(err, axis=0) - np.nanmin(err, axis=0))
        att = S.json["overall"]["quantiles"]["final_att_err"]
        R.add("Median final position error per cell ranges %s–%s m; along %s (the other key fixed) it varies by up "
              "to %s m, along %s by up to %s m. Final attitude error: max %s rad over the completed samples." %
              (qb.fmt(float(np.nanmin(err))), qb.fmt(float(np.nanmax(err))), kx, qb.fmt(float(along_x)), ky,
               qb.fmt(float(along_y)), qb.fmt(att.get("max", math.nan))))
        R.add()


def certification_text(R, S):
    c = S.json.get("certification")
    if not c:
        return
    if not c["enabled"]:
        R.add("**Certification off**: every verdict here is the fast integrator's, unverified.")
        R.add()
        return
    v = c["verifier"]
    ch = c["verdict_changes"]
    kinds = c["failure_kinds"]
    rc = c["rechecked"]
    audit = ("the audit re-ran %d further samples, %d of them changed: false-success rate ≤ %s (Wilson 95 %% "
             "upper bound)" % (c["audited"], c["audit_false_successes"],
                               pct(c["audit_false_success_rate_upper95"])) if c["audited"] else "no audit")
    R.add("**Certified** (docs/sweeps.md): %d samples re-run by the verifier, %s at rtol = atol = %s — %d "
          "failures, %d borderline%s; %s. Verdicts changed by certification: %d (%d fast failures were "
          "integration error, %d fast successes were not). Failure kinds: %s. The verifier took %s of the "
          "samples' wall time." %
          (c["checked"], v["integrator"], qb.fmt(v["rtol"]), rc["failures"], rc["borderline"],
           ", %d by recheck = all" % rc["all"] if rc["all"] else "", audit, ch["total"],
           ch["fast_failure_to_success"], ch["fast_success_to_failure"],
           ", ".join("%s %d" % (k, n) for k, n in sorted(kinds.items())) or "none",
           pct(c["verifier_wall_share"])))
    R.add()


def singular_text(R, table, S):
    path = os.path.join(S.dir, "singular.json")
    if not os.path.isfile(path):
        return
    s = qb.read_json(path)
    if not s["count"]:
        return
    rows = [[str(e["index"]), qb.fmt(float(e["initial_angle_deg"])) if "initial_angle_deg" in e else "—",
             "heading_singular (%s)" % e["fail_reason"].split(":")[0],
             ("success" if e["hold_success"] else "failure: " + e["hold_reason"]),
             qb.fmt(e["hold_final_pos_err"])] for e in s["samples"]]
    R.add("Samples whose certified run ended at GTC's heading singularity — their own category "
          "(`failure_kind = singular`), a property of the law as specified under `controller.heading_singularity "
          "= \"%s\"`, not a failure to recover. Beside each, the verifier's run of the same sample under "
          "`\"hold\"`: %d of %d recover." % (s["policy"], s["hold_recovered"], s["count"]))
    R.add()
    R.add(table(["sample", "initial angle (deg)", "policy fail", "policy hold", "hold: final |ex| (m)"], rows))
    R.add()


def cells_table(R, table, S):
    """Per-cell distributions, for a sweep with a few grid cells and random entries."""
    cells = S.json.get("cells")
    if not cells or len(cells) > 16 or grid_map(S) is not None or not S.json.get("vary"):
        return
    if all(v["distribution"] == "grid" for v in S.json["vary"]):
        return

    def q3(q, scale=1.0):
        if not q.get("count"):
            return "—"
        return "%s [%s, %s]" % (qb.fmt(q["p50"] * scale), qb.fmt(q["p05"] * scale), qb.fmt(q["p95"] * scale))

    deg = 180.0 / math.pi
    rows = []
    for c in cells:
        q = c["quantiles"]
        rows.append([label_of(c["values"]), str(c["samples"]), wilson(c), q3(q["sign_switches"]),
                     q3(q["rotation_traversed"]), q3(q["final_att_err"], deg)])
    R.add("Per cell, median [p05, p95] over its samples:")
    R.add()
    R.add(table(["cell", "samples", "success [Wilson 95 %]", "sign switches", "rotation traversed (rad)",
                 "final attitude error (deg)"], rows))
    R.add()
    sign_rule_findings(R, table, S)


def chatter_rates(S):
    """[(value, {rule: (k, n, median rotation)})]: per value of the other grid key, per
    sign rule, the samples whose applied sign switched more than once; None when the
    sweep has no grid over controller.sign_mode and exactly one other grid key."""
    rule_key = "controller.sign_mode"
    grids = [g["columns"][0] for g in S.grids()]
    others = [k for k in grids if k != rule_key]
    if rule_key not in grids or len(others) != 1 or "sign_switches" not in S.cols:
        return None
    other = others[0]
    rules = [str(v) for v in next(g for g in S.grids() if g["columns"][0] == rule_key)["values"]]
    rule_col = np.array([str(v) for v in S.cols[rule_key]])
    out = []
    for x in sorted({float(v) for v in S.cols[other]}):
        per = {}
        for rule in rules:
            m = (rule_col == rule) & np.isclose(S.cols[other], x)
            n = int(m.sum())
            per[rule] = (int((S.cols["sign_switches"][m] > 1).sum()), n,
                         float(np.median(S.cols["rotation_traversed"][m])) if n else math.nan)
        out.append((x, per))
    return other, rules, out


def sign_rule_findings(R, table, S):
    """For a sweep with a grid over controller.sign_mode and one other grid key:
    per value of that key and per rule, how often the applied sign switched more
    than once (chattering), with Wilson intervals, from sweep.csv."""
    found = chatter_rates(S)
    if found is None:
        return
    other, rules, data = found
    rows = []
    for x, per in data:
        row = [qb.fmt(x)]
        for rule in rules:
            k, n, med = per[rule]
            row.append("%d of %d (%s)" % (k, n, wilson({"rate": k / n if n else None,
                                                         "wilson95": list(wilson95(k, n))})))
            row.append(qb.fmt(med) if n else "—")
        rows.append(row)
    headers = [other]
    for rule in rules:
        headers += ["%s: > 1 sign switch [Wilson 95 %%]" % rule, "%s: median ∫|Ω|dt (rad)" % rule]
    R.add("More than one switch of the applied sign means the rule chattered (one switch is the turn through "
          "180° itself); per %s:" % other)
    R.add()
    R.add(table(headers, rows))
    R.add()


def wilson95(k, n):
    """Wilson score interval at 95 %% (as sweep.json's, src/sweep/metrics.cpp)."""
    if n == 0:
        return (0.0, 1.0)
    z = 1.959963984540054
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def work_verdict_section(R, table, results):
    W = load_work_verdict(results)
    if not W:
        R.skip("work-verdict", "no sweeps/work_verdict.json")
        return
    R.add("### Work–verdict: how coarse may a sweep's integrator be?")
    R.add()
    R.add("%s Every setting runs uncertified; a sample is misclassified when its verdict differs from the "
          "verifier's on the same sample. File: [work_verdict.json](sweeps/work_verdict.json)." % W["description"])
    R.add()
    for sw in W["sweeps"]:
        ref = sw["reference"]
        cert = sw["certified"]
        R.add("**%s** (%d samples; reference %s at rtol = atol = %s: %s successful, %s)." %
              (sw["sweep"], sw["samples"], ref["integrator"], qb.fmt(ref["rtol"]), ref["successes"],
               wilson(ref)))
        R.add()
        rows = []
        for r in sw["settings"]:
            rows.append([r["setting"], "%d" % r["misclassified"], wilson({"rate": r["rate"], "wilson95": r["wilson95"]}),
                         "%d / %d" % (r["false_successes"], r["false_failures"]), str(r["sign_switches_differ"]),
                         qb.fmt(r["max_rotation_traversed_difference"]), qb.fmt(r["mean_field_evals"]),
                         qb.fmt(r["samples_per_minute"])])
        R.add(table(["setting", "misclassified", "rate [Wilson 95 %]", "false successes / false failures",
                     "sign switches differ", "max Δ rotation traversed (rad)", "field evaluations a sample",
                     "samples/min (%d threads)" % W["threads"]], rows))
        R.add()
        ch = sw.get("cheapest_trustworthy")
        R.add("Cheapest trustworthy setting — no misclassification, no sample whose sign switches differ, rotation "
              "traversed within 1e-3 rad of the reference's — by field evaluations a sample: **%s**. The sweep "
              "as shipped (`%s`), certified, gives %d verdicts that differ from the reference (%d samples re-run, "
              "%d verdicts changed)." %
              (ch or "none", "; ".join(sw["shipped_set"]) or "its base scenario's integrator",
               cert["mismatches_against_reference"], cert["checked"], cert["verdict_changes"]))
        R.add()
        if len(cert["wall_seconds_certified"]) > 1:
            cw, uw = cert["wall_seconds_certified"], cert["wall_seconds_uncertified"]
            R.add("Certification cost, %d interleaved rounds of the same samples on %d threads: certified %s s "
                  "(median; %s–%s), uncertified %s s (%s–%s): overhead %s (issue 27's target ≤ 15 %%). Certified "
                  "throughput %s samples/min (target ≥ 1e5/min), uncertified %s/min." %
                  (len(cw), W["threads"], qb.fmt(float(np.median(cw))), qb.fmt(min(cw)), qb.fmt(max(cw)),
                   qb.fmt(float(np.median(uw))), qb.fmt(min(uw)), qb.fmt(max(uw)), pct(cert["median_overhead"]),
                   qb.fmt(cert["certified_samples_per_minute"]), qb.fmt(cert["uncertified_samples_per_minute"])))
            R.add()
        m = sw.get("mechanism_rk4_dt_0.01")
        if m and m.get("changed"):
            R.add("What the trajectories whose verdict RK4 at dt = 0.01 s changes (%d samples) demand of a step, "
                  "from the verifier's run of each (peaks and minima over its output rows, so bounds on the "
                  "trajectory's own): peak |Ω| median %s rad/s (max %s) against %s over all "
                  "samples; peak |Ωd| median %s rad/s (max %s) against %s; smallest |b3d × b1c| median %s "
                  "(min %s). Peak |Ωd|·dt per sample: %s." %
                  (m["changed"], qb.fmt(m["peak_omega_changed"].get("median")),
                   qb.fmt(m["peak_omega_changed"].get("max")), qb.fmt(m["peak_omega_all"].get("median")),
                   qb.fmt(m["peak_omega_d_changed"].get("median")), qb.fmt(m["peak_omega_d_changed"].get("max")),
                   qb.fmt(m["peak_omega_d_all"].get("median")), qb.fmt(m["min_heading_margin_changed"].get("median")),
                   qb.fmt(m["min_heading_margin_changed"].get("min")),
                   ", ".join(qb.fmt(e.get("peak_omega_d_times_dt")) for e in m["samples"][:12]) +
                   (" …" if len(m["samples"]) > 12 else "")))
            R.add()
    R.embed("work_verdict")


def scaling_text(R, table, results):
    path = os.path.join(results, "sweeps", "scaling.json")
    if not os.path.isfile(path):
        R.skip("sweep scaling", "no sweeps/scaling.json")
        return
    s = qb.read_json(path)
    one, many = s["runs"][0], s["runs"][1]
    R.add("### Throughput and thread scaling")
    R.add()
    R.add("The first %d samples of `%s` (%s, %g simulated seconds each, summary only — no trajectory "
          "stored) run once on 1 thread and once on %d, in the same process:" %
          (s["samples"], s["sweep"], s["integrator"], s["simulated_seconds_per_sample"], many["threads"]))
    R.add()
    R.add(table(["threads", "wall (s)", "trajectories per minute"],
                [[str(r["threads"]), qb.fmt(r["wall_seconds"]), qb.fmt(r["samples_per_minute"])]
                 for r in s["runs"]]))
    R.add()
    target = 1e5
    R.add("Speedup %s× on %d threads (issue 12's target: ≥ 1.7× on 2 threads — %s); outcomes of the two runs "
          "byte-identical: %s. Throughput %s trajectories/min on %d threads against issue 12's target of "
          "%s/min (%s), certified as the sweep runs in the main job (the certified throughput and the "
          "certification's cost, measured in interleaved rounds, are in the work–verdict paragraph above; "
          "docs/sweeps.md, *Throughput*)." %
          (qb.fmt(s["speedup"]), many["threads"], "met" if many["threads"] >= 2 and s["speedup"] >= 1.7 else
           "not met" if many["threads"] >= 2 else "not measurable on 1 core", "yes" if s["identical_outcomes"]
           else "NO", qb.fmt(many["samples_per_minute"]), many["threads"], qb.fmt(target),
           "met" if many["samples_per_minute"] >= target else "not met, %s× short" %
           qb.fmt(target / many["samples_per_minute"], 2)))
    R.add()


def section(R, results):
    table = qb.table
    sweeps = load_sweeps(results)
    if not sweeps:
        R.skip("Sweeps", "no sweeps/*/sweep.json")
        return
    R.add("## Sweeps")
    R.add()
    R.add("Sets of flights (docs/model.md §14): each study is a file under `scenarios/sweeps/`, run by `quadbench sweep "
          "FILE` (the main job runs all of them on every core). A sample is the base scenario with the "
          "sample's `--set` strings — the `set` column of sweep.csv; `quadbench run BASE --set <fixed_set…> "
          "--set <set…>` reproduces its metrics exactly. Samples are drawn from a counter-based generator of "
          "(seed, index), so the files are the same bytes at any thread or rank count.")
    R.add()
    for S in sweeps:
        o = S.json["overall"]
        R.add("### %s" % S.name)
        R.add()
        R.add("%s" % S.json["description"])
        R.add()
        t = S.json["throughput"]
        certified = S.json.get("certification", {}).get("enabled", False)
        form = ("Base `%s`, seed %s, %d samples; fixed overrides `%s`. Success: %s. Overall " +
                ("certified " if certified else "uncertified ") + "success %s; status: "
                "%s. Wall %s s on %d threads (%s samples/min). Files: [sweep.csv](sweeps/%s/sweep.csv), "
                "[sweep.json](sweeps/%s/sweep.json).")
        R.add(form %
              (os.path.relpath(S.json["scenario_file"]) if os.path.isabs(S.json["scenario_file"]) else
               S.json["scenario_file"], S.json["seed"], S.n, "; ".join(S.json["fixed_set"]) or "none",
               ", ".join("%s ≤ %s" % (k, v) for k, v in S.json["success_criteria"].items()), wilson(o),
               status_text(o), qb.fmt(t["wall_seconds"]), t["threads_per_rank"] * t["ranks"],
               qb.fmt(t["samples_per_minute"]), S.name, S.name))
        R.add()
        certification_text(R, S)
        singular_text(R, table, S)
        if o.get("bins"):
            bins_table(R, table, S)
        rotation_table(R, table, S)
        map_table(R, table, S)
        cells_table(R, table, S)
        q = o["quantiles"]
        if q["final_pos_err"]["count"]:
            R.add("Final position error of the completed samples: median %s m, p95 %s m, max %s m." %
                  (qb.fmt(q["final_pos_err"]["p50"]), qb.fmt(q["final_pos_err"]["p95"]),
                   qb.fmt(q["final_pos_err"]["max"])))
            R.add()
        R.embed("sweeps", S.name)
    work_verdict_section(R, table, results)
    scaling_text(R, table, results)


# ---------------------------------------------------------------------------
# The first screen

def rate2(rate, interval):
    """A rate and its Wilson interval to two decimals of a per cent."""
    return "%.2f %% [%.2f %%, %.2f %%]" % (100 * rate, 100 * interval[0], 100 * interval[1])


def headlines(results):
    """The Findings lines of the sweeps, each computed from the files under `results`."""
    out = []
    roa = os.path.join(results, "sweeps", "region_of_attraction_gtc")
    if os.path.isfile(os.path.join(roa, "sweep.json")):
        j = qb.read_json(os.path.join(roa, "sweep.json"))
        o, c = j["overall"], j.get("certification", {})
        kinds = c.get("failure_kinds", {})
        line = ("**Region of attraction of GTC** (uniformly random initial attitudes, %d samples): %s recover, "
                "certified" % (o["samples"], rate2(o["rate"], o["wilson95"])))
        if c.get("enabled"):
            line += (" (%d samples re-run by %s at %s, %d verdicts changed; failures: %s)" %
                     (c["checked"], c["verifier"]["integrator"], qb.fmt(c["verifier"]["rtol"]),
                      c["verdict_changes"]["total"], ", ".join("%s %d" % kv for kv in sorted(kinds.items()))
                      or "none"))
        sp = os.path.join(roa, "singular.json")
        if os.path.isfile(sp):
            s = qb.read_json(sp)
            if s["count"]:
                line += ("; the %d that fail meet the heading singularity under policy \"%s\", and %d of them "
                         "recover under \"hold\"" % (s["count"], s["policy"], s["hold_recovered"]))
        out.append(line + ". [Sweeps](#sweeps)")
    W = load_work_verdict(results)
    if W:
        for sw in W["sweeps"]:
            if sw["sweep"] != "region_of_attraction_gtc":
                continue
            rk4 = [r for r in sw["settings"] if r["setting"] == "rk4 dt 0.01"]
            line = "**Integrator error can flip a Monte Carlo verdict.** On %d of its samples," % sw["samples"]
            if rk4:
                r = rk4[0]
                line += (" RK4 at dt = 0.01 s gets %d verdicts wrong (%s);" %
                         (r["misclassified"], rate2(r["rate"], r["wilson95"])))
            def settings(strings):
                """{key: value} of --set strings, numbers compared as numbers (1e-5 == 1e-05)."""
                out = {}
                for x in strings:
                    k, _, v = x.partition("=")
                    try:
                        out[k.strip()] = float(v)
                    except ValueError:
                        out[k.strip()] = v.strip()
                return out
            trusted, shipped = settings(sw.get("cheapest_trustworthy_set") or []), settings(sw["shipped_set"])
            runs_it = bool(trusted) and all(shipped.get(k) == v for k, v in trusted.items())
            line += (" the cheapest setting the work–verdict table trusts (every verdict right, no sign-switch "
                     "count changed, rotation traversed within 1e-3 rad) is %s, %s; "
                     "certification costs %s of the sweep's wall time (median of interleaved rounds). "
                     "[Work–verdict](#%s)" %
                     (sw.get("cheapest_trustworthy") or "none",
                      "which the study runs" if runs_it else "which the study does not run yet",
                      pct(sw["certified"]["median_overhead"]),
                      qb.anchor("Work–verdict: how coarse may a sweep's integrator be?")))
            out.append(line)
    for S in load_sweeps(results):
        found = chatter_rates(S)
        if not found or not found[0].startswith("sensor."):
            continue
        other, rules, data = found
        parts = []
        for rule in rules:
            parts.append("%s %s" % (rule, "/".join(
                pct(per[rule][0] / per[rule][1]) if per[rule][1] else "—" for _, per in data)))
        out.append("**Sign rules under attitude noise** (`%s`, %s = %s): more than one sign switch in %s of "
                   "the draws. [%s](#%s)" % (S.name, other.split(".")[-1],
                                             "/".join(qb.fmt(x) for x, _ in data), "; ".join(parts), S.name,
                                             qb.anchor(S.name)))
    return out
