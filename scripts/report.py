#!/usr/bin/python3
"""Write DIR/REPORT.md from the outputs of `quadbench` and scripts/figures.py.

    /usr/bin/python3 scripts/report.py --results DIR [--quick] --command "CMD"

Reads DIR/runs/*/ (trajectory.csv, summary.json), DIR/compare/*/ (compare.csv,
compare.json), DIR/lyapunov/*/ (lyapunov.csv, lyapunov.json, trajectory.csv),
DIR/perf.json and DIR/figures/figures.json (whatever exists; the rest is
reported as skipped) and writes DIR/REPORT.md atomically.  Every number and
every claim in the report is computed from those files; only SPEC's
expectations are quoted.  Exits 1 when an image link it wrote does not
resolve, 2 when matplotlib is missing (its version is reported) or DIR does
not exist.
"""

import argparse
import math
import os
import platform
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import qbdeps  # noqa: E402

qbdeps.require_matplotlib_and_numpy(__file__)
import numpy as np  # noqa: E402

import qbplot as qb  # noqa: E402
import qbsweeps  # noqa: E402

REPO = os.path.dirname(HERE)
fmt = qb.fmt


def ftime(t):
    """A time in s, as many digits as it has (11.45, not 11.5)."""
    return "%g" % round(t, 9) if qb.finite(t) else "—"
TARGETS = [1e-4, 1e-6, 1e-8]
SO3_TOL = 1e-12


# ---------------------------------------------------------------------------
# Markdown helpers

def table(headers, rows):
    def cell(v):
        return str(v).replace("|", "\\|").replace("\n", " ")
    out = ["| " + " | ".join(cell(h) for h in headers) + " |",
           "|" + "|".join("---" for _ in headers) + "|"]
    out += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows]
    return "\n".join(out)


class Report:
    def __init__(self, results, quick):
        self.results = results
        self.quick = quick
        self.parts = []
        self.skipped = []
        mpath = os.path.join(results, "figures", "figures.json")
        self.figures = []
        if os.path.isfile(mpath):
            self.figures = qb.read_json(mpath).get("figures", [])
        else:
            self.skip("figures", "no figures/figures.json (run scripts/figures.py first)")
        self.embedded = set()

    def add(self, text=""):
        self.parts.append(text)

    def skip(self, what, why):
        self.skipped.append("%s: %s" % (what, why))
        qb.skip(what, why)

    def embed(self, group, scenario=None, names=None):
        """Embed the manifest's figures of a group (and scenario) whose PNG exists."""
        for e in sorted(self.figures, key=lambda e: (e.get("order", 0), e["name"])):
            if e["group"] != group or (scenario is not None and e["scenario"] != scenario):
                continue
            if names is not None and e["name"] not in names:
                continue
            if e["name"] in self.embedded:
                continue
            if not os.path.isfile(qb.fig_path(self.results, e["name"])):
                self.skip("figure %s" % e["name"], "listed in figures.json but missing")
                continue
            self.embedded.add(e["name"])
            self.add("![%s](%s)\n\n*%s*\n" % (e["name"], qb.fig_link(e["name"]), e["caption"]))

    def text(self):
        return "\n".join(self.parts).rstrip() + "\n"


# ---------------------------------------------------------------------------
# Header: what, how to regenerate, machine, versions

def read_text(path):
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            return f.read()
    except OSError:
        return ""


def machine():
    cpu = "unknown"
    for line in read_text("/proc/cpuinfo").splitlines():
        if line.lower().startswith("model name"):
            cpu = line.split(":", 1)[1].strip()
            break
    mem = "unknown"
    m = re.search(r"^MemTotal:\s+(\d+) kB", read_text("/proc/meminfo"), re.M)
    if m:
        mem = "%.1f GiB" % (int(m.group(1)) / 1024 ** 2)
    osname = "unknown"
    m = re.search(r'^PRETTY_NAME="?([^"\n]*)"?', read_text("/etc/os-release"), re.M)
    if m:
        osname = m.group(1)
    return [("CPU", cpu), ("cores", str(os.cpu_count() or "unknown")), ("memory", mem), ("OS", osname),
            ("kernel", platform.release())]


def collect_versions(results, runs):
    """versions of the first run summary (scenario order), and whether all agree."""
    seen = []
    for s in sorted(runs, key=qb.scenario_key):
        v = runs[s].summary.get("versions")
        if v:
            seen.append(v)
    for C in qb.load_compares(results):
        v = C.meta.get("versions")
        if v:
            seen.append(v)
    if not seen:
        return None, True
    return seen[0], all(v == seen[0] for v in seen)


def header(R, args, runs, mpl):
    R.add("# quadbench — results report")
    R.add()
    if args.quick:
        R.add("> **Quick smoke run** (`--quick`): only a subset of the scenarios and comparisons was run; "
              "the sections below cover what exists and are not the full results.")
        R.add()
    R.add("quadbench is a benchmark of closed-loop quadrotor control and of ODE integrators on SO(3). It "
          "reproduces the seed paper's simulations (geometric tracking control, the quaternion attitude "
          "controller and the hybrid 360° flip) from scenario files, integrates the same closed-loop vector "
          "field with fixed-step flat, projected and Lie-group methods and with SUNDIALS CVODE, and measures "
          "accuracy against a tight reference, cost, drift off the manifold, the effect of locating the "
          "switches as events, and the controllers' Lyapunov functions. Every number below is computed by "
          "`scripts/report.py` from the CSV/JSON files under this directory; only SPEC's expectations are "
          "quoted.")
    R.add()
    R.add("Regenerate this report (and everything it is computed from) with:")
    R.add()
    R.add("```\n%s\n```" % (args.command or "(command not given: pass --command)"))
    R.add()
    R.add("## Machine and versions")
    R.add()
    versions, agree = collect_versions(args.results, runs)
    rows = machine()
    if versions:
        for k in ("quadbench", "sundials", "eigen", "compiler", "build"):
            label = {"quadbench": "quadbench (git describe)", "sundials": "SUNDIALS", "eigen": "Eigen",
                     "build": "build type"}.get(k, k)
            rows.append((label, str(versions.get(k, "unknown"))))
    else:
        R.skip("versions", "no summary.json or compare.json with versions")
    rows.append(("Python", platform.python_version()))
    rows.append(("matplotlib", mpl.__version__))
    rows.append(("numpy", np.__version__))
    R.add(table(["item", "value"], rows))
    R.add()
    if versions and not agree:
        R.add("**Note:** the summary/compare files do not all carry the same versions; the table shows "
              "those of the first run.")
        R.add()


# ---------------------------------------------------------------------------
# Scenarios reproduced

class Ctx:
    """Gains and vehicle of a run, from its scenario TOML (SPEC values when unreadable)."""

    def __init__(self, traj):
        doc = qb.scenario_toml(traj.summary, REPO) or {}
        ctl = doc.get("controller", {})
        veh = doc.get("vehicle", {})
        self.from_toml = bool(doc)
        self.kq = float(ctl.get("kq", 0.025))
        self.kOmega = float(ctl.get("kOmega", 0.007))
        J = veh.get("inertia", [0.558e-2, 0.557e-2, 1.05e-2])
        self.J = np.diag(J) if not isinstance(J[0], list) else np.array(J, dtype=float)
        self.g = float(veh.get("gravity", 9.81))
        cut = doc.get("cutoff")
        self.cutoff = (float(cut["start"]), float(cut["end"])) if cut else None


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


def simpson(t, y):
    """Composite Simpson on a uniform grid with an even number of intervals (else trapezoid)."""
    h = np.diff(t)
    if len(t) >= 3 and (len(t) - 1) % 2 == 0 and np.allclose(h, h[0], rtol=1e-9, atol=1e-12):
        return float(h[0] / 3 * (y[0] + y[-1] + 4 * y[1:-1:2].sum() + 2 * y[2:-1:2].sum()))
    return float(np.sum(0.5 * h * (y[1:] + y[:-1])))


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
# is the one place saying which checks a scenario has and what SPEC expects;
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
          "SPEC states no number.")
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
            R.add(table(["quantity", "SPEC expects", "ours", "agrees"], rows))
            R.add()
        if not ctx.from_toml and any(c["metric"].startswith("vq_") for c in expect.get("checks", [])):
            R.add("(Gains and inertia: the scenario TOML could not be read; SPEC's values were used.)")
            R.add()
        failed_ex = any(r[0].startswith("|ex") and r[3] == "✗" for r in rows)
        integration_error_note(R, scenario, traj, compares, failed_ex)
        R.embed("paper", scenario)
    R.embed("paper")  # what is left (the hybrid comparison when its scenario was not run)


# ---------------------------------------------------------------------------
# Integrators

def err_text(C, row, column):
    v = row.get(column)
    if not qb.finite(v):
        return "—"
    if not C.resolved(row, column):
        u = C.u(column)
        return "< %s" % fmt(u) if u is not None else fmt(v)
    return fmt(v)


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


# ---------------------------------------------------------------------------
# Lyapunov

def lyapunov_section(R, results):
    R.add("## Lyapunov analysis")
    R.add()
    dirs = qb.lyapunov_dirs(results)
    if not dirs:
        R.skip("Lyapunov analysis", "no lyapunov/*/lyapunov.json")
        R.add("No Lyapunov run was made.")
        R.add()
        return
    R.add("From `quadbench lyapunov` (docs/model.md §8): V(t) and V̇(t) on the output grid, V̇ from the model (gradient "
          "times the closed-loop field). Rate: least-squares exponential decay rate of V; V̇ > 0: the intervals "
          "where V rises; FD mismatch: max |V̇ − D V| / scale, D a five-point difference of the sampled V (a check "
          "of the model's V̇; large where V changes faster than the output grid resolves).")
    R.add()
    for scenario in sorted(dirs, key=qb.scenario_key):
        base, variants = dirs[scenario]
        if base is None:
            continue
        d = qb.read_json(os.path.join(base, "lyapunov.json"))
        R.add("### %s" % scenario)
        R.add()
        s = d.get("settings", {})
        integ = d.get("integrator", "?")
        R.add("Controller %s; integrator %s (%s); status %s." % (
            d.get("controller", "?"), integ,
            ("rtol = %s" % fmt(s.get("rtol"))) if str(integ).startswith("cvode") else "dt = %s" % fmt(s.get("dt")),
            d.get("status", "?")))
        R.add()
        rows, words, fd_notes = [], [], []
        for name in d.get("functions", []):
            f = d.get("lyapunov", {}).get(name, {})
            rate = f.get("rate", {}) or {}
            iv = [x for x in rate.get("intervals", []) if qb.finite(x.get("rate"))]
            pos = (f.get("positive_derivative", {}) or {}).get("intervals", [])
            fd = (f.get("fd_check", {}) or {}).get("max_relative_mismatch")
            pos_text = ", ".join("%s–%s s" % (ftime(p["start"]), ftime(p["end"])) for p in pos[:6])
            if len(pos) > 6:
                pos_text += ", … (%d in all)" % len(pos)
            rows.append([name, fmt(f.get("V_initial")), fmt(f.get("V_max")), fmt(f.get("V_final")),
                         "%s 1/s" % fmt(rate.get("overall")) if qb.finite(rate.get("overall")) else "n/a",
                         ", ".join("%s on %s–%s s" % (fmt(x["rate"]), ftime(x["start"]), ftime(x["end"])) for x in iv)
                         or "—", pos_text or "none", fmt(fd)])
            if qb.finite(fd) and fd > 1e-2:
                fd_notes.append(fd_note(base, name, f))
            longest = max(pos, key=lambda p: (p["end"] - p["start"], -p["start"])) if pos else None
            words.append("%s: V(0) = %s, largest %s, V(T) = %s%s; %s." % (
                name, fmt(f.get("V_initial")), fmt(f.get("V_max")), fmt(f.get("V_final")),
                ("; fitted decay rate %s 1/s%s" % (fmt(rate["overall"]), " (negative: V grows)"
                                                    if rate["overall"] < 0 else ""))
                if qb.finite(rate.get("overall")) else "",
                ("V̇ > 0 on %d interval(s), the longest %s–%s s" % (len(pos), ftime(longest["start"]),
                                                                  ftime(longest["end"]))) if pos
                else "V̇ ≤ 0 throughout"))
        if rows:
            R.add(table(["function", "V(0)", "max V", "V(T)", "overall rate", "rate per event interval", "V̇ > 0 on",
                         "FD mismatch"], rows))
            R.add()
            R.add("In words: " + " ".join(words))
            R.add()
        for note in fd_notes:
            R.add(note)
            R.add()
        identity_check(R, base, d)
        ct = d.get("gtc_cross_terms")
        if ct:
            conds = ["%s %s" % (k.replace("condition_", "condition (") + ")", "holds" if ct[k].get("holds") else
                                "does not hold") for k in sorted(ct) if k.startswith("condition_")]
            R.add("GTC cross terms: c1 = %s (%s), c2 = %s (%s); Lee et al. (2010): %s." % (
                fmt(ct.get("c1")), ct.get("c1_source", "?"), fmt(ct.get("c2")), ct.get("c2_source", "?"),
                ", ".join(conds)))
            R.add()
        for label, items in (("Warnings", d.get("warnings", [])), ("Notes", d.get("notes", []))):
            if items:
                R.add("%s from lyapunov.json: %s" % (label, " ".join("%s." % i.rstrip(".") for i in items)))
                R.add()
        R.embed("lyapunov", scenario)
        if variants:
            R.add("The same functions under other integrators/steps: %s." % ", ".join(v for v, _ in variants))
            R.add()
            R.embed("lyapunov_overlay", scenario)


def stencil_factor(x):
    """max|x| / min|x| over a short window (inf when x touches 0)."""
    x = np.abs(np.asarray(x, dtype=float))
    if len(x) < 2 or x.max() == 0:
        return 1.0
    return float(x.max() / x.min()) if x.min() > 0 else float("inf")


def fd_note(base, name, f):
    """Why a large finite-difference mismatch: how fast V and V̇ change between rows there."""
    fdc = f.get("fd_check", {}) or {}
    at = fdc.get("at_t")
    text = "FD check of %s: mismatch %s at t = %s s" % (name, fmt(fdc.get("max_relative_mismatch")), ftime(at))
    try:
        L = qb.read_columns(os.path.join(base, "lyapunov.csv"))
        v = L[f.get("value_column", name)]
        dv = L[f.get("derivative_column", qb_derivative(name))]
        k = int(np.argmin(np.abs(L["t"] - at)))
        lo, hi = max(k - 2, 0), min(k + 2, len(v) - 1)
        fv, fd = stencil_factor(v[lo:hi + 1]), stencil_factor(dv[lo:hi + 1])
        h = float(L["t"][min(k + 1, len(v) - 1)] - L["t"][k])
        text += "; over the five-point stencil there V varies by a factor %s and V̇ by a factor %s" % (
            fmt(fv), fmt(fd))
        if max(fv, fd) >= 2:
            text += (": the likely cause is the five-point difference of V sampled every %s s, not the "
                     "model's V̇" % fmt(h))
        else:
            text += ": sampling does not explain it, worth a look"
    except (OSError, KeyError, ValueError, TypeError):
        pass
    return text + "."


def qb_derivative(name):
    return {"V1": "Vdot1", "V2": "Vdot2", "V_gtc": "Vdot_gtc", "W_gtc": "Vdot_W_gtc", "V_q": "Vdot_q"}.get(
        name, "Vdot_" + name)


def identity_check(R, base, d):
    """For QOATC runs: the identity V̇_q = −kΩ|Ω|² (exact for constant qd, no saturation)."""
    if d.get("controller") != "qoatc" or "V_q" not in d.get("functions", []):
        return
    tpath = os.path.join(base, "trajectory.csv")
    if not os.path.isfile(tpath):
        R.skip("V̇_q identity of %s" % d.get("scenario"), "no trajectory.csv in %s" % base)
        return
    L = qb.read_columns(os.path.join(base, "lyapunov.csv"))
    T = qb.read_columns(tpath)
    if len(T["t"]) != len(L["t"]) or not np.allclose(T["t"], L["t"]):
        R.skip("V̇_q identity of %s" % d.get("scenario"), "lyapunov.csv and trajectory.csv rows differ")
        return

    class _S:  # Ctx reads the scenario file named in the JSON
        summary = d
    ctx = Ctx(_S)
    w2 = T["wx"] ** 2 + T["wy"] ** 2 + T["wz"] ** 2
    res = np.abs(L["Vdot_q"] + ctx.kOmega * w2)
    scale = max(float(np.max(np.abs(L["Vdot_q"]))), 1e-300)
    bal = float(L["V_q"][0] - L["V_q"][-1] - simpson(L["t"], ctx.kOmega * w2))
    R.add("Identity V̇_q = −kΩ|Ω|² (exact for a constant qd without saturation): max |V̇_q + kΩ|Ω|²| = %s "
          "(%s of max |V̇_q|); energy balance V_q(0) − V_q(T) − ∫ kΩ|Ω|² dt = %s (Simpson on the output grid, "
          "%s of V_q(0))." % (fmt(float(res.max())), fmt(float(res.max()) / scale), fmt(bal),
                              fmt(abs(bal) / L["V_q"][0]) if L["V_q"][0] > 0 else "—"))
    R.add()


# ---------------------------------------------------------------------------
# Hysteretic hybrid attitude control (docs/model.md §10, issue 13)

def hyst_jumps(traj):
    return [t for t, n in traj.events("state") if n == "hysteresis_jump"]


def hysteresis_section(R, results):
    R.add("## Hysteretic hybrid attitude control (docs/model.md §10)")
    R.add()
    spath = os.path.join(results, "hysteresis", "study.json")
    if not os.path.isfile(spath):
        R.skip("hysteresis study", "no hysteresis/study.json")
        R.add("The hysteresis study was not run.")
        R.add()
        return
    st = qb.read_json(spath)
    R.add("Mayhew, Sanfelice & Teel (2011): QOATC with a memory h = ±1 in the mode, M = −kq·h·qe.xyz − kΩΩ, and "
          "a located jump h⁺ = sgn(qe.w) when h·qe.w ≤ −δ (event `hysteresis_jump`, root h·qe.w + δ, falling), "
          "on a continuous lift of qe (chart event `lift_chart`). Scenario attitude_hysteresis (S6), δ = %s, "
          "CVODE BDF at rtol = atol = 1e-12, rows every 1 ms (hysteresis/study.json). Sign switches: %s." % (
              fmt(st.get("delta")), st.get("sign_switches_definition", "")))
    R.add()
    rows = []
    for rule in ("none", "memoryless", "hysteresis"):
        r = st.get("rules", {}).get(rule)
        if not r:
            continue
        rows.append((rule, r.get("status"), str(r.get("hysteresis_jumps")), str(r.get("sign_switches_between_rows")),
                     fmt(r.get("rotation_traversed_rad")), fmt(r.get("final_attitude_error_deg"))))
    if rows:
        R.add("Without noise:")
        R.add()
        R.add(table(["sign_mode", "status", "hysteresis jumps", "sign switches", "rotation traversed ∫|Ω|dt (rad)",
                     "attitude error at T (deg)"], rows))
        R.add()
    noise = st.get("noise", {})
    rows = []
    for rule in ("memoryless", "hysteresis"):
        r = noise.get(rule)
        if r:
            rows.append((rule, r.get("status"), str(r.get("sign_switches_between_rows")), str(r.get("hysteresis_jumps")),
                         fmt(r.get("rotation_traversed_rad")), fmt(r.get("final_attitude_error_deg"))))
    if rows:
        R.add("With attitude measurement noise, `%s` (the controller sees R·exp(n^), n ~ σ·N(0, I) held per "
              "sample; every sample a time event). This is **one noise draw** (one seed), an illustration and not "
              "a finding; the distributions over 1,000 seeds at σ = 2°, 5°, 10° and 20° per rule are the sweep "
              "`hysteresis_noise` in the Sweeps section:" % noise.get("sensor", "?"))
        R.add()
        R.add(table(["sign_mode", "status", "sign switches", "hysteresis jumps", "rotation traversed (rad)",
                     "attitude error at T (deg)"], rows))
        R.add()
    jumps = st.get("jumps", [])
    if jumps:
        rows = []
        for j in jumps:
            t = j.get("jump_times", [])
            setting = ", ".join(x.split("=", 1)[1] for x in j.get("set", []) if x.startswith(("simulation.dt", "simulation.rtol")))
            rows.append((j.get("integrator"), setting, j.get("status"), str(len(t)),
                         ", ".join("%.12f" % x for x in t if qb.finite(x)) or "—",
                         fmt(j.get("minus_cvode_bdf")) if qb.finite(j.get("minus_cvode_bdf")) else "—"))
        R.add("The jump as every integrator locates it (T = 2 s; %s):" % st.get("jump_reference", ""))
        R.add()
        R.add(table(["integrator", "dt or rtol", "status", "jumps", "t_jump (s)", "minus cvode-bdf (s)"], rows))
        R.add()
    lpath = os.path.join(results, "lyapunov", "attitude_hysteresis", "lyapunov.json")
    if os.path.isfile(lpath):
        h = qb.read_json(lpath).get("hysteresis")
        if h:
            drops = ", ".join("%s at t = %s s" % (fmt(j.get("drop"), 12), fmt(j.get("t"), 12)) for j in h.get("jumps", []))
            bal = h.get("balance", {})
            R.add("Lyapunov function V = 2kq(1 − h·qe.w) + ½ΩᵀJΩ (lyapunov/attitude_hysteresis): the jump lowers V "
                  "by %s (expected 4kqδ = %s; drop − expected = %s); during flow max |V̇ + kΩ|Ω|²| = %s against "
                  "max kΩ|Ω|² = %s; V(0) − V(T) − drops = %s vs ∫kΩ|Ω|²dt = %s (trapezoid, 1 ms rows)." % (
                      drops or "— (no jump)", fmt(h.get("expected_drop")),
                      ", ".join(fmt(j.get("drop_minus_expected")) for j in h.get("jumps", [])) or "—",
                      fmt(h.get("flow_max_abs_residual")), fmt(h.get("flow_max_dissipation")),
                      fmt(bal.get("V0_minus_VT_minus_drops"), 10), fmt(bal.get("integral_kOmega_eW2_trapezoid"), 10)))
            R.add()
    flips = st.get("geometric_flip_rtol_1e-12", [])
    if flips:
        R.add("**hybrid_flip_geometric made well posed.** What changed: only the sign rule — "
              "hybrid_flip_geometric_hysteresis uses sign_mode = \"hysteresis\" (δ = 0.4) where "
              "hybrid_flip_geometric uses the memoryless sign(qe.w). After the thrust reversal at t ≈ 1.09 s the "
              "attitude error sits at 180°; the memoryless law is discontinuous there and the flow slides on "
              "qe.w = 0, while the hysteretic law keeps h until h·qe.w = −δ, so the field is smooth between located "
              "events. Both at CVODE BDF rtol = atol = 1e-12:")
        R.add()
        rows = [(f.get("scenario"), f.get("sign_mode"), f.get("status") + (" (%s)" % f.get("reason", "")[:90]
                                                                           if f.get("status") != "completed" else ""),
                 fmt(f.get("final_time")), str(f.get("steps")), str(f.get("field_evals_total")),
                 str(f.get("hysteresis_jumps")), str(f.get("lift_charts")), fmt(f.get("wall_seconds")))
                for f in flips]
        R.add(table(["scenario", "sign rule", "status", "reached t (s)", "steps", "field evaluations",
                     "hysteresis jumps", "lift charts", "wall (s)"], rows))
        R.add()
        R.add("The hysteretic variant joins the accuracy comparison (compare/hybrid_flip_geometric_hysteresis, in "
              "the Integrators section) with the usual CVODE Adams 1e-12 reference and cf4 cross-check; the loop is "
              "still unstable with the paper's gains, so its tumbling is chaotic and errors grow after the cut-off.")
        R.add()
    R.embed("hysteresis")


# ---------------------------------------------------------------------------
# Performance (optional)

def perf_section(R, results):
    path = os.path.join(results, "perf.json")
    if not os.path.isfile(path):
        qb.skip("Performance", "no perf.json")
        return
    fragment = os.path.join(results, "PERF.md")
    if os.path.isfile(fragment):
        # bench/ writes its own section (a "## Performance" heading, tables
        # and findings computed from perf.json): embed it as it is.
        with open(fragment, encoding="utf-8") as f:
            R.add(f.read().rstrip())
        R.add()
        R.add("Error floors as h → 0 on hybrid_flip (lgvi's velocity iteration and cg3's state update, both "
              "fixed; what is left, one rounding of the state a step, common to every fixed-step method): "
              "docs/integrators.md, \"Error floors as h → 0\", with the measurements.")
        R.add()
        return
    data = qb.read_json(path)
    R.add("## Performance")
    R.add()
    records = None
    if isinstance(data, list):
        records = data
    elif isinstance(data, dict):
        for k in ("benchmarks", "results", "rows", "entries"):
            if isinstance(data.get(k), list):
                records = data[k]
                meta = {kk: vv for kk, vv in data.items() if kk != k and not isinstance(vv, (list, dict))}
                if meta:
                    R.add(", ".join("%s: %s" % (kk, meta[kk]) for kk in sorted(meta)) + ".")
                    R.add()
                break
        if records is None and data and all(isinstance(v, dict) for v in data.values()):
            records = [dict(name=k, **v) for k, v in sorted(data.items())]
    if records and all(isinstance(r, dict) for r in records):
        keys = []
        for r in records:
            for k in r:
                if k not in keys:
                    keys.append(k)
        rows = [[fmt(r[k]) if qb.finite(r.get(k)) else
                 (str(r.get(k)) if not isinstance(r.get(k), (list, dict)) else
                  __import__("json").dumps(r.get(k), sort_keys=True)) if k in r else "—" for k in keys]
                for r in records]
        R.add(table(keys, rows))
    else:
        R.add("```json\n%s\n```" % __import__("json").dumps(data, indent=1, sort_keys=True))
    R.add()


# ---------------------------------------------------------------------------
# Paper inconsistencies

def inconsistencies_section(R, runs):
    R.add("## Paper inconsistencies the project resolves")
    R.add()
    items = [
        "Thrust is a scalar. The paper's Eqs. 18 and 42 add a scalar to a vector and return a \"vector\" "
        "thrust, but an underactuated quadrotor has a single thrust along its body axis R e3. GTC uses "
        "f = A·R e3; the hybrid as printed uses the z row of Eq. 42.",
        "Quaternion kinematics. Eq. 26 writes q̇ = +½ q⊗(0,Ω), Eqs. 31/38 −½ q⊗(0,Ω) and Algorithm 4 "
        "−½ (0,Ω)⊗q. The last is right for the world-to-body quaternion (the conjugate of the project's); "
        "the project uses body-to-world q with q̇ = +½ q⊗(0,Ω).",
        "Translational dynamics. Eq. 12, m ẍ = (mg − F R) e3, is garbled; the project uses Algorithm 4's "
        "ẍ = −g e3 + R F/m with z up.",
        "Euler angles. Eq. 28's denominators lack parentheses (the project uses atan2), and Eq. 6's "
        "singularity condition should read θ ≠ (2k−1)π/2.",
        "Gains. Table 2's attitude gains are slower than its position gains, so the underactuated-consistent "
        "hybrid is unstable with them (hybrid_flip_geometric); the project adds a retuned set "
        "(hybrid_flip_geometric_tuned).",
        "The flip's thrust cut-off. Cutting the thrust for 4 s from hover is a free fall of ½ g 4² ≈ 78.5 m, "
        "which the paper's figures do not show.",
    ]
    for k, item in enumerate(items, 1):
        R.add("%d. %s" % (k, item))
    T = runs.get("hybrid_flip")
    if T is not None:
        mx, my = float(np.max(np.abs(T["px"]))), float(np.max(np.abs(T["py"])))
        axis = "y" if my > mx else "x"
        R.add("%d. Drift direction. The paper's §5 says x drifts during the flip. In hybrid_flip the data show "
              "max |x| = %s m and max |y| = %s m over the run (|y(15 s)| = %s m): the drift is in %s%s." % (
                  len(items) + 1, fmt(mx), fmt(my), fmt(abs(T.at("py", T.t[-1]))), axis,
                  ", because a roll about body x tilts the thrust into y" if axis == "y" else
                  " (this contradicts the expectation that a roll tilts the thrust into y)"))
    else:
        R.skip("drift-direction check", "no runs/hybrid_flip/trajectory.csv")
    R.add()


# ---------------------------------------------------------------------------
# GTC's heading singularity (issue 14): heading/heading.csv from the main job

def heading_rows(results):
    import csv
    path = os.path.join(results, "heading", "heading.csv")
    if not os.path.isfile(path):
        return None
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def heading_section(R, results):
    rows = heading_rows(results)
    R.add("## GTC's heading singularity (helix_fast_start)")
    R.add()
    if rows is None:
        R.skip("heading singularity study", "no heading/heading.csv")
        return

    def val(r, k):
        try:
            return float(r[k])
        except (KeyError, ValueError):
            return float("nan")

    fail = [r for r in rows if r["policy"] == "fail"]
    hold = [r for r in rows if r["policy"] == "hold"]
    ref = next((r for r in fail if r["integrator"] == "cvode-bdf"), fail[0] if fail else None)
    t_ref = val(ref, "t_heading_singular") if ref else float("nan")
    R.add("`scenarios/helix_fast_start.toml` is the S1 helix (GTC, exact feed-forward) started at "
          "v0 = (16, 0, 0) m/s, along the heading axis b1c = e1. The position loop asks for a desired force "
          "pointing back along −x, and the desired thrust axis b3d = A/|A| turns onto −b1c, where Lee's "
          "b2d = b3d × b1c/|b3d × b1c| (docs/model.md §3.1) is undefined and the feed-forward Ωd grows like "
          "1/|b3d × b1c|. The located state event `heading_singular` fires at |b3d × b1c| = "
          "`controller.heading_margin` (0.01 here, b3d within 0.57° of −b1c): with CVODE BDF at rtol 1e-12 at "
          "t = %s s. Every registered integrator runs the scenario under both policies "
          "(`--set 'controller.heading_singularity=\"fail\"|\"hold\"'`); files in `heading/<policy>/<integrator>/`." % ftime(t_ref))
    R.add()
    R.add("**`fail`** (the default): the run ends at the event, status failed, the reason naming "
          "`heading_singular` and its time, the trajectory up to it kept. Event time per integrator "
          "(adaptive methods at rtol = atol = 1e-12, fixed-step ones at dt = 1e-3):")
    R.add()
    trs = []
    for r in fail:
        t = val(r, "t_heading_singular")
        trs.append((r["integrator"], r["setting"], r["status"], ftime(t) if qb.finite(t) else "—",
                    fmt(t - t_ref) if qb.finite(t) else "—", r["steps"], r["field_evals_total"],
                    fmt(val(r, "omega_d_before_switch")), fmt(val(r, "wall_s"))))
    R.add(table(["integrator", "setting", "status", "t_heading_singular (s)", "− cvode-bdf (s)", "steps",
                 "field evaluations", "|Ωd| at the event (rad/s)", "wall (s)"], trs))
    R.add()
    adaptive = [abs(val(r, "t_heading_singular") - t_ref) for r in fail
                if not r["setting"].startswith("dt=") and qb.finite(val(r, "t_heading_singular"))]
    if adaptive:
        R.add("The adaptive methods agree on the event time within %s s; the fixed-step ones within their "
              "global error at dt = 1e-3." % fmt(max(adaptive)))
        R.add()
    R.add("**`hold`**: at the event b1d is frozen (Rd's first column at the switch) and Rd is built from it "
          "(b2d = b3d × h/|b3d × h|, b1d = b2d × b3d, Ωd and Ω̇d their exact derivatives). At the event "
          "`heading_release`, |b3d × b1c| = `heading_release_margin` (0.05), Rd turns back about b3d to Lee's "
          "over `heading_return_seconds` (1 s, quintic smoothstep), ending at `heading_returned`. The table "
          "measures Rd on both sides of the hold and of the release (the field at the event state in the "
          "modes before and after) and |Ωd| over the output rows.")
    R.add()
    trs = []
    for r in hold:
        trs.append((r["integrator"], r["status"], ftime(val(r, "t_heading_singular")),
                    ftime(val(r, "t_heading_release")), fmt(val(r, "min_margin")),
                    fmt(val(r, "omega_d_before_switch")), fmt(val(r, "omega_d_after_switch")),
                    fmt(val(r, "rd_jump_switch")), fmt(val(r, "rd_jump_release")), fmt(val(r, "max_omega_d")),
                    r.get("heading_events", "—"), r["steps"], fmt(val(r, "wall_s"))))
    R.add(table(["integrator", "status", "hold at (s)", "release at (s)", "min margin over rows",
                 "|Ωd| before the hold (rad/s)", "|Ωd| after it (rad/s)", "Rd jump at hold (rad)", "Rd jump at release (rad)",
                 "max |Ωd| (rad/s)", "heading events", "steps", "wall (s)"], trs))
    R.add()
    R.embed("heading")
    for policy, rs in (("fail", fail), ("hold", hold)):
        walls = [val(r, "wall_s") for r in rs if qb.finite(val(r, "wall_s"))]
        if walls:
            R.add("- `%s`: %d runs, %s s of wall time in all (slowest %s, %s s)." % (
                policy, len(rs), fmt(sum(walls)), max(rs, key=lambda r: val(r, "wall_s"))["integrator"],
                fmt(max(walls))))
    R.add()


# ---------------------------------------------------------------------------
# The first screen: findings and contents

def anchor(heading):
    """The anchor GitHub gives a Markdown heading (lower case; letters, digits,
    spaces, hyphens and underscores kept; spaces to hyphens)."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def rate2(rate, interval):
    """A rate and its Wilson interval to two decimals of a per cent."""
    return "%.2f %% [%.2f %%, %.2f %%]" % (100 * rate, 100 * interval[0], 100 * interval[1])


def headline_findings(results):
    """One line per study, each computed from the files under `results`."""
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
    W = qbsweeps.load_work_verdict(results)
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
                      qbsweeps.pct(sw["certified"]["median_overhead"]),
                      anchor("Work–verdict: how coarse may a sweep's integrator be?")))
            out.append(line)
    for S in qbsweeps.load_sweeps(results):
        found = qbsweeps.chatter_rates(S)
        if not found or not found[0].startswith("sensor."):
            continue
        other, rules, data = found
        parts = []
        for rule in rules:
            parts.append("%s %s" % (rule, "/".join(
                qbsweeps.pct(per[rule][0] / per[rule][1]) if per[rule][1] else "—" for _, per in data)))
        out.append("**Sign rules under attitude noise** (`%s`, %s = %s): more than one sign switch in %s of "
                   "the draws. [%s](#%s)" % (S.name, other.split(".")[-1],
                                             "/".join(qb.fmt(x) for x, _ in data), "; ".join(parts), S.name,
                                             anchor(S.name)))
    if os.path.isfile(os.path.join(results, "PERF.md")):
        out.append("**Which integrator wins where**, against Boost.Odeint, GSL and SciPy at equal accuracy: "
                   "[Performance](#%s)." % anchor("Performance: quadbench against its peers"))
    out.append("**What the paper gets wrong** and what quadbench does instead: "
               "[Paper inconsistencies](#%s) and docs/paper.md." % anchor("Paper inconsistencies the project resolves"))
    return out


def front_matter(text, results):
    """Findings and a table of contents, inserted before the first section."""
    heads = [l[3:].strip() for l in text.splitlines() if l.startswith("## ")]
    block = ["## Findings", ""]
    block += ["- " + f for f in headline_findings(results)]
    block += ["", "## Contents", ""]
    block += ["- [%s](#%s)" % (h, anchor(h)) for h in heads]
    block += [""]
    i = text.find("\n## ")
    if i < 0:
        return text
    return text[:i + 1] + "\n".join(block) + "\n" + text[i + 1:]


def verify_links(results, text):
    links = re.findall(r"!?\[[^\]]*\]\(([^)\s]+)\)", text)
    heads = {anchor(l.lstrip("#")) for l in text.splitlines() if l.startswith("#")}
    bad = sorted({l for l in links if not re.match(r"^[a-z]+://", l)
                  and (l[1:] not in heads if l.startswith("#") else
                       (os.path.isabs(l) or not os.path.isfile(os.path.join(results, l))))})
    return links, bad


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--results", required=True)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--command", default="", help="the command that regenerates this report")
    args = ap.parse_args(argv)
    mpl, _ = qb.require_matplotlib("report.py")
    if not os.path.isdir(args.results):
        sys.stderr.write("report.py: %s is not a directory\n" % args.results)
        return 2
    qb.load_registry(args.results)
    load_expectations(args.results)
    R = Report(args.results, args.quick)
    runs = {}
    for s in sorted(os.listdir(os.path.join(args.results, "runs")) if os.path.isdir(
            os.path.join(args.results, "runs")) else [], key=qb.scenario_key):
        T = qb.load_trajectory(args.results, s)
        if T is not None:
            runs[s] = T
    compares = {C.scenario: C for C in qb.load_compares(args.results)}
    header(R, args, runs, mpl)
    scenarios_section(R, runs, compares)
    integrators_section(R, compares, runs)
    lyapunov_section(R, args.results)
    qbsweeps.section(R, table, args.results)
    hysteresis_section(R, args.results)
    perf_section(R, args.results)
    heading_section(R, args.results)
    inconsistencies_section(R, runs)
    if R.skipped:
        R.add("## Not in this run")
        R.add()
        for s in R.skipped:
            R.add("- " + s)
        R.add()
    text = front_matter(R.text(), args.results)
    out = os.path.join(args.results, "REPORT.md")
    with open(out + ".tmp", "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(out + ".tmp", out)
    links, bad = verify_links(args.results, text)
    qb.log("wrote %s (%d lines, %d links)" % (out, text.count("\n"), len(links)))
    if bad:
        for l in bad:
            sys.stderr.write("report.py: broken link in REPORT.md: %s\n" % l)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
