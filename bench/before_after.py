#!/usr/bin/env python3
"""Same-machine before/after: two builds' Google Benchmarks, interleaved.

The perf driver's own numbers come from one run; a before/after taken on
different days compares two machines (this shared one has measured the same
helix field at 257 ns one day and 881 ns another).  This script times the
build of an earlier commit and the current build side by side instead, in
ROUNDS interleaved rounds (the order alternates every round), and reports the
median of the per-round ratios with their range:

  * VectorField/<scenario>: the field alone (docs/model.md §12, issue 9 item 5);
  * Scenario/<scenario>/<method>/<setting>: whole runs; run time per field
    evaluation and, less the field time of the same round, the overhead per
    evaluation (for CVODE/ARKODE: issue 9 item 6);
  * Step/<kernel>/<scenario>: one fixed-step step.

  bash bench/before_after.sh          # builds the earlier commit, then runs this
  python3 bench/before_after.py --before-bench B --after-bench A --out results/before/before_after.json

The earlier build counts `rhs_evals` without the field evaluations its event
functions made (issue 9: one per step per state event); the current build's
`field_evals` counts every one.  Per-evaluation times of the earlier build are
therefore divided by fewer evaluations than it made, which favours it.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

def run_bench(binary, regex, min_time):
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as f:
        path = f.name
    try:
        subprocess.run([binary, "--benchmark_filter=" + regex, "--benchmark_min_time=%g" % min_time,
                        "--benchmark_out=" + path, "--benchmark_out_format=json"],
                       check=True, stdout=subprocess.DEVNULL)
        with open(path) as f:
            doc = json.load(f)
    finally:
        os.unlink(path)
    out = {}
    for b in doc["benchmarks"]:
        evals = b.get("field_evals", b.get("rhs_evals"))
        out[b["name"]] = {"real_ns": b["real_time"] * {"ns": 1, "us": 1e3, "ms": 1e6, "s": 1e9}[b["time_unit"]],
                          "evals": evals}
    return out


def spread(values):
    v = sorted(values)
    return {"median": statistics.median(v), "min": v[0], "max": v[-1], "n": len(v)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--before-bench", required=True)
    ap.add_argument("--after-bench", required=True)
    ap.add_argument("--before-commit", default="")
    ap.add_argument("--after-commit", default="")
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--min-time", type=float, default=0.2)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()

    # Every VectorField/, Step/ and Scenario/ benchmark both builds have on
    # the run scenarios (those with Step/ benchmarks in the later build:
    # bench/support.cpp's run_scenarios()); the earlier build has no lgvi,
    # rkmk45, dp45, ….
    def names_of(binary):
        return subprocess.run([binary, "--benchmark_list_tests"], check=True, capture_output=True,
                              text=True).stdout.split()
    run_scenarios = {n.split("/")[2] for n in names_of(a.after_bench) if n.startswith("Step/")}

    def listed(binary):
        return [n for n in names_of(binary) if n.split("/")[0] in ("VectorField", "Step", "Scenario")
                and any(s in n.split("/") for s in run_scenarios)]
    later = set(listed(a.after_bench))
    names = [n for n in listed(a.before_bench) if n in later]
    regex = "^(" + "|".join(n.replace("+", "\\+").replace(".", "\\.") for n in names) + ")$"

    rounds = {"before": [], "after": []}
    started = time.time()
    for r in range(a.rounds):
        order = ["before", "after"] if r % 2 == 0 else ["after", "before"]
        for side in order:
            rounds[side].append(run_bench(a.before_bench if side == "before" else a.after_bench, regex, a.min_time))
        print("round %d/%d done (%.0f s)" % (r + 1, a.rounds, time.time() - started), file=sys.stderr)

    rows = []
    for n in names:
        if not all(n in x for x in rounds["before"] + rounds["after"]):
            continue
        b = [x[n]["real_ns"] for x in rounds["before"]]
        f = [x[n]["real_ns"] for x in rounds["after"]]
        row = {"name": n, "before_ns": spread(b), "after_ns": spread(f),
               "before_over_after_per_round": spread([p / q for p, q in zip(b, f)])}
        if n.startswith("Scenario/"):
            scenario = n.split("/")[1]
            field = "VectorField/" + scenario
            eb, ea = rounds["before"][0][n]["evals"], rounds["after"][0][n]["evals"]
            row["evals_before"], row["evals_after"] = eb, ea
            pb = [x[n]["real_ns"] / eb for x in rounds["before"]]
            pa = [x[n]["real_ns"] / ea for x in rounds["after"]]
            ob = [p - x[field]["real_ns"] for p, x in zip(pb, rounds["before"])]
            oa = [p - x[field]["real_ns"] for p, x in zip(pa, rounds["after"])]
            row["per_eval_ns"] = {"before": spread(pb), "after": spread(pa)}
            row["overhead_per_eval_ns"] = {"before": spread(ob), "after": spread(oa),
                                           "before_over_after_per_round": spread([p / q for p, q in zip(ob, oa)])}
        rows.append(row)
    doc = {"schema": "quadbench.before_after/1", "before_commit": a.before_commit, "after_commit": a.after_commit,
           "rounds": a.rounds, "min_time_s": a.min_time, "generated": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
           "load_average": os.getloadavg(), "elapsed_s": time.time() - started, "rows": rows}
    tmp = a.out + ".tmp"
    with open(tmp, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    os.replace(tmp, a.out)
    for row in rows:
        s = row["before_over_after_per_round"]
        line = "%-40s before %9.0f ns  after %9.0f ns  before/after %.2f [%.2f–%.2f]" % (
            row["name"], row["before_ns"]["median"], row["after_ns"]["median"], s["median"], s["min"], s["max"])
        if "overhead_per_eval_ns" in row:
            o = row["overhead_per_eval_ns"]
            line += "  overhead/eval %.0f → %.0f ns" % (o["before"]["median"], o["after"]["median"])
        print(line)
    print("wrote", a.out, file=sys.stderr)


if __name__ == "__main__":
    main()
