#!/usr/bin/python3
"""Write DIR/REPORT.md from the outputs of `quadbench` and scripts/figures.py.

    /usr/bin/python3 scripts/report.py --results DIR [--quick] --command "CMD"

Reads DIR/runs/*/ (trajectory.csv, summary.json), DIR/compare/*/ (compare.csv,
compare.json), DIR/lyapunov/*/ (lyapunov.csv, lyapunov.json, trajectory.csv),
DIR/sweeps/, DIR/hysteresis/, DIR/heading/, DIR/perf.json and
DIR/figures/figures.json (whatever exists; the rest is reported as skipped)
and writes DIR/REPORT.md atomically: the header written here, then one
section per study of scripts/qbstudies.py.  Every number and every claim in
the report is computed from those files; only the expectations of docs/model.md are
quoted.  Exits 1 when an image link it wrote does not resolve, 2 when
matplotlib is missing (its version is reported) or DIR does not exist.
"""

import argparse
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
from qbplot import anchor, table  # noqa: E402
from qbstudies import STUDIES  # noqa: E402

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


def header(R, args, mpl):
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
          "`scripts/report.py` from the CSV/JSON files under this directory; only the expectations of docs/model.md are "
          "quoted.")
    R.add()
    R.add("Regenerate this report (and everything it is computed from) with:")
    R.add()
    R.add("```\n%s\n```" % (args.command or "(command not given: pass --command)"))
    R.add()
    R.add("## Machine and versions")
    R.add()
    versions, agree = collect_versions(args.results, R.runs)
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
# The first screen: findings and contents

def headline_findings(results):
    """The studies' Findings lines, each computed from the files under `results`."""
    return [line for study in STUDIES if hasattr(study, "headlines") for line in study.headlines(results)]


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
    R = qb.Report(args.results, args.quick)
    header(R, args, mpl)
    for study in STUDIES:
        study.section(R, args.results)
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
