"""Exact per-update map of the lifted sampled-data HHC loop, and its robustness to T-matrix error.

The quasi-static HHC theory (:func:`hhc.controllers.tmatrix.update_map`) treats the rotor as the
static map ``z = z0 + T u``; it holds only if the rotor and the actuators settle completely
between two updates.  This module analyses the loop the simulation actually runs.

Lifted loop
-----------
The discretized plant (:func:`hhc.core.discrete.discretize`) gives the per-revolution maps of the
state ``x_r`` at the start of revolution ``r`` under the N/rev command harmonics ``u_r`` held
over that revolution::

    x_{r+1} = Phi_rev x_r + L_u u_r (+ disturbance),    z_r = G^-1 (Z_x x_r + Z_u u_r) (+ ...)

with ``z_r`` the measured N/rev hub-load harmonics in g units (``G`` = ``plant.g_reference``
per cos/sin pair, as in :func:`hhc.core.simulation.simulate`).
:class:`~hhc.controllers.TMatrixController` holds each command for
``D = max(update_every, settle_revs + 1)`` revolutions (its update() timing notes), and at
the end of the last one uses the measurement of that revolution, or with ``average`` the mean
over the settled revolutions ``j = settle_revs .. D - 1`` of the interval (``j = 0`` is the
first revolution of the command).  With ``xi_k`` the state at the start of
the interval of command ``u_k`` and ``S_j = sum_{i<j} Phi_rev^i``::

    xi_{k+1} = A xi_k + B u_k,        A = Phi_rev^D,  B = S_D L_u
    z_k      = Cx xi_k + Cu u_k,      Cx = G^-1 Z_x mean_j Phi_rev^j,
                                      Cu = G^-1 (Z_x mean_j S_j L_u + Z_u)
    u_{k+1}  = u_k - alpha (K z_k + Ku u_k)

so the per-update map of ``[xi; u]`` is ``M = [[A, B], [-alpha K Cx, I - alpha (K Cu + Ku)]]``
(:class:`UpdateMap`); the loop converges iff ``rho(M) < 1`` and the error contracts by
``rho(M)`` per update, ``rho(M)^(1/D)`` per revolution.  ``K, Ku`` are the gains of
:func:`~hhc.controllers.tmatrix.optimal_gain` on the controller's model ``T_hat`` (any model error).
The map is the same for every HHC-family controller in its linear region: fixed gain; the
clipped HHC of :class:`hhc.controllers.limiters.ClippedHHCAllocator` while nothing clips;
an identified HHC with its estimate frozen (probing is an exogenous input and does not change
``M``); and the convex allocation (:class:`hhc.controllers.allocation.PositionLimitedAllocator`)
while no limit is active
(its unconstrained minimiser is the fixed-gain increment with the same weights, in any
coordinates).  When the rotor settles fully, ``Cx -> 0`` and ``Cu ->`` the sampled T-matrix, and
``M`` becomes block triangular with the quasi-static ``I - alpha (K T + Ku)`` as its input block.

Only ``Phi_rev, L_u, Z_x, Z_u`` and ``plant.g_reference`` of the plant are used, so any plant
with per-revolution lifted maps (a periodic rotor lifted over a revolution as well) can be
analysed.

Robustness to model error (margins, the radius map, the worst case over an uncertainty set) is
:mod:`hhc.analysis.robustness`.

References
----------
Johnson, W., "Self-Tuning Regulators for Multicyclic Control of Helicopter Vibration",
NASA TP-1996, 1982 (quasi-static update and its phase bound).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hhc._validation import FloatArray, check_array, check_int, check_real
from hhc.controllers.tmatrix import HHCDesign, TMatrixController, optimal_gain
from hhc.errors import InputError

__all__ = [
    "LiftedLoopPlant",
    "ObservedRadius",
    "SEPARATION",
    "UpdateMap",
    "design_update_map",
    "lift_plant",
    "loop_spectral_radius",
    "loop_update_map",
    "observed_radius",
    "revolutions_to",
    "steady_tmatrix",
    "update_matrix",
]


def revolutions_to(radius: float, period: int, factor: float) -> float:
    """Asymptotic revolutions for an error contracting by ``radius`` every ``period``
    revolutions to shrink by ``factor`` (> 1).

    Parameters
    ----------
    radius : float
        Contraction per update (a spectral radius).
    period : int
        Revolutions per update.
    factor : float
        Reduction factor > 1.

    Returns
    -------
    float
        ``max(period, period ln(factor) / -ln(radius))``: one period for a dead-beat loop,
        ``inf`` for one that does not converge.
    """
    factor = check_real("factor", factor, lo=1.0, lo_open=True)
    if radius >= 1.0:
        return math.inf
    if radius <= 0.0:
        return float(period)
    return max(float(period), period * math.log(factor) / -math.log(radius))


# ----------------------------------------------------------------------------------------------
# lifted plant over one update interval
# ----------------------------------------------------------------------------------------------
def _plant_maps(plant: Any) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``Phi_rev, L_u`` and the g-unit ``Z_x, Z_u`` of a plant with per-revolution lifted maps."""
    try:
        Phi = np.asarray(plant.Phi_rev, dtype=float)
        Lu = np.asarray(plant.L_u, dtype=float)
        Zx = np.asarray(plant.Z_x, dtype=float)
        Zu = np.asarray(plant.Z_u, dtype=float)
        gref = np.asarray(plant.plant.g_reference, dtype=float)
    except AttributeError as exc:
        raise InputError(
            "plant must expose the per-revolution lifted maps Phi_rev, L_u, Z_x, Z_u and "
            f"plant.g_reference (a DiscretePlant from hhc.core.discrete.discretize); {exc}"
        ) from exc
    n = Phi.shape[0] if Phi.ndim == 2 else -1
    if Phi.shape != (n, n) or n < 1:
        raise InputError(f"plant.Phi_rev must be square; got shape {Phi.shape}")
    if Lu.ndim != 2 or Lu.shape[0] != n or Lu.shape[1] % 2:
        raise InputError(f"plant.L_u must have shape ({n}, 2m); got shape {Lu.shape}")
    p2 = 2 * gref.size
    if Zx.shape != (p2, n) or Zu.shape != (p2, Lu.shape[1]):
        raise InputError(
            f"plant.Z_x and plant.Z_u must have shapes ({p2}, {n}) and ({p2}, {Lu.shape[1]}); "
            f"got {Zx.shape} and {Zu.shape}"
        )
    if not (np.all(np.isfinite(gref)) and np.all(gref > 0)):
        raise InputError("plant.g_reference must be finite and positive")
    scale = np.repeat(1.0 / gref, 2)[:, None]
    return Phi, Lu, Zx * scale, Zu * scale


@dataclass(frozen=True, eq=False)
class LiftedLoopPlant:
    """The plant seen by the HHC once per update (module docstring).

    ``xi_{k+1} = A xi_k + B u_k`` and ``z_k = Cx xi_k + Cu u_k``: ``xi`` is the plant state
    at the start of the interval of command ``u_k`` (deg), ``z_k`` the measurement the
    controller uses (g units).

    Attributes
    ----------
    settle_revs, update_every, average : the controller timing it was built for
    A : (n, n) state map over one update interval, ``Phi_rev^D``
    B : (n, 2m) command to the next start state
    Cx : (2p, n) start state to the used measurement [g]
    Cu : (2p, 2m) command to the used measurement [g/deg]
    """

    settle_revs: int
    update_every: int
    average: bool
    A: FloatArray
    B: FloatArray
    Cx: FloatArray
    Cu: FloatArray

    @property
    def period(self) -> int:
        """Revolutions per update, ``D = max(update_every, settle_revs + 1)``."""
        return max(self.update_every, self.settle_revs + 1)

    @property
    def measured_revs(self) -> tuple[int, ...]:
        """Revolutions of an interval (0 = first with the new command) whose measurements the
        update uses."""
        D = self.period
        return tuple(range(self.settle_revs, D)) if self.average else (D - 1,)

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def n_inputs(self) -> int:
        return self.B.shape[1]

    @property
    def n_outputs(self) -> int:
        return self.Cx.shape[0]

    @cached_property
    def state_radius(self) -> float:
        """Spectral radius of ``A`` (the open-loop decay of the plant over one interval)."""
        return float(np.max(np.abs(np.linalg.eigvals(self.A))))

    def steady_tmatrix(self) -> FloatArray:
        """Steady-state map ``Cx (I - A)^-1 B + Cu`` from a held command to the measurement,
        (2p, 2m) in g/deg: the T-matrix of the sampled plant, the same for every timing."""
        n = self.n_states
        return self.Cx @ np.linalg.solve(np.eye(n) - self.A, self.B) + self.Cu


def lift_plant(
    plant: Any, *, settle_revs: int = 0, update_every: int = 1, average: bool = False
) -> LiftedLoopPlant:
    """Lift a discretized plant over one HHC update interval (module docstring).

    Parameters
    ----------
    plant : DiscretePlant or any object with ``Phi_rev, L_u, Z_x, Z_u`` (per revolution, raw
        coefficient units) and ``plant.g_reference``
    settle_revs : int
        Revolutions discarded after a command change (>= 0), as in ``TMatrixController``.
    update_every : int
        Minimum revolutions between updates (>= 1).
    average : bool
        Whether the update uses the mean of the settled revolutions of the interval.

    Returns
    -------
    LiftedLoopPlant
    """
    timing = HHCDesign(settle_revs=settle_revs, update_every=update_every, average=average)
    s, ue, avg = timing.settle_revs, timing.update_every, timing.average
    Phi, Lu, Zx, Zu = _plant_maps(plant)
    n = Phi.shape[0]
    D = max(ue, s + 1)
    if D > LOOP_LIFT_MAX:  # a long interval: O(log D) products instead of D
        return _lift_doubling(Phi, Lu, Zx, Zu, s, ue, avg)
    used = range(s, D) if avg else (D - 1,)
    P = np.eye(n)  # Phi^j
    S = np.zeros_like(Lu)  # S_j L_u
    P_mean = np.zeros((n, n))
    S_mean = np.zeros_like(Lu)
    w = 1.0 / len(used)
    for j in range(D):
        if j in used:
            P_mean += w * P
            S_mean += w * S
        S = Phi @ S + Lu
        P = Phi @ P
    return LiftedLoopPlant(
        settle_revs=s,
        update_every=ue,
        average=avg,
        A=P,
        B=S,
        Cx=Zx @ P_mean,
        Cu=Zx @ S_mean + Zu,
    )


#: the longest update interval [revolutions] lifted one product per revolution; longer ones
#: (``update_every`` or ``settle_revs`` of 1e9 would take hours) by repeated squaring
LOOP_LIFT_MAX = 64


def _sums(Phi: FloatArray, k: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(Phi^k, G_k, H_k)`` with ``G_k = sum_{i<k} Phi^i`` and ``H_k = sum_{j<k} G_j``, by
    binary doubling: ``Phi^(a+b) = Phi^a Phi^b``, ``G_(a+b) = G_a + Phi^a G_b`` and
    ``H_(a+b) = H_a + b G_a + Phi^a H_b`` (O(log k) products)."""
    n = Phi.shape[0]
    I, Z = np.eye(n), np.zeros((n, n))
    acc = (I, Z, Z, 0)  # (Phi^a, G_a, H_a, a) of the bits taken so far
    step = (Phi, I, Z, 1)  # (Phi^b, G_b, H_b, b) for b = 2^bit
    while k:
        if k & 1:
            Pa, Ga, Ha, a = acc
            Pb, Gb, Hb, b = step
            acc = (Pa @ Pb, Ga + Pa @ Gb, Ha + b * Ga + Pa @ Hb, a + b)
        k >>= 1
        if k:
            Pb, Gb, Hb, b = step
            step = (Pb @ Pb, Gb + Pb @ Gb, Hb + b * Gb + Pb @ Hb, 2 * b)
    return acc[0], acc[1], acc[2]


def _lift_doubling(Phi, Lu, Zx, Zu, s: int, ue: int, avg: bool) -> LiftedLoopPlant:
    """:func:`lift_plant`'s maps over ``D = max(ue, s + 1)`` revolutions by :func:`_sums`:
    ``A = Phi^D``, ``B = G_D L_u``; the measurement from revolution ``D - 1`` alone or the mean
    over ``j = s .. D - 1`` (``Phi^s G_(D-s)`` and ``H_D - H_s`` summed)."""
    D = max(ue, s + 1)
    with np.errstate(over="ignore", invalid="ignore"):  # an unstable plant: inf, radius None
        P_D, G_D, H_D = _sums(Phi, D)
        if avg:
            P_s, _, H_s = _sums(Phi, s)
            _, G_ds, _ = _sums(Phi, D - s)
            P_mean = P_s @ G_ds / (D - s)
            S_mean = (H_D - H_s) @ Lu / (D - s)
        else:
            P_mean, G_last, _ = _sums(Phi, D - 1)
            S_mean = G_last @ Lu
        return LiftedLoopPlant(
            settle_revs=s,
            update_every=ue,
            average=avg,
            A=P_D,
            B=G_D @ Lu,
            Cx=Zx @ P_mean,
            Cu=Zx @ S_mean + Zu,
        )


def steady_tmatrix(plant: Any) -> FloatArray:
    """The T-matrix (g units per degree) realized by a plant with lifted maps, in steady state.

    ``G^-1 (Z_x (I - Phi_rev)^-1 L_u + Z_u)``; for a :class:`~hhc.core.discrete.DiscretePlant` this
    is ``dp.tmatrix()`` (tested), for a periodic rotor it is its exact N/rev map.

    Parameters
    ----------
    plant : object with ``Phi_rev, L_u, Z_x, Z_u`` and ``plant.g_reference``

    Returns
    -------
    numpy.ndarray, shape (2p, 2m)
    """
    return lift_plant(plant).steady_tmatrix()  # one revolution per update: the plant's maps


# ----------------------------------------------------------------------------------------------
# the exact per-update map
# ----------------------------------------------------------------------------------------------
def update_matrix(
    A: np.ndarray,
    B: np.ndarray,
    Cx: np.ndarray,
    Cu: np.ndarray,
    K: np.ndarray,
    Ku: np.ndarray,
    alpha: float,
) -> FloatArray:
    """The per-update map ``M = [[A, B], [-alpha K Cx, I - alpha (K Cu + Ku)]]`` of ``[xi; u]``
    (module docstring), batched over the leading axes of the gains.

    Parameters
    ----------
    A, B, Cx, Cu : numpy.ndarray
        Lifted plant blocks (:class:`LiftedLoopPlant`, or a reduction of ``A, B, Cx``).
    K : numpy.ndarray, shape (..., 2m, 2p)
        Output gains.
    Ku : numpy.ndarray, shape (..., 2m, 2m)
        Command gains.
    alpha : float
        Relaxation factor.

    Returns
    -------
    numpy.ndarray, shape (..., n + 2m, n + 2m)
    """
    n, m2 = A.shape[0], B.shape[1]
    M = np.empty((*K.shape[:-2], n + m2, n + m2))
    M[..., :n, :n] = A
    M[..., :n, n:] = B
    M[..., n:, :n] = -alpha * (K @ Cx)
    M[..., n:, n:] = np.eye(m2) - alpha * (K @ Cu + Ku)
    return M


@dataclass(frozen=True, eq=False)
class UpdateMap:
    """Per-update map of the lifted sampled-data HHC loop (module docstring).

    Attributes
    ----------
    lifted : the :class:`LiftedLoopPlant` (timing and plant blocks)
    K, Ku : gains ``du* = -(K z + Ku u)`` of the controller model, (2m, 2p) and (2m, 2m)
    alpha : relaxation factor
    """

    lifted: LiftedLoopPlant
    K: FloatArray
    Ku: FloatArray
    alpha: float

    @cached_property
    def matrix(self) -> FloatArray:
        """``M`` (n + 2m square) acting on ``[xi; u]`` (plant state at the interval start;
        command, deg)."""
        lp = self.lifted
        return update_matrix(lp.A, lp.B, lp.Cx, lp.Cu, self.K, self.Ku, self.alpha)

    @cached_property
    def eigenvalues(self) -> NDArray[np.complex128]:
        """Eigenvalues of ``M``, largest modulus first."""
        ev = np.asarray(np.linalg.eigvals(self.matrix), dtype=np.complex128)
        return ev[np.argsort(-np.abs(ev), kind="stable")]

    @property
    def radius(self) -> float:
        """Spectral radius of ``M``: the asymptotic error contraction per update."""
        return float(np.abs(self.eigenvalues[0]))

    @property
    def period(self) -> int:
        """Revolutions per update."""
        return self.lifted.period

    @property
    def per_revolution_radius(self) -> float:
        """``radius ** (1 / period)``: the asymptotic contraction per revolution."""
        return self.radius ** (1.0 / self.period)

    @property
    def converges(self) -> bool:
        """True iff the radius is below one."""
        return self.radius < 1.0

    def revolutions_to(self, factor: float) -> float:
        """Asymptotic revolutions for the error to shrink by ``factor`` (e.g. 10), at least one
        update period; ``inf`` if the loop does not converge.

        Parameters
        ----------
        factor : float
            Reduction factor > 1.

        Returns
        -------
        float
            ``max(period, period * ln(factor) / -ln(radius))`` revolutions.
        """
        return revolutions_to(self.radius, self.period, factor)

    def steady_residual(self) -> FloatArray:
        """(2p, 2p) map from an N/rev hub disturbance (g) to the converged measurement.

        Fixed point of the loop under an output disturbance ``z_d``:
        ``(K T + Ku) u = -K z_d`` with ``T = lifted.steady_tmatrix()``, so
        ``z_inf = (I - T (K T + Ku)^-1 K) z_d``; zero for ``Wu = 0`` and an invertible T_hat
        whatever the model error.  Independent of alpha and of the timing.
        """
        T = self.lifted.steady_tmatrix()
        F = self.K @ T + self.Ku
        return np.eye(T.shape[0]) - T @ np.linalg.solve(F, self.K)


def design_update_map(plant: Any, design: HHCDesign, T_hat: ArrayLike) -> UpdateMap:
    """The exact per-update map of ``design`` with controller model ``T_hat`` on ``plant``.

    Parameters
    ----------
    plant : DiscretePlant (or any plant with lifted maps, see :func:`lift_plant`)
    design : HHCDesign
        Relaxation, timing and weighting rule.
    T_hat : array_like, shape (2p, 2m)
        Controller model in g units per degree (e.g. ``model_error(dp.tmatrix(), 40, 0.9)``).

    Returns
    -------
    UpdateMap
    """
    if not isinstance(design, HHCDesign):
        raise InputError(f"design must be an HHCDesign; got {type(design).__name__}")
    lp = lift_plant(plant, **design.timing)
    T = check_array(T_hat, "T_hat", (lp.n_outputs, lp.n_inputs))
    K, Ku = optimal_gain(T, design.weights(T))
    return UpdateMap(lp, K, Ku, design.alpha)


def loop_update_map(plant: Any, controller: TMatrixController) -> UpdateMap:
    """The exact per-update map of a :class:`~hhc.controllers.TMatrixController` on ``plant``.

    Uses the controller's current model ``T_hat`` (an identifier's estimate is taken as
    frozen), weights, ``alpha``, ``settle_revs``, ``update_every`` and ``average``.  With an
    allocator (clipping or convex allocation) the map holds while no limit is active, provided
    the allocator minimises the controller's cost (as in :func:`hhc.studies.comparison.compare`
    and the scenario controllers).

    Parameters
    ----------
    plant : DiscretePlant (or any plant with lifted maps)
    controller : TMatrixController

    Returns
    -------
    UpdateMap
    """
    if not isinstance(controller, TMatrixController):
        raise InputError(f"controller must be a TMatrixController; got {type(controller).__name__}")
    lp = lift_plant(plant, **controller.design.timing)
    check_array(controller.T_hat, "controller.T_hat", (lp.n_outputs, lp.n_inputs))
    K, Ku = controller.gain  # optimal_gain(T_hat, weights), as the controller computed it
    return UpdateMap(lp, K, Ku, controller.alpha)


def loop_spectral_radius(plant: Any, controller: TMatrixController) -> float:
    """Spectral radius of the exact per-update map (:func:`loop_update_map`).

    Parameters
    ----------
    plant : DiscretePlant (or any plant with lifted maps)
    controller : TMatrixController

    Returns
    -------
    float
        The asymptotic contraction of the loop's error per update (< 1: converges).
    """
    return loop_update_map(plant, controller).radius


#: the dominant mode counts as separated when the next one's share of the record's last
#: increment, ``(next_radius / radius) ** increments``, is at most this
SEPARATION = 1e-3


class ObservedRadius(float):
    """The decay rate :func:`observed_radius` measured (the float value), with its fit's
    uncertainty.

    Attributes
    ----------
    std_error : float
        First-order standard error of the dominant eigenvalue modulus: the least-squares
        covariance of the fitted one-step map (residual variance of each row over the
        singular values of the regressor) propagated through the eigenvalue's sensitivity
        ``w^H dF v / w^H v`` (left and right eigenvectors).
    next_radius : float
        The next-largest eigenvalue modulus of the fit (0 if none).
    increments : int
        Increments fitted (above the floor, after ``skip``).
    separated : bool
        Whether the dominant mode separates from the next within the record,
        ``(next_radius / radius) ** increments <= SEPARATION``.  Only then does the record
        resolve the dominant mode to the digits its standard error suggests; where it is not
        (close leading eigenvalues, or a fast decay that reaches the floor within a few
        updates) the value can be off by several standard errors.
    """

    __slots__ = ("std_error", "next_radius", "increments", "separated")
    std_error: float
    next_radius: float
    increments: int
    separated: bool

    def __new__(
        cls, radius: float, std_error: float, next_radius: float, increments: int
    ) -> ObservedRadius:
        obj = super().__new__(cls, radius)
        object.__setattr__(obj, "std_error", float(std_error))
        object.__setattr__(obj, "next_radius", float(next_radius))
        object.__setattr__(obj, "increments", int(increments))
        share = (next_radius / radius) ** increments if radius > 0 else 0.0
        object.__setattr__(obj, "separated", bool(share <= SEPARATION))
        return obj

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"ObservedRadius is immutable; cannot set {name!r}")

    @property
    def radius(self) -> float:
        """The decay per update (a plain float)."""
        return float(self)

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly fields."""
        return {"radius": float(self), "std_error": self.std_error,
                "next_radius": self.next_radius, "increments": self.increments,
                "separated": self.separated}  # fmt: skip

    def __repr__(self) -> str:
        return (
            f"ObservedRadius({float(self)!r}, std_error={self.std_error:.3g}, "
            f"next_radius={self.next_radius:.6g}, increments={self.increments}, "
            f"separated={self.separated})"
        )


def observed_radius(
    commands: ArrayLike, *, skip: int = 3, floor: float = 1e-9, rtol: float = 1e-10
) -> ObservedRadius:
    """Per-update decay rate of a simulated HHC loop, measured from its commands alone, with
    the fit's standard error.

    The increments ``du_k = u_{k+1} - u_k`` of a linear loop are sums of its modes; their
    sequence is fitted by a linear recurrence with two delays (Hankel dynamic-mode
    decomposition: the least-squares one-step map of the stacked ``[du_k; du_{k+1}]``, on
    their singular subspace above ``rtol``), which resolves the ``4m`` slowest modes, and the
    largest eigenvalue modulus of that map is returned.  Only increments above ``floor``
    times the largest are used (round-off, or a solver's tolerance, sets the floor).

    How far to trust it (:class:`ObservedRadius`): ``std_error`` is the first-order
    standard error of the regression; ``separated`` says whether the dominant mode has
    separated from the next within the record.  Where it has, the value agrees with the
    exact loop radius (:func:`loop_spectral_radius`) to about its standard error or better
    (alpha 1 on the model CH-47 at mu = 0.2, servoflap, periodic rotor: 0.76415 both, the next
    mode 0.533); where it has not, it need not (the robust default alpha 0.5 there: radius
    0.48789, next 0.4473, observed 0.48712 +- 0.00018 from 25 increments before round-off; on
    the LTI model 0.48072 and 0.4700, observed 0.48042 +- 0.00003).

    Parameters
    ----------
    commands : array_like, shape (K, 2m)
        Command after each update (e.g. ``[h["u"] for h in controller.history]``), K >= 8.
    skip : int
        Leading increments dropped (the start-up transient), >= 0.
    floor : float
        Relative size below which increments are ignored, in (0, 1).
    rtol : float
        Relative singular-value cut of the fit, in (0, 1).

    Returns
    -------
    ObservedRadius
        Decay per update (> 1: growth), a float, with ``std_error``, ``next_radius``,
        ``increments`` and ``separated``.
    """
    U = np.asarray(commands, dtype=float)
    if U.ndim != 2 or U.shape[0] < 8 or not np.all(np.isfinite(U)):
        raise InputError(
            f"commands must be a finite (K, 2m) array with K >= 8; got shape {U.shape}"
        )
    skip = check_int("skip", skip, 0)
    floor = check_real("floor", floor, lo=0.0, hi=1.0, lo_open=True)
    rtol = check_real("rtol", rtol, lo=0.0, hi=1.0, lo_open=True)
    dU = np.diff(U, axis=0)
    size = np.linalg.norm(dU, axis=1)
    if not np.any(size > 0):
        return ObservedRadius(0.0, 0.0, 0.0, 0)
    last = int(np.nonzero(size > floor * size.max())[0][-1])
    V = dU[skip : last + 1]
    if V.shape[0] < 4:
        raise InputError(
            f"too few increments above the floor to fit ({V.shape[0]}); run more updates "
            "or lower floor"
        )
    H = np.hstack([V[:-1], V[1:]]).T
    X, Y = H[:, :-1], H[:, 1:]
    Us, sv, Vt = np.linalg.svd(X, full_matrices=False)
    r = int(np.sum(sv > rtol * sv[0]))
    Ur = Us[:, :r]
    F = Ur.T @ Y @ Vt[:r].T / sv[:r]
    lam, right = np.linalg.eig(F)
    k = int(np.argmax(np.abs(lam)))
    radius = float(np.abs(lam[k]))
    mods = np.sort(np.abs(lam))[::-1]
    rest = mods[mods < radius * (1.0 - 1e-9)]  # a complex pair counts once
    next_radius = float(rest[0]) if rest.size else 0.0
    # the regression's covariance: rows of F independent, Var F_ij = s_i^2 / sv_j^2 with s_i^2
    # the residual variance of row i (reduced coordinates Ur' X = diag(sv) Vt)
    n = X.shape[1]
    resid = Ur.T @ Y - F @ (Ur.T @ X)
    s2 = np.sum(resid**2, axis=1) / max(n - r, 1)
    left_vals, left = np.linalg.eig(F.conj().T)
    w = left[:, int(np.argmin(np.abs(left_vals - np.conj(lam[k]))))]
    v = right[:, k]
    wv = complex(np.conj(w) @ v)
    if radius == 0.0 or abs(wv) == 0.0:
        std = math.inf
    else:
        grad = np.real(np.conj(lam[k]) / radius * np.outer(np.conj(w), v) / wv)
        std = float(np.sqrt(np.sum(grad**2 * s2[:, None] / sv[:r][None, :] ** 2)))
    return ObservedRadius(radius, std, next_radius, V.shape[0])
