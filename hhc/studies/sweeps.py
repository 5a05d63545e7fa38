"""Parameter sweeps: a grid over scenario fields, run serially, on local processes or on dask.

A sweep is the cartesian product of a ``grid`` (scenario key -> list of values) applied to a
base scenario (default :func:`hhc.studies.scenario.default_study`) with
:meth:`~hhc.studies.scenario.Scenario.with_values`, so every value is validated by the scenario
schema before anything runs.  Keys are dotted scenario keys (``flight.mu``,
``controller.alpha``, ``actuators.servoflap.limit_deg``, ``disturbance.hub.amplitude_g``) or the
short names of :data:`ALIASES` (``mu``, ``flap_span``, ``actuators``, ``controller``, ...).
Values from the command line are read as TOML literals (``0.2``, ``[0.6, 0.8]``, ``true``),
anything else as a string; ``flap_span`` also takes ``"r1-r2"``.

Every case is one :func:`hhc.studies.run.run_scenario` and gives one flat row; :func:`run_case`
is a pure top-level (picklable) function, so the same cases run identically in this process, on
local worker processes or on a ``dask.distributed`` cluster.  What the cases share is built
once: cases with the same rotor, flight condition, flaps, inflow, actuator settings and steps
per revolution go to one worker as one chunk, so it builds their rotor structure and
discretized plants once (:func:`hhc.studies.scenario.plant_of` caches them, and cuts every
actuator set out of the plant with both).  A worker is prepared once, before its first case
(the modules the cases' controllers import, e.g. python-control for the LQG, and the rotor
structures).  Local workers are forked from this process after it has prepared itself
(Linux), and kept for the next sweep with the same number of workers (:func:`shutdown_workers`
releases them); on dask a worker plugin prepares every worker, also one that joins or is
restarted later.  A dask address is checked before connecting; a cluster without a live worker
fails the sweep after ``dask_timeout`` seconds instead of waiting forever, while a worker lost
mid-sweep only has its cases rerun elsewhere.

Row columns: ``case`` (index), the swept keys (as given; flap spans as ``"r1-r2"`` labels),
``actuators``, ``controller``, ``vibration_reduction_percent``, ``baseline_vibration_g``,
``final_vibration_g``, ``converged_rev``, ``limit_violations`` (revolutions over a limit, all
groups), ``peak_<group>_deg``, ``steady_peak_<group>_deg``, ``limit_<group>_deg``,
``predicted_spectral_radius`` (the exact loop's, on the simulated plant), ``plant`` and
``design_model`` (the models simulated and designed on), ``capacity_g`` (with
``capacity=True``) and ``error`` (``None``, or the message of a case that failed to run, e.g.
an LQG design that is impossible).
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import os
import re
import sys
import time
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hhc import defaults
from hhc._archive import Archived
from hhc._limits import check_memory
from hhc.errors import HHCError, InputError, RunError, ScenarioError

from .scenario import Scenario, default_study

__all__ = [
    "ALIASES",
    "DASK_SCHEMES",
    "SweepResult",
    "cases",
    "parse_value",
    "run_case",
    "shutdown_workers",
    "sweep",
]

#: short names of scenario keys
ALIASES = {
    "rotor": "rotor.name",
    "flap_span": "rotor.flaps",
    "inflow": "rotor.inflow",
    "mu": "flight.mu",
    "alpha_d_deg": "flight.alpha_d_deg",
    "ct_sigma": "flight.ct_sigma",
    "actuators": "actuators.use",
    "actuator": "actuators.use",
    "servoflap_limit_deg": "actuators.servoflap.limit_deg",
    "root_pitch_limit_deg": "actuators.swashplate.limit_deg",
    "controller": "controller.name",
    "alpha": "controller.alpha",
    "settle_revs": "controller.settle_revs",
    "update_every": "controller.update_every",
    "wz": "controller.wz",
    "wu": "controller.wu",
    "wdu": "controller.wdu",
    "q_vib": "controller.q_vib",
    "r_u": "controller.r_u",
    "revolutions": "simulation.revolutions",
    "steps_per_rev": "simulation.steps_per_rev",
}


def _span_label(span) -> str:
    from hhc.analysis.thrust import span_label

    return span_label(span)


def parse_value(name: str, value):
    """A sweep value as the scenario expects it (command-line strings read as TOML literals).

    Parameters
    ----------
    name : str
        The swept key or alias.
    value : object
        The value (a string from the command line, or a Python value).

    Returns
    -------
    object
        The value to set (a flap span becomes ``[[r1, r2]]``).
    """
    key = ALIASES.get(name, name)
    if isinstance(value, str):
        try:
            value = tomllib.loads(f"v = {value}")["v"]
        except tomllib.TOMLDecodeError:
            pass  # a plain string (a rotor or controller name, a span label)
    if key == "rotor.flaps":
        if isinstance(value, str):
            parts = value.replace(":", "-").split("-")
            try:
                r1, r2 = (float(p) for p in parts)
            except ValueError:
                raise ScenarioError(
                    f"sweep {name} = {value!r}: give a span r1-r2 such as 0.6-0.8"
                ) from None
            value = [[r1, r2]]
        elif (
            isinstance(value, list | tuple)
            and len(value) == 2
            and all(isinstance(x, int | float) for x in value)
        ):
            value = [list(value)]
    return value


def _echo(name: str, value):
    """The row cell of a swept value (flap spans as labels)."""
    if ALIASES.get(name, name) == "rotor.flaps" and isinstance(value, list) and len(value) == 1:
        return _span_label(tuple(value[0]))
    if isinstance(value, list):
        return json.dumps(value)
    return value


def cases(
    base: Scenario | None, grid: Mapping[str, Iterable]
) -> tuple[list[tuple[Scenario, dict]], dict]:
    """The cartesian product of ``grid`` over ``base``, every case validated.

    Parameters
    ----------
    base : Scenario, optional
        Base scenario (default :func:`default_study`).
    grid : mapping
        Swept key -> list of values (first key varies slowest).

    Returns
    -------
    cases : list of (Scenario, dict)
        Each case's scenario and its row cells of the swept keys.
    grid : dict
        The validated grid (key -> values).
    """
    base = default_study() if base is None else base
    if not isinstance(base, Scenario):
        raise ScenarioError(f"sweep needs a Scenario as base; got {type(base).__name__}")
    if not isinstance(grid, Mapping) or not grid:
        raise ScenarioError("give at least one swept parameter, e.g. grid={'mu': [0.0, 0.2]}")
    g: dict[str, list] = {}
    for k, vals in grid.items():
        if not isinstance(k, str) or not k:
            raise ScenarioError(f"sweep keys are scenario keys (strings); got {k!r}")
        if isinstance(vals, str) or not isinstance(vals, Iterable):
            raise ScenarioError(f"grid[{k!r}] must be a list of values; got {vals!r}")
        vals = [parse_value(k, v) for v in vals]
        if not vals:
            raise ScenarioError(f"grid[{k!r}] is empty; give at least one value")
        if len(set(map(repr, vals))) != len(vals):
            raise ScenarioError(f"grid[{k!r}] has duplicate values {vals}")
        g[k] = vals
    n_cases = math.prod(len(v) for v in g.values())
    check_memory(  # a validated scenario and its row: some 50 kB per case
        5e4 * n_cases,
        f"a sweep of {n_cases} cases",
        "sweep fewer values (or split the sweep)",
    )
    out = []
    for i, combo in enumerate(itertools.product(*g.values())):
        values = {ALIASES.get(k, k): v for k, v in zip(g, combo, strict=True)}
        label = ", ".join(f"{k} = {_echo(k, v)}" for k, v in zip(g, combo, strict=True))
        try:
            sc = base.with_values(values, source=f"sweep case {i} ({label})")
        except ScenarioError as exc:
            raise ScenarioError(f"sweep: {exc}") from exc
        out.append((sc, {k: _echo(k, v) for k, v in zip(g, combo, strict=True)}))
    return out, g


def _metrics(summary: dict) -> dict:
    row: dict[str, Any] = {
        "vibration_reduction_percent": summary["vibration_reduction_percent"],
        "baseline_vibration_g": summary["baseline_vibration_g"],
        "final_vibration_g": summary["final_vibration_g"],
        "converged_rev": summary["converged_rev"],
        "limit_violations": int(sum(summary["limit_violations"].values())),
    }
    for g, lim in summary["limit_deg"].items():
        row[f"peak_{g}_deg"] = summary["peak_deflection_deg"][g]
        row[f"steady_peak_{g}_deg"] = summary["steady_peak_deg"][g]
        row[f"limit_{g}_deg"] = lim
    row["predicted_spectral_radius"] = summary["predicted_spectral_radius"]
    row["plant"], row["design_model"] = summary["plant"], summary["design_model"]
    return row


_METRICS_KEYS = (
    "vibration_reduction_percent",
    "baseline_vibration_g",
    "final_vibration_g",
    "converged_rev",
    "limit_violations",
    "predicted_spectral_radius",
)


def run_case(scenario: Scenario, cells: Mapping, case: int, capacity: bool = False) -> dict:
    """Run one sweep case and return its flat row.

    Parameters
    ----------
    scenario : Scenario
        The case.
    cells : mapping
        Its row cells of the swept keys.
    case : int
        Its index.
    capacity : bool
        Also compute the disturbance capacity of its actuator set (``capacity_g``).

    Returns
    -------
    dict
        The row; a case that fails to run (an :class:`~hhc.errors.HHCError`, e.g. an
        impossible LQG design) has ``error`` set and ``None`` results.
    """
    from .run import jsonable, run_scenario
    from .scenario import plant_of

    row: dict[str, Any] = {"case": case, **dict(cells)}
    row["actuators"], row["controller"] = scenario.actuators, scenario.controller.name
    try:
        res = run_scenario(scenario, details=False)
        row.update(_metrics(res.summary))
        if capacity:
            from hhc.analysis.capacity import disturbance_capacity

            if scenario.hub is None:
                raise ScenarioError(f"{scenario.source}: capacity needs a hub disturbance")
            row["capacity_g"] = disturbance_capacity(plant_of(scenario)[1], scenario.hub).g
    except HHCError as exc:
        row.update(dict.fromkeys(_METRICS_KEYS))
        row["error"] = f"{type(exc).__name__}: {exc}"
        return jsonable(row)
    row["error"] = None
    return jsonable(row)


# ----------------------------------------------------------------------------------------------
# result
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepResult(Archived):
    """Rows of a sweep (one per case, in case order) and how they were computed.

    Parameters
    ----------
    base : dict
        The base scenario as TOML tables (:meth:`Scenario.to_dict`).
    grid : dict
        The validated grid: swept key -> list of values (flap spans as ``"r1-r2"`` labels).
    rows : tuple of dict
        One flat row per case (columns in the module docstring).
    backend : str
        ``'serial'``, ``'processes'`` or ``'dask'``.
    workers : int or None
        Processes used (``None`` on dask).
    elapsed_s : float
        Wall time of the sweep [s].

    Raises
    ------
    ScenarioError
        If ``backend`` is unknown.
    """

    base: dict
    grid: dict
    rows: tuple[dict, ...]
    backend: str
    workers: int | None
    elapsed_s: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "rows", tuple(self.rows))
        if self.backend not in ("serial", "processes", "dask"):
            raise ScenarioError(f"backend {self.backend!r} unknown")

    @property
    def failures(self) -> list[dict]:
        """The rows of the cases that failed (``error`` set)."""
        return [r for r in self.rows if r.get("error")]

    @property
    def columns(self) -> list[str]:
        """All columns, in first-seen order (rows of different actuators differ)."""
        cols: dict[str, None] = {}
        for r in self.rows:
            cols.update(dict.fromkeys(r))
        return list(cols)

    def column(self, name: str) -> list:
        """One column over all rows (``None`` where a row lacks it).

        Parameters
        ----------
        name : str
            Column name, one of :attr:`columns`.

        Returns
        -------
        list

        Raises
        ------
        ScenarioError
            If no row has the column.
        """
        if name not in self.columns:
            raise ScenarioError(f"no column {name!r}; columns: {', '.join(self.columns)}")
        return [r.get(name) for r in self.rows]

    def to_pandas(self):
        """The rows as a ``pandas.DataFrame`` with :attr:`columns` (needs pandas).

        Returns
        -------
        pandas.DataFrame
        """
        from hhc.core.results import require_pandas

        return require_pandas().DataFrame(list(self.rows), columns=self.columns)

    def _tree(self) -> dict:
        return self.as_dict()

    @classmethod
    def from_dict(cls, d: Mapping) -> SweepResult:
        """A sweep from :meth:`to_dict` (or the JSON of ``hhc sweep --json``).

        Parameters
        ----------
        d : mapping
            The content.

        Returns
        -------
        SweepResult
        """
        return cls(
            base=dict(d["base"]),
            grid=dict(d["grid"]),
            rows=tuple(dict(r) for r in d["rows"]),
            backend=d.get("backend", "serial"),
            workers=d.get("workers"),
            elapsed_s=float(d.get("elapsed_s", 0.0)),
        )

    def as_dict(self) -> dict:
        """The sweep as plain JSON types: base scenario, grid, columns, rows, backend, workers
        and wall time (:meth:`to_json` writes it)."""
        return {
            "base": self.base,
            "grid": self.grid,
            "columns": self.columns,
            "rows": [dict(r) for r in self.rows],
            "backend": self.backend,
            "workers": self.workers,
            "elapsed_s": self.elapsed_s,
        }

    def to_json(self, path) -> Path:
        """Write :meth:`as_dict` as JSON; returns the path.

        Parameters
        ----------
        path : str or pathlib.Path
            Output file (its folder is created).

        Returns
        -------
        pathlib.Path
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.as_dict(), indent=2, allow_nan=False) + "\n")
        return path

    def to_csv(self, path) -> Path:
        """Write the rows as CSV (one column per :attr:`columns`, empty for missing/None).

        Parameters
        ----------
        path : str or pathlib.Path
            Output file (its folder is created).

        Returns
        -------
        pathlib.Path
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        cols = self.columns
        with path.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=cols, restval="")
            w.writeheader()
            for r in self.rows:
                w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in cols})
        return path

    def table(self) -> str:
        """Readable table of the swept parameters and the main results."""
        names = [g for g in self.grid if g not in ("actuators", "controller")]
        head = [
            *names,
            "actuators",
            "controller",
            "reduction %",
            "peak/limit [deg]",
            "conv",
            "viol",
        ]
        if any(r.get("capacity_g") is not None for r in self.rows):
            head.append("capacity [g]")
        lines = []
        for r in self.rows:
            peaks = []
            for c in r:
                if c.startswith("peak_") and c.endswith("_deg") and r[c] is not None:
                    g = c[5:-4]
                    peaks.append(f"{r[c]:.2f}/{r.get(f'limit_{g}_deg'):g}")
            red = r.get("vibration_reduction_percent")
            cells = [str(r.get(n)) for n in names] + [
                r["actuators"],
                r["controller"],
                "error" if red is None else f"{red:.1f}",
                ", ".join(peaks) or "-",
                "-" if r.get("converged_rev") is None else str(r["converged_rev"]),
                "-" if r.get("limit_violations") is None else str(r["limit_violations"]),
            ]
            if len(head) > len(cells):
                a = r.get("capacity_g")
                cells.append("-" if a is None else f"{a:.4f}")
            lines.append(cells)
        widths = [max(len(h), *(len(c[i]) for c in lines)) for i, h in enumerate(head)]
        out = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True))]
        out += [
            "  ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) for cells in lines
        ]
        errors = [r for r in self.rows if r.get("error")]
        out += [f"case {r['case']}: {r['error']}" for r in errors]
        return "\n".join(out)


# ----------------------------------------------------------------------------------------------
# execution
# ----------------------------------------------------------------------------------------------
#: modules every case imports (a worker imports them once, before its first case)
_CASE_MODULES = (
    "hhc.studies.run",
    "hhc.core.simulation",
    "hhc.core.periodic",
    "hhc.core.steady",
    "hhc.core.bladeframe",
    "hhc.analysis.loop",
    "hhc.analysis.robustness",
    "hhc.controllers.registry",
    "hhc.controllers.limiters",
)


class _Progress:
    """A text progress bar on stderr (``\\r``-updated on a terminal, one line per case
    otherwise)."""

    def __init__(self, total: int, enabled: bool, label: str, stream=None) -> None:
        self.total, self.enabled, self.label = total, enabled, label
        self.stream = sys.stderr if stream is None else stream
        self.done = 0
        self.t0 = time.perf_counter()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        if enabled:
            self._draw()

    def _draw(self) -> None:
        width = 30
        n = int(round(width * self.done / max(self.total, 1)))
        bar = "#" * n + "." * (width - n)
        msg = (
            f"hhc sweep [{bar}] {self.done}/{self.total} cases ({self.label}) "
            f"{time.perf_counter() - self.t0:.1f} s"
        )
        end = "" if self.tty and self.done < self.total else "\n"
        self.stream.write(("\r" if self.tty else "") + msg + end)
        self.stream.flush()

    def step(self) -> None:
        self.done += 1
        if self.enabled:
            self._draw()


def _check_workers(workers) -> int:
    if workers is None:
        return max(1, os.cpu_count() or 1)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ScenarioError(f"workers = {workers!r} must be a positive integer")
    return workers


def _check_timeout(timeout) -> float:
    ok = isinstance(timeout, int | float) and not isinstance(timeout, bool)
    if not ok or not math.isfinite(timeout) or timeout <= 0:
        raise InputError(
            f"dask_timeout (--dask-timeout) = {timeout!r} must be a number of seconds > 0 "
            f"(default {defaults.DASK_TIMEOUT_S:g})"
        )
    return float(timeout)


#: schemes of a dask scheduler address (``inproc://`` is an in-process scheduler's)
DASK_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx", "inproc")
_HOST = re.compile(r"^(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9]([A-Za-z0-9.-]*[A-Za-z0-9])?)$")


def _dask_address(address) -> str:
    """The scheduler address checked (``host:port`` or ``scheme://host:port``), with its scheme.

    Checked before anything connects, so that a typo is a one-line input error rather than a
    connection attempt that times out.
    """
    forms = (
        "give host:port or scheme://host:port (scheme "
        f"{', '.join(DASK_SCHEMES[:-1])}; port 1-65535), e.g. tcp://127.0.0.1:8786"
    )
    if not isinstance(address, str) or not address.strip():
        raise InputError(f"dask address (--dask / dask_address) {address!r}: {forms}")
    addr = address.strip()
    scheme, sep, rest = addr.partition("://")
    if not sep:
        scheme, rest = "tcp", addr
    if scheme not in DASK_SCHEMES:
        raise InputError(
            f"dask address {address!r}: unknown scheme {scheme!r}; allowed: "
            f"{', '.join(DASK_SCHEMES)}"
        )
    if scheme == "inproc":  # inproc://<ip>/<pid>/<n>, as a LocalCluster(processes=False) gives
        if not rest:
            raise InputError(f"dask address {address!r}: an inproc address names the scheduler")
        return addr
    host, colon, port = rest.rpartition(":")
    if not colon or not host:
        raise InputError(f"dask address {address!r}: no port; {forms}")
    if not _HOST.match(host):
        raise InputError(f"dask address {address!r}: {host!r} is not a host name or IP; {forms}")
    if not port.isdigit() or not 1 <= int(port) <= 65535:
        raise InputError(
            f"dask address {address!r}: port {port!r} is outside the allowed range 1-65535"
        )
    return f"{scheme}://{host}:{int(port)}"


@dataclass(frozen=True)
class _WarmUp:
    """What a worker prepares once, before its first case: the modules the cases import
    (the controllers' builders and their heavy dependencies, e.g. python-control for the LQG)
    and the rotor structures (blade modes and integrals)."""

    modules: tuple[str, ...]
    rotors: tuple


def _warm_spec(case_list, capacity: bool) -> _WarmUp:
    from hhc.controllers.registry import entry as controller_entry

    from .scenario import _rotor_key

    modules = list(_CASE_MODULES)
    rotors = []
    for sc, _ in case_list:
        entry = controller_entry(sc.controller.name, sc.source)  # validated with the scenario
        for m in (entry.module, *entry.imports):
            if m and m not in modules:
                modules.append(m)
        try:
            key = _rotor_key(sc.rotor)
        except OSError:
            continue  # a rotor file gone since validation: its cases report it
        if key not in rotors:
            rotors.append(key)
    if capacity:
        modules.append("hhc.analysis.capacity")
    return _WarmUp(tuple(modules), tuple(rotors))


def _warm_up(spec: _WarmUp) -> None:
    """Import the modules and build the rotor structures of ``spec`` (once per process).

    A worker calls it before its first case; a failure here (a missing optional dependency,
    a bad rotor file) is left for the case that needs it to report.
    """
    import importlib

    from .scenario import _structure

    for m in spec.modules:
        try:
            importlib.import_module(m)
        except ImportError:
            pass
    for key in spec.rotors:
        try:
            _structure(key)
        except HHCError:
            pass


def _share_key(scenario: Scenario) -> tuple:
    """Cases with equal keys share the rotor structure and the discretized plants (every
    actuator set is cut out of the plant with both), so one worker runs them one after the
    other and builds those once."""
    sc = scenario
    return (
        sc.rotor,
        sc.flight,
        sc.flaps,
        sc.inflow,
        sc.swashplate,
        sc.servoflap,
        sc.steps_per_rev,
        sc.simulated_model,
        sc.design_model,
    )


def _chunks(case_list, capacity: bool, parts: int) -> list[list[tuple]]:
    """The tasks ``(scenario, cells, case, capacity)`` grouped by :func:`_share_key`, each
    group split into chunks of at most ``ceil(cases / parts)`` (so that ``parts`` workers stay
    busy), longest chunks first."""
    groups: dict[tuple, list[tuple]] = {}
    for i, (sc, cells) in enumerate(case_list):
        groups.setdefault(_share_key(sc), []).append((sc, cells, i, capacity))
    size = max(1, math.ceil(len(case_list) / max(parts, 1)))
    out = [g[k : k + size] for g in groups.values() for k in range(0, len(g), size)]
    return sorted(out, key=len, reverse=True)


def _run_chunk(chunk) -> list[dict]:
    """Run a chunk of tasks ``(scenario, cells, case, capacity)`` (the arguments of
    :func:`run_case`) in order and return their rows: what a worker executes."""
    return [run_case(*task) for task in chunk]


# -- local processes -------------------------------------------------------------------------
_POOL: list = []  # [(executor, workers)]: the pool kept between sweeps (at most one)


def shutdown_workers() -> None:
    """Stop the local worker processes, and close the dask connections, that sweeps keep.

    A sweep with ``workers > 1`` starts its processes once (each imports the modules and builds
    the rotor structures the cases need) and keeps them for the next sweep with the same number
    of workers, and a dask sweep keeps its connection to the scheduler; this releases both
    (they also end with the interpreter).  Dask workers are the cluster's, not the sweep's:
    they stay.
    """
    while _POOL:
        pool, _ = _POOL.pop()
        pool.shutdown(wait=True, cancel_futures=True)
    dask_runner = sys.modules.get(f"{__package__}._dask")
    if dask_runner is not None:
        dask_runner.close_clients()


def _local_pool(workers: int, spec: _WarmUp):
    """The kept pool of ``workers`` processes, or a new one whose workers are prepared once.

    With the ``fork`` start method (Linux) the workers start from this process after it has
    imported and built what ``spec`` lists, so they inherit it instead of each paying the
    imports (~1.4 s for cvxpy and python-control); with ``spawn`` each worker prepares itself
    once in its initializer.
    """
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    if _POOL and _POOL[0][1] == workers:
        return _POOL[0][0]
    shutdown_workers()
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_warm_up, initargs=(spec,))
    if multiprocessing.get_start_method(allow_none=False) == "fork":
        import gc

        _warm_up(spec)
        # fork now (the first task starts every worker), with this process's objects frozen:
        # the workers' garbage collections then skip them instead of touching (and so
        # copying) every inherited page
        gc.freeze()
        try:
            pool.submit(int).result()
        finally:
            gc.unfreeze()
    _POOL.append((pool, workers))
    return pool


def _run_processes(chunks, workers: int, spec: _WarmUp, bar) -> list[dict]:
    from concurrent.futures import as_completed
    from concurrent.futures.process import BrokenProcessPool

    # the platform's default start method (fork on Linux; spawn on macOS and Windows, where a
    # script must guard its entry point).  The workers keep the caller's BLAS threading, so that
    # their rows are bit-identical to a serial run (another thread count changes the last bits
    # of some LAPACK results).
    pool = _local_pool(workers, spec)
    rows: list[dict] = []
    futs = []
    try:
        futs = [pool.submit(_run_chunk, c) for c in chunks]
        for f in as_completed(futs):
            for row in f.result():
                rows.append(row)
                bar.step()
    except BrokenProcessPool as exc:
        _POOL.clear()
        raise RunError(
            "a worker process died; if you call sweep() from a script, guard it with "
            "'if __name__ == \"__main__\":' (or pass workers=1 to run serially)"
        ) from exc
    except BaseException:
        for f in futs:
            f.cancel()
        raise
    return rows


def _run_serial(chunks, keep_going: bool, bar) -> list[dict]:
    rows = []
    for chunk in chunks:
        for task in chunk:
            rows.append(run_case(*task))
            bar.step()
            if rows[-1]["error"] and not keep_going:
                return rows
    return rows


def sweep(
    base: Scenario | None,
    grid: Mapping[str, Iterable],
    *,
    capacity: bool = False,
    workers: int | None = None,
    dask_address: str | None = None,
    dask_timeout: float = defaults.DASK_TIMEOUT_S,
    progress: bool = True,
    keep_going: bool = False,
) -> SweepResult:
    """Run every case of ``grid`` over ``base`` and collect one row per case.

    Cases that share a rotor, flight condition, flaps, inflow, actuator settings and steps per
    revolution share one rotor structure and one discretized plant (whatever their actuator
    set): they run one after the other on one worker, which builds them once.  Local worker
    processes are prepared once (imports, rotor structures) and kept for the next sweep
    (:func:`shutdown_workers`); dask workers are prepared once each by a worker plugin.

    Parameters
    ----------
    base : Scenario, optional
        Base scenario (default :func:`default_study`).
    grid : mapping
        Swept key (dotted scenario key or :data:`ALIASES` name) -> list of values (cartesian
        product, first key slowest).
    capacity : bool
        Also compute each case's disturbance capacity (one SOCP per case).
    workers : int, optional
        Processes on this machine (default ``os.cpu_count()``); ``1`` runs the cases serially
        in this process.  Ignored with ``dask_address``.
    dask_address : str, optional
        Run the cases on the ``dask.distributed`` scheduler at this address, ``host:port`` or
        ``scheme://host:port`` (``pip install 'hhc[dask]'``); checked before connecting.
    dask_timeout : float
        Seconds to wait for the dask scheduler to answer and, whenever the cluster has no live
        worker, for one to (re)appear before the sweep fails with
        :class:`~hhc.errors.RunError` (default :data:`hhc.defaults.DASK_TIMEOUT_S`, 60 s).
        A worker lost while others live is not an error: dask reruns its cases elsewhere.
    progress : bool
        Draw a text progress bar on stderr.
    keep_going : bool
        Keep the rows of the other cases when a case fails (its row carries the error);
        otherwise the first failure raises :class:`~hhc.errors.RunError`.

    Returns
    -------
    SweepResult

    Raises
    ------
    ScenarioError
        If the grid or a case is invalid (before anything runs).
    InputError
        If ``dask_address`` or ``dask_timeout`` is malformed.
    RunError
        If a case fails (without ``keep_going``), a worker process dies, or the dask scheduler
        cannot be reached or has no live worker for ``dask_timeout`` seconds.
    """
    t0 = time.perf_counter()
    base_sc = default_study() if base is None else base
    case_list, g = cases(base_sc, grid)
    if dask_address is not None:
        address = _dask_address(dask_address)
        timeout = _check_timeout(dask_timeout)
        try:
            import dask.distributed  # noqa: F401

            from . import _dask
        except ImportError as exc:
            raise ScenarioError(
                "dask is not installed: install hhc[dask] (pip install 'hhc[dask]') to use "
                "--dask / dask_address"
            ) from exc
        bar = _Progress(len(case_list), progress, f"dask {address}")
        rows = _dask.run_sweep(
            case_list, capacity, address, timeout, _warm_spec(case_list, capacity), bar
        )
        backend, nw = "dask", None
    else:
        nw = min(_check_workers(workers), len(case_list))
        if nw == 1:
            bar = _Progress(len(case_list), progress, "serial")
            rows = _run_serial(_chunks(case_list, capacity, 1), keep_going, bar)
            backend = "serial"
        else:
            bar = _Progress(len(case_list), progress, f"{nw} processes")
            chunks = _chunks(case_list, capacity, 2 * nw)
            rows = _run_processes(chunks, nw, _warm_spec(case_list, capacity), bar)
            backend = "processes"
    rows.sort(key=lambda r: r["case"])
    failed = [r for r in rows if r.get("error")]
    if failed and not keep_going:
        r = failed[0]
        raise RunError(
            f"sweep case {r['case']} failed: {r['error']} (keep_going=True / --keep-going keeps "
            "the other rows)"
        )
    return SweepResult(
        base=base_sc.to_dict(),
        grid={k: [_echo(k, v) for v in vals] for k, vals in g.items()},
        rows=tuple(rows),
        backend=backend,
        workers=nw,
        elapsed_s=time.perf_counter() - t0,
    )
