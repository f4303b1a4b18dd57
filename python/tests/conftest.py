"""Shared pieces of the Python tests (run by ctest as Python.pytest, from
the repository root, with PYTHONPATH=python and QUADBENCH_CLI set)."""
import _thread
import contextlib
import csv
import os
import pathlib
import subprocess
import threading
import time

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def build_binary(env_var, relative, presets=("dev-fast", "release")):
    """The executable `env_var` names, else build/<preset>/<relative> of the
    first preset built; the test is skipped when there is none."""
    env = os.environ.get(env_var)
    if env:
        return env
    for preset in presets:
        p = ROOT / "build" / preset / relative
        if p.exists():
            return str(p)
    pytest.skip(f"no {relative} executable (set {env_var})")


def cli_path():
    return build_binary("QUADBENCH_CLI", "src/quadbench")


@contextlib.contextmanager
def interrupted_after(seconds=0.5, within=0.2):
    """Ctrl-C for the body: KeyboardInterrupt is raised in the main thread
    `seconds` in (as the terminal's SIGINT is), and the body must let it out
    within `within` seconds of it; the body must outlast `seconds`."""
    fired = []

    def interrupt():
        time.sleep(seconds)
        fired.append(time.perf_counter())
        _thread.interrupt_main()

    timer = threading.Thread(target=interrupt)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            yield
        raised = time.perf_counter()
    finally:
        timer.join()
    assert raised - fired[0] < within, raised - fired[0]


@pytest.fixture(scope="session")
def cli():
    path = cli_path()

    def call(*args, check=True):
        return subprocess.run([path, *map(str, args)], cwd=ROOT, check=check, capture_output=True, text=True)

    return call


@pytest.fixture(autouse=True)
def at_root(monkeypatch):
    monkeypatch.chdir(ROOT)


def read_csv_columns(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = list(reader)
    return {name: np.array([float(r[i]) for r in rows]) for i, name in enumerate(header)}
