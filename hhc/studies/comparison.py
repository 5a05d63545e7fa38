"""Actuator x controller comparison on one N/rev hub disturbance (the toolbox's main job).

:func:`compare` is a grid of scenarios: the base scenario (default :func:`default_study`) with
``actuators.use`` set to each actuator set (``swashplate``, ``servoflap``, ``both``) and
``controller.name`` set to each controller (default :data:`COMPARE_CONTROLLERS`: the clipped
fixed-gain HHC, the online-identified HHC, the convex flap-limited allocation and the LQG, all
from the controller registry, so each name is the controller a scenario file gets).  Every
case runs through :func:`hhc.studies.run.run_scenario`; :meth:`ComparisonResult.save_scenarios`
writes them as scenario files that ``hhc run`` reproduces exactly.  For each actuator set it
also computes the disturbance capacity (:mod:`hhc.analysis.capacity`).

Default disturbance (why these numbers)
---------------------------------------
The default study's 3/rev hub load is 0.05 g vibratory thrust with 0.02 g pitch and 0.02 g roll
moment (g units: CT in C_T0, CM and CL in e C_T0), all at phase 0 (:mod:`hhc.defaults`).  It
is chosen to lie within the limits of every actuator set of the model CH-47 at mu = 0.2, with
room for the loop's transient, so that the comparison shows the controllers, not the
saturation; the capacity columns say how far each set could go.

Everything here returns data; :mod:`hhc.plotting.study` draws it.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hhc import defaults
from hhc._archive import Archived, plain
from hhc._lazy import optional_import
from hhc._threads import single_threaded
from hhc.analysis.capacity import Capacity, disturbance_capacity
from hhc.controllers.registry import CONTROLLERS, is_user_controller
from hhc.core.disturbance import HubDisturbance
from hhc.core.plant import ACTUATOR_CHOICES, LOAD_LIMITS
from hhc.core.results import rotor_summary
from hhc.errors import ScenarioError

from .run import RunResult, run_scenario
from .scenario import Scenario, default_study, plant_of, scenario_from_dict

__all__ = [
    "ACTUATORS",
    "COMPARE_CONTROLLERS",
    "DEFAULT_DISTURBANCE",
    "ComparisonResult",
    "compare",
    "table",
]

#: Controllers compared by default (order of the table).
COMPARE_CONTROLLERS = ("hhc-clipped", "hhc-rls", "allocation", "lqg")
#: Actuator sets compared by default.
ACTUATORS = ACTUATOR_CHOICES
#: The default study's hub disturbance (:mod:`hhc.defaults`; module docstring).
DEFAULT_DISTURBANCE = HubDisturbance(
    amplitude=defaults.HUB_DISTURBANCE_G, phase_deg=defaults.HUB_DISTURBANCE_PHASE_DEG
)
#: Shortest run that can judge convergence.
MIN_REVOLUTIONS = 10


@dataclass(frozen=True)
class ComparisonResult(Archived):
    """Result of :func:`compare`: every run, the capacities and the base scenario.

    Attributes
    ----------
    base : Scenario
        The base scenario.
    runs : tuple of RunResult
        Actuator-major, controller-minor.
    capacity : dict
        Actuator set -> :class:`hhc.analysis.capacity.Capacity` (empty without capacities).
    timings_s : dict
        Wall time per stage [s].
    elapsed_s : float
        Total wall time [s].
    """

    base: Scenario
    runs: tuple[RunResult, ...]
    capacity: dict
    timings_s: dict
    elapsed_s: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "runs", tuple(self.runs))
        for r in self.runs:
            if not isinstance(r, RunResult):
                raise ScenarioError("ComparisonResult runs must be RunResult instances")

    @property
    def actuators(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(r.actuators for r in self.runs))

    @property
    def controllers(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(r.controller for r in self.runs))

    @property
    def disturbance(self):
        """The base scenario's hub disturbance."""
        return self.base.hub

    @property
    def capacity_g(self) -> dict[str, float]:
        """Actuator set -> disturbance capacity [g of CT]."""
        return {a: c.g for a, c in self.capacity.items()}

    @property
    def capacity_scale(self) -> dict[str, float]:
        """Actuator set -> capacity as a factor on the disturbance."""
        return {a: c.scale for a, c in self.capacity.items()}

    @property
    def limits_deg(self) -> dict[str, float]:
        """Actuator group -> blade-frame limit [deg] over all runs."""
        out: dict[str, float] = {}
        for r in self.runs:
            out.update(r.limit_deg)
        return out

    @property
    def harmonic(self) -> int:
        return int(self.runs[0].summary["harmonic"]) if self.runs else 0

    @property
    def rotor(self) -> dict:
        """The rotor's summary (``RotorProperties.summary()`` and the flap spans)."""
        return rotor_summary(self.runs[0].simulation.plant)

    def run(self, actuators: str, controller: str) -> RunResult:
        """The run of one actuator set and controller.

        Parameters
        ----------
        actuators : str
            Actuator set.
        controller : str
            Controller name.

        Returns
        -------
        RunResult
        """
        for r in self.runs:
            if r.actuators == actuators and r.controller == controller:
                return r
        raise ScenarioError(
            f"no run for actuators {actuators!r} and controller {controller!r}; have "
            + ", ".join(f"{r.actuators}/{r.controller}" for r in self.runs)
        )

    def scenarios(self) -> list[Scenario]:
        """The scenario of every run (what ``hhc run`` reproduces)."""
        return [r.scenario for r in self.runs]

    def save_scenarios(self, directory: str | Path) -> list[Path]:
        """Write every run's scenario as ``<actuators>_<controller>.toml`` in ``directory``.

        Parameters
        ----------
        directory : str or Path
            Output folder (created if needed).

        Returns
        -------
        list of Path
        """
        d = Path(directory)
        return [sc.save(d / f"{sc.actuators}_{sc.controller.name}.toml") for sc in self.scenarios()]

    def columns(self) -> dict[str, list]:
        """One row per run as named columns: ``actuators``, ``controller`` and every scalar
        of the run's summary (per-group values as ``<key>_<group>``).

        Returns
        -------
        dict of str to list
        """
        rows = []
        for r in self.runs:
            row: dict[str, Any] = {"actuators": r.actuators, "controller": r.controller}
            for k, v in r.summary.items():
                if isinstance(v, dict) and k != "blade_outputs":
                    row.update({f"{k}_{g}": x for g, x in v.items()})
                elif not isinstance(v, dict | list):
                    row.setdefault(k, v)
            rows.append(row)
        names = list(dict.fromkeys(k for row in rows for k in row))
        return {k: [row.get(k) for row in rows] for k in names}

    def to_pandas(self):
        """:meth:`columns` as a ``pandas.DataFrame``, one row per run (needs pandas).

        Returns
        -------
        pandas.DataFrame
        """
        pandas = optional_import("pandas", "to_pandas()", "pandas")
        return pandas.DataFrame(self.columns())

    def _tree(self) -> dict:
        return {
            "base": self.base.to_dict(complete=True),
            "base_source": self.base.source,
            "runs": [r._tree() for r in self.runs],
            "capacity": {a: dataclasses.asdict(c) for a, c in self.capacity.items()},
            "timings_s": dict(self.timings_s),
            "elapsed_s": self.elapsed_s,
        }

    @classmethod
    def from_dict(cls, d: dict) -> ComparisonResult:
        """A comparison from :meth:`to_dict`'s content.

        Parameters
        ----------
        d : dict
            The content.

        Returns
        -------
        ComparisonResult
        """
        return cls(
            base=scenario_from_dict(d["base"], str(d.get("base_source", "<saved comparison>"))),
            runs=tuple(RunResult.from_dict(r) for r in d["runs"]),
            capacity={a: Capacity(**c) for a, c in d.get("capacity", {}).items()},
            timings_s=dict(d.get("timings_s", {})),
            elapsed_s=float(d.get("elapsed_s", 0.0)),
        )

    @property
    def summary(self) -> dict:
        """The results as plain JSON types, what ``hhc compare --json`` prints: every run's
        :attr:`RunResult.summary`, the capacities, the disturbance, rotor, flight condition,
        limits and base scenario (non-finite numbers become ``None``; :meth:`to_dict` holds
        everything :meth:`save` writes)."""
        dist = self.disturbance
        fl = self.base.flight
        return plain(
            {
                "runs": [r.summary for r in self.runs],
                "capacity_g": self.capacity_g,
                "capacity_scale": self.capacity_scale,
                "capacity_reduction_percent": 100.0 * defaults.CAPACITY_REDUCTION,
                "disturbance": {
                    "kind": "hub",
                    "harmonic_per_rev": self.harmonic,
                    "amplitude_g": dict(zip(("CT", "CM", "CL"), dist.amplitude, strict=True)),
                    "phase_deg": dict(zip(("CT", "CM", "CL"), dist.phase_deg, strict=True)),
                    "growth_per_rev": dist.growth_per_rev,
                    "phase_rate_deg_per_rev": dist.phase_rate_deg_per_rev,
                    "step_rev": dist.step_rev,
                    "step_scale": dist.step_scale,
                    "step_phase_deg": dist.step_phase_deg,
                },
                "rotor": self.rotor,
                "flight": {"mu": fl.mu, "alpha_d_deg": fl.alpha_d_deg, "ct_sigma": fl.ct_sigma},
                "limits_deg": self.limits_deg,
                "plant": self.base.simulated_model,
                "design_model": self.base.design_model,
                "revolutions": self.base.revolutions,
                "steps_per_rev": self.base.steps_per_rev,
                "base_scenario": self.base.to_dict(),
                "timings_s": self.timings_s,
                "elapsed_s": self.elapsed_s,
            }
        )


def _choices(name: str, values, allowed) -> tuple[str, ...]:
    if isinstance(values, str):
        values = (values,)
    try:
        vals = tuple(values)
    except TypeError as exc:
        raise ScenarioError(f"{name} must be a sequence of names from {allowed}") from exc
    if not vals:
        raise ScenarioError(f"give at least one of {name}: {', '.join(allowed)}")
    for v in vals:
        if v not in allowed and not (name == "controllers" and is_user_controller(v)):
            user = " or a user controller 'package.module:Class'" if name == "controllers" else ""
            raise ScenarioError(
                f"{name[:-1]} {v!r} unknown; choose from {', '.join(allowed)}{user}"
            )
    if len(set(vals)) != len(vals):
        raise ScenarioError(f"{name} {vals} has duplicates")
    return vals


@single_threaded
def compare(
    scenario: Scenario | None = None,
    *,
    actuators: Sequence[str] = ACTUATORS,
    controllers: Sequence[str] = COMPARE_CONTROLLERS,
    capacity: bool = True,
    progress: Callable[[str], None] | None = None,
) -> ComparisonResult:
    """Close the loop on one N/rev hub disturbance for every actuator set x controller.

    Parameters
    ----------
    scenario : Scenario, optional
        The base scenario (rotor, flight, actuator settings, hub disturbance, controller
        options, simulation); default :func:`default_study`.  Vary it with
        :meth:`Scenario.with_values`, e.g. ``default_study().with_values({"flight.mu": 0.3})``.
        Controller options it sets apply to every compared controller that declares them.
    actuators : sequence of str
        Actuator sets (``swashplate``, ``servoflap``, ``both``).
    controllers : sequence of str
        Registered controller names.
    capacity : bool
        Also compute each actuator set's disturbance capacity (one SOCP each).
    progress : callable, optional
        Called with a short message per stage (e.g. ``print`` to stderr).

    Returns
    -------
    ComparisonResult
    """
    t_start = time.perf_counter()
    note = progress if progress is not None else (lambda _msg: None)
    base = default_study() if scenario is None else scenario
    if not isinstance(base, Scenario):
        raise ScenarioError(f"compare needs a Scenario; got {type(base).__name__}")
    if base.hub is None or not any(a > 0 for a in base.hub.amplitude):
        raise ScenarioError(
            f"{base.source}: compare needs a non-zero hub disturbance ([disturbance.hub])"
        )
    if base.revolutions < MIN_REVOLUTIONS:
        raise ScenarioError(
            f"{base.source}: revolutions = {base.revolutions} is too short to judge convergence; "
            f"give >= {MIN_REVOLUTIONS}"
        )
    hub = base.hub
    acts = _choices("actuators", actuators, ACTUATORS)
    ctrls = _choices("controllers", controllers, tuple(CONTROLLERS))
    runs: list[RunResult] = []
    caps: dict[str, Any] = {}
    timings: dict[str, float] = {}
    # the servoflap's load limits are the allocation's alone (a swashplate set has none):
    # the runs that cannot hold them run without them, and the progress says so
    load_keys = [
        f"actuators.servoflap.{k}"
        for k in LOAD_LIMITS
        if getattr(base.servoflap, k, None) is not None
    ]
    drop = dict.fromkeys(load_keys)
    if load_keys:
        note(
            f"{', '.join(k.rsplit('.', 1)[1] for k in load_keys)}: held by the allocation on "
            "servoflap sets only; the other runs go without"
        )
    for act in acts:
        sc_act = base.with_values({"actuators.use": act} | (drop if act == "swashplate" else {}))
        if capacity:
            t0 = time.perf_counter()
            _, dp = plant_of(sc_act)
            caps[act] = disturbance_capacity(dp, hub)  # the base's: every set gets the same
            timings[f"{act}/capacity"] = time.perf_counter() - t0
        for name in ctrls:
            sc = sc_act.with_values(
                {"controller.name": name} | (drop if name != "allocation" else {})
            )
            note(f"{act} / {name}: {sc.revolutions} revolutions x {sc.steps_per_rev} steps")
            res = run_scenario(sc)
            for text in res.summary.get("uncertainty_notes", ()):  # [controller.uncertainty]
                note(f"{act} / {name}: {text}")  # (naming design = 'robust' where it helps)
            if res.summary.get("robust_design_note"):  # [controller] design = 'robust'
                note(f"{act} / {name}: {res.summary['robust_design_note']}")
            timings[f"{act}/{name}"] = res.elapsed_s
            runs.append(res)
    result = ComparisonResult(
        base=base,
        runs=tuple(runs),
        capacity=caps,
        timings_s=timings,
        elapsed_s=time.perf_counter() - t_start,
    )
    note(f"compare done in {result.elapsed_s:.2f} s")
    return result


# ----------------------------------------------------------------------------------------------
# text table
# ----------------------------------------------------------------------------------------------
_SHORT = {"swashplate": "pitch", "servoflap": "flap"}


def _peak_text(r: RunResult) -> str:
    parts = []
    for g, lim in r.limit_deg.items():
        label = f"{_SHORT.get(g, g)} " if len(r.limit_deg) > 1 else ""
        parts.append(f"{label}{r.peak_deflection_deg[g]:.2f}/{lim:g}")
    return ", ".join(parts)


def _load_text(r: RunResult, key: str) -> str:
    """Per actuator group of a run: its peak moment (``"moment"``: the hinge moment of a
    servoflap, the pitch-link moment of the swashplate) or its mean absolute power
    (``"power"``), or "-" without loads."""
    s = r.summary
    if "actuator_power_W" not in s:
        return "-"
    parts = []
    for g in r.limit_deg:
        label = f"{_SHORT.get(g, g)} " if len(r.limit_deg) > 1 else ""
        if key == "power":
            v = s["actuator_power_W"][g]
        elif g == "swashplate":
            v = s["peak_pitch_moment_Nm"]["swashplate"]
        else:
            v = s["peak_hinge_moment_Nm"][g]
        parts.append(f"{label}{v:.3g}")
    return ", ".join(parts)


def table(result: ComparisonResult) -> str:
    """Readable table: actuators, controller, reduction %, peak deflection vs limit, the
    actuators' peak moment (servoflap hinge moment, swashplate pitch-link moment) and mean
    absolute power per blade at the achieved reduction, revolutions to converge, limit
    violations; then the disturbance capacities.

    Parameters
    ----------
    result : ComparisonResult
        The comparison.

    Returns
    -------
    str
    """
    d = result.disturbance
    amp = ", ".join(
        f"{n} {a:g} g @ {p:g} deg"
        for n, a, p in zip(("CT", "CM", "CL"), d.amplitude, d.phase_deg, strict=True)
    )
    base = result.runs[0].baseline_vibration_g if result.runs else float("nan")
    head = [
        f"{result.rotor['name']}, mu = {result.base.flight.mu:g}: {result.harmonic}/rev hub "
        f"disturbance {amp}; open-loop vibration index {base:.4f} g",
        f"{result.base.revolutions} revolutions x {result.base.steps_per_rev} steps on the "
        f"{result.base.simulated_model} plant (controllers designed on the "
        f"{result.base.design_model} model); limits: "
        + ", ".join(f"{g} +-{v:g} deg" for g, v in result.limits_deg.items()),
        "",
        f"{'actuators':<11} {'controller':<12} {'reduction %':>11}  "
        f"{'peak/limit [deg]':<25} {'moment [Nm]':<22} {'power [W]':<22} "
        f"{'converged [rev]':>15} {'violations':>10} {'rho':>6}",
    ]
    rows = []
    for r in result.runs:
        conv = "-" if r.converged_rev is None else str(r.converged_rev)
        rho = "-" if r.predicted_spectral_radius is None else f"{r.predicted_spectral_radius:.3f}"
        rows.append(
            f"{r.actuators:<11} {r.controller:<12} {r.vibration_reduction_percent:>11.1f}  "
            f"{_peak_text(r):<25} {_load_text(r, 'moment'):<22} {_load_text(r, 'power'):<22} "
            f"{conv:>15} {r.total_violations:>10d} {rho:>6}"
        )
    tail = [
        "moment: peak servoflap hinge moment / swashplate pitch-link moment; power: mean "
        "absolute actuator power; per blade, over the last 10 % of the run",
        "rho: exact per-update spectral radius of the sampled-data HHC loop on the simulated "
        "plant (< 1 converges)",
    ]
    if result.capacity:
        tail += [
            "",
            f"disturbance capacity (largest disturbance of this shape reduced by "
            f"{100 * defaults.CAPACITY_REDUCTION:.0f} % within the limits, CT amplitude):",
            "  "
            + ", ".join(f"{a} {c.g:.3f} g (x{c.scale:.2f})" for a, c in result.capacity.items()),
        ]
    return "\n".join(head + rows + tail)
