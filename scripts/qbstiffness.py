"""The stiffness study (stiffness/stiffness.json): hummingbird_flip with the
motor lag τ from 50 ms to 0.5 ms (docs/model.md §15), every method's cost to
reach 1e-6 m — its figures, the report section and its headline.
A study module (scripts/qbstudies.py).
"""

import math

import qbplot as qb
from qbplot import table

fmt = qb.fmt
TITLE = "Stiffness: the motor lag against the integrators (hummingbird_flip)"


def load(results):
    return qb.read_study_json(results, "stiffness", "stiffness.json")


def ms(tau):
    return fmt(tau * 1e3)


def curves(t):
    """{integrator: ([error], [wall])} over its completed runs, ladder order."""
    out = {}
    for r in t["runs"]:
        if r["completed"] and qb.finite(r["err_pos_max"]) and r["err_pos_max"] > 0:
            xs, ys = out.setdefault(r["integrator"], ([], []))
            xs.append(r["err_pos_max"])
            ys.append(r["wall_s"])
    return out


def figures(F, plt, results):
    S = load(results)
    if S is None:
        qb.skip("stiffness figures", "no stiffness/stiffness.json")
        return
    implicit = set(S["implicit"])
    taus = S["per_tau"]
    cols = 3
    rows = (len(taus) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(10.5, 3.2 * rows + 0.6), squeeze=False, sharey=True)
    for k, t in enumerate(taus):
        ax = axes[k // cols][k % cols]
        ends = []
        for name, (xs, ys) in sorted(curves(t).items(), key=lambda kv: qb.integrator_key(kv[0])):
            st = qb.integrator_style(name)
            heavy = name in implicit
            ax.loglog(xs, ys, marker=st["marker"], markersize=3.5, color=st["color"],
                      linestyle="--" if heavy else "-", linewidth=1.8 if heavy else 1.0)
            ends.append((xs[-1], ys[-1], name, st["color"]))
        ax.axvline(S["target_m"], color="0.5", lw=0.8, ls=":")
        ax.set_title("τ = %s ms" % ms(t["tau_s"]), fontsize=9, loc="left")
        ax.grid(alpha=0.3, which="both", lw=0.4)
        if k % cols == 0:
            ax.set_ylabel("wall time (s, median)")
        ax.set_xlabel("max |p − p_ref| (m)")
        t["_ends"] = ends
    for k in range(len(taus), rows * cols):
        axes[k // cols][k % cols].axis("off")
    fig.suptitle("hummingbird_flip: work–precision per motor time constant τ (dashed: implicit / IMEX; "
                 "dotted: the 1e-6 m target)", fontsize=9)
    fig.tight_layout()
    for k, t in enumerate(taus):
        qb.label_line_ends(axes[k // cols][k % cols], t.pop("_ends"), fontsize=6.5)
    F.save(fig, "stiffness_work_precision", "stiffness", S["scenario"],
           "hummingbird_flip with vehicle.rotors.time_constant = τ: wall time (median of %d) against the "
           "largest position error over the run, per method, one panel per τ. Fixed-step methods over "
           "dt = %s s, adaptive ones over rtol = atol = %s. Runs that did not complete (unstable steps) are "
           "left out." % (S["repeat"], ", ".join(fmt(v) for v in S["steps"]),
                          ", ".join(fmt(v) for v in S["tolerances"])))

    # The cost at the target against τ.
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    names = sorted({n for t in taus for n in t["cost_at_target"]}, key=qb.integrator_key)
    ends = []
    for name in names:
        xs, ys = [], []
        for t in taus:
            c = t["cost_at_target"].get(name, {})
            if c.get("reached"):
                xs.append(t["tau_s"] * 1e3)
                ys.append(c["wall_s"])
        if not xs:
            continue
        st = qb.integrator_style(name)
        heavy = name in implicit
        ax.loglog(xs, ys, marker=st["marker"], color=st["color"], linestyle="--" if heavy else "-",
                  linewidth=1.8 if heavy else 1.0)
        ends.append((xs[0], ys[0], name, st["color"]))
    if S.get("crossover_tau_s"):
        ax.axvline(S["crossover_tau_s"] * 1e3, color="0.4", lw=0.9, ls=":")
    ax.invert_xaxis()
    ax.set_xlabel("motor time constant τ (ms), stiffer to the right")
    ax.set_ylabel("wall time to reach 1e-6 m (s)")
    ax.grid(alpha=0.3, which="both", lw=0.4)
    fig.tight_layout()
    qb.label_line_ends(ax, ends, fontsize=7)
    F.save(fig, "stiffness_cost_at_target", "stiffness", S["scenario"],
           "The wall time each method needs for 1e-6 m on hummingbird_flip, interpolated log–log between the "
           "two settings of its ladder around the target, against τ (dashed: implicit / IMEX; dotted line: "
           "the crossover, when there is one).")


def crossover_text(S):
    c = S.get("crossover_tau_s")
    if c is None:
        ratios = ["τ = %s ms: %s" % (ms(t["tau_s"]), fmt(t["implicit_over_explicit_wall"]))
                  for t in S["per_tau"] if t.get("implicit_over_explicit_wall") is not None]
        return ("No crossover down to τ = %s ms: at every τ an explicit method is cheapest at 1e-6 m "
                "(cheapest implicit / cheapest explicit wall time: %s)." % (
                    ms(min(t["tau_s"] for t in S["per_tau"])), "; ".join(ratios)))
    return ("The crossover is at τ = %s ms: from there down to %s ms an implicit or IMEX method is the cheapest "
            "way to 1e-6 m." % (ms(c), ms(min(t["tau_s"] for t in S["per_tau"]))))


def section(R, results):
    S = load(results)
    R.add("## " + TITLE)
    R.add()
    if S is None:
        R.skip("stiffness study", "no stiffness/stiffness.json")
        return
    R.add("With `vehicle.rotors.time_constant = τ` the four rotor speeds are states, ω̇ = (ω_cmd − ω)/τ "
          "(docs/model.md §15), and the closed loop has an eigenvalue near −1/τ. The study runs "
          "`scenarios/hummingbird_flip.toml` at τ ∈ {%s} ms and compares every method against a reference "
          "(%s; its uncertainty is in the table). The cost of a method is its wall time to reach "
          "max |p − p_ref| = %s m, interpolated log–log between the two settings of its ladder around it; "
          "implicit or IMEX: %s." % (
              ", ".join(ms(t["tau_s"]) for t in S["per_tau"]),
              "%s at rtol = atol = %s, cross-checked by %s at the same tolerance" % (
                  S["reference"]["integrator"], fmt(S["reference"]["tolerance"]), S["reference"]["cross_check"]),
              fmt(S["target_m"]),
              ", ".join("`%s`" % n for n in S["implicit"])))
    R.add()
    R.add("**" + crossover_text(S) + "**")
    R.add()
    rows = []
    for t in S["per_tau"]:
        ce, ci = t["cheapest_explicit"], t["cheapest_implicit"]
        cost = t["cost_at_target"]
        lim = t["rk4_limit"]
        rows.append(("%s" % ms(t["tau_s"]), fmt(t["reference"]["uncertainty_pos_m"]),
                     "%s (%s s)" % (ce, fmt(cost[ce]["wall_s"])) if ce else "—",
                     "%s (%s s)" % (ci, fmt(cost[ci]["wall_s"])) if ci else "—",
                     fmt(t["implicit_over_explicit_wall"]),
                     "%s–%s" % (fmt(lim["stable_dt"] * 1e3), fmt(lim["unstable_dt"] * 1e3)),
                     fmt(lim["interval_bound_dt"] * 1e3)))
    R.add(table(["τ (ms)", "reference uncertainty (m)", "cheapest explicit (wall)", "cheapest implicit/IMEX (wall)",
                 "implicit / explicit", "RK4 largest stable step, measured (ms)", "2.785·τ (ms)"], rows))
    R.add()
    R.add("RK4's step limit is measured by bisection on dt (rows only at the ends, so no output time "
          "shortens a step): the largest step whose run completes and ends within 1 m of the reference. "
          "RK4's stability interval on the negative real axis is [−2.785, 0], so an eigenvalue −1/τ alone "
          "allows h ≤ 2.785·τ; where the measured limit is smaller, another mode of the closed loop or "
          "the rotor-clamp events bind first.")
    R.add()
    names = sorted({n for t in S["per_tau"] for n in t["cost_at_target"]}, key=qb.integrator_key)
    rows = []
    for name in names:
        cells = [name]
        for t in S["per_tau"]:
            c = t["cost_at_target"].get(name, {})
            cells.append("%s s / %s evals" % (fmt(c["wall_s"]), fmt(c["field_evals"])) if c.get("reached")
                         else "not reached")
        rows.append(cells)
    R.add("Cost to 1e-6 m per method (wall time and field evaluations, interpolated):")
    R.add()
    R.add(table(["method"] + ["τ = %s ms" % ms(t["tau_s"]) for t in S["per_tau"]], rows))
    R.add()
    R.embed("stiffness")


def headlines(results):
    S = load(results)
    if S is None:
        return []
    return ["**Stiffness** (motor lag τ on hummingbird_flip, cost to 1e-6 m): %s [Stiffness](#%s)" % (
        crossover_text(S), qb.anchor(TITLE))]
