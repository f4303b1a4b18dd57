"""GTC's heading singularity on helix_fast_start (heading/heading.csv and
heading/<policy>/<integrator>/): its figure and the report section.
A study module (scripts/qbstudies.py): figures(F, plt, results),
section(R, results).
"""

import os

import numpy as np

import qbplot as qb
from qbplot import ftime, table

fmt = qb.fmt
plt = None  # matplotlib.pyplot, set by figures()

# ---------------------------------------------------------------------------
# The figure: b1d under both policies, heading/<policy>/cvode-bdf/

def rd_first_column(traj):
    """b1d = Rd e1 from the desired quaternion columns (Hamilton, scalar first)."""
    w, x, y, z = (traj[k] for k in ("qdw", "qdx", "qdy", "qdz"))
    return np.array([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)])


def heading_figures(F, results):
    base = os.path.join(results, "heading")
    runs = {}
    for policy in ("fail", "hold"):
        d = os.path.join(base, policy, "cvode-bdf")
        if os.path.isfile(os.path.join(d, "trajectory.csv")):
            runs[policy] = qb.Trajectory(d)
    if "hold" not in runs:
        qb.skip("heading figure", "no heading/hold/cvode-bdf/trajectory.csv")
        return
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 5.4), sharex=True)
    for i, (ax, label) in enumerate(zip(axes, ("b1d,x", "b1d,y", "b1d,z"))):
        for policy, style in (("hold", "-"), ("fail", "--")):
            if policy not in runs:
                continue
            T = runs[policy]
            keep = T.t <= 1.5
            ax.plot(T.t[keep], rd_first_column(T)[i][keep], style, lw=1.2,
                    label="%s (%s)" % (policy, T.summary.get("status", "?")))
        for e in runs["hold"].summary.get("events", []):
            if e.get("time", 9) <= 1.5:
                ax.axvline(e["time"], color="0.6", lw=0.8, ls=":")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="best")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle("helix_fast_start (cvode-bdf): desired heading axis b1d = Rd e1", fontsize=10)
    fig.tight_layout()
    F.save(fig, "heading_fast_start", "heading", "helix_fast_start",
           "helix_fast_start, CVODE BDF at 1e-12: the first column of the desired attitude Rd under "
           "`fail` (dashed, ends at heading_singular) and `hold` (solid), heading events dotted "
           "(hold, release, end of the return turn). Rows every 0.01 s plus one per event.")


def figures(F, pyplot, results):
    global plt
    plt = pyplot
    heading_figures(F, results)


# ---------------------------------------------------------------------------
# The report section, from heading/heading.csv

def heading_rows(results):
    import csv
    path = os.path.join(results, "heading", "heading.csv")
    if not os.path.isfile(path):
        return None
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def heading_section(R, results):
    rows = heading_rows(results)
    R.add("## GTC's heading singularity (helix_fast_start)")
    R.add()
    if rows is None:
        R.skip("heading singularity study", "no heading/heading.csv")
        return

    def val(r, k):
        try:
            return float(r[k])
        except (KeyError, ValueError):
            return float("nan")

    fail = [r for r in rows if r["policy"] == "fail"]
    hold = [r for r in rows if r["policy"] == "hold"]
    ref = next((r for r in fail if r["integrator"] == "cvode-bdf"), fail[0] if fail else None)
    t_ref = val(ref, "t_heading_singular") if ref else float("nan")
    R.add("`scenarios/helix_fast_start.toml` is the S1 helix (GTC, exact feed-forward) started at "
          "v0 = (16, 0, 0) m/s, along the heading axis b1c = e1. The position loop asks for a desired force "
          "pointing back along −x, and the desired thrust axis b3d = A/|A| turns onto −b1c, where Lee's "
          "b2d = b3d × b1c/|b3d × b1c| (docs/model.md §3.1) is undefined and the feed-forward Ωd grows like "
          "1/|b3d × b1c|. The located state event `heading_singular` fires at |b3d × b1c| = "
          "`controller.heading_margin` (0.01 here, b3d within 0.57° of −b1c): with CVODE BDF at rtol 1e-12 at "
          "t = %s s. Every registered integrator runs the scenario under both policies "
          "(`--set 'controller.heading_singularity=\"fail\"|\"hold\"'`); files in `heading/<policy>/<integrator>/`." % ftime(t_ref))
    R.add()
    R.add("**`fail`** (the default): the run ends at the event, status failed, the reason naming "
          "`heading_singular` and its time, the trajectory up to it kept. Event time per integrator "
          "(adaptive methods at rtol = atol = 1e-12, fixed-step ones at dt = 1e-3):")
    R.add()
    trs = []
    for r in fail:
        t = val(r, "t_heading_singular")
        trs.append((r["integrator"], r["setting"], r["status"], ftime(t) if qb.finite(t) else "—",
                    fmt(t - t_ref) if qb.finite(t) else "—", r["steps"], r["field_evals_total"],
                    fmt(val(r, "omega_d_before_switch")), fmt(val(r, "wall_s"))))
    R.add(table(["integrator", "setting", "status", "t_heading_singular (s)", "− cvode-bdf (s)", "steps",
                 "field evaluations", "|Ωd| at the event (rad/s)", "wall (s)"], trs))
    R.add()
    adaptive = [abs(val(r, "t_heading_singular") - t_ref) for r in fail
                if not r["setting"].startswith("dt=") and qb.finite(val(r, "t_heading_singular"))]
    if adaptive:
        R.add("The adaptive methods agree on the event time within %s s; the fixed-step ones within their "
              "global error at dt = 1e-3." % fmt(max(adaptive)))
        R.add()
    R.add("**`hold`**: at the event b1d is frozen (Rd's first column at the switch) and Rd is built from it "
          "(b2d = b3d × h/|b3d × h|, b1d = b2d × b3d, Ωd and Ω̇d their exact derivatives). At the event "
          "`heading_release`, |b3d × b1c| = `heading_release_margin` (0.05), Rd turns back about b3d to Lee's "
          "over `heading_return_seconds` (1 s, quintic smoothstep), ending at `heading_returned`. The table "
          "measures Rd on both sides of the hold and of the release (the field at the event state in the "
          "modes before and after) and |Ωd| over the output rows.")
    R.add()
    trs = []
    for r in hold:
        trs.append((r["integrator"], r["status"], ftime(val(r, "t_heading_singular")),
                    ftime(val(r, "t_heading_release")), fmt(val(r, "min_margin")),
                    fmt(val(r, "omega_d_before_switch")), fmt(val(r, "omega_d_after_switch")),
                    fmt(val(r, "rd_jump_switch")), fmt(val(r, "rd_jump_release")), fmt(val(r, "max_omega_d")),
                    r.get("heading_events", "—"), r["steps"], fmt(val(r, "wall_s"))))
    R.add(table(["integrator", "status", "hold at (s)", "release at (s)", "min margin over rows",
                 "|Ωd| before the hold (rad/s)", "|Ωd| after it (rad/s)", "Rd jump at hold (rad)", "Rd jump at release (rad)",
                 "max |Ωd| (rad/s)", "heading events", "steps", "wall (s)"], trs))
    R.add()
    R.embed("heading")
    for policy, rs in (("fail", fail), ("hold", hold)):
        walls = [val(r, "wall_s") for r in rs if qb.finite(val(r, "wall_s"))]
        if walls:
            R.add("- `%s`: %d runs, %s s of wall time in all (slowest %s, %s s)." % (
                policy, len(rs), fmt(sum(walls)), max(rs, key=lambda r: val(r, "wall_s"))["integrator"],
                fmt(max(walls))))
    R.add()


def section(R, results):
    heading_section(R, results)
