"""Convergence margins of a scenario's HHC loop against model error (``hhc margins``).

For each actuator set, the scenario's T-matrix controller (``hhc``, ``hhc-clipped``,
``hhc-rls`` with its estimate frozen, ``hhc-kalman``, ``allocation`` in its unconstrained
region) is analysed on the plant the scenario simulates (:func:`hhc.studies.scenario.plant_of`)
with the exact sampled-data loop map (:mod:`hhc.analysis.loop`):

* the loop radius of the controller as built (its model, including any declared
  ``model_phase_deg`` / ``model_gain`` error and the LTI-vs-periodic difference when the design
  model is not the simulated plant): the ``predicted_spectral_radius`` of ``hhc run``;
* the margins of the design: the largest uniform phase error and the gain-error range of the
  model, relative to the simulated plant's T-matrix, for which the loop still converges
  (:func:`~hhc.analysis.robustness.convergence_margins`);
* the worst-case radius over a declared set of model errors, uniform phase +-phi, gain
  [g1, g2] and a norm-bounded additive error ||dT|| <= delta ||T||
  (:func:`~hhc.analysis.robustness.worst_case_radius`, a lower bound of the supremum attained by the
  model it returns);
* optionally the radius over the phase-error x gain-error plane
  (:func:`~hhc.analysis.robustness.radius_map`) for :func:`hhc.plotting.loop.radius_map_plot`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from hhc._archive import plain
from hhc.analysis.loop import loop_spectral_radius, steady_tmatrix
from hhc.analysis.robustness import (
    ModelUncertainty,
    convergence_margins,
    radius_map,
    worst_case_radius,
)
from hhc.analysis.uncertainty import UncertaintySet, analyze_uncertainty
from hhc.controllers.tmatrix import HHCDesign, TMatrixController
from hhc.errors import ScenarioError

from .run import robust_choice
from .scenario import Scenario, build, plant_of

__all__ = ["MarginsResult", "margins", "margins_table"]

#: the controllers whose loop the analysis describes (the T-matrix HHC family)
HHC_FAMILY = ("hhc", "hhc-clipped", "hhc-rls", "hhc-kalman", "allocation")


@dataclass(frozen=True)
class ActuatorMargins:
    """The analysis of one actuator set (see :func:`margins`).

    Parameters
    ----------
    actuators : str
        The actuator set.
    design : dict
        The controller's design (:meth:`hhc.controllers.tmatrix.HHCDesign.as_dict`).
    loop_radius : float
        Radius per update of the controller as built, on the simulated plant.
    margins : hhc.analysis.robustness.ConvergenceMargins
        Phase margin and gain range of the design.
    worst : hhc.analysis.robustness.WorstCase
        Worst case over the declared set.
    radius_map : hhc.analysis.robustness.RadiusMap or None
        The map, if asked.
    bounds : hhc.analysis.uncertainty.UncertaintyReport or None
        Worst case found, guaranteed bound and guaranteed phase tolerance over the declared
        uncertainty set (:func:`~hhc.analysis.uncertainty.analyze_uncertainty`), if one was
        declared (``hhc margins --uncertainty``).
    robust : hhc.studies.run.RobustChoice or None
        Where the design is not guaranteed over that set: what ``[controller] design =
        "robust"`` would choose there (:func:`hhc.studies.run.robust_choice`).
    """

    actuators: str
    design: dict
    loop_radius: float
    margins: Any
    worst: Any
    radius_map: Any = None
    bounds: Any = None
    robust: Any = None

    @property
    def robust_note(self) -> str | None:
        """The note naming ``design = "robust"`` (or why it does not help), if computed."""
        if self.robust is None:
            return None
        return self.robust.note(chosen=False) if self.robust.certified else self.robust.note()

    def as_dict(self) -> dict:
        """JSON-ready form (non-finite numbers become ``None``)."""
        w = self.worst
        return plain(
            {
                "actuators": self.actuators,
                "design": self.design,
                "loop_radius": self.loop_radius,
                "loop_radius_per_revolution": self.loop_radius ** (1.0 / self.margins.period),
                "margins": self.margins.as_dict(),
                "worst_case": w.as_dict() | {"revolutions_per_decade": w.revolutions_to(10.0)},
                "radius_map": None if self.radius_map is None else self.radius_map.as_dict(),
                **({} if self.bounds is None else self.bounds.as_dict()),
                **(
                    {}
                    if self.robust is None
                    else {
                        "robust_design": self.robust.fields(),
                        "robust_design_note": self.robust_note,
                    }
                ),
            }
        )


@dataclass(frozen=True)
class MarginsResult:
    """:func:`margins` of a scenario, one :class:`ActuatorMargins` per actuator set.

    Parameters
    ----------
    scenario : Scenario
        The base scenario.
    uncertainty : hhc.analysis.robustness.ModelUncertainty
        The declared set of model errors.
    results : tuple of ActuatorMargins
        Per actuator set.
    """

    scenario: Scenario
    uncertainty: Any
    results: tuple[ActuatorMargins, ...] = field(default=())

    def as_dict(self) -> dict:
        """JSON-ready form: the plant, the declared set and each actuator set's analysis."""
        u, s = self.uncertainty, self.scenario
        return {
            "scenario": s.label,
            "rotor": s.rotor,
            "mu": s.flight.mu,
            "plant": s.simulated_model,
            "design_model": s.design_model,
            "controller": s.controller.name,
            "uncertainty": {"phase_deg": u.phase_deg, "gain": list(u.gain), "delta": u.delta},
            "results": [r.as_dict() for r in self.results],
        }


def margins(
    scenario: Scenario,
    *,
    actuators: Sequence[str] | None = None,
    uncertainty=None,
    with_map: bool = False,
    bounds: UncertaintySet | None = None,
    subdivide: bool = False,
    max_leaves: int = 64,
    progress: Callable[[str], None] | None = None,
) -> MarginsResult:
    """Convergence margins of the scenario's HHC loop for each actuator set (module docstring).

    Parameters
    ----------
    scenario : Scenario
        The scenario; its controller must be one of the T-matrix HHC family
        (:data:`HHC_FAMILY`).
    actuators : sequence of str, optional
        Actuator sets to analyse (default the scenario's).
    uncertainty : hhc.analysis.robustness.ModelUncertainty, optional
        The declared set (default +-40 deg, x0.9-1.1, no additive error: the set the robust
        defaults are chosen for).
    bounds : hhc.analysis.uncertainty.UncertaintySet, optional
        A declared uniform, per-element or norm-bounded set: each actuator set's result then
        also holds the worst radius found over it, the guaranteed bound (valid for every model
        of the set) and the largest guaranteed phase error (``worst_radius_found``,
        ``guaranteed_radius``, ``guaranteed_phase_tolerance_deg`` of its JSON).
    subdivide : bool, optional
        Where one certificate leaves the bound over ``bounds`` undecided, split the set into
        boxes, worst first (:mod:`hhc.analysis.subdivision`; slower: up to a minute of
        processor time per undecided actuator set).
    max_leaves : int, optional
        The subdivision's budget of boxes (>= 1).
    with_map : bool, optional
        Also compute the 41 x 41 radius map over phase -90..90 deg x gain 0.5..1.5.
    progress : callable, optional
        Called with a line of text per actuator set.

    Returns
    -------
    MarginsResult

    Raises
    ------
    ScenarioError
        If the controller is not of the HHC family or an actuator set is unknown.
    """
    if not isinstance(scenario, Scenario):
        raise ScenarioError(f"margins needs a Scenario, got {type(scenario).__name__}")
    if scenario.controller.name not in HHC_FAMILY:
        raise ScenarioError(
            f"{scenario.source}: [controller] name = {scenario.controller.name!r}: margins "
            f"describe the T-matrix HHC loop; use one of {', '.join(HHC_FAMILY)}"
        )
    unc = ModelUncertainty() if uncertainty is None else uncertainty
    if not isinstance(unc, ModelUncertainty):
        raise ScenarioError(f"uncertainty must be a ModelUncertainty; got {type(unc).__name__}")
    sets = (scenario.actuators,) if actuators is None else tuple(actuators)
    out = []
    for act in sets:
        s = scenario.with_values({"actuators.use": act}) if act != scenario.actuators else scenario
        _, dp = plant_of(s)
        ctl = build(s).controller
        if not isinstance(ctl, TMatrixController):
            raise ScenarioError(f"{s.source}: the controller is not a T-matrix HHC")
        design = HHCDesign.of(ctl)
        T = steady_tmatrix(dp)
        rho = loop_spectral_radius(dp, ctl)
        cm = convergence_margins(dp, design, T)
        wc = worst_case_radius(dp, design, unc, T)
        rmap = radius_map(dp, design, T) if with_map else None
        rep = (
            None
            if bounds is None
            else analyze_uncertainty(
                dp, design, bounds, T, subdivide=subdivide, max_leaves=max_leaves
            )
        )
        # not guaranteed over the declared set: what design = "robust" would choose there
        robust = (
            robust_choice(dp, bounds, design)
            if rep is not None and bounds is not None and not rep.bound.radius < 1.0
            else None
        )
        am = ActuatorMargins(act, design.as_dict(), rho, cm, wc, rmap, rep, robust)
        out.append(am)
        if progress is not None:
            progress(
                f"{act}: loop radius {rho:.3f}, phase margin {cm.max_phase_error_deg:.1f} deg, "
                f"worst case {wc.radius:.3f}"
                + ("" if rep is None else f", guaranteed {_num(rep.bound.radius)}")
            )
            for text in () if rep is None else rep.notes:
                progress(f"{act}: {text}")
            if am.robust_note is not None:
                progress(f"{act}: {am.robust_note}")
    return MarginsResult(scenario, unc, tuple(out))


def _num(x: float, fmt: str = ".3f") -> str:
    return format(x, fmt) if math.isfinite(x) else "inf"


def margins_table(result: MarginsResult) -> str:
    """Plain-text table of a :func:`margins` result.

    Parameters
    ----------
    result : MarginsResult
        The analysis.

    Returns
    -------
    str
    """
    s, u = result.scenario, result.uncertainty
    lines = [
        f"{s.rotor}, mu = {s.flight.mu:g}, controller {s.controller.name} on the "
        f"{s.simulated_model} plant (designed on the {s.design_model} model)",
        f"declared model error: phase +-{u.phase_deg:g} deg, gain x{u.gain[0]:g}-{u.gain[1]:g}"
        + (f", ||dT|| <= {u.delta:g} ||T||" if u.delta else ""),
        "",
        f"{'actuators':<11} {'alpha':>5} {'period':>6} {'rho loop':>8} {'rho exact':>9} "
        f"{'phase margin':>14} {'gain range':>13} {'worst rho':>9} {'per rev':>7} "
        f"{'rev/decade':>10}  worst model",
    ]
    for r in result.results:
        cm, wc = r.margins, r.worst
        lo, hi = cm.gain
        lines.append(
            f"{r.actuators:<11} {r.design['alpha']:5.2f} {cm.period:6d} {r.loop_radius:8.3f} "
            f"{cm.nominal_radius:9.3f} {-cm.phase_deg[0]:+6.1f}/{cm.phase_deg[1]:+6.1f} "
            f"{_num(lo, '.2f'):>6}-{_num(hi, '.2f'):<6} {wc.radius:9.3f} "
            f"{wc.per_revolution:7.3f} {_num(wc.revolutions_to(10.0), '.1f'):>10}  "
            f"{wc.phase_deg:+.0f} deg x{wc.gain:.2f}"
        )
    reps = [r for r in result.results if r.bounds is not None]
    if reps:
        u2 = reps[0].bounds.uncertainty
        lines += [
            "",
            "declared set for the bounds: "
            + ", ".join(f"{k} {v}" for k, v in u2.as_dict().items()),
            f"{'actuators':<11} {'worst found':>11} {'guaranteed':>10} {'phase tol':>9}",
        ]
        for r in reps:
            b = r.bounds
            tol = b.phase_tolerance_deg
            lines.append(
                f"{r.actuators:<11} {b.worst.radius:11.3f} {_num(b.bound.radius):>10} "
                f"{_num(tol, '.1f') if tol is not None else '-':>9}"
            )
            lines += [f"  {r.actuators}: {n}" for n in b.notes]
            if r.robust_note is not None:
                lines.append(f"  {r.actuators}: {r.robust_note}")
    lines.append(
        "rho loop: the controller as built on the simulated plant (predicted_spectral_radius); "
        "rho exact: the design with the plant's own T; margins: largest model errors (phase at "
        "gain 1, gain at phase 0) that still converge; worst rho: over the declared set, a lower "
        "bound attained by the worst model (< 1: every model found converges)"
    )
    return "\n".join(lines)
