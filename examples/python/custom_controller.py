"""examples/custom_controller's law, written in Python (docs/python.md,
"A law of your own").

The law of examples/custom_controller/main.cpp, line for line: a PD position
loop whose horizontal acceleration command is saturated smoothly
(a_max·tanh(|a|/a_max)), the desired attitude built from the thrust direction
and the heading (Lee, Leok & McClamroch, CDC 2010, Eqs. 11-12), and a
geometric attitude PD without feed-forward, M = −kR eR − kΩ Ω + Ω × JΩ.
It runs under rk4 (the scenario's dt) and rkmk45 (its rtol/atol) and prints
the C++ example's table:

    PYTHONPATH=python /usr/bin/python3 examples/python/custom_controller.py scenarios/helix.toml [A_MAX]

The numbers are the C++ example's, to the last bit on the project's machine
(python/tests/test_custom_controller.py compares them): every operation is
the same IEEE operation on the same doubles in the same order.  That is why
the sums below are written out: Eigen adds the three terms of a dot or
matrix product left to right, as `a + b + c` does here, while numpy's `@`
and `dot` hand them to BLAS, whose kernels may group or fuse them
differently.  Elementwise numpy arithmetic and np.sqrt (correctly rounded),
math.tanh/cos/sin/atan2 and np.hypot (the C library's, as std::hypot) are
the same operations.
"""
import math
import sys

import numpy as np

import quadbench as qb

E3 = np.array([0.0, 0.0, 1.0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def normalized(a):
    return a / math.sqrt(dot(a, a))


def matmul(A, B):
    """A B for 3×3 (or B of shape (3,)), each entry's three products summed left to right."""
    if B.ndim == 1:
        return A[:, 0] * B[0] + A[:, 1] * B[1] + A[:, 2] * B[2]
    return A[:, 0:1] * B[0] + A[:, 1:2] * B[1] + A[:, 2:3] * B[2]


def vee(E):
    """lie::vee: the axial vector of the skew part, ½(E32 − E23, E13 − E31, E21 − E12)."""
    return np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]]) * 0.5


class SaturatedGeometricPD:
    """SaturatedGeometricPD of examples/custom_controller/main.cpp."""

    def __init__(self, max_horizontal_accel):
        self.a_max = max_horizontal_accel  # m/s²

    def compute(self, t, x, ref):
        k = ref.params
        m = ref.vehicle.mass
        # PD on position with the reference acceleration as feed-forward.
        a = -k.kx * (x.p - ref.position.x[0]) - k.kv * (x.v - ref.position.x[1]) + ref.position.x[2]
        # Smooth saturation of the horizontal part (the tilt the law may ask for).
        horizontal = float(np.hypot(a[0], a[1]))
        if horizontal > 0.0:
            scale = self.a_max * math.tanh(horizontal / self.a_max) / horizontal
            a[0] *= scale
            a[1] *= scale
        A = m * (a + ref.vehicle.gravity * E3)
        # Rd = [b2d × b3d, b2d, b3d] from the thrust direction and the heading.
        b3 = normalized(A)
        psi = ref.position.heading[0]
        b1c = np.array([math.cos(psi), math.sin(psi), 0.0])
        b2 = normalized(cross(b3, b1c))
        Rd = np.column_stack([cross(b2, b3), b2, b3])
        # Thrust along the body axis, attitude PD (no Ωd feed-forward).
        f = dot(A, x.R[:, 2])
        E = matmul(Rd.T, x.R) - matmul(x.R.T, Rd)
        eR = 0.5 * vee(E)
        J = ref.vehicle.inertia
        M = -k.kR * eR - k.kOmega * x.w + cross(x.w, matmul(J, x.w))
        return {"f": f, "M": M, "Rd": Rd, "eR": eR, "eOmega": x.w.copy()}


def position_errors(r):
    """|p − xd| of each row (analysis/metrics.hpp's position_error)."""
    c = r.columns
    dx, dy, dz = c["px"] - c["xd"], c["py"] - c["yd"], c["pz"] - c["zd"]
    return np.sqrt(dx * dx + dy * dy + dz * dz)


def attitude_errors(r):
    """The angle between R and the law's Rd of each row, 2 atan2(|qe.vec|, |qe.w|)
    (math.atan2 is the C library's; np.arctan2 may be a SIMD routine that
    rounds differently)."""
    c = r.columns
    x, y, z = c["qex"], c["qey"], c["qez"]
    vec = np.sqrt(x * x + y * y + z * z)
    return np.array([2.0 * math.atan2(v, abs(w)) for v, w in zip(vec.tolist(), c["qew"].tolist())])


def main(scenario="scenarios/helix.toml", a_max="3.0", out=sys.stdout):
    a_max = float(a_max)
    law = SaturatedGeometricPD(a_max)
    runs = {}
    lines = []
    name = None
    for method in ("rk4", "rkmk45"):
        r = qb.run(scenario, integrator=method, controller=law)
        name = r.name
        runs[method] = r
        pos = position_errors(r)
        att = attitude_errors(r)
        max_pos = max(0.0, float(pos.max())) if len(r) else 0.0
        max_att = max(0.0, float(att.max())) if len(r) else 0.0
        final_pos = float(pos[-1]) if len(r) else math.nan
        lines.append("%-8s %-10s %8d %12d %23.16e %23.16e %23.16e" % (
            method, r.status, r.counters["steps"], r.counters["field_evals_total"],
            max_pos, final_pos, max_att * 180.0 / math.pi))
    print("%s with a saturated geometric PD (a_max = %g m/s^2)" % (name, a_max), file=out)
    print("%-8s %-10s %8s %12s %23s %23s %23s" % ("method", "status", "steps", "field_evals",
                                                  "max_pos_err_m", "final_pos_err_m", "max_att_err_deg"),
          file=out)
    for line in lines:
        print(line, file=out)
    # Both solved the same field: on the common output grid their positions
    # differ by the integrators' errors only.
    a, b = runs["rk4"], runs["rkmk45"]
    common, ia, ib = np.intersect1d(a.t, b.t, return_indices=True)
    d = a.state[ia, 0:3] - b.state[ib, 0:3]
    diff = float(np.sqrt((d * d).sum(axis=1)).max()) if len(common) else 0.0
    print("agreement: max |p(rk4) - p(rkmk45)| = %.3e m over %d rows" % (diff, len(common)), file=out)
    return runs


if __name__ == "__main__":
    sys.exit(0 if all(r.completed for r in main(*sys.argv[1:]).values()) else 3)
