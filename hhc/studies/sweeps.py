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
local worker processes or on a ``dask.distributed`` cluster (:mod:`hhc.studies.executors`:
cases that share a plant run on one worker, which builds it once; workers are prepared once
and kept, :func:`hhc.studies.executors.shutdown_workers` releases them).  A cluster without a
live worker fails the sweep after ``dask_timeout`` seconds instead of waiting forever, while a
worker lost mid-sweep only has its cases rerun elsewhere.

Row columns: ``case`` (index), the swept keys (as given; flap spans as ``"r1-r2"`` labels),
``actuators``, ``controller``, ``vibration_reduction_percent``, ``baseline_vibration_g``,
``final_vibration_g``, ``converged_rev``, ``limit_violations`` (revolutions over a limit, all
groups), ``peak_<group>_deg``, ``steady_peak_<group>_deg``, ``limit_<group>_deg``, the
actuator loads at the achieved reduction (per blade, SI): ``peak_hinge_moment_<group>_Nm``
(servoflap groups), ``peak_pitch_moment_Nm`` (the pitch link), ``actuator_power_<group>_W``
(mean absolute) and ``peak_actuator_power_<group>_W`` (actuated groups),
``centrifugal_<group>_g`` (servoflap groups, mid-span),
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
import time
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hhc import defaults
from hhc._archive import Archived, plain
from hhc._lazy import optional_import
from hhc._limits import check_memory
from hhc._threads import single_threaded
from hhc.analysis.capacity import disturbance_capacity
from hhc.analysis.thrust import span_label
from hhc.errors import HHCError, RunError, ScenarioError

from . import executors
from .run import run_scenario
from .scenario import Scenario, default_study, plant_of

__all__ = [
    "ALIASES",
    "SweepResult",
    "cases",
    "parse_value",
    "run_case",
    "sweep",
]

#: short names of scenario keys
ALIASES = {
    "rotor": "rotor.name",
    "flap_span": "rotor.flaps",
    "inflow": "rotor.inflow",
    "aero": "aerodynamics.model",
    "inflow_forcing": "aerodynamics.inflow_forcing",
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
        return span_label(tuple(value[0]))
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
    if "actuator_power_W" in summary:  # the actuator loads (absent with quasi-static inflow)
        for g, v in summary["peak_hinge_moment_Nm"].items():
            row[f"peak_hinge_moment_{g}_Nm"] = v
        row["peak_pitch_moment_Nm"] = summary["peak_pitch_moment_Nm"]["swashplate"]
        for g in summary["actuator_power_W"]:
            row[f"actuator_power_{g}_W"] = summary["actuator_power_W"][g]
            row[f"peak_actuator_power_{g}_W"] = summary["peak_actuator_power_W"][g]
        for g, v in summary["servoflap_centrifugal_g"].items():
            row[f"centrifugal_{g}_g"] = v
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


def _failed(row: dict) -> bool:
    """Whether a row is of a case that failed (a serial sweep stops at the first)."""
    return bool(row["error"])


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
    row: dict[str, Any] = {"case": case, **dict(cells)}
    row["actuators"], row["controller"] = scenario.actuators, scenario.controller.name
    try:
        res = run_scenario(scenario, details=False)
        row.update(_metrics(res.summary))
        if capacity:
            if scenario.hub is None:
                raise ScenarioError(f"{scenario.source}: capacity needs a hub disturbance")
            row["capacity_g"] = disturbance_capacity(plant_of(scenario)[1], scenario.hub).g
    except HHCError as exc:
        row.update(dict.fromkeys(_METRICS_KEYS))
        row["error"] = f"{type(exc).__name__}: {exc}"
        return plain(row)
    row["error"] = None
    return plain(row)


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
        pandas = optional_import("pandas", "to_pandas()", "pandas")
        return pandas.DataFrame(list(self.rows), columns=self.columns)

    def _tree(self) -> dict:
        return {
            "base": self.base,
            "grid": self.grid,
            "columns": self.columns,
            "rows": [dict(r) for r in self.rows],
            "backend": self.backend,
            "workers": self.workers,
            "elapsed_s": self.elapsed_s,
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> SweepResult:
        """A sweep from :meth:`to_dict` (what :meth:`save` writes and ``hhc sweep --json``).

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
        out += [f"case {r['case']}: {r['error']}" for r in self.failures]
        return "\n".join(out)


@single_threaded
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
    (:func:`hhc.studies.executors.shutdown_workers`); dask workers are prepared once each by
    a worker plugin.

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
    tasks = [(sc, cells, i, capacity) for i, (sc, cells) in enumerate(case_list)]
    spec = executors.warm_spec(
        [sc for sc, _ in case_list], ("hhc.analysis.capacity",) if capacity else ()
    )
    rows, backend, nw = executors.run_tasks(
        run_case,
        tasks,
        spec,
        workers=workers,
        dask=dask_address,
        dask_timeout=dask_timeout,
        progress=progress,
        stop=None if keep_going else _failed,
    )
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
