"""Flap-limited convex allocation of HHC inputs (one QP/SOCP per HHC update).

At each HHC update the allocator chooses the input increment ``du`` minimising

    J(du) = ||Wz^{1/2} (z_meas + T du)||^2 + (u + du)' Wu (u + du) + du' Wdu du,   u = u_curr,

subject to, for every actuator group g, every blade and every azimuth,

    |delta_g(psi)| <= limit_g,     delta_g = H(psi) (u + du)_g + trim_g(psi)        (position)
    |H(psi) du_g|  <= rate_g                                                    (optional rate)

with ``H = hhc.core.bladeframe.blade_deflection_matrix`` (conventions in ``docs/conventions.md``:
``(u)_g = [x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns]`` for the group's actuator).

Two convex forms of the semi-infinite constraint are provided:

``constraint="sampled"`` (default)
    Linear constraints at ``n_azimuth`` equispaced azimuths (for every blade; rows that coincide
    because the blades see the same signal are dropped), with the limit divided by
    ``c = sampling_error_factor(N + 1, n_azimuth)``.  ``delta`` is a trigonometric polynomial of
    degree ``N + 1`` (trim 0 and 1/rev, fixed-frame N/rev -> (N-1), N, (N+1)/rev in the blade), and
    for such a polynomial the Bernstein-Szego inequality gives
    ``max_psi |delta| <= sec((N+1) pi / n_azimuth) * max_k |delta(psi_k)|``, so enforcing
    ``|delta(psi_k)| <= limit / c`` guarantees the continuous-azimuth limit.  The default
    ``n_azimuth = 12 (N + 1)`` (48 for N = 3, 60 for N = 4) makes the bound the same for every N:
    ``c = sec(pi / 12) = sec(15 deg) = 1.0353``, i.e. the sampled limit is 3.41 % below the true
    one.
    ``tighten=False`` imposes the samples only (an *outer* approximation: the continuous peak
    may then exceed the limit by up to the factor ``c``).

``constraint="cone"``
    The conservative sum-of-amplitudes bound ``max|trim| + A_{N-1} + A_N + A_{N+1} <= limit``,
    where each amplitude is the 2-norm of a 2x6 linear map of ``(u + du)_g`` (second-order cones;
    ``max|trim| = |trim_0| + hypot(trim_c, trim_s)``).  It is exact only when the three blade
    harmonics peak at the same azimuth and never violates the limit.  The maps are the rows of
    ``hhc.core.bladeframe.rotating_frame_matrix`` (amplitudes are the same for every blade).  It is
    faster than 'sampled' (3 small cones instead of 2 n_azimuth rows per group) but costs much
    more authority.

Hold ripple (``ActuatorGroup.ripple = eps > 0``)
    Both forms bound the steady N/rev *position harmonics* ``v``, the positions at the samples.
    Between samples the held command's staircase keeps the servo moving: in steady state the
    deflection at ``t = t_j + tau`` is exactly ``trim + Re{omega(tau) Z_v(t)}``
    (:class:`hhc.core.intersample.HoldEnvelope`), with ``Z_v`` the complex blade signal of
    ``v`` (``Re Z_v`` the ideal N/rev deflection) and
    ``|Z_v(t)| <= A_{N-1} + A_N + A_{N+1}`` (the blade amplitudes of the cone form).  So
    ``max_t |delta(t)| <= max_psi |trim + Re Z_v| + eps (A_{N-1} + A_N + A_{N+1})``: the sampled
    rows become ``|delta(psi_k)| + (eps / c) sum A <= limit / c`` (three amplitude cones per
    group), the cone form's bound ``(limit - max|trim|) / (1 + eps)``.  The default 10/rev
    servoflap at 64 steps per revolution has ``eps = 0.00285``; the transient after an update
    is the business of :class:`hhc.controllers.limiters.TransitionGovernor`.

Load limits (:class:`BladeLoadLimit`, ``load_limits=``)
    Any blade load that is linear in the command at the N/rev steady state -- a servoflap
    hinge moment, a flap rate -- is, on blade q, a trigonometric polynomial
    ``l_q(psi) = Re sum_f (C_qf v + O_qf) e^{i nu_f psi}`` of the same degree ``N + 1``
    (``v`` the allocator's inputs, ``O`` a constant part such as the trim's).  Its limit
    ``|l_q(psi)| <= L`` is posed as the deflection limit is: in the sampled form linear rows at
    the ``n_azimuth`` samples of every blade with ``L / c`` (the same Bernstein-Szego factor,
    so the continuous-azimuth limit is guaranteed), in the cone form
    ``sum_f |C_qf v| <= L - sum_f |O_qf|`` per blade (second-order cones).  They join the one
    cvxpy statement (so both solve paths and :meth:`FlapLimitedAllocator.max_feasible_scale`).
    The hold ripple is not added to them: they bound the steady N/rev positions' loads.

Note on ordering: the cone set is contained in the *exact* feasible set, which is contained in
the un-tightened sampled set, so ``J_cone >= J_exact >= J_sampled(tighten=False)``.  The tightened
sampled set is also inside the exact set, and neither of cone / tightened-sampled contains the
other (a pure N/rev command is exact in the cone form but tightened by ``c`` when sampled).

Implementation: the cvxpy problem is built at run time, once per structure (shape, groups'
indices, rate and ripple, constraint form, azimuth samples, the ``extra_constraints`` hook), DPP
(asserted), with ``cp.Parameter`` for the data that change per update: ``u_curr`` and the
*normalised* ``z_w = Wz^{1/2} z / sqrt(kappa)``, ``T_w = Wz^{1/2} T / sqrt(kappa)``, ``g = Wu u /
kappa``, ``R_w = ((Wu + Wdu) / kappa)^{1/2}``, where ``kappa`` is the mean eigenvalue of the
Hessian ``T' Wz T + Wu + Wdu``; and for those fixed per allocator: each group's limit, trim and
rate, so allocators that differ only in them (the cases of a sweep) share one problem.  The
normalisation makes the solver's objective O(1) whatever the units (with raw CT ~ 1e-4
Clarabel's absolute tolerances would otherwise stop at a wrong point and still report
'optimal'); it does not change the minimiser.
Two solve paths give the same answer to solver tolerance:

* ``solve_parametric``: ``prob.solve(solver=cp.CLARABEL)`` (cvxpy re-applies the parameters);
* ``solve_compiled``: Clarabel's data ``(P, q, A, b)`` are cvxpy's compilation of the same
  statement (``problem.get_problem_data(solver=cp.CLARABEL)``): its affine map from the
  parameters is read once per problem structure and cached (:class:`_CompiledMap`), the
  ``sum_squares`` auxiliaries eliminated exactly, so each update forms ``P``, ``q`` and ``b``
  with a few small matrix products and calls ``clarabel.DefaultSolver`` (its data updated in
  place where Clarabel allows it).  A constraint added to the statement
  (``extra_constraints``) therefore reaches both paths; there is no second formulation.

``solve`` uses the compiled path unless ``compiled=False`` (``self.compiled`` tells which).

Exact answers: the cost is strictly convex in ``du``, so a point that satisfies the KKT
conditions is *the* optimum.  With every amplitude bound at the norm it bounds, the program
is one over ``du`` alone, ``min 1/2 du' P du + q' du`` s.t. ``A_i du + sum_j C_ij |v_j(du)| <=
b_i`` (``C >= 0``, ``v_j`` the cones' vector parts), and for a guessed binding structure
(rows held at equality, cones at their apex ``v_j = 0``) its KKT conditions are solved
exactly by Newton's method (one linear solve when no binding row holds an amplitude) and the
point accepted only if verified: every row holds, multipliers ``>= 0``, each apex cone's
multiplier within its subdifferential, stationarity to 1e-10 (:func:`_kkt_point`).

* Shortcut (compiled path, before Clarabel): the unconstrained optimum, then the binding
  structure of the last exact answer (the cone form, whose limits mostly bind, tries that
  structure first).  In a closed loop the limits are mostly inactive or the same samples bind
  update after update, so most updates cost a small linear solve or a few Newton steps
  instead of an interior-point solve (24-case sweep of the default study: 11 Clarabel solves
  of 1440 updates, 239 before; the cone form's benchmark loop: 85-90 % of the updates).  With
  every cone a ``(t, 2-vector)`` the Newton steps are :class:`_PairNewton`'s, prepared once per
  structure (the first from the structure's last factored KKT matrix), and a warm start that
  does not converge quadratically within 5 steps falls back to Clarabel and the polish.
  For a T repeated from the last update (a loop's model T-matrix) the data themselves are an
  affine function of ``(z, u)`` read once per T (:meth:`_CompiledMap.affine_update`).
* Polish (both paths, after the interior point, unless ``polish=False``): the structure read
  from the solution (from Clarabel's duals, then from the slacks at relative thresholds
  1e-9..1e-3), so the answer is the exact optimum instead of one accurate to about
  sqrt(tolerance) where the optimum sits at a cone's apex (the cone form: 1e-5 in du).  When
  no guess verifies (a degenerate vertex of the sampled form with more near-binding samples
  than unknowns) the interior point's answer is kept.

Any other case (a P that is not positive definite, a structure of another form) uses
Clarabel's answer.  :attr:`FlapLimitedAllocator.solve_counts` counts the shortcuts, the
Clarabel solves and the polished answers.

Status handling: the returned status is cvxpy's status string ('optimal', 'optimal_inaccurate',
'infeasible', 'infeasible_inaccurate', 'unbounded', 'user_limit', 'solver_error', plus
'nonfinite_input' for NaN/inf arguments).  Only 'optimal' returns the solution; every other
status returns ``du = 0`` so that the caller holds the last command and flags an event.
'optimal_inaccurate' (Clarabel 'AlmostSolved') is deliberately *rejected*: it signals
near-infeasibility or ill-conditioning, where an inaccurate iterate may violate the limit that
the allocator exists to guarantee, while holding for one update costs little.  The one
exception is an iterate from which the exact polish (below) finds a point it verifies optimal:
that point satisfies the KKT conditions, feasibility included, checked independently of the
interior point, so it is the optimum and is returned as 'optimal' (seen at the declared minimum
Clarabel, 0.9.0, on the closed loop of ``tests/test_allocation_exact.py``).  Caveat for the
caller: a command that is already outside a limit (e.g. the limit was lowered) together with a
rate limit too small to return in one step is infeasible at every update, so holding would
repeat forever; the events flag it.

Relaxation (``TMatrixController(alpha < 1)`` applies ``u + alpha du``): the limits are convex and
both ``u`` and ``u + du`` satisfy them, so every relaxed command does too (and ``|H alpha du| <=
rate``).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import clarabel
import numpy as np
import scipy.sparse as sp
from scipy.linalg import lapack as _lapack
from scipy.optimize import nnls

from hhc._limits import check_memory
from hhc._validation import check_int, check_weight
from hhc.core.bladeframe import (
    blade_deflection_matrix,
    blade_trim_deflection,
    rotating_frame_matrix,
)
from hhc.core.harmonics import sampling_error_factor
from hhc.errors import InputError, RunError

from .base import Allocator
from .limiters import N_GROUP_INPUTS, ActuatorGroup, PositionFrame, group_peaks

__all__ = [
    "CONSTRAINT_KINDS",
    "BladeLoadLimit",
    "DEFAULT_SAMPLES_PER_DEGREE",
    "FlapLimitedAllocator",
    "PositionLimitedAllocator",
]

# Measured authority cost (max_feasible_scale on random T, against the exact continuous
# constraint): 'sampled' with the default n_azimuth 2-5 % (32 samples for N = 3: ~8 %); 'cone'
# 8-40 %, while solving 4-5x faster than 'sampled'.
CONSTRAINT_KINDS = ("sampled", "cone")
#: default n_azimuth = DEFAULT_SAMPLES_PER_DEGREE * (N + 1): sampling factor sec(15 deg)
DEFAULT_SAMPLES_PER_DEGREE = 12
#: Clarabel >= 0.10 updates a solver's data in place; older versions are rebuilt per solve
_CAN_UPDATE = all(hasattr(clarabel.DefaultSolver, m) for m in ("update", "is_data_update_allowed"))

# Clarabel status -> cvxpy status string (same map as cvxpy's Clarabel interface).
_CLARABEL_STATUS = {
    "Solved": "optimal",
    "AlmostSolved": "optimal_inaccurate",
    "PrimalInfeasible": "infeasible",
    "AlmostPrimalInfeasible": "infeasible_inaccurate",
    "DualInfeasible": "unbounded",
    "AlmostDualInfeasible": "unbounded_inaccurate",
    "MaxIterations": "user_limit",
    "MaxTime": "user_limit",
    "NumericalError": "solver_error",
    "InsufficientProgress": "solver_error",
    "Unsolved": "solver_error",
}


def _weight_factor(w, n: int, what: str) -> np.ndarray | None:
    """Return R with R'R = W (W scalar, diagonal vector or symmetric PSD matrix); None if W = 0."""
    arr = np.array(check_weight(what, w, n, definite=False))
    if np.max(np.abs(arr)) == 0.0:
        return None
    lam, vec = np.linalg.eigh(arr)
    lam = np.clip(lam, 0.0, None)
    keep = lam > 1e-14 * lam.max()
    return np.sqrt(lam[keep])[:, None] * vec[:, keep].T


def _equal(a: np.ndarray, b: np.ndarray) -> bool:
    """``np.array_equal(a, b)`` of two arrays (the same shape and every entry equal; NaN
    unequal), without its conversions: the hot path compares a kept T or P with the new one
    on every update."""
    return a.shape == b.shape and bool((a == b).all())


def _azimuths(n: int) -> np.ndarray:
    return 2.0 * np.pi * np.arange(n) / n


@functools.lru_cache(maxsize=16)
def _blade_sample_rows(n_blades: int, n_harmonic: int, n_azimuth: int) -> tuple:
    """:meth:`PositionLimitedAllocator._sample_rows`: the same for every allocator of a blade
    count, harmonic and azimuth count (read-only arrays)."""
    psi = _azimuths(n_azimuth)
    c = np.column_stack(
        [blade_trim_deflection(e[0], e[1], e[2], psi) for e in np.eye(3)]
    )  # trim(psi) = c @ (trim_0, trim_c, trim_s), the same for every blade
    rows = [
        np.asarray(blade_deflection_matrix(n_blades, n_harmonic, psi, blade=q), dtype=float)
        for q in range(n_blades)
    ]
    a = np.vstack(rows)
    c = np.vstack([c] * n_blades)
    _, first = np.unique(np.hstack([a, c]), axis=0, return_index=True)
    first = np.sort(first)
    a, c = a[first], c[first]
    a.flags.writeable = False
    c.flags.writeable = False
    return a, c


def _cone_bound(g: ActuatorGroup) -> float:
    """Bound on the sum of blade amplitudes A of the cone form: ``trim peak + (1 + eps) A``
    bounds the continuous deflection (the peak <= trim peak + A, the ripple <= eps A)."""
    return (g.limit_deg - g.trim_peak_deg) / (1.0 + g.ripple)


@dataclass(frozen=True)
class BladeLoadLimit:
    """A limit ``|l_q(psi)| <= limit`` on a blade load linear in the allocator's inputs.

    ``l_q(psi) = Re sum_f (coefficients[q, f] @ v + offset[q, f]) exp(i frequencies[f] psi)``
    on blade q, psi the fixed-frame reference azimuth (blade q sits at psi + 2 pi q / N_b),
    ``v`` the allocator's input vector (degrees).  Build one for a servoflap's hinge moment or
    flap rate with :func:`hhc.controllers.loadlimits.actuator_load_limits`.

    Parameters
    ----------
    name : str
        e.g. ``'servoflap_hinge_moment'`` (messages and :meth:`FlapLimitedAllocator.load_peaks`).
    limit : float
        The bound, > 0, in ``unit``.
    frequencies : array_like, shape (F,)
        Blade-frame frequencies (per rev), >= 0 and at most N + 1 for the allocator's N.
    coefficients : array_like, complex, shape (n_blades, F, n_inputs)
        Per unit of each input (unit per degree).
    offset : array_like, complex, shape (n_blades, F), optional
        The constant part (e.g. the trim's load); default zero.
    unit : str, optional
        Unit of the load (messages), e.g. ``'N m'``, ``'deg/s'``.
    ripple : float, optional
        Bound of the load's departure between samples from its N/rev steady value, per degree
        of the blade amplitudes ``A_{N-1} + A_N + A_{N+1}`` of the inputs ``ripple_indices``
        (the held command's ripple, as ``ActuatorGroup.ripple`` for the deflection); >= 0.
    ripple_indices : tuple of 6 ints, optional
        The inputs ``[x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns]`` whose amplitudes the ripple
        multiplies (needed when ``ripple > 0``).
    extra_ripples : tuple of (float, tuple of 6 ints), optional
        Further ``(ripple, ripple_indices)`` terms, added to the first: a load that moves with
        several actuator groups (a flap's hinge moment with the root pitch's servo ripple).

    Raises
    ------
    InputError
        A limit that is not a positive finite number, arrays of the wrong shape or not finite.
    """

    name: str
    limit: float
    frequencies: np.ndarray
    coefficients: np.ndarray
    offset: np.ndarray | None = None
    unit: str = ""
    ripple: float = 0.0
    ripple_indices: tuple[int, ...] | None = None
    extra_ripples: tuple = ()

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InputError(f"BladeLoadLimit name must be a non-empty str, got {self.name!r}")
        lim = self.limit
        if isinstance(lim, bool) or not isinstance(lim, (int, float, np.floating, np.integer)):
            raise InputError(
                f"{self.name} limit must be a positive number ({self.unit}), got {lim!r}"
            )
        if not (math.isfinite(float(lim)) and float(lim) > 0.0):
            raise InputError(
                f"{self.name} limit = {lim!r} must be a positive finite number ({self.unit})"
            )
        object.__setattr__(self, "limit", float(lim))
        f = np.asarray(self.frequencies, dtype=float)
        c = np.asarray(self.coefficients, dtype=complex)
        if f.ndim != 1 or not np.all(np.isfinite(f)) or np.any(f < 0):
            raise InputError(f"{self.name}: frequencies must be a 1-d array of values >= 0")
        if c.ndim != 3 or c.shape[1] != f.size or not np.all(np.isfinite(c)):
            raise InputError(
                f"{self.name}: coefficients must be finite, shape (n_blades, {f.size}, "
                f"n_inputs); got {c.shape}"
            )
        o = np.zeros(c.shape[:2], complex) if self.offset is None else self.offset
        o = np.asarray(o, dtype=complex)
        if o.shape != c.shape[:2] or not np.all(np.isfinite(o)):
            raise InputError(
                f"{self.name}: offset must be finite, shape {c.shape[:2]}; got {o.shape}"
            )
        object.__setattr__(self, "frequencies", f)
        object.__setattr__(self, "coefficients", c)
        object.__setattr__(self, "offset", o)
        rip = self.ripple
        if isinstance(rip, bool) or not isinstance(rip, (int, float, np.floating, np.integer)):
            raise InputError(f"{self.name}: ripple must be a number >= 0, got {rip!r}")
        if not (math.isfinite(float(rip)) and float(rip) >= 0.0):
            raise InputError(f"{self.name}: ripple = {rip!r} must be finite and >= 0")
        object.__setattr__(self, "ripple", float(rip))
        if self.ripple > 0.0:
            idx = tuple(self.ripple_indices or ())
            ok = len(idx) == N_GROUP_INPUTS
            ok = ok and all(isinstance(i, (int, np.integer)) and 0 <= i < c.shape[2] for i in idx)
            if not ok:
                raise InputError(
                    f"{self.name}: a ripple needs ripple_indices, {N_GROUP_INPUTS} input "
                    f"indices < {c.shape[2]}; got {self.ripple_indices!r}"
                )
            object.__setattr__(self, "ripple_indices", tuple(int(i) for i in idx))
        extras = []
        for term in tuple(self.extra_ripples or ()):
            try:
                eps, idx = term
            except (TypeError, ValueError) as exc:
                raise InputError(
                    f"{self.name}: extra_ripples holds (ripple, ripple_indices) pairs, got {term!r}"
                ) from exc
            one = BladeLoadLimit(self.name, 1.0, f, c, ripple=eps, ripple_indices=idx)
            if one.ripple > 0.0:
                extras.append((one.ripple, one.ripple_indices))
        object.__setattr__(self, "extra_ripples", tuple(extras))

    @property
    def ripple_terms(self) -> tuple:
        """Every ``(ripple, ripple_indices)`` term with a positive ripple."""
        first = ((self.ripple, self.ripple_indices),) if self.ripple > 0.0 else ()
        return first + self.extra_ripples

    @property
    def key(self) -> tuple:
        """What the cvxpy statement depends on (the structure cache's key)."""
        off = np.asarray(self.offset)
        return (
            self.limit,
            self.frequencies.tobytes(),
            self.coefficients.shape,
            self.coefficients.tobytes(),
            off.tobytes(),
            self.ripple,
            self.ripple_indices,
            self.extra_ripples,
        )

    def history(self, v, psi) -> np.ndarray:
        """``l_q(psi)`` of every blade, shape (n_blades, T), for inputs ``v`` (degrees).

        Parameters
        ----------
        v : array_like, shape (n_inputs,)
            The allocator's inputs (degrees).
        psi : array_like, shape (T,)
            Reference azimuths [rad].

        Returns
        -------
        numpy.ndarray, shape (n_blades, T)
            In ``unit``.
        """
        e = np.exp(1j * np.outer(self.frequencies, np.asarray(psi, float)))
        amp = self.coefficients @ np.asarray(v, float) + np.asarray(self.offset)
        return np.real(amp @ e)


#: the cvxpy statement and its compiled map, per structure (``_structure_key``); the most
#: recently used last, at most _MAX_STRUCTURES kept
_STRUCTURES: dict[tuple, _Structure] = {}
_MAX_STRUCTURES = 32


class _Structure:
    """One cvxpy statement of the allocation (its parameters and increment variable) and,
    built on first use, the map from its parameter values to Clarabel's data."""

    def __init__(self, problem, du, params: list, n_dynamic: int) -> None:
        self.problem, self.du, self.params = problem, du, params
        self.n_dynamic = n_dynamic  # the leading parameters change per update, the rest not
        self._compiled: _CompiledMap | None = None

    def compiled(self) -> _CompiledMap:
        if self._compiled is None:
            self._compiled = _CompiledMap(self.problem, self.du, self.params, self.n_dynamic)
        return self._compiled


class _CompiledMap:
    """Clarabel's data as an affine function of the parameters, read from cvxpy once.

    ``problem.get_problem_data(solver=cp.CLARABEL)`` gives the parametrised conic program
    (``ParamConeProg``): ``min 1/2 x' P x + q' x`` s.t. ``A x + b`` in (zero, nonnegative,
    second-order cones), each of ``P, q, A, b`` affine in cvxpy's parameter vector ``theta``
    (the parameter values, flattened, and a 1).  The coefficients of that map (its reduced
    tensors) are read once, split into the entries that depend on ``theta`` and the constant
    rest; :meth:`data` evaluates it with a few small matrix products.

    ``x`` holds ``du``, the amplitude bounds of the cones and the auxiliary ``w = z_w + T_w
    du`` of cvxpy's ``sum_squares``, defined by the zero-cone rows ``E_w w + E_y y + e = 0``
    (``y`` the rest of ``x``, ``E_w`` constant and invertible).  ``w`` appears in no other
    row, so it is eliminated exactly, ``w = f + F y``: the QP in ``y = [du, t]`` has
    ``P_y = P_yy + F' P_ww F + F' P_wy + P_yw F`` and ``q_y = q_y + F' (P_ww f + q_w) + P_yw
    f``, the same data as the hand-built compiled path of earlier versions (``P = 2 (T_w' T_w
    + W2 / kappa)`` on ``du``), which keeps the active-set shortcut a small linear solve.
    The map is checked against ``ParamConeProg.apply_parameters`` (cvxpy's own evaluation)
    once, so a change of cvxpy's internals fails loudly rather than silently.
    """

    def __init__(self, problem, du, params: list, n_dynamic: int) -> None:
        import cvxpy as cp

        self.n_dynamic = n_dynamic
        rng = np.random.default_rng(0)  # values for the compilation and the check
        for p in params:
            p.value = np.abs(rng.normal(size=p.shape)) + 0.5
        data, _, _ = problem.get_problem_data(solver=cp.CLARABEL)
        prog = data[cp.settings.PARAM_PROB]
        dims = data["dims"]
        if dims.exp or dims.psd or dims.p3d or getattr(dims, "pnd", []):
            raise InputError(
                "the compiled allocation supports linear and second-order-cone constraints; "
                "use compiled=False for other cones in extra_constraints"
            )
        if any(data.get(k) is not None for k in ("lower_bounds", "upper_bounds")):
            raise RunError("cvxpy returned variable bounds: not handled by the compiled path")
        n = prog.x.size
        self.n_theta = prog.total_param_size + 1
        missing = [p.name() for p in params if p.id not in prog.param_id_to_col]
        if missing:  # pragma: no cover - every parameter of the statement enters its data
            raise RunError(f"allocation parameters {missing} do not enter cvxpy's data")
        self.theta_slices = [
            slice(prog.param_id_to_col[p.id], prog.param_id_to_col[p.id] + p.size) for p in params
        ]
        self.const_col = prog.param_id_to_col[-1]  # cvxpy's CONSTANT_ID
        order = sorted(range(len(params)), key=lambda i: self.theta_slices[i].start)
        contiguous = [self.theta_slices[i] for i in order]
        ends = [0] + [sl.stop for sl in contiguous]
        tiled = all(sl.start == e for sl, e in zip(contiguous, ends, strict=False))
        self.theta_order = order if tiled and self.const_col == ends[-1] else None
        self._one = np.ones(1)
        prog.reduced_A.cache(False)
        prog.reduced_P.cache(False)

        def split(red, shape_check):
            """(rows, cols, constant values, parametric entries' index, their jacobian)."""
            indices, indptr, shape = red.problem_data_index
            assert shape == shape_check, (shape, shape_check)
            cols = np.repeat(np.arange(shape[1]), np.diff(indptr))
            jac = sp.csr_matrix(red.reduced_mat).toarray()
            const = jac[:, self.const_col].copy()
            jac_p = jac.copy()
            jac_p[:, self.const_col] = 0.0
            par = np.flatnonzero(np.any(jac_p != 0.0, axis=1))
            return np.asarray(indices), cols, const, par, jac[par]

        # A | b of cvxpy (A x + b in K): shape (m, n + 1), the offset in the last column
        m = int(dims.zero + dims.nonneg + sum(dims.soc))
        a_rows, a_cols, a_const, a_par, a_jac = split(prog.reduced_A, (m, n + 1))
        full = np.zeros((m, n + 1))
        full[a_rows, a_cols] = a_const
        is_b = a_cols[a_par] == n
        ineq = a_rows[a_par] >= dims.zero
        if np.any(ineq & ~is_b):
            raise InputError(
                "the compiled allocation needs constraint coefficients that do not depend on "
                "the data: extra_constraints must be affine in (u + du, du) with constants"
            )
        n_eq = int(dims.zero)
        sel_b = a_par[ineq]  # parametric offsets of the inequality / cone rows
        self.b0 = full[n_eq:, n].copy()
        self.b_idx = a_rows[sel_b] - n_eq
        self.b_jac = a_jac[ineq]
        sel_e = ~ineq  # parametric entries of the zero rows (E_y and e)
        self.E0 = full[:n_eq].copy()
        self.e_idx = (a_rows[a_par][sel_e], a_cols[a_par][sel_e])
        self.e_jac = a_jac[sel_e]

        # the auxiliaries of the zero rows: columns in no inequality or cone row
        used = np.zeros(n, dtype=bool)
        used[a_cols[(a_rows >= n_eq) & (a_cols < n)]] = True
        in_eq = np.zeros(n, dtype=bool)
        in_eq[a_cols[(a_rows < n_eq) & (a_cols < n)]] = True
        c0 = prog.var_id_to_col[du.id]
        nu = du.size
        used[c0 : c0 + nu] = True  # an input in no group's rows is still du, not an auxiliary
        w = np.flatnonzero(in_eq & ~used)
        rest = [j for j in range(n) if not (c0 <= j < c0 + nu) and j not in set(w)]
        y = np.concatenate([np.arange(c0, c0 + nu), np.asarray(rest, dtype=int)])
        if w.size != n_eq or (n_eq and np.any(in_eq[y] & False)):
            raise InputError(
                "the compiled allocation does not support equality constraints in "
                "extra_constraints; use compiled=False"
            )
        par_e_cols = self.e_idx[1]
        if n_eq and np.isin(par_e_cols, w).any():
            raise RunError("cvxpy's auxiliary rows depend on the data: unexpected structure")
        Ew = self.E0[:, w]
        if n_eq:
            if np.linalg.cond(Ew) > 1e8:
                raise RunError("cvxpy's auxiliary rows are singular: unexpected structure")
            self.Ew_inv = np.linalg.inv(Ew)
        self.w, self.y, self.n_eq = w, y, n_eq

        # P (symmetric, stored as cvxpy stores it) and q | d
        p_rows, p_cols, p_const, p_par, p_jac = split(prog.reduced_P, (n, n))
        self.P0 = np.zeros((n, n))
        self.P0[p_rows, p_cols] = p_const
        self.p_idx = (p_rows[p_par], p_cols[p_par])
        self.p_jac = p_jac
        self.P_upper_only = not np.any(p_rows > p_cols)
        # the linear-cost tensor: ``q`` since cvxpy 1.6, ``c`` before (the same data)
        q_tensor = prog.q if hasattr(prog, "q") else prog.c
        qd = sp.csc_matrix(q_tensor).toarray()  # (n + 1, n_theta)
        self.q_jac = qd[:n]

        # Clarabel's constant data over y = [du, t]: A x + s = b, s in the cones
        A_in = -full[n_eq:, :n][:, y]
        n_lin = int(dims.nonneg)
        self.A = sp.csc_matrix(A_in)
        self.cones = ([clarabel.NonnegativeConeT(n_lin)] if n_lin else []) + [
            clarabel.SecondOrderConeT(int(k)) for k in dims.soc
        ]
        self.nx = y.size
        iu, ju = np.triu_indices(nu)
        self.P_pattern = sp.csc_matrix(
            (np.ones(iu.size), (iu, ju)), shape=(self.nx, self.nx)
        ).sorted_indices()
        rows_, cols_ = self.P_pattern.nonzero()
        csc_order = np.lexsort((rows_, cols_))  # csc data order: by column, then row
        self.P_rows, self.P_cols = rows_[csc_order], cols_[csc_order]
        # the exact shortcut: the nonnegative rows, and per cone its bound's column (a single
        # -1 in its first row, on a t column) and the rows of its vector part (du only)
        self.A_lin = A_in[:n_lin]
        self.A_soc = A_in[n_lin:, :nu]
        self.soc_parts = []
        shortcut = True
        r0 = n_lin
        for k in dims.soc:
            head = A_in[r0, nu:]
            nz = np.flatnonzero(head)
            ok = nz.size == 1 and head[nz[0]] == -1.0 and not np.any(A_in[r0, :nu])
            ok = ok and not np.any(A_in[r0 + 1 : r0 + k, nu:])
            shortcut = shortcut and ok
            if ok:
                self.soc_parts.append((int(nz[0]) + nu, slice(r0 + 1, r0 + k)))
            r0 += int(k)
        self.shortcut = shortcut
        self.qp = not dims.soc
        self._prepare_kkt(nu, n_lin)
        self._prepare_fast()
        self._prepare_dynamic()
        self._check(prog, params, nu)

    def _prepare_kkt(self, nu: int, n_lin: int) -> None:
        """The program over ``du`` alone that the exact KKT solve (:func:`_kkt_point`) uses.

        With every cone ``(t_j, v_j)``, ``v_j = b_j - M_j du``, bounding an amplitude column
        ``t_j`` that enters the linear rows with coefficients ``C_ij >= 0`` only (and not the
        cost), ``t_j = |v_j|`` is optimal, so the program is ``min 1/2 du' P du + q' du`` s.t.
        ``A_i du + sum_j C_ij |v_j(du)| <= b_i``: convex, and equivalent to the conic one.
        ``self.kkt`` is False when the structure is not of that form (then only Clarabel's
        answer is used)."""
        self.A_du = np.ascontiguousarray(self.A_lin[:, :nu])
        self.M3: np.ndarray | None = None  # the cones' M_j stacked, when all of one size
        self.MtM: np.ndarray = np.zeros(0)
        self.MtM_flat: np.ndarray = np.zeros(0)
        self.vec_index: np.ndarray = np.zeros(0, dtype=int)
        heads = [t for t, _ in self.soc_parts]
        cols = np.arange(nu, self.nx)
        ok = self.shortcut and len(set(heads)) == len(heads) and set(heads) == set(cols.tolist())
        if self.soc_parts:
            self.C = np.ascontiguousarray(self.A_lin[:, heads])
            rows = np.concatenate([np.arange(r.start, r.stop) for _, r in self.soc_parts])
            self.M = np.ascontiguousarray(self.A_soc[rows - n_lin])
            self.vec_rows = rows  # rows of b holding the cones' vector parts
            sizes = [r.stop - r.start for _, r in self.soc_parts]
            self.vec_starts = np.cumsum([0, *sizes])[:-1]
            self.vec_cone = np.repeat(np.arange(len(sizes)), sizes)  # cone of each vector row
            self.vec_sizes = np.asarray(sizes, dtype=int)
            self.cone_heads = np.asarray([r.start - 1 for _, r in self.soc_parts], dtype=int)
            self.vec_slices = [
                slice(int(a), int(a) + k) for a, k in zip(self.vec_starts, sizes, strict=True)
            ]
            if len(set(sizes)) == 1:  # the usual: every cone (t, 2-vector)
                k = sizes[0]
                self.vec_index = np.arange(rows.size).reshape(len(sizes), k)
                self.M3 = self.M.reshape(len(sizes), k, nu)
                self.MtM = np.einsum("ckn,ckm->cnm", self.M3, self.M3)
                self.MtM_flat = self.MtM.reshape(len(sizes), nu * nu)
            ok = ok and bool(np.all(self.C >= 0.0))
        else:
            self.C = np.zeros((n_lin, 0))
            self.M = np.zeros((0, nu))
            self.vec_rows = np.zeros(0, dtype=int)
            self.vec_starts = np.zeros(0, dtype=int)
            self.vec_cone = np.zeros(0, dtype=int)
            self.vec_sizes = np.zeros(0, dtype=int)
            self.cone_heads = np.zeros(0, dtype=int)
            self.vec_slices = []
        self.kkt = bool(ok)
        # every cone (t, 2-vector): the prepared Newton of :class:`_PairNewton` applies
        self.pairs = self.kkt and self.M3 is not None and self.M3.shape[1] == 2

    def _prepare_dynamic(self) -> None:
        """The part of the flat map that depends on the per-update parameters (the first
        ``n_dynamic``); the rest is evaluated once per allocator (:meth:`bind`)."""
        jac = np.zeros((self.flat_jac.shape[0], self.n_theta))
        jac[:, self.cols] = self.flat_jac
        dyn_cols = np.concatenate(
            [np.arange(sl.start, sl.stop) for sl in self.theta_slices[: self.n_dynamic]]
            + [np.zeros(0, dtype=int)]
        ).astype(int)
        j_dyn = jac[:, dyn_cols]
        rows = np.flatnonzero(np.any(j_dyn != 0.0, axis=1))
        self.dyn_idx, self.dyn_jac = self.flat_idx[rows], j_dyn[rows]

    def bind(self, static_values: Sequence[np.ndarray]) -> np.ndarray:
        """The flat data with the per-allocator parameters applied and the per-update ones at
        zero (they enter additively: :meth:`data_bound`)."""
        th = np.zeros(self.n_theta)
        for sl, v in zip(self.theta_slices[self.n_dynamic :], static_values, strict=True):
            th[sl] = np.ravel(v, order="F")
        th[self.const_col] = 1.0
        flat = self.flat0.copy()
        flat[self.flat_idx] = self.flat_jac @ th[self.cols]
        return flat

    def data_bound(self, flat_static: np.ndarray, dyn_values: Sequence[np.ndarray]):
        """Clarabel's (P values on the pattern, q, b) for the per-update parameter values."""
        th = np.concatenate([np.ravel(v, order="F") for v in dyn_values])
        flat = flat_static.copy()
        flat[self.dyn_idx] += self.dyn_jac @ th
        Py, qy, b = self._eliminate(flat)
        return Py[self.P_rows, self.P_cols], qy, b

    def affine_update(self, flat_static: np.ndarray, dyn_values: Sequence[np.ndarray], per_update):
        """Clarabel's data for one T: ``(P values, q0, Jq, b0, Jb)`` with ``q = q0 + Jq th``,
        ``b = b0 + Jb th`` for the values ``th`` (concatenated) of the parameters
        ``per_update`` (indices into ``dyn_values``, vectors: ``z_w``, ``u_curr``, ``g``),
        the others held at their ``dyn_values``; None when one of them enters P or the
        auxiliaries' coefficients (then the data are not affine in them).

        The map is linear in the parameter vector and the elimination of the auxiliaries
        ``w = f + F y`` linear in ``f`` for a fixed ``F``: ``q_y = q_y + F' (P_ww f + q_w) +
        P_wy' f`` (:meth:`_eliminate`), so the columns of ``th`` are carried through it."""
        sizes = [int(np.size(v)) for v in dyn_values]
        offs = np.cumsum([0, *sizes])
        ucols = np.concatenate([np.arange(offs[i], offs[i + 1]) for i in per_update]).astype(int)
        J = self.dyn_jac[:, ucols]
        keep = np.any(J != 0.0, axis=1)
        r, J = self.dyn_idx[keep], J[keep]
        o, n, ny = self.flat_slices, self.Pf0.shape[0], self.ny
        if np.any(r < o[1]):
            return None  # enters P
        k = ucols.size
        Jq = np.zeros((n, k))
        Jb = np.zeros((int(o[3] - o[2]), k))
        in_q = r < o[2]
        np.add.at(Jq, r[in_q] - o[1], J[in_q])
        in_b = (r >= o[2]) & (r < o[3])
        np.add.at(Jb, r[in_b] - o[2], J[in_b])
        base = [np.zeros_like(v) if i in per_update else v for i, v in enumerate(dyn_values)]
        th = np.concatenate([np.ravel(v, order="F") for v in base])
        flat = flat_static.copy()
        flat[self.dyn_idx] += self.dyn_jac @ th
        Py, q0, b0 = self._eliminate(flat)
        Jqy = Jq[:ny]
        if self.n_eq:
            ncol = self.Ef0.shape[1]
            in_e = r >= o[3]
            e_row, e_col = np.divmod(r[in_e] - o[3], ncol)
            if np.any(e_col != ncol - 1):
                return None  # enters F
            Jf = np.zeros((self.n_eq, k))
            np.add.at(Jf, e_row, J[in_e])
            Ff = flat[o[3] :].reshape(self.Ef0.shape)
            if self.E_sign is None:
                Ff = self.nEw_inv @ Ff
                Jf = self.nEw_inv @ Jf
            F = Ff[:, :ny]
            P = flat[: o[1]].reshape(n, n)
            Pwy = P[ny:, :ny]
            Jqy = Jqy + F.T @ (P[ny:, ny:] @ Jf + Jq[ny:]) + Pwy.T @ Jf
        return Py[self.P_rows, self.P_cols], q0, Jqy, b0, Jb

    def _prepare_fast(self) -> None:
        """The per-update form of the map: x permuted to ``[y, w]`` (so the blocks of the
        elimination are slices), a stored upper triangle of P mirrored, and only the columns of
        theta that enter some entry kept."""
        n, y, w = self.P0.shape[0], self.y, self.w
        perm = np.concatenate([y, w]).astype(int)
        inv = np.empty(n, dtype=int)
        inv[perm] = np.arange(n)
        self.ny = y.size
        jacs = [self.p_jac, self.q_jac, self.b_jac, self.e_jac]
        cols = np.flatnonzero(np.any(np.vstack([j for j in jacs if j.size]) != 0.0, axis=0))
        self.cols = cols
        pr, pc = (inv[i] for i in np.nonzero(self.P0)) if np.any(self.P0) else ([], [])
        P0 = np.zeros((n, n))
        P0[np.asarray(pr, dtype=int), np.asarray(pc, dtype=int)] = self.P0[np.nonzero(self.P0)]
        r, c = inv[self.p_idx[0]], inv[self.p_idx[1]]
        jac = self.p_jac[:, cols]
        if self.P_upper_only:  # mirror the strict upper triangle
            off = r != c
            r, c, jac = np.r_[r, c[off]], np.r_[c, r[off]], np.vstack([jac, jac[off]])
            P0 = P0 + np.triu(P0, 1).T
        self.Pf0, self.Pf_idx, self.Pf_jac = P0, (r, c), jac
        self.qf_jac = self.q_jac[perm][:, cols]
        self.bf_jac = self.b_jac[:, cols]
        ecol = np.concatenate([perm, [n]])
        einv = np.append(inv, n)
        self.Ef0 = self.E0[:, ecol]
        self.Ef_idx = (self.e_idx[0], einv[self.e_idx[1]])
        self.Ef_jac = self.e_jac[:, cols]
        if self.n_eq:
            self.nEw_inv = -self.Ew_inv
        n_eq, ncol = self.Ef0.shape if self.n_eq else (0, n + 1)
        # -Ew^-1 = sign I (cvxpy's auxiliary rows are w - (...) = 0): fold the sign into the
        # stored rows, so the elimination needs no product with it
        self.E_sign = None
        if self.n_eq:
            for sign in (1.0, -1.0):
                if np.array_equal(self.nEw_inv, sign * np.eye(n_eq)):
                    self.E_sign = sign
            if self.E_sign is not None:
                self.Ef0 = self.E_sign * self.Ef0
                self.Ef_jac = self.E_sign * self.Ef_jac
        # one flat vector holds P | q | b | E: one copy, one product and one scatter per update
        sizes = [n * n, n, self.b0.size, self.Ef0.size]
        self.flat_slices = np.cumsum([0, *sizes])
        self.flat0 = np.concatenate([self.Pf0.ravel(), np.zeros(n), self.b0, self.Ef0.ravel()])
        o = self.flat_slices
        idx = [
            self.Pf_idx[0] * n + self.Pf_idx[1],
            o[1] + np.arange(n),
            o[2] + self.b_idx,
            o[3] + self.Ef_idx[0] * self.Ef0.shape[1] + self.Ef_idx[1],
        ]
        self.flat_idx = np.concatenate(idx).astype(int)
        self.flat_jac = np.vstack([self.Pf_jac, self.qf_jac, self.bf_jac, self.Ef_jac])
        ny = self.ny
        mask = np.zeros((n, n), dtype=bool)
        mask[P0 != 0.0] = True
        mask[self.Pf_idx] = True
        self.Pwy_zero = not np.any(mask[ny:, :ny])
        # P_ww a constant multiple of I and no P_wy: the elimination is c F' F
        self.Pww_scalar = None
        nw = n - ny
        if nw and self.Pwy_zero:
            pww = P0[ny:, ny:]
            par_ww = (self.Pf_idx[0] >= ny) & (self.Pf_idx[1] >= ny)
            if not par_ww.any() and np.array_equal(pww, pww[0, 0] * np.eye(nw)):
                self.Pww_scalar = float(pww[0, 0])

    def theta(self, values: Sequence[np.ndarray]) -> np.ndarray:
        """cvxpy's parameter vector: the values flattened column-major at their columns, 1
        at the constant's."""
        if self.theta_order is not None:  # the columns are the values in a known order, then 1
            return np.concatenate(
                [np.ravel(values[i], order="F") for i in self.theta_order] + [self._one]
            )
        th = np.zeros(self.n_theta)
        for sl, v in zip(self.theta_slices, values, strict=True):
            th[sl] = np.ravel(v, order="F")
        th[self.const_col] = 1.0
        return th

    def _full(self, values):
        """cvxpy's (P, q) over x and Clarabel's b, E (zero rows | offset) for the values."""
        th = self.theta(values)
        P = self.P0.copy()
        P[self.p_idx] = self.p_jac @ th
        if self.P_upper_only:
            P = P + np.triu(P, 1).T
        q = self.q_jac @ th
        b = self.b0.copy()
        b[self.b_idx] = self.b_jac @ th
        E = self.E0.copy()
        E[self.e_idx] = self.e_jac @ th
        return P, q, b, E

    def reduced(self, values):
        """(P, q) over y (the zero rows eliminated) and b: the per-update form."""
        th = self.theta(values)[self.cols]
        flat = self.flat0.copy()
        flat[self.flat_idx] = self.flat_jac @ th
        return self._eliminate(flat)

    def _eliminate(self, flat: np.ndarray):
        """(P, q) over y and b from the flat data (the auxiliaries w eliminated)."""
        o, n, ny = self.flat_slices, self.Pf0.shape[0], self.ny
        P = flat[: o[1]].reshape(n, n)
        q, b = flat[o[1] : o[2]], flat[o[2] : o[3]]
        if not self.n_eq:
            return P[:ny, :ny], q[:ny], b
        Ff = flat[o[3] :].reshape(self.Ef0.shape)
        if self.E_sign is None:
            Ff = self.nEw_inv @ Ff
        F, f = Ff[:, :ny], Ff[:, -1]
        if self.Pww_scalar is not None:  # P_ww = c I, P_wy = 0 (cvxpy's sum_squares)
            c = self.Pww_scalar
            return (
                P[:ny, :ny] + c * (F.T @ F),
                q[:ny] + F.T @ (c * f + q[ny:]),
                b,
            )
        Pww = P[ny:, ny:]
        if self.Pwy_zero:
            Py = P[:ny, :ny] + F.T @ (Pww @ F)
            qy = q[:ny] + F.T @ (Pww @ f + q[ny:])
        else:
            Pwy = P[ny:, :ny]
            Py = P[:ny, :ny] + F.T @ (Pww @ F + Pwy) + Pwy.T @ F
            qy = q[:ny] + F.T @ (Pww @ f + q[ny:]) + Pwy.T @ f
        return Py, qy, b

    def _reduced_reference(self, values):
        """(P, q) over y (the zero rows eliminated) and b, straight from the full data."""
        P, q, b, E = self._full(values)
        y = self.y
        if not self.n_eq:
            return P[np.ix_(y, y)], q[y], b
        w, n = self.w, P.shape[0]
        F = -self.Ew_inv @ E[:, y]
        f = -self.Ew_inv @ E[:, n]
        Pww, Pwy = P[np.ix_(w, w)], P[np.ix_(w, y)]
        G = Pww @ F + Pwy  # F' G + Pwy' F = F' Pww F + F' Pwy + Pyw F
        Py = P[np.ix_(y, y)] + F.T @ G + Pwy.T @ F
        qy = q[y] + F.T @ (Pww @ f + q[w]) + Pwy.T @ f
        return Py, qy, b

    def data(self, values):
        """Clarabel's (P values on the pattern, q, b)."""
        Py, qy, b = self.reduced(values)
        return Py[self.P_rows, self.P_cols], qy, b

    def _check(self, prog, params, nu: int) -> None:
        """The map against cvxpy's own evaluation at random values, and the cost free of t."""
        rng = np.random.default_rng(1)
        for p in params:
            p.value = np.abs(rng.normal(size=p.shape)) + 0.5
        P_ref, q_ref, _, A_ref, b_ref = prog.apply_parameters(quad_obj=True)
        P, q, b, E = self._full([p.value for p in params])
        A_ref = A_ref.toarray()
        scale = max(1.0, float(np.abs(A_ref).max(initial=0.0)), float(np.abs(b_ref).max()))
        n = P.shape[0]
        err = max(
            float(np.abs(P - P_ref.toarray()).max(initial=0.0)),
            float(np.abs(q - q_ref).max(initial=0.0)),
            float(np.abs(b - b_ref[self.n_eq :]).max(initial=0.0)),
            float(np.abs(E[:, :n] - A_ref[: self.n_eq]).max(initial=0.0)),
            float(np.abs(E[:, n] - b_ref[: self.n_eq]).max(initial=0.0)),
            float(np.abs(-self.A.toarray() - A_ref[self.n_eq :][:, self.y]).max(initial=0.0)),
        )
        if err > 1e-12 * scale:
            raise RunError(f"compiled allocation map differs from cvxpy's by {err:.3g}")
        vals = [p.value for p in params]
        Py, qy, b = self.reduced(vals)
        P_ref, q_ref, b_ref = self._reduced_reference(vals)
        err = max(
            float(np.abs(Py - P_ref).max(initial=0.0)) / max(1.0, float(np.abs(P_ref).max())),
            float(np.abs(qy - q_ref).max(initial=0.0)) / max(1.0, float(np.abs(q_ref).max())),
            float(np.abs(b - b_ref).max(initial=0.0)) / max(1.0, float(np.abs(b_ref).max())),
        )
        Pv, qb, bb = self.data_bound(self.bind(vals[self.n_dynamic :]), vals[: self.n_dynamic])
        err = max(
            err,
            float(np.abs(Pv - P_ref[self.P_rows, self.P_cols]).max(initial=0.0))
            / max(1.0, float(np.abs(P_ref).max())),
            float(np.abs(qb - q_ref).max(initial=0.0)) / max(1.0, float(np.abs(q_ref).max())),
            float(np.abs(bb - b_ref).max(initial=0.0)) / max(1.0, float(np.abs(b_ref).max())),
        )
        if err > 1e-12:
            raise RunError(f"compiled allocation map: fast form differs by {err:.3g}")
        if np.any(Py[nu:]) or np.any(Py[:, nu:]):
            raise RunError("the allocation cost depends on cvxpy's cone variables")


#: the exact KKT solve's acceptance: stationarity and dual feasibility relative to the cost's
#: scale, primal feasibility of every row relative to max(1, |b|)
_KKT_TOL = 1e-10
#: interior-point iterates locate a binding row or a cone's apex to about sqrt(tolerance):
#: the slacks (relative) below which a row or a cone is taken as binding, tried in turn
_POLISH_THRESHOLDS = (1e-9, 1e-7, 1e-5, 1e-3)
#: binding structures whose prepared Newton (:class:`_PairNewton`) an allocator keeps
_MAX_NEWTONS = 16


@dataclass(frozen=True)
class _ActiveSet:
    """Binding structure of a verified optimum: the linear rows held at equality, the cones
    at their apex (``v_j = 0``), the rows' multipliers and the increment."""

    rows: np.ndarray
    apex: np.ndarray
    lam: np.ndarray
    du: np.ndarray


def _dgesv(K: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, int]:
    """``K x = rhs`` by LAPACK's dgesv (the small KKT systems: numpy's wrapper costs more
    than the solve); ``(x, info)``, info > 0 for a singular K."""
    _, _, x, info = _lapack.dgesv(K, rhs)
    return x, int(info)


def _all_finite(*arrays: np.ndarray) -> bool:
    """Whether every entry is finite: a finite sum proves it (an inf or nan makes the sum
    non-finite); an overflowing sum of finite entries is told apart entry by entry."""
    if math.isfinite(math.fsum(float(a.sum()) for a in arrays)):
        return True
    return all(bool(np.isfinite(a).all()) for a in arrays)


def _amplitudes(cm: _CompiledMap, v: np.ndarray) -> np.ndarray:
    """``|v_j|`` of every cone's vector part (``v`` stacked)."""
    if not v.size:
        return np.zeros(0)
    return np.sqrt(np.add.reduceat(v * v, cm.vec_starts))


def _kkt_point(
    cm: _CompiledMap,
    P: np.ndarray,
    q: np.ndarray,
    b: np.ndarray,
    rows: np.ndarray,
    apex: np.ndarray,
    du: np.ndarray,
    lam: np.ndarray | None = None,
    max_iter: int = 8,
    dual_check: bool = True,
    why: list | None = None,
) -> tuple[np.ndarray, _ActiveSet] | None:
    """The optimum with ``rows`` binding and the cones ``apex`` at their apex, or None.

    Solves the KKT conditions of the program over ``du`` (:meth:`_CompiledMap._prepare_kkt`)
    for that structure by Newton's method from ``du``: binding rows ``A_i du + sum_j C_ij
    |v_j(du)| = b_i`` (multipliers ``lam_i``), apex cones ``M_j du = b_j`` (multipliers
    ``zeta_j``) and ``P du + q + sum_i lam_i grad_i + sum_j M_j' zeta_j = 0``; exact in one
    step when no binding row holds a cone's amplitude (the QP), else converging
    quadratically.  The point is returned only if it is verified optimal: every row holds
    (to ``_KKT_TOL`` of the data's scale), ``lam >= 0`` and ``|zeta_j| <= sum_i lam_i C_ij``
    (the subdifferential of the amplitude at the apex), stationarity to ``_KKT_TOL``.  Those
    are the KKT conditions of a convex program, sufficient for optimality, and with ``P``
    positive definite the optimum is unique: whatever the structure guessed, an accepted
    point is *the* optimum.
    """
    n = du.size
    n_lin = cm.A_du.shape[0]
    n_r = rows.size
    has_apex = bool(apex.any()) if apex.size else False
    if has_apex:
        apex_rows = apex[cm.vec_cone]
        M_Z, b_Z = cm.M[apex_rows], b[cm.vec_rows[apex_rows]]
    else:
        M_Z, b_Z = cm.M[:0], b[:0]
    m = n_r + M_Z.shape[0]
    if m > n:
        if why is not None:
            why.append("degenerate")
        return None  # more binding conditions than unknowns: degenerate
    A_R, b_R = cm.A_du[rows], b[rows]
    if cm.C.shape[1]:
        C_R = cm.C[rows]
        used = np.flatnonzero(~apex & (np.abs(C_R).sum(axis=0) > 0.0))  # amplitudes that bind
        b_vec = b[cm.vec_rows]
    else:
        used = cm.vec_starts  # empty
    nonlinear = used.size > 0
    if nonlinear and cm.M3 is not None:
        if used.size == cm.M3.shape[0]:  # every cone (the usual): no gathers
            M3u, iu, MtMu, C_u = cm.M3, None, cm.MtM_flat, C_R
        else:
            M3u, iu = cm.M3[used], cm.vec_index[used]  # (c, k, n)
            MtMu = cm.MtM_flat[used]  # the M_j' M_j, flattened
            C_u = C_R[:, used]
    given = lam is not None and lam.size == n_r
    lam = lam if given else np.zeros(n_r)

    def linearise(du, hessian=True):
        """(grad of the binding rows, their residual, the Hessian of the Lagrangian)."""
        if not nonlinear:
            return A_R, A_R @ du - b_R, P
        v = b_vec - cm.M @ du
        if cm.M3 is not None:  # every cone of one size: vectorised over the cones
            V = v.reshape(M3u.shape[:2]) if iu is None else v[iu]  # (c, k)
            a = np.sqrt(np.einsum("ck,ck->c", V, V))
            if not a.min() > 0.0:
                return None
            g = -np.einsum("ck,ckn->cn", V / a[:, None], M3u)  # grad |v_j| in du
            H = P
            if hessian:
                w = (C_u.T @ lam) / a  # the Lagrangian's weight of each amplitude's curvature
                # Hessian of |v_j|: M_j' (I - vh vh') M_j / a_j = (M_j' M_j - g g') / a_j
                H = P + (w @ MtMu).reshape(n, n) - (g.T * w) @ g
            return A_R + C_u @ g, A_R @ du - b_R + C_u @ a, H
        G, H, r = A_R.copy(), P.copy(), A_R @ du - b_R
        for j in used:
            sl = cm.vec_slices[j]
            vj, Mj = v[sl], cm.M[sl]
            a = math.sqrt(float(vj @ vj))
            if not a > 0.0:
                return None
            vh = vj / a
            g = -(vh @ Mj)  # grad |v_j| in du
            G += np.outer(C_R[:, j], g)
            r = r + C_R[:, j] * a
            wj = float(C_R[:, j] @ lam)
            if wj != 0.0:
                H += (wj / a) * (Mj.T @ Mj - np.outer(g, g))
        return G, r, H

    K = np.zeros((n + m, n + m))
    if has_apex:
        K[n + n_r :, :n] = M_Z
        K[:n, n + n_r :] = M_Z.T
    rhs = np.empty(n + m)
    for it in range(max_iter):
        lin = linearise(du)
        if lin is None:
            return None
        G, r, H = lin
        K[:n, :n] = H
        K[n : n + n_r, :n] = G
        K[:n, n : n + n_r] = G.T
        rhs[:n] = -(P @ du + q)
        rhs[n : n + n_r] = -r
        if has_apex:
            rhs[n + n_r :] = b_Z - M_Z @ du
        sol, info = _dgesv(K, rhs)
        if info:  # exactly singular
            if why is not None:
                why.append("degenerate")
            return None
        step = sol[:n]
        du = du + step
        lam = sol[n : n + n_r]
        # quadratic convergence once the multipliers are known (given, or after one step):
        # after a step of 1e-7 the point is exact to ~1e-14 (and verified below)
        if not nonlinear or (
            (it or given) and not np.abs(step).max() > 1e-7 * (1.0 + np.abs(du).max())
        ):
            break
    else:
        return None
    if not np.all(np.isfinite(sol)):
        if why is not None:
            why.append("degenerate")
        return None
    zeta = sol[n + n_r :]
    # verification at the final point
    if nonlinear:
        lin = linearise(du, hessian=False)
        if lin is None:
            return None
        G = lin[0]
    grad = P @ du + q
    res = grad + G.T @ lam
    if has_apex:
        res += M_Z.T @ zeta
    scale = max(1.0, float(np.abs(q).max()), float(np.abs(grad - q).max()))
    if not np.abs(res).max() <= _KKT_TOL * scale:  # a singular system: dependent rows
        if why is not None:
            why.append("degenerate")
        return None
    lam_scale = max(1.0, float(np.abs(lam).max(initial=0.0)))
    if dual_check and n_r and lam.min() < -_KKT_TOL * lam_scale:
        return None
    if has_apex:
        zn = _amplitudes_of(cm, zeta, apex)
        budget = cm.C[rows][:, apex].T @ lam
        if np.any(zn > budget + _KKT_TOL * lam_scale):
            return None
    viol = cm.A_du @ du - b[:n_lin]
    if cm.C.shape[1]:
        viol += cm.C @ _amplitudes(cm, b[cm.vec_rows] - cm.M @ du)
    if viol.max() > _KKT_TOL * max(1.0, float(np.abs(b).max())):
        return None
    return du, _ActiveSet(rows, apex, lam, du)


def _row_gradients(cm: _CompiledMap, b: np.ndarray, rows: np.ndarray, apex, du) -> np.ndarray:
    """Gradients at ``du`` of the rows ``A_i du + sum_j C_ij |v_j(du)|`` (apex cones left
    out: their subgradients are the apex multipliers')."""
    grads = cm.A_du[rows]
    if cm.C.shape[1]:
        v = b[cm.vec_rows] - cm.M @ du
        grads = grads.copy()
        for j in np.flatnonzero(~apex & (np.abs(cm.C[rows]).sum(axis=0) > 0.0)):
            sl = cm.vec_slices[j]
            a = float(np.linalg.norm(v[sl]))
            if a > 0.0:
                grads += np.outer(cm.C[rows, j], -(v[sl] / a) @ cm.M[sl])
    return grads


def _independent_rows(
    cm: _CompiledMap, b: np.ndarray, rows: np.ndarray, apex: np.ndarray, du: np.ndarray, slack
) -> np.ndarray:
    """A subset of ``rows`` whose gradients at ``du`` are linearly independent of each other
    and of the apex cones' rows, the least slack first (at a degenerate vertex more rows
    bind than there are unknowns, e.g. a peak equal at several samples)."""
    grads = _row_gradients(cm, b, rows, apex, du)
    n = du.size
    Q = np.zeros((n, n))  # orthonormal rows spanning the kept gradients
    k = 0
    if apex.any():
        qz = np.linalg.qr(cm.M[apex[cm.vec_cone]].T)[0].T
        k = qz.shape[0]
        Q[:k] = qz
    keep = []
    for i in np.argsort(slack[rows], kind="stable"):
        if k == n:
            break
        g = grads[i]
        r = g - Q[:k].T @ (Q[:k] @ g)
        nr = float(np.linalg.norm(r))
        if nr > 1e-8 * max(float(np.linalg.norm(g)), np.finfo(float).tiny):
            Q[k] = r / nr
            k += 1
            keep.append(rows[i])
    return np.sort(np.asarray(keep, dtype=int))


def _degenerate_point(
    cm: _CompiledMap, P, q, b, rows: np.ndarray, apex: np.ndarray, du: np.ndarray, slack
) -> tuple[np.ndarray, _ActiveSet] | None:
    """The optimum at a degenerate vertex (``rows`` binding, their gradients dependent), or
    None: the point from an independent subset of the rows (:func:`_independent_rows`,
    multipliers of either sign), then multipliers ``>= 0`` over *all* the rows by
    nonnegative least squares, accepted when stationarity holds to ``_KKT_TOL`` (and the
    point satisfies every row, checked by :func:`_kkt_point`).  Structures with apex cones
    are left to the solver."""
    if apex.any():
        return None
    sub = _independent_rows(cm, b, rows, apex, du, slack)
    if not sub.size:
        return None
    out = _kkt_point(cm, P, q, b, sub, apex, du, None, dual_check=False)
    if out is None:
        return None
    x = out[0]
    grad = P @ x + q
    G = _row_gradients(cm, b, rows, apex, x)
    lam, res = nnls(G.T, -grad)
    scale = max(1.0, float(np.abs(q).max()), float(np.abs(grad - q).max()))
    if not res <= _KKT_TOL * scale:
        return None
    return x, _ActiveSet(rows, apex, lam, x)


def _amplitudes_of(cm: _CompiledMap, zeta: np.ndarray, apex: np.ndarray) -> np.ndarray:
    """``|zeta_j|`` per apex cone (``zeta`` stacked over the apex cones' vector rows)."""
    starts = np.cumsum([0, *cm.vec_sizes[apex]])[:-1]
    return np.sqrt(np.add.reduceat(zeta * zeta, starts))


class _PairNewton:
    """:func:`_kkt_point` for one binding structure when every cone is ``(t, 2-vector)`` (the
    allocation's amplitude cones), prepared once per structure and lean per iteration (the
    allocation's update calls it several times, each numpy call costs a microsecond): the
    gathers of the rows, of the cones that bind and of the apex cones done once, one stacked
    product per iteration for every linear map of ``du``, the Hessian of ``|v_j|`` for a
    2-vector as the rank one ``M_j' p_j p_j' M_j / |v_j|`` (``p_j`` the unit normal to
    ``v_j``), reductions on Python floats.  The same Newton iteration, stopping rule and
    verification as :func:`_kkt_point` (every row holds, ``lam >= 0``, the apex multipliers
    within their subdifferentials, stationarity to ``_KKT_TOL``), so an accepted point is *the*
    optimum; None when the structure is degenerate or the point does not verify."""

    def __init__(self, cm: _CompiledMap, rows: np.ndarray, apex: np.ndarray) -> None:
        n = cm.A_du.shape[1]
        self.rows, self.apex = rows, apex
        self.n, self.n_r = n, rows.size
        A_R = cm.A_du[rows]
        C_R = cm.C[rows]
        used = np.flatnonzero(~apex & (np.abs(C_R).sum(axis=0) > 0.0))
        self.nonlinear = used.size > 0
        self.c = c = used.size
        self.C_u = np.ascontiguousarray(C_R[:, used])
        self.C_uT = np.ascontiguousarray(self.C_u.T)
        assert cm.M3 is not None  # (cm.pairs)
        M3u = cm.M3[used]  # (c, 2, n)
        # [g_j | h_j] = vh_j' [-M_j | perp M_j]: the gradient of |v_j| and its normal part
        M4 = np.empty((c, 2, 2 * n))
        M4[:, :, :n] = -M3u
        M4[:, 0, n:] = M3u[:, 1]
        M4[:, 1, n:] = -M3u[:, 0]
        self.M4 = M4
        self.has_apex = bool(apex.any())
        apex_rows = apex[cm.vec_cone]
        M_Z = cm.M[apex_rows]
        self.M_Z = M_Z
        # every linear map of du an iteration needs, stacked: the used cones' vector parts,
        # the binding rows' linear parts, the apex cones' vector parts
        self.W = np.vstack([M3u.reshape(-1, n), A_R, M_Z])
        self.idx = np.concatenate(
            [cm.vec_rows[cm.vec_index[used].ravel()], rows, cm.vec_rows[apex_rows]]
        ).astype(int)
        self.o1, self.o2 = 2 * c, 2 * c + rows.size
        self.A_R = A_R
        self.budget_C = C_R[:, apex].T  # (n_apex, n_r): |zeta_j| <= (C' lam)_j
        self.m = m = rows.size + M_Z.shape[0]
        self.degenerate = m > n
        self.K = np.zeros((n + m, n + m))
        if self.has_apex:
            self.K[n + rows.size :, :n] = M_Z
            self.K[:n, n + rows.size :] = M_Z.T
        self.rhs = np.empty(n + m)
        self.zstarts = np.arange(0, M_Z.shape[0], 2)
        n_lin = cm.A_du.shape[0]
        # the verification's primal rows: A du - b_lin + C |b_vec - M du|
        self.V_all = np.vstack([cm.M, cm.A_du])
        self.V_idx = np.concatenate([cm.vec_rows, np.arange(n_lin)]).astype(int)
        self.n_vec = cm.M.shape[0]
        self.C_all = cm.C
        self.lu: tuple | None = None  # the last verified solve's factored KKT matrix and P
        self.WP: tuple | None = None  # (P, the stacked maps with P, and the verification's)

    def solve(self, cm: _CompiledMap, P, q, b, du, lam=None, max_iter: int = 8):
        """The verified optimum ``(du, _ActiveSet)`` from ``du`` (multipliers ``lam`` when
        known), or None."""
        if self.degenerate:
            return None
        n, n_r, o1, o2 = self.n, self.n_r, self.o1, self.o2
        K, rhs, M4, C_u, A_R = self.K, self.rhs, self.M4, self.C_u, self.A_R
        if self.WP is None or self.WP[0] is not P:  # the stacked maps and P (fixed per T)
            W_it = np.vstack([self.W, P])
            self.WP = (P, W_it, np.vstack([W_it, self.V_all]))
        W, W_ver = self.WP[1], self.WP[2]
        o3 = W.shape[0] - n
        # offsets of the stacked maps; -q for P: y[o3:] = -(P du + q), the stationarity's rhs;
        # the verification's rows below (every cone's vector part, every linear row)
        d_ver = np.concatenate([b[self.idx], -q, b[self.V_idx]])
        d = d_ver[: o3 + n]
        rhs_lin = rhs[n : n + n_r]
        given = lam is not None and lam.size == n_r
        lam = lam if given else np.zeros(n_r)
        sol = rhs
        nonlinear = self.nonlinear
        zero = not max(map(abs, du.tolist()))  # (a warm start: the maps of du vanish)
        # a warm start from the last optimum of this structure with the same P: its last KKT
        # matrix (factored) is the Newton matrix at du = 0 to the last step's size, so the
        # first step is a chord step with it (the iteration and the verification decide)
        last_lu = self.lu
        reuse = zero and given and nonlinear and last_lu is not None and last_lu[2] is P
        s_last = math.inf
        for it in range(max_iter):
            if zero and not it:
                y = d
                if reuse and last_lu is not None:
                    V0 = y[:o1].reshape(-1, 2)
                    a = np.hypot(V0[:, 0], V0[:, 1])
                    rhs_lin[:] = y[o1:o2] - C_u @ a
                    rhs[:n] = y[o3:]
                    if self.has_apex:
                        rhs[n + n_r :] = y[o2:o3]
                    sol, info = _lapack.dgetrs(last_lu[0], last_lu[1], rhs)[:2]
                    step = sol[:n]
                    du = du + step
                    lam = sol[n : n + n_r]
                    continue
            else:  # [vector parts, b_R - A_R du, apex vector parts, -(P du + q)]
                y = d - W @ du
            if nonlinear:
                V = y[:o1].reshape(-1, 1, 2)  # b_vec - M du
                a = np.hypot(V[:, 0, 0], V[:, 0, 1])
                if not min(a.tolist()) > 0.0:
                    return None
                gh = np.matmul(V / a[:, None, None], M4)  # (c, 1, 2n)
                g, h = gh[:, 0, :n], gh[:, 0, n:]
                G = A_R + C_u @ g
                np.matmul(h.T * ((lam @ C_u) / a), h, out=K[:n, :n])
                K[:n, :n] += P
                K[n : n + n_r, :n] = G
                K[:n, n : n + n_r] = G.T
                rhs_lin[:] = y[o1:o2] - C_u @ a
            elif it == 0:
                K[:n, :n] = P
                K[n : n + n_r, :n] = A_R
                K[:n, n : n + n_r] = A_R.T
                rhs_lin[:] = y[o1:o2]
            else:
                rhs_lin[:] = y[o1:o2]
            rhs[:n] = y[o3:]
            if self.has_apex:
                rhs[n + n_r :] = y[o2:o3]
            lu, piv, sol, info = _lapack.dgesv(K, rhs)
            if info:
                return None
            step = sol[:n]
            du = du + step
            lam = sol[n : n + n_r]
            if not nonlinear:
                break
            if it and max_iter <= 5 and n_r and min(lam.tolist()) < 0.0:
                return None  # a warm start whose multiplier turns negative: another structure
            if it or given:
                s_max = max(map(abs, step.tolist()))
                if not s_max > 1e-7 * (1.0 + max(map(abs, du.tolist()))):
                    break
                if it > 1 and max_iter <= 5 and s_max > 0.25 * s_last:
                    return None  # a warm start not converging quadratically: another structure
                s_last = s_max
        else:
            return None
        sl = sol.tolist()
        if not math.isfinite(math.fsum(sl)):
            return None
        zeta = sol[n + n_r :]
        # verification at the final point: every map of du in one product
        y = d_ver - W_ver @ du
        G = A_R
        if nonlinear:
            V = y[:o1].reshape(-1, 1, 2)
            a = np.hypot(V[:, 0, 0], V[:, 0, 1])
            if not min(a.tolist()) > 0.0:
                return None
            g = np.matmul(V / a[:, None, None], M4[:, :, :n])[:, 0]
            G = A_R + C_u @ g
        grad = -y[o3 : o3 + n]  # P du + q
        res = grad + lam @ G
        if self.has_apex:
            res += zeta @ self.M_Z
        gq = (grad - q).tolist()
        scale = max(1.0, max(map(abs, q.tolist())), max(map(abs, gq)))
        if not max(map(abs, res.tolist())) <= _KKT_TOL * scale:
            return None
        ll = lam.tolist()
        lam_scale = max([1.0, *map(abs, ll)])
        if n_r and min(ll) < -_KKT_TOL * lam_scale:
            return None
        if self.has_apex:
            zn = np.sqrt(np.add.reduceat(zeta * zeta, self.zstarts))
            if np.any(zn > self.budget_C @ lam + _KKT_TOL * lam_scale):
                return None
        r = y[o3 + n :]  # [b_vec - M du, b_lin - A du]
        nv = self.n_vec
        Va = r[:nv].reshape(-1, 2)
        viol = self.C_all @ np.hypot(Va[:, 0], Va[:, 1]) - r[nv:]
        if max(viol.tolist()) > _KKT_TOL * max(1.0, max(map(abs, b.tolist()))):
            return None
        if nonlinear:
            self.lu = (lu, piv, P)
        return du, _ActiveSet(self.rows, self.apex, lam, du)


class FlapLimitedAllocator(Allocator):
    """Blade-deflection-limited HHC allocation (see module docstring).

    Parameters
    ----------
    shape : (n_outputs, n_inputs)
        Shape of T (z = z0 + T u); e.g. (6, 6) for one actuator, (6, 12) for two.
    groups : sequence of ActuatorGroup
        Disjoint groups with indices < n_inputs.  Inputs in no group are unconstrained.
    weights : (Wz, Wu, Wdu), a mapping with those keys, or an object with those attributes
        (e.g. ``HHCWeights``).  Each a scalar (times I), a diagonal vector or a symmetric PSD
        matrix; J = z' Wz z + u' Wu u + du' Wdu du as in ``controllers/tmatrix.py``.
    n_blades, n_harmonic : int
        Number of blades N_b and the HHC harmonic N (usually N = N_b).
    constraint : 'sampled' or 'cone'
    n_azimuth : int, optional
        Samples per revolution (per blade) for the 'sampled' form, > 2 (N + 1); default
        ``12 (N + 1)`` (sampling factor sec(15 deg) = 1.0353).
    tighten : bool
        Divide the sampled limits by ``sampling_error_factor`` (guaranteed continuous limit).
    compiled : bool
        ``solve`` uses ``solve_compiled`` (default) or ``solve_parametric``.
    solver_options : mapping
        Clarabel settings (e.g. ``{'max_iter': 50}``) used identically by both paths;
        ``{'verbose': True}`` prints the solver's log (an unknown setting is an error).
    extra_constraints : callable, optional
        The hook for constraints of your own: ``extra_constraints(v_total, du)`` receives the
        cvxpy expressions of the total command ``u + du`` and the increment ``du`` (degrees,
        the allocator's input coordinates) and returns a list of cvxpy constraints, affine or
        second-order-cone, with constant coefficients (e.g. a hinge-moment limit
        ``[h @ v_total <= m_max]``).  They join the statement :attr:`problem`, and so both
        solve paths: the compiled path is derived from that statement.  The same callable
        object shares the compiled structure between allocators; ``max_feasible_scale`` does
        not apply it.
    load_limits : sequence of BladeLoadLimit, optional
        Limits on blade loads linear in the inputs (a servoflap's hinge moment, its flap
        rate), held at every instant as the deflection limits are (module docstring); they
        apply to ``max_feasible_scale`` too.
    polish : bool
        Replace an interior-point answer (either path) by the exact optimum of its binding
        structure when that is verified by the KKT conditions (module docstring); default
        True.  ``False`` returns the solver's iterate.

    Attributes
    ----------
    solve_counts : dict
        Compiled-path solves answered by the exact active-set shortcut (``"active_set"``) and
        by Clarabel (``"clarabel"``), and interior-point answers of either path replaced by
        the verified exact optimum (``"polished"``); see the module docstring.
    """

    def __init__(
        self,
        shape,
        groups: Sequence[ActuatorGroup],
        weights,
        n_blades: int,
        n_harmonic: int,
        *,
        constraint: str = "sampled",
        n_azimuth: int | None = None,
        tighten: bool = True,
        compiled: bool = True,
        solver_options: Mapping | None = None,
        extra_constraints: Callable[[Any, Any], Sequence[Any]] | None = None,
        load_limits: Sequence[BladeLoadLimit] = (),
        polish: bool = True,
    ):
        # ---- validation -------------------------------------------------------------------
        try:
            ny, nu = (int(v) for v in shape)
            ok = all(float(a) == int(a) for a in shape)
        except (TypeError, ValueError) as exc:
            raise InputError(f"shape must be (n_outputs, n_inputs), got {shape!r}") from exc
        if not ok or ny <= 0 or nu <= 0:
            raise InputError(f"shape must be two positive ints, got {shape!r}")
        self.n_outputs, self.n_inputs = ny, nu
        self.n_blades = check_int("n_blades", n_blades, 3)
        self.n_harmonic = check_int("n_harmonic", n_harmonic, 1)
        if constraint not in CONSTRAINT_KINDS:
            raise InputError(
                f"unknown constraint kind {constraint!r}; expected one of {CONSTRAINT_KINDS}"
            )
        self.constraint = constraint
        self.degree = self.n_harmonic + 1
        if n_azimuth is None:
            n_azimuth = DEFAULT_SAMPLES_PER_DEGREE * self.degree
        self.n_azimuth = check_int("n_azimuth", n_azimuth, 2 * self.degree + 1)
        groups = tuple(groups)
        if not groups:
            raise InputError("at least one ActuatorGroup is required")
        # 'sampled': per group 2 (position) + 2 (rate) rows per blade and azimuth over the
        # increment and the cone variables, built dense, stacked and handed to cvxpy / Clarabel
        # (copies: a factor 10)
        n_rows = 4 * len(groups) * self.n_blades * self.n_azimuth
        check_memory(
            8.0 * 10 * n_rows * (nu + 9),
            f"an allocator with {self.n_azimuth} azimuth samples x {self.n_blades} blades x "
            f"{len(groups)} actuator groups",
            f"use fewer azimuth samples (the default {DEFAULT_SAMPLES_PER_DEGREE} (N + 1) bounds "
            "the sampling error to 3.5 %)",
        )
        used: set[int] = set()
        for g in groups:
            if not isinstance(g, ActuatorGroup):
                raise InputError(f"groups must be ActuatorGroup instances, got {type(g).__name__}")
            if max(g.indices) >= nu:
                raise InputError(
                    f"group {g.name!r}: indices {g.indices} out of range for n_inputs = {nu}"
                )
            if used.intersection(g.indices):
                raise InputError(f"group {g.name!r} overlaps another group")
            used.update(g.indices)
        if len({g.name for g in groups}) != len(groups):
            raise InputError("group names must be unique")
        self.groups = groups
        if isinstance(weights, Mapping):
            missing = {"Wz", "Wu", "Wdu"} - set(weights)
            if missing:
                raise InputError(f"weights mapping lacks {sorted(missing)}")
            wz, wu, wdu = weights["Wz"], weights["Wu"], weights["Wdu"]
        elif all(hasattr(weights, k) for k in ("Wz", "Wu", "Wdu")):  # e.g. hhc's HHCWeights
            wz, wu, wdu = weights.Wz, weights.Wu, weights.Wdu
        else:
            try:
                wz, wu, wdu = weights
            except (TypeError, ValueError) as exc:
                raise InputError("weights must be (Wz, Wu, Wdu) or a mapping") from exc
        self._Rz = _weight_factor(wz, ny, "Wz")
        self._Ru = _weight_factor(wu, nu, "Wu")
        self._Rdu = _weight_factor(wdu, nu, "Wdu")
        self.Wz = np.zeros((ny, ny)) if self._Rz is None else self._Rz.T @ self._Rz
        self.Wu = np.zeros((nu, nu)) if self._Ru is None else self._Ru.T @ self._Ru
        self.Wdu = np.zeros((nu, nu)) if self._Rdu is None else self._Rdu.T @ self._Rdu
        self.tighten = bool(tighten)
        self.solver_options = dict(solver_options or {})
        verbose = self.solver_options.get("verbose", False)
        if not isinstance(verbose, bool):  # honoured (Clarabel's and cvxpy's log), not dropped
            raise InputError(f"solver_options verbose = {verbose!r}; allowed: True or False")
        self._settings = self._make_settings()  # validates solver_options

        # ---- blade-frame constraint data -------------------------------------------------
        self.sampling_factor = (
            float(sampling_error_factor(self.degree, self.n_azimuth)) if self.tighten else 1.0
        )
        self._rows = self._sample_rows()  # (A_s (m, 6), trim-free) per blade / azimuth
        self._amp_maps = self._amplitude_maps()  # [(2, 6)] for (N-1), N, (N+1)/rev
        #: values of the statement's group parameters (limit, trim, rate if any), in order
        self._group_vals: list[np.ndarray] = []
        for g in groups:
            lim, trim, rate = self._group_values(g)
            self._group_vals.append(np.asarray(lim))
            if self.constraint == "sampled":
                self._group_vals.append(trim)
            if g.rate_limit_deg is not None:
                self._group_vals.append(np.asarray(rate))

        self._W2 = 0.5 * (self.Wu + self.Wdu + (self.Wu + self.Wdu).T)
        self._has_W2 = bool(np.any(self._W2))
        self._trace_W2 = float(np.trace(self._W2))
        if self._has_W2:  # R2' R2 = W2, square (zero rows where W2 is singular)
            lam, vec = np.linalg.eigh(self._W2)
            self._R2 = np.sqrt(np.clip(lam, 0.0, None))[:, None] * vec.T
        self.last_status: str | None = None
        self._last: tuple | None = None  # (du, z, u, T) of the last accepted solution
        self._t_cache: tuple | None = None  # (T, _t_values(T)) of the last T
        #: compiled-path solves by the exact active-set shortcut and by Clarabel
        self.solve_counts = {"active_set": 0, "clarabel": 0, "polished": 0}
        self.polish = bool(polish)

        if extra_constraints is not None and not callable(extra_constraints):
            raise InputError(
                "extra_constraints must be a callable (v_total, du) -> list of cvxpy "
                f"constraints, got {type(extra_constraints).__name__}"
            )
        self.extra_constraints = extra_constraints
        self.load_limits = self._check_load_limits(load_limits)
        self._load_rows = [self._load_sample_rows(lim) for lim in self.load_limits]
        self._load_cones = [self._load_cone_maps(lim) for lim in self.load_limits]
        self._struct: _Structure | None = None
        self._compiled_ready = False
        self.compiled = False
        if compiled:
            self._compile()
            self.compiled = True

    # ------------------------------------------------------------------------------------
    # constraint data
    # ------------------------------------------------------------------------------------
    def _sample_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """Rows ``(a, c)`` with ``delta = a @ v + c @ trim`` at every blade / sampled azimuth.

        Each blade is sampled at ``n_azimuth`` equispaced values of its own azimuth; blades that
        see the same history (all of them when ``N % N_b == 0``) give identical rows, which are
        dropped.
        """
        return _blade_sample_rows(self.n_blades, self.n_harmonic, self.n_azimuth)

    @staticmethod
    def _amplitude_maps() -> list[np.ndarray]:
        """2x6 maps to the blade (N-1), N, (N+1)/rev (cos, sin) parts (``rotating_frame_matrix``).

        The amplitudes are the same for every blade (a blade phase only rotates each pair).
        """
        r = np.asarray(rotating_frame_matrix(), dtype=float)
        return [r[0:2], r[2:4], r[4:6]]

    def _check_load_limits(self, limits) -> tuple[BladeLoadLimit, ...]:
        try:
            out = tuple(limits)
        except TypeError as exc:
            raise InputError("load_limits must be a sequence of BladeLoadLimit") from exc
        for lim in out:
            if not isinstance(lim, BladeLoadLimit):
                raise InputError(
                    f"load_limits must hold BladeLoadLimit instances, got {type(lim).__name__}"
                )
            nb, _, ni = lim.coefficients.shape
            if nb != self.n_blades or ni != self.n_inputs:
                raise InputError(
                    f"load limit {lim.name!r}: coefficients for {nb} blades x {ni} inputs; the "
                    f"allocator has {self.n_blades} blades x {self.n_inputs} inputs"
                )
            if lim.frequencies.size and lim.frequencies.max() > self.degree:
                raise InputError(
                    f"load limit {lim.name!r}: frequencies up to {lim.frequencies.max():g}/rev; "
                    f"the sampled bound holds for at most N + 1 = {self.degree}/rev"
                )
        if len({lim.name for lim in out}) != len(out):
            raise InputError("load limit names must be unique")
        return out

    def _load_sample_rows(self, lim: BladeLoadLimit) -> tuple[np.ndarray, np.ndarray]:
        """Rows ``(a, c)`` with ``l = a @ v + c`` at every blade and sampled azimuth (the
        blades' coinciding rows dropped)."""
        e = np.exp(1j * np.outer(_azimuths(self.n_azimuth), lim.frequencies))  # (n_az, F)
        a = np.vstack([np.real(e @ lim.coefficients[q]) for q in range(self.n_blades)])
        off = np.asarray(lim.offset)
        c = np.concatenate([np.real(e @ off[q]) for q in range(self.n_blades)])
        # blades that see the same history give the same rows up to round-off (blade q at
        # psi_j is blade 0 at psi_j + 2 pi q / N_b, a sample too when N_b divides n_azimuth)
        ac = np.column_stack([a, c])
        scale = max(float(np.abs(ac).max(initial=0.0)), np.finfo(float).tiny)
        _, first = np.unique(np.round(ac / scale, 11), axis=0, return_index=True)
        first = np.sort(first)
        return a[first], c[first]

    def _load_cone_maps(self, lim: BladeLoadLimit) -> list[tuple[list[np.ndarray], float]]:
        """Per distinct blade: the (2, n_inputs) maps to each frequency's (Re, Im) amplitude
        and the bound ``limit - sum_f |offset_f|`` on the sum of their norms."""
        out: list[tuple[list[np.ndarray], float]] = []
        seen: set[bytes] = set()
        off = np.asarray(lim.offset)
        for q in range(self.n_blades):
            c, o = lim.coefficients[q], off[q]
            maps = [np.vstack([c[f].real, c[f].imag]) for f in range(c.shape[0]) if np.any(c[f])]
            # |M v| is the same function of v for two blades iff M'M is: then the blade's
            # cone repeats one already stated
            gram = [m.T @ m for m in maps]
            scale = max([float(np.abs(g).max()) for g in gram] + [np.finfo(float).tiny])
            tag = np.round(np.concatenate([g.ravel() / scale for g in gram] + [np.abs(o)]), 11)
            if tag.tobytes() in seen:
                continue
            seen.add(tag.tobytes())
            out.append((maps, lim.limit - float(np.abs(o).sum())))
        return out

    def _load_constraints(self, v_total) -> list:
        """The load limits on the total command (constants: they are fixed per structure)."""
        import cvxpy as cp

        cons = []
        for lim, (a, c), cones in zip(
            self.load_limits, self._load_rows, self._load_cones, strict=True
        ):
            rip: Any = 0.0
            for eps, idx in lim.ripple_terms:  # the ripple x the inputs' blade amplitudes
                sel = self._index_selector(idx)
                rip = rip + eps * cp.sum(
                    cp.hstack([cp.norm(cm @ sel @ v_total, 2) for cm in self._amp_maps])
                )
            if self.constraint == "sampled":
                e = a @ v_total + c
                bound = lim.limit / self.sampling_factor
                rip = rip / self.sampling_factor
                cons += [e + rip <= bound, -e + rip <= bound]
            else:
                for maps, bound in cones:
                    if maps:
                        amps = cp.sum(cp.hstack([cp.norm(m @ v_total, 2) for m in maps]))
                        cons.append(amps + rip <= bound)
        return cons

    def _index_selector(self, indices) -> np.ndarray:
        s = np.zeros((N_GROUP_INPUTS, self.n_inputs))
        s[np.arange(N_GROUP_INPUTS), list(indices)] = 1.0
        return s

    def load_peaks(self, u, n_azimuth: int = 720) -> dict[str, float]:
        """Peak ``max_{q, psi} |l_q(psi)|`` of each load limit's load for command ``u``,
        on ``n_azimuth`` azimuths per revolution (compare with the limit).

        Parameters
        ----------
        u : array_like, shape (n_inputs,)
            Total command harmonic vector (degrees).
        n_azimuth : int, optional
            Azimuths per revolution of the grid.

        Returns
        -------
        dict of str to float
            Load limit name -> peak (its unit).
        """
        u = np.asarray(u, dtype=float)
        if u.shape != (self.n_inputs,):
            raise InputError(f"u must have shape ({self.n_inputs},), got {u.shape}")
        psi = _azimuths(check_int("n_azimuth", n_azimuth, 1))
        return {lim.name: float(np.abs(lim.history(u, psi)).max()) for lim in self.load_limits}

    def _selector(self, g: ActuatorGroup) -> np.ndarray:
        s = np.zeros((N_GROUP_INPUTS, self.n_inputs))
        s[np.arange(N_GROUP_INPUTS), list(g.indices)] = 1.0
        return s

    def _limit_constraints(
        self, v_total, v_delta, g: ActuatorGroup, with_rate: bool, par: tuple | None = None
    ) -> list:
        """Constraints for one group on the total command and (optionally) its increment.

        ``par``: cvxpy Parameters ``(limit, trim, rate)`` standing for the group's values
        (:meth:`_group_values`), so that one statement serves every allocator of the same
        structure; ``None`` states them as constants.
        """
        import cvxpy as cp

        lim_v, trim_v, rate_v = self._group_values(g)
        lim, trim_deg, rate = par if par is not None else (lim_v, trim_v, rate_v)
        sel = self._selector(g)
        cons = []
        if self.constraint == "sampled":
            a, c = self._rows
            e = (a @ sel) @ v_total + c @ trim_deg
            if g.ripple > 0.0:  # the hold ripple: eps x the blade amplitudes, off the limit
                amps = cp.sum(cp.hstack([cp.norm(cm @ sel @ v_total, 2) for cm in self._amp_maps]))
                rip = (g.ripple / self.sampling_factor) * amps
                cons += [e + rip <= lim, -e + rip <= lim]
            else:
                cons += [e <= lim, -e <= lim]
            if with_rate and g.rate_limit_deg is not None:
                ed = (a @ sel) @ v_delta
                cons += [ed <= rate, -ed <= rate]
        else:
            amps = [cp.norm(cm @ sel @ v_total, 2) for cm in self._amp_maps]
            cons.append(cp.sum(cp.hstack(amps)) <= lim)
            if with_rate and g.rate_limit_deg is not None:
                damps = [cp.norm(cm @ sel @ v_delta, 2) for cm in self._amp_maps]
                cons.append(cp.sum(cp.hstack(damps)) <= rate)
        return cons

    def _group_values(self, g: ActuatorGroup) -> tuple[float, np.ndarray, float]:
        """(limit, trim, rate) of a group as the statement uses them: the sampled form's
        limits divided by the sampling factor, the cone form's amplitude budget."""
        trim = np.asarray(g.trim_deg, dtype=float)
        if self.constraint == "sampled":
            rate = math.nan if g.rate_limit_deg is None else g.rate_limit_deg
            return g.limit_deg / self.sampling_factor, trim, rate / self.sampling_factor
        rate = math.nan if g.rate_limit_deg is None else float(g.rate_limit_deg)
        return _cone_bound(g), trim, rate

    @property
    def problem(self):
        """The cvxpy statement of the allocation: the one formulation both solve paths use.

        DPP, with ``cp.Parameter`` for the data that change per update; built on first use
        and shared by every allocator of the same structure (:func:`_structure_key`).  The
        parametric path solves it through cvxpy; the compiled path hands Clarabel the conic
        program cvxpy compiles it to (:class:`_CompiledMap`)."""
        return self._structure().problem

    def _structure_key(self) -> tuple:
        """Everything the cvxpy statement depends on besides its parameter values."""
        groups = tuple((g.indices, g.rate_limit_deg is None, g.ripple) for g in self.groups)
        rz = 0 if self._Rz is None else self._Rz.shape[0]
        return (
            self.n_outputs,
            self.n_inputs,
            rz,
            self._Ru is not None,
            self._has_W2,
            self.n_blades,
            self.n_harmonic,
            self.n_azimuth,
            self.constraint,
            self.sampling_factor,
            groups,
            self.extra_constraints,
            tuple(lim.key for lim in self.load_limits),
        )

    def _structure(self) -> _Structure:
        if self._struct is None:
            key = self._structure_key()
            struct = _STRUCTURES.pop(key, None)
            if struct is None:
                struct = self._build_structure()
            _STRUCTURES[key] = struct  # most recently used last
            while len(_STRUCTURES) > _MAX_STRUCTURES:
                del _STRUCTURES[next(iter(_STRUCTURES))]
            self._struct = struct
        return self._struct

    def _build_structure(self) -> _Structure:
        """State the allocation in cvxpy (see ``_parameter_values`` for the normalisation).

        ``J / kappa = ||z_w + T_w du||^2 + (1/kappa) du' (Wu + Wdu) du + 2 g' du + const`` with
        ``z_w = Rz z / sqrt(kappa)``, ``T_w = Rz T / sqrt(kappa)``, ``g = Wu u / kappa`` and
        ``kappa`` the mean eigenvalue of the Hessian ``T' Wz T + Wu + Wdu``: the solver always
        sees an O(1) objective whatever the units of z (e.g. CT ~ 1e-4), which its absolute
        tolerances require.  The constant ``u' Wu u / kappa`` is dropped.  The constraints are
        the limits of every group on ``u + du`` (and rates on ``du``), then the user's
        ``extra_constraints(u + du, du)``.
        """
        import cvxpy as cp

        nu = self.n_inputs
        rz = 0 if self._Rz is None else self._Rz.shape[0]
        pz = cp.Parameter(rz, name="z_w") if rz else None
        pT = cp.Parameter((rz, nu), name="T_w") if rz else None
        pu = cp.Parameter(nu, name="u_curr")
        pg = cp.Parameter(nu, name="g") if self._Ru is not None else None
        pw = cp.Parameter((nu, nu), name="R_w") if self._has_W2 else None
        params: list[Any] = [p for p in (pz, pT, pu, pg, pw) if p is not None]
        n_dynamic = len(params)
        group_par = []
        for k, g in enumerate(self.groups):
            # the cone form folds the trim into its amplitude budget (the limit)
            sampled = self.constraint == "sampled"
            lim = cp.Parameter(name=f"limit_{k}")
            trim = cp.Parameter(3, name=f"trim_{k}") if sampled else np.zeros(3)
            rate = cp.Parameter(name=f"rate_{k}") if g.rate_limit_deg is not None else None
            group_par.append((lim, trim, rate))
            params += [lim] + ([trim] if sampled else []) + ([rate] if rate is not None else [])
        du = cp.Variable(nu, name="du")
        terms = []
        if pz is not None:
            terms.append(cp.sum_squares(pz + pT @ du))
        if pw is not None:  # R_w' R_w = (Wu + Wdu) / kappa
            terms.append(cp.sum_squares(pw @ du))
        if pg is not None:
            terms.append(2.0 * (pg @ du))
        obj = cp.Minimize(cp.sum(cp.hstack(terms))) if terms else cp.Minimize(0)
        cons = []
        for g, par in zip(self.groups, group_par, strict=True):
            cons += self._limit_constraints(pu + du, du, g, with_rate=True, par=par)
        cons += self._load_constraints(pu + du)
        if self.extra_constraints is not None:
            extra = self.extra_constraints(pu + du, du)
            try:
                extra = list(extra)
            except TypeError as exc:
                raise InputError(
                    "extra_constraints must return a list of cvxpy constraints, got "
                    f"{type(extra).__name__}"
                ) from exc
            if not all(isinstance(c, cp.constraints.constraint.Constraint) for c in extra):
                raise InputError("extra_constraints must return a list of cvxpy constraints")
            cons += extra
        problem = cp.Problem(obj, cons)
        if not problem.is_dpp():
            raise InputError(
                "extra_constraints made the allocation problem non-DPP: use constants (not new "
                "cvxpy Parameters or products of expressions) in the added constraints"
            )
        return _Structure(problem, du, params, n_dynamic)

    @property
    def _params(self) -> list:
        return self._structure().params

    @property
    def _du(self):
        return self._structure().du

    def _kappa(self, T: np.ndarray) -> float:
        hz = 0.0 if self._Rz is None else float(np.sum((self._Rz @ T) ** 2))
        k = (hz + float(np.trace(self._W2))) / self.n_inputs
        return k if (math.isfinite(k) and k > 0.0) else 1.0

    def _parameter_values(self, z, u, T) -> list[np.ndarray]:
        """Values of the problem's parameters (order of ``_params``) for (z_meas, u_curr, T)."""
        return self._dynamic_values(z, u, T) + self._group_vals

    def _dynamic_values(self, z, u, T) -> list[np.ndarray]:
        """Values of the parameters that change per update (the leading ``_params``)."""
        kappa, RzT_s, R2_s, s = self._t_values(T)
        vals = []
        if RzT_s is not None:
            vals += [(self._Rz @ z) * s, RzT_s]
        vals.append(u)
        if self._Ru is not None:
            vals.append(self.Wu @ u / kappa)
        if R2_s is not None:
            vals.append(R2_s)
        return vals

    def _t_values(self, T) -> tuple:
        """``(kappa, Rz T / sqrt(kappa), R2 / sqrt(kappa), 1 / sqrt(kappa))`` of T, kept for
        the last T (a loop's model T-matrix is the same update after update)."""
        cached = self._t_cache
        if cached is not None and _equal(cached[0], T):
            return cached[1]
        RzT = None if self._Rz is None else self._Rz @ T
        hz = 0.0 if RzT is None else float(np.vdot(RzT, RzT))
        kappa = (hz + self._trace_W2) / self.n_inputs  # as _kappa
        if not (math.isfinite(kappa) and kappa > 0.0):
            kappa = 1.0
        s = 1.0 / math.sqrt(kappa)
        out = (
            kappa,
            None if RzT is None else RzT * s,
            self._R2 * s if self._has_W2 else None,
            s,
        )
        self._t_cache = (np.array(T, dtype=float), out)
        return out

    # ------------------------------------------------------------------------------------
    # compiled path: Clarabel's data read from cvxpy's compilation of ``problem``
    # ------------------------------------------------------------------------------------
    def _compile(self) -> None:
        """Take the structure's compiled map (cvxpy's conic program, built once per structure)
        and the attributes the solve and the exact shortcut read from it."""
        cm = self._structure().compiled()
        self._map = cm
        self._A = cm.A
        self._cones = cm.cones
        self._nx = cm.nx
        self._P_pattern = cm.P_pattern
        self._P_rows, self._P_cols = cm.P_rows, cm.P_cols
        self._A_dense = cm.A_lin
        self._soc_parts = cm.soc_parts
        self._A_soc = cm.A_soc
        self._qp = cm.qp
        self._shortcut = cm.shortcut
        self._flat_static = cm.bind(self._group_vals)  # this allocator's limits applied
        self._solver = None
        self._solver_P = None
        self._active: _ActiveSet | None = None  # binding structure of the last exact optimum
        self._P_factor: tuple | None = None  # (P values, P, its inverse) for the shortcut
        self._newtons: dict[tuple, _PairNewton] = {}  # prepared per binding structure
        self._affine: tuple | None = None  # the data's affine form for the last T
        self._compiled_ready = True

    def _compiled_data(self, z, u, T):
        """Clarabel's (P values on the pattern, q, b) for the data (z_meas, u_curr, T).

        For a T seen on the last update too (a loop's model T-matrix), the data are affine in
        ``(z, u)``: ``q = q0 + Qz z + Qu u``, ``b = b0 + Bz z + Bu u``, with P fixed
        (:meth:`_CompiledMap.affine_update`, the normalisation folded in); built on the
        second update with the same T, checked against the map once."""
        aff = self._affine
        if aff is not None and _equal(aff[0], T):
            return aff[1], aff[2] + aff[3] @ z + aff[4] @ u, aff[5] + aff[6] @ z + aff[7] @ u
        repeat = self._t_cache is not None and _equal(self._t_cache[0], T)
        dyn = self._dynamic_values(z, u, T)
        data = self._map.data_bound(self._flat_static, dyn)
        if repeat:
            self._affine = self._affine_data(dyn, T, z, u, data)
        return data

    def _affine_data(self, dyn, T, z, u, data) -> tuple | None:
        """``(T, Pv, q0, Qz, Qu, b0, Bz, Bu)`` of :meth:`_compiled_data` for this T, or None."""
        kappa, _, _, s = self._t_values(T)
        names = self._dynamic_names()
        per = [i for i, nm in enumerate(names) if nm in ("z_w", "u_curr", "g")]
        out = self._map.affine_update(self._flat_static, dyn, per)
        if out is None:
            return None
        Pv, q0, Jq, b0, Jb = out
        nz, nu = self.n_outputs, self.n_inputs
        sizes = {"z_w": 0 if self._Rz is None else self._Rz.shape[0], "u_curr": nu, "g": nu}
        maps_q, maps_b, c0 = {}, {}, 0
        for nm in [names[i] for i in per]:
            k = sizes[nm]
            maps_q[nm], maps_b[nm] = Jq[:, c0 : c0 + k], Jb[:, c0 : c0 + k]
            c0 += k
        Qz, Bz = np.zeros((Jq.shape[0], nz)), np.zeros((Jb.shape[0], nz))
        if "z_w" in maps_q:  # z_w = s Rz z
            Qz, Bz = maps_q["z_w"] @ (s * self._Rz), maps_b["z_w"] @ (s * self._Rz)
        Qu, Bu = maps_q["u_curr"].copy(), maps_b["u_curr"].copy()
        if "g" in maps_q:  # g = Wu u / kappa
            Qu += maps_q["g"] @ (self.Wu / kappa)
            Bu += maps_b["g"] @ (self.Wu / kappa)
        aff = (np.array(T, dtype=float), Pv, q0, Qz, Qu, b0, Bz, Bu)
        # the affine form against the map at this update's data (once per T)
        q, b = q0 + Qz @ z + Qu @ u, b0 + Bz @ z + Bu @ u
        err = max(
            float(np.abs(Pv - data[0]).max(initial=0.0)),
            float(np.abs(q - data[1]).max(initial=0.0)) / max(1.0, float(np.abs(data[1]).max())),
            float(np.abs(b - data[2]).max(initial=0.0)) / max(1.0, float(np.abs(data[2]).max())),
        )
        return aff if err <= 1e-12 else None

    def _dynamic_names(self) -> list[str]:
        """Names of the per-update parameters, in the order of :meth:`_dynamic_values`."""
        names = ["z_w", "T_w"] if self._Rz is not None else []
        names.append("u_curr")
        if self._Ru is not None:
            names.append("g")
        if self._has_W2:
            names.append("R_w")
        return names

    def _make_settings(self):
        st = clarabel.DefaultSettings()
        st.verbose = False
        for k, v in self.solver_options.items():
            if not hasattr(st, k):
                raise InputError(f"unknown Clarabel setting {k!r}")
            setattr(st, k, v)
        return st

    # ------------------------------------------------------------------------------------
    # public API
    # ------------------------------------------------------------------------------------
    def _check_args(self, z_meas, u_curr, T):
        z = np.asarray(z_meas, dtype=float)
        u = np.asarray(u_curr, dtype=float)
        t = np.asarray(T, dtype=float)
        if z.shape != (self.n_outputs,):
            raise InputError(f"z_meas must have shape ({self.n_outputs},), got {z.shape}")
        if u.shape != (self.n_inputs,):
            raise InputError(f"u_curr must have shape ({self.n_inputs},), got {u.shape}")
        if t.shape != (self.n_outputs, self.n_inputs):
            raise InputError(
                f"T must have shape ({self.n_outputs}, {self.n_inputs}), got {t.shape}"
            )
        return z, u, t, _all_finite(z, u, t)

    def _finish(self, du, status, data):
        """Record and return ``(du, status)``; du = 0 unless status is 'optimal'."""
        # 'optimal_inaccurate' is held like any other non-optimal status; with the
        # normalisation of _parameter_values it was not seen in 800 random solves (T scaled
        # over 1e-5..10, trims up to the limit, rate limits).
        if status == "optimal" and (du is None or not _all_finite(du)):
            status = "solver_error"  # pragma: no cover - defensive
        self.last_status = status
        if status != "optimal":
            self._last = None
            return np.zeros(self.n_inputs), status
        du = np.asarray(du, dtype=float)
        self._last = (du, *data)  # (du: the solve's own array, never written; a copy returned)
        return du.copy(), status

    @property
    def last_objective(self) -> float | None:
        """J of the last accepted solution (None after a hold)."""
        return None if self._last is None else self.objective(*self._last)

    def solve(self, z_meas, u_curr, T) -> tuple[np.ndarray, str]:
        """Allocate one HHC update: ``(du, status)``; ``du = 0`` unless status == 'optimal'.

        Uses :meth:`solve_compiled` when :attr:`compiled`, else :meth:`solve_parametric`.

        Parameters
        ----------
        z_meas : array_like, shape (n_outputs,)
            Measured N/rev harmonic vector at the current command (units of the rows of T;
            g units in the toolbox's loops).
        u_curr : array_like, shape (n_inputs,)
            Current command harmonic vector (degrees).
        T : array_like, shape (n_outputs, n_inputs)
            Model T-matrix, per degree.

        Returns
        -------
        du : numpy.ndarray, shape (n_inputs,)
            Increment (degrees); zeros unless ``status == 'optimal'``.
        status : str
            cvxpy status string, or ``'nonfinite_input'`` (module docstring).
        """
        if self.compiled:
            return self.solve_compiled(z_meas, u_curr, T)
        return self.solve_parametric(z_meas, u_curr, T)

    def solve_parametric(self, z_meas, u_curr, T) -> tuple[np.ndarray, str]:
        """Solve through the cvxpy Parameter path (``prob.solve(solver=cp.CLARABEL)``).

        Parameters
        ----------
        z_meas : array_like, shape (n_outputs,)
            Measured N/rev harmonic vector at the current command (units of the rows of T;
            g units in the toolbox's loops).
        u_curr : array_like, shape (n_inputs,)
            Current command harmonic vector (degrees).
        T : array_like, shape (n_outputs, n_inputs)
            Model T-matrix, per degree.

        Returns
        -------
        du : numpy.ndarray, shape (n_inputs,)
            Increment (degrees); zeros unless ``status == 'optimal'``.
        status : str
            cvxpy status string, or ``'nonfinite_input'`` (module docstring).
        """
        import cvxpy as cp

        z, u, t, finite = self._check_args(z_meas, u_curr, T)
        if not finite:
            return self._finish(None, "nonfinite_input", None)
        problem = self.problem
        for p, v in zip(self._params, self._parameter_values(z, u, t), strict=True):
            p.value = v
        try:
            # warm_start only lets cvxpy re-use its cached Clarabel object (data update in
            # place); Clarabel itself is not warm-started, so the answer is unchanged
            problem.solve(solver=cp.CLARABEL, warm_start=True, **self.solver_options)
        except cp.error.SolverError:
            return self._finish(None, "solver_error", None)
        du, status = self._du.value, str(problem.status)
        if self.polish and status == "optimal" and du is not None:
            if not self._compiled_ready:
                self._compile()
            Pv, q, b = self._compiled_data(z, u, t)
            du = self._polish(Pv, q, b, np.asarray(du, dtype=float), remember=False)
        return self._finish(du, status, (z, u, t))

    def solve_compiled(self, z_meas, u_curr, T) -> tuple[np.ndarray, str]:
        """Solve with Clarabel's data built from the structure and a direct solver call.

        Parameters
        ----------
        z_meas : array_like, shape (n_outputs,)
            Measured N/rev harmonic vector at the current command (units of the rows of T;
            g units in the toolbox's loops).
        u_curr : array_like, shape (n_inputs,)
            Current command harmonic vector (degrees).
        T : array_like, shape (n_outputs, n_inputs)
            Model T-matrix, per degree.

        Returns
        -------
        du : numpy.ndarray, shape (n_inputs,)
            Increment (degrees); zeros unless ``status == 'optimal'``.
        status : str
            cvxpy status string, or ``'nonfinite_input'`` (module docstring).
        """
        if not self._compiled_ready:
            self._compile()
        z, u, t, finite = self._check_args(z_meas, u_curr, T)
        if not finite:
            return self._finish(None, "nonfinite_input", None)
        Pv, q, b = self._compiled_data(z, u, t)
        x = self._active_set_solution(Pv, q, b)
        if x is not None:
            self.solve_counts["active_set"] += 1
            return self._finish(x, "optimal", (z, u, t))
        self.solve_counts["clarabel"] += 1
        # Clarabel reports numerical trouble through its status; an exception here is bad data
        # (a programming error in the structure above), which must not pass for a solver status
        solver = self._solver
        if solver is not None and _CAN_UPDATE:
            # the sparsity is fixed: update in place (P only when it changed)
            if self._solver_P is not None and _equal(Pv, self._solver_P):
                solver.update(q=q, b=b)
            else:
                solver.update(P=Pv, q=q, b=b)
        else:
            P = sp.csc_matrix(
                (Pv, self._P_pattern.indices, self._P_pattern.indptr),
                shape=self._P_pattern.shape,
            )
            solver = clarabel.DefaultSolver(P, q, self._A, b, self._cones, self._settings)
            self._solver = solver if _CAN_UPDATE and solver.is_data_update_allowed() else None
        self._solver_P = Pv
        res = solver.solve()
        status = _CLARABEL_STATUS.get(str(res.status), "solver_error")
        if status == "optimal_inaccurate" and self.polish:
            # Clarabel stopped short of its tolerance; if the exact polish verifies a point
            # (the KKT conditions of its structure, feasibility included, checked
            # independently of the interior point) that point is the optimum
            before = self.solve_counts["polished"]
            x = np.asarray(res.x, dtype=float)[: self.n_inputs]
            if np.all(np.isfinite(x)):
                du = self._polish(Pv, q, b, x, (np.asarray(res.s), np.asarray(res.z)))
                if self.solve_counts["polished"] > before:
                    return self._finish(du, "optimal", (z, u, t))
        if status != "optimal":
            self._active = None
            return self._finish(None, status, None)
        du = np.asarray(res.x, dtype=float)[: self.n_inputs]
        if self.polish:
            du = self._polish(Pv, q, b, du, (np.asarray(res.s), np.asarray(res.z)))
        return self._finish(du, status, (z, u, t))

    def _P_dense(self, Pv) -> tuple[np.ndarray, np.ndarray | None]:
        """The cost's Hessian over du from its values on the pattern, and its inverse (None
        unless it is safely positive definite: then the optimum is unique)."""
        fac = self._P_factor
        if fac is None or not (fac[0] is Pv or _equal(fac[0], Pv)):
            n = self.n_inputs
            P = np.zeros((n, n))
            P[self._P_rows, self._P_cols] = Pv[: self._P_rows.size]
            P = P + np.triu(P, 1).T
            P_inv = None
            try:
                L = np.linalg.cholesky(P)
                if np.diag(L).min() ** 2 >= 1e-10 * np.diag(P).max():
                    L_inv = np.linalg.inv(L)
                    P_inv = L_inv.T @ L_inv
                # else positive definite in name only: leave it to the solver
            except np.linalg.LinAlgError:
                pass
            fac = self._P_factor = (Pv, P, P_inv)  # (Pv: a new array per T, never written)
        return fac[1], fac[2]

    def _polish(self, Pv, q, b, du, duals=None, remember: bool = True) -> np.ndarray:
        """The exact optimum near an interior-point solution ``du``, or ``du`` itself.

        The interior point stops at its tolerance: a binding row or a cone at its apex is
        located only to about sqrt(tolerance) (1e-5 in du for the cone form).  The binding
        structure is read from the solution (from the solver's duals ``(s, z)`` when given:
        rows with ``z > s``, cones with ``|s_j| < z_0 - |z_1|``; then from the slacks at the
        relative thresholds ``_POLISH_THRESHOLDS``) and :func:`_kkt_point` solves the KKT
        conditions of that structure exactly; the first point verified optimal is returned
        (and remembered for the next update's shortcut), else ``du`` unchanged.
        """
        cm = self._map
        P, P_inv = self._P_dense(Pv)
        n = self.n_inputs
        if P_inv is None or not cm.kkt or np.any(q[n:]):
            return du
        n_lin = cm.A_du.shape[0]
        tried: set[tuple[bytes, bytes]] = set()
        amp = _amplitudes(cm, b[cm.vec_rows] - cm.M @ du)
        slack: np.ndarray | None = None
        for k in range(-1, len(_POLISH_THRESHOLDS)):
            if k < 0:  # from the duals
                if duals is None:
                    continue
                s, zd = duals
                rows = np.flatnonzero(zd[:n_lin] > s[:n_lin])
                # a cone at its apex: s = 0 and z inside the cone, |s_j| < z_0 - |z_1|
                z1 = _amplitudes(cm, zd[cm.vec_rows])
                s_all = np.sqrt(_amplitudes(cm, s[cm.vec_rows]) ** 2 + s[cm.cone_heads] ** 2)
                apex = s_all < zd[cm.cone_heads] - z1
                lam = zd[rows]
            else:  # from the slacks
                if slack is None:
                    slack = b[:n_lin] - cm.A_du @ du - cm.C @ amp
                theta = _POLISH_THRESHOLDS[k] * max(1.0, float(np.abs(b).max()))
                rows, apex, lam = np.flatnonzero(slack <= theta), np.asarray(amp <= theta), None
            key = (rows.tobytes(), apex.tobytes())
            if key in tried:
                continue
            tried.add(key)
            out = self._solve_structure(P, q[:n], b, rows, apex, du, lam)
            if out is not None:
                if remember:
                    self._active = out[1]
                self.solve_counts["polished"] += 1
                return out[0]
        if remember:
            self._active = None
        return du

    def _solve_structure(self, P, q, b, rows, apex, du, lam, warm: bool = False):
        """:func:`_kkt_point` for the structure, then, with dependent binding rows (a
        degenerate vertex), :func:`_degenerate_point`."""
        cm = self._map
        why: list = []
        if cm.pairs:
            key = (rows.tobytes(), apex.tobytes())
            newton = self._newtons.pop(key, None)
            if newton is None:
                newton = _PairNewton(cm, rows, apex)
            self._newtons[key] = newton  # most recently used last
            if len(self._newtons) > _MAX_NEWTONS:
                del self._newtons[next(iter(self._newtons))]
            if newton.degenerate:
                why.append("degenerate")
                out = None
            else:
                # a warm start that needs more than 5 steps is a structure that changed
                out = newton.solve(cm, P, q, b, du, lam, max_iter=5 if warm else 8)
        else:
            out = _kkt_point(cm, P, q, b, rows, apex, du, lam, why=why)
        if out is None and why and rows.size > 1 and not apex.any():
            n_lin = cm.A_du.shape[0]
            amp = _amplitudes(cm, b[cm.vec_rows] - cm.M @ du)
            slack = b[:n_lin] - cm.A_du @ du - cm.C @ amp
            out = _degenerate_point(cm, P, q, b, rows, apex, du, slack)
        return out

    def _active_set_solution(self, Pv, q, b) -> np.ndarray | None:
        """The optimum if no limit binds or the last binding structure still holds, else None.

        The unconstrained optimum ``x0 = -P^-1 q`` is accepted if every row holds with each
        amplitude bound at the norm it bounds (the cost does not depend on the bounds); then
        the binding rows and apex cones of the last verified optimum are tried with
        :func:`_kkt_point` (an equality-constrained QP solved directly in the sampled form
        without cones, a few Newton steps with them), accepted only if verified optimal.
        Either makes it the unique optimum of the strictly convex problem.
        """
        n = self.n_inputs
        if not self._shortcut:
            return None
        P, P_inv = self._P_dense(Pv)
        if P_inv is None:
            return None
        cm = self._map
        warm_first = cm.pairs and self.constraint == "cone"
        if warm_first:  # the cone form: the last structure first (it mostly holds)
            out = self._warm_solution(P, q, b)
            if out is not None:
                return out
        n_lin = cm.A_du.shape[0]
        x0 = -(P_inv @ q[:n])
        if cm.kkt:  # every t a cone's bound: each at the norm it bounds
            viol = cm.A_du @ x0 - b[:n_lin]
            if cm.C.shape[1]:
                viol += cm.C @ _amplitudes(cm, b[cm.vec_rows] - cm.M @ x0)
        else:
            x = np.zeros(self._nx)
            x[:n] = x0
            vec = b[n_lin:] - self._A_soc @ x0
            for t_col, rows in self._soc_parts:
                x[t_col] = np.linalg.norm(vec[rows.start - n_lin : rows.stop - n_lin])
            viol = self._A_dense @ x - b[:n_lin]
        if viol.max(initial=-math.inf) <= 1e-9 * max(1.0, float(np.abs(b).max())):
            return x0
        return None if warm_first else self._warm_solution(P, q, b)

    def _warm_solution(self, P, q, b) -> np.ndarray | None:
        """The optimum with the last verified binding structure (:meth:`_solve_structure`
        from ``du = 0`` with the last multipliers), or None when it does not verify."""
        n = self.n_inputs
        cm, last = self._map, self._active
        if last is None or not cm.kkt or np.any(q[n:]) or not (last.rows.size or last.apex.any()):
            return None
        # from du = 0: u is the last optimum's total command (u + du of the last update)
        out = self._solve_structure(
            P, q[:n], b, last.rows, last.apex, np.zeros(n), last.lam, warm=True
        )
        if out is None:
            return None
        self._active = out[1]
        return out[0]

    def objective(self, du, z_meas, u_curr, T) -> float:
        """J(du) for the given data (the cost minimised by ``solve``).

        ``J = z' Wz z + u' Wu u + du' Wdu du`` with ``z = z_meas + T du``, ``u = u_curr + du``.

        Parameters
        ----------
        du : array_like, shape (n_inputs,)
            Increment (degrees).
        z_meas : array_like, shape (n_outputs,)
            Measured N/rev harmonic vector at the current command (units of the rows of T;
            g units in the toolbox's loops).
        u_curr : array_like, shape (n_inputs,)
            Current command harmonic vector (degrees).
        T : array_like, shape (n_outputs, n_inputs)
            Model T-matrix, per degree.

        Returns
        -------
        float
        """
        z, u, t, _ = self._check_args(z_meas, u_curr, T)
        du = np.asarray(du, dtype=float)
        r = z + t @ du
        v = u + du
        return float(r @ self.Wz @ r + v @ self.Wu @ v + du @ self.Wdu @ du)

    def unconstrained_optimum(self, z_meas, u_curr, T) -> np.ndarray:
        """Closed-form minimiser of J without limits (minimum-norm if J is not strictly convex):

        ``(T' Wz T + Wu + Wdu) du = -(T' Wz z + Wu u)``.

        Parameters
        ----------
        z_meas : array_like, shape (n_outputs,)
            Measured N/rev harmonic vector at the current command (units of the rows of T;
            g units in the toolbox's loops).
        u_curr : array_like, shape (n_inputs,)
            Current command harmonic vector (degrees).
        T : array_like, shape (n_outputs, n_inputs)
            Model T-matrix, per degree.

        Returns
        -------
        numpy.ndarray, shape (n_inputs,)
            Increment du (degrees).
        """
        z, u, t, _ = self._check_args(z_meas, u_curr, T)
        hess = t.T @ self.Wz @ t + self.Wu + self.Wdu
        rhs = -(t.T @ self.Wz @ z + self.Wu @ u)
        return np.linalg.lstsq(hess, rhs, rcond=None)[0]

    def blade_peaks(self, u) -> dict[str, float]:
        """Continuous-azimuth peak ``max_{q, psi} |delta_q(psi)|`` of each group for command ``u``.

        Uses :func:`hhc.core.bladeframe.peak_blade_deflection` (trim included); compare with
        ``limit_deg``.

        Parameters
        ----------
        u : array_like, shape (n_inputs,)
            Total command harmonic vector (degrees).

        Returns
        -------
        dict of str to float
            Group name -> peak blade deflection (degrees).
        """
        u = np.asarray(u, dtype=float)
        if u.shape != (self.n_inputs,):
            raise InputError(f"u must have shape ({self.n_inputs},), got {u.shape}")
        return group_peaks(u, self.groups, self.n_blades, self.n_harmonic)

    def max_feasible_scale(
        self,
        z_dist,
        T,
        target_reduction: float = 0.9,
        *,
        return_command: bool = False,
        method: str = "clarabel",
    ):
        """Authority: largest s such that s * z_dist can be reduced by ``target_reduction``.

        Solves the single SOCP (homogeneous in (u, s), so no bisection is needed)

            max s   s.t.  ||Wz^{1/2} (s z_dist + T u)|| <= (1 - r) s ||Wz^{1/2} z_dist||,
                          u within every group's position limit (same constraint form),
                          s >= 0,      (r = target_reduction)

        with u the total (steady) HHC command; rate limits do not apply to a steady state.
        This is an analysis tool (no command is issued), so an 'optimal_inaccurate' solve is
        accepted here.

        Parameters
        ----------
        z_dist : array_like, shape (n_outputs,)
            Shape of the disturbance harmonic vector (units of the rows of T); scaled by s.
        T : array_like, shape (n_outputs, n_inputs)
            T-matrix, per degree.
        target_reduction : float, optional
            Required reduction r in (0, 1] of the weighted norm (0.9: 90 %).
        return_command : bool, optional
            Also return the steady command that achieves it.
        method : {"clarabel", "cvxpy"}, optional
            ``"clarabel"``: the SOCP's data built from the structure and handed to Clarabel
            directly (no cvxpy import); ``"cvxpy"``: the same problem stated in cvxpy (the
            specification the tests compare it with).

        Returns
        -------
        s : float
            The scale (``inf`` if unbounded, ``0.0`` if no s > 0 is possible, including a trim
            beyond its limit).
        u : numpy.ndarray or None
            Only with ``return_command=True``: the total command (degrees), ``None`` when
            ``s`` is ``inf`` or 0 by infeasibility.

        Raises
        ------
        InputError
            If the shapes are wrong, the data not finite, ``target_reduction`` outside (0, 1],
            ``Wz = 0`` or ``z_dist`` has zero weighted norm.
        RunError
            If the solver fails or returns an unexpected status.
        """
        z = np.asarray(z_dist, dtype=float)
        t = np.asarray(T, dtype=float)
        if z.shape != (self.n_outputs,) or t.shape != (self.n_outputs, self.n_inputs):
            raise InputError(
                f"z_dist must have shape ({self.n_outputs},) and T "
                f"({self.n_outputs}, {self.n_inputs}); got {z.shape}, {t.shape}"
            )
        if not (np.all(np.isfinite(z)) and np.all(np.isfinite(t))):
            raise InputError("z_dist and T must be finite")
        r = float(target_reduction)
        if not (0.0 < r <= 1.0):
            raise InputError(f"target_reduction must be in (0, 1], got {target_reduction!r}")
        if self._Rz is None:
            raise InputError("max_feasible_scale needs a nonzero Wz")
        base = float(np.linalg.norm(self._Rz @ z))
        if base == 0.0:
            raise InputError("z_dist has zero weighted norm ||Wz^{1/2} z_dist||")
        if method not in ("clarabel", "cvxpy"):
            raise InputError(f"method = {method!r}; allowed: 'clarabel', 'cvxpy'")
        # both sides divided by ``base``: O(1) data whatever the units of z
        zn, tn = self._Rz @ z / base, self._Rz @ t / base
        if method == "clarabel":
            status, s_val, u_val = self._scale_clarabel(zn, tn, r)
        else:
            status, s_val, u_val = self._scale_cvxpy(zn, tn, r)
        if status in ("unbounded", "unbounded_inaccurate"):
            val, cmd = math.inf, None
        elif status in ("infeasible", "infeasible_inaccurate"):
            val, cmd = 0.0, None
        elif status in ("optimal", "optimal_inaccurate"):
            val, cmd = max(float(s_val), 0.0), np.asarray(u_val, dtype=float)
        else:
            raise RunError(f"max_feasible_scale: solver status {status!r}")
        return (val, cmd) if return_command else val

    def _scale_clarabel(self, zn, tn, r):
        """max_feasible_scale's SOCP in Clarabel's form: x = [u, s, t] (t: amplitude bounds
        ``t_k >= |C_k u|``, three per group in the cone form and per group with a hold ripple
        in the sampled form), minimise -s subject to -s <= 0, the limits of every group on u
        (as in :meth:`_limit_constraints`, without rates), and ((1 - r) s, zn s + tn u) in the
        second-order cone."""
        n = self.n_inputs
        sampled = self.constraint == "sampled"
        with_t = [not sampled or g.ripple > 0.0 for g in self.groups]
        nx = n + 1 + 3 * sum(with_t)
        lin_A, lin_b, soc = [np.zeros((1, nx))], [np.zeros(1)], []
        lin_A[0][0, n] = -1.0  # s >= 0
        t0 = n + 1
        for g, has_t in zip(self.groups, with_t, strict=True):
            sel = self._selector(g)
            if has_t:  # (t_k, C_k u) in SOC(3)
                for j, cm in enumerate(self._amp_maps):
                    rows = np.zeros((3, nx))
                    rows[0, t0 + j] = -1.0
                    rows[1:, :n] = -(cm @ sel)
                    soc.append(rows)
            if sampled:  # +-(M u + trim) + (eps / c) sum_k t_k <= limit / c
                a, c = self._rows
                M = np.zeros((a.shape[0], nx))
                M[:, :n] = a @ sel
                if has_t:
                    M[:, t0 : t0 + 3] = g.ripple / self.sampling_factor
                lim = g.limit_deg / self.sampling_factor
                trim = c @ np.asarray(g.trim_deg)
                M_neg = M.copy()
                M_neg[:, :n] *= -1.0
                lin_A += [M, M_neg]
                lin_b += [lim - trim, lim + trim]
            else:  # sum_k t_k <= (limit - max|trim|) / (1 + eps)
                row = np.zeros((1, nx))
                row[0, t0 : t0 + 3] = 1.0
                lin_A.append(row)
                lin_b.append(np.array([_cone_bound(g)]))
            t0 += 3 if has_t else 0
        # the load limits (:meth:`_load_constraints`): sampled rows, or amplitude cones whose
        # bounds t are extra columns
        n_cone_t = 0 if sampled else sum(len(m) for c in self._load_cones for m, _ in c)
        n_cone_t += 3 * sum(len(lim.ripple_terms) for lim in self.load_limits)
        if n_cone_t:
            nx += n_cone_t
            lin_A = [np.hstack([x, np.zeros((x.shape[0], n_cone_t))]) for x in lin_A]
            soc = [np.hstack([x, np.zeros((x.shape[0], n_cone_t))]) for x in soc]
        for lim, (a, c), cones in zip(
            self.load_limits, self._load_rows, self._load_cones, strict=True
        ):
            rip_row = np.zeros(nx)  # + ripple x (t of the three blade amplitudes)
            for eps, idx in lim.ripple_terms:
                sel = self._index_selector(idx)
                for cm in self._amp_maps:
                    rows = np.zeros((3, nx))
                    rows[0, t0] = -1.0
                    rows[1:, :n] = -(cm @ sel)
                    soc.append(rows)
                    rip_row[t0] = eps
                    t0 += 1
            if sampled:
                M = np.zeros((a.shape[0], nx))
                M[:, :n] = a
                bound = lim.limit / self.sampling_factor
                M_neg = -M
                M[:, n + 1 :] += rip_row[n + 1 :] / self.sampling_factor
                M_neg[:, n + 1 :] += rip_row[n + 1 :] / self.sampling_factor
                lin_A += [M, M_neg]
                lin_b += [bound - c, bound + c]
                continue
            for maps, bound in cones:
                if not maps:
                    continue
                row = rip_row[None, :].copy()
                for cm in maps:  # (t_k, C_k u) in SOC(3)
                    rows = np.zeros((3, nx))
                    rows[0, t0] = -1.0
                    rows[1:, :n] = -cm
                    soc.append(rows)
                    row[0, t0] = 1.0
                    t0 += 1
                lin_A.append(row)
                lin_b.append(np.array([bound]))
        res = np.zeros((1 + tn.shape[0], nx))
        res[0, n] = -(1.0 - r)
        res[1:, :n], res[1:, n] = -tn, -zn
        soc.append(res)
        A = sp.csc_matrix(np.vstack([*lin_A, *soc]))
        b = np.concatenate([*lin_b, np.zeros(sum(x.shape[0] for x in soc))])
        cones = [clarabel.NonnegativeConeT(sum(x.shape[0] for x in lin_A))]
        cones += [clarabel.SecondOrderConeT(x.shape[0]) for x in soc]
        q = np.zeros(nx)
        q[n] = -1.0
        solver = clarabel.DefaultSolver(sp.csc_matrix((nx, nx)), q, A, b, cones, self._settings)
        out = solver.solve()
        status = _CLARABEL_STATUS.get(str(out.status), "solver_error")
        x = np.asarray(out.x, dtype=float)
        return status, x[n], x[:n]

    def _scale_cvxpy(self, zn, tn, r):
        """max_feasible_scale's SOCP stated in cvxpy (the specification)."""
        import cvxpy as cp

        u = cp.Variable(self.n_inputs)
        s = cp.Variable(nonneg=True)
        cons = [cp.norm(zn * s + tn @ u, 2) <= (1.0 - r) * s]
        for g in self.groups:
            cons += self._limit_constraints(u, None, g, with_rate=False)
        cons += self._load_constraints(u)
        prob = cp.Problem(cp.Maximize(s), cons)
        try:
            prob.solve(solver=cp.CLARABEL, **self.solver_options)
        except cp.error.SolverError as exc:
            raise RunError("max_feasible_scale: solver failed") from exc
        return str(prob.status), s.value, u.value


class PositionLimitedAllocator(Allocator, PositionFrame):
    """A :class:`FlapLimitedAllocator` that bounds the steady actuator *positions*.

    ``solve(z, u, T)`` solves the allocation in the position coordinates ``v = P u`` (model
    ``T P^-1``, weights transformed so that the cost is unchanged) and returns the command
    increment ``du = P^-1 dv``.  Same interface as the allocator (``solve``, ``last_status``,
    ``max_feasible_scale``, ``blade_peaks``), so it plugs into ``TMatrixController(allocator=...)``.

    Parameters
    ----------
    P : (2m, 2m) position map (:meth:`hhc.core.discrete.DiscretePlant.position_map`)
    groups : actuator groups (:func:`actuator_groups`)
    weights : HHC weights (``HHCWeights``) in command coordinates
    n_blades, n_harmonic : rotor blades and HHC harmonic
    n_outputs : length 2p of the harmonic vector z (6: CT, CM, CL)
    **options : passed to ``FlapLimitedAllocator`` (``constraint``, ``n_azimuth``, ...)
    """

    def __init__(
        self, P, groups, weights, n_blades: int, n_harmonic: int, *, n_outputs: int = 6, **options
    ) -> None:
        P = np.asarray(P, dtype=float)
        m2 = P.shape[0]
        if P.shape != (m2, m2) or not np.all(np.isfinite(P)):
            raise InputError(f"position map P must be a finite square matrix; got {P.shape}")
        self.P_inv = np.linalg.inv(P)
        wz, wu, wdu = (np.asarray(w, dtype=float) for w in (weights.Wz, weights.Wu, weights.Wdu))
        Pi = self.P_inv

        def to_v(w):
            full = float(w) * np.eye(m2) if w.ndim == 0 else w
            return Pi.T @ full @ Pi if np.any(full) else 0.0

        self.inner = FlapLimitedAllocator(
            (int(n_outputs), m2),
            groups,
            (wz, to_v(wu), to_v(wdu)),
            n_blades,
            n_harmonic,
            **options,
        )
        self._frame(P, self.inner.groups, n_blades, n_harmonic)
        self._T_cache: tuple | None = None  # (T, T P^-1) of the last update

    @property
    def last_status(self) -> str | None:
        return self.inner.last_status

    def solve(self, z_meas, u_curr, T) -> tuple[np.ndarray, str]:
        """Allocate one HHC update in position coordinates and map it back to commands.

        Parameters
        ----------
        z_meas : array_like, shape (2p,)
            Measured N/rev hub-load harmonic vector (g units).
        u_curr : array_like, shape (2m,)
            Current command harmonic vector (degrees).
        T : array_like, shape (2p, 2m)
            Model T-matrix in command coordinates (g per degree).

        Returns
        -------
        du : numpy.ndarray, shape (2m,)
            Command increment ``P^-1 dv`` (degrees); zeros unless ``status == 'optimal'``.
        status : str
            The inner allocator's status.
        """
        u = np.asarray(u_curr, dtype=float)
        T = np.asarray(T, float)
        cached = self._T_cache
        if cached is None or not _equal(cached[0], T):  # the model T: mostly unchanged
            cached = self._T_cache = (T.copy(), T @ self.P_inv)
        dv, status = self.inner.solve(z_meas, self.P @ u, cached[1])
        return self.P_inv @ dv, status

    def max_feasible_scale(
        self, z_dist, T, target_reduction: float = 0.9, *, method: str = "clarabel"
    ):
        """Authority scale (see ``FlapLimitedAllocator.max_feasible_scale``) of the positions.

        Parameters
        ----------
        z_dist : array_like, shape (2p,)
            Shape of the disturbance harmonic vector (g units), scaled by s.
        T : array_like, shape (2p, 2m)
            T-matrix in command coordinates (g per degree).
        target_reduction : float, optional
            Required reduction in (0, 1] (0.9: 90 %).
        method : {"clarabel", "cvxpy"}, optional
            Clarabel directly (default) or the cvxpy statement of the same SOCP.

        Returns
        -------
        float
            The largest scale s with the steady positions within every limit.
        """
        return self.inner.max_feasible_scale(
            z_dist, np.asarray(T, float) @ self.P_inv, target_reduction, method=method
        )
