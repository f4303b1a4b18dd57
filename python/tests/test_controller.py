"""qb.run(..., controller=fn): a law written in Python, against the C++
example that writes the same law (examples/custom_controller), under every
integrator, and what happens when the law misbehaves."""
import importlib.util
import io
import math
import pathlib
import re
import subprocess

import numpy as np
import pytest

import quadbench as qb
from conftest import build_binary, interrupted_after

ROOT = pathlib.Path(__file__).resolve().parents[2]
HELIX = "scenarios/helix.toml"


def load_example():
    spec = importlib.util.spec_from_file_location("custom_controller",
                                                  ROOT / "examples" / "python" / "custom_controller.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def example_binary():
    return build_binary("QUADBENCH_CUSTOM_CONTROLLER", "python/custom_controller", ("release", "dev-fast"))


ROW = re.compile(r"^(rk4|rkmk45)\s+(\S+)\s+(\d+)\s+(\d+)\s+(\S+)\s+(\S+)\s+(\S+)$", re.M)


def table(text):
    return {m[1]: (m[2], int(m[3]), int(m[4]), float(m[5]), float(m[6]), float(m[7])) for m in ROW.finditer(text)}


def test_custom_controller_example_matches_cpp():
    """The Python law prints the C++ example's numbers: the same steps and
    field evaluations, and each error within 1e-12 relative (printed with
    17 significant digits, so equal text means equal doubles)."""
    cpp = subprocess.run([example_binary(), HELIX], cwd=ROOT, check=True, capture_output=True, text=True).stdout
    out = io.StringIO()
    runs = load_example().main(HELIX, "3.0", out)
    py = out.getvalue()
    print("C++:\n" + cpp + "Python:\n" + py)
    expected, got = table(cpp), table(py)
    assert set(expected) == set(got) == {"rk4", "rkmk45"}
    worst = 0.0
    for method, row in expected.items():
        assert got[method][:3] == row[:3] == ("completed",) + row[1:3], method
        for e, g in zip(row[3:], got[method][3:]):
            assert e > 0
            worst = max(worst, abs(g - e) / abs(e))
    print(f"largest relative difference: {worst:.3e}; text identical: {cpp == py}")
    assert worst <= 1e-12
    assert runs["rk4"].controller_calls > 0


def gtc_like_law():
    return load_example().SaturatedGeometricPD(3.0)


@pytest.mark.parametrize("integrator", [i["name"] for i in qb.integrators()])
def test_every_integrator_runs_a_python_law(integrator):
    """Every method integrates the Python law with the scenario's events
    (helix with a step in its reference: a time event; a thrust limit: the
    thrust_max state events, located) and honest counters: each call of the
    law is counted, as a field evaluation or as an output row's evaluation."""
    law = gtc_like_law()
    r = qb.run(HELIX, integrator=integrator, controller=law, dt=0.005, rtol=1e-6, atol=1e-6,
               set={"simulation.t_final": 2.0, "vehicle.saturation.thrust_max": 5.5,
                    "reference.position.x": {"terms": [{"kind": "rate", "start": 0.0, "rate": 0.4},
                                                       {"kind": "step", "start": 1.0, "amount": 0.1}]}})
    assert r.status == "completed", r.reason
    kinds = [(e.name, e.kind) for e in r.events]
    assert ("thrust_max", "state") in kinds and any(k == "time" for _, k in kinds), kinds
    assert r.controller_calls == r.counters["field_evals_total"] + r.counters["output_evals"], \
        (r.controller_calls, r.counters)
    assert r.counters["event_field_evals"] > 0
    # The law's Rd reaches the trajectory: qd is a unit quaternion, not the identity throughout.
    qd = np.stack([r.columns[c] for c in ("qdw", "qdx", "qdy", "qdz")], axis=1)
    assert np.allclose(np.linalg.norm(qd, axis=1), 1.0)
    assert np.abs(qd[:, 1:]).max() > 1e-3
    # The thrust applied is clipped at the limit between the two events.
    assert r.columns["f"].max() <= 5.5


def test_function_object_and_return_forms_agree():
    law = gtc_like_law()

    def as_tuple(t, x, ref):
        out = law.compute(t, x, ref)
        return out["f"], out["M"], out["Rd"]

    def as_pair(t, x, ref):
        out = law.compute(t, x, ref)
        return out["f"], tuple(out["M"])

    kw = dict(integrator="rk4", dt=0.01, set={"simulation.t_final": 1.0})
    a = qb.run(HELIX, controller=law, **kw)
    b = qb.run(HELIX, controller=as_tuple, **kw)
    c = qb.run(HELIX, controller=as_pair, **kw)
    for name in ("px", "py", "pz", "r11", "wz", "f", "Mx"):
        assert np.array_equal(a.columns[name], b.columns[name]), name
        assert np.array_equal(a.columns[name], c.columns[name]), name
    assert np.array_equal(a.columns["qdx"], b.columns["qdx"])
    # Without Rd the desired attitude is the identity.
    assert np.all(c.columns["qdw"] == 1.0)


def test_law_sees_the_scenario():
    seen = {}

    def law(t, x, ref):
        if not seen:
            seen.update(mass=ref.vehicle.mass, g=ref.vehicle.gravity, J=ref.vehicle.inertia.copy(),
                        kx=ref.params.kx.copy(), kR=ref.params.kR, xd=ref.position.x.copy(), t=t,
                        p=x.p.copy(), R=x.R.copy(), follows=ref.applied.follows_command)
            with pytest.raises(ValueError):
                x.p[0] = 1.0  # read-only
        return ref.vehicle.mass * ref.vehicle.gravity, (0.0, 0.0, 0.0)

    qb.run(HELIX, integrator="rk4", dt=0.01, set={"simulation.t_final": 0.05}, controller=law)
    assert seen["mass"] == 0.5 and seen["g"] == 9.81 and seen["kR"] == 0.6 and seen["t"] == 0.0
    assert np.array_equal(seen["J"], np.diag([0.558e-2, 0.557e-2, 1.05e-2]))
    assert np.array_equal(seen["kx"], [4.0, 4.0, 4.0])
    # xd = (0.4 t, 0.4 sin πt, 0.6 cos πt) at t = 0 and its derivatives.
    assert np.allclose(seen["xd"][0], [0.0, 0.0, 0.6]) and np.allclose(seen["xd"][1], [0.4, 0.4 * math.pi, 0.0])
    assert np.array_equal(seen["p"], [0, 0, 0]) and np.array_equal(seen["R"], np.eye(3)) and seen["follows"]


class Boom(RuntimeError):
    pass


@pytest.mark.parametrize("integrator", ["rk4", "rkmk45", "cvode-bdf"])
def test_exception_in_law_is_reraised(integrator):
    calls = []

    def law(t, x, ref):
        calls.append(t)
        if t > 0.5:
            raise Boom("the law gave up")
        return ref.vehicle.mass * ref.vehicle.gravity, np.zeros(3)

    with pytest.raises(Boom, match="the law gave up") as info:
        qb.run(HELIX, integrator=integrator, controller=law)
    # Its own traceback (the law's frame) and a note saying where.
    assert any(f.name == "law" for f in info.traceback)
    notes = getattr(info.value, "__notes__", [])
    assert notes and "raised by the controller at t = " in notes[0]
    # Python was not called again after the exception.
    assert max(calls) > 0.5 and sum(t > 0.5 for t in calls) == 1
    # The next run is unaffected.
    assert qb.run(HELIX, integrator="rk4", dt=0.01, set={"simulation.t_final": 0.1}).completed


@pytest.mark.parametrize("integrator", ["rk4", "rkmk45", "cvode-adams"])
def test_nonfinite_return_fails_the_run(integrator):
    def law(t, x, ref):
        f = math.nan if t > 0.3 else ref.vehicle.mass * ref.vehicle.gravity
        return f, [0.0, 0.0, 0.0]

    r = qb.run(HELIX, integrator=integrator, controller=law)
    assert r.status == "failed"
    assert "non-finite" in r.reason and "f = nan" in r.reason, r.reason
    assert r.summary["complete"] is False
    assert r.t[-1] < 1.0


@pytest.mark.parametrize("integrator", ["rk4", "cvode-bdf"])
@pytest.mark.parametrize("bad,error", [("text", TypeError), ((1.0,), ValueError), ((1.0, [0.0, 0.0]), ValueError),
                                       (("f", [0.0, 0.0, 0.0]), TypeError), ((1.0, [0.0, None, 0.0]), TypeError),
                                       ((1.0, np.zeros(3), np.zeros(4)), ValueError),
                                       ({"f": 1.0}, ValueError), ({"f": 1.0, "M": [0, 0, 0], "x": 1}, ValueError)])
def test_unreadable_return_raises(bad, error, integrator):
    with pytest.raises(error, match="the controller"):
        qb.run(HELIX, integrator=integrator, dt=0.01, controller=lambda t, x, ref: bad)


def test_not_a_law():
    with pytest.raises(TypeError):
        qb.run(HELIX, controller=42)
    with pytest.raises(TypeError):
        qb.run(HELIX, controller=load_example().SaturatedGeometricPD)


def test_keyboard_interrupt_during_python_law_run():
    with interrupted_after():
        qb.run(HELIX, integrator="rk4", dt=1e-4, controller=gtc_like_law(),
               set={"simulation.t_final": 1e4, "simulation.output_step": 1.0})
    assert qb.run(HELIX, integrator="rk4", dt=0.01, set={"simulation.t_final": 0.1},
                  controller=gtc_like_law()).completed


def test_nonfinite_rd_fails_the_run():
    def law(t, x, ref):
        Rd = np.eye(3)
        if t > 0.2:
            Rd[0, 0] = math.inf
        return ref.vehicle.mass * ref.vehicle.gravity, np.zeros(3), Rd

    r = qb.run(HELIX, integrator="rk4", dt=0.01, controller=law)
    assert r.status == "failed" and "Rd non-finite" in r.reason, r.reason
