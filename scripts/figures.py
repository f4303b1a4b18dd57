#!/usr/bin/python3
"""Figures of the main job from the CSV/JSON files that `quadbench` writes.

    /usr/bin/python3 scripts/figures.py --results DIR [--quick]

Reads DIR/runs/*/, DIR/compare/*/, DIR/lyapunov/*/, DIR/sweeps/*/,
DIR/hysteresis/ and DIR/heading/ (whatever exists; a missing input is
reported as skipped), draws each study's figures (scripts/qbstudies.py) into
DIR/figures/*.png and writes DIR/figures/figures.json, the manifest (name,
group, scenario, caption) that scripts/report.py embeds from.  Needs numpy
and matplotlib (Debian: python3-numpy, python3-matplotlib); exits 2 when
matplotlib is missing.
"""

import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import qbdeps  # noqa: E402

qbdeps.require_matplotlib_and_numpy(__file__)

import qbplot as qb  # noqa: E402
import qbscenarios  # noqa: E402
from qbstudies import STUDIES  # noqa: E402


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--results", help="results directory (runs/, compare/, lyapunov/, list.json)")
    ap.add_argument("--quick", action="store_true", help="smoke run: same figures, from whatever exists")
    ap.add_argument("--kinds", action="store_true", help="print the figure kinds a [report] table may name, then exit")
    ap.add_argument("--check", action="store_true",
                    help="check RESULTS/list.json's [report] tables against the figure kinds, then exit")
    args = ap.parse_args(argv)
    if args.kinds:
        print("\n".join(qbscenarios.FIGURES))
        return 0
    if not args.results:
        ap.error("--results is required")
    if not os.path.isdir(args.results):
        sys.stderr.write("figures.py: %s is not a directory\n" % args.results)
        return 2
    if args.check and not os.path.exists(os.path.join(args.results, "list.json")):
        sys.stderr.write("figures.py: no %s to check\n" % os.path.join(args.results, "list.json"))
        return 2
    qb.load_registry(args.results)
    qbscenarios.check_layout()
    if args.check:
        return 0
    _, plt = qb.require_matplotlib("figures.py")
    F = qb.Figures(args.results, plt)
    for study in STUDIES:
        study.figures(F, plt, args.results)
    F.write_manifest()
    total = sum(os.path.getsize(qb.fig_path(args.results, e["name"])) for e in F.entries)
    qb.log("figures.py: %d figures, %.2f MB%s" % (len(F.entries), total / 1e6, " (quick)" if args.quick else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
