"""The controllers' Lyapunov functions (`quadbench lyapunov`, lyapunov/<scenario>/
and lyapunov/<scenario>__<integrator>_dt<h>/): figures drawn by
scripts/plot_lyapunov.py and the report section "Lyapunov analysis".
A study module (scripts/qbstudies.py): figures(F, plt, results),
section(R, results).
"""

import os

import numpy as np

import qbplot as qb
from qbplot import Ctx, ftime, simpson, table

fmt = qb.fmt
plt = None  # matplotlib.pyplot, set by figures()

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


def figures(F, pyplot, results):
    global plt
    plt = pyplot
    lyapunov_figures(F, results)


# ---------------------------------------------------------------------------
# The report section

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


def section(R, results):
    lyapunov_section(R, results)
