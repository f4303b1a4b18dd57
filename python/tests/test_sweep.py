"""qb.sweep against `quadbench sweep`: the same sweep.csv, row for row."""
import json

import numpy as np

import quadbench as qb

FILE = "scenarios/sweeps/region_of_attraction_gtc.toml"


def test_sweep_rows_equal_cli(cli, tmp_path):
    cli("sweep", FILE, "--samples", 24, "--seed", 7, "--threads", 2, "--quiet", "--out", tmp_path)
    calls = []
    s = qb.sweep(FILE, samples=24, seed=7, threads=2, progress=lambda done, total: calls.append((done, total)))
    assert s.csv == (tmp_path / "sweep.csv").read_text()
    expected = json.loads((tmp_path / "sweep.json").read_text())
    got = dict(s.json)
    for d in (expected, got):
        d.pop("throughput", None)
    assert got == expected
    assert len(s) == 24 and s.columns["index"].dtype == np.int64
    assert np.array_equal(s.columns["index"], np.arange(24))
    assert calls and calls[-1] == (24, 24)
    assert all(a[0] <= b[0] for a, b in zip(calls, calls[1:]))
    assert len(s.to_pandas()) == 24


def test_sweep_threads_do_not_change_rows():
    a = qb.sweep(FILE, samples=12, seed=2, threads=1)
    b = qb.sweep(FILE, samples=12, seed=2, threads=2)
    assert a.csv == b.csv


def test_sweep_bad_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(open(FILE).read() + "\n[nonsense]\nx = 1\n")
    try:
        qb.sweep(bad, samples=2)
    except qb.ScenarioError as e:
        assert e.file == str(bad) and e.line is not None
    else:
        raise AssertionError("no ScenarioError")
