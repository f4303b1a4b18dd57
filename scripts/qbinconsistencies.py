"""What the seed paper gets wrong and what the project does instead: the report
section "Paper inconsistencies the project resolves" (one item computed from
runs/hybrid_flip/) and its headline.  A study module (scripts/qbstudies.py):
figures(F, plt, results), section(R, results), headlines(results).
"""

import numpy as np

import qbplot as qb

fmt = qb.fmt


def figures(F, pyplot, results):
    """None: this section has no figure of its own."""


# ---------------------------------------------------------------------------
# Paper inconsistencies

def inconsistencies_section(R, runs):
    R.add("## Paper inconsistencies the project resolves")
    R.add()
    items = [
        "Thrust is a scalar. The paper's Eqs. 18 and 42 add a scalar to a vector and return a \"vector\" "
        "thrust, but an underactuated quadrotor has a single thrust along its body axis R e3. GTC uses "
        "f = A·R e3; the hybrid as printed uses the z row of Eq. 42.",
        "Quaternion kinematics. Eq. 26 writes q̇ = +½ q⊗(0,Ω), Eqs. 31/38 −½ q⊗(0,Ω) and Algorithm 4 "
        "−½ (0,Ω)⊗q. The last is right for the world-to-body quaternion (the conjugate of the project's); "
        "the project uses body-to-world q with q̇ = +½ q⊗(0,Ω).",
        "Translational dynamics. Eq. 12, m ẍ = (mg − F R) e3, is garbled; the project uses Algorithm 4's "
        "ẍ = −g e3 + R F/m with z up.",
        "Euler angles. Eq. 28's denominators lack parentheses (the project uses atan2), and Eq. 6's "
        "singularity condition should read θ ≠ (2k−1)π/2.",
        "Gains. Table 2's attitude gains are slower than its position gains, so the underactuated-consistent "
        "hybrid is unstable with them (hybrid_flip_geometric); the project adds a retuned set "
        "(hybrid_flip_geometric_tuned).",
        "The flip's thrust cut-off. Cutting the thrust for 4 s from hover is a free fall of ½ g 4² ≈ 78.5 m, "
        "which the paper's figures do not show.",
    ]
    for k, item in enumerate(items, 1):
        R.add("%d. %s" % (k, item))
    T = runs.get("hybrid_flip")
    if T is not None:
        mx, my = float(np.max(np.abs(T["px"]))), float(np.max(np.abs(T["py"])))
        axis = "y" if my > mx else "x"
        R.add("%d. Drift direction. The paper's §5 says x drifts during the flip. In hybrid_flip the data show "
              "max |x| = %s m and max |y| = %s m over the run (|y(15 s)| = %s m): the drift is in %s%s." % (
                  len(items) + 1, fmt(mx), fmt(my), fmt(abs(T.at("py", T.t[-1]))), axis,
                  ", because a roll about body x tilts the thrust into y" if axis == "y" else
                  " (this contradicts the expectation that a roll tilts the thrust into y)"))
    else:
        R.skip("drift-direction check", "no runs/hybrid_flip/trajectory.csv")
    R.add()


def section(R, results):
    inconsistencies_section(R, R.runs)


def headlines(results):
    return ["**What the paper gets wrong** and what quadbench does instead: "
            "[Paper inconsistencies](#%s) and docs/paper.md." % qb.anchor("Paper inconsistencies the project resolves")]
