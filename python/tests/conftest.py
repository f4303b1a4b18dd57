"""Shared pieces of the Python tests (run by ctest as Python.pytest, from
the repository root, with PYTHONPATH=python and QUADBENCH_CLI set)."""
import csv
import os
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cli_path():
    env = os.environ.get("QUADBENCH_CLI")
    if env:
        return env
    for preset in ("dev-fast", "release"):
        p = ROOT / "build" / preset / "src" / "quadbench"
        if p.exists():
            return str(p)
    pytest.skip("no quadbench executable (set QUADBENCH_CLI)")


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
