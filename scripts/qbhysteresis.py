"""The hysteretic sign rule (docs/model.md §10): hysteresis/study.json and the
runs under hysteresis/<rule>/, their figures and the report section.
A study module (scripts/qbstudies.py): figures(F, plt, results),
section(R, results).
"""

import os

import numpy as np

import qbplot as qb
from qbplot import LIMIT_STYLE, table

fmt = qb.fmt
plt = None  # matplotlib.pyplot, set by figures()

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


def figures(F, pyplot, results):
    global plt
    plt = pyplot
    hysteresis_figures(F, results)


# ---------------------------------------------------------------------------
# The report section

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


def section(R, results):
    hysteresis_section(R, results)
