"""Parameter sweeps of the closed-loop comparison, serial, on local processes or on dask.

A sweep is the cartesian product of a ``grid`` (parameter name -> list of values) on top of a
``base`` (fixed parameters); every case is one closed loop of :func:`hhc.comparison.compare`
(one actuator set, one controller) and gives one flat row.  :func:`run_case` is a pure,
top-level (picklable) function of the case's parameters, so the same cases run identically
in this process, on a :class:`concurrent.futures.ProcessPoolExecutor` or on a
``dask.distributed`` cluster, and give identical rows.

Parameters (:data:`PARAMETERS`; any of them may be in ``base`` or ``grid``)
---------------------------------------------------------------------------
``rotor`` (``ch47-model``), ``mu`` (0.2), ``alpha_d_deg`` (automatic), ``flap_span`` (the rotor
file's; ``"0.6-0.8"`` or ``(0.6, 0.8)``), ``actuator`` (``servoflap``), ``controller``
(``allocation``), ``revolutions`` (60), ``steps_per_rev`` (64), ``servoflap_limit_deg`` (5),
``root_pitch_limit_deg`` (3); HHC: ``alpha`` (1), ``wz``, ``wu``, ``wdu`` (scalar weights; all
unset: :func:`hhc.comparison.default_weights`); LQG: ``q_vib``, ``r_u`` (its defaults);
disturbance (the default of :mod:`hhc.comparison` unless given): amplitudes ``ct_g``,
``cm_g``, ``cl_g`` [g], phases ``ct_phase_deg``, ``cm_phase_deg``, ``cl_phase_deg`` [deg],
``phase_deg`` (added to all three phases) and ``scale`` (multiplies the three amplitudes);
``authority`` (true: also compute the actuator set's authority).

Row columns: ``case`` (index), the swept parameters (flap spans as ``"r1-r2"`` labels),
``actuator``, ``controller``, ``vibration_reduction_percent``, ``baseline_vibration_g``,
``final_vibration_g``, ``converged_rev``, ``limit_violations`` (revolutions over a limit, all
groups), ``peak_<group>_deg``, ``steady_peak_<group>_deg``, ``limit_<group>_deg``,
``predicted_spectral_radius``, ``authority_g`` and ``error`` (``None``, or the message of a case
that could not be run, e.g. an LQG design that fails; its results are then ``None``).
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hhc.models import RotorInputError

__all__ = [
    "DEFAULT_BASE",
    "PARAMETERS",
    "SweepError",
    "SweepResult",
    "cases",
    "parse_value",
    "run_case",
    "sweep",
]


class SweepError(RotorInputError):
    """Invalid sweep parameters or options."""


def _float(v) -> float:
    if isinstance(v, bool):
        raise ValueError("a number, not a boolean")
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ValueError("a number") from None
    if not math.isfinite(x):
        raise ValueError("a finite number")
    return x


def _int(v) -> int:
    if isinstance(v, bool):
        raise ValueError("an integer, not a boolean")
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ValueError("an integer") from None
    if not math.isfinite(x) or x != int(x):
        raise ValueError("an integer")
    return int(x)


def _bool(v) -> bool:
    if isinstance(v, bool):
        return v
    s = str(v).strip().lower()
    if s in ("1", "true", "yes", "on"):
        return True
    if s in ("0", "false", "no", "off"):
        return False
    raise ValueError("true or false")


def _str(v) -> str:
    if not isinstance(v, str) or not v:
        raise ValueError("a non-empty string")
    return v


def _span(v) -> str:
    """Canonical flap-span label ``"r1-r2"`` from ``"0.6-0.8"``, ``"0.6:0.8"`` or a pair."""
    if isinstance(v, str):
        parts = v.replace(":", "-").split("-")
        if len(parts) != 2:
            raise ValueError("a span 'r1-r2' such as 0.6-0.8")
        r1, r2 = (float(p) for p in parts)
    else:
        r1, r2 = (float(p) for p in v)
    if not (0.0 <= r1 < r2 <= 1.0):
        raise ValueError("a span r1-r2 with 0 <= r1 < r2 <= 1 (r/R)")
    from hhc.authority import span_label

    return span_label((r1, r2))


def _actuator(v) -> str:
    from hhc.comparison import ACTUATORS

    if v not in ACTUATORS:
        raise ValueError(f"one of {', '.join(ACTUATORS)}")
    return v


def _controller(v) -> str:
    from hhc.comparison import CONTROLLERS

    if v not in CONTROLLERS:
        raise ValueError(f"one of {', '.join(CONTROLLERS)}")
    return v


#: name -> (converter, description); the converters accept the CLI's strings too.
PARAMETERS: dict[str, tuple[Callable[[Any], Any], str]] = {
    "rotor": (_str, "built-in rotor name or rotor file"),
    "mu": (_float, "advance ratio"),
    "alpha_d_deg": (_float, "disk angle [deg]"),
    "flap_span": (_span, "servoflap span r1-r2 (r/R)"),
    "actuator": (_actuator, "swashplate | servoflap | both"),
    "controller": (_controller, "hhc | hhc-rls | allocation | lqg"),
    "revolutions": (_int, "simulated revolutions"),
    "steps_per_rev": (_int, "samples per revolution"),
    "servoflap_limit_deg": (_float, "servoflap limit [deg]"),
    "root_pitch_limit_deg": (_float, "root-pitch limit [deg]"),
    "alpha": (_float, "HHC relaxation factor (0, 1]"),
    "wz": (_float, "HHC output weight (scalar)"),
    "wu": (_float, "HHC control weight (scalar)"),
    "wdu": (_float, "HHC control-rate weight (scalar)"),
    "q_vib": (_float, "LQG vibration weight"),
    "r_u": (_float, "LQG command weight [1/deg^2]"),
    "ct_g": (_float, "disturbance CT amplitude [g]"),
    "cm_g": (_float, "disturbance CM amplitude [g]"),
    "cl_g": (_float, "disturbance CL amplitude [g]"),
    "ct_phase_deg": (_float, "disturbance CT phase [deg]"),
    "cm_phase_deg": (_float, "disturbance CM phase [deg]"),
    "cl_phase_deg": (_float, "disturbance CL phase [deg]"),
    "phase_deg": (_float, "phase added to all disturbance components [deg]"),
    "scale": (_float, "disturbance amplitude scale"),
    "authority": (_bool, "also compute the authority (true/false)"),
}

#: Fixed parameters a sweep starts from (``base`` overrides them).
DEFAULT_BASE: dict[str, Any] = {
    "rotor": "ch47-model",
    "mu": 0.2,
    "actuator": "servoflap",
    "controller": "allocation",
    "revolutions": 60,
    "steps_per_rev": 64,
    "authority": True,
}


def parse_value(name: str, value):
    """Validate and convert one parameter value (strings from the command line accepted)."""
    if name not in PARAMETERS:
        raise SweepError(
            f"unknown sweep parameter {name!r}; known: {', '.join(sorted(PARAMETERS))}"
        )
    conv, desc = PARAMETERS[name]
    try:
        return conv(value)
    except (TypeError, ValueError) as exc:
        raise SweepError(f"parameter {name} = {value!r} must be {exc or desc} ({desc})") from exc


def cases(base: Mapping | None, grid: Mapping[str, Iterable]) -> tuple[list[dict], dict]:
    """The cartesian product of ``grid`` over ``DEFAULT_BASE | base``.

    Returns ``(cases, grid)``: the list of validated parameter dicts (grid order: the first
    parameter varies slowest) and the validated grid.
    """
    if not isinstance(grid, Mapping) or not grid:
        raise SweepError("give at least one swept parameter, e.g. grid={'mu': [0.0, 0.2]}")
    b = dict(DEFAULT_BASE)
    for k, v in dict(base or {}).items():
        b[k] = parse_value(k, v)
    g: dict[str, list] = {}
    for k, vals in grid.items():
        if isinstance(vals, str) or not isinstance(vals, Iterable):
            raise SweepError(f"grid[{k!r}] must be a list of values; got {vals!r}")
        vals = [parse_value(k, v) for v in vals]
        if not vals:
            raise SweepError(f"grid[{k!r}] is empty; give at least one value")
        if len(set(map(repr, vals))) != len(vals):
            raise SweepError(f"grid[{k!r}] has duplicate values {vals}")
        g[k] = vals
    out = []
    for combo in itertools.product(*g.values()):
        c = dict(b)
        c.update(zip(g, combo, strict=True))
        out.append(c)
    return out, g


def _disturbance(p: Mapping):
    from hhc.comparison import DEFAULT_DISTURBANCE
    from hhc.disturbance import HubDisturbance

    d = DEFAULT_DISTURBANCE
    amp = [p.get(k, a) for k, a in zip(("ct_g", "cm_g", "cl_g"), d.amplitude, strict=True)]
    ph = [
        p.get(k, a) + p.get("phase_deg", 0.0)
        for k, a in zip(("ct_phase_deg", "cm_phase_deg", "cl_phase_deg"), d.phase_deg, strict=True)
    ]
    s = p.get("scale", 1.0)
    return HubDisturbance(amplitude=tuple(s * a for a in amp), phase_deg=tuple(ph))


def _compare_kwargs(p: Mapping) -> dict:
    from hhc.controllers.hhc import HHCWeights

    kw: dict[str, Any] = {
        "rotor": p["rotor"],
        "mu": p["mu"],
        "disturbance": _disturbance(p),
        "controllers": (p["controller"],),
        "actuators": (p["actuator"],),
        "revolutions": p["revolutions"],
        "steps_per_rev": p["steps_per_rev"],
        "authority": p.get("authority", True),
    }
    for k in ("servoflap_limit_deg", "root_pitch_limit_deg", "alpha", "alpha_d_deg"):
        if k in p:
            kw[k] = p[k]
    if "flap_span" in p:
        kw["flap_span"] = tuple(float(r) for r in p["flap_span"].split("-"))
    if any(k in p for k in ("wz", "wu", "wdu")):
        kw["weights"] = HHCWeights(Wz=p.get("wz", 1.0), Wu=p.get("wu", 0.0), Wdu=p.get("wdu", 0.0))
    lqg = {k: p[k] for k in ("q_vib", "r_u") if k in p}
    if lqg:
        kw["lqg_options"] = lqg
    return kw


def _metrics(run, authority_g) -> dict:
    row: dict[str, Any] = {
        "vibration_reduction_percent": run.vibration_reduction_percent,
        "baseline_vibration_g": run.baseline_vibration_g,
        "final_vibration_g": run.final_vibration_g,
        "converged_rev": run.converged_rev,
        "limit_violations": run.total_violations,
    }
    for g in run.limit_deg:
        row[f"peak_{g}_deg"] = run.peak_deflection_deg[g]
        row[f"steady_peak_{g}_deg"] = run.steady_peak_deg[g]
        row[f"limit_{g}_deg"] = run.limit_deg[g]
    row["predicted_spectral_radius"] = run.predicted_spectral_radius
    row["authority_g"] = authority_g
    return row


def _clean(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if hasattr(v, "item") and not isinstance(v, str):  # numpy scalars
        return _clean(v.item())
    return v


def run_case(params: Mapping, columns: tuple[str, ...] | None = None) -> dict:
    """Run one sweep case (one actuator set, one controller) and return its flat row.

    ``params`` are validated parameters (:func:`cases`); ``columns`` the parameter names to
    echo in the row (default all given).  A case whose model or controller cannot be built
    (a ``ValueError`` of the toolbox, e.g. an unstabilizable LQG design) gives a row with
    ``error`` set and ``None`` results instead of stopping the sweep.
    """
    from hhc.comparison import compare

    p = dict(params)
    echo = list(p) if columns is None else list(columns)
    row: dict[str, Any] = {"case": p.pop("case", None)}
    for k in echo:
        if k in ("actuator", "controller", "case"):
            continue
        row[k] = p.get(k)
    row["actuator"], row["controller"] = p["actuator"], p["controller"]
    try:
        res = compare(**_compare_kwargs(p))
    except ValueError as exc:
        row.update({k: None for k in _metrics_keys()})
        row["error"] = f"{type(exc).__name__}: {exc}"
        return row
    run = res.runs[0]
    row.update(_metrics(run, res.authority_g.get(p["actuator"])))
    row["error"] = None
    return {k: _clean(v) for k, v in row.items()}


def _metrics_keys() -> tuple[str, ...]:
    return (
        "vibration_reduction_percent",
        "baseline_vibration_g",
        "final_vibration_g",
        "converged_rev",
        "limit_violations",
        "predicted_spectral_radius",
        "authority_g",
    )


# ----------------------------------------------------------------------------------------------
# result
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepResult:
    """Rows of a sweep (one per case, in case order) and how they were computed.

    ``base`` and ``grid`` are the validated parameters; ``backend`` is ``'serial'``,
    ``'processes'`` or ``'dask'``; ``elapsed_s`` the wall time.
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
            raise SweepError(f"backend {self.backend!r} unknown")

    @property
    def columns(self) -> list[str]:
        """All columns, in first-seen order (rows of different actuators differ)."""
        cols: dict[str, None] = {}
        for r in self.rows:
            cols.update(dict.fromkeys(r))
        return list(cols)

    def column(self, name: str) -> list:
        if name not in self.columns:
            raise SweepError(f"no column {name!r}; columns: {', '.join(self.columns)}")
        return [r.get(name) for r in self.rows]

    def as_dict(self) -> dict:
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
        """Write :meth:`as_dict` as JSON; returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.as_dict(), indent=2, allow_nan=False) + "\n")
        return path

    def to_csv(self, path) -> Path:
        """Write the rows as CSV (one column per :attr:`columns`, empty for missing/None)."""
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
        names = [g for g in self.grid if g not in ("actuator", "controller")]
        head = [*names, "actuator", "controller", "reduction %", "peak/limit [deg]", "conv", "viol"]
        if any(r.get("authority_g") is not None for r in self.rows):
            head.append("authority [g]")
        lines = []
        for r in self.rows:
            peaks = []
            for c in r:
                if c.startswith("peak_") and c.endswith("_deg") and r[c] is not None:
                    g = c[5:-4]
                    peaks.append(f"{r[c]:.2f}/{r.get(f'limit_{g}_deg'):g}")
            red = r.get("vibration_reduction_percent")
            cells = [str(r.get(n)) for n in names] + [
                r["actuator"],
                r["controller"],
                "error" if red is None else f"{red:.1f}",
                ", ".join(peaks) or "-",
                "-" if r.get("converged_rev") is None else str(r["converged_rev"]),
                "-" if r.get("limit_violations") is None else str(r["limit_violations"]),
            ]
            if len(head) > len(cells):
                a = r.get("authority_g")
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
        raise SweepError(f"workers = {workers!r} must be a positive integer")
    return workers


def _run_processes(case_list, echo, workers, bar) -> list[dict]:
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    rows: list[dict | None] = [None] * len(case_list)
    # the platform's default start method (fork on Linux: no re-import per worker; spawn on
    # macOS and Windows, where a script must guard its entry point).  The workers keep the
    # caller's BLAS threading, so that their rows are bit-identical to a serial run (another
    # thread count changes the last bits of some LAPACK results).
    try:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futs = {pool.submit(run_case, c, echo): i for i, c in enumerate(case_list)}
            for f in as_completed(futs):
                rows[futs[f]] = f.result()
                bar.step()
    except BrokenProcessPool as exc:
        raise SweepError(
            "a worker process died; if you call sweep() from a script, guard it with "
            "'if __name__ == \"__main__\":' (or pass workers=1 to run serially)"
        ) from exc
    return rows  # type: ignore[return-value]


def _dask_client(address: str):
    try:
        from dask.distributed import Client
    except ImportError as exc:
        raise SweepError(
            "dask is not installed: install hhc[dask] (pip install 'hhc[dask]') to use "
            "--dask / dask_address"
        ) from exc
    try:
        return Client(address, timeout=10)
    except OSError as exc:
        raise SweepError(f"cannot connect to the dask scheduler at {address!r}: {exc}") from exc


def _run_dask(case_list, echo, address, bar) -> list[dict]:
    client = _dask_client(address)
    try:
        from dask.distributed import as_completed

        futs = client.map(run_case, case_list, columns=echo, pure=False)
        index = {f.key: i for i, f in enumerate(futs)}
        rows: list[dict | None] = [None] * len(case_list)
        for f in as_completed(futs):
            rows[index[f.key]] = f.result()
            bar.step()
    finally:
        client.close()
    return rows  # type: ignore[return-value]


def sweep(
    base: Mapping | None,
    grid: Mapping[str, Iterable],
    *,
    workers: int | None = None,
    dask_address: str | None = None,
    progress: bool = True,
) -> SweepResult:
    """Run every case of ``grid`` over ``base`` and collect one row per case.

    Parameters
    ----------
    base : fixed parameters (:data:`PARAMETERS`), on top of :data:`DEFAULT_BASE`.
    grid : parameter name -> list of values (cartesian product, first name slowest).
    workers : processes on this machine (default ``os.cpu_count()``); ``1`` runs the cases
        serially in this process.  Ignored with ``dask_address``.
    dask_address : run the cases on the ``dask.distributed`` scheduler at this address
        (``pip install 'hhc[dask]'``).
    progress : draw a text progress bar on stderr.

    Returns
    -------
    SweepResult
    """
    t0 = time.perf_counter()
    case_list, g = cases(base, grid)
    for i, c in enumerate(case_list):
        c["case"] = i
    echo = tuple(g)
    base_v = {k: v for k, v in case_list[0].items() if k not in g and k != "case"}
    if dask_address is not None:
        if not isinstance(dask_address, str) or not dask_address:
            raise SweepError(f"dask_address must be a scheduler address; got {dask_address!r}")
        bar = _Progress(len(case_list), progress, f"dask {dask_address}")
        rows = _run_dask(case_list, echo, dask_address, bar)
        backend, nw = "dask", None
    else:
        nw = min(_check_workers(workers), len(case_list))
        if nw == 1:
            bar = _Progress(len(case_list), progress, "serial")
            rows = []
            for c in case_list:
                rows.append(run_case(c, echo))
                bar.step()
            backend = "serial"
        else:
            bar = _Progress(len(case_list), progress, f"{nw} processes")
            rows = _run_processes(case_list, echo, nw, bar)
            backend = "processes"
    return SweepResult(
        base=base_v,
        grid=g,
        rows=tuple(rows),
        backend=backend,
        workers=nw,
        elapsed_s=time.perf_counter() - t0,
    )
