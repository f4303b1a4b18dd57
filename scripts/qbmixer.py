"""The mixer study (mixer/mixer.json and mixer/<mixer>/): the Crazyflie flip
under `clip` and `prioritized` (docs/model.md §15) — its figure, the report
section and its headline.  A study module (scripts/qbstudies.py).
"""

import math
import os

import numpy as np

import qbplot as qb
from qbplot import table

fmt = qb.fmt
TITLE = "Mixer: clip against prioritized (crazyflie_flip)"


def load(results):
    return qb.read_study_json(results, "mixer", "mixer.json")


def attitude_error_deg(T):
    """2·atan2(|qe.xyz|, |qe.w|) in degrees, from the error quaternion columns."""
    v = np.sqrt(T["qex"] ** 2 + T["qey"] ** 2 + T["qez"] ** 2)
    return np.degrees(2.0 * np.arctan2(v, np.abs(T["qew"])))


def figures(F, plt, results):
    M = load(results)
    if M is None:
        qb.skip("mixer figure", "no mixer/mixer.json")
        return
    runs = {}
    for m in M["mixers"]:
        d = os.path.join(results, "mixer", m["mixer"])
        if os.path.isfile(os.path.join(d, "trajectory.csv")):
            runs[m["mixer"]] = qb.Trajectory(d)
    if not runs:
        qb.skip("mixer figure", "no mixer/<mixer>/trajectory.csv")
        return
    fig, axes = plt.subplots(2, 2, figsize=(9.0, 6.0), sharex=True)
    styles = {"clip": ("C3", "-"), "prioritized": ("C0", "-")}
    for name, T in runs.items():
        color, ls = styles.get(name, ("C2", "-"))
        axes[0][0].plot(T.t, T["pz"], ls, color=color, lw=1.2, label=name)
        axes[0][1].plot(T.t, attitude_error_deg(T), ls, color=color, lw=1.0, label=name)
    axes[0][0].plot(next(iter(runs.values())).t, next(iter(runs.values()))["zd"], ":", color="0.4", lw=1.0,
                    label="zd")
    axes[0][0].set_ylabel("z (m)")
    axes[0][1].set_ylabel("attitude error (deg)")
    for ax, name in zip(axes[1], ("clip", "prioritized")):
        if name not in runs:
            continue
        T = runs[name]
        for i in range(1, 5):
            ax.plot(T.t, T["rotor%d" % i], lw=0.9, label="rotor %d" % i)
        ax.set_ylabel("applied thrust (N), %s" % name)
        ax.set_xlabel("t (s)")
    for row in axes:
        for ax in row:
            ax.grid(alpha=0.3)
            ax.set_xlim(1.5, T.t[-1])
    axes[0][0].legend(fontsize=8)
    axes[1][0].legend(fontsize=7, ncol=2)
    fig.suptitle("crazyflie_flip: the roll flip under each mixer (from t = 1.5 s)", fontsize=10)
    fig.tight_layout()
    F.save(fig, "mixer_crazyflie_flip", "mixer", M["scenario"],
           "crazyflie_flip (rkmk45 at 1e-9): height z, attitude error angle 2·atan2(|qe.xyz|, |qe.w|), and the "
           "four applied rotor thrusts under `clip` and under `prioritized`. The flip is commanded over "
           "[2, 2.5] s; the rotors' bounds are T_min = 0 and T_max = k_f ω_max².")


def outcome_rows(M):
    rows = []
    for m in M["mixers"]:
        r, c = m["run"], m["check"]
        rows.append((
            "`%s`" % m["mixer"],
            "yes" if r["recovered"] else "**no**",
            "%s m at t = %s s" % (fmt(r["height_lost_m"]), qb.ftime(r["t_lowest_s"])),
            fmt(math.degrees(r["max_attitude_error_rad"])),
            fmt(r["final_position_error_m"]),
            str(r["rotor_saturation_events"]),
            " / ".join(fmt(s) for s in r.get("saturated_seconds", [])),
            "%s (torque %s)" % (fmt(r.get("undelivered_wrench", float("nan"))),
                                fmt(r.get("undelivered_torque_Nms", float("nan")))),
            "%s, %s m" % ("yes" if m["certified"] else "**no**", fmt(m["difference_m"])),
        ))
    return rows


def section(R, results):
    M = load(results)
    R.add("## " + TITLE)
    R.add()
    if M is None:
        R.skip("mixer study", "no mixer/mixer.json")
        return
    rec = M["recovery"]
    chk = M["check"]
    R.add("`scenarios/crazyflie_flip.toml`: the Crazyflie 2.0 at rotor level (`scenarios/vehicles/crazyflie.toml`, "
          "thrust to weight about 2) hovers at 1 m and is asked for a full roll in 0.5 s, with the law's thrust "
          "f = A·Re3 throughout (no cut-off). Four rotors with T ∈ [0, k_f ω_max²] cannot deliver that wrench, "
          "so the mixer decides what is given up (docs/model.md §15): `clip` clamps each rotor of B⁻¹[f; M], "
          "as the public simulators do; `prioritized` keeps roll and pitch torque first, then the collective "
          "thrust, then yaw. Every clamp and branch change is a located `rotor_saturation` event. "
          "There is no ground in the model: the height lost is how far below the hover point the "
          "vehicle falls.")
    R.add()
    R.add("Recovered: the run completes and every row of its last %s s is within %s m of the hover point. "
          "Each verdict is **certified** by a second integration of the same flight with %s at rtol = atol = %s: "
          "the verdict must agree and the heights lost differ by less than %s m (the last column gives the "
          "largest position difference between the two runs)." % (
              fmt(rec["window_s"]), fmt(rec["position_error_m"]), chk["integrator"], fmt(chk["tolerance"]),
              fmt(chk["agreement_m"])))
    R.add()
    R.add(table(["mixer", "recovered", "height lost", "max attitude error (deg)", "|p − p_d| at the end (m)",
                 "rotor_saturation events", "time saturated, rotors 1–4 (s)", "undelivered wrench ∫|B·T − [f; M]| dt",
                 "certified, run − check"], outcome_rows(M)))
    R.add()
    R.embed("mixer")


def headlines(results):
    M = load(results)
    if M is None:
        return []
    by = {m["mixer"]: m for m in M["mixers"]}
    if "clip" not in by or "prioritized" not in by:
        return []
    c, p = by["clip"]["run"], by["prioritized"]["run"]
    certified = all(m["certified"] for m in M["mixers"])

    def verdict(r):
        return "recovers" if r["recovered"] else "does not recover"

    return ["**Mixer on a saturating flip** (Crazyflie, thrust to weight ≈ 2): with `clip` the vehicle %s and "
            "loses %s m, with `prioritized` it %s and loses %s m; rotors saturated %s s against %s s in all%s. "
            "[Mixer](#%s)" % (
                verdict(c), fmt(c["height_lost_m"]), verdict(p), fmt(p["height_lost_m"]),
                fmt(sum(c.get("saturated_seconds", []))), fmt(sum(p.get("saturated_seconds", []))),
                " (certified)" if certified else " (NOT certified: the check disagrees)", qb.anchor(TITLE))]
