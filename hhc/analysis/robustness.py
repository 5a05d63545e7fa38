"""Robustness of the lifted sampled-data HHC loop (:mod:`hhc.analysis.loop`) to T-matrix error.

What is exact and what is a bound
---------------------------------
A model error is a controller model ``T_hat = g rotate_phase(T, phi) + dT`` (uniform phase
``phi``, gain ``g``, additive ``dT``), with the gains recomputed on ``T_hat`` by the design's
weighting rule (:class:`HHCDesign`), evaluated on the true plant.

* :func:`convergence_margins`: the phase range at ``g = 1`` and the gain range at ``phi = 0``
  over which the exact loop converges -- exact to the bisection tolerance, given that the
  initial scan (step ``phase_step_deg``, or 64 log-spaced gains per decade) does not step over
  an unstable window narrower than its step.
* :func:`radius_map`: the exact radius at every point of a phase x gain grid.  By default it is
  computed on a balanced truncation of the lifted plant (``A, B, Cx``) whose H-infinity error
  bound on ``|z| >= r0`` is ``tol`` relative (reported); points whose radius falls below ``r0``
  are recomputed on the full matrix.  ``exact=True`` uses the full matrix everywhere.
* :func:`worst_case_radius` over a :class:`ModelUncertainty` (phase ``+-phi``, gain
  ``[g1, g2]``, ``||dT||_2 <= delta ||T||_2``): the largest radius *attained* by an explicit
  model in the set (grid of the phase x gain box and local refinement, :func:`box_worst_case`,
  the one search of the uniform set, also behind :func:`hhc.analysis.uncertainty.worst_case`
  on a ``UniformUncertainty``; and for ``delta > 0`` a
  projected-gradient ascent over ``dT``).  It is therefore a **lower bound** of the supremum
  (exact at the returned model), and proves divergence when it reaches 1.  With
  ``bound=True`` an **upper bound** is added: a scaled small-gain (mu upper bound with one
  D-scale) test on the circle ``|z| = rho_bar`` of the loop written as a feedback with the
  blocks ``dT`` and ``dT'``, for the norm ball that contains the whole set; it covers complex
  ``dT`` too and is therefore conservative; the circle is sampled (not a certificate between
  the samples); and for relative control weights it freezes ``Wu`` at its value on the
  nominal model.

References
----------
Johnson, W., "Self-Tuning Regulators for Multicyclic Control of Helicopter Vibration",
NASA TP-1996, 1982 (quasi-static update and its phase bound).
Zhou, K., Doyle, J. C., Glover, K., "Robust and Optimal Control", Prentice Hall, 1996
(balanced truncation error bound, Ch. 7; structured singular value upper bound, Ch. 11).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from hhc._validation import FloatArray, check_array, check_int, check_real
from hhc.analysis.loop import (
    LiftedLoopPlant,
    lift_plant,
    revolutions_to,
    steady_tmatrix,
    update_matrix,
)
from hhc.controllers.tmatrix import HHCDesign
from hhc.errors import InputError

#: the gain-error factors of a model that the loop analysis accepts: a model wrong by more than
#: a factor 1e6 has lost the plant, and the loop matrix of a model scaled by g spans g in its
#: entries (1e-300..1e300 overflowed the eigenvalue solver; 1e-12..1e12 measured still solved)
GAIN_ERROR_BOUNDS = (1e-6, 1e6)
GAIN_ERROR_REASON = (
    f"gain-error factors must lie within [{GAIN_ERROR_BOUNDS[0]:g}, {GAIN_ERROR_BOUNDS[1]:g}] "
    "(a model wrong by more than a factor 1e6 has lost the plant; beyond it the loop's "
    "eigenvalues lose their digits)"
)

__all__ = [
    "BoxWorstCase",
    "ConvergenceMargins",
    "ModelUncertainty",
    "RadiusEvaluator",
    "RadiusMap",
    "WorstCase",
    "box_worst_case",
    "convergence_margins",
    "model_error",
    "model_gains",
    "model_stack",
    "radius_map",
    "worst_case_radius",
]


def _rho(M: FloatArray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def _nominal(plant: Any, design: HHCDesign, T: ArrayLike | None) -> tuple[LiftedLoopPlant, Any]:
    """The lifted plant of ``design`` and the nominal model (default the steady T-matrix)."""
    if not isinstance(design, HHCDesign):
        raise InputError(f"design must be an HHCDesign; got {type(design).__name__}")
    lp = lift_plant(plant, **design.timing)
    T0 = steady_tmatrix(plant) if T is None else check_array(T, "T", (lp.n_outputs, lp.n_inputs))
    return lp, T0


# ----------------------------------------------------------------------------------------------
# model errors and their gains (batched)
# ----------------------------------------------------------------------------------------------
def _rotations(phi_deg: FloatArray) -> FloatArray:
    ph = np.radians(phi_deg)
    c, s = np.cos(ph), np.sin(ph)
    return np.stack([np.stack([c, s], -1), np.stack([-s, c], -1)], -2)  # (..., 2, 2)


def model_error(
    T: ArrayLike, phase_deg: float = 0.0, gain: float = 1.0, dT: ArrayLike | None = None
) -> FloatArray:
    """The erroneous model ``gain * rotate_phase(T, phase_deg) + dT``.

    Parameters
    ----------
    T : array_like, shape (2p, 2m)
        True T-matrix (g units per degree).
    phase_deg : float
        Uniform phase error (every complex response times ``exp(j phase)``), degrees.
    gain : float
        Gain error factor (> 0).
    dT : array_like, shape (2p, 2m), optional
        Additive error.

    Returns
    -------
    numpy.ndarray, shape (2p, 2m)
    """
    T = np.asarray(T, dtype=float)
    if T.ndim != 2 or T.shape[0] % 2 or T.shape[1] % 2:
        raise InputError(f"T must be a (2p, 2m) array; got shape {T.shape}")
    g = check_real("gain", gain, lo=0.0, hi=math.inf, lo_open=True)
    phi = check_real("phase_deg", phase_deg, lo=-360.0, hi=360.0)
    out = model_stack(T, np.array([phi]), np.array([g]))[0]
    if dT is not None:
        out = out + check_array(dT, "dT", T.shape)
    return out


def model_stack(T: FloatArray, phases: ArrayLike, gains: ArrayLike) -> FloatArray:
    """Models ``g_i rotate_phase(T, phi_i)`` of paired phases and gains, batched.

    Parameters
    ----------
    T : numpy.ndarray, shape (2p, 2m)
        Nominal T-matrix (g units per degree).
    phases : array_like, shape (N,)
        Phase errors [deg].
    gains : array_like, shape (N,)
        Gain-error factors.

    Returns
    -------
    numpy.ndarray, shape (N, 2p, 2m)
    """
    p2, m2 = T.shape
    R = _rotations(np.asarray(phases, dtype=float))  # (N, 2, 2)
    Tb = T.reshape(p2, m2 // 2, 2)
    out = np.einsum("pia,nab->npib", Tb, R).reshape(len(R), p2, m2)
    return out * np.asarray(gains, dtype=float)[:, None, None]


def model_gains(design: HHCDesign, models: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Gains ``K, Ku`` of ``design`` on each of a stack of models.

    Parameters
    ----------
    design : HHCDesign
    models : array_like, shape (N, 2p, 2m)
        Controller models (g units per degree).

    Returns
    -------
    K : numpy.ndarray, shape (N, 2m, 2p)
    Ku : numpy.ndarray, shape (N, 2m, 2m)

    Raises
    ------
    InputError
        If a Hessian ``T' Wz T + Wu + Wdu`` is not positive definite (e.g. a wide T with
        ``wu = wdu = 0``).
    """
    Ts = np.asarray(models, dtype=float)
    if Ts.ndim != 3:
        raise InputError(f"models must have shape (N, 2p, 2m); got shape {Ts.shape}")
    N, p2, m2 = Ts.shape
    Wz = design.wz if design.wz.ndim == 2 else float(design.wz) * np.eye(p2)
    if Wz.shape != (p2, p2):
        raise InputError(f"wz must be ({p2}, {p2}) to match the models; got {Wz.shape}")

    def full(w: FloatArray) -> FloatArray:
        W = w if w.ndim == 2 else float(w) * np.eye(m2)
        if W.shape != (m2, m2):
            raise InputError(f"wu/wdu must be ({m2}, {m2}) to match the models")
        return W

    Wu, Wdu = full(design.wu), full(design.wdu)
    TW = np.einsum("nji,jk->nik", Ts, Wz)  # T' Wz
    H0 = TW @ Ts
    if design.relative:
        kappa = np.trace(H0, axis1=1, axis2=2) / m2
        Wu_n = kappa[:, None, None] * Wu
        H = H0 + Wu_n + kappa[:, None, None] * Wdu
    else:
        Wu_n = np.broadcast_to(Wu, (N, m2, m2))
        H = H0 + Wu + Wdu
    H = 0.5 * (H + np.swapaxes(H, 1, 2))
    ev = np.linalg.eigvalsh(H)
    bad = ev[:, 0] <= 1e-12 * np.max(np.abs(ev), axis=1)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise InputError(
            "Hessian T'WzT + Wu + Wdu must be positive definite for every model; model "
            f"{i} gives smallest eigenvalue {ev[i, 0]:.3g} (set wu > 0 for a wide T)"
        )
    K = np.linalg.solve(H, TW)
    Ku = np.linalg.solve(H, Wu_n)
    return K, Ku


# ----------------------------------------------------------------------------------------------
# fast radii on a reduced lifted plant
# ----------------------------------------------------------------------------------------------
def _psd_sqrt(W: NDArray[np.floating]) -> FloatArray:
    w, V = np.linalg.eigh(0.5 * (W + W.T))
    return V * np.sqrt(np.clip(w, 0.0, None))


class RadiusEvaluator:
    """Spectral radii of many update maps on one lifted plant.

    The plant blocks ``(A, B, Cx)`` are replaced by a balanced truncation of the system scaled
    to ``|z| = r0 = 3 rho(A)`` (square-root method), whose transfer ``Cx (zI - A)^-1 B``
    differs from the full one by at most ``error_bound`` (relative to the largest Hankel
    singular value) everywhere on ``|z| >= r0``.  Closed-loop eigenvalues outside ``r0`` are
    the zeros of ``det((z - 1) I + alpha (Ku + K (Cu + Cx (zI - A)^-1 B)))`` there, so they
    move by O(error_bound); radii found below ``1.05 r0`` are recomputed on the full map.

    Parameters
    ----------
    lp : LiftedLoopPlant
        The lifted plant (one timing).
    tol : float
        Relative H-infinity error bound of the reduction (0: none).
    """

    def __init__(self, lp: LiftedLoopPlant, tol: float = 1e-3) -> None:
        self.lifted = lp
        self.tol = float(tol)
        n = lp.n_states
        self.r0 = max(3.0 * lp.state_radius, 1e-8)
        self.order = n
        self.error_bound = 0.0
        self._Ar, self._Br, self._Cr = lp.A, lp.B, lp.Cx
        if self.tol > 0 and n > 4:
            self._reduce()

    def _reduce(self) -> None:
        lp, r0 = self.lifted, self.r0
        As, Cs = lp.A / r0, lp.Cx / r0
        try:
            Wc = sla.solve_discrete_lyapunov(As, lp.B @ lp.B.T)
            Wo = sla.solve_discrete_lyapunov(As.T, Cs.T @ Cs)
        except (ValueError, np.linalg.LinAlgError):  # pragma: no cover - A stable by design
            return
        Lc, Lo = _psd_sqrt(Wc), _psd_sqrt(Wo)
        U, s, Vt = np.linalg.svd(Lo.T @ Lc)
        if not (s.size and s[0] > 0 and np.all(np.isfinite(s))):
            return
        tail = 2.0 * np.append(np.cumsum(s[::-1])[::-1], 0.0) / s[0]  # bound if truncated at i
        r = int(np.argmax(tail <= self.tol))
        r = max(r, 1)
        if r >= lp.n_states:
            return
        Sr = 1.0 / np.sqrt(s[:r])
        Tr = (Lc @ Vt[:r].T) * Sr
        Ti = Sr[:, None] * (U[:, :r].T @ Lo.T)
        self._Ar, self._Br, self._Cr = Ti @ lp.A @ Tr, Ti @ lp.B, lp.Cx @ Tr
        self.order = r
        self.error_bound = float(tail[r])

    def exact(self, K: FloatArray, Ku: FloatArray, alpha: float) -> FloatArray:
        """Radii of the maps with gains ``K[i], Ku[i]`` on the full lifted plant.

        Parameters
        ----------
        K : numpy.ndarray, shape (N, 2m, 2p)
            Output gains.
        Ku : numpy.ndarray, shape (N, 2m, 2m)
            Command gains.
        alpha : float
            Relaxation factor.

        Returns
        -------
        numpy.ndarray, shape (N,)
        """
        lp = self.lifted
        M = update_matrix(lp.A, lp.B, lp.Cx, lp.Cu, K, Ku, alpha)
        return np.max(np.abs(np.linalg.eigvals(M)), axis=1)

    def radii(self, K: FloatArray, Ku: FloatArray, alpha: float, chunk: int = 512) -> FloatArray:
        """Radii of the maps with gains ``K[i], Ku[i]``, on the reduced plant where valid.

        Parameters
        ----------
        K : numpy.ndarray, shape (N, 2m, 2p)
            Output gains.
        Ku : numpy.ndarray, shape (N, 2m, 2m)
            Command gains.
        alpha : float
            Relaxation factor.
        chunk : int
            Maps per batched eigenvalue solve.

        Returns
        -------
        numpy.ndarray, shape (N,)
        """
        K, Ku = np.asarray(K, float), np.asarray(Ku, float)
        out = np.empty(K.shape[0])
        for a in range(0, K.shape[0], chunk):
            sl = slice(a, a + chunk)
            M = update_matrix(self._Ar, self._Br, self._Cr, self.lifted.Cu, K[sl], Ku[sl], alpha)
            out[sl] = np.max(np.abs(np.linalg.eigvals(M)), axis=1)
        if self.order < self.lifted.n_states:
            low = out < 1.05 * self.r0
            if np.any(low):
                out[low] = self.exact(K[low], Ku[low], alpha)
        return out


# ----------------------------------------------------------------------------------------------
# convergence margins
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ConvergenceMargins:
    """Model-error range over which the exact loop converges.

    Attributes
    ----------
    phase_deg : (negative, positive) largest phase errors (magnitudes, deg) at gain 1 such
        that every smaller error in that direction converges; 0 if the nominal loop does not
    gain : (low, high) gain-error factors at phase 0 bracketing 1 over which the loop
        converges (``high = inf`` if it converges up to ``gain_limit``)
    nominal_radius : radius per update with the exact model
    period : revolutions per update
    """

    phase_deg: tuple[float, float]
    gain: tuple[float, float]
    nominal_radius: float
    period: int

    @property
    def max_phase_error_deg(self) -> float:
        """The smaller of the two phase margins."""
        return min(self.phase_deg)

    def as_dict(self) -> dict[str, Any]:
        def num(x: float) -> float | None:
            return x if math.isfinite(x) else None

        return {
            "phase_margin_deg": list(self.phase_deg),
            "gain_range": [num(g) for g in self.gain],
            "nominal_radius": self.nominal_radius,
            "period_revs": self.period,
        }


def _bisect(f, lo: float, hi: float, tol: float) -> float:
    """Boundary between ``f(lo) < 1`` and ``f(hi) >= 1``; returns the stable side's limit."""
    while abs(hi - lo) > tol:
        mid = 0.5 * (lo + hi)
        if f(mid) < 1.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def convergence_margins(
    plant: Any,
    design: HHCDesign,
    T: ArrayLike | None = None,
    *,
    phase_step_deg: float = 1.0,
    gain_limit: float = 100.0,
    tol: float = 1e-6,
) -> ConvergenceMargins:
    """Largest uniform phase error and the gain-error range of the model for which the exact
    loop still converges.

    Parameters
    ----------
    plant : DiscretePlant (or any plant with lifted maps)
    design : HHCDesign
    T : array_like, shape (2p, 2m), optional
        The nominal model the errors are applied to (g units per degree); default the plant's
        steady T-matrix (:func:`steady_tmatrix`).
    phase_step_deg : float
        Scan step of the phase error in (0, 30] degrees before bisection.
    gain_limit : float
        Largest (and reciprocal of the smallest) gain factor scanned, > 1.
    tol : float
        Bisection tolerance (degrees for the phase, relative for the gain), > 0.

    Returns
    -------
    ConvergenceMargins
    """
    step = check_real("phase_step_deg", phase_step_deg, lo=0.0, hi=30.0, lo_open=True)
    glim = check_real("gain_limit", gain_limit, lo=1.0, hi=1e6, lo_open=True)
    tol = check_real("tol", tol, lo=0.0, hi=1.0, lo_open=True)
    lp, T0 = _nominal(plant, design, T)
    ev = RadiusEvaluator(lp)

    def exact(phi: float, g: float) -> float:
        K, Ku = model_gains(design, model_stack(T0, np.array([phi]), np.array([g])))
        return float(ev.exact(K, Ku, design.alpha)[0])

    def scan(phis: FloatArray, gains: FloatArray) -> FloatArray:
        K, Ku = model_gains(design, model_stack(T0, phis, gains))
        return ev.radii(K, Ku, design.alpha)

    rho0 = exact(0.0, 1.0)
    if rho0 >= 1.0:
        return ConvergenceMargins((0.0, 0.0), (1.0, 1.0), rho0, lp.period)
    grid = np.append(np.arange(step, 180.0, step), 180.0)
    phase = []
    for sign in (-1.0, 1.0):
        r = scan(sign * grid, np.ones_like(grid))
        over = np.nonzero(r >= 1.0)[0]
        if over.size == 0:
            phase.append(180.0)
            continue
        i = int(over[0])
        hi = float(grid[i])
        lo = float(grid[i - 1]) if i > 0 else 0.0
        # confirm the scan's crossing on the full map, then bisect on it
        while exact(sign * hi, 1.0) < 1.0 and i + 1 < grid.size:
            i += 1
            lo, hi = hi, float(grid[i])
        phase.append(_bisect(lambda p, s=sign: exact(s * p, 1.0), lo, hi, tol))
    gains = []
    for direction in (-1.0, 1.0):
        lg = direction * np.linspace(0.0, math.log10(glim), int(64 * math.log10(glim)) + 1)[1:]
        g = 10.0**lg
        r = scan(np.zeros_like(g), g)
        over = np.nonzero(r >= 1.0)[0]
        if over.size == 0:
            gains.append(math.inf if direction > 0 else 0.0)
            continue
        i = int(over[0])
        lo = 0.0 if i == 0 else float(lg[i - 1])
        hi = float(lg[i])
        b = _bisect(lambda x: exact(0.0, 10.0**x), lo, hi, tol / math.log(10.0))
        gains.append(10.0**b)
    return ConvergenceMargins((phase[0], phase[1]), (gains[0], gains[1]), rho0, lp.period)


# ----------------------------------------------------------------------------------------------
# radius map over the phase x gain plane
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class RadiusMap:
    """Exact loop radius over a grid of uniform phase errors x gain errors of the model.

    Attributes
    ----------
    phase_deg : (P,) phase errors of the model [deg]
    gain : (G,) gain-error factors of the model
    radius : (P, G) spectral radius per update
    period : revolutions per update
    reduced_order, error_bound, validity_radius : the reduced lifted plant used (order equal to
        the full state count and bound 0 when ``exact``; module docstring)
    """

    phase_deg: FloatArray
    gain: FloatArray
    radius: FloatArray
    period: int
    reduced_order: int
    error_bound: float
    validity_radius: float

    @property
    def per_revolution(self) -> FloatArray:
        """(P, G) contraction per revolution, ``radius ** (1 / period)``."""
        return self.radius ** (1.0 / self.period)

    @property
    def stable(self) -> NDArray[np.bool_]:
        """(P, G) mask of the converging loops."""
        return self.radius < 1.0

    def worst(self) -> tuple[float, float, float]:
        """``(radius, phase_deg, gain)`` of the largest radius on the grid."""
        i, j = np.unravel_index(int(np.argmax(self.radius)), self.radius.shape)
        return float(self.radius[i, j]), float(self.phase_deg[i]), float(self.gain[j])

    def as_dict(self) -> dict[str, Any]:
        return {
            "phase_deg": self.phase_deg.tolist(),
            "gain": self.gain.tolist(),
            "radius": self.radius.tolist(),
            "period_revs": self.period,
            "reduced_order": self.reduced_order,
            "error_bound": self.error_bound,
            "validity_radius": self.validity_radius,
        }


def _grid(name: str, values: ArrayLike | None, default: FloatArray, positive: bool) -> FloatArray:
    arr = default if values is None else np.atleast_1d(np.asarray(values, dtype=float))
    if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be a non-empty 1-D array of finite numbers")
    if positive and np.any(arr <= 0):
        raise InputError(f"{name} must be > 0 (gain factors); got min {arr.min():g}")
    return arr


def radius_map(
    plant: Any,
    design: HHCDesign,
    T: ArrayLike | None = None,
    *,
    phase_deg: ArrayLike | None = None,
    gain: ArrayLike | None = None,
    exact: bool = False,
    tol: float = 1e-3,
) -> RadiusMap:
    """The exact loop radius over the phase-error x gain-error plane of the model.

    Parameters
    ----------
    plant : DiscretePlant (or any plant with lifted maps)
    design : HHCDesign
    T : array_like, shape (2p, 2m), optional
        Nominal model (default the plant's steady T-matrix), g units per degree.
    phase_deg : array_like, optional
        Phase errors [deg] (default 41 points over -90..90).
    gain : array_like, optional
        Gain-error factors (default 41 points over 0.5..1.5).
    exact : bool
        Full map at every point instead of the reduced lifted plant (module docstring).
    tol : float
        Relative H-infinity error bound of the reduced lifted plant, in (0, 1e-2].

    Returns
    -------
    RadiusMap
    """
    tol = check_real("tol", tol, lo=0.0, hi=1e-2, lo_open=True)
    phis = _grid("phase_deg", phase_deg, np.linspace(-90.0, 90.0, 41), positive=False)
    gs = _grid("gain", gain, np.linspace(0.5, 1.5, 41), positive=True)
    lp, T0 = _nominal(plant, design, T)
    P, G = np.meshgrid(phis, gs, indexing="ij")
    K, Ku = model_gains(design, model_stack(T0, P.ravel(), G.ravel()))
    ev = RadiusEvaluator(lp, tol=0.0 if exact else tol)
    r = ev.exact(K, Ku, design.alpha) if exact else ev.radii(K, Ku, design.alpha)
    return RadiusMap(
        phase_deg=phis,
        gain=gs,
        radius=r.reshape(P.shape),
        period=lp.period,
        reduced_order=ev.order,
        error_bound=ev.error_bound,
        validity_radius=ev.r0,
    )


# ----------------------------------------------------------------------------------------------
# worst case over an uncertainty set
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ModelUncertainty:
    """A declared set of model errors ``T_hat = g rotate_phase(T, phi) + dT``.

    Parameters
    ----------
    phase_deg : float
        Largest uniform phase error ``|phi|`` in [0, 180) degrees.
    gain : (float, float)
        Gain-error interval ``[g1, g2]``, ``0 < g1 <= g2``.
    delta : float
        Relative bound of the additive error, ``||dT||_2 <= delta ||T||_2``, in [0, 1).
    """

    phase_deg: float = 40.0
    gain: tuple[float, float] = (0.9, 1.1)
    delta: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "phase_deg", check_real("phase_deg", self.phase_deg, lo=0.0, hi=179.999999)
        )
        try:
            g1, g2 = (float(g) for g in self.gain)
        except (TypeError, ValueError) as exc:
            raise InputError(
                f"gain must be a pair (g1, g2) with 0 < g1 <= g2; got {self.gain!r}"
            ) from exc
        lo, hi = GAIN_ERROR_BOUNDS
        if not (0.0 < g1 <= g2 < math.inf):
            raise InputError(f"gain must be a pair (g1, g2) with 0 < g1 <= g2; got {self.gain!r}")
        if not (lo <= g1 and g2 <= hi):
            raise InputError(f"gain = {self.gain!r}: {GAIN_ERROR_REASON}")
        object.__setattr__(self, "gain", (g1, g2))
        object.__setattr__(self, "delta", check_real("delta", self.delta, lo=0.0, hi=0.999999))

    def box(self, n_phase: int = 9, n_gain: int = 5) -> tuple[FloatArray, FloatArray]:
        """Paired (phase, gain) samples of the phase x gain box, corners included.

        Parameters
        ----------
        n_phase, n_gain : int
            Samples per axis (>= 1; a degenerate axis gets one sample).

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            Flattened phases [deg] and gains, each of length ``n_phase' * n_gain'``.
        """
        n_phase = check_int("n_phase", n_phase, 1)
        n_gain = check_int("n_gain", n_gain, 1)
        phis = np.linspace(-self.phase_deg, self.phase_deg, n_phase if self.phase_deg else 1)
        g1, g2 = self.gain
        gs = np.linspace(g1, g2, n_gain if g2 > g1 else 1)
        P, G = np.meshgrid(phis, gs, indexing="ij")
        return P.ravel(), G.ravel()

    def enclosing_delta(self) -> float:
        """Relative radius of the norm ball around T that contains the whole set:
        ``delta + max |g exp(j phi) - 1|`` (``||T (g R - I)||_2 <= ||T||_2 |g e^{j phi} - 1|``)."""
        g1, g2 = self.gain
        phi = math.radians(self.phase_deg)
        corners = [abs(g * complex(math.cos(phi), math.sin(phi)) - 1.0) for g in (g1, g2)]
        return self.delta + max(corners)


@dataclass(frozen=True, eq=False)
class WorstCase:
    """Worst-case loop radius over a :class:`ModelUncertainty` (module docstring).

    Attributes
    ----------
    radius : float
        Largest radius per update attained by a model of the set (a lower bound of the
        supremum; exact for the model returned).
    phase_deg, gain, dT : float, float, numpy.ndarray
        That model, ``g rotate_phase(T, phi) + dT`` (phase in degrees, dT in g per degree).
    period : int
        Revolutions per update.
    nominal_radius : float
        Radius with the exact model.
    upper_bound : float or None
        Guaranteed-above radius from the scaled small-gain test on the enclosing norm ball
        (``None`` unless requested; ``inf`` if the test fails even for a radius 2).
    evaluations : int
        Number of loops whose radius was computed.
    notes : tuple of str
        What the search did and where its results are bounds rather than exact values.
    """

    radius: float
    phase_deg: float
    gain: float
    dT: FloatArray
    period: int
    nominal_radius: float
    upper_bound: float | None = None
    evaluations: int = 0
    notes: tuple[str, ...] = field(default=())

    @property
    def per_revolution(self) -> float:
        """``radius ** (1 / period)``."""
        return self.radius ** (1.0 / self.period)

    def revolutions_to(self, factor: float) -> float:
        """Asymptotic revolutions for the error to shrink by ``factor`` at the worst model found.

        Parameters
        ----------
        factor : float
            Reduction factor > 1.

        Returns
        -------
        float
            At least one update period; ``inf`` if that model diverges.
        """
        return revolutions_to(self.radius, self.period, factor)

    @property
    def converges(self) -> bool | None:
        """False if a model of the set diverges; True if the upper bound proves convergence;
        None if neither is known."""
        if self.radius >= 1.0:
            return False
        if self.upper_bound is not None and self.upper_bound < 1.0:
            return True
        return None

    def as_dict(self) -> dict[str, Any]:
        ub = self.upper_bound
        return {
            "radius": self.radius,
            "per_revolution": self.per_revolution,
            "phase_deg": self.phase_deg,
            "gain": self.gain,
            "dT_norm": float(np.linalg.norm(self.dT, 2)),
            "period_revs": self.period,
            "nominal_radius": self.nominal_radius,
            "upper_bound": None if ub is None or not math.isfinite(ub) else ub,
            "evaluations": self.evaluations,
            "notes": list(self.notes),
        }


def _dominant_pair(M: FloatArray) -> tuple[complex, NDArray, NDArray]:
    # scipy returns (w, vl, vr) with left and right eigenvectors; scipy-stubs types it as a pair
    w, vl, vr = cast(tuple[NDArray, NDArray, NDArray], sla.eig(M, left=True, right=True))
    i = int(np.argmax(np.abs(w)))
    return complex(w[i]), vl[:, i], vr[:, i]


def _radius_gradient(
    lp_blocks: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
    design: HHCDesign,
    T_hat: FloatArray,
) -> tuple[float, FloatArray]:
    """Radius of the map with model ``T_hat`` and its gradient with respect to ``T_hat``.

    ``d lambda = y^H dM x / (y^H x)`` for the dominant eigenvalue; ``dM`` has only the input
    rows ``-alpha (dK (Cx x1 + Cu x2) + dKu x2)`` with ``dK = H^-1 (E' Wz - dH K)``,
    ``dKu = H^-1 (dWu - dH Ku)``, ``dH = E' Wz T + T' Wz E + dWu + dWdu`` (relative weights
    vary with ``kappa = trace(T' Wz T) / 2m``).
    """
    A, B, Cx, Cu = lp_blocks
    n, m2 = A.shape[0], B.shape[1]
    p2 = Cx.shape[0]
    w = design.weights(T_hat)
    Wz, Wu, Wdu = w.matrices(p2, m2)
    H = T_hat.T @ Wz @ T_hat + Wu + Wdu
    K = np.linalg.solve(H, T_hat.T @ Wz)
    Ku = np.linalg.solve(H, Wu)
    lam, y, x = _dominant_pair(update_matrix(A, B, Cx, Cu, K, Ku, design.alpha))
    rho = abs(lam)
    x1, x2, y2 = x[:n], x[n:], y[n:]
    v = Cx @ x1 + Cu @ x2
    s = K @ v + Ku @ x2
    yh = np.linalg.solve(H, y2.conj()).conj()  # H symmetric: (y2^H H^-1)^H = H^-1 y2
    cy = yh.conj()
    WzT = Wz @ T_hat
    # linear functional sum_jk G_jk E_jk of y2^H (dK v + dKu x2)
    G = np.outer(Wz @ v, cy) - np.outer(WzT @ s, cy) - np.outer(WzT @ cy, s)
    if design.relative and (np.any(design.wu) or np.any(design.wdu)):
        wu_rel = design.wu if design.wu.ndim == 2 else float(design.wu) * np.eye(m2)
        wdu_rel = design.wdu if design.wdu.ndim == 2 else float(design.wdu) * np.eye(m2)
        c_k = cy @ (-(wu_rel + wdu_rel) @ s + wu_rel @ x2)
        G = G + c_k * (2.0 / m2) * WzT
    dlam = -design.alpha * G / (y.conj() @ x)
    grad = (np.conj(lam) * dlam).real / rho if rho > 0 else np.zeros_like(T_hat)
    return rho, grad


def _polar(G: FloatArray) -> FloatArray:
    U, _, Vt = np.linalg.svd(G, full_matrices=False)
    return U @ Vt


def _ascend_dT(
    blocks: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
    design: HHCDesign,
    center: FloatArray,
    radius_abs: float,
    starts: list[FloatArray],
    iterations: int,
) -> tuple[float, FloatArray, int]:
    """Projected-gradient ascent of the radius over ``||dT||_2 <= radius_abs``."""
    best_rho, best_dT, count = -1.0, np.zeros_like(center), 0
    for E in starts:
        rho, grad = _radius_gradient(blocks, design, center + E)
        count += 1
        step = 1.0
        for _ in range(iterations):
            if not np.any(grad):
                break
            trial = radius_abs * _polar(E / radius_abs + step * grad / np.linalg.norm(grad, 2))
            rho_t, grad_t = _radius_gradient(blocks, design, center + trial)
            count += 1
            if rho_t > rho:
                E, rho, grad = trial, rho_t, grad_t
                step = min(2.0 * step, 4.0)
            else:
                step *= 0.5
                if step < 1e-4:
                    break
        if rho > best_rho:
            best_rho, best_dT = rho, E
    return best_rho, best_dT, count


@dataclass(frozen=True)
class BoxWorstCase:
    """Largest radius found over the uniform phase x gain box (:func:`box_worst_case`).

    Attributes
    ----------
    radius : float
        Radius per update of the model ``gain * rotate_phase(T, phase_deg)`` (exact for it).
    phase_deg, gain : float
        That model's phase [deg] and gain.
    evaluations : int
        Loops whose radius was computed.
    sampled_max : float
        Largest radius on the grid alone.
    share_divergent : float
        Share of the grid points with radius >= 1.
    """

    radius: float
    phase_deg: float
    gain: float
    evaluations: int
    sampled_max: float
    share_divergent: float


def box_worst_case(
    lp: LiftedLoopPlant,
    design: HHCDesign,
    T: FloatArray,
    phase_deg: float,
    gain: tuple[float, float],
    *,
    n_phase: int = 9,
    n_gain: int = 5,
    evaluator: RadiusEvaluator | None = None,
) -> BoxWorstCase:
    """Worst loop radius over the uniform models ``g rotate_phase(T, phi)``, ``|phi| <=
    phase_deg``, ``g in gain``: the one search of the uniform set (:func:`worst_case_radius`
    and :func:`hhc.analysis.uncertainty.worst_case` on a ``UniformUncertainty`` call it).

    The box is sampled (``n_phase x n_gain``, corners included) on the reduced lifted plant;
    the three largest samples are recomputed on the full map and the largest is refined by a
    bounded Nelder-Mead search on the full map: a lower bound of the supremum, attained by the
    returned model.

    Parameters
    ----------
    lp : LiftedLoopPlant
        The lifted plant of the design's timing.
    design : HHCDesign
    T : numpy.ndarray, shape (2p, 2m)
        Nominal model, g units per degree.
    phase_deg : float
        Phase bound [deg], >= 0.
    gain : (float, float)
        Gain interval ``0 < g1 <= g2``.
    n_phase, n_gain : int
        Samples of the box per axis (>= 1).
    evaluator : RadiusEvaluator, optional
        The evaluator of ``lp`` (built if absent).

    Returns
    -------
    BoxWorstCase
    """
    from scipy.optimize import minimize  # its import costs more than the rest of the module

    box_set = ModelUncertainty(phase_deg, gain)
    ev = RadiusEvaluator(lp) if evaluator is None else evaluator
    phis, gs = box_set.box(n_phase, n_gain)
    K, Ku = model_gains(design, model_stack(T, phis, gs))
    r = ev.radii(K, Ku, design.alpha)
    count = r.size

    def exact(x: FloatArray) -> float:
        Kx, Kux = model_gains(design, model_stack(T, x[:1], x[1:2]))
        return float(ev.exact(Kx, Kux, design.alpha)[0])

    top = np.argsort(-r)[:3]
    cands = [(exact(np.array([phis[i], gs[i]])), float(phis[i]), float(gs[i])) for i in top]
    count += len(cands)
    rho_box, phi_w, g_w = max(cands)
    g1, g2 = box_set.gain
    ph = box_set.phase_deg
    lo = np.array([-ph, g1])
    hi = np.array([ph, g2])
    free = np.nonzero(hi > lo)[0]
    if free.size:
        span = (hi - lo)[free]

        def neg(y: FloatArray) -> float:
            x = np.array([phi_w, g_w])
            x[free] = np.clip(lo[free] + y * span, lo[free], hi[free])
            return -exact(x)

        y0 = (np.array([phi_w, g_w])[free] - lo[free]) / span
        simplex = [y0] + [
            np.clip(y0 + 0.05 * (1 - 2 * (y0[k] > 0.5)) * np.eye(free.size)[k], 0, 1)
            for k in range(free.size)
        ]
        res = minimize(
            neg,
            y0,
            method="Nelder-Mead",
            bounds=[(0.0, 1.0)] * free.size,
            options={
                "maxfev": 40,
                "xatol": 1e-4,
                "fatol": 1e-9,
                "initial_simplex": np.array(simplex),
            },
        )
        count += int(res.nfev)
        if -res.fun > rho_box:
            x = np.array([phi_w, g_w])
            x[free] = np.clip(lo[free] + res.x * span, lo[free], hi[free])
            rho_box, phi_w, g_w = float(-res.fun), float(x[0]), float(x[1])
    return BoxWorstCase(
        radius=rho_box,
        phase_deg=phi_w,
        gain=g_w,
        evaluations=count,
        sampled_max=float(r.max()),
        share_divergent=float(np.mean(r >= 1.0)),
    )


def worst_case_radius(
    plant: Any,
    design: HHCDesign,
    uncertainty: ModelUncertainty,
    T: ArrayLike | None = None,
    *,
    n_phase: int = 9,
    n_gain: int = 5,
    n_starts: int = 3,
    iterations: int = 30,
    seed: int = 0,
    bound: bool = False,
) -> WorstCase:
    """Worst-case exact loop radius over a declared set of model errors.

    The phase x gain box is sampled (``n_phase x n_gain``, corners included) on the reduced
    lifted plant; the three largest samples are recomputed on the full map and the largest is
    refined by a bounded Nelder-Mead search.  With ``uncertainty.delta > 0`` the additive
    error is then maximised at that point by projected-gradient ascent on the sphere
    ``||dT||_2 = delta ||T||_2`` from the gradient direction and ``n_starts - 1`` random
    directions.  The result is a lower bound of the supremum attained by the returned model;
    ``bound=True`` adds an upper bound (module docstring).

    Parameters
    ----------
    plant : DiscretePlant (or any plant with lifted maps)
    design : HHCDesign
    uncertainty : ModelUncertainty
    T : array_like, shape (2p, 2m), optional
        Nominal model (default the plant's steady T-matrix), g units per degree.
    n_phase, n_gain : int
        Samples of the box per axis (>= 1).
    n_starts : int
        Starts of the additive-error ascent (>= 1).
    iterations : int
        Ascent iterations per start (>= 1).
    seed : int
        Seed of the random starts.
    bound : bool
        Also compute the upper bound (a few hundred circle evaluations per bisection step).

    Returns
    -------
    WorstCase
    """
    if not isinstance(uncertainty, ModelUncertainty):
        raise InputError(
            f"uncertainty must be a ModelUncertainty; got {type(uncertainty).__name__}"
        )
    n_starts = check_int("n_starts", n_starts, 1)
    iterations = check_int("iterations", iterations, 1)
    lp, T0 = _nominal(plant, design, T)
    ev = RadiusEvaluator(lp)
    box = box_worst_case(
        lp, design, T0, uncertainty.phase_deg, uncertainty.gain, n_phase=n_phase, n_gain=n_gain,
        evaluator=ev,
    )  # fmt: skip
    count = box.evaluations
    rho_box, phi_w, g_w = box.radius, box.phase_deg, box.gain
    rho_w, dT_w = rho_box, np.zeros_like(T0)
    notes = ["phase x gain box sampled and refined: exact at the returned model, lower bound"]
    if uncertainty.delta > 0:
        center = model_stack(T0, np.array([phi_w]), np.array([g_w]))[0]
        r_abs = uncertainty.delta * float(np.linalg.norm(T0, 2))
        blocks = (lp.A, lp.B, lp.Cx, lp.Cu)
        rng = np.random.default_rng(seed)
        _, g0 = _radius_gradient(blocks, design, center)
        starts = [r_abs * _polar(g0 if np.any(g0) else rng.standard_normal(T0.shape))]
        starts += [r_abs * _polar(rng.standard_normal(T0.shape)) for _ in range(n_starts - 1)]
        rho_d, dT_d, c = _ascend_dT(blocks, design, center, r_abs, starts, iterations)
        count += c
        rho_check = float(ev.exact(*model_gains(design, (center + dT_d)[None]), design.alpha)[0])
        if rho_check > rho_w:
            rho_w, dT_w = rho_check, dT_d
        notes.append("additive error by projected-gradient ascent: a lower bound")
    K0, Ku0 = model_gains(design, T0[None])
    nominal = float(ev.exact(K0, Ku0, design.alpha)[0])
    ub = None
    if bound:
        ub = _upper_bound(lp, design, T0, uncertainty.enclosing_delta())
        notes.append(
            "upper bound: scaled small gain on the enclosing norm ball (complex dT, circle "
            "sampled" + (", Wu frozen at the nominal model" if design.relative else "") + ")"
        )
    return WorstCase(
        radius=rho_w,
        phase_deg=phi_w,
        gain=g_w,
        dT=dT_w,
        period=lp.period,
        nominal_radius=nominal,
        upper_bound=ub,
        evaluations=count,
        notes=tuple(notes),
    )


# ----------------------------------------------------------------------------------------------
# upper bound: scaled small gain on the loop with the model error pulled out
# ----------------------------------------------------------------------------------------------
def _uncertain_loop(
    lp: LiftedLoopPlant, design: HHCDesign, Tc: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, int, int]:
    """The loop with ``T_hat = Tc + dT`` written as ``s+ = A s + B w, q = C s + D w`` with
    ``w = diag(dT, dT') q``.

    From the normal equations ``T_hat' Wz (z + T_hat du) + Wu (u + du) + Wdu du = 0``:
    ``w1 = dT du`` (q1 = du) and ``w2 = dT' Wz (z + Tc du + w1)`` (q2 = Wz (z + Tc du + w1)),
    so ``H du = -(Tc' Wz (z + w1) + w2 + Wu u)`` with the centre Hessian ``H``.
    """
    w = design.weights(Tc)
    p2, m2 = Tc.shape
    Wz, Wu, Wdu = w.matrices(p2, m2)
    n = lp.n_states
    H = Tc.T @ Wz @ Tc + Wu + Wdu
    Hi = np.linalg.inv(H)
    Cz = np.hstack([lp.Cx, lp.Cu])
    Fd = -Hi @ (Tc.T @ Wz @ Cz + np.hstack([np.zeros((m2, n)), Wu]))
    Ew = np.hstack([-Hi @ Tc.T @ Wz, -Hi])  # du per [w1 (2p); w2 (2m)]
    a = design.alpha
    A = np.zeros((n + m2, n + m2))
    A[:n, :n], A[:n, n:] = lp.A, lp.B
    A[n:, n:] = np.eye(m2)
    A[n:, :] += a * Fd
    B = np.vstack([np.zeros((n, p2 + m2)), a * Ew])
    sel_w1 = np.hstack([np.eye(p2), np.zeros((p2, m2))])
    C = np.vstack([Fd, Wz @ Cz + Wz @ Tc @ Fd])
    D = np.vstack([Ew, Wz @ Tc @ Ew + Wz @ sel_w1])
    return A, B, C, D, m2, p2


def _scaled_gain(G: NDArray, m2: int, p2: int) -> NDArray:
    """Upper bound of mu for the block structure diag(dT, dT') over G's (..., q, w) stack:
    ``sigma_max(diag(d I, I) G diag(I / d, I))`` with ``d`` balancing the off-diagonal blocks,
    refined by a short golden-section search on ``log d`` (any d gives a valid bound)."""
    G11, G12 = G[..., :m2, :p2], G[..., :m2, p2:]
    G21, G22 = G[..., m2:, :p2], G[..., m2:, p2:]
    n12 = np.linalg.norm(G12, axis=(-2, -1))
    n21 = np.linalg.norm(G21, axis=(-2, -1))
    ld0 = 0.5 * np.log(np.maximum(n21, 1e-300) / np.maximum(n12, 1e-300))

    def smax(ld: NDArray) -> NDArray:
        d = np.exp(ld)[..., None, None]
        top = np.concatenate([G11, d * G12], axis=-1)
        bot = np.concatenate([G21 / d, G22], axis=-1)
        Gs = np.concatenate([top, bot], axis=-2)
        return np.sqrt(np.linalg.eigvalsh(np.swapaxes(Gs.conj(), -1, -2) @ Gs)[..., -1])

    a, b = ld0 - 3.0, ld0 + 3.0
    gr = (math.sqrt(5.0) - 1.0) / 2.0
    c, d_ = b - gr * (b - a), a + gr * (b - a)
    fc, fd = smax(c), smax(d_)
    for _ in range(20):
        left = fc < fd  # the minimum lies in [a, d]
        a, b = np.where(left, a, c), np.where(left, d_, b)
        c, d_ = np.where(left, b - gr * (b - a), d_), np.where(left, c, a + gr * (b - a))
        f_new = smax(np.where(left, c, d_))
        fc, fd = np.where(left, f_new, fd), np.where(left, fc, f_new)
    return np.minimum(np.minimum(fc, fd), smax(ld0))


def _upper_bound(
    lp: LiftedLoopPlant, design: HHCDesign, Tc: FloatArray, delta: float, n_theta: int = 361
) -> float:
    """Smallest radius (by bisection) whose circle passes the scaled small-gain test for all
    ``||dT||_2 <= delta ||Tc||_2``; ``inf`` if even radius 2 fails."""
    A, B, C, D, m2, p2 = _uncertain_loop(lp, design, Tc)
    eps = delta * float(np.linalg.norm(Tc, 2))
    rho0 = _rho(A)
    if eps == 0.0:
        return rho0
    lam, V = np.linalg.eig(A)
    modal = np.linalg.cond(V) < 1e8
    if modal:
        CV = C @ V
        ViB = np.linalg.solve(V, B)
    theta = np.linspace(0.0, math.pi, n_theta)
    eye = np.eye(A.shape[0])

    def passes(rb: float) -> bool:
        z = rb * np.exp(1j * theta)
        if modal:
            G = np.einsum("qi,fi,iw->fqw", CV, 1.0 / (z[:, None] - lam[None, :]), ViB) + D
        else:
            G = C @ np.linalg.solve(z[:, None, None] * eye - A, B) + D
        return bool(eps * float(np.max(_scaled_gain(G, m2, p2))) < 1.0)

    if eps * float(_scaled_gain(D[None].astype(complex), m2, p2)[0]) >= 1.0:
        return math.inf  # not well posed: some model of the ball has a singular Hessian
    hi = 2.0
    if not passes(hi):
        return math.inf
    lo = rho0
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        if passes(mid):
            hi = mid
        else:
            lo = mid
        if hi - lo < 1e-4:
            break
    return hi
