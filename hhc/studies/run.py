"""Running a scenario: :func:`run_scenario` builds it, simulates it and summarises the result.

The summary (:attr:`RunResult.summary`, plain JSON types) is the one result format of every
closed loop the toolbox runs: ``hhc run`` prints it, :func:`hhc.compare` and :func:`hhc.sweep`
collect it per case.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hhc._archive import Archived, plain
from hhc._limits import check_memory
from hhc._threads import single_threaded
from hhc.analysis.loop import loop_spectral_radius, steady_tmatrix
from hhc.analysis.uncertainty import UncertaintySet, analyze_uncertainty, uncertainty_set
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

__all__ = ["RunResult", "run_scenario", "summary_text"]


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
    rho0 = _loop_radius(controller, dp) if family and details else None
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
    rho = _loop_radius(controller, dp) if family else None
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
        summary |= _uncertainty_fields(analyze_uncertainty(dp, HHCDesign.of(controller), uset))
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
    lines.append(f"events     {s['events']}")
    if s.get("limiter_note"):
        lines.append(f"note       {s['limiter_note']}")
    return "\n".join(lines)
