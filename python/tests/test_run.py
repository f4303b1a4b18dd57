"""qb.run against `quadbench run`: the same doubles in every trajectory.csv
column, the same summary.json apart from the wall time, and the errors."""
import importlib.util
import json
import os
import threading
import time
import tomllib

import numpy as np
import pytest

import quadbench as qb
from conftest import interrupted_after, read_csv_columns

SCENARIO = "scenarios/hybrid_flip.toml"

# One fixed-step, one adaptive and one SUNDIALS method.
CASES = [
    ("rk4", ["--dt", "0.001"], dict(dt=0.001)),
    ("rkmk45", ["--rtol", "1e-8", "--atol", "1e-8"], dict(rtol=1e-8, atol=1e-8)),
    ("cvode-bdf", [], {}),
]


def without_wall(summary):
    s = dict(summary)
    s.pop("wall_seconds")
    return s


@pytest.mark.parametrize("integrator,cli_args,kwargs", CASES, ids=[c[0] for c in CASES])
def test_columns_and_summary_equal_cli(cli, tmp_path, integrator, cli_args, kwargs):
    out = tmp_path / integrator
    cli("run", SCENARIO, "--integrator", integrator, *cli_args, "--out", out)
    r = qb.run(SCENARIO, integrator=integrator, **kwargs)
    expected = read_csv_columns(out / "trajectory.csv")
    assert list(expected) == list(r.columns) == list(qb.columns)
    for name, values in expected.items():
        got = r.columns[name]
        assert got.shape == values.shape, name
        assert np.array_equal(got, values, equal_nan=True), name
    summary = json.loads((out / "summary.json").read_text())
    assert without_wall(r.summary) == without_wall(summary)
    assert r.status == "completed" and r.reason == ""
    assert r.counters == summary["counters"]
    assert [(e.name, e.time) for e in r.events] == [(e["name"], e["time"]) for e in summary["events"]]


@pytest.mark.parametrize("mixer", ["clip", "prioritized"])
def test_rotor_columns_equal_cli(cli, tmp_path, mixer):
    # A rotor-level run (scenarios/crazyflie_flip.toml saturates): the rotor
    # columns follow the others, as in trajectory.csv, equal to the CLI's.
    setting = f'vehicle.rotors.mixer="{mixer}"'
    cli("run", "scenarios/crazyflie_flip.toml", "--set", setting, "--out", tmp_path)
    r = qb.run("scenarios/crazyflie_flip.toml", set={"vehicle.rotors.mixer": mixer})
    expected = read_csv_columns(tmp_path / "trajectory.csv")
    assert list(expected) == list(r.columns) == list(qb.columns) + list(qb.rotor_columns)
    for name, values in expected.items():
        assert np.array_equal(r.columns[name], values, equal_nan=True), name
    assert r.columns["rotor1"].max() > 0.0
    if _has_pandas():
        assert list(r.to_pandas().columns) == list(r.columns)
    assert without_wall(r.summary) == without_wall(json.loads((tmp_path / "summary.json").read_text()))


def test_motor_columns_equal_cli(cli, tmp_path):
    # Motor lag (vehicle.rotors.time_constant > 0): omega1..4 follow the
    # rotor columns, and rotor1..4 are k_f omega^2 (Crazyflie: k_f = 2.3e-8).
    cli("run", "scenarios/crazyflie_flip.toml", "--set", "vehicle.rotors.time_constant=0.072", "--out", tmp_path)
    r = qb.run("scenarios/crazyflie_flip.toml", set={"vehicle.rotors.time_constant": 0.072})
    expected = read_csv_columns(tmp_path / "trajectory.csv")
    assert list(expected) == list(r.columns) == list(qb.columns) + list(qb.rotor_columns) + list(qb.motor_columns)
    for name, values in expected.items():
        assert np.array_equal(r.columns[name], values, equal_nan=True), name
    assert np.allclose(r.columns["rotor1"], 2.3e-8 * r.columns["omega1"] ** 2, rtol=1e-14, atol=0.0)
    assert r.state.shape == (len(r), 18)  # p, v, R, Omega: the rotor speeds are columns


def _has_pandas():
    return importlib.util.find_spec("pandas") is not None


def test_arrays(cli):
    r = qb.run("hybrid_flip", integrator="rk4", dt=0.002)
    n = len(r)
    assert r.t.shape == (n,) and r.state.shape == (n, 18) and r.R.shape == (n, 3, 3)
    assert np.array_equal(r.R[:, 1, 2], r.columns["r23"])
    assert np.array_equal(r.state[:, 6:15].reshape(n, 3, 3), r.R)
    assert np.array_equal(r.state[:, 0], r.columns["px"])
    assert r.columns["mode"].dtype == np.int64
    assert {e.kind for e in r.events} == {"time"} and len(r.events) == 3
    assert "hybrid_flip" in repr(r) and "<table>" in r._repr_html_()
    df = r.to_pandas()
    assert list(df.columns) == list(qb.columns) and len(df) == n


def test_dict_and_set_forms():
    with open(qb._core.resolve_scenario("hybrid_flip"), "rb") as f:
        d = tomllib.load(f)
    a = qb.run(SCENARIO, integrator="rk4", dt=0.002, set={"vehicle.mass": 0.55})
    b = qb.run(d, integrator="rk4", dt=0.002, set=["vehicle.mass=0.55"])
    assert a.summary["final_state"] == b.summary["final_state"]
    for name in qb.columns:
        assert np.array_equal(a.columns[name], b.columns[name], equal_nan=True), name
    c = qb.run(SCENARIO, integrator="rk4", dt=0.002)
    assert c.summary["final_state"] != a.summary["final_state"]


def test_failed_run_keeps_partial_trajectory():
    # A step budget the run cannot meet: status failed, rows kept.
    r = qb.run(SCENARIO, integrator="rk4", dt=0.001, set={"simulation.max_steps": 2000})
    assert r.status == "failed" and r.reason
    assert 0 < len(r) and r.t[-1] < 15.0
    assert r.summary["complete"] is False


def test_scenario_error_bad_file(tmp_path, cli):
    text = open(SCENARIO).read().replace("mass = 0.5 ", "mass = -0.5 ")
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    with pytest.raises(qb.ScenarioError) as info:
        qb.run(str(bad))
    e = info.value
    assert e.file == str(bad) and e.key == "vehicle.mass"
    assert e.line == text.splitlines().index(next(l for l in text.splitlines() if l.startswith("mass ="))) + 1
    # The CLI's message, exactly.
    p = cli("run", bad, "--out", tmp_path / "o", check=False)
    assert p.returncode == 2 and str(e) in p.stderr


def test_scenario_error_bad_dict():
    with open(SCENARIO, "rb") as f:
        d = tomllib.load(f)
    d["vehicle"]["mass"] = -1.0
    with pytest.raises(qb.ScenarioError) as info:
        qb.run(d)
    e = info.value
    assert e.file == "<dict>" and e.key == "vehicle.mass" and e.line is not None
    assert e.toml.splitlines()[e.line - 1].startswith("mass = -1.0")


def test_scenario_error_bad_set(cli, tmp_path):
    with pytest.raises(qb.ScenarioError) as info:
        qb.run(SCENARIO, set={"vehicle.mass": -2.0})
    e = info.value
    assert e.key == "vehicle.mass" and e.from_set
    print("\nbad set:", repr(str(e)), e.line)
    p = cli("run", SCENARIO, "--set", "vehicle.mass=-2.0", "--out", tmp_path / "o", check=False)
    assert p.returncode == 2 and str(e) in p.stderr
    with pytest.raises(qb.ScenarioError) as info:
        qb.run(SCENARIO, integrator="no-such-method")
    assert info.value.key == "simulation.integrator"
    with pytest.raises(qb.ScenarioError) as info:
        qb.run(SCENARIO, set=["vehicle.nonsense=1"])
    assert info.value.key is not None and "nonsense" in info.value.key


def test_two_threads_concurrent_equal_sequential():
    kw = dict(integrator="rk4", dt=0.0001)
    t0 = time.perf_counter()
    seq = [qb.run(SCENARIO, **kw), qb.run(SCENARIO, **kw)]
    t_seq = time.perf_counter() - t0
    out = [None, None]

    def work(i):
        out[i] = qb.run(SCENARIO, **kw)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    t0 = time.perf_counter()
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    t_par = time.perf_counter() - t0
    print(f"\ntwo qb.run: sequential {t_seq:.3f} s, two threads {t_par:.3f} s, ratio {t_seq / t_par:.2f}")
    for a, b in zip(seq, out):
        assert without_wall(a.summary) == without_wall(b.summary)
        for name in qb.columns:
            assert np.array_equal(a.columns[name], b.columns[name], equal_nan=True), name


def os_threads():
    """The process's OS threads (the core's std::threads included), once
    threads that were just joined have exited."""
    deadline = time.perf_counter() + 1.0
    n = len(os.listdir("/proc/self/task"))
    while time.perf_counter() < deadline:
        time.sleep(0.02)
        m = len(os.listdir("/proc/self/task"))
        if m == n:
            return n
        n = m
    return n


def test_keyboard_interrupt_during_long_run():
    before = os_threads()
    # 1e4 s of rk4 at dt = 1e-4: far longer than the test.
    with interrupted_after():
        qb.run(SCENARIO, integrator="rk4", dt=1e-4,
               set={"simulation.t_final": 1e4, "simulation.output_step": 1.0})
    assert os_threads() <= before  # the core's worker is gone
    # The core's flag is cleared: the next run completes.
    assert qb.run(SCENARIO, integrator="rk4", dt=0.002).status == "completed"


def test_catalogue(cli):
    listed = json.loads(cli("list", "--json").stdout)
    assert qb.integrators() == listed["integrators"]
    assert qb.scenarios() == listed["scenarios"]
    keys = qb.schema()
    names = {k["name"] for k in keys}
    assert "vehicle.mass" in names and "simulation.integrator" in names
    assert qb.schema(markdown=True) == open("scenarios/SCHEMA.md").read()
