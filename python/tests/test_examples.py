"""The Python examples (examples/python/) run, and what they print holds."""
import importlib.util
import pathlib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]


def load(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / "python" / (name + ".py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_work_precision_example(tmp_path):
    out = tmp_path / "wp.png"
    curves = load("work_precision").main(str(out))
    assert out.stat().st_size > 0
    # Every method's error falls as it spends more evaluations, and RK4's
    # falls at its order: a halved step cuts it by about 16.
    for name, pts in curves.items():
        errs = [e for _, e in sorted(pts)]
        assert errs[0] > errs[-1], name
    rk4 = [e for _, e in sorted(curves["rk4"])]
    assert 8 < rk4[0] / rk4[1] < 32


def test_region_of_attraction_example(tmp_path):
    out = tmp_path / "roa.png"
    s, rows = load("region_of_attraction").main("200", str(out))
    assert out.stat().st_size > 0
    assert sum(n for _, _, n, *_ in rows) == 200
    # The bins' counts are sweep.json's.
    for (lo, hi, n, k, _, _), b in zip(rows, s.json["overall"]["bins"]):
        assert (n, k) == (b["samples"], b["successes"])
    assert np.sum(s.columns["checked"]) >= s.json["certification"]["checked"] > 0


def test_lyapunov_example(tmp_path):
    out = tmp_path / "ly.png"
    a, rates = load("lyapunov").main("helix", str(out))
    assert out.stat().st_size > 0
    # GTC on the helix converges: every function decays, at the rates
    # lyapunov.json fits.
    assert set(rates) == set(a.json["functions"]) and rates
    for name, rate in rates.items():
        assert rate > 0, name
        assert a.columns[name][-1] < a.columns[name][0], name
