#!/usr/bin/python3
"""SciPy peer: the helix closed loop (docs/model.md §6 S1) re-implemented in NumPy.

An independent re-implementation of docs/model.md §2 (plant on the flat 18-state:
p, v, R row-major, Ω) and §3.1 (geometric tracking control, GTC) with the
EXACT feed-forward: Ωd = vee(Rdᵀ Ṙd) and Ω̇d = vee(Rdᵀ R̈d − Ωd^ Ωd^), Ṙd and
R̈d from the derivatives of the unit vectors b3d = A/|A| and
b2d = (b3d × b1c)/|b3d × b1c| (docs/model.md §3.1 formulas; Ȧ, Ä along the closed-loop
flow with v̇ from the applied thrust).  Nothing is imported from quadbench:
the parameters are read from the scenario file (scenarios/helix.toml by
default; only GTC with exact feed-forward, no saturation, no cut-off and
reference terms "rate", "sine", "cosine" plus constant offsets, i.e. no
breakpoint after t0, are accepted).

Each (method, tolerance) is integrated with scipy.integrate.solve_ivp
(rtol = atol = tol, t_eval = quadbench's output grid, so outputs come from
the method's dense output), timed in-process with time.perf_counter around
solve_ivp ONLY (the median of --repeat solves), and reported in the JSON
shape of the C++ peers:

  {"name": "scipy-RK45", "scenario": "helix", "setting": "tol=1e-08",
   "rtol": ..., "atol": ..., "wall_s": median, "wall_all": [...],
   "cpu_s": median time.thread_time over the same solves,
   "rhs_evals": field calls (all of them, LSODA's finite-difference
   Jacobian columns included), "steps": -1 (solve_ivp does not say),
   "err_pos_max": max |p - p_ref| over the common output grid,
   "completed": bool, "reason": solver message}

Reference for err_pos_max: --reference-csv PATH (rows "t,px,py,pz"; the
C++ perf driver passes quadbench's CVODE Adams 1e-12 reference, so that
every method and peer is measured against the same reference), or, without
it, the script's own DOP853 solution at rtol = atol = 1e-13 (the JSON says
which, under "reference").

Usage:
  helix_scipy.py --methods RK45,DOP853,LSODA --tols 1e-6,1e-8 [--repeat 3]
                 [--reference-csv ref.csv] [--max-wall 5] [--stop-below 1e-9]
                 [--json-out results.json] [--trajectory-out traj.csv]
  helix_scipy.py --check-derivatives     # Ωd, Ω̇d against central differences

--trajectory-out writes the trajectory (t, p, v, R, Ω, 17 digits) of the
last run; the peer tests compare it with quadbench's on the output grid.
Always run with /usr/bin/python3 (the system interpreter has NumPy/SciPy).
"""

import argparse
import json
import math
import os
import statistics
import sys
import time
import tomllib

import numpy as np
import scipy
from scipy.integrate import solve_ivp

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_SCENARIO = os.path.normpath(os.path.join(HERE, "..", "..", "scenarios", "helix.toml"))
E3 = np.array([0.0, 0.0, 1.0])


# ----------------------------------------------------------------- algebra --

def cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def hat(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def vee(m):
    """Vector of the skew part: ½(m21 − m12, m02 − m20, m10 − m01)."""
    return 0.5 * np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])


def unit_jet(a, da, dda):
    """u = a/|a| and its first two time derivatives (docs/model.md §3.1)."""
    n = math.sqrt(a @ a)
    n3 = n * n * n
    n5 = n3 * n * n
    a_da = a @ da
    u = a / n
    du = da / n - a * (a_da / n3)
    ddu = dda / n - 2.0 * da * (a_da / n3) - a * ((da @ da + a @ dda) / n3) + 3.0 * a * (a_da * a_da / n5)
    return u, du, ddu


# --------------------------------------------------------------- scenario --

class Profile:
    """offset + Σ terms, with derivatives 0..4 (kinds rate, sine, cosine)."""

    def __init__(self, spec, key, t0):
        self.offset = 0.0
        self.terms = []
        if isinstance(spec, (int, float)):
            self.offset = float(spec)
            return
        self.offset = float(spec.get("offset", 0.0))
        for term in spec.get("terms", []):
            kind = term["kind"]
            if kind == "rate":
                if term["start"] > t0:
                    raise SystemExit(f"{key}: a rate term starting after t0 is a breakpoint; not supported")
            elif kind not in ("sine", "cosine"):
                raise SystemExit(f"{key}: term kind '{kind}' not supported by the SciPy peer")
            self.terms.append(dict(term))

    def jet(self, t):
        d = [self.offset, 0.0, 0.0, 0.0, 0.0]
        for term in self.terms:
            kind = term["kind"]
            if kind == "rate":
                d[0] += term["rate"] * (t - term["start"])
                d[1] += term["rate"]
                continue
            a, w = term["amplitude"], term["omega"]
            arg = w * t + term.get("phase", 0.0)
            s, c = math.sin(arg), math.cos(arg)
            if kind == "sine":
                vals = (s, w * c, -w * w * s, -w ** 3 * c, w ** 4 * s)
            else:
                vals = (c, -w * s, -w * w * c, w ** 3 * s, w ** 4 * c)
            for k in range(5):
                d[k] += a * vals[k]
        return d


def rotation_from_axis_angle(axis, angle):
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    K = hat(axis)
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


class Helix:
    """The helix closed loop: parameters from the scenario file."""

    def __init__(self, path):
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
        self.path = path
        self.name = doc["scenario"]["name"]
        ctl = doc["controller"]
        if ctl["type"] != "gtc" or ctl["feedforward"] != "exact" or "attitude_override" in ctl:
            raise SystemExit("the SciPy peer implements GTC with exact feed-forward only")
        if "saturation" in doc["vehicle"] or "cutoff" in doc:
            raise SystemExit("the SciPy peer implements neither saturation nor the thrust cut-off")
        veh = doc["vehicle"]
        self.m = float(veh["mass"])
        self.g = float(veh["gravity"])
        J = np.asarray(veh["inertia"], dtype=float)
        self.J = np.diag(J) if J.ndim == 1 else J
        self.Jinv = np.linalg.inv(self.J)
        self.kx = np.asarray(ctl["kx"], dtype=float)
        self.kv = np.asarray(ctl["kv"], dtype=float)
        self.kR = float(ctl["kR"])
        self.kW = float(ctl["kOmega"])
        sim = doc["simulation"]
        self.t0 = 0.0
        self.t_final = float(sim["t_final"])
        self.output_step = float(sim["output_step"])
        pos = doc["reference"]["position"]
        self.ref = [Profile(pos[k], "reference.position." + k, self.t0) for k in ("x", "y", "z")]
        self.heading = Profile(pos["heading"], "reference.position.heading", self.t0)
        ini = doc["initial"]
        att = ini["attitude"]
        if "axis" in att:
            R0 = rotation_from_axis_angle(att["axis"], math.radians(att["angle_deg"]))
        elif "matrix" in att:
            R0 = np.asarray(att["matrix"], dtype=float)
        else:
            raise SystemExit("initial.attitude: only the axis/angle_deg and matrix forms are supported")
        self.y0 = np.concatenate([np.asarray(ini["position"], float), np.asarray(ini["velocity"], float),
                                  R0.reshape(9), np.asarray(ini["angular_velocity"], float)])
        self.calls = 0
        self.last_cpu = 0.0

    def grid(self):
        """quadbench's output grid: t0 + k·h (no accumulated sums), then t_final."""
        span = self.t_final - self.t0
        n = int(math.floor(span / self.output_step + 1e-9))
        tol = 1e-12 * max(1.0, abs(self.t_final))
        ts = [self.t0 + float(k) * self.output_step for k in range(n + 1)]
        ts = [t for t in ts if t < self.t_final - tol]
        ts.append(self.t_final)
        return np.array(ts)

    def desired(self, t, y):
        """GTC's Rd, Ωd, Ω̇d, A and f at (t, y) (docs/model.md §3.1, exact feed-forward)."""
        p, v = y[0:3], y[3:6]
        R = y[6:15].reshape(3, 3)
        w = y[15:18]
        jets = [prof.jet(t) for prof in self.ref]
        xd = np.array([[j[k] for j in jets] for k in range(5)])  # xd[k] = k-th derivative
        m, g = self.m, self.g
        ex = p - xd[0]
        ev = v - xd[1]
        A = -self.kx * ex - self.kv * ev + m * g * E3 + m * xd[2]
        Re3 = R[:, 2]
        f = A @ Re3
        R_w_x_e3 = R @ cross(w, E3)
        dv = -g * E3 + (f / m) * Re3
        dev = dv - xd[2]
        dA = -self.kx * ev - self.kv * dev + m * xd[3]
        df = dA @ Re3 + A @ R_w_x_e3
        ddv = (df * Re3 + f * R_w_x_e3) / m
        ddA = -self.kx * dev - self.kv * (ddv - xd[3]) + m * xd[4]
        b3, db3, ddb3 = unit_jet(A, dA, ddA)
        psi = self.heading.jet(t)
        h = np.array([math.cos(psi[0]), math.sin(psi[0]), 0.0])
        h_perp = np.array([-math.sin(psi[0]), math.cos(psi[0]), 0.0])
        b1c, db1c, ddb1c = h, psi[1] * h_perp, psi[2] * h_perp - psi[1] ** 2 * h
        C = cross(b3, b1c)
        dC = cross(db3, b1c) + cross(b3, db1c)
        ddC = cross(ddb3, b1c) + 2.0 * cross(db3, db1c) + cross(b3, ddb1c)
        b2, db2, ddb2 = unit_jet(C, dC, ddC)
        b1 = cross(b2, b3)
        db1 = cross(db2, b3) + cross(b2, db3)
        ddb1 = cross(ddb2, b3) + 2.0 * cross(db2, db3) + cross(b2, ddb3)
        Rd = np.column_stack((b1, b2, b3))
        dRd = np.column_stack((db1, db2, db3))
        ddRd = np.column_stack((ddb1, ddb2, ddb3))
        Wd = vee(Rd.T @ dRd)
        Hd = hat(Wd)
        dWd = vee(Rd.T @ ddRd - Hd @ Hd)
        return Rd, Wd, dWd, f

    def __call__(self, t, y):
        self.calls += 1
        R = y[6:15].reshape(3, 3)
        w = y[15:18]
        Rd, Wd, dWd, f = self.desired(t, y)
        # M = −kR eR − kΩ eΩ + Ω×JΩ − J(Ω^ RᵀRd Ωd − RᵀRd Ω̇d)   (docs/model.md §3.1)
        RtRd = R.T @ Rd
        eR = 0.5 * vee(Rd.T @ R - R.T @ Rd)
        eW = w - RtRd @ Wd
        Jw = self.J @ w
        M = -self.kR * eR - self.kW * eW + cross(w, Jw) - self.J @ (cross(w, RtRd @ Wd) - RtRd @ dWd)
        out = np.empty(18)
        out[0:3] = y[3:6]
        out[3:6] = -self.g * E3 + (f / self.m) * R[:, 2]
        out[6:15] = (R @ hat(w)).reshape(9)
        out[15:18] = self.Jinv @ (M - cross(w, Jw))
        return out


# ------------------------------------------------------------------ runs --

def solve(model, method, tol, t_eval):
    model.calls = 0
    cpu0 = time.thread_time()
    start = time.perf_counter()
    sol = solve_ivp(model, (model.t0, model.t_final), model.y0, method=method, t_eval=t_eval,
                    rtol=tol, atol=tol)
    wall = time.perf_counter() - start
    model.last_cpu = time.thread_time() - cpu0
    return sol, wall, model.calls


def read_reference_csv(path):
    ref = {}
    with open(path) as fh:
        for line in fh:
            line = line.strip()
            if not line or line[0].isalpha():
                continue
            t, px, py, pz = (float(v) for v in line.split(",")[:4])
            ref[t] = np.array([px, py, pz])
    return ref


def max_position_error(sol, ref):
    worst, rows = 0.0, 0
    for k, t in enumerate(sol.t):
        r = ref.get(float(t))
        if r is None:
            continue
        e = float(np.linalg.norm(sol.y[0:3, k] - r))
        if not math.isfinite(e):
            return math.inf, rows
        worst = max(worst, e)
        rows += 1
    return worst, rows


def format_tol(tol):
    return "tol=%g" % tol  # the C++ side's label ("tol=1e-06")


def write_trajectory(path, sol):
    with open(path + ".tmp", "w") as fh:
        fh.write("t,px,py,pz,vx,vy,vz,r11,r12,r13,r21,r22,r23,r31,r32,r33,wx,wy,wz\n")
        for k, t in enumerate(sol.t):
            fh.write(",".join(repr(float(v)) for v in [t, *sol.y[:, k]]) + "\n")
    os.replace(path + ".tmp", path)


def check_derivatives(model):
    """Ωd and Ω̇d against central differences of Rd and Ωd along a trajectory."""
    sol = solve_ivp(model, (0.0, 3.0), model.y0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    worst = 0.0
    for t in (0.7, 1.3, 2.9):
        h = 1e-5
        Rm, Wm, _, _ = model.desired(t - h, sol.sol(t - h))
        Rp, Wp, _, _ = model.desired(t + h, sol.sol(t + h))
        R0, W0, dW0, _ = model.desired(t, sol.sol(t))
        W_fd = vee(R0.T @ (Rp - Rm) / (2 * h))
        dW_fd = (Wp - Wm) / (2 * h)
        e = max(np.abs(W_fd - W0).max() / (1 + np.abs(W0).max()), np.abs(dW_fd - dW0).max() / (1 + np.abs(dW0).max()))
        print(f"t = {t}: |Wd - fd| and |dWd - fd| relative max {e:.2e}")
        worst = max(worst, e)
    ok = worst < 1e-5
    print("derivatives", "OK" if ok else "MISMATCH")
    return 0 if ok else 1


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", default=DEFAULT_SCENARIO)
    ap.add_argument("--methods", default="RK45,DOP853,LSODA")
    ap.add_argument("--tols", default="1e-6,1e-8,1e-10")
    ap.add_argument("--repeat", type=int, default=1, help="timed solves per setting (median reported)")
    ap.add_argument("--reference-csv", help="reference rows t,px,py,pz (default: own DOP853 at 1e-13)")
    ap.add_argument("--max-wall", type=float, default=math.inf,
                    help="stop a method's sweep after a solve slower than this (s)")
    ap.add_argument("--stop-below", type=float, default=0.0,
                    help="stop a method's sweep once err_pos_max is at or below this (m)")
    ap.add_argument("--json-out", help="write the JSON here (atomically) instead of stdout")
    ap.add_argument("--trajectory-out", help="CSV of the last run's trajectory")
    ap.add_argument("--check-derivatives", action="store_true")
    args = ap.parse_args(argv)

    model = Helix(args.scenario)
    if args.check_derivatives:
        return check_derivatives(model)
    t_eval = model.grid()
    if args.reference_csv:
        ref = read_reference_csv(args.reference_csv)
        reference = {"kind": "csv", "path": os.path.abspath(args.reference_csv)}
    else:
        sol, wall, calls = solve(model, "DOP853", 1e-13, t_eval)
        ref = {float(t): sol.y[0:3, k].copy() for k, t in enumerate(sol.t)}
        reference = {"kind": "self", "method": "DOP853", "tol": 1e-13, "wall_s": wall, "rhs_evals": calls}

    results = []
    last = None
    for method in [m for m in args.methods.split(",") if m]:
        for tol in [float(v) for v in args.tols.split(",") if v]:
            walls, cpus, sol, calls = [], [], None, 0
            for _ in range(max(1, args.repeat)):
                sol, wall, calls = solve(model, method, tol, t_eval)
                walls.append(wall)
                cpus.append(model.last_cpu)
                if wall > args.max_wall:
                    break
            err, rows = max_position_error(sol, ref)
            results.append({
                "name": "scipy-" + method, "scenario": model.name, "setting": format_tol(tol),
                "rtol": tol, "atol": tol, "wall_s": statistics.median(walls), "wall_all": walls,
                "cpu_s": statistics.median(cpus),
                "rhs_evals": calls, "steps": -1, "err_pos_max": err, "common_rows": rows,
                "completed": bool(sol.success) and rows == len(t_eval), "reason": sol.message,
            })
            last = sol
            if min(walls) > args.max_wall or err <= args.stop_below:
                break
    if args.trajectory_out and last is not None:
        write_trajectory(args.trajectory_out, last)
    doc = {"peer": "scipy", "library": "scipy.integrate.solve_ivp", "scipy_version": scipy.__version__,
           "numpy_version": np.__version__, "python": sys.version.split()[0], "scenario": model.name,
           "scenario_file": os.path.abspath(args.scenario), "timing": "time.perf_counter around solve_ivp only",
           "reference": reference, "results": results}
    text = json.dumps(doc, indent=1)
    if args.json_out:
        with open(args.json_out + ".tmp", "w") as fh:
            fh.write(text + "\n")
        os.replace(args.json_out + ".tmp", args.json_out)
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
