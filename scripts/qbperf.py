"""quadbench against its peers (bench/: perf.json and the PERF.md fragment with
its figures, which bench/peers/perf_figure.py draws): the report section
"Performance" and its headline.  A study module (scripts/qbstudies.py):
figures(F, plt, results), section(R, results), headlines(results).
"""

import json
import os

import qbplot as qb
from qbplot import anchor, table

fmt = qb.fmt


def figures(F, pyplot, results):
    """None here: bench/peers/perf_figure.py draws figures/perf_work_precision_<scenario>.png
    and PERF.md embeds them."""


# ---------------------------------------------------------------------------
# Performance (optional)

def perf_section(R, results):
    path = os.path.join(results, "perf.json")
    if not os.path.isfile(path):
        qb.skip("Performance", "no perf.json")
        return
    fragment = os.path.join(results, "PERF.md")
    if os.path.isfile(fragment):
        # bench/ writes its own section (a "## Performance" heading, tables
        # and findings computed from perf.json): embed it as it is.
        with open(fragment, encoding="utf-8") as f:
            R.add(f.read().rstrip())
        R.add()
        R.add("Error floors as h → 0 on hybrid_flip (lgvi's velocity iteration and cg3's state update, both "
              "fixed; what is left, one rounding of the state a step, common to every fixed-step method): "
              "docs/integrators.md, \"Error floors as h → 0\", with the measurements.")
        R.add()
        return
    data = qb.read_json(path)
    R.add("## Performance")
    R.add()
    records = None
    if isinstance(data, list):
        records = data
    elif isinstance(data, dict):
        for k in ("benchmarks", "results", "rows", "entries"):
            if isinstance(data.get(k), list):
                records = data[k]
                meta = {kk: vv for kk, vv in data.items() if kk != k and not isinstance(vv, (list, dict))}
                if meta:
                    R.add(", ".join("%s: %s" % (kk, meta[kk]) for kk in sorted(meta)) + ".")
                    R.add()
                break
        if records is None and data and all(isinstance(v, dict) for v in data.values()):
            records = [dict(name=k, **v) for k, v in sorted(data.items())]
    if records and all(isinstance(r, dict) for r in records):
        keys = []
        for r in records:
            for k in r:
                if k not in keys:
                    keys.append(k)
        rows = [[fmt(r[k]) if qb.finite(r.get(k)) else
                 (str(r.get(k)) if not isinstance(r.get(k), (list, dict)) else
                  json.dumps(r.get(k), sort_keys=True)) if k in r else "—" for k in keys]
                for r in records]
        R.add(table(keys, rows))
    else:
        R.add("```json\n%s\n```" % json.dumps(data, indent=1, sort_keys=True))
    R.add()


def section(R, results):
    perf_section(R, results)


def headlines(results):
    if os.path.isfile(os.path.join(results, "PERF.md")):
        return ["**Which integrator wins where**, against Boost.Odeint, GSL and SciPy at equal accuracy: "
                "[Performance](#%s)." % anchor("Performance: quadbench against its peers")]
    return []
