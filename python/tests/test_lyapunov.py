"""qb.lyapunov gives what `quadbench lyapunov` writes."""
import json

import quadbench as qb


def without_wall(x):
    if isinstance(x, dict):
        return {k: without_wall(v) for k, v in x.items() if k != "wall_seconds"}
    if isinstance(x, list):
        return [without_wall(v) for v in x]
    return x


def test_lyapunov_equals_cli(cli, tmp_path):
    for scenario, kw, args in (("helix", {}, []),
                               ("attitude_hysteresis", {"set": {"simulation.output_step": 0.001}},
                                ["--set", "simulation.output_step=0.001"])):
        a = qb.lyapunov(scenario, **kw)
        out = tmp_path / scenario
        cli("lyapunov", "scenarios/%s.toml" % scenario, *args, "--out", out)
        assert a.csv == (out / "lyapunov.csv").read_text()
        assert without_wall(a.json) == without_wall(json.loads((out / "lyapunov.json").read_text()))
        assert a.status == "completed"
        assert set(a.columns) == set(a.json["columns"])


def test_lyapunov_bad_set_raises_scenario_error():
    try:
        qb.lyapunov("helix", set=["vehicle.mass=-1"])
    except qb.ScenarioError as e:
        assert e.key == "vehicle.mass"
    else:
        raise AssertionError("accepted")
