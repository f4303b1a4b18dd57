"""qb.compare against `quadbench compare`: the same rows and columns with the
same doubles in compare.csv (the wall times aside), the same timeseries.csv
and compare.json."""
import csv
import io
import json

import numpy as np
import pytest

import quadbench as qb
from conftest import interrupted_after

ARGS = dict(integrators=["rk4", "rkmk45", "cvode-adams"], dt=[0.01, 0.005], tol=[1e-6, 1e-8])
CLI_ARGS = ["--integrators", "rk4,rkmk45,cvode-adams", "--dt", "0.01,0.005", "--tol", "1e-6,1e-8"]


def rows(text):
    return list(csv.reader(io.StringIO(text)))


def test_compare_equals_cli(cli, tmp_path):
    out = tmp_path / "compare"
    cli("compare", "helix", *CLI_ARGS, "--out", out)
    progress = []
    c = qb.compare("helix", progress=lambda done, total, what: progress.append((done, total)), **ARGS)
    expected = rows((out / "compare.csv").read_text())
    got = rows(c.csv)
    header = expected[0]
    assert got[0] == header and list(c.columns) == header
    wall = header.index("wall_s")
    assert len(got) == len(expected) == 1 + 2 + 2 + 2  # header, rk4 × 2 dt, rkmk45 and cvode-adams × 2 tol
    for e, g in zip(expected[1:], got[1:]):
        assert e[:wall] + e[wall + 1:] == g[:wall] + g[wall + 1:]
    # The arrays hold the CSV's doubles (shortest round-trip decimals read back).
    for i, name in enumerate(header):
        values = [r[i] for r in expected[1:]]
        col = c.columns[name]
        if name == "wall_s":
            assert col.dtype == np.float64 and np.all(col > 0)
        elif col.dtype.kind in "fi":
            want = np.array([float(v) if v != "" else np.nan for v in values])
            assert np.array_equal(col.astype(np.float64), want, equal_nan=True), name
        else:
            assert list(col) == values, name
    assert c.columns["steps"].dtype == np.int64 and np.isnan(c.columns["dt"][-1])
    assert c.rows[0]["integrator"] == "rk4" and c.rows[0]["dt"] == 0.01
    assert c.timeseries_csv == (out / "timeseries.csv").read_text()
    assert c.json == json.loads((out / "compare.json").read_text())
    assert c.reference_available and c.reason == ""
    assert progress[-1] == (len(expected) - 1 + 2, len(expected) - 1 + 2)  # the runs and the reference's two
    df = c.to_pandas()
    assert list(df.columns) == header and len(df) == len(expected) - 1


def test_compare_bad_options():
    with pytest.raises(ValueError, match="dt: every step must be > 0"):
        qb.compare("helix", integrators="rk4", dt=[0.0])
    with pytest.raises(ValueError, match="tol: every tolerance"):
        qb.compare("helix", integrators="rkmk45", tol=[2.0])
    with pytest.raises(ValueError, match="events"):
        qb.compare("helix", integrators="rk4", events="sometimes")
    with pytest.raises(ValueError, match="integrators"):
        qb.compare("helix", integrators="no-such-method")
    with pytest.raises(qb.ScenarioError):
        qb.compare("helix", integrators="rk4", set={"vehicle.mass": -1.0})


def test_keyboard_interrupt_during_compare():
    # The reference alone (Adams at 1e-12 over 1e4 s) outlasts the test.
    with interrupted_after():
        qb.compare("helix", integrators="rk4", dt=[0.01],
                   set={"simulation.t_final": 1e4, "simulation.output_step": 1.0})
    assert qb.compare("helix", integrators="rk4", dt=[0.01]).reference_available
