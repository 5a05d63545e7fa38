"""Running a scenario: :func:`run_scenario` builds it, simulates it and summarises the result.

The summary (:attr:`RunResult.summary`, plain JSON types) is the one result format of every
closed loop the toolbox runs: ``hhc run`` prints it, :func:`hhc.compare` and :func:`hhc.sweep`
collect it per case.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hhc._archive import Archived, plain
from hhc._limits import check_memory
from hhc._memo import ObjectMemo
from hhc._threads import single_threaded
from hhc.analysis.fixed_gain import REMEDY, SingularMember, singular_member
from hhc.analysis.loop import loop_spectral_radius, steady_tmatrix
from hhc.analysis.uncertainty import (
    ROBUST_ALPHAS,
    ROBUST_SET,
    ROBUST_SETTLE_REVS,
    ROBUST_WUS,
    GuaranteedDesign,
    PerElementUncertainty,
    UncertaintySet,
    analyze_uncertainty,
    fastest_guaranteed_design,
    uncertainty_set,
)
from hhc.controllers.limiters import (
    ClippedHHCAllocator,
    actuator_groups,
    group_peaks,
    limiter_headroom,
)
from hhc.controllers.registry import entry
from hhc.controllers.tmatrix import HHCDesign, TMatrixController
from hhc.core.results import SimulationResult
from hhc.core.simulation import run_bytes, simulate
from hhc.core.steady import steady_blade_outputs
from hhc.errors import InputError, RunError, ScenarioError
from hhc.models import BUILTIN_ROTORS

from .scenario import Scenario, build, scenario_from_dict

__all__ = [
    "RobustChoice",
    "RunResult",
    "robust_choice",
    "run_scenario",
    "summary_text",
    "weighted_residual",
]


@dataclass(frozen=True)
class RunResult(Archived):
    """A scenario, its simulation and the JSON-ready summary (see :func:`run_scenario`).

    Attributes
    ----------
    scenario : Scenario
        What was run.
    simulation : hhc.core.results.SimulationResult
        Time histories and per-revolution results.
    summary : dict
        The summary (:func:`run_scenario`).
    controller_object : object
        The controller after the run (its ``history`` and ``events``).
    elapsed_s : float
        Wall time of build and simulation [s].
    """

    scenario: Scenario
    simulation: Any
    summary: dict
    controller_object: Any = field(default=None, compare=False, repr=False)
    elapsed_s: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.scenario, Scenario):
            raise ScenarioError("RunResult scenario must be a Scenario")
        if not isinstance(self.summary, dict):
            raise ScenarioError("RunResult summary must be a dict")

    # views of the summary, by name
    @property
    def actuators(self) -> str:
        """The actuator set (``[actuators] use``)."""
        return self.scenario.actuators

    @property
    def controller(self) -> str:
        """The controller's registry name."""
        return self.scenario.controller.name

    @property
    def vibration_reduction_percent(self) -> float:
        return self.summary["vibration_reduction_percent"]

    @property
    def baseline_vibration_g(self) -> float:
        return self.summary["baseline_vibration_g"]

    @property
    def final_vibration_g(self) -> float:
        return self.summary["final_vibration_g"]

    @property
    def peak_deflection_deg(self) -> dict:
        return self.summary["peak_deflection_deg"]

    @property
    def steady_peak_deg(self) -> dict:
        return self.summary["steady_peak_deg"]

    @property
    def limit_deg(self) -> dict:
        return self.summary["limit_deg"]

    @property
    def limit_violations(self) -> dict:
        return self.summary["limit_violations"]

    @property
    def total_violations(self) -> int:
        """Revolutions over a limit, summed over the actuator groups."""
        return int(sum(self.limit_violations.values()))

    @property
    def converged_rev(self) -> int | None:
        return self.summary["converged_rev"]

    @property
    def predicted_spectral_radius(self) -> float | None:
        return self.summary["predicted_spectral_radius"]

    @property
    def clipped_updates(self) -> int | None:
        return self.summary["clipped_updates"]

    # -- tables and files --------------------------------------------------------------------
    def to_pandas(self, per: str = "sample"):
        """The simulation's named columns as a DataFrame
        (:meth:`hhc.core.results.SimulationResult.to_pandas`; needs pandas).

        Parameters
        ----------
        per : str, optional
            ``"sample"`` or ``"revolution"``.

        Returns
        -------
        pandas.DataFrame
        """
        return self.simulation.to_pandas(per)

    def _tree(self) -> dict:
        return {
            "scenario": self.scenario.to_dict(complete=True),
            "source": self.scenario.source,
            "summary": self.summary,
            "elapsed_s": self.elapsed_s,
            "simulation": self.simulation._tree(),
        }

    @classmethod
    def from_dict(cls, d: dict) -> RunResult:
        """A run from :meth:`to_dict`'s content (the controller object is not kept).

        Parameters
        ----------
        d : dict
            The content.

        Returns
        -------
        RunResult

        Raises
        ------
        ScenarioError
            If the saved scenario no longer validates (a rotor file or user controller module
            that has moved).
        """
        try:
            scenario = scenario_from_dict(d["scenario"], str(d.get("source", "<saved run>")))
        except ScenarioError as exc:
            raise ScenarioError(f"the saved run's scenario cannot be rebuilt: {exc}") from exc
        return cls(
            scenario,
            SimulationResult.from_dict(d["simulation"]),
            dict(d["summary"]),
            elapsed_s=float(d.get("elapsed_s", 0.0)),
        )


def _radius(f, *args) -> float | None:
    """``f(*args)`` as a float, ``None`` if it is not finite or the analysis refuses it."""
    try:
        x = float(f(*args))
    except InputError:
        return None
    return x if math.isfinite(x) else None


def _loop_radius(controller, dp) -> float | None:
    """The exact per-update radius of a T-matrix HHC's loop on the simulated plant ``dp``
    (:func:`hhc.analysis.loop.loop_spectral_radius`), ``None`` for other controllers."""
    if not isinstance(controller, TMatrixController):
        return None
    return _radius(loop_spectral_radius, dp, controller)


def _final_loop_radius(controller, dp, rho0: float | None, T0) -> float | None:
    """:func:`_loop_radius` after the run: ``rho0`` again when the controller's model is still
    ``T0``, the one ``rho0`` was computed with (a fixed model: the same gains, weights,
    relaxation and timing give the same map, so the same radius), else computed anew."""
    if rho0 is not None and isinstance(controller, TMatrixController):
        T = controller.T_hat
        if T.shape == T0.shape and bool((T == T0).all()):
            return rho0
    return _loop_radius(controller, dp)


def _update_record(scenario: Scenario, controller, note) -> dict:
    """The T-matrix HHC's updates: how many, how many failed and why; a run in which the
    controller never produced a command fails (a RunError, or a ScenarioError when no update
    was even due), and failed updates are noted on stderr (``note``)."""
    history = getattr(controller, "history", None) or []
    status = Counter(str(h["status"]) for h in history)
    ok = status.pop("optimal", 0)
    failed = sum(status.values())
    why = ", ".join(f"{k} x{v}" for k, v in sorted(status.items()))
    name = scenario.controller.name
    if ok == 0 and failed == 0:
        raise ScenarioError(
            f"{scenario.source}: the controller {name!r} made no update in "
            f"{scenario.revolutions} revolutions (settle_revs = "
            f"{scenario.controller.option('settle_revs')}, update_every = "
            f"{scenario.controller.option('update_every')}): run more revolutions"
        )
    if ok == 0:
        raise RunError(
            f"{scenario.source}: the controller {name!r} never produced a command: all {failed} "
            f"updates failed ({why}); the command stayed at its initial value"
        )
    if failed:
        note(
            f"warning: {failed} of {ok + failed} updates of the controller {name!r} failed "
            f"({why}); the command was held at those updates"
        )
    return {"updates": ok + failed, "failed_updates": failed, "failed_update_status": why or None}


def _declared_set(scenario: Scenario, dp) -> UncertaintySet | None:
    """The ``[controller.uncertainty]`` set around the simulated plant's T (``None`` if none)."""
    options = scenario.controller.option("uncertainty")
    if options is None:
        return None
    try:
        return uncertainty_set(options, steady_tmatrix(dp))
    except InputError as exc:
        raise ScenarioError(f"{scenario.source}: [controller.uncertainty] {exc}") from exc


def _uncertainty_fields(report) -> dict:
    """The summary entries of an :class:`~hhc.analysis.uncertainty.UncertaintyReport`."""
    d = report.as_dict()
    return {
        "uncertainty": d["uncertainty"],
        "worst_radius_found": d["worst_radius_found"],
        "guaranteed_radius": d["guaranteed_radius"],
        "guaranteed_phase_tolerance_deg": d["guaranteed_phase_tolerance_deg"],
        "uncertainty_notes": d["notes"],
        "fixed_gain": d["fixed_gain"],  # a singular member's proof, the design-family search
    }


# ----------------------------------------------------------------------------------------------
# [controller] design = "robust": the fastest design of a grid certified over a model set
# ----------------------------------------------------------------------------------------------
def _grid_text() -> str:
    """The grid ``design = "robust"`` searches, e.g. ``alpha 0.1-0.6 x relative wu 0-0.3``."""

    def span(v: tuple) -> str:
        return f"{min(v):g}-{max(v):g}" if len(v) > 1 else f"{v[0]:g}"

    n = len(ROBUST_ALPHAS) * len(ROBUST_WUS) * len(ROBUST_SETTLE_REVS)
    return (
        f"alpha {span(ROBUST_ALPHAS)} x relative wu {span(ROBUST_WUS)} x settle "
        f"{span(ROBUST_SETTLE_REVS)} rev, {n} designs"
    )


def _set_text(uset: UncertaintySet) -> str:
    """The set in a note: its kind and bounds."""
    d = uset.as_dict()
    parts = [d["kind"]]
    for key, fmt in (("phase_deg", "phase +-{} deg"), ("gain", "gain {}"), ("delta", "delta {}")):
        v = d.get(key)
        if v is None:
            continue
        if key == "gain" and isinstance(v, list | tuple) and len(v) == 2 and np.ndim(v) == 1:
            v = f"{v[0]:g}-{v[1]:g}"
        elif isinstance(v, int | float):
            v = f"{v:g}"
        else:
            v = "per element"
        parts.append(fmt.format(v))
    return ", ".join(parts)


@dataclass(frozen=True, eq=False)
class RobustChoice:
    """What ``[controller] design = "robust"`` chose for one plant and set (:func:`robust_choice`).

    Attributes
    ----------
    uncertainty : UncertaintySet
        The set designed against (around the simulated plant's steady T-matrix).
    declared : bool
        ``True``: the run's ``[controller.uncertainty]``; ``False``: the default set
        :data:`hhc.analysis.uncertainty.ROBUST_SET`.
    result : GuaranteedDesign
        :func:`~hhc.analysis.uncertainty.fastest_guaranteed_design` over the grid
        ``ROBUST_*`` (``design`` ``None``: none certified).
    nominal : numpy.ndarray, shape (2p, 2m)
        The simulated plant's steady T-matrix (the set's centre).
    singular : SingularMember or None
        Where none is certified on a per-element set around a square T: a singular rotor of the
        set (:func:`hhc.analysis.fixed_gain.singular_member`), the proof that no
        integral-action gain converges over the set; ``None``: none found or not searched.
    """

    uncertainty: UncertaintySet
    declared: bool
    result: GuaranteedDesign
    nominal: np.ndarray
    singular: SingularMember | None = None

    @property
    def certified(self) -> bool:
        """A design of the grid is proven to converge over the set."""
        return self.result.design is not None

    @property
    def residual(self) -> float | None:
        """The largest fraction of a steady disturbance the winner's fixed point leaves on the
        nominal model (worst direction, :func:`weighted_residual`; ``None``: none certified)."""
        d = self.result.design
        return None if d is None else weighted_residual(d, self.nominal)

    def fields(self, wu_abs: float | None = None) -> dict[str, Any]:
        """The summary entry ``robust_design`` (JSON types).

        Parameters
        ----------
        wu_abs : float, optional
            The winner's absolute ``[controller] wu`` [1/deg^2] on the controller's model
            (``None``: not built, e.g. ``hhc margins``).

        Returns
        -------
        dict
        """
        d = self.result.design
        return {
            "certified": self.certified,
            "uncertainty": self.uncertainty.as_dict(),
            "uncertainty_declared": self.declared,
            "grid": _grid_text(),
            "tried": self.result.tried,
            "alpha": None if d is None else float(d.alpha),
            "wu_relative": None if d is None else float(np.max(d.wu)),
            "wu": wu_abs,
            "settle_revs": None if d is None else int(d.settle_revs),
            "radius_per_rev": self.result.radius_per_rev,
            "guaranteed_radius": self.result.guaranteed_radius,
            "residual_fraction": self.residual,
            "no_integral_gain_proven": self.singular is not None,
        }

    def note(self, wu_abs: float | None = None, *, chosen: bool = True) -> str:
        """Which design was chosen and why, or why none was (worded as strong as shown).

        Parameters
        ----------
        wu_abs : float, optional
            The winner's absolute ``[controller] wu`` [1/deg^2] on the controller's model.
        chosen : bool
            ``True``: the run uses the design (``design = "robust"``); ``False``: name the
            option (a run with ``design = "fixed"`` whose design is not guaranteed).
        """
        where = (
            f"over the {'declared' if self.declared else 'default'} set "
            f"({_set_text(self.uncertainty)})"
        )
        d, r = self.result.design, self.result
        if d is not None:
            wu_rel = float(np.max(d.wu))
            wu = f"relative wu {wu_rel:g}" + (
                "" if wu_abs is None else f" ([controller] wu = {wu_abs:.3g} 1/deg^2)"
            )
            left = self.residual or 0.0
            weighted = (
                f" (a control weight: it converges to a weighted optimum, which leaves up to "
                f"{left:.0%} of a steady disturbance on the nominal model, worst direction)"
                if left > 0.005
                else ""
            )
            what = (
                f"alpha {d.alpha:g}, {wu}, settle {d.settle_revs} rev{weighted}: of the designs "
                f"of the grid ({_grid_text()}) that the certificate proves to converge {where}, "
                f"the one with the smallest control weight, then the fastest (guaranteed radius "
                f"{r.guaranteed_radius:.4g} per update, nominal {r.radius_per_rev:.4g}/rev)"
            )
            if not chosen:
                return (
                    f"[controller] design = 'robust' would choose {what}; or use the identified "
                    "controllers (hhc-rls, hhc-kalman)"
                )
            text = f"design = 'robust' chose {what}"
            if left > 0.1:
                text += (
                    "; no design of the grid with a smaller weight is certified by one "
                    "certificate (subdividing the set, hhc margins --subdivide, may prove one, "
                    "e.g. the defaults); for the full reduction the identified controllers "
                    "(hhc-rls, hhc-kalman) are the remedy"
                )
            return text
        text = (
            f"none of the designs of the grid ({_grid_text()}) is certified to converge {where} "
            "(the certificate is sufficient, not necessary: a design may still converge on "
            "every model)"
        )
        if self.singular is not None:
            text += (
                "; no fixed gain with integral action (wu = 0) can be guaranteed there: proof "
                "by a singular rotor of the set (hhc.analysis.fixed_gain.singular_member)"
            )
        if chosen:
            text = f"design = 'robust': {text}; the run keeps the defaults"
        return f"{text}; {REMEDY}"


def weighted_residual(design: HHCDesign, T: np.ndarray) -> float:
    """The largest fraction of a steady disturbance ``z0`` that a design's fixed point leaves
    on the model ``T``: ``sigma_max(I - T (T' Wz T + Wu)^-1 T' Wz)`` (``T' Wz z + Wu u = 0``
    at convergence; 0 for ``wu = 0`` and a T of full row rank, more for a larger weight).

    Parameters
    ----------
    design : HHCDesign
        The design (relative or absolute weights; a wide T's automatic weight included).
    T : numpy.ndarray, shape (2p, 2m)
        The model (g units per degree).

    Returns
    -------
    float
    """
    d = design.for_model(T)
    W = d.weights(T)
    n_out, n_in = T.shape
    Wz, Wu, _ = W.matrices(n_out, n_in)
    R = np.eye(n_out) - T @ np.linalg.solve(T.T @ Wz @ T + Wu, T.T @ Wz)
    return float(np.linalg.norm(R, 2))


#: :func:`robust_choice` per plant object, set and base design (a sweep asks again per case)
_ROBUST = ObjectMemo(64)


def robust_choice(
    dp: Any, uncertainty: UncertaintySet | None = None, base: HHCDesign | None = None
) -> RobustChoice:
    """The fastest design of the grid ``ROBUST_*`` certified over a set on the plant ``dp``
    (:func:`hhc.analysis.uncertainty.fastest_guaranteed_design`), kept per plant object.

    Parameters
    ----------
    dp : DiscretePlant
        The simulated plant.
    uncertainty : UncertaintySet, optional
        The set around ``dp``'s steady T-matrix (default :data:`ROBUST_SET`).
    base : HHCDesign, optional
        The design whose other fields (``wz``, ``wdu``, ``update_every``, ``average``) are
        kept.

    Returns
    -------
    RobustChoice
    """
    declared = uncertainty is not None
    T = steady_tmatrix(dp)
    uset = uncertainty if uncertainty is not None else uncertainty_set(ROBUST_SET, T)
    b = HHCDesign() if base is None else base
    key = json.dumps(plain({"set": uset.as_dict(), "base": b.as_dict(), "declared": declared}))

    def compute() -> RobustChoice:
        res = fastest_guaranteed_design(dp, uset, base=b)
        sing = None
        if res.design is None and isinstance(uset, PerElementUncertainty):
            if T.shape[0] == T.shape[1]:
                sing = singular_member(T, *uset.bounds(T))
        return RobustChoice(uset, declared, res, T, sing)

    return _ROBUST.get(dp, key, compute)


def _absolute(w: np.ndarray) -> float | tuple[float, ...]:
    """A weight matrix as the registry's ``wu`` / ``wdu`` value (a scalar or a diagonal)."""
    W = np.asarray(w, dtype=float)
    if W.ndim == 0:
        return float(W)
    d = np.diag(W) if W.ndim == 2 else W
    if W.ndim == 2 and not np.allclose(W, np.diag(d), rtol=0.0, atol=0.0):
        raise RunError("design = 'robust' needs diagonal weights")
    if np.all(d == d[0]):
        return float(d[0])
    return tuple(float(x) for x in d)


def _robust_controller(scenario: Scenario, dp, controller, uset: UncertaintySet | None):
    """The controller ``design = "robust"`` builds: the winner of :func:`robust_choice` with
    its relative weights made absolute on the controller's own model (so that the gain is the
    certified design's on that model), or ``controller`` itself where none is certified; and
    the summary entries."""
    choice = robust_choice(dp, uset, HHCDesign.of(controller))
    d = choice.result.design
    wu_abs: float | None = None
    if d is not None:
        T_hat = controller.T_hat
        W = d.for_model(T_hat).weights(T_hat)
        wu, wdu = _absolute(np.asarray(W.Wu)), _absolute(np.asarray(W.Wdu))
        values = {"alpha": d.alpha, "settle_revs": d.settle_revs, "wu": wu, "wdu": wdu}
        opts = scenario.controller.as_dict | values
        spec = dataclasses.replace(scenario.controller, options=tuple(opts.items()), design="fixed")
        controller = build(dataclasses.replace(scenario, controller=spec)).controller
        wu_abs = wu if isinstance(wu, float) else float(max(wu))
    fields = {"design": "robust", "robust_design": choice.fields(wu_abs)}
    return controller, fields, choice.note(wu_abs)


def _design_hint(dp, uset: UncertaintySet, controller, report) -> str | None:
    """Where a fixed design is not guaranteed over a declared set: the note naming
    ``design = "robust"`` if a design of its grid is certified there (``None`` otherwise)."""
    if report.bound.radius < 1.0:
        return None
    choice = robust_choice(dp, uset, HHCDesign.of(controller))
    return choice.note(chosen=False) if choice.certified else None


def _steady_peaks(sim, P) -> dict:
    """Continuous-azimuth peak of the final command's steady position harmonics per group."""
    pl = sim.plant
    return group_peaks(P @ sim.u_history[-1], actuator_groups(pl), pl.n_blades, pl.harmonic)


@single_threaded
def run_scenario(
    scenario: Scenario,
    progress: Callable[[str], None] | None = None,
    *,
    details: bool = True,
) -> RunResult:
    """Build and simulate a scenario.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.
    progress : callable, optional
        Called with a short message at each stage (e.g. print to stderr).
    details : bool, optional
        Also compute the summary entries a sweep row does not report (default): with
        ``False``, ``initial_spectral_radius`` and ``quasi_static_spectral_radius`` are
        ``None`` and ``blade_outputs`` is absent.

    Returns
    -------
    RunResult
        ``summary`` holds (JSON types): ``scenario``, ``title``, ``rotor``, ``mu``,
        ``actuators``, ``controller``, ``harmonic``, ``baseline_vibration_g`` and
        ``final_vibration_g`` (vibration index, mean over the last 10 % of the run),
        ``vibration_reduction_percent``, ``peak_deflection_deg`` (at every instant, from the
        exact actuator positions between samples), ``sampled_peak_deflection_deg`` (at the
        samples only), ``steady_peak_deg`` (the final command's steady position harmonics'
        blade peak, continuous azimuth) and ``limit_deg`` per actuator group [deg, blade
        frame], ``limit_violations`` (revolutions over the limit at some instant, per group),
        ``converged_rev`` (or ``None``), ``revolutions``, ``steps_per_rev``, ``events`` (count),
        the actuator loads at the achieved reduction (the last 10 % of the run, per blade, SI,
        :meth:`hhc.core.results.SimulationResult.actuator_loads`): ``peak_hinge_moment_Nm`` per
        servoflap group, ``peak_pitch_moment_Nm`` (``{"swashplate": ...}``, the pitch-link
        moment, in every run), ``actuator_power_W`` (mean absolute power per blade),
        ``mean_actuator_power_W`` and ``peak_actuator_power_W`` per actuated group and
        ``servoflap_centrifugal_g`` per servoflap group (absent with quasi-static inflow),
        for T-matrix HHC variants ``initial_spectral_radius`` / ``predicted_spectral_radius``
        (the exact per-update radius of the sampled-data loop on the simulated plant,
        :func:`hhc.analysis.loop.loop_spectral_radius`, with the controller's model before /
        after the run; ``None`` otherwise), ``quasi_static_spectral_radius`` (the
        quasi-static value rho(I - alpha (K T + Ku)) after the run) and ``clipped_updates``
        (updates the clipper scaled), ``held_below_limit_deg`` (per actuator group whose
        limiter held the final command -- the steady limiter at its bound or the transition
        governor shortening the last step -- the blade limit less the run's peak [deg]; ``{}``
        when none held, ``None`` without a limiter) and ``limiter_note`` (why and by how much,
        where that headroom exceeds 5 % of the limit; ``None`` otherwise,
        :func:`hhc.controllers.limiters.limiter_headroom`), ``updates``, ``failed_updates`` and
        ``failed_update_status`` (the update attempts, how many failed and their statuses, e.g.
        ``"solver_error x3"``; a run in which every update failed raises
        :class:`~hhc.errors.RunError`), and for the LQG
        ``closed_loop_spectral_radius`` (per sample, the discrete loop with the exact ZOH plant);
        with a ``[controller.uncertainty]`` set also ``uncertainty`` (the set),
        ``worst_radius_found``, ``guaranteed_radius`` (``None``: no finite bound),
        ``guaranteed_phase_tolerance_deg`` and ``uncertainty_notes``
        (:func:`hhc.analysis.uncertainty.analyze_uncertainty` around the simulated plant's T);
        on the periodic plant also ``blade_outputs``: the steady tip twist, tip pitch and tip
        section lift coefficient of every blade against azimuth for the final command
        (:func:`hhc.core.steady.steady_blade_outputs`).
    """

    def note(msg: str) -> None:
        if progress is not None:
            progress(msg)

    if not isinstance(scenario, Scenario):
        raise ScenarioError(f"run_scenario needs a Scenario, got {type(scenario).__name__}")
    # refuse a run too large for the memory budget before the model is built (a lower bound:
    # the histories of one input on three blades; simulate() checks again with the model's sizes)
    check_memory(
        run_bytes(scenario.revolutions, scenario.steps_per_rev, 0, 1, 3),
        f"{scenario.source}: a simulation of {scenario.revolutions} revolutions x "
        f"{scenario.steps_per_rev} steps",
        "run fewer revolutions ([simulation] revolutions) or fewer steps per revolution",
    )
    t0 = time.perf_counter()
    note(f"building {scenario.label}: rotor {Path(scenario.rotor).stem}, {scenario.actuators}")
    plant, dp, controller, disturbance, noise = build(scenario)
    family = entry(scenario.controller.name).hhc_family
    uset = _declared_set(scenario, dp) if family else None
    robust: dict = {}
    if scenario.controller.design == "robust":
        note("choosing the design certified over the model set (design = 'robust')")
        controller, robust, robust_note = _robust_controller(scenario, dp, controller, uset)
        robust["robust_design_note"] = robust_note
        note(f"note: {robust_note}")
    rho0 = _loop_radius(controller, dp) if family and details else None
    T0 = controller.T_hat if rho0 is not None else None  # the model rho0 was computed with
    note(
        f"simulating {scenario.revolutions} revolutions x {dp.steps_per_rev} steps "
        f"(controller {scenario.controller.name})"
    )
    try:
        sim = simulate(
            dp,
            controller,
            revolutions=scenario.revolutions,
            disturbance=disturbance,
            noise=noise,
        )
    except InputError as exc:
        raise ScenarioError(f"{scenario.source}: simulation failed: {exc}") from exc
    counted = family or getattr(controller, "counts_updates", False)  # user controllers too
    updates = _update_record(scenario, controller, note) if counted else None
    rho = _final_loop_radius(controller, dp, rho0, T0) if family else None
    qs = getattr(controller, "quasi_static_spectral_radius", None)
    rho_qs = _radius(qs, dp.tmatrix()) if qs is not None and family and details else None
    checks = getattr(controller, "discrete_checks", None) or {}
    rho_cl = checks.get(dp.dt, {}).get("spectral_radius") if isinstance(checks, dict) else None
    limiter = getattr(controller, "allocator", None)
    clipped = limiter.clip_count if isinstance(limiter, ClippedHHCAllocator) else None
    summary = {
        "scenario": scenario.source,
        "title": scenario.title,
        "rotor": scenario.rotor if scenario.rotor in BUILTIN_ROTORS else Path(scenario.rotor).stem,
        "mu": scenario.flight.mu,
        "actuators": scenario.actuators,
        "controller": scenario.controller.name,
        "plant": scenario.simulated_model,
        "design_model": scenario.design_model,
        "harmonic": plant.harmonic,
        **sim.summary,
        "steady_peak_deg": _steady_peaks(sim, dp.position_map()),
        "initial_spectral_radius": rho0,
        "predicted_spectral_radius": rho,
        "quasi_static_spectral_radius": rho_qs,
        "closed_loop_spectral_radius": rho_cl,
        "clipped_updates": clipped,
        **(updates or {}),
        **robust,
    }
    u_final = getattr(controller, "u_cmd", None)
    held, held_note = limiter_headroom(
        limiter, getattr(controller, "transition", None), u_final, summary["peak_deflection_deg"],
        summary["limit_deg"], dp.steps_per_rev,
    ) if u_final is not None else (None, None)  # fmt: skip
    summary |= {"held_below_limit_deg": held, "limiter_note": held_note}
    if held_note:
        note(f"note: {held_note}")
    if uset is not None:
        note("bounding the loop radius over [controller.uncertainty]")
        report = analyze_uncertainty(dp, HHCDesign.of(controller), uset)
        summary |= _uncertainty_fields(report)
        hint = None if robust else _design_hint(dp, uset, controller, report)
        if hint is not None:
            summary["uncertainty_notes"] = [*summary["uncertainty_notes"], hint]
        for text in summary["uncertainty_notes"]:
            note(f"note: {text}")
    if scenario.simulated_model == "periodic" and details:
        summary["blade_outputs"] = steady_blade_outputs(dp, sim.u_history[-1]).as_dict()
    elapsed = time.perf_counter() - t0
    note(f"done in {elapsed:.2f} s")
    return RunResult(scenario, sim, plain(summary), controller_object=controller, elapsed_s=elapsed)


def _fmt(x, spec: str = ".4g") -> str:
    return "-" if x is None else format(x, spec)


def summary_text(summary: dict) -> str:
    """The readable summary of a run (printed by ``hhc run``).

    Parameters
    ----------
    summary : dict
        :attr:`RunResult.summary`.

    Returns
    -------
    str
    """
    s = summary
    lines = [
        f"scenario   {s['scenario']}" + (f"  ({s['title']})" if s.get("title") else ""),
        f"plant      {s['rotor']}, mu = {s['mu']:g}, {s['actuators']}, {s['harmonic']}/rev, "
        f"{s.get('plant', 'lti')} rotor; controller {s['controller']} (designed on "
        f"{s.get('design_model', 'lti')})",
        f"run        {s['revolutions']} revolutions x {s['steps_per_rev']} steps",
        f"vibration  baseline {_fmt(s['baseline_vibration_g'])} g -> final "
        f"{_fmt(s['final_vibration_g'])} g "
        f"(reduction {_fmt(s['vibration_reduction_percent'], '.2f')} %)",
    ]
    conv = s.get("converged_rev")
    lines.append(
        "converged  "
        + ("no reduction" if conv is None else f"at revolution {conv} (95 % of the reduction)")
    )
    rho0, rho = s.get("initial_spectral_radius"), s.get("predicted_spectral_radius")
    if rho is not None or rho0 is not None:
        lines.append(
            f"rho        exact loop spectral radius per update {_fmt(rho, '.3f')} "
            f"(initial model {_fmt(rho0, '.3f')}; quasi-static "
            f"{_fmt(s.get('quasi_static_spectral_radius'), '.3g')}; < 1 converges)"
        )
    rho_cl = s.get("closed_loop_spectral_radius")
    if rho_cl is not None:
        lines.append(f"rho        sampled closed loop, per step {rho_cl:.4f} (< 1 stable)")
    if "worst_radius_found" in s:
        g, tol = s.get("guaranteed_radius"), s.get("guaranteed_phase_tolerance_deg")
        lines.append(
            f"model set  {s['uncertainty']['kind']}: worst radius found "
            f"{s['worst_radius_found']:.3f}, guaranteed {_fmt(g, '.3f') if g else 'inf'}"
            + ("" if tol is None else f", guaranteed phase tolerance {tol:.1f} deg")
        )
        lines += [f"           note: {n}" for n in s.get("uncertainty_notes", ())]
    lines.append(f"{'actuator':<12} {'peak [deg]':>10} {'limit [deg]':>11} {'violations':>10}")
    for g, peak in s["peak_deflection_deg"].items():
        lim = s["limit_deg"][g]
        n = s["limit_violations"][g]
        flag = "  EXCEEDED" if n else ""
        lines.append(f"{g:<12} {peak:>10.3f} {lim:>11.3f} {n:>10d}{flag}")
    if "actuator_power_W" in s:
        lines.append(
            f"{'loads':<12} {'peak moment':>12} {'power mean|abs| / peak':>24} "
            "(per blade, last 10 % of the run)"
        )
        for g in s["limit_deg"]:
            moment = (
                s["peak_pitch_moment_Nm"]["swashplate"]
                if g == "swashplate"
                else s["peak_hinge_moment_Nm"][g]
            )
            what = "pitch link" if g == "swashplate" else "hinge"
            power = f"{s['actuator_power_W'][g]:.4g} / {s['peak_actuator_power_W'][g]:.4g} W"
            extra = (
                f"  {what}, centrifugal {s['servoflap_centrifugal_g'][g]:.0f} g"
                if g in s["servoflap_centrifugal_g"]
                else f"  {what}"
            )
            lines.append(f"{g:<12} {moment:>9.4g} Nm {power:>24}{extra}")
        if "swashplate" not in s["limit_deg"]:
            lines.append(
                f"{'pitch link':<12} {s['peak_pitch_moment_Nm']['swashplate']:>9.4g} Nm "
                f"{'(held)':>24}"
            )
    if s.get("updates") is not None:
        failed = s.get("failed_updates") or 0
        lines.append(
            f"updates    {s['updates']}"
            + (f" ({failed} failed: {s['failed_update_status']}; command held)" if failed else "")
        )
    if s.get("robust_design_note"):
        lines.append(f"design     {s['robust_design_note']}")
    lines.append(f"events     {s['events']}")
    if s.get("limiter_note"):
        lines.append(f"note       {s['limiter_note']}")
    return "\n".join(lines)
