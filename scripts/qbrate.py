"""The controller-rate study (rate/rate.json): hummingbird_flip with the law
sampled at 50–1000 Hz against continuous control (docs/model.md §16) — its
figure, the report section and its headline.  A study module
(scripts/qbstudies.py).
"""


import qbplot as qb
from qbplot import table

fmt = qb.fmt
TITLE = "Controller rate: sampled control against continuous (hummingbird_flip)"


def load(results):
    return qb.read_study_json(results, "rate", "rate.json")


def rate_label(hz):
    return "continuous" if hz == 0 else "%s Hz" % fmt(hz)


def method_at(r, name):
    return next((m for m in r["methods"] if m["integrator"] == name), None)


def figures(F, plt, results):
    S = load(results)
    if S is None:
        qb.skip("rate figure", "no rate/rate.json")
        return
    sampled = [r for r in S["rates"] if r["rate_hz"] > 0]
    cont = next((r for r in S["rates"] if r["rate_hz"] == 0), None)
    if not sampled:
        qb.skip("rate figure", "no sampled rate in rate/rate.json")
        return
    fig, axes = plt.subplots(1, 3, figsize=(11.0, 3.6))
    hz = [r["rate_hz"] for r in sampled]
    ax = axes[0]
    ax.loglog(hz, [r["from_continuous_m"] for r in sampled], "o-", color="C0", label="max |p − p_continuous|")
    ax.loglog(hz, [r["max_tracking_error_m"] for r in sampled], "s-", color="C1", label="max |p − p_d|")
    if cont:
        ax.axhline(cont["max_tracking_error_m"], color="C1", ls="--", lw=0.9, label="max |p − p_d|, continuous")
    ref = sampled[0]["from_continuous_m"]
    ax.loglog(hz, [ref * hz[0] / h for h in hz], ":", color="0.5", label="∝ 1/rate")
    ax.set_xlabel("controller rate (Hz)")
    ax.set_ylabel("m")
    ax.legend(fontsize=7)
    for ax, key, ylabel in ((axes[1], "field_evals_per_s", "field evaluations per simulated second"),
                            (axes[2], "wall_per_s", "wall time per simulated second (s)")):
        for m in S["methods"]:
            name = m["integrator"]
            st = qb.integrator_style(name)
            ys = [method_at(r, name)[key] for r in sampled]
            ax.loglog(hz, ys, marker=st["marker"], color=st["color"], lw=1.0, label=name)
            if cont and method_at(cont, name):
                ax.axhline(method_at(cont, name)[key], color=st["color"], ls="--", lw=0.7)
        ax.set_xlabel("controller rate (Hz)")
        ax.set_ylabel(ylabel, fontsize=8)
    axes[1].legend(fontsize=7)
    for ax in axes:
        ax.grid(alpha=0.3, which="both", lw=0.4)
    fig.suptitle("hummingbird_flip: what the controller rate costs the flight and the integrators "
                 "(dashed: continuous control)", fontsize=9)
    fig.tight_layout()
    F.save(fig, "rate_hummingbird_flip", "rate", S["scenario"],
           "Left: the flight under sampled control (%s at %s, certified by %s) — its distance from the "
           "continuously controlled flight and its largest tracking error, against the rate. Middle and "
           "right: each method's field evaluations and wall time (median of %d) per simulated second; "
           "dashed lines: the same method under continuous control." % (
               S["truth"]["integrator"], fmt(S["truth"]["tolerance"]), S["truth"]["check"], S["repeat"]))


def per_sample_text(S):
    """rkmk45 at 500 Hz against continuous control: the issue's closing number."""
    by = {r["rate_hz"]: r for r in S["rates"]}
    if 0 not in by:
        return None
    hz = 500.0 if 500.0 in by else max(h for h in by)
    if hz == 0:
        return None
    c, s = method_at(by[0], "rkmk45"), method_at(by[hz], "rkmk45")
    if not c or not s:
        return None
    return ("rkmk45 (%s) at %s Hz: %s field evaluations and %s s of wall time per simulated second against "
            "%s and %s s under continuous control (%s× the evaluations, %s× the time); %d restarts" % (
                s["setting"], fmt(hz), fmt(s["field_evals_per_s"]), fmt(s["wall_per_s"]),
                fmt(c["field_evals_per_s"]), fmt(c["wall_per_s"]),
                fmt(s["field_evals_per_s"] / c["field_evals_per_s"]), fmt(s["wall_per_s"] / c["wall_per_s"]),
                s["restarts"]))


def section(R, results):
    S = load(results)
    R.add("## " + TITLE)
    R.add()
    if S is None:
        R.skip("controller-rate study", "no rate/rate.json")
        return
    R.add("With `controller.rate` the law runs at the `control_sample` time events t_k = k/rate and its output "
          "is held until the next (docs/model.md §16); with rotors, the held output is the four rotor "
          "commands of the whole mixer. Every sample restarts an adaptive method; a fixed step that divides "
          "the sample period steps over none. Between samples a field evaluation runs no law — the output is held — so it costs the plant alone, and the law runs once per sample: a sampled run can cost less wall time than a continuous one with more evaluations. The flight at each rate is integrated by %s at rtol = atol = %s "
          "and certified by %s at the same tolerance (their difference is in the table)." % (
              S["truth"]["integrator"], fmt(S["truth"]["tolerance"]), S["truth"]["check"]))
    R.add()
    rows = [(rate_label(r["rate_hz"]), fmt(r["max_tracking_error_m"]), fmt(r["final_tracking_error_m"]),
             fmt(r["from_continuous_m"]), fmt(r["check_difference_m"]), str(r["control_samples"]))
            for r in S["rates"]]
    R.add(table(["control", "max |p − p_d| (m)", "|p − p_d| at the end (m)", "max |p − p_continuous| (m)",
                 "run − check (m)", "samples"], rows))
    R.add()
    text = per_sample_text(S)
    if text:
        R.add("**What a sample costs:** " + text + ".")
        R.add()
    rows = []
    for m in S["methods"]:
        name = m["integrator"]
        cells = ["%s (%s)" % (name, m["setting"])]
        for r in S["rates"]:
            x = method_at(r, name)
            cells.append("—" if x is None else "%s evals/s, %s s/s, %d steps, %d restarts%s" % (
                fmt(x["field_evals_per_s"]), fmt(x["wall_per_s"]), x["steps"], x["restarts"],
                "" if x["status"] == "completed" else " (" + x["status"] + ")"))
        rows.append(cells)
    R.add("Per method and rate, per simulated second (wall time: median of %d):" % S["repeat"])
    R.add()
    R.add(table(["method"] + [rate_label(r["rate_hz"]) for r in S["rates"]], rows))
    R.add()
    R.embed("rate")


def headlines(results):
    S = load(results)
    if S is None:
        return []
    text = per_sample_text(S)
    return ["**Controller rate** (hummingbird_flip): %s. [Controller rate](#%s)" % (text, qb.anchor(TITLE))] if text else []
