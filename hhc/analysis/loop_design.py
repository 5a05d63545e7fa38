"""Robust HHC design: relaxation, settle time and control weighting against T-matrix error.

:func:`robust_design` picks the design (:class:`~hhc.controllers.tmatrix.HHCDesign`: ``alpha``,
``settle_revs``, ``update_every``, ``average``, relative ``wu``) that minimises the worst-case
*per-revolution* contraction ``rho^(1/D)`` of the exact lifted loop
(:mod:`hhc.analysis.loop`) over a declared :class:`~hhc.analysis.robustness.ModelUncertainty`, for
one plant or jointly for several (flight conditions, rotors, actuator sets: the worst over all
of them).  The per-revolution radius is the right objective because waiting longer always
lowers the per-update radius; what counts is how many revolutions the loop needs.

Search (exhaustive over a finite :class:`DesignSpace`, then local in alpha)
---------------------------------------------------------------------------
* Timings that give the same loop are evaluated once: without averaging only the period
  ``D = max(update_every, settle_revs + 1)`` matters (represented as ``settle_revs = D - 1,
  update_every = 1``); with averaging the pair (settle, D).
* For every plant and ``wu`` the gains of every sampled model of the phase x gain box
  (``n_phase x n_gain`` incl. corners) are formed once; for every timing and ``alpha`` the
  radii of all those loops come from one batched eigenvalue solve on the reduced lifted plant
  (:func:`hhc.analysis.robustness.radius_map`'s evaluator).
* A ``wu`` is admissible only if the converged loop leaves at most ``residual_max`` of any
  hub disturbance for every sampled model (the 2-norm of
  :meth:`~hhc.analysis.loop.UpdateMap.steady_residual`, independent of alpha and timing):
  control weighting buys phase robustness by biasing the fixed point, and this bounds the
  bias.  With ``wu = 0`` and a square T the converged loop cancels the disturbance whatever
  the model error.
* The best ``alpha`` of each (timing, ``wu``) on the grid is refined by a bounded scalar
  search within one grid step.
* Candidates within ``tie_tolerance`` of the best worst case are taken as equally fast and
  the simplest of them wins: the smallest ``wu`` (least bias), then the shortest period, then
  no averaging.
* The winner is re-evaluated with :func:`hhc.analysis.robustness.worst_case_radius` on every plant
  (finer box grid, local refinement on the full map, and the additive-error ascent when
  ``delta > 0``); those values are the ones reported (lower bounds attained by explicit
  models, module docstring of :mod:`hhc.analysis.robustness`).  When ``delta > 0`` the best
  ``n_verify`` candidates of the box search are re-evaluated this way and the best is kept.

The exact-model optimum (the same search with the model error set to zero) is returned as
the reference for what robustness costs in convergence speed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hhc._validation import FloatArray, check_int, check_real
from hhc.analysis.loop import lift_plant, revolutions_to, steady_tmatrix
from hhc.analysis.robustness import (
    ModelUncertainty,
    RadiusEvaluator,
    WorstCase,
    model_gains,
    model_stack,
    worst_case_radius,
)
from hhc.controllers.tmatrix import HHCDesign
from hhc.errors import InputError

__all__ = [
    "ROBUST_DEFAULTS",
    "DesignSpace",
    "RobustDesign",
    "robust_design",
]

#: Robust defaults of the fixed-gain HHC and the allocation controller: the rounded optimum of
#: :func:`robust_design` jointly over the model CH-47 and the H-34 at mu = 0, 0.1, 0.2 and
#: 0.3, every actuator set, and model errors of +-40 deg uniform phase and x0.9-1.1 gain
#: (``benchmarks/verify_robust_defaults.py --search`` repeats the search and verifies the
#: defaults in compare-like closed loops).  Update every revolution without waiting, half
#: the step to the estimated optimum, no control weighting (:meth:`HHCDesign.for_model` adds
#: the automatic one for a wide T).  They are the toolbox's defaults
#: (:data:`hhc.defaults.HHC_DESIGN`), so this is ``HHCDesign()``.
ROBUST_DEFAULTS = HHCDesign()


def _tuple(name: str, values: Any, check) -> tuple:
    """The distinct entries of a non-empty sequence, each checked by ``check(name, value)``."""
    try:
        vals = tuple(values)
    except TypeError as exc:
        raise InputError(f"{name} must be a non-empty sequence") from exc
    if not vals:
        raise InputError(f"{name} must be a non-empty sequence")
    return tuple(dict.fromkeys(check(f"{name} entry", v) for v in vals))


def _bool(name: str, value: Any) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise InputError(f"{name} must be True or False; got {value!r}")
    return bool(value)


@dataclass(frozen=True)
class DesignSpace:
    """The candidate designs :func:`robust_design` searches.

    Parameters
    ----------
    settle_revs : sequence of int
        Settle revolutions (>= 0).
    update_every : sequence of int
        Minimum revolutions between updates (>= 1).
    average : sequence of bool
        Averaging of the settled revolutions.
    wu : sequence of float
        Relative control weights (>= 0, times ``trace(T' Wz T) / 2m`` of the model).
    alpha : sequence of float
        Grid of relaxation factors in (0, 1].
    refine_alpha : bool
        Refine the best alpha of each (timing, wu) within one grid step.
    """

    settle_revs: Sequence[int] = (0, 1, 2, 3)
    update_every: Sequence[int] = (1, 2, 3)
    average: Sequence[bool] = (False, True)
    wu: Sequence[float] = (0.0, 1e-4, 1e-3, 1e-2, 3e-2, 1e-1)
    alpha: Sequence[float] = tuple(round(0.1 + 0.05 * i, 2) for i in range(19))
    refine_alpha: bool = True

    def __post_init__(self) -> None:
        checks = {
            "settle_revs": lambda n, v: check_int(n, v, 0),
            "update_every": lambda n, v: check_int(n, v, 1),
            "average": _bool,
            "wu": lambda n, v: check_real(n, v, lo=0.0),
            "alpha": lambda n, v: check_real(n, v, lo=0.0, hi=1.0, lo_open=True),
        }
        for key, check in checks.items():
            object.__setattr__(self, key, _tuple(key, getattr(self, key), check))
        object.__setattr__(self, "alpha", tuple(sorted(self.alpha)))
        _bool("refine_alpha", self.refine_alpha)

    def timings(self) -> list[tuple[int, int, bool]]:
        """The distinct loops of the space as canonical ``(settle_revs, update_every,
        average)``, shortest period first."""
        seen: dict[tuple, tuple[int, int, bool]] = {}
        for s in self.settle_revs:
            for ue in self.update_every:
                for avg in self.average:
                    D = max(ue, s + 1)
                    if avg and D > s + 1:
                        key, canon = (D, s, True), (s, D, True)
                    else:
                        key, canon = (D, D - 1, False), (D - 1, 1, False)
                    seen.setdefault(key, canon)
        return sorted(seen.values(), key=lambda c: (max(c[1], c[0] + 1), c[2], c[0]))


@dataclass(frozen=True, eq=False)
class RobustDesign:
    """Result of :func:`robust_design`.

    Attributes
    ----------
    design : the chosen design
    uncertainty : the declared model-error set
    worst : one :class:`~hhc.analysis.robustness.WorstCase` per plant for ``design`` (verified)
    nominal_radius : per plant, the radius per update of ``design`` with the exact model
    exact_optimum : the design minimising the worst (over plants) per-revolution radius with
        the exact model, searched over the same space
    exact_optimum_nominal : per plant, its radius per update with the exact model
    exact_optimum_worst : per plant, its worst case over ``uncertainty`` (verified)
    candidates : one row per (timing, wu) searched: timing, wu, best alpha, worst
        per-revolution radius of the box search, worst steady residual, admissible
    evaluations : number of loops whose radius the search computed
    """

    design: HHCDesign
    uncertainty: ModelUncertainty
    worst: tuple[WorstCase, ...]
    nominal_radius: tuple[float, ...]
    exact_optimum: HHCDesign
    exact_optimum_nominal: tuple[float, ...]
    exact_optimum_worst: tuple[WorstCase, ...]
    candidates: tuple[dict[str, Any], ...]
    evaluations: int

    @property
    def worst_per_revolution(self) -> float:
        """Largest per-revolution radius of ``design`` over the plants and the set."""
        return max(w.per_revolution for w in self.worst)

    def speed(self, factor: float = 10.0) -> dict[str, float]:
        """Asymptotic revolutions to shrink the error by ``factor``, over the worst plant.

        Parameters
        ----------
        factor : float
            Reduction factor > 1.

        Returns
        -------
        dict
            ``robust_nominal`` and ``robust_worst`` (the robust design with the exact model and
            at its worst model error), ``optimum_nominal`` and ``optimum_worst`` (the
            exact-model optimum likewise); at least one update period each, ``inf`` where the
            loop diverges.
        """
        D, Do = self.design.period, self.exact_optimum.period
        return {
            "robust_nominal": max(revolutions_to(r, D, factor) for r in self.nominal_radius),
            "robust_worst": max(w.revolutions_to(factor) for w in self.worst),
            "optimum_nominal": max(
                revolutions_to(r, Do, factor) for r in self.exact_optimum_nominal
            ),
            "optimum_worst": max(w.revolutions_to(factor) for w in self.exact_optimum_worst),
        }

    def as_dict(self) -> dict[str, Any]:
        def num(x: float) -> float | None:
            return x if math.isfinite(x) else None

        return {
            "design": self.design.as_dict(),
            "uncertainty": {
                "phase_deg": self.uncertainty.phase_deg,
                "gain": list(self.uncertainty.gain),
                "delta": self.uncertainty.delta,
            },
            "worst": [w.as_dict() for w in self.worst],
            "nominal_radius": list(self.nominal_radius),
            "exact_optimum": self.exact_optimum.as_dict(),
            "exact_optimum_nominal": list(self.exact_optimum_nominal),
            "exact_optimum_worst": [w.as_dict() for w in self.exact_optimum_worst],
            "revolutions_per_decade": {k: num(v) for k, v in self.speed(10.0).items()},
            "candidates": list(self.candidates),
            "evaluations": self.evaluations,
        }


class _Case:
    """One plant of the search: its model, lifted plants (per timing) and sampled gains."""

    def __init__(self, plant: Any, T: FloatArray) -> None:
        self.plant = plant
        self.T = T
        self._evaluators: dict[tuple[int, int, bool], RadiusEvaluator] = {}

    def evaluator(self, timing: tuple[int, int, bool]) -> RadiusEvaluator:
        if timing not in self._evaluators:
            d = HHCDesign(settle_revs=timing[0], update_every=timing[1], average=timing[2])
            self._evaluators[timing] = RadiusEvaluator(lift_plant(self.plant, **d.timing))
        return self._evaluators[timing]


def _gains_and_residual(
    case: _Case, wu: float, phis: FloatArray, gs: FloatArray
) -> tuple[FloatArray, FloatArray, float] | None:
    design = HHCDesign(wu=wu)
    models = model_stack(case.T, phis, gs)
    try:
        K, Ku = model_gains(design, models)
    except InputError:
        return None  # e.g. a wide T without control weighting
    Ts = steady_tmatrix(case.plant)
    F = K @ Ts + Ku
    R = np.eye(Ts.shape[0]) - Ts @ np.linalg.solve(F, K)
    residual = float(np.max(np.linalg.norm(R, 2, axis=(1, 2))))
    return K, Ku, residual


def _search(
    cases: list[_Case],
    uncertainty: ModelUncertainty,
    space: DesignSpace,
    residual_max: float,
    n_phase: int,
    n_gain: int,
) -> tuple[list[dict[str, Any]], int]:
    from scipy.optimize import minimize_scalar

    phis, gs = uncertainty.box(n_phase, n_gain)
    rows: list[dict[str, Any]] = []
    count = 0
    for wu in space.wu:
        data = [_gains_and_residual(c, wu, phis, gs) for c in cases]
        residual = max((math.inf if d is None else d[2]) for d in data)
        admissible = residual <= residual_max
        for timing in space.timings():
            D = max(timing[1], timing[0] + 1)
            row = {
                "settle_revs": timing[0],
                "update_every": timing[1],
                "average": timing[2],
                "period_revs": D,
                "wu": wu,
                "residual": residual if math.isfinite(residual) else None,
                "admissible": admissible,
                "alpha": None,
                "worst_per_revolution": None,
            }
            rows.append(row)
            if not admissible:
                continue
            evs = [c.evaluator(timing) for c in cases]

            def worst(alpha: float, evs=evs, data=data) -> float:
                return max(
                    float(np.max(ev.radii(d[0], d[1], alpha)))
                    for ev, d in zip(evs, data, strict=True)
                )

            grid = np.array(space.alpha)
            vals = np.array([worst(a) for a in grid])
            count += grid.size * phis.size * len(cases)
            i = int(np.argmin(vals))
            a_best, v_best = float(grid[i]), float(vals[i])
            if space.refine_alpha and grid.size > 1:
                lo = float(grid[i - 1]) if i > 0 else max(grid[0] - (grid[1] - grid[0]), 1e-3)
                hi = float(grid[i + 1]) if i + 1 < grid.size else 1.0
                if hi > lo:
                    res = minimize_scalar(
                        worst, bounds=(lo, hi), method="bounded", options={"xatol": 1e-3}
                    )
                    count += int(res.nfev) * phis.size * len(cases)
                    if res.fun < v_best:
                        a_best, v_best = float(res.x), float(res.fun)
            row["alpha"] = a_best
            row["worst_per_revolution"] = v_best ** (1.0 / D)
    return rows, count


def _design_of(row: dict[str, Any]) -> HHCDesign:
    return HHCDesign(
        alpha=min(1.0, float(row["alpha"])),
        settle_revs=row["settle_revs"],
        update_every=row["update_every"],
        average=row["average"],
        wu=row["wu"],
    )


def _ranked(rows: list[dict[str, Any]], tie: float) -> list[dict[str, Any]]:
    """Admissible rows, best first: those within ``tie`` of the best worst-case
    per-revolution radius come first, simplest first (smaller wu, shorter period, no
    averaging), then the rest by their worst case."""
    ok = [r for r in rows if r["admissible"] and r["worst_per_revolution"] is not None]
    if not ok:
        raise InputError(
            "no admissible design: every wu leaves more than residual_max of the disturbance "
            "(or makes the Hessian singular); add smaller wu values or raise residual_max"
        )
    best = min(r["worst_per_revolution"] for r in ok)
    return sorted(
        ok,
        key=lambda r: (
            r["worst_per_revolution"] > best + tie,
            r["wu"] if r["worst_per_revolution"] <= best + tie else 0.0,
            r["period_revs"] if r["worst_per_revolution"] <= best + tie else 0,
            r["average"],
            r["worst_per_revolution"],
        ),
    )


def robust_design(
    plants: Any,
    uncertainty: ModelUncertainty | None = None,
    *,
    models: Sequence[Any] | None = None,
    space: DesignSpace | None = None,
    residual_max: float = 0.05,
    n_phase: int = 5,
    n_gain: int = 3,
    n_verify: int = 3,
    tie_tolerance: float = 0.01,
) -> RobustDesign:
    """The design minimising the worst-case per-revolution radius of the exact loop.

    Parameters
    ----------
    plants : DiscretePlant or sequence of them (any plant with lifted maps)
        The design must hold on all of them jointly.
    uncertainty : ModelUncertainty, optional
        Declared model-error set (default +-40 deg, x0.9-1.1, no additive error).
    models : sequence of array_like (2p, 2m), optional
        The nominal model of each plant the errors apply to (g units per degree); default
        each plant's steady T-matrix.
    space : DesignSpace, optional
        Candidates (default :class:`DesignSpace()`).
    residual_max : float
        Largest admissible fraction of any hub disturbance left by the converged loop, for
        every sampled model error (in (0, 1)).
    n_phase, n_gain : int
        Box samples per axis during the search (corners included).
    n_verify : int
        Candidates re-evaluated with the additive error when ``uncertainty.delta > 0``.
    tie_tolerance : float
        Candidates whose worst-case per-revolution radius is within this of the best count as
        equally fast; among them the simplest wins (smaller ``wu``, i.e. less bias of the
        converged loop, then the shorter period, then no averaging), in [0, 0.1].

    Returns
    -------
    RobustDesign
    """
    plist = list(plants) if isinstance(plants, list | tuple) else [plants]
    if not plist:
        raise InputError("plants must contain at least one plant")
    unc = ModelUncertainty() if uncertainty is None else uncertainty
    if not isinstance(unc, ModelUncertainty):
        raise InputError(f"uncertainty must be a ModelUncertainty; got {type(unc)!r}")
    space = DesignSpace() if space is None else space
    if not isinstance(space, DesignSpace):
        raise InputError(f"space must be a DesignSpace; got {type(space).__name__}")
    residual_max = check_real(
        "residual_max", residual_max, lo=0.0, hi=1.0, lo_open=True, hi_open=True
    )
    tie = check_real("tie_tolerance", tie_tolerance, lo=0.0, hi=0.1)
    if models is None:
        Ts = [steady_tmatrix(p) for p in plist]
    else:
        Ts = [np.asarray(T, dtype=float) for T in models]
        if len(Ts) != len(plist):
            raise InputError(f"models must give one T per plant ({len(plist)}); got {len(Ts)}")
    cases = [_Case(p, T) for p, T in zip(plist, Ts, strict=True)]

    rows, count = _search(cases, unc, space, residual_max, n_phase, n_gain)
    ranked = _ranked(rows, tie)
    top = ranked[: max(1, int(n_verify))] if unc.delta > 0 else ranked[:1]
    best = None
    for row in top:
        d = _design_of(row)
        wcs = tuple(worst_case_radius(c.plant, d, unc, c.T) for c in cases)
        count += sum(w.evaluations for w in wcs)
        score = max(w.per_revolution for w in wcs)
        if best is None or score < best[0] - 1e-9:
            best = (score, d, wcs)
    assert best is not None
    _, design, worst = best

    point = ModelUncertainty(0.0, (1.0, 1.0), 0.0)
    rows0, c0 = _search(cases, point, space, residual_max, 1, 1)
    count += c0
    optimum = _design_of(_ranked(rows0, tie)[0])
    opt_worst = tuple(worst_case_radius(c.plant, optimum, unc, c.T) for c in cases)
    count += sum(w.evaluations for w in opt_worst)
    return RobustDesign(
        design=design,
        uncertainty=unc,
        worst=worst,
        nominal_radius=tuple(w.nominal_radius for w in worst),
        exact_optimum=optimum,
        exact_optimum_nominal=tuple(w.nominal_radius for w in opt_worst),
        exact_optimum_worst=opt_worst,
        candidates=tuple(rows),
        evaluations=count,
    )
