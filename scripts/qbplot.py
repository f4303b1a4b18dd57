"""Shared helpers of scripts/figures.py, scripts/report.py and the study modules
(scripts/qbstudies.py lists them).

CSV/JSON loading of the `quadbench` outputs, quaternion/rotation -> Euler
angles (docs/model.md §1: Z-Y-X, R = Rz(yaw) Ry(pitch) Rx(roll)), the list of
integrators with their nominal orders and families and the scenarios' report
layout (from list.json), the stable figure names, the number format and the
matplotlib styling; the figure manifest (Figures), the report being written
(Report), Markdown tables, and a run's gains (Ctx).  Standard library + numpy
(+ matplotlib, imported lazily by `require_matplotlib`).
"""

import csv
import json
import math
import os
import re
import sys

import numpy as np

# Integrators in the registry's order with their nominal orders, read from
# RESULTS/list.json (`quadbench list --json`, written by `quadbench
# reproduce`) by load_registry(); the registry is the one place that names
# them.  Unknown names sort after these, alphabetically.
INTEGRATORS = []
NOMINAL_ORDER = {}
FAMILY = {}
ADAPTIVE = set()


def load_registry(results):
    """Fill INTEGRATORS, NOMINAL_ORDER, FAMILY, ADAPTIVE, SCENARIOS and LAYOUT from RESULTS/list.json."""
    path = os.path.join(results, "list.json")
    if not os.path.exists(path):
        skip("integrator order and nominal orders", "no %s; run quadbench list --json > %s" % (path, path))
        return
    entries = read_json(path)["integrators"]
    INTEGRATORS[:] = [e["name"] for e in entries]
    NOMINAL_ORDER.clear()
    NOMINAL_ORDER.update({e["name"]: e["order"] for e in entries if not e["adaptive"]})
    FAMILY.clear()
    FAMILY.update({e["name"]: e["family"] for e in entries})
    ADAPTIVE.clear()
    ADAPTIVE.update(e["name"] for e in entries if e["adaptive"])
    laid_out = [e for e in read_json(path)["scenarios"] if e.get("report")]
    LAYOUT.clear()
    LAYOUT.update({e["name"]: e["report"] for e in laid_out})
    SCENARIOS[:] = sorted(LAYOUT, key=lambda n: (LAYOUT[n]["order"], n))


def fixed_step(family, order):
    """The fixed-step integrators of a family and nominal order, in the registry's order."""
    return [n for n in INTEGRATORS if FAMILY.get(n) == family and NOMINAL_ORDER.get(n) == order]


MARKERS = "osD^v<>ph*"

# The scenarios with a [report] table, in its `order` (ties by name), and
# each one's table ({"order", "figures": [{"kind", "paper"?}], "z_comparison"?}),
# from RESULTS/list.json by load_registry(): the scenario files say which
# figures their runs get, so no script names a scenario for it.
SCENARIOS = []
LAYOUT = {}


def scenario_key(name):
    """Sort key: the scenarios of SCENARIOS in its order, then the others by name."""
    return (SCENARIOS.index(name) if name in SCENARIOS else len(SCENARIOS), name)

DPI = 90
CLIP_FLOOR = 1e-17  # exact zeros on a log axis are drawn here (said in captions)


def log(msg):
    print(msg, flush=True)


def skip(what, why):
    log("skipped: %s (%s)" % (what, why))


def require_matplotlib(script):
    """Import matplotlib with the Agg backend or exit 2 with a one-line message."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        sys.stderr.write("%s: matplotlib is not importable by %s; install Debian's python3-matplotlib "
                         "(apt-get install python3-matplotlib) and run with /usr/bin/python3\n"
                         % (script, sys.executable))
        sys.exit(2)
    plt.rcParams.update({
        "figure.dpi": DPI, "savefig.dpi": DPI, "font.size": 8, "axes.titlesize": 9,
        "axes.labelsize": 8, "legend.fontsize": 7, "xtick.labelsize": 7, "ytick.labelsize": 7,
        "lines.linewidth": 1.0, "axes.grid": True, "grid.alpha": 0.3, "legend.framealpha": 0.8,
    })
    return matplotlib, plt


def integrator_key(name):
    base = name.split(" ")[0]
    return (INTEGRATORS.index(base) if base in INTEGRATORS else len(INTEGRATORS), name)


def integrator_style(name):
    """Colour and marker fixed per integrator, so every figure uses the same ones."""
    k = INTEGRATORS.index(name) if name in INTEGRATORS else (sum(map(ord, name)) % 10)
    return {"color": "C%d" % (k % 10), "marker": MARKERS[k % len(MARKERS)]}


# ---------------------------------------------------------------------------
# Loading

# quadbench's JSON rule for non-finite numbers (docs/outputs.md): NaN and
# +/-inf are the strings "nan", "inf", "-inf" (the CSV files' tokens); null
# means "does not apply".  read_json turns those strings back into floats.
NON_FINITE = {"nan": float("nan"), "inf": float("inf"), "-inf": float("-inf")}


def json_numbers(x):
    if isinstance(x, str):
        return NON_FINITE.get(x, x)
    if isinstance(x, list):
        return [json_numbers(v) for v in x]
    if isinstance(x, dict):
        return {k: json_numbers(v) for k, v in x.items()}
    return x


def read_json(path):
    with open(path, encoding="utf-8") as f:
        return json_numbers(json.load(f))


def read_study_json(results, *parts):
    """results/<parts...> read as read_json does; None when the study has not
    written it (a partial `reproduce --only` run)."""
    path = os.path.join(results, *parts)
    return read_json(path) if os.path.isfile(path) else None


def read_rows(path):
    """A CSV file as a list of dicts of strings."""
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def to_float(s):
    if s is None or s == "":
        return float("nan")
    try:
        return float(s)
    except ValueError:
        return float("nan")


def read_columns(path):
    """A CSV file as {column: numpy array}; numeric columns as float (empty -> nan),
    the others as arrays of str."""
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        header = next(reader)
        cols = [[] for _ in header]
        for row in reader:
            if not row:
                continue
            for k in range(len(header)):
                cols[k].append(row[k] if k < len(row) else "")
    out = {}
    for name, values in zip(header, cols):
        try:
            out[name] = np.array([float(v) if v != "" else np.nan for v in values], dtype=float)
        except ValueError:
            out[name] = np.array(values, dtype=object)
    return out


def quat_to_matrix(w, x, y, z):
    """Rotation matrices (N,3,3) of Hamilton quaternions (normalised first)."""
    n = np.sqrt(w * w + x * x + y * y + z * z)
    n[n == 0] = 1.0
    w, x, y, z = w / n, x / n, y / n, z / n
    R = np.empty((len(w), 3, 3))
    R[:, 0, 0] = 1 - 2 * (y * y + z * z)
    R[:, 0, 1] = 2 * (x * y - w * z)
    R[:, 0, 2] = 2 * (x * z + w * y)
    R[:, 1, 0] = 2 * (x * y + w * z)
    R[:, 1, 1] = 1 - 2 * (x * x + z * z)
    R[:, 1, 2] = 2 * (y * z - w * x)
    R[:, 2, 0] = 2 * (x * z - w * y)
    R[:, 2, 1] = 2 * (y * z + w * x)
    R[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def euler_from_rows(r11, r21, r31, r32, r33):
    """Z-Y-X Euler angles (roll, pitch, yaw) in rad from rotation-matrix entries."""
    roll = np.arctan2(r32, r33)
    pitch = np.arcsin(np.clip(-r31, -1.0, 1.0))
    yaw = np.arctan2(r21, r11)
    return roll, pitch, yaw


def euler_deg(traj):
    """Actual and desired Euler angles in degrees; roll and yaw unwrapped."""
    r, p, y = traj.euler()
    rd, pd, yd = traj.euler_desired()
    un = lambda a: np.degrees(np.unwrap(a))
    return (un(r), np.degrees(p), un(y)), (un(rd), np.degrees(pd), un(yd))


class Trajectory:
    """runs/<scenario>/trajectory.csv (+ summary.json next to it)."""

    def __init__(self, directory):
        self.directory = directory
        self.c = read_columns(os.path.join(directory, "trajectory.csv"))
        spath = os.path.join(directory, "summary.json")
        self.summary = read_json(spath) if os.path.isfile(spath) else {}
        self.t = self.c["t"]
        self.name = self.summary.get("scenario", os.path.basename(os.path.normpath(directory)))

    def __getitem__(self, key):
        return self.c[key]

    def has(self, *keys):
        return all(k in self.c for k in keys)

    def vec(self, *keys):
        return np.column_stack([self.c[k] for k in keys])

    @property
    def p(self):
        return self.vec("px", "py", "pz")

    @property
    def xd(self):
        return self.vec("xd", "yd", "zd")

    @property
    def v(self):
        return self.vec("vx", "vy", "vz")

    @property
    def vd(self):
        """Desired velocity ẋd: the reference's derivative the controller used
        (trajectory.csv's vxd, vyd, vzd; quadbench writes them, so no profile
        is evaluated here)."""
        return self.vec("vxd", "vyd", "vzd")

    @property
    def is_full(self):
        """False for attitude-only runs (position columns absent or identically zero)."""
        if not self.has("px", "py", "pz", "xd", "yd", "zd"):
            return False
        return bool(np.any(self.p != 0) or np.any(self.xd != 0))

    def euler(self):
        c = self.c
        return euler_from_rows(c["r11"], c["r21"], c["r31"], c["r32"], c["r33"])

    def euler_desired(self):
        c = self.c
        R = quat_to_matrix(c["qdw"], c["qdx"], c["qdy"], c["qdz"])
        return euler_from_rows(R[:, 0, 0], R[:, 1, 0], R[:, 2, 0], R[:, 2, 1], R[:, 2, 2])

    def events(self, kind=None):
        """[(time, name)] of the run's events, optionally only those of one kind
        ("time" or "state"), sorted."""
        return sorted(((e.get("time"), e.get("name", "")) for e in self.summary.get("events", [])
                       if isinstance(e.get("time"), (int, float))
                       and (kind is None or e.get("kind") == kind)), key=lambda e: (e[0], e[1]))

    def index_at(self, time):
        """Row index nearest to `time` (the last such row when an event row duplicates it)."""
        if not (self.t[0] - 1e-9 <= time <= self.t[-1] + 1e-9):
            raise ValueError("t = %g s is outside this run (%g to %g s)" % (time, self.t[0], self.t[-1]))
        d = np.abs(self.t - time)
        m = d.min()
        return int(np.nonzero(d == m)[0][-1])

    def at(self, key, time):
        return float(self.c[key][self.index_at(time)])

    def windows(self, key="thrust_cut"):
        """Maximal [start, end] time windows where column `key` is nonzero."""
        if key not in self.c:
            return []
        on = self.c[key] != 0
        out = []
        k = 0
        n = len(on)
        while k < n:
            if on[k]:
                j = k
                while j + 1 < n and on[j + 1]:
                    j += 1
                lo = self.t[k]  # an event row carries the state after the switch
                hi = self.t[j + 1] if j + 1 < n else self.t[j]
                out.append((float(lo), float(hi)))
                k = j + 1
            else:
                k += 1
        return out


def load_trajectory(results, scenario):
    d = os.path.join(results, "runs", scenario)
    if not os.path.isfile(os.path.join(d, "trajectory.csv")):
        return None
    return Trajectory(d)


def scenario_toml(summary, repo_root):
    """The scenario TOML of a run (dict) or None; Python >= 3.11 has tomllib."""
    path = summary.get("scenario_file")
    if not path:
        return None
    if not os.path.isabs(path):
        path = os.path.join(repo_root, path)
    try:
        import tomllib
        with open(path, "rb") as f:
            return tomllib.load(f)
    except Exception:  # missing file, old Python, bad TOML: callers fall back
        return None


# ---------------------------------------------------------------------------
# compare/<scenario>

class Compare:
    """compare.csv + compare.json (+ timeseries.csv) of one scenario."""

    NUMERIC = ["dt", "rtol", "atol", "err_pos_max", "err_pos_final", "err_att_max", "err_vel_max",
               "err_rate_max", "orth_max", "qnorm_max", "wall_s", "field_evals_total", "rhs_evals", "steps",
               "exponentials", "event_iterations", "event_evals", "dense_output_evals", "output_evals",
               "newton_iterations", "rhs_evals_jacobian", "error_test_failures", "resolved"]

    def __init__(self, directory):
        self.directory = directory
        self.scenario = os.path.basename(os.path.normpath(directory))
        rows = read_rows(os.path.join(directory, "compare.csv"))
        for r in rows:
            for k in self.NUMERIC:
                if k in r:
                    r[k] = to_float(r[k])
        self.rows = sorted(rows, key=row_key)
        jpath = os.path.join(directory, "compare.json")
        self.meta = read_json(jpath) if os.path.isfile(jpath) else {}
        self.scenario = self.meta.get("scenario", self.scenario)
        u = self.meta.get("uncertainty", {}) or {}
        self.uncertainty = {k: u.get(k) for k in ("err_pos_max", "err_att_max", "err_vel_max")}
        self.orders = self.meta.get("observed_orders", {}) or {}
        self.reference_available = bool(self.meta.get("reference_available", True))
        # Attitude-only scenarios have no position: they are judged by the attitude error
        # (compare.json's primary_metric; older files: decided from the data).
        pos = [r.get("err_pos_max") for r in rows if finite(r.get("err_pos_max"))]
        self.metric = self.meta.get("primary_metric") or (
            "err_pos_max" if any(v > 0 for v in pos) else "err_att_max")
        if self.metric not in ("err_pos_max", "err_att_max"):
            self.metric = "err_pos_max"
        tpath = os.path.join(directory, "timeseries.csv")
        self.timeseries_path = tpath if os.path.isfile(tpath) else None

    @property
    def metric_label(self):
        return {"err_pos_max": "max position error (m)",
                "err_att_max": "max attitude error (rad)"}[self.metric]

    @property
    def metric_unit(self):
        return "m" if self.metric == "err_pos_max" else "rad"

    def u(self, column=None):
        v = self.uncertainty.get(column or self.metric)
        return v if finite(v) else None

    def resolved(self, row, column=None):
        """Is `column` of `row` above the reference uncertainty?  For the primary metric
        the CSV's own flag decides; for the other columns, the matching uncertainty."""
        column = column or self.metric
        v = row.get(column)
        if not finite(v):
            return False
        if column == self.metric and finite(row.get("resolved")):
            return row["resolved"] == 1
        u = self.u(column)
        return u is None or v > u

    def located(self, completed=True):
        return [r for r in self.rows if r.get("events") == "located"
                and (not completed or r.get("status") == "completed")]

    def integrators(self, rows=None):
        return sorted({r["integrator"] for r in (rows if rows is not None else self.rows)},
                      key=integrator_key)

    def order(self, integrator, events="located"):
        key = integrator if events == "located" else "%s (%s)" % (integrator, events)
        o = self.orders.get(key) or {}
        v = o.get("observed_order")
        return v if finite(v) else None


def fit_order(C, integrator, events="located"):
    """Observed order: compare.json's value, or for attitude-only scenarios (where
    compare.json fits the position error, all zero) the same rule applied to the
    attitude error here.  Returns (order or None, marker "" or "*")."""
    o = C.order(integrator, events)
    if o is not None or C.metric == "err_pos_max":
        return o, ""
    rows = [r for r in C.rows if r["integrator"] == integrator and r["events"] == events
            and is_fixed(r) and r["status"] == "completed" and finite(r[C.metric])]
    u = C.u() or 0.0
    pts = [(r["dt"], r[C.metric]) for r in rows if 10 * u < r[C.metric] < 1.0]
    if len(pts) < 2:
        return None, "*"
    h, e = np.log(np.array(pts)).T
    return float(np.polyfit(h, e, 1)[0]), "*"


def finite(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def is_fixed(row):
    return finite(row.get("dt"))


def setting_label(row):
    if is_fixed(row):
        return "dt=%g" % row["dt"]
    if finite(row.get("rtol")):
        return "tol=%g" % row["rtol"]
    return "?"


def row_key(r):
    """Integrator (registry order), located before naive, larger step/tolerance first."""
    h = r.get("dt") if finite(r.get("dt")) else r.get("rtol")
    h = h if finite(h) else 0.0
    return (integrator_key(r.get("integrator", "")), r.get("events", "") != "located",
            r.get("events", ""), -h)


def load_compares(results):
    base = os.path.join(results, "compare")
    out = []
    if os.path.isdir(base):
        for name in sorted(os.listdir(base)):
            d = os.path.join(base, name)
            if os.path.isfile(os.path.join(d, "compare.csv")):
                out.append(Compare(d))
    return out


def read_timeseries(path):
    """timeseries.csv -> {(integrator, setting, events): {col: array}}, sorted by t."""
    c = read_columns(path)
    out = {}
    keys = list(zip(c["integrator"], c["setting"], c["events"]))
    idx = {}
    for i, k in enumerate(keys):
        idx.setdefault(k, []).append(i)
    for k, rows in idx.items():
        rows = np.array(rows)
        order = np.argsort(c["t"][rows], kind="stable")
        out[k] = {name: c[name][rows][order] for name in ("t", "err_pos", "err_att", "orth", "qnorm")
                  if name in c}
    return out


def setting_value(setting):
    """'dt=0.005' -> ('dt', 0.005)."""
    kind, _, value = setting.partition("=")
    return kind, to_float(value)


# ---------------------------------------------------------------------------
# lyapunov/

def lyapunov_dirs(results):
    """{scenario: [base dir or None, [(label, dir), ...] of the integrator variants]}."""
    base = os.path.join(results, "lyapunov")
    out = {}
    if not os.path.isdir(base):
        return out
    for name in sorted(os.listdir(base)):
        d = os.path.join(base, name)
        if not (os.path.isfile(os.path.join(d, "lyapunov.csv"))
                and os.path.isfile(os.path.join(d, "lyapunov.json"))):
            continue
        scenario, sep, variant = name.partition("__")
        entry = out.setdefault(scenario, [None, []])
        if sep:
            entry[1].append((variant, d))
        else:
            entry[0] = d
    for entry in out.values():
        entry[1].sort(key=lambda lv: (integrator_key(lv[0].split("_dt")[0]), lv[0]))
    return out


# ---------------------------------------------------------------------------
# Figure names (stable; report.py links exactly these)

def fig_path(results, name):
    return os.path.join(results, "figures", name + ".png")


def fig_link(name):
    return "figures/%s.png" % name


def fmt(v, digits=3):
    """Compact number: `digits` significant digits, trailing zeros dropped; plain
    notation in [1e-3, 1e4), else 1.23e-8 style."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    if not finite(v):
        return str(v)
    if v == 0:
        return "0"
    a = abs(v)
    if 1e-3 <= a < 1e4:
        decimals = max(0, digits - 1 - int(math.floor(math.log10(a))))
        s = "%.*f" % (decimals, v)
        if "." in s:
            s = s.rstrip("0").rstrip(".")
        return s
    mant, _, exp = ("%.*e" % (digits - 1, v)).partition("e")
    if "." in mant:
        mant = mant.rstrip("0").rstrip(".")
    return "%se%d" % (mant, int(exp))


def compact_png(path, colors=128, octree=False):
    """Re-save a PNG with a 128-colour palette (about 3x smaller; line plots lose
    nothing visible).  Pillow comes with matplotlib (it writes matplotlib's PNGs);
    without it the file is left as it is.  octree: Pillow's fast octree instead of
    median cut, which can merge the colour of a thin line few pixels carry into a
    grey (the work–precision grids, whose thin lines are told apart by colour)."""
    try:
        from PIL import Image
    except ImportError:
        return
    with Image.open(path) as im:
        q = im.convert("RGB").quantize(colors=colors, method=getattr(Image, "Quantize", Image).FASTOCTREE) if octree else \
            im.convert("RGB").quantize(colors=colors)
    tmp = path + ".tmp.png"
    q.save(tmp, optimize=True)
    os.replace(tmp, path)


# ---------------------------------------------------------------------------
# Work–precision small multiples (figures.py's and bench/peers/perf_figure.py's)

# The work–precision figure's rows: which integrators each one draws, by the
# registry's `family` and `adaptive` (list.json).  A family no row takes gets
# a row of its own, titled by its name.
WORK_PRECISION_ROWS = [
    ("fixed step, flat and quaternion",
     lambda family, adaptive: not adaptive and family in ("flat", "quaternion")),
    ("fixed step, Lie group", lambda family, adaptive: not adaptive and family == "group"),
    ("adaptive Runge–Kutta pairs, flat and Lie group",
     lambda family, adaptive: adaptive and family in ("flat", "group")),
    ("SUNDIALS, CVODE and ARKODE", lambda family, adaptive: family in ("cvode", "arkode")),
]
ROW_COLOURS = ["C0", "C1", "C2", "C3", "C4", "C5", "C6", "C8", "C9"]  # no grey (C7): grey is context
CONTEXT_STYLE = {"color": "0.82", "linewidth": 0.8, "zorder": 1}


def work_precision_rows(names, other=None):
    """[(title, [integrators])] of the rows that have integrators among `names`, in
    WORK_PRECISION_ROWS's order, then the rows of those no row takes, titled
    other(name) (default: adaptive or fixed step, and the family)."""
    unknown = "not in list.json"
    other = other or (lambda n: "%s, %s" % ("adaptive" if n in ADAPTIVE else "fixed step", FAMILY.get(n, unknown)))
    rows = [(title, [n for n in names if n in FAMILY and takes(FAMILY[n], n in ADAPTIVE)])
            for title, takes in WORK_PRECISION_ROWS]
    taken = {n for _, members in rows for n in members}
    for n in names:
        if n not in taken:
            title = other(n)
            row = next((r for r in rows if r[0] == title), None)
            if row is None:
                rows.append((title, []))
                row = rows[-1]
            row[1].append(n)
            taken.add(n)
    return [(title, members) for title, members in rows if members]


def label_line_ends(ax, ends, fontsize=7.0):
    """Name each line at its last point, right of it, in its colour; labels that would
    overlap are moved apart vertically (a thin leader then joins label and point).
    `ends` is [(x, y, text, colour)] in data coordinates of a log-log axis whose
    limits and position are final."""
    if not ends:
        return
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    box = ax.get_window_extent()
    height = 1.25 * fontsize / 72.0 * ax.figure.dpi / box.height  # one text line, in axes fractions
    char = 0.6 * fontsize / 72.0 * ax.figure.dpi / box.width
    frac = lambda v, a, b: (math.log10(v) - math.log10(a)) / (math.log10(b) - math.log10(a))
    labels = sorted(({"x": frac(x, x0, x1) + 0.012, "y": frac(y, y0, y1), "at": (x, y), "text": t, "colour": c}
                     for x, y, t, c in ends), key=lambda l: (l["y"], l["x"]))
    for l in labels:
        l["y0"], l["w"] = l["y"], char * len(l["text"])

    def overlapping(a, b):
        return a["x"] < b["x"] + b["w"] and b["x"] < a["x"] + a["w"] and abs(a["y"] - b["y"]) < height

    def settle(step):  # push labels up (step > 0) or down until no two overlap
        for _ in range(len(labels)):
            moved = False
            order = sorted(labels, key=lambda l: (l["y"] * step, l["x"]))
            for i, l in enumerate(order):
                for m in order[:i]:
                    if overlapping(l, m):
                        l["y"] = m["y"] + step
                        moved = True
            if not moved:
                return

    settle(height)
    top = 1.0 - 0.5 * height
    if max(l["y"] for l in labels) > top:  # the stack left the axes at the top: build it down from there
        for l in labels:
            l["y"] = min(l["y"], top)
        settle(-height)
    for l in labels:
        moved = abs(l["y"] - l["y0"]) > 0.3 * height
        ax.annotate(l["text"], xy=l["at"], xycoords="data", xytext=(l["x"], l["y"]), textcoords="axes fraction",
                    fontsize=fontsize, color=l["colour"], ha="left", va="center", annotation_clip=False, zorder=4,
                    bbox={"boxstyle": "square,pad=0.05", "facecolor": "white", "edgecolor": "none", "alpha": 0.75},
                    arrowprops={"arrowstyle": "-", "color": l["colour"], "linewidth": 0.5,
                                "shrinkA": 0, "shrinkB": 2} if moved else None)


def work_precision_grid(plt, rows, curves, columns, ylabel, title, markers=None, linestyles=None, decorate=None,
                        width=10.0, row_height=2.5):
    """Work–precision as small multiples: one row of axes per entry of `rows`
    ([(title, [name])], from work_precision_rows), one column per entry of `columns`
    ([(key, x label)]); curves[(name, key)] = (xs, ys), drawn log-log.  In its row a
    method has its own colour (ROW_COLOURS, in the row's order) and is named at its
    last point; the methods of the other rows are drawn faint (CONTEXT_STYLE).
    markers/linestyles: {name: marker or linestyle}; decorate(ax) adds per-axes
    furniture (bands, target lines).  Returns the figure."""
    markers, linestyles = markers or {}, linestyles or {}
    names = [n for _, members in rows for n in members]
    colour = {n: ROW_COLOURS[k % len(ROW_COLOURS)] for _, members in rows for k, n in enumerate(members)}
    width_of = {n: max(2.0 - 0.25 * k, 1.0) for _, members in rows for k, n in enumerate(members)}
    size_of = {n: max(4.5 - 0.4 * k, 2.5) for _, members in rows for k, n in enumerate(members)}
    fig, axes = plt.subplots(len(rows), len(columns), figsize=(width, 0.9 + row_height * len(rows)), sharex="col",
                             sharey=True, squeeze=False)
    for col, (x, _) in enumerate(columns):
        xs = [v for (_, xx), (vs, _) in curves.items() if xx == x for v in vs]
        for row, (row_title, members) in enumerate(rows):
            ax = axes[row, col]
            for n in names:
                if n not in members:
                    ax.loglog(*curves[(n, x)], linestyle=linestyles.get(n, "-"), **CONTEXT_STYLE)
            for n in members:  # later lines thinner: one drawn over another leaves a rim
                ax.loglog(*curves[(n, x)], marker=markers.get(n, "o"), markersize=size_of[n],
                          linewidth=width_of[n], linestyle=linestyles.get(n, "-"), color=colour[n], zorder=3)
            if decorate:
                decorate(ax)
            if col == 0:
                ax.set_title(row_title, loc="left", fontsize=8)
        if xs:  # room on the right for the labels at the line ends
            lo, hi = math.log10(min(xs)), math.log10(max(xs))
            span = max(hi - lo, 0.5)
            axes[0, col].set_xlim(10 ** (lo - 0.04 * span), 10 ** (hi + 0.30 * span))
    for col, (_, xlabel) in enumerate(columns):
        axes[-1, col].set_xlabel(xlabel)
    fig.supylabel(ylabel, fontsize=8)
    fig.suptitle(title, fontsize=9)
    extra = title.count("\n")  # tight_layout leaves room for one line of suptitle
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.16 * extra / fig.get_figheight()) if extra else None)
    for col, (x, _) in enumerate(columns):
        for row, (_, members) in enumerate(rows):
            label_line_ends(axes[row, col], [(curves[(n, x)][0][-1], curves[(n, x)][1][-1], n, colour[n])
                                             for n in members if curves[(n, x)][0]])
    return fig


# ---------------------------------------------------------------------------
# What every study module shares: the figure manifest, the report being
# written, Markdown tables, the gains of a run (scripts/qbstudies.py lists
# the modules; each has figures(F, plt, results) and section(R, table, results)).

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

LIMIT_STYLE = {"color": "C3", "linestyle": ":", "linewidth": 0.9}
DESIRED_STYLE = {"color": "k", "linestyle": "--", "linewidth": 0.9}


class Figures:
    """Collects the manifest entries of the figures written."""

    def __init__(self, results, plt):
        self.results = results
        self.plt = plt
        self.dir = os.path.join(results, "figures")
        os.makedirs(self.dir, exist_ok=True)
        self.entries = []

    def save(self, fig, name, group, scenario, caption, octree=False):
        path = fig_path(self.results, name)
        fig.savefig(path + ".tmp.png", dpi=DPI)
        self.plt.close(fig)
        compact_png(path + ".tmp.png", octree=octree)
        os.replace(path + ".tmp.png", path)
        self.add(name, group, scenario, caption)

    def add(self, name, group, scenario, caption):
        self.entries.append({"name": name, "group": group, "scenario": scenario, "caption": caption,
                             "order": len(self.entries)})
        log("wrote %s" % fig_path(self.results, name))

    def adopt(self, name, group, scenario, caption):
        """Register a PNG another script drew at fig_path(name)."""
        self.plt.close("all")
        compact_png(fig_path(self.results, name))
        self.add(name, group, scenario, caption)

    def write_manifest(self):
        path = os.path.join(self.dir, "figures.json")
        # Remove the figures of a previous manifest that this run did not redraw.
        if os.path.isfile(path):
            try:
                old = {e["name"] for e in read_json(path).get("figures", [])}
            except (ValueError, KeyError, TypeError):
                old = set()
            for name in sorted(old - {e["name"] for e in self.entries}):
                stale = fig_path(self.results, name)
                if os.path.isfile(stale):
                    os.remove(stale)
                    log("removed stale %s" % stale)
        entries = sorted(self.entries, key=lambda e: e["name"])
        with open(path + ".tmp", "w", encoding="utf-8") as f:
            json.dump({"figures": entries}, f, indent=1, sort_keys=True)
            f.write("\n")
        os.replace(path + ".tmp", path)
        log("wrote %s (%d figures)" % (path, len(entries)))


def table(headers, rows):
    """A Markdown table; `|` and newlines in cells escaped."""
    def cell(v):
        return str(v).replace("|", "\\|").replace("\n", " ")
    out = ["| " + " | ".join(cell(h) for h in headers) + " |",
           "|" + "|".join("---" for _ in headers) + "|"]
    out += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows]
    return "\n".join(out)


def ftime(t):
    """A time in s, as many digits as it has (11.45, not 11.5)."""
    return "%g" % round(t, 9) if finite(t) else "—"


def anchor(heading):
    """The anchor GitHub gives a Markdown heading (lower case; letters, digits,
    spaces, hyphens and underscores kept; spaces to hyphens)."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


class Report:
    """REPORT.md being written: its parts, what was skipped, the figure manifest,
    and the inputs several sections read (the default runs, the comparisons)."""

    def __init__(self, results, quick):
        self.results = results
        self.quick = quick
        self.parts = []
        self.skipped = []
        mpath = os.path.join(results, "figures", "figures.json")
        self.figures = []
        if os.path.isfile(mpath):
            self.figures = read_json(mpath).get("figures", [])
        else:
            self.skip("figures", "no figures/figures.json (run scripts/figures.py first)")
        self.embedded = set()
        self.runs = {}  # scenario -> Trajectory of runs/<scenario>/, in scenario order
        rdir = os.path.join(results, "runs")
        for s in sorted(os.listdir(rdir) if os.path.isdir(rdir) else [], key=scenario_key):
            T = load_trajectory(results, s)
            if T is not None:
                self.runs[s] = T
        self.compares = {C.scenario: C for C in load_compares(results)}

    def add(self, text=""):
        self.parts.append(text)

    def skip(self, what, why):
        self.skipped.append("%s: %s" % (what, why))
        skip(what, why)

    def embed(self, group, scenario=None, names=None):
        """Embed the manifest's figures of a group (and scenario) whose PNG exists."""
        for e in sorted(self.figures, key=lambda e: (e.get("order", 0), e["name"])):
            if e["group"] != group or (scenario is not None and e["scenario"] != scenario):
                continue
            if names is not None and e["name"] not in names:
                continue
            if e["name"] in self.embedded:
                continue
            if not os.path.isfile(fig_path(self.results, e["name"])):
                self.skip("figure %s" % e["name"], "listed in figures.json but missing")
                continue
            self.embedded.add(e["name"])
            self.add("![%s](%s)\n\n*%s*\n" % (e["name"], fig_link(e["name"]), e["caption"]))

    def text(self):
        return "\n".join(self.parts).rstrip() + "\n"


def err_text(C, row, column):
    """A Compare row's error in `column`, "< u" when below the reference uncertainty."""
    v = row.get(column)
    if not finite(v):
        return "—"
    if not C.resolved(row, column):
        u = C.u(column)
        return "< %s" % fmt(u) if u is not None else fmt(v)
    return fmt(v)


class Ctx:
    """Gains and vehicle of a run, from its scenario TOML (the paper's values, docs/model.md §6, when unreadable)."""

    def __init__(self, traj):
        doc = scenario_toml(traj.summary, REPO) or {}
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


def simpson(t, y):
    """Composite Simpson on a uniform grid with an even number of intervals (else trapezoid)."""
    h = np.diff(t)
    if len(t) >= 3 and (len(t) - 1) % 2 == 0 and np.allclose(h, h[0], rtol=1e-9, atol=1e-12):
        return float(h[0] / 3 * (y[0] + y[-1] + 4 * y[1:-1:2].sum() + 2 * y[2:-1:2].sum()))
    return float(np.sum(0.5 * h * (y[1:] + y[:-1])))
