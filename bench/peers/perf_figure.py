#!/usr/bin/python3
"""Work-precision figures and the PERF.md fragment from results/perf.json.

  /usr/bin/python3 bench/peers/perf_figure.py --perf results/perf.json \
      --figures-dir results/figures --md-out results/PERF.md

Figures: results/figures/perf_work_precision_<scenario>.png, max position
error against median wall time (left) and against field evaluations
(right), one row per family of quadbench's integrators (list.json next to
perf.json) and one per peer library, peers dashed, targets dotted; drawn by
scripts/qbplot.py's work_precision_grid, as the main job's figures are.
PERF.md: machine, micro timings against the issue's targets, the
equal-accuracy table (cheapest setting per method and target, its time and
its ratio to the fastest quadbench method), and findings computed from the
data: what is met, what is missed and by how much.  Every number in it comes
from perf.json; nothing is typed in by hand.  Outputs are written atomically.
"""

import argparse
import json
import math
import os
import sys


def atomic_write_text(path, text):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path + ".tmp", "w") as fh:
        fh.write(text)
    os.replace(path + ".tmp", path)


def load_json(path):
    """perf.json as written by quadbench_perf.  Non-finite numbers are the
    strings "nan", "inf", "-inf" (docs/outputs.md); here they read as None,
    "no number", which is what every check below tests for."""
    def hook(d):
        return {k: (None if isinstance(v, str) and v in ("nan", "inf", "-inf") else v) for k, v in d.items()}
    with open(path) as fh:
        return json.load(fh, object_hook=hook)


def fmt_ms(s):
    if s is None:
        return "—"
    ms = s * 1e3
    return f"{ms:.3g} ms" if ms < 1000 else f"{s:.3g} s"


def fmt_err(e):
    return "—" if e is None else f"{e:.1e}"


def fmt_ratio(r):
    return "—" if r is None else f"{r:.2f}×"


# ---------------------------------------------------------------- figure --

SCRIPTS = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "scripts")
PEER_MARKERS = {"boost.odeint": "s", "gsl": "^", "scipy": "D"}


def figure(scenario, out_dir, registry_dir=None):
    """Small multiples (scripts/qbplot.py's work_precision_grid): one row per family of
    quadbench's integrators (from registry_dir/list.json, `quadbench list --json`;
    without it one row for all of them) and one per peer library, each method
    named at its finest setting, the other rows faint behind."""
    sys.path.insert(0, SCRIPTS)
    import qbplot as qb
    _, plt = qb.require_matplotlib("perf_figure.py")
    if registry_dir:
        qb.load_registry(registry_dir)

    runs = [r for r in scenario["runs"] if r["completed"] and r["err_pos_max"] is not None]
    names, library = [], {}
    for r in scenario["runs"]:
        if r["name"] not in names:
            names.append(r["name"])
            library[r["name"]] = "quadbench" if r["quadbench"] else r["library"]
    floor = scenario["reference"]["uncertainty_pos_m"]
    columns = [("wall_s", "median wall time of a whole run (s)"),
               ("rhs_evals", "field evaluations per run (dense-output partial steps included)")]
    curves = {}
    for name in names:
        pts = [r for r in runs if r["name"] == name]
        errs = [max(r["err_pos_max"], floor * 0.5, 1e-16) for r in pts]
        curves[(name, "wall_s")] = ([r["wall_s"] for r in pts], errs)
        curves[(name, "rhs_evals")] = ([max(r["rhs_evals"], 1) for r in pts], errs)
    drawn = [n for n in names if curves[(n, "wall_s")][0]]
    rows = qb.work_precision_rows(drawn, other=lambda n: "quadbench" if library[n] == "quadbench"
                                  else "peer: %s" % library[n])

    def decorate(ax):
        for t in [1e-4, 1e-6, 1e-8]:
            ax.axhline(t, color="0.4", linestyle=":", linewidth=0.8)
        ax.axhline(floor, color="red", linestyle="-.", linewidth=0.8)

    fig = qb.work_precision_grid(
        plt, rows, curves, columns, "max position error on the output grid (m)",
        f"Work–precision, {scenario['name']}: one row per family of quadbench's integrators and one per peer "
        f"library (dashed), the other rows faint\ndotted: the targets 1e-4, 1e-6, 1e-8 m; red: the reference "
        f"uncertainty (reference CVODE Adams {scenario['reference']['tol']:g})",
        markers={n: PEER_MARKERS.get(library[n], "o") for n in drawn},
        linestyles={n: "-" if library[n] == "quadbench" else "--" for n in drawn},
        decorate=decorate, row_height=2.2)
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, f"perf_work_precision_{scenario['name']}.png")
    fig.savefig(path + ".tmp.png", dpi=qb.DPI)
    plt.close(fig)
    qb.compact_png(path + ".tmp.png", octree=True)
    os.replace(path + ".tmp.png", path)
    return path


# -------------------------------------------------------------- markdown --

def md_machine(doc):
    m = doc["machine"]
    lines = [
        f"Measured {doc['generated']} on {m['cpu']} ({m['cores']} cores), {m['compiler']}, "
        f"`{m['cxx_flags']}`, build type {m['build_type']}; quadbench {m['quadbench']}, "
        f"SUNDIALS {m['sundials']}, Eigen {m['eigen']}, Boost {m['boost']}, GSL {m['gsl']}.",
        f"Load average at start / end: {m['load_average_start']} / {m['load_average_end']} "
        f"(other jobs share the {m['cores']} cores, so absolute times carry noise of tens of per cent; "
        "ratios measured back to back are steadier).",
        "",
        f"Timing: {doc['timing']}.",
    ]
    return lines


def md_micro(doc):
    micro = doc["micro"]
    checks = doc["checks"]
    out = ["### Micro timings", "", micro["method"] + ".", ""]
    out += ["| field (ClosedLoop::evaluate) | t (s) | ns (CPU, median) | ns (wall, median) | ns (wall, fastest batch) |",
            "|---|---:|---:|---:|---:|"]
    for f in micro["field"]:
        out.append(f"| {f['scenario']} | {f['t']:g} | {f['ns']:.0f} | {f['ns_wall']:.0f} | {f['ns_wall_min']:.0f} |")
    target = checks["step_overhead_pct"]["target"]
    out += ["", "| step | scenario | stages | ns | stages × field ns | overhead (median of batch pairs) | quartiles "
            "| over the evaluations made | exponentials | without them |",
            "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for s in micro["step"]:
        flag = f" **> {target:.0f} %**" if s["overhead_pct"] > target else ""
        sp = s.get("overhead_pct_spread")
        q = f"{sp['p25']:+.1f} … {sp['p75']:+.1f} %" if sp else ""
        wo = f"{s['without_exponentials_pct']:+.1f} %" if "without_exponentials_pct" in s else ""
        made = f"{s['overhead_made_pct']:+.1f} %" if "overhead_made_pct" in s else ""
        out.append(f"| {s['integrator']} | {s['scenario']} | {s['stages']:.3g} | {s['ns']:.0f} | "
                   f"{s['stages_x_field_ns']:.0f} | {s['overhead_pct']:+.1f} %{flag} | {q} | {made} | "
                   f"{s.get('exponentials', 0):g} | {wo} |")
    stage = {s["scenario"]: s["stage_ns"] for s in micro["step"] if "stage_ns" in s}
    if stage:
        out += ["", "\"stages × field\" counts every evaluation at the whole field's time (VectorField/, the column "
                "above: issue 9's definition).  Every stage of a step, its end evaluation included, is tangent-only "
                "(FieldContext::operator() and evaluate_into: the controller skips what only output columns read; "
                "the event functions read none of it, and the driver completes the end evaluation's output columns "
                "only where it writes a row with derived columns there), " +
                ", ".join(f"{k} {v:.0f} ns" for k, v in stage.items()) + " in this run. "
                "\"Over the evaluations made\" divides the step by what those evaluations cost (per batch pair, "
                "with the stage/whole ratio of interleaved batches at the same state): the plumbing's and the "
                "method's own share, which a cheaper stage does not shrink."]
    out += ["", "\"without them\": the overhead less the method's own exponentials, each at the chained R·exp(û) "
            "time below, as a share of stages × field — what is left is the plumbing and the rest of the method's "
            "algebra (dexpinv, projection, Newton, quaternion update); cg3 and cf4 compose their products of "
            "exponentials through quaternions, cheaper per factor, so for them it takes out too much.", "",
            "| Lie op | ns (CPU, median) |", "|---|---:|"]
    for op in micro["lie"]:
        out.append(f"| {op['op']} | {op['ns']:.1f} |")
    f = checks["field_helix_ns"]
    out += ["", f"Field target (helix GTC, exact feed-forward, ≤ {f['target']:.0f} ns): "
            + (f"met, {f['value']:.0f} ns." if f["met"]
               else f"**missed**: {f['value']:.0f} ns, {f['value'] - f['target']:.0f} ns "
                    f"({100 * (f['value'] / f['target'] - 1):.0f} %) over.")]
    st = checks["step_overhead_pct"]
    if st["met"]:
        out.append(f"Step overhead target (≤ {st['target']:.0f} % over stages × field): met (max {st['max']:.1f} %).")
    else:
        worst = ", ".join(f"{v['integrator']}/{v['scenario']} {v['overhead_pct']:+.0f} %" for v in st["violations"])
        out.append(f"Step overhead target (≤ {st['target']:.0f} % over stages × field): **missed** by {worst}.")
    out.append("No heap allocation in a field evaluation or a step: checked by `quadbench_alloc_tests` (ctest).")
    return out


def md_scenario(sc):
    ref = sc["reference"]
    out = [f"### {sc['name']}: equal accuracy", ""]
    out.append(f"Reference: {ref['integrator']} at rtol = atol = {ref['tol']:g} ({fmt_ms(ref['wall_s'])}); "
               f"uncertainty {ref['uncertainty_pos_m']:.1e} m ({ref['cross_check']} against it). "
               f"docs/model.md §7's {ref['spec_reference_tol']:g} reference deviates from it by "
               f"{ref['spec_reference_deviation_pos_m']:.1e} m.")
    if not sc["scipy"].get("available", False):
        out.append(f"SciPy peer: not run ({sc['scipy'].get('reason', '')}).")
    else:
        out.append(f"SciPy peer: scipy {sc['scipy']['scipy_version']}, numpy {sc['scipy']['numpy_version']}, "
                   f"python {sc['scipy']['python']}; {sc['scipy']['timing']}.")
    out.append("")
    targets = sc["equal_accuracy"]
    head = "| method | library |" + "".join(f" ≤ {t['target_m']:g} m |" for t in targets)
    out += [head, "|---|---|" + "---|" * len(targets)]
    names = [m["name"] for m in targets[0]["methods"]]
    for name in names:
        cells = []
        lib = ""
        for t in targets:
            m = next(x for x in t["methods"] if x["name"] == name)
            lib = m["library"]
            if m["reached"]:
                bold = "**" if t["fastest_quadbench"] and t["fastest_quadbench"]["name"] == name else ""
                cells.append(f"{bold}{m['setting']}, {fmt_ms(m['wall_s'])}, {fmt_ratio(m['ratio_to_fastest_quadbench'])}{bold}")
            else:
                cells.append(f"not reached (best {fmt_err(m.get('best_err_in_sweep'))})")
        out.append(f"| {name} | {lib} | " + " | ".join(cells) + " |")
    out += ["", "Each cell: the setting with the fewest field evaluations meeting the target, its median wall time in the sweep, and its ratio to the "
            "fastest quadbench method at that target (bold). \"not reached\": no setting of the sweep met it "
            "(best error shown)."]
    return out


def md_findings(doc):
    out = ["### Findings", ""]
    checks = doc["checks"]
    f = checks["field_helix_ns"]
    out.append(f"- Helix field: {f['value']:.0f} ns per evaluation against the {f['target']:.0f} ns target — "
               + ("met." if f["met"] else f"missed by {f['value'] - f['target']:.0f} ns."))
    st = checks["step_overhead_pct"]
    if st["met"]:
        out.append(f"- Step overhead: at most {st['max']:.1f} % over the field evaluations — met.")
    else:
        out.append(f"- Step overhead: {len(st['violations'])} (method, scenario) pairs exceed {st['target']:.0f} % (worst "
                   f"{st['max']:.0f} %): " + ", ".join(f"{v['integrator']}/{v['scenario']} {v['overhead_pct']:.0f} %"
                                                      for v in st["violations"]) + ".")
    for sc in doc["scenarios"]:
        unc = sc["reference"]["uncertainty_pos_m"]
        for t in sc["equal_accuracy"]:
            q, p = t["fastest_quadbench"], t["fastest_peer"]
            tag = f"{sc['name']}, ≤ {t['target_m']:g} m"
            note = "" if t["resolvable"] else f" (target within 10× the reference uncertainty {unc:.1e} m)"
            if q is None:
                out.append(f"- {tag}: no quadbench method reaches it in the sweep{note}.")
                continue
            qm = next(m for m in t["methods"] if m["name"] == q["name"])
            if p is None:
                out.append(f"- {tag}: fastest quadbench {q['name']} {q['setting']} ({fmt_ms(q['wall_s'])}); "
                           f"no peer reaches it{note}.")
                continue
            pm = next(m for m in t["methods"] if m["name"] == p["name"])
            h2h = t.get("head_to_head") or {}
            pr = h2h.get("peer_over_quadbench_per_round")
            if pr:
                note += (f"; head-to-head over {pr['n']} interleaved rounds, per-round ratio "
                         f"{pr['p25']:.2f}–{pr['p75']:.2f} (quartiles), {pr['min']:.2f}–{pr['max']:.2f} (range); "
                         f"the sweep's medians gave {h2h['peer_over_quadbench_sweep']:.2f}×")
            if t["quadbench_beats_every_peer"]:
                out.append(f"- {tag}: met — fastest quadbench {q['name']} {q['setting']} ({fmt_ms(q['wall_s'])}, "
                           f"{qm['rhs_evals']} evaluations) beats the fastest peer {p['name']} {p['setting']} "
                           f"({fmt_ms(p['wall_s'])}) by {t['peer_over_quadbench']:.2f}×{note}.")
            else:
                out.append(f"- {tag}: **missed** — the fastest peer {p['name']} {p['setting']} ({fmt_ms(p['wall_s'])}, "
                           f"{pm['rhs_evals']} evaluations) is {1 / t['peer_over_quadbench']:.2f}× faster than the "
                           f"fastest quadbench method {q['name']} {q['setting']} ({fmt_ms(q['wall_s'])}, "
                           f"{qm['rhs_evals']} evaluations){note}.")
    # Where the evaluations of the fastest quadbench method go, and what a
    # field evaluation costs inside each run (solver overhead included).
    for sc in doc["scenarios"]:
        rows = {(r["name"], r["setting"]): r for r in sc["runs"]}
        for t in sc["equal_accuracy"]:
            q, p = t["fastest_quadbench"], t["fastest_peer"]
            if not q or not p or t["quadbench_beats_every_peer"]:
                continue
            qr, pr = rows[(q["name"], q["setting"])], rows[(p["name"], p["setting"])]
            parts = []
            if qr["dense_output_evals"]:
                parts.append(f"{qr['dense_output_evals']} of its {qr['rhs_evals']} evaluations are partial steps to "
                             f"output times (no interpolant)")
            us_q = 1e6 * qr["wall_s"] / max(1, qr["rhs_evals"])
            us_p = 1e6 * pr["wall_s"] / max(1, pr["rhs_evals"])
            parts.append(f"{us_q:.2f} µs of run time per evaluation against the peer's {us_p:.2f} µs")
            out.append(f"  - {sc['name']} ≤ {t['target_m']:g} m, {q['name']} {q['setting']}: " + "; ".join(parts) + ".")
    # The same ranking on thread CPU time (less sensitive to other jobs).
    for sc in doc["scenarios"]:
        for t in sc["equal_accuracy"]:
            best = {}
            for r in sc["runs"]:
                if not r["completed"] or r["err_pos_max"] is None or r["err_pos_max"] > t["target_m"]:
                    continue
                if r.get("cpu_s") is None:
                    continue
                key = "quadbench" if r["quadbench"] else "peer"
                if key not in best or r["cpu_s"] < best[key]["cpu_s"]:
                    best[key] = r
            if "quadbench" in best and "peer" in best:
                wins = best["quadbench"]["cpu_s"] < best["peer"]["cpu_s"]
                if wins != bool(t["quadbench_beats_every_peer"]):
                    out.append(f"- {sc['name']} ≤ {t['target_m']:g} m: on thread CPU time the verdict flips "
                               f"(quadbench {best['quadbench']['name']} {fmt_ms(best['quadbench']['cpu_s'])} vs "
                               f"{best['peer']['name']} {fmt_ms(best['peer']['cpu_s'])}): the margin is within "
                               "the noise of this shared machine.")
    # Same method, same step: the kernel and stepper against odeint's, head-to-head.
    for sc in doc["scenarios"]:
        h = sc.get("same_steps")
        if not h:
            continue
        r = h["quadbench_over_peer_per_round"]
        out.append(f"- {sc['name']}, {h['quadbench']} vs {h['peer']} at {h['setting']} (identical steps, same driver), "
                   f"head-to-head over {h['rounds']} interleaved rounds: {fmt_ms(h['quadbench_wall_median_s'])} vs "
                   f"{fmt_ms(h['peer_wall_median_s'])}, per-round ratio {r['median']:.2f}× "
                   f"({r['p25']:.2f}–{r['p75']:.2f} quartiles), {h['quadbench_rhs_evals']} vs {h['peer_rhs_evals']} "
                   "field evaluations.")
    return out


SAME_TABLEAU = ("rkmk45", "dp45", "arkode-erk", "odeint-dopri5-dense", "odeint-dopri5")
SUNDIALS = ("cvode-adams", "cvode-bdf", "arkode-erk", "arkode-imex")


def field_ns(doc, scenario):
    for f in doc["micro"]["field"]:
        if f["scenario"] == scenario:
            return f["ns"]
    return None


def md_same_tableau(doc):
    """Dormand–Prince 5(4) in four implementations, at each target: what the
    geometry (rkmk45 vs dp45) and what each implementation's overhead cost."""
    out = ["### One tableau, four implementations (Dormand–Prince 5(4))", "",
           "rkmk45 (quadbench, on SO(3)), dp45 (the same code on the 18 flat numbers), ARKODE's ERKStep and "
           "odeint's dopri5 (dense output, and controlled with every output a step end), each at its cheapest "
           "tolerance meeting the target: setting, field evaluations, median wall time, and wall time per "
           "evaluation in units of one field evaluation measured in the same run (1.0 = no overhead).", ""]
    for sc in doc["scenarios"]:
        fns = field_ns(doc, sc["name"])
        rows = {(r["name"], r["setting"]): r for r in sc["runs"]}
        out += [f"**{sc['name']}**", "", "| target | " + " | ".join(SAME_TABLEAU) + " |",
                "|---|" + "---|" * len(SAME_TABLEAU)]
        for t in sc["equal_accuracy"]:
            cells = []
            for name in SAME_TABLEAU:
                m = next((x for x in t["methods"] if x["name"] == name), None)
                if m is None or not m["reached"]:
                    cells.append("not reached")
                    continue
                r = rows.get((name, m["setting"]), {})
                evals = r.get("rhs_evals", 0)
                per = (1e9 * m["wall_s"] / max(1, evals) / fns) if fns else float("nan")
                cells.append(f"{m['setting']}, {evals} ev, {fmt_ms(m['wall_s'])}, {per:.2f}× field")
            out.append(f"| ≤ {t['target_m']:g} m | " + " | ".join(cells) + " |")
        out.append("")
    return out


def md_before_after(doc, ba):
    """The same-machine before/after written by bench/before_after.sh: two
    builds' Google Benchmarks timed in interleaved rounds (a before/after
    across days compares two machines: this shared one ran the same helix
    field at 257 ns one day and 881 ns another)."""
    rows = {r["name"]: r for r in ba["rows"]}
    load = ", ".join(f"{x:.1f}" for x in ba.get("load_average", []))
    out = [f"### Before and after (same machine, interleaved: `bash bench/before_after.sh`)", "",
           f"Build {ba['before_commit']} (before issue 9) against {ba['after_commit']}, {ba['rounds']} rounds, "
           f"order alternating, each benchmark ≥ {ba['min_time_s']:g} s per round; {ba['generated']}, load "
           f"average {load}. Ratios are before/after per round: median [min–max]. "
           "`results/before/before_after.json` holds every number.", "",
           "| benchmark | before | after | before/after |", "|---|---|---|---|"]
    def ratio(r):
        q = r["before_over_after_per_round"]
        return f"{q['median']:.2f} [{q['min']:.2f}–{q['max']:.2f}]"
    for n, r in rows.items():
        if n.startswith("VectorField/"):
            out.append(f"| {n} (field) | {r['before_ns']['median']:.0f} ns | {r['after_ns']['median']:.0f} ns | "
                       f"{ratio(r)} |")
    out += ["", "SUNDIALS: whole runs, run time per field evaluation and the solver's overhead per evaluation "
            "(per-evaluation time less the field time of the same round). The earlier build's `rhs_evals` "
            "left out the evaluations its event functions made, so its per-evaluation figures are divided by "
            "fewer evaluations than it made (they favour it).", "",
            "| run | evaluations before → after | run before → after | before/after | µs per evaluation "
            "before → after | overhead µs per evaluation before → after |", "|---|---|---|---|---|---|"]
    for n, r in rows.items():
        if n.startswith("Scenario/") and any(m in n for m in SUNDIALS):
            pe, oh = r["per_eval_ns"], r["overhead_per_eval_ns"]
            out.append(f"| {n[len('Scenario/'):]} | {r['evals_before']:.0f} → {r['evals_after']:.0f} | "
                       f"{r['before_ns']['median'] / 1e6:.2f} → {r['after_ns']['median'] / 1e6:.2f} ms | {ratio(r)} | "
                       f"{pe['before']['median'] / 1e3:.2f} → {pe['after']['median'] / 1e3:.2f} | "
                       f"{oh['before']['median'] / 1e3:.2f} → {oh['after']['median'] / 1e3:.2f} |")
    out += ["", "Fixed-step methods: one step (Step/, the kernel and its end-of-step evaluation) and whole runs "
            "(Scenario/, the driver included):", "",
            "| method | scenario | step before → after | before/after | run dt=0.01 before/after | "
            "run dt=0.001 before/after |", "|---|---|---|---|---|---|"]
    for n, r in rows.items():
        if not n.startswith("Step/"):
            continue
        _, method, scenario = n.split("/")
        runs = [rows.get(f"Scenario/{scenario}/{method}/dt={dt}") for dt in ("0.01", "0.001")]
        out.append(f"| {method} | {scenario} | {r['before_ns']['median']:.0f} → {r['after_ns']['median']:.0f} ns | "
                   f"{ratio(r)} | " + " | ".join(ratio(x) if x else "—" for x in runs) + " |")
    out.append("")
    return out


def markdown(doc, figures, before=None):
    out = ["## Performance: quadbench against its peers", ""]
    out += md_machine(doc)
    out += [""] + md_micro(doc)
    for sc in doc["scenarios"]:
        out += [""] + md_scenario(sc)
        if sc["name"] in figures:
            out += ["", f"![work–precision {sc['name']}](figures/{os.path.basename(figures[sc['name']])})"]
    out += [""] + md_findings(doc)
    out += [""] + md_same_tableau(doc)
    if before:
        out += md_before_after(doc, before)
    out += ["", "Peers integrate quadbench's own C++ field (the flat 18-state) behind quadbench's one driver "
            "(`src/sim/driver.hpp`): the same output grid, time events (solver restarted in the new mode), "
            "state-event location on the method's interpolant (peers without dense output fail a run in "
            "which one fires; none does on helix or hybrid_flip), budgets and counters. Every method records "
            "the state only on the grid (no derived output columns) while timed. "
            "The SciPy peer is an independent NumPy re-implementation of the helix loop "
            "(`bench/peers/helix_scipy.py`), timed inside Python around `solve_ivp` only. Regenerate with "
            "`build/release/bench/quadbench_perf --perf-out results/perf.json --md-out results/PERF.md "
            "--figures-dir results/figures`.", ""]
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--perf", required=True, help="perf.json written by quadbench_perf")
    ap.add_argument("--figures-dir", help="write perf_work_precision_<scenario>.png here")
    ap.add_argument("--md-out", help="write the PERF.md fragment here")
    ap.add_argument("--before", help="before_after.json (bench/before_after.sh) for the before/after section")
    args = ap.parse_args(argv)
    doc = load_json(args.perf)
    figures = {}
    if args.figures_dir:
        for sc in doc["scenarios"]:
            figures[sc["name"]] = figure(sc, args.figures_dir, os.path.dirname(os.path.abspath(args.perf)))
            print("wrote", figures[sc["name"]])
    if args.md_out:
        if not figures:
            for sc in doc["scenarios"]:
                figures[sc["name"]] = f"perf_work_precision_{sc['name']}.png"
        before = None
        if args.before and os.path.exists(args.before):
            before = load_json(args.before)
        atomic_write_text(args.md_out, markdown(doc, figures, before))
        print("wrote", args.md_out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
