"""quadbench from Python (docs/python.md).

A thin layer over the C++ core (``quadbench._core``): the same loader,
integrators, driver, summary.json and sweep runner as the ``quadbench``
command line, with its vocabulary; results are numpy arrays over the core's
buffers.  No physics lives here.

    >>> import quadbench as qb
    >>> r = qb.run("hybrid_flip", integrator="rk4", dt=1e-3)
    >>> r.status, r.t[-1], r.columns["pz"].min()
"""

import csv as _csv
import html as _html
import io as _io
import json as _json
import math as _math
import os as _os
from collections import namedtuple as _namedtuple

import numpy as _np

from . import _core
from ._errors import ScenarioError

__all__ = [
    "run", "lyapunov", "sweep", "compare", "integrators", "scenarios", "schema", "columns",
    "Run", "Lyapunov", "Sweep", "Compare", "Event", "ScenarioError", "LawState", "LawReference",
]

#: One event of a run, as summary.json's ``events``.
Event = _namedtuple("Event", ["name", "time", "kind", "direction"])

#: trajectory.csv's column names, in file order.
columns = tuple(name for name, _ in _core.columns())
#: The columns a run with [vehicle.rotors] adds (rotor1..4, rotor_cmd1..4).
rotor_columns = tuple(_core.rotor_columns())
#: The columns a run with motor lag (vehicle.rotors.time_constant > 0) adds
#: after those: the rotor speeds omega1..4 (rad/s).
motor_columns = tuple(_core.motor_columns())
_INTEGER_COLUMNS = frozenset(name for name, integer in _core.columns() if integer)
_INDEX = {name: i for i, name in enumerate(columns)}
# The flat state y = (p, v, r11..r33 row by row, Ω) of model/state.hpp.
_STATE_COLUMNS = ("px", "py", "pz", "vx", "vy", "vz",
                  "r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33",
                  "wx", "wy", "wz")
assert len(_STATE_COLUMNS) == _core.state_size


# ------------------------------------------------------------ TOML text --

def _toml_value(v):
    """A Python value in TOML syntax (what `--set key=VALUE` takes)."""
    if hasattr(v, "tolist"):  # numpy scalars and arrays
        v = v.tolist()
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if _math.isnan(v):
            return "nan"
        return repr(v)  # shortest round-trip; 'inf' / '-inf' are TOML too
    if isinstance(v, str):
        return _json.dumps(v, ensure_ascii=False)  # a valid TOML basic string
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} {v!r} as a TOML value")


def _toml_key(k):
    k = str(k)
    if k and all(c.isalnum() or c in "_-" for c in k):
        return k
    return _json.dumps(k, ensure_ascii=False)


def _toml_document(d):
    """A dict with a scenario file's structure as TOML text: scalars first,
    each sub-dict as a [table], one key per line (so that an error's line
    names one key)."""
    lines = []

    def table(prefix, body):
        subs = []
        for k, v in body.items():
            if isinstance(v, dict):
                subs.append((k, v))
            else:
                lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
        for k, v in subs:
            name = f"{prefix}.{_toml_key(k)}" if prefix else _toml_key(k)
            lines.append(f"[{name}]")
            table(name, v)

    table("", d)
    return "\n".join(lines) + "\n"


def _overrides(integrator=None, dt=None, rtol=None, atol=None, events=None, output_step=None,
               project=False, set=None):
    """The --set strings of the CLI's options (src/app/cli_common.cpp,
    SimulationOptions::overrides), in its order, then `set`."""
    o = []
    if integrator is not None:
        o.append("simulation.integrator=" + _toml_value(str(integrator)))
    if rtol is not None:
        o.append("simulation.rtol=" + _toml_value(float(rtol)))
    if atol is not None:
        o.append("simulation.atol=" + _toml_value(float(atol)))
    if dt is not None:
        o.append("simulation.dt=" + _toml_value(float(dt)))
    if events is not None:
        o.append("simulation.events=" + _toml_value(str(events)))
    if project:
        o.append("simulation.project=true")
    if output_step is not None:
        o.append("simulation.output_step=" + _toml_value(float(output_step)))
    if set is None:
        pass
    elif isinstance(set, str):
        o.append(set)
    elif isinstance(set, dict):
        o.extend(f"{k}={_toml_value(v)}" for k, v in set.items())
    else:
        o.extend(str(s) for s in set)
    return o


def _scenario_source(scenario):
    """(path, text, source_name) for the core: a path, a shipped scenario's
    name (./scenarios, then the source tree's, like the CLI) or a dict."""
    if isinstance(scenario, dict):
        return "", _toml_document(scenario), "<dict>"
    path = _core.resolve_scenario(_os.fspath(scenario))
    return path, None, path


def _with_toml(call, text):
    try:
        return call()
    except ScenarioError as e:
        e.toml = text
        raise


# ----------------------------------------------------------------- runs --

class Run:
    """One run: what ``quadbench run`` writes, in memory.

    ``t`` (N,), ``columns`` (name → (N,) array, every trajectory.csv column,
    the same doubles), ``state`` (N, 18: p, v, R row by row, Ω), ``R``
    (N, 3, 3), ``events`` (Event records), ``summary`` (summary.json as a
    dict), ``counters``, ``status`` ("completed", "failed", "interrupted")
    and ``reason``.  A failed run keeps its rows up to the failure.
    """

    def __init__(self, raw):
        data = raw["data"]  # (columns, N) over the core's buffer, no copy
        data.flags.writeable = False
        self._data = data
        self.name = raw["name"]
        self.integrator = raw["integrator"]
        #: With ``controller=fn``: how many times fn was called (else None).
        self.controller_calls = raw.get("controller_calls")
        self.status = raw["status"]
        self.reason = raw["reason"]
        self.summary = _json.loads(raw["summary"])
        self.counters = self.summary.get("counters", {})
        self.events = [Event(*e) for e in raw["events"]]
        self.columns = {}
        for name, i in _INDEX.items():
            col = data[i]
            self.columns[name] = col.astype(_np.int64) if name in _INTEGER_COLUMNS else col
        if raw.get("rotors"):  # [vehicle.rotors]: after the others, as in trajectory.csv
            for k, name in enumerate(rotor_columns):
                self.columns[name] = data[len(columns) + k]
            if raw.get("motors"):  # motor lag: the rotor speeds after those
                for k, name in enumerate(motor_columns):
                    self.columns[name] = data[len(columns) + len(rotor_columns) + k]
        self._state = None

    @property
    def t(self):
        return self.columns["t"]

    @property
    def completed(self):
        return self.status == "completed"

    def __len__(self):
        return self._data.shape[1]

    @property
    def R(self):
        """(N, 3, 3) rotation matrices, a view of the r11..r33 columns."""
        d = self._data
        i = _INDEX["r11"]
        return _np.lib.stride_tricks.as_strided(
            d[i], shape=(d.shape[1], 3, 3),
            strides=(d.strides[1], 3 * d.strides[0], d.strides[0]), writeable=False)

    @property
    def state(self):
        """(N, 18) flat states in the core's packing (model/state.hpp)."""
        if self._state is None:
            self._state = _np.stack([self.columns[c] for c in _STATE_COLUMNS], axis=1)
            self._state.flags.writeable = False
        return self._state

    def to_pandas(self):
        """The trajectory as a pandas DataFrame (pandas is optional)."""
        import pandas as pd
        return pd.DataFrame(self.columns, columns=list(self.columns))

    def __repr__(self):
        end = f"t = {self.t[-1]:g} s" if len(self) else "no rows"
        text = (f"<quadbench.Run {self.name} / {self.integrator}: {self.status} at {end}, "
                f"{len(self)} rows, {len(self.events)} events, "
                f"{self.counters.get('steps', 0)} steps, {self.counters.get('field_evals_total', 0)} field evaluations>")
        return text

    def _repr_html_(self):
        e = _html.escape
        rows = "".join(f"<tr><td>{e(ev.name)}</td><td>{ev.time:.10g}</td><td>{e(ev.kind)}</td>"
                       f"<td>{ev.direction}</td></tr>" for ev in self.events)
        reason = f"<br>reason: {e(self.reason)}" if self.reason else ""
        return (f"<div><b>{e(self.name)}</b> / {e(self.integrator)}: <b>{e(self.status)}</b>, "
                f"{len(self)} rows to t = {self.t[-1] if len(self) else float('nan'):g} s, "
                f"{self.counters.get('steps', 0)} steps, {self.counters.get('field_evals_total', 0)} "
                f"field evaluations, {self.summary.get('wall_seconds', float('nan')):.3g} s wall{reason}"
                f"<table><tr><th>event</th><th>t</th><th>kind</th><th>direction</th></tr>{rows}</table></div>")


# ------------------------------------------------------ a law in Python --

class _Fields:
    """A few named numpy arrays or numbers (what ``repr`` shows)."""
    __slots__ = ()

    def __repr__(self):
        parts = ", ".join(f"{n}={getattr(self, n, None)!r}" for n in self.__slots__)
        return f"{type(self).__name__}({parts})"


class LawState(_Fields):
    """The measured state handed to a Python law (``ControllerInput::x``):
    ``p``, ``v`` (3,) world frame, ``R`` (3, 3) body → world, ``w`` (3,)
    body frame.  Read-only arrays, overwritten at every call (copy what you
    keep)."""
    __slots__ = ("p", "v", "R", "w")

    def __init__(self):
        self.p, self.v, self.w = _np.zeros(3), _np.zeros(3), _np.zeros(3)
        self.R = _np.zeros((3, 3))


class _Position(_Fields):
    __slots__ = ("x", "heading")


class _Attitude(_Fields):
    __slots__ = ("R", "q", "omega", "omega_dot")


class _Vehicle(_Fields):
    __slots__ = ("mass", "gravity", "inertia")


class _Params(_Fields):
    __slots__ = ("kx", "kv", "kR", "kOmega", "kq")


class _Applied(_Fields):
    __slots__ = ("follows_command", "value")


class LawReference(_Fields):
    """What a Python law is given besides the state: ``ControllerInput``'s
    other members, with their C++ names.

    ``position.x`` (5, 3): xd and its derivatives, ``position.x[k]`` the
    k-th (k = 0..4); ``position.heading`` (5,): ψd and its derivatives;
    ``attitude``: the scenario's Euler-angle attitude reference, ``R``
    (3, 3), ``q`` (w, x, y, z), ``omega`` Ωd, ``omega_dot`` Ω̇d;
    ``vehicle``: ``mass``, ``gravity``, ``inertia`` (3, 3), the vehicle the
    controller believes in ([controller.nominal] or the plant's);
    ``params``: the scenario's gains ``kx``, ``kv`` (3,), ``kR``,
    ``kOmega``, ``kq``; ``applied``: the thrust mode, ``follows_command``
    (False inside the cut-off or at a thrust limit) and ``value`` (the
    thrust the plant then gets).  Arrays are read-only and overwritten at
    every call."""
    __slots__ = ("position", "attitude", "vehicle", "params", "applied")

    def __init__(self):
        self.position = _Position()
        self.position.x = _np.zeros((5, 3))
        self.position.heading = _np.zeros(5)
        self.attitude = _Attitude()
        self.attitude.R = _np.zeros((3, 3))
        self.attitude.q = _np.zeros(4)
        self.attitude.omega = _np.zeros(3)
        self.attitude.omega_dot = _np.zeros(3)
        self.vehicle = _Vehicle()
        self.params = _Params()
        self.applied = _Applied()


def _law(controller):
    """The callable behind ``controller=``: fn itself, or an object's
    ``compute`` method (the C++ Controller's name)."""
    if controller is None:
        return None
    if isinstance(controller, type):
        raise TypeError(f"controller: pass an instance of {controller.__name__}, not the class")
    compute = getattr(controller, "compute", None)
    if callable(compute):
        return compute
    if callable(controller):
        return controller
    raise TypeError(f"controller: expected a callable fn(t, state, reference) or an object with a "
                    f"compute(t, state, reference) method, got {type(controller).__name__}")


def run(scenario, *, integrator=None, dt=None, rtol=None, atol=None, events=None, set=None,
        output_step=None, project=False, controller=None):
    """Runs a scenario as ``quadbench run`` does and returns a :class:`Run`.

    ``scenario``: a path, a shipped scenario's name ("hybrid_flip") or a
    dict with the TOML file's structure.  The options are the CLI's
    (``--integrator``, ``--dt``, ``--rtol``, ``--atol``, ``--events``,
    ``--project``, ``--set``; ``None``: the scenario's own value);
    ``output_step`` sets ``simulation.output_step``.  ``set``: a dict
    ``{"dotted.key": value}`` or a list of ``--set`` strings
    (``'vehicle.mass=0.6'``).  Bad input raises :class:`ScenarioError`;
    a failed run is returned with ``status == "failed"``.  The GIL is
    released while integrating; Ctrl-C raises KeyboardInterrupt.

    ``controller``: a law of your own in place of the scenario's
    ``controller.type``, ``fn(t, state, reference)`` or an object with
    that ``compute`` method, returning ``(f, M)``, ``(f, M, Rd)`` or a dict
    with keys ``f``, ``M`` and optionally ``Rd``, ``eR``, ``eOmega``
    (``state``: :class:`LawState`, ``reference``: :class:`LawReference`;
    docs/python.md "A law of your own").  An exception raised by it stops
    the run and is re-raised here; a non-finite f, M or Rd makes the run
    fail with that as its reason.
    """
    path, text, source = _scenario_source(scenario)
    o = _overrides(integrator, dt, rtol, atol, events, output_step, project, set)
    law = _law(controller)
    if law is None:
        return Run(_with_toml(lambda: _core.run(path, text, source, o), text))
    state, reference = LawState(), LawReference()
    return Run(_with_toml(lambda: _core.run(path, text, source, o, law, state, reference), text))


class Lyapunov:
    """A Lyapunov analysis: what ``quadbench lyapunov`` writes.

    ``columns``: lyapunov.csv's columns (``t``, each V and its V̇) as numpy
    arrays; ``json``: lyapunov.json as a dict (decay rates per event interval,
    bounds, the hysteresis balance); ``csv``: lyapunov.csv's text, byte for
    byte; ``status`` and ``reason`` of the run analysed.
    """

    def __init__(self, csv_text, json_text, status, reason):
        self.csv = csv_text
        self.json = _json.loads(json_text)
        self.status = status
        self.reason = reason
        reader = _csv.reader(_io.StringIO(csv_text))
        header = next(reader)
        rows = list(reader)
        self.columns = {name: _np.array([float(r[i]) for r in rows]) for i, name in enumerate(header)}

    def __repr__(self):
        names = [c for c in self.columns if c != "t" and not c.startswith("Vdot")]
        return f"<quadbench.Lyapunov {self.status}: {len(self.columns.get('t', []))} rows, {', '.join(names)}>"


def lyapunov(scenario, *, integrator=None, dt=None, rtol=None, atol=None, events=None, set=None,
             output_step=None, project=False):
    """Runs a scenario and its Lyapunov analysis as ``quadbench lyapunov``
    does, with :func:`run`'s arguments, and returns a :class:`Lyapunov`."""
    path, text, source = _scenario_source(scenario)
    o = _overrides(integrator, dt, rtol, atol, events, output_step, project, set)
    return Lyapunov(*_with_toml(lambda: _core.lyapunov(path, text, source, o), text))


# --------------------------------------------------------------- sweeps --

class Sweep:
    """A sweep's outcome: what sweep.csv and sweep.json hold.

    ``columns``: sweep.csv's columns as numpy arrays (numbers as float64,
    integers as int64, the rest as str arrays); ``json``: sweep.json as a
    dict; ``csv``: sweep.csv's text, byte for byte; ``to_pandas()``.
    """

    def __init__(self, csv_text, json_text):
        self.csv = csv_text
        self.json = _json.loads(json_text)
        reader = _csv.reader(_io.StringIO(csv_text))
        header = next(reader)
        rows = list(reader)
        self.columns = {}
        for i, name in enumerate(header):
            self.columns[name] = _column_array([r[i] for r in rows])

    def __len__(self):
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def to_pandas(self):
        import pandas as pd
        return pd.DataFrame(self.columns)

    def __repr__(self):
        name = self.json.get("sweep", "?")
        ok = int(_np.sum(self.columns["success"].astype(bool))) if "success" in self.columns else "?"
        return f"<quadbench.Sweep {name}: {len(self)} samples, {ok} successful>"


def _column_array(values):
    for kind in (int, float):
        try:
            return _np.array([kind(v) for v in values], dtype=_np.int64 if kind is int else _np.float64)
        except ValueError:
            pass
    return _np.array(values, dtype=str)


def sweep(file, *, samples=None, seed=None, threads=None, certify=True, progress=None):
    """Runs a sweep file as ``quadbench sweep`` does (same samples, draws,
    thread pool and certification; the rows do not depend on ``threads``)
    and returns a :class:`Sweep`.  ``progress(done, total)`` is called as
    samples finish.  Nothing is written."""
    threads = _core.default_threads() if threads is None else int(threads)
    return Sweep(*_core.sweep(_os.fspath(file), samples, seed, threads, bool(certify), progress))


# -------------------------------------------------------------- compare --

def _csv_columns(text):
    """A CSV's columns as numpy arrays: int64 where every cell is an
    integer, float64 where every cell is a number or empty (empty: NaN),
    str otherwise (and for a column with no value at all)."""
    reader = _csv.reader(_io.StringIO(text))
    header = next(reader)
    rows = list(reader)
    out = {}
    for i, name in enumerate(header):
        values = [r[i] for r in rows]
        out[name] = _parse_cells(values)
    return out


def _parse_cells(values):
    if values and all(v == "" for v in values):
        return _np.array(values, dtype=str)
    if all(v != "" for v in values):
        try:
            return _np.array([int(v) for v in values], dtype=_np.int64)
        except ValueError:
            pass
    try:
        return _np.array([float(v) if v != "" else _math.nan for v in values], dtype=_np.float64)
    except ValueError:
        return _np.array(values, dtype=str)


class Compare:
    """A comparison: what ``quadbench compare`` writes.

    ``columns``: compare.csv's columns as numpy arrays (one row per run;
    numbers float64 with NaN for an empty cell, counters int64, names and
    status str); ``rows``: the same as a list of dicts; ``timeseries``:
    timeseries.csv's columns; ``json``: compare.json as a dict (reference,
    uncertainty, fitted orders); ``csv`` and ``timeseries_csv``: the files'
    text, byte for byte apart from the wall times; ``reference_available``
    and ``reason`` (why there is no reference); ``to_pandas()``,
    ``timeseries_to_pandas()``.
    """

    def __init__(self, csv_text, timeseries_text, json_text, interrupted, reference_available, reason):
        self.csv = csv_text
        self.timeseries_csv = timeseries_text
        self.json = _json.loads(json_text)
        self.interrupted = interrupted
        self.reference_available = reference_available
        self.reason = reason
        self.columns = _csv_columns(csv_text)
        self.timeseries = _csv_columns(timeseries_text)

    def __len__(self):
        return len(next(iter(self.columns.values()))) if self.columns else 0

    @property
    def rows(self):
        names = list(self.columns)
        return [{n: self.columns[n][i].item() for n in names} for i in range(len(self))]

    def to_pandas(self):
        import pandas as pd
        return pd.DataFrame(self.columns)

    def timeseries_to_pandas(self):
        import pandas as pd
        return pd.DataFrame(self.timeseries)

    def __repr__(self):
        ref = "reference available" if self.reference_available else f"no reference ({self.reason})"
        return f"<quadbench.Compare {self.json.get('scenario', '?')}: {len(self)} runs, {ref}>"


def compare(scenario, *, integrators=None, dt=None, tol=None, events="located", repeat=1, set=None,
            progress=None):
    """Runs ``quadbench compare`` in memory and returns a :class:`Compare`.

    ``scenario``: as :func:`run`'s; ``integrators``: names (a list or a
    comma-separated string; None: every integrator); ``dt``: the
    fixed-step methods' steps, ``tol``: the adaptive methods' tolerances
    (rtol = atol), lists (None: the CLI's defaults); ``events``:
    "located", "naive" or "both"; ``repeat``: runs per setting (wall time
    is their median); ``set``: as :func:`run`'s.  ``progress(done, total,
    what)`` is called as runs finish.  Nothing is written.
    """
    path, text, source = _scenario_source(scenario)
    o = _overrides(set=set)
    if isinstance(integrators, str):
        integrators = [s for s in integrators.split(",") if s]
    names = [str(n) for n in integrators] if integrators is not None else []
    dts = None if dt is None else [float(v) for v in _np.atleast_1d(dt)]
    tols = None if tol is None else [float(v) for v in _np.atleast_1d(tol)]
    return Compare(*_with_toml(lambda: _core.compare(path, text, source, o, names, dts, tols, str(events),
                                                     int(repeat), progress), text))


# -------------------------------------------------------------- catalog --

def _list():
    return _json.loads(_core.list_json())


def integrators():
    """The integrators as ``quadbench list --json`` prints them."""
    return _list()["integrators"]


def scenarios():
    """The shipped scenarios as ``quadbench list --json`` prints them."""
    return _list()["scenarios"]


def schema(markdown=False):
    """Every scenario key (name, type, need, range, choices, unit, doc) from
    the core's schema table; ``markdown=True``: scenarios/SCHEMA.md's text."""
    return _core.schema_markdown() if markdown else _core.schema_keys()
