"""T-matrix uncertainty sets of the HHC loop: worst case found and guaranteed bound.

The exact per-update map of the lifted sampled-data HHC loop (:mod:`hhc.analysis.loop`) is

    xi+ = A xi + B u,    z = Cx xi + Cu u,    u+ = u + alpha du,
    du  = argmin (z + T_hat du)' Wz (z + T_hat du) + (u + du)' Wu (u + du) + du' Wdu du,

with the true plant ``(A, B, Cx, Cu)`` and the controller model ``T_hat``.  A model error
therefore enters **through the controller gain built on the model**, not through the plant:
the rotor is what it is, the controller's ``K(T_hat), Ku(T_hat)`` are not.  Three sets of
models are declared here, each as a frozen dataclass that validates its fields, samples models
(seeded) and gives its vertices where it has finitely many:

* :class:`UniformUncertainty`: ``T_hat = g e^{j phi} T`` for the whole T (today's set),
  ``|phi| <= phase_deg``, ``g in [g1, g2]``;
* :class:`PerElementUncertainty`: ``T_hat_ij = g_ij e^{j phi_ij} T_ij`` for each complex element
  (output x input harmonic pair, the 2 x 2 cos/sin block of :mod:`hhc.conventions`), each
  within its own ``+-phi`` and ``[g1, g2]`` (scalars, or one value per element);
* :class:`NormBoundedUncertainty`: the true T is the model times an input-multiplicative
  error, ``T = T_hat (I + Delta)``, ``||Delta||_2 <= delta``, i.e. ``T_hat = T (I + Delta)^-1``.

Worst case found (a lower bound)
--------------------------------
:func:`worst_case` samples models of the set (random interior points and random vertices),
computes the exact radius of each, and climbs from the largest few by projected gradient
ascent on the set's parameters (the derivative of the dominant eigenvalue
``d lambda = y^H dM x / y^H x``, with ``dM`` from the gains of the perturbed models).  The
returned radius is attained by the returned model: a lower bound of the supremum.

Guaranteed bound (an upper bound), derivation
---------------------------------------------
Write the model as a centre plus a structured error, ``T_hat = Tc + E``.  For a complex
scalar ``c = g e^{j phi}`` the set ``{g e^{j phi}: |phi| <= phi_m, g in [g1, g2]}`` lies in a
disc ``|c - c0| <= r`` (real centre ``c0``, the smallest such disc, :func:`enclosing_disc`); in
the real layout ``c`` is the 2 x 2 block ``D(c) = Re c I + Im c J``, ``J = [[0, 1], [-1, 0]]``.
Per element, ``E = L diag(D(delta_k)) R`` (``L`` holds the element blocks ``T_ij`` in their
output rows, ``R`` selects their input columns), ``|delta_k| <= r_k``; uniformly,
``E = T (I_m (x) D(delta))`` with one ``delta``.  With ``Wu = kappa Wu_r``, ``Wdu = kappa Wdu_r``
(``kappa`` = 1 for absolute weights, ``trace(T_hat' Wz T_hat) / 2m`` for relative ones, whose
range over the set is bounded and written ``kappa = kc + kd d_k``, ``|d_k| <= 1``), the
normal equations of the increment are

    (Tc + E)' Wz (z + Tc du + E du) + kappa (Wu_r (u + du) + Wdu_r du) = 0.

Pull the error out: ``w1 = E du``, ``q2 = Wz (z + Tc du + w1)``, ``w2 = E' q2``,
``q3 = Wu_r (u + du) + Wdu_r du``, ``w3 = kd d_k q3``; then

    Hc du = -(Tc' Wz z + kc Wu_r u + Tc' Wz w1 + w2 + w3),   Hc = Tc' Wz Tc + kc (Wu_r + Wdu_r),

which is affine in the loop state and in ``w``: the loop is a linear fractional transformation
of the error.  ``E'`` carries ``D(delta)' = D(conj delta) = P D(delta) P`` with
``P = diag(1, -1)``, so each ``delta_k`` appears as the *repeated* block ``I_2 (x) D(delta_k)``
(``E du`` and ``E' q2``), uniformly as ``I_2m (x) D(delta)``.  Every such block satisfies, for
any ``S = X (x) I_2 + Y (x) J >= 0`` (``X`` symmetric, ``Y`` skew), the quadratic constraint
``r^2 q' S q - w' S w = (r^2 - |delta|^2) q' S q >= 0`` (``S`` commutes with the block and
``D' D = |delta|^2 I``); the real scalar ``d_k`` satisfies ``q' X q - w' X w >= 0`` and
``q' G w + w' G' q = 0`` for ``X >= 0``, ``G`` skew.  For the norm-bounded set, ``v = (I +
Delta)^-1 du`` gives ``T_hat du = T v`` and, after multiplying the normal equations by
``(I + Delta)'``, the same form with ``w1 = Delta v``, ``w2 = Delta' a`` (``a`` the weighted
command terms; absent when ``Wu = Wdu = 0``), two full blocks with ``||w|| <= delta ||q||``.

For a wide model (more inputs than outputs, the ``both`` actuator sets) with ``Wu = mu I``,
``Wdu = 0`` the normal-equation form is useless (``Tc' Wz Tc + mu I`` is nearly singular, so
the pulled-out gains are huge); the push-through identity gives the new command
``x = u + du = -T_hat' v`` with ``(T_hat T_hat' + mu Wz^-1) v = z - T_hat u``, and with
``a = E' v``, ``b = E (Tc' v + a + u)``, ``w3 = mu_d d_k Wz^-1 v``:
``(Tc Tc' + mu_c Wz^-1) v = z - Tc u - Tc a - b - w3``, ``x = -(Tc' v + a)``.  For a
square model without weights ``T_hat du = -z`` and ``E`` appears once: ``Tc du = -z - E du``.

With ``s = [xi; u]`` the loop is ``s+ = A s + B w``, ``q = C s + D w``, ``w = Delta q`` (every
block scaled to norm 1), with the exact lifted plant (no reduction).  Certificate for a radius
``rho`` (:class:`_Certificate`): in ``M(z) = C (zI - A)^-1 B + D`` every real 2 x 2 block
``D(delta)`` is ``U diag(delta, conj delta) U^H`` with a fixed unitary ``U``, so the error is
a diagonal of complex scalars (relaxed to independent ones; a full block for the norm set).
The error channels have few independent directions (``q`` is an input pair of ``du`` or an
output pair of ``q2`` per element, ``w`` enters through ``L w1`` and ``R' P w2``), so ``M =
Lq N Rw`` with a small ``N`` and every scaled gain is computed on it.
If ``rho(A) < rho``, ``I - D Delta`` is invertible for every ``Delta`` (the scaled gain of
``D`` is below 1) and ``sigma_max(Dq M(z) Dw^-1) < 1`` on the whole circle ``|z| = rho`` for
some D-scales (which commute with the structure; one per scalar or full block, chosen per
point), then ``det(I - M(z) Delta) != 0`` on the circle for every ``tau Delta``,
``0 <= tau <= 1``; the closed-loop eigenvalues move continuously with ``tau`` from inside
``rho`` and never cross it, so **every model of the set has a loop radius below rho**
(Zhou, Doyle, Glover 1996, Ch. 11; real systems: the upper half circle suffices).  The circle
is covered, not sampled: on an arc with midpoint ``z_c`` and the D-scales of ``z_c``, the
modal form ``M(z) = C_m diag(1 / (z - lambda_i)) B_m + D`` bounds the scaled gain over the arc
to first order (``sigma(z_c) + h ||C_m P^1/2|| ||P^1/2 B_m||``, ``P = diag(1 / d_i^2)``, ``h``
the chord to the arc's end, ``d_i`` a lower bound of the distance from ``lambda_i`` to the
arc) and to second order (``lambda_max`` of the affine ``G0 + t G1``, ``G = F^H F``, is convex
in the angle ``t``, so it is largest at the arc's ends, plus ``t^2 / 2 sup ||G''||``: near a
peak of the gain, where its slope vanishes, arcs can be long); arcs that fail only by these
terms are halved, their D-scales passed on.  :func:`guaranteed_radius` tries the circle just
above the attained radius first (one certificate where the bound is tight), then places the
next circle where the D-scaled gain at the failing circle's worst angles falls below 1, and
brackets to ``rtol``; :func:`guaranteed_phase_tolerance` bisects the per-element (or uniform)
phase bound for which ``rho = 1`` passes.

Conservatism: the disc contains models outside the set (gains below ``g1`` and above ``g2``
near its rim), a repeated ``delta`` (the uniform set; ``E`` and ``E'``) and ``conj delta`` are
relaxed to independent complex scalars with diagonal scalings, and relative weights take
``kappa`` independent of ``delta``.  It is smallest for the per-element and norm-bounded
sets with a square model (one appearance per element) and largest for the uniform set.
The first is removed by subdivision (:mod:`hhc.analysis.subdivision`, opt-in with
``subdivide=True``): a box of phases ``[a, b]`` is the symmetric set of half-width
``(b - a) / 2`` around the elements rotated by ``(a + b) / 2``, its disc is much smaller, and
the bound over the set is the largest over boxes split worst first.  Its cost grows with the
number of elements that matter: where every element contributes alike (the ``both`` actuator
sets) each one's range must be cut, ``2^N`` boxes.
Full scalings on each repeated scalar (``_Certificate(full_scales=True)``: ``delta`` and
``conj delta`` each repeated, Packard and Doyle 1993) are implemented but not the default: on
the built-in plants (per-element +-20 deg x 0.9-1.1) they move no guaranteed radius and
decide no infinite one (the gain at infinity of model CH-47 hover on both actuator sets
descends to 1.10 with either), raise the guaranteed phase tolerance of the wide (both) sets
by 0.3-3 deg only, and cost 1.4-2.3 x there.

References
----------
Zhou, K., Doyle, J. C., Glover, K., "Robust and Optimal Control", Prentice Hall, 1996
(balanced truncation, Ch. 7; linear fractional transformations and D-scalings, Ch. 10-11).
Boyd, S., Vandenberghe, L., "Convex Optimization", Cambridge, 2004 (the largest eigenvalue of
an affine symmetric matrix function is convex, Sec. 3.2.3).
Packard, A., Doyle, J., "The complex structured singular value", Automatica 29(1), 1993
(D-scaled upper bound, balancing).
"""

from __future__ import annotations

import abc
import contextlib
import math
import time
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any, cast

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from hhc._validation import FloatArray, check_int, check_real
from hhc.analysis.fixed_gain import (
    REMEDY,
    FamilySearch,
    FixedGainLimit,
    family_search,
    singular_member,
)
from hhc.analysis.loop import LiftedLoopPlant, lift_plant, steady_tmatrix
from hhc.analysis.robustness import (
    GAIN_ERROR_BOUNDS,
    GAIN_ERROR_REASON,
    box_worst_case,
    model_gains,
)
from hhc.analysis.subdivision import (
    GAIN,
    PHASE,
    Box,
    LeafBound,
    branch_and_bound,
    structured_shares,
)
from hhc.controllers.tmatrix import HHCDesign
from hhc.errors import InputError
from hhc.options import thaw

__all__ = [
    "GuaranteedBound",
    "GuaranteedDesign",
    "NormBoundedUncertainty",
    "PerElementUncertainty",
    "SetDesign",
    "SetWorstCase",
    "UncertaintyReport",
    "UncertaintySet",
    "UniformUncertainty",
    "analyze_uncertainty",
    "design_for_set",
    "enclosing_disc",
    "fastest_guaranteed_design",
    "guaranteed_phase_tolerance",
    "guaranteed_radius",
    "sampled_radii",
    "uncertainty_set",
    "worst_case",
]

_J = np.array([[0.0, 1.0], [-1.0, 0.0]])
_P2 = np.diag([1.0, -1.0])
#: largest number of vertices :meth:`UncertaintySet.vertices` enumerates
MAX_VERTICES = 4096


# ----------------------------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------------------------
def _tmatrix(T: ArrayLike) -> FloatArray:
    arr = np.asarray(T, dtype=float)
    if arr.ndim != 2 or arr.shape[0] % 2 or arr.shape[1] % 2 or arr.size == 0:
        raise InputError(f"T must be a (2p, 2m) array; got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError("T must be finite; got NaN or inf")
    return arr


def _gain_pair(name: str, value: Any) -> tuple[float, float]:
    try:
        g1, g2 = (float(g) for g in value)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"{name} must be a pair (g1, g2) with 0 < g1 <= g2; got {value!r}"
        ) from exc
    if not (0.0 < g1 <= g2 < math.inf):
        raise InputError(f"{name} must be a pair (g1, g2) with 0 < g1 <= g2; got {value!r}")
    if not (GAIN_ERROR_BOUNDS[0] <= g1 and g2 <= GAIN_ERROR_BOUNDS[1]):
        raise InputError(f"{name} = {value!r}: {GAIN_ERROR_REASON}")
    return g1, g2


def _element_blocks(T: FloatArray, c: NDArray) -> FloatArray:
    """Models with element (i, j) equal to ``c[..., i, j] T_ij`` (complex c), (..., 2p, 2m)."""
    p2, m2 = T.shape
    c = np.asarray(c, dtype=complex)
    D = np.empty((*c.shape, 2, 2))
    D[..., 0, 0] = D[..., 1, 1] = c.real
    D[..., 0, 1] = c.imag
    D[..., 1, 0] = -c.imag
    Tb = T.reshape(p2 // 2, 2, m2 // 2, 2).transpose(0, 2, 1, 3)  # (p, m, 2, 2)
    out = Tb @ D  # (..., p, m, 2, 2)
    lead = out.shape[:-4]
    return out.swapaxes(-3, -2).reshape(*lead, p2, m2)


def enclosing_disc(phase_deg: float, gain: tuple[float, float]) -> tuple[float, float]:
    """The disc ``|c - c0| <= r`` (real centre) containing ``{g e^{j phi}: |phi| <= phase_deg,
    g in [g1, g2]}`` with the smallest relative radius ``r / c0``.

    The relative radius is what the certificate sees (``T_hat = c0 T (1 + delta / c0)``); a
    disc of small ``r`` but small ``c0`` would reach towards a singular model.  For
    ``c0 > 0`` the farthest point of the set is a corner ``g_i e^{+-j phi_m}``, so
    ``r(c0) = max_i |g_i e^{j phi_m} - c0|``; ``|g e^{j phi_m} - c0| / c0`` is smallest at
    ``c0 = g / cos phi_m``, and the maximum of the two is smallest at one of those or at the
    equidistant ``c0 = (g1 + g2) / (2 cos phi_m)``.

    Parameters
    ----------
    phase_deg : float
        Phase bound in [0, 90) degrees.
    gain : (float, float)
        Gain interval ``0 < g1 <= g2``.

    Returns
    -------
    (float, float)
        Centre ``c0`` and radius ``r`` (rounded up by a few ulps).
    """
    ph = math.radians(check_real("phase_deg", phase_deg, lo=0.0, hi=89.999999))
    g1, g2 = _gain_pair("gain", gain)
    corners = [g * complex(math.cos(ph), math.sin(ph)) for g in (g1, g2)]

    def radius(c0: float) -> float:
        return max(abs(z - c0) for z in corners)

    cands = [g1 / math.cos(ph), g2 / math.cos(ph), (g1 + g2) / (2.0 * math.cos(ph))]
    best = min(cands, key=lambda c: radius(c) / c)
    return float(best), float(radius(best)) * (1.0 + 1e-12) + 1e-15


# ----------------------------------------------------------------------------------------------
# uncertainty sets
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Lft:
    """A set written as ``T_hat = Tc + E`` (additive blocks) or ``T (I + Delta)^-1``."""

    kind: str  # "additive" or "input"
    Tc: FloatArray  # centre model (additive) or the nominal T (input)
    L: FloatArray  # (2p, 2N) element blocks (additive), unused for "input"
    R: FloatArray  # (2N, 2m) input selection (additive)
    radii: FloatArray  # (N,) disc radius of each complex block (additive) or (1,) delta
    groups: tuple[tuple[int, ...], ...]  # complex blocks sharing one delta (additive)
    kappa_range: tuple[float, float]  # range of trace(T_hat' Wz T_hat) / 2m over the set


class UncertaintySet(abc.ABC):
    """A set of controller models around a nominal T-matrix (module docstring).

    Subclasses give the parameters of a model (:meth:`models`), their feasible set
    (:meth:`project`), random samples, vertices and the linear-fractional description the
    guaranteed bound uses.
    """

    @abc.abstractmethod
    def n_params(self, T: ArrayLike) -> int:
        """Number of real parameters of a model of the set around ``T``.

        Parameters
        ----------
        T : array_like, shape (2p, 2m)
            Nominal T-matrix (g units per degree).
        """

    @abc.abstractmethod
    def models(self, T: ArrayLike, params: ArrayLike) -> FloatArray:
        """Models of the set for a stack of parameter vectors.

        Parameters
        ----------
        T : array_like, shape (2p, 2m)
            Nominal T-matrix.
        params : array_like, shape (N, n_params)
            Parameter vectors (see the subclass).

        Returns
        -------
        numpy.ndarray, shape (N, 2p, 2m)
        """

    @abc.abstractmethod
    def project(self, T: ArrayLike, params: ArrayLike) -> FloatArray:
        """The nearest feasible parameters (per row).

        Parameters
        ----------
        T : array_like, shape (2p, 2m)
            Nominal T-matrix.
        params : array_like, shape (N, n_params)
            Parameter vectors.
        """

    @abc.abstractmethod
    def param_scale(self, T: ArrayLike) -> FloatArray:
        """Typical size of each parameter (for steps of the ascent), (n_params,).

        Parameters
        ----------
        T : array_like, shape (2p, 2m)
            Nominal T-matrix.
        """

    @abc.abstractmethod
    def sample_params(self, T: ArrayLike, n: int, rng: np.random.Generator) -> FloatArray:
        """``n`` random parameter vectors of the set.

        Parameters
        ----------
        T : array_like, shape (2p, 2m)
            Nominal T-matrix.
        n : int
            Number of samples.
        rng : numpy.random.Generator
            Random source.
        """

    def vertex_params(self, T: ArrayLike) -> FloatArray:
        """All vertices of the set, (V, n_params).

        Parameters
        ----------
        T : array_like, shape (2p, 2m)
            Nominal T-matrix.

        Raises
        ------
        InputError
            If the set has no finite vertex set or more than ``MAX_VERTICES``.
        """
        raise InputError(f"{type(self).__name__} has no finite set of vertices; use sample()")

    def random_vertex_params(self, T: ArrayLike, n: int, rng: np.random.Generator) -> FloatArray:
        """``n`` random vertices (default: random samples pushed to the boundary).

        Parameters
        ----------
        T : array_like, shape (2p, 2m)
            Nominal T-matrix.
        n : int
            Number of vertices.
        rng : numpy.random.Generator
            Random source.
        """
        return self.sample_params(T, n, rng)

    def sample(self, T: ArrayLike, n: int = 100, *, seed: int = 0) -> FloatArray:
        """``n`` random models of the set (seeded).

        Parameters
        ----------
        T : array_like, shape (2p, 2m)
            Nominal T-matrix (g units per degree).
        n : int
            Number of models (>= 1).
        seed : int
            Seed of the random draw.

        Returns
        -------
        numpy.ndarray, shape (n, 2p, 2m)
        """
        T0 = _tmatrix(T)
        n = check_int("n", n, 1)
        return self.models(T0, self.sample_params(T0, n, np.random.default_rng(seed)))

    def vertices(self, T: ArrayLike) -> FloatArray:
        """The models at the vertices of the set.

        Parameters
        ----------
        T : array_like, shape (2p, 2m)
            Nominal T-matrix.

        Returns
        -------
        numpy.ndarray, shape (V, 2p, 2m)
        """
        T0 = _tmatrix(T)
        return self.models(T0, self.vertex_params(T0))

    @abc.abstractmethod
    def _lft(self, T: FloatArray, Wz: FloatArray) -> _Lft:
        """The linear-fractional description (module docstring)."""

    @abc.abstractmethod
    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly fields, with the set's ``kind``."""


def _elementwise(name: str, value: Any, shape: tuple[int, ...]) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    try:
        return np.broadcast_to(arr, shape).copy()
    except ValueError as exc:
        raise InputError(
            f"{name} must be a scalar or one value per element of T, shape {shape}; got shape "
            f"{arr.shape}"
        ) from exc


def _kappa_range(T: FloatArray, Wz: FloatArray, gmin: FloatArray, gmax: FloatArray) -> tuple:
    """Range of ``kappa = trace(T_hat' Wz T_hat) / 2m`` when element ``k`` is scaled by a
    factor of modulus in ``[gmin_k, gmax_k]`` (exact for a diagonal Wz, eigenvalue bounds
    otherwise)."""
    p2, m2 = T.shape
    blocks = T.reshape(p2 // 2, 2, m2 // 2, 2)
    if np.allclose(Wz, np.diag(np.diag(Wz))):
        w = np.diag(Wz).reshape(p2 // 2, 2)
        e = np.einsum("iajb,ia->ij", blocks**2, w)  # weighted energy of each element
        lo_w = hi_w = 1.0
    else:
        ev = np.linalg.eigvalsh(0.5 * (Wz + Wz.T))
        e = np.einsum("iajb->ij", blocks**2)
        lo_w, hi_w = float(ev[0]), float(ev[-1])
    m2 = T.shape[1]
    return lo_w * float(np.sum(e * gmin**2)) / m2, hi_w * float(np.sum(e * gmax**2)) / m2


@dataclass(frozen=True, eq=False)
class PerElementUncertainty(UncertaintySet):
    """Each complex element of the model off by its own phase and gain (module docstring).

    ``T_hat_ij = g_ij e^{j phi_ij} T_ij`` with ``|phi_ij| <= phase_deg_ij`` and
    ``g_ij in [gain_ij[0], gain_ij[1]]``.  Parameters of a model: the ``p m`` phases [deg]
    then the ``p m`` gains, elements in row-major (output, input) order.

    Parameters
    ----------
    phase_deg : float or array_like, shape (p, m)
        Phase bound in [0, 180) degrees, for every element or per element.
    gain : (float, float) or array_like, shape (p, m, 2)
        Gain interval ``0 < g1 <= g2``, for every element or per element.
    """

    phase_deg: Any = 20.0
    gain: Any = (0.9, 1.1)

    def __post_init__(self) -> None:
        ph = np.asarray(self.phase_deg, dtype=float)
        if not np.all(np.isfinite(ph)) or np.any(ph < 0) or np.any(ph >= 180.0):
            raise InputError(f"phase_deg must be in [0, 180) degrees; got {self.phase_deg!r}")
        g = np.asarray(self.gain, dtype=float)
        if g.ndim == 0 or g.shape[-1] != 2:
            raise InputError(
                f"gain must be a pair (g1, g2) or one pair per element; got {self.gain!r}"
            )
        if not (
            np.all(np.isfinite(g)) and np.all(g[..., 0] > 0) and np.all(g[..., 0] <= g[..., 1])
        ):
            raise InputError(f"gain must be pairs (g1, g2) with 0 < g1 <= g2; got {self.gain!r}")
        if not (np.all(g >= GAIN_ERROR_BOUNDS[0]) and np.all(g <= GAIN_ERROR_BOUNDS[1])):
            raise InputError(f"gain = {self.gain!r}: {GAIN_ERROR_REASON}")
        object.__setattr__(self, "phase_deg", float(ph) if ph.ndim == 0 else ph)
        object.__setattr__(self, "gain", (float(g[0]), float(g[1])) if g.ndim == 1 else g)

    def bounds(self, T: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Per-element phase bound [deg], lowest and highest gain, each (p, m).

        Parameters
        ----------
        T : array_like, shape (2p, 2m)
            Nominal T-matrix (sets the element count).
        """
        T0 = _tmatrix(T)
        shape = (T0.shape[0] // 2, T0.shape[1] // 2)
        ph = _elementwise("phase_deg", self.phase_deg, shape)
        g = _elementwise("gain", self.gain, (*shape, 2))
        return ph, g[..., 0], g[..., 1]

    def with_phase(self, phase_deg: Any) -> PerElementUncertainty:
        """The same set with another phase bound.

        Parameters
        ----------
        phase_deg : float or array_like
            New phase bound [deg].
        """
        return PerElementUncertainty(phase_deg, self.gain)

    def n_params(self, T: ArrayLike) -> int:
        T0 = _tmatrix(T)
        return T0.shape[0] * T0.shape[1] // 2

    def models(self, T: ArrayLike, params: ArrayLike) -> FloatArray:
        T0 = _tmatrix(T)
        p, m = T0.shape[0] // 2, T0.shape[1] // 2
        x = np.atleast_2d(np.asarray(params, dtype=float))
        ph = np.radians(x[:, : p * m]).reshape(-1, p, m)
        g = x[:, p * m :].reshape(-1, p, m)
        return _element_blocks(T0, g * np.exp(1j * ph))

    def project(self, T: ArrayLike, params: ArrayLike) -> FloatArray:
        ph, g1, g2 = self.bounds(T)
        lo = np.concatenate([-ph.ravel(), g1.ravel()])
        hi = np.concatenate([ph.ravel(), g2.ravel()])
        return np.clip(np.atleast_2d(np.asarray(params, dtype=float)), lo, hi)

    def param_scale(self, T: ArrayLike) -> FloatArray:
        ph, g1, g2 = self.bounds(T)
        return np.maximum(np.concatenate([2 * ph.ravel(), (g2 - g1).ravel()]), 1e-9)

    def sample_params(self, T: ArrayLike, n: int, rng: np.random.Generator) -> FloatArray:
        ph, g1, g2 = self.bounds(T)
        k = ph.size
        phis = rng.uniform(-1.0, 1.0, (n, k)) * ph.ravel()
        gs = g1.ravel() + rng.uniform(0.0, 1.0, (n, k)) * (g2 - g1).ravel()
        return np.hstack([phis, gs])

    def random_vertex_params(self, T: ArrayLike, n: int, rng: np.random.Generator) -> FloatArray:
        ph, g1, g2 = self.bounds(T)
        k = ph.size
        phis = rng.choice([-1.0, 1.0], (n, k)) * ph.ravel()
        gs = np.where(rng.random((n, k)) < 0.5, g1.ravel(), g2.ravel())
        return np.hstack([phis, gs])

    def vertex_params(self, T: ArrayLike) -> FloatArray:
        ph, g1, g2 = self.bounds(T)
        k = ph.size
        if 4**k > MAX_VERTICES:
            raise InputError(
                f"a per-element set of {k} elements has 4^{k} vertices (more than "
                f"{MAX_VERTICES}); use sample() or random vertices"
            )
        signs = (
            np.array(np.meshgrid(*([[-1.0, 1.0]] * (2 * k)), indexing="ij")).reshape(2 * k, -1).T
        )
        phis = signs[:, :k] * ph.ravel()
        gs = np.where(signs[:, k:] < 0, g1.ravel(), g2.ravel())
        return np.hstack([phis, gs])

    def _lft(self, T: FloatArray, Wz: FloatArray) -> _Lft:
        ph, g1, g2 = self.bounds(T)
        p, m = ph.shape
        c0 = np.empty((p, m))
        r = np.empty((p, m))
        for i in range(p):
            for j in range(m):
                c0[i, j], r[i, j] = enclosing_disc(
                    float(ph[i, j]), (float(g1[i, j]), float(g2[i, j]))
                )
        Tc = _element_blocks(T, c0.astype(complex))
        N = p * m
        L = np.zeros((2 * p, 2 * N))
        R = np.zeros((2 * N, 2 * m))
        for i in range(p):
            for j in range(m):
                k = i * m + j
                L[2 * i : 2 * i + 2, 2 * k : 2 * k + 2] = T[2 * i : 2 * i + 2, 2 * j : 2 * j + 2]
                R[2 * k : 2 * k + 2, 2 * j : 2 * j + 2] = np.eye(2)
        return _Lft(
            "additive",
            Tc,
            L,
            R,
            r.ravel(),
            tuple((k,) for k in range(N)),
            _kappa_range(T, Wz, g1, g2),
        )

    def as_dict(self) -> dict[str, Any]:
        def v(x: Any) -> Any:
            return (
                x.tolist() if isinstance(x, np.ndarray) else list(x) if isinstance(x, tuple) else x
            )

        return {"kind": "per-element", "phase_deg": v(self.phase_deg), "gain": v(self.gain)}


@dataclass(frozen=True)
class UniformUncertainty(UncertaintySet):
    """One phase and one gain for the whole model, ``T_hat = g e^{j phi} T`` (today's set of
    :class:`hhc.analysis.robustness.ModelUncertainty` without its additive part).

    Parameters of a model: ``(phi [deg], g)``.

    Parameters
    ----------
    phase_deg : float
        Phase bound in [0, 180) degrees.
    gain : (float, float)
        Gain interval ``0 < g1 <= g2``.
    """

    phase_deg: float = 40.0
    gain: tuple[float, float] = (0.9, 1.1)

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "phase_deg", check_real("phase_deg", self.phase_deg, lo=0.0, hi=179.999999)
        )
        object.__setattr__(self, "gain", _gain_pair("gain", self.gain))

    def with_phase(self, phase_deg: float) -> UniformUncertainty:
        """The same set with another phase bound.

        Parameters
        ----------
        phase_deg : float
            New phase bound [deg].
        """
        return UniformUncertainty(phase_deg, self.gain)

    def n_params(self, T: ArrayLike) -> int:
        return 2

    def models(self, T: ArrayLike, params: ArrayLike) -> FloatArray:
        T0 = _tmatrix(T)
        x = np.atleast_2d(np.asarray(params, dtype=float))
        c = x[:, 1] * np.exp(1j * np.radians(x[:, 0]))
        shape = (T0.shape[0] // 2, T0.shape[1] // 2)
        return _element_blocks(T0, np.broadcast_to(c[:, None, None], (c.size, *shape)))

    def project(self, T: ArrayLike, params: ArrayLike) -> FloatArray:
        lo = np.array([-self.phase_deg, self.gain[0]])
        hi = np.array([self.phase_deg, self.gain[1]])
        return np.clip(np.atleast_2d(np.asarray(params, dtype=float)), lo, hi)

    def param_scale(self, T: ArrayLike) -> FloatArray:
        return np.maximum(np.array([2 * self.phase_deg, self.gain[1] - self.gain[0]]), 1e-9)

    def sample_params(self, T: ArrayLike, n: int, rng: np.random.Generator) -> FloatArray:
        g1, g2 = self.gain
        return np.column_stack(
            [rng.uniform(-1, 1, n) * self.phase_deg, g1 + rng.uniform(0, 1, n) * (g2 - g1)]
        )

    def vertex_params(self, T: ArrayLike) -> FloatArray:
        ph, (g1, g2) = self.phase_deg, self.gain
        return np.array([[-ph, g1], [ph, g1], [-ph, g2], [ph, g2]])

    def random_vertex_params(self, T: ArrayLike, n: int, rng: np.random.Generator) -> FloatArray:
        return self.vertex_params(T)[rng.integers(0, 4, n)]

    def _lft(self, T: FloatArray, Wz: FloatArray) -> _Lft:
        c0, r = enclosing_disc(self.phase_deg, self.gain)
        m = T.shape[1] // 2
        g1, g2 = self.gain
        shape = (T.shape[0] // 2, m)
        return _Lft(
            "additive",
            c0 * T,
            T.copy(),
            np.eye(2 * m),
            np.full(m, r),
            (tuple(range(m)),),
            _kappa_range(T, Wz, np.full(shape, g1), np.full(shape, g2)),
        )

    def as_dict(self) -> dict[str, Any]:
        return {"kind": "uniform", "phase_deg": self.phase_deg, "gain": list(self.gain)}


@dataclass(frozen=True)
class NormBoundedUncertainty(UncertaintySet):
    """Input-multiplicative model error: the true ``T = T_hat (I + Delta)``, ``||Delta||_2 <=
    delta``, i.e. the models ``T_hat = T (I + Delta)^-1`` (module docstring).

    Parameters of a model: the entries of ``Delta`` (2m x 2m, row-major).  Samples have a
    Gaussian direction and a spectral norm uniform in ``[0, delta]``; the set has no finite
    vertex set.

    Parameters
    ----------
    delta : float
        Bound of the spectral norm of ``Delta``, in [0, 1).
    """

    delta: float = 0.2

    def __post_init__(self) -> None:
        object.__setattr__(self, "delta", check_real("delta", self.delta, lo=0.0, hi=0.999999))

    def n_params(self, T: ArrayLike) -> int:
        return _tmatrix(T).shape[1] ** 2

    def models(self, T: ArrayLike, params: ArrayLike) -> FloatArray:
        T0 = _tmatrix(T)
        m2 = T0.shape[1]
        D = np.atleast_2d(np.asarray(params, dtype=float)).reshape(-1, m2, m2)
        # T_hat = T (I + D)^-1  <=>  T_hat' = (I + D)^-T T'
        return np.swapaxes(np.linalg.solve(np.swapaxes(np.eye(m2) + D, 1, 2), T0.T[None]), 1, 2)

    def project(self, T: ArrayLike, params: ArrayLike) -> FloatArray:
        m2 = _tmatrix(T).shape[1]
        D = np.atleast_2d(np.asarray(params, dtype=float)).reshape(-1, m2, m2)
        U, s, Vt = np.linalg.svd(D)
        return ((U * np.minimum(s, self.delta)[:, None, :]) @ Vt).reshape(D.shape[0], -1)

    def param_scale(self, T: ArrayLike) -> FloatArray:
        return np.full(self.n_params(T), max(self.delta, 1e-9))

    def sample_params(self, T: ArrayLike, n: int, rng: np.random.Generator) -> FloatArray:
        m2 = _tmatrix(T).shape[1]
        G = rng.standard_normal((n, m2, m2))
        G /= np.linalg.norm(G, 2, axis=(1, 2))[:, None, None]
        return (G * (self.delta * rng.uniform(0, 1, n))[:, None, None]).reshape(n, -1)

    def random_vertex_params(self, T: ArrayLike, n: int, rng: np.random.Generator) -> FloatArray:
        m2 = _tmatrix(T).shape[1]
        G = rng.standard_normal((n, m2, m2))
        U, _, Vt = np.linalg.svd(G)
        return (self.delta * U @ Vt).reshape(n, -1)

    def _lft(self, T: FloatArray, Wz: FloatArray) -> _Lft:
        d = self.delta
        # ||Wz^1/2 T X||_F between sigma_min(X) and sigma_max(X) times ||Wz^1/2 T||_F
        k0 = float(np.trace(T.T @ Wz @ T)) / T.shape[1]
        return _Lft(
            "input",
            T.copy(),
            np.zeros((0, 0)),
            np.zeros((0, 0)),
            np.array([d]),
            (),
            (k0 / (1.0 + d) ** 2, k0 / (1.0 - d) ** 2),
        )

    def as_dict(self) -> dict[str, Any]:
        return {"kind": "norm", "delta": self.delta}


for _cls in (PerElementUncertainty, UniformUncertainty, NormBoundedUncertainty):
    for _name in (
        "n_params",
        "models",
        "project",
        "param_scale",
        "sample_params",
        "vertex_params",
        "random_vertex_params",
        "as_dict",
    ):
        _method = _cls.__dict__.get(_name)
        if _method is not None and not _method.__doc__:
            _method.__doc__ = getattr(UncertaintySet, _name).__doc__  # same contract


def uncertainty_set(options: Mapping[str, Any], T: ArrayLike | None = None) -> UncertaintySet:
    """The set declared by ``[controller.uncertainty]`` (its validated keys, a mapping).

    Parameters
    ----------
    options : mapping (or its frozen pairs, ``ControllerSpec.option("uncertainty")``)
        ``kind`` (``"uniform"``, ``"per-element"`` or ``"norm"``), and ``phase_deg`` [deg] and
        ``gain`` ``[g1, g2]`` (uniform, per-element: a number and a pair, or for per-element
        one per element, ``(p, m)`` and ``(p, m, 2)``) or ``delta`` (norm).
    T : array_like, shape (2p, 2m), optional
        Nominal T-matrix: per-element bounds must then have one entry per element exactly.

    Returns
    -------
    UncertaintySet

    Raises
    ------
    InputError
        If a key is missing, out of range or of the wrong shape (the message names it).
    """
    if not isinstance(options, Mapping):  # the frozen (key, value) pairs of a ControllerSpec
        options = thaw(options)
    kind = options.get("kind")
    if kind == "norm":
        if options.get("delta") is None:
            raise InputError("kind = 'norm' needs delta, the bound of ||Delta||_2 in (0, 1)")
        return NormBoundedUncertainty(float(options["delta"]))
    phase = options.get("phase_deg", 0.0)
    gain = options.get("gain", (1.0, 1.0))
    if kind == "uniform":
        return UniformUncertainty(float(cast(float, phase)), _gain_pair("gain", gain))
    if kind != "per-element":
        raise InputError(
            f"kind = {kind!r} is not allowed; allowed: 'uniform', 'per-element', 'norm'"
        )
    ph, g = np.asarray(phase, dtype=float), np.asarray(gain, dtype=float)
    if T is not None:
        T0 = _tmatrix(T)
        shape = (T0.shape[0] // 2, T0.shape[1] // 2)
        if ph.ndim and ph.shape != shape:
            raise InputError(
                f"phase_deg per element must be {shape[0]} rows (outputs) of {shape[1]} "
                f"(inputs) for this T; got shape {ph.shape}"
            )
        if g.ndim > 1 and g.shape != (*shape, 2):
            raise InputError(
                f"gain per element must be {shape[0]} rows of {shape[1]} pairs for this T; got "
                f"shape {g.shape}"
            )
    return PerElementUncertainty(
        float(ph) if ph.ndim == 0 else ph, _gain_pair("gain", g) if g.ndim == 1 else g
    )


# ----------------------------------------------------------------------------------------------
# exact radii and their gradient
# ----------------------------------------------------------------------------------------------
def _lift(plant: Any, design: HHCDesign) -> LiftedLoopPlant:
    return lift_plant(
        plant,
        settle_revs=design.settle_revs,
        update_every=design.update_every,
        average=design.average,
    )


def _maps(lp: LiftedLoopPlant, K: FloatArray, Ku: FloatArray, alpha: float) -> FloatArray:
    N = K.shape[0]
    n, m2 = lp.n_states, lp.n_inputs
    M = np.empty((N, n + m2, n + m2))
    M[:, :n, :n] = lp.A
    M[:, :n, n:] = lp.B
    M[:, n:, :n] = -alpha * (K @ lp.Cx)
    M[:, n:, n:] = np.eye(m2) - alpha * (K @ lp.Cu + Ku)
    return M


def _radii(
    lp: LiftedLoopPlant, design: HHCDesign, models: FloatArray, chunk: int = 256
) -> FloatArray:
    out = np.empty(models.shape[0])
    for a in range(0, models.shape[0], chunk):
        K, Ku = model_gains(design, models[a : a + chunk])
        out[a : a + chunk] = np.max(
            np.abs(np.linalg.eigvals(_maps(lp, K, Ku, design.alpha))), axis=1
        )
    return out


def sampled_radii(plant: Any, design: HHCDesign, models: ArrayLike) -> FloatArray:
    """Exact loop radius per update for each of a stack of controller models.

    Parameters
    ----------
    plant : DiscretePlant (or any plant with lifted maps)
    design : HHCDesign
    models : array_like, shape (N, 2p, 2m)
        Controller models (g units per degree), e.g. ``uset.sample(T, 200)``.

    Returns
    -------
    numpy.ndarray, shape (N,)
    """
    _check_design(design)
    lp = _lift(plant, design)
    Ms = np.asarray(models, dtype=float)
    if Ms.ndim != 3 or Ms.shape[1:] != (lp.n_outputs, lp.n_inputs):
        raise InputError(
            f"models must have shape (N, {lp.n_outputs}, {lp.n_inputs}); got shape {Ms.shape}"
        )
    return _radii(lp, design, Ms)


def _radius_and_gradient(
    lp: LiftedLoopPlant, design: HHCDesign, uset: UncertaintySet, T: FloatArray, x: FloatArray
) -> tuple[float, FloatArray]:
    """Radius at parameters ``x`` and its gradient (dominant-eigenvalue derivative, gains of
    the perturbed models by forward differences)."""
    n = lp.n_states
    scale = uset.param_scale(T)
    h = 1e-6 * scale
    X = np.vstack([x, x + np.diag(h)])
    K, Ku = model_gains(design, uset.models(T, X))
    M = _maps(lp, K[:1], Ku[:1], design.alpha)[0]
    w, vl, vr = sla.eig(M, left=True, right=True)
    i = int(np.argmax(np.abs(w)))
    lam, y, v = w[i], vl[:, i], vr[:, i]
    rho = float(abs(lam))
    x1, x2, y2 = v[:n], v[n:], y[n:]
    s = lp.Cx @ x1 + lp.Cu @ x2
    dK = (K[1:] - K[0]) / h[:, None, None]
    dKu = (Ku[1:] - Ku[0]) / h[:, None, None]
    dlam = -design.alpha * (y2.conj() @ (dK @ s + dKu @ x2).T) / (y.conj() @ v)
    grad = (np.conj(lam) * dlam).real / rho if rho > 0 else np.zeros_like(x)
    return rho, grad


def _ascend(
    lp: LiftedLoopPlant,
    design: HHCDesign,
    uset: UncertaintySet,
    T: FloatArray,
    x0: FloatArray,
    iterations: int,
) -> tuple[float, FloatArray, int]:
    """Projected gradient ascent of the radius in parameters scaled by ``param_scale``."""
    scale = uset.param_scale(T)
    x = uset.project(T, x0)[0]
    rho, g = _radius_and_gradient(lp, design, uset, T, x)
    count = 1
    step = 0.25
    for _ in range(iterations):
        gs = g * scale
        norm = float(np.linalg.norm(gs))
        if norm == 0.0:
            break
        trial = uset.project(T, x + step * scale * gs / norm)[0]
        rho_t, g_t = _radius_and_gradient(lp, design, uset, T, trial)
        count += 1
        if rho_t > rho:
            x, rho, g = trial, rho_t, g_t
            step = min(2.0 * step, 1.0)
        else:
            step *= 0.5
            if step < 1e-3:
                break
    return rho, x, count


# ----------------------------------------------------------------------------------------------
# worst case found
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class SetWorstCase:
    """Largest loop radius found over an uncertainty set (a lower bound of the supremum).

    Attributes
    ----------
    radius : float
        Radius per update of the returned model (exact for it).
    model : numpy.ndarray, shape (2p, 2m)
        The model that attains it (g units per degree).
    params : numpy.ndarray
        Its parameters in the set (see the set's class).
    sampled_max : float
        Largest radius among the random samples alone.
    nominal_radius : float
        Radius with the exact model.
    period : int
        Revolutions per update.
    evaluations : int
        Loops whose radius was computed.
    share_divergent : float
        Share of the random interior samples with radius >= 1.
    """

    radius: float
    model: FloatArray
    params: FloatArray
    sampled_max: float
    nominal_radius: float
    period: int
    evaluations: int
    share_divergent: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly fields."""
        return {
            "radius": self.radius,
            "model": self.model.tolist(),
            "sampled_max": self.sampled_max,
            "nominal_radius": self.nominal_radius,
            "period_revs": self.period,
            "evaluations": self.evaluations,
            "share_divergent": self.share_divergent,
        }


def _check_design(design: Any) -> None:
    if not isinstance(design, HHCDesign):
        raise InputError(f"design must be an HHCDesign; got {type(design).__name__}")


def _check_set(uset: Any) -> None:
    if not isinstance(uset, UncertaintySet):
        raise InputError(
            "uncertainty must be a UniformUncertainty, PerElementUncertainty or "
            f"NormBoundedUncertainty; got {type(uset).__name__}"
        )


def _nominal(plant: Any, lp: LiftedLoopPlant, T: ArrayLike | None) -> FloatArray:
    if T is None:
        return steady_tmatrix(plant)
    T0 = _tmatrix(T)
    if T0.shape != (lp.n_outputs, lp.n_inputs):
        raise InputError(f"T must have shape {(lp.n_outputs, lp.n_inputs)}; got shape {T0.shape}")
    return T0


def worst_case(
    plant: Any,
    design: HHCDesign,
    uncertainty: UncertaintySet,
    T: ArrayLike | None = None,
    *,
    n_samples: int = 200,
    n_starts: int = 3,
    iterations: int = 25,
    seed: int = 0,
) -> SetWorstCase:
    """Worst loop radius found over an uncertainty set: samples plus local ascent.

    ``n_samples`` random models of the set and as many random vertices are evaluated on the
    exact map; from the ``n_starts`` largest, projected gradient ascent on the set's
    parameters (module docstring).  A :class:`UniformUncertainty` has two parameters: its
    worst case is the phase x gain box search of
    :func:`hhc.analysis.robustness.box_worst_case` (grid, then Nelder-Mead on the full map; the
    sampling options do not apply, ``share_divergent`` is the grid's).

    Parameters
    ----------
    plant : DiscretePlant (or any plant with lifted maps)
    design : HHCDesign
    uncertainty : UncertaintySet
    T : array_like, shape (2p, 2m), optional
        Nominal model (default the plant's steady T-matrix), g units per degree.
    n_samples : int
        Random interior samples (and random vertices), >= 1.
    n_starts : int
        Starts of the ascent (>= 0).
    iterations : int
        Ascent steps per start (>= 1).
    seed : int
        Seed of the samples.

    Returns
    -------
    SetWorstCase
    """
    _check_design(design)
    _check_set(uncertainty)
    n_samples = check_int("n_samples", n_samples, 1)
    n_starts = check_int("n_starts", n_starts, 0)
    iterations = check_int("iterations", iterations, 1)
    lp = _lift(plant, design)
    T0 = _nominal(plant, lp, T)
    if isinstance(uncertainty, UniformUncertainty):
        return _uniform_worst_case(lp, design, uncertainty, T0)
    rng = np.random.default_rng(seed)
    X_in = uncertainty.sample_params(T0, n_samples, rng)
    X_v = uncertainty.random_vertex_params(T0, n_samples, rng)
    X = np.vstack([X_in, X_v])
    r = _radii(lp, design, uncertainty.models(T0, X))
    count = r.size
    share = float(np.mean(r[:n_samples] >= 1.0))
    sampled_max = float(r.max())
    best_i = int(np.argmax(r))
    best_rho, best_x = float(r[best_i]), X[best_i]
    for i in np.argsort(-r)[:n_starts]:
        rho, x, c = _ascend(lp, design, uncertainty, T0, X[i], iterations)
        count += c
        if rho > best_rho:
            best_rho, best_x = rho, x
    model = uncertainty.models(T0, best_x[None])[0]
    best_rho = float(_radii(lp, design, model[None])[0])  # exact at the returned model
    nominal = float(_radii(lp, design, T0[None])[0])
    return SetWorstCase(
        radius=best_rho,
        model=model,
        params=best_x,
        sampled_max=sampled_max,
        nominal_radius=nominal,
        period=lp.period,
        evaluations=count + 2,
        share_divergent=share,
    )


def _uniform_worst_case(
    lp: LiftedLoopPlant, design: HHCDesign, uset: UniformUncertainty, T0: FloatArray
) -> SetWorstCase:
    """The uniform set's worst case: the phase x gain box search of
    :func:`hhc.analysis.robustness.box_worst_case` (the one implementation)."""
    box = box_worst_case(lp, design, T0, uset.phase_deg, uset.gain)
    params = np.array([box.phase_deg, box.gain])
    model = uset.models(T0, params[None])[0]
    return SetWorstCase(
        radius=box.radius,
        model=model,
        params=params,
        sampled_max=box.sampled_max,
        nominal_radius=float(_radii(lp, design, T0[None])[0]),
        period=lp.period,
        evaluations=box.evaluations + 1,
        share_divergent=box.share_divergent,
    )


# ----------------------------------------------------------------------------------------------
# guaranteed bound: structured small gain on the linear fractional loop
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Block:
    kind: str  # "complex" (repeated complex scalar), "real" (repeated real scalar), "full"
    q: tuple[int, ...]  # rows of q (after permutation: contiguous)
    w: tuple[int, ...]


@dataclass(frozen=True, eq=False)
class _LoopLft:
    """``s+ = A s + B w``, ``q = C s + D w``, ``w = Delta q`` with unit-bounded blocks.

    ``Lq``, ``Rw`` (optional) factor the error channels through their few independent
    directions: ``C = Lq Cc``, ``B = Bc Rw``, ``D = Lq Dc Rw`` (module docstring: every
    element's ``q`` is its input pair of ``du`` or its output pair of ``q2``, every ``w``
    enters through ``L w1`` or ``R' P w2``), so ``M(z) = Lq N(z) Rw`` with a small ``N``.
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray
    blocks: tuple[_Block, ...]
    order: int  # plant states
    Lq: FloatArray | None = None  # (nq, rq)
    Rw: FloatArray | None = None  # (rw, nw)
    Cc: FloatArray | None = None  # (rq, ns)
    Bc: FloatArray | None = None  # (ns, rw)
    Dc: FloatArray | None = None  # (rq, rw)


def _factored(
    C: FloatArray, B: FloatArray, D: FloatArray, Lq: FloatArray, Rw: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray] | None:
    """``Cc, Bc, Dc`` with ``C = Lq Cc``, ``B = Bc Rw``, ``D = Lq Dc Rw`` (least squares), or
    ``None`` if the factors do not reproduce ``C``, ``B``, ``D`` to round-off (a factor
    without full rank, e.g. a zero row pair of T)."""
    if Lq.shape[1] >= Lq.shape[0] and Rw.shape[0] >= Rw.shape[1]:
        return None  # nothing to gain
    Cc = np.linalg.lstsq(Lq, C, rcond=None)[0]
    Bc = np.linalg.lstsq(Rw.T, B.T, rcond=None)[0].T
    Dq = np.linalg.lstsq(Lq, D, rcond=None)[0]
    Dc = np.linalg.lstsq(Rw.T, Dq.T, rcond=None)[0].T

    def close(X: FloatArray, Y: FloatArray) -> bool:
        return bool(np.linalg.norm(X - Y) <= 1e-11 * (np.linalg.norm(Y) + 1e-300))

    if close(Lq @ Cc, C) and close(Bc @ Rw, B) and close(Lq @ Dc @ Rw, D):
        return np.asarray(Cc, dtype=float), np.asarray(Bc, dtype=float), np.asarray(Dc, dtype=float)
    return None


def _square(w: ArrayLike, n: int) -> FloatArray:
    """A design weight (validated scalar or matrix by HHCDesign) as an (n, n) matrix."""
    W = np.asarray(w, dtype=float)
    return W if W.ndim == 2 else float(W) * np.eye(n)


def _loop_lft(lp: LiftedLoopPlant, design: HHCDesign, lft: _Lft) -> _LoopLft:
    """The loop of ``design`` on the lifted plant with the model error pulled out (module
    docstring), blocks normalised to norm 1 and made contiguous."""
    Ar, Br, Cr = lp.A, lp.B, lp.Cx
    nr, m2, p2 = Ar.shape[0], lp.n_inputs, lp.n_outputs
    ns = nr + m2
    Wz = _square(design.wz, p2)
    Wur, Wdur = _square(design.wu, m2), _square(design.wdu, m2)
    T = lft.Tc
    if design.relative:
        lo, hi = lft.kappa_range
        kc, kd = 0.5 * (lo + hi), 0.5 * (hi - lo)
    else:
        kc, kd = 1.0, 0.0
    has_w = bool(np.any(Wur) or np.any(Wdur))
    has_k = has_w and kd > 0.0
    Es = np.hstack([np.zeros((m2, nr)), np.eye(m2)])  # u from s
    Zs = np.hstack([Cr, lp.Cu])
    single = lft.kind == "additive" and not has_w and T.shape[0] == T.shape[1]
    # a wide model with Tikhonov weighting Wu = mu I (e.g. both actuator sets): written with
    # the push-through identity, whose inner matrix T T' + mu Wz^-1 stays well conditioned
    # where the normal equations' T' Wz T + mu I is nearly singular
    wide = (
        lft.kind == "additive"
        and has_w
        and not np.any(Wdur)
        and np.allclose(Wur, Wur[0, 0] * np.eye(m2))
        and p2 < m2
    )
    if lft.kind == "additive":
        N2 = lft.L.shape[1]
        sizes = {
            "w1": N2,
            "w2": 0 if single else N2,
            "w3": (p2 if wide else m2) if has_k else 0,
        }
    else:
        sizes = {
            "w1": m2,
            "w2": m2 if has_w else 0,
            "w3": m2 if has_k else 0,
        }
    offs, o = {}, 0
    for key, size in sizes.items():
        offs[key] = slice(o, o + size)
        o += size
    nw = o

    def sel(key: str, rows: int) -> FloatArray:
        M = np.zeros((rows, nw))
        sl = offs[key]
        M[:, sl] = np.eye(rows) if sl.stop > sl.start else M[:, sl]
        return M

    Zw = np.zeros((p2, nw))  # the measurement carries no error channel
    W3 = sel("w3", m2) if has_k and not wide else np.zeros((m2, nw))
    if single:
        # square model, no control weights: T_hat du = -z, so (Tc + E) du = -z
        dus = -np.linalg.solve(T, Zs)
        duw = -np.linalg.solve(T, Zw + lft.L @ sel("w1", N2))
        r_pairs = np.repeat(lft.radii, 2)
        q1s, q1w = r_pairs[:, None] * (lft.R @ dus), r_pairs[:, None] * (lft.R @ duw)
        q2s, q2w = np.zeros((0, ns)), np.zeros((0, nw))
    elif wide:
        # x = u + du = -T_hat' v,  (T_hat T_hat' + mu Wz^-1) v = z - T_hat u; with a = E' v,
        # b = E (Tc' v + a + u), w3 = mu_d d Wz^-1 v:
        # (Tc Tc' + mu_c Wz^-1) v = z - Tc u - Tc a - b - w3
        Pb = np.kron(np.eye(N2 // 2), _P2)
        mu_c, mu_d = kc * float(Wur[0, 0]), kd * float(Wur[0, 0])
        Wzi = np.linalg.inv(Wz)
        S0 = T @ T.T + mu_c * Wzi
        Aw = lft.R.T @ Pb @ sel("w2", N2)  # a
        Bw = lft.L @ sel("w1", N2)  # b
        W3w = sel("w3", p2) if has_k else np.zeros((p2, nw))
        vs = np.linalg.solve(S0, Zs - T @ Es)
        vw = np.linalg.solve(S0, Zw - T @ Aw - Bw - W3w)
        xs, xw = -T.T @ vs, -(T.T @ vw + Aw)
        dus, duw = xs - Es, xw
        r_pairs = np.repeat(lft.radii, 2)
        q1s = r_pairs[:, None] * (lft.R @ (T.T @ vs + Es))
        q1w = r_pairs[:, None] * (lft.R @ (T.T @ vw + Aw))
        q2s = r_pairs[:, None] * (Pb @ lft.L.T @ vs)
        q2w = r_pairs[:, None] * (Pb @ lft.L.T @ vw)
    elif lft.kind == "additive":
        Pb = np.kron(np.eye(N2 // 2), _P2)
        Hc = T.T @ Wz @ T + kc * (Wur + Wdur)
        rhs_s = T.T @ Wz @ Zs + kc * Wur @ Es
        rhs_w = T.T @ Wz @ Zw + T.T @ Wz @ lft.L @ sel("w1", N2) + lft.R.T @ Pb @ sel("w2", N2) + W3
        Fs, Fw = -np.linalg.solve(Hc, rhs_s), -np.linalg.solve(Hc, rhs_w)
        dus, duw = Fs, Fw
        r_pairs = np.repeat(lft.radii, 2)
        q1s, q1w = r_pairs[:, None] * (lft.R @ Fs), r_pairs[:, None] * (lft.R @ Fw)
        q2_s = Wz @ (Zs + T @ Fs)
        q2_w = Wz @ (Zw + T @ Fw + lft.L @ sel("w1", N2))
        q2s = r_pairs[:, None] * (Pb @ lft.L.T @ q2_s)
        q2w = r_pairs[:, None] * (Pb @ lft.L.T @ q2_w)
    else:
        d = float(lft.radii[0])
        H0 = T.T @ Wz @ T + kc * (Wur + Wdur)
        W1 = sel("w1", m2)
        W2 = sel("w2", m2) if has_w else np.zeros((m2, nw))
        rhs_s = T.T @ Wz @ Zs + kc * Wur @ Es
        rhs_w = T.T @ Wz @ Zw + kc * (Wur + Wdur) @ W1 + W3 + W2
        vs, vw = -np.linalg.solve(H0, rhs_s), -np.linalg.solve(H0, rhs_w)
        dus, duw = vs, vw + W1
        q1s, q1w = d * vs, d * vw
        a_s = kc * (Wur @ Es + (Wur + Wdur) @ dus)
        a_w = kc * (Wur + Wdur) @ duw + W3
        q2s, q2w = d * a_s, d * a_w
        if not has_w:
            q2s, q2w = np.zeros((0, ns)), np.zeros((0, nw))
    alpha = design.alpha
    A = np.zeros((ns, ns))
    A[:nr, :nr], A[:nr, nr:] = Ar, Br
    A[nr:, nr:] = np.eye(m2)
    A[nr:, :] += alpha * dus
    B = np.vstack([np.zeros((nr, nw)), alpha * duw])
    if wide:
        q3s, q3w = mu_d * Wzi @ vs, mu_d * Wzi @ vw
    else:
        q3s = kd * (Wur @ Es + (Wur + Wdur) @ dus)
        q3w = kd * (Wur + Wdur) @ duw
    if not has_k:
        q3s, q3w = np.zeros((0, ns)), np.zeros((0, nw))
    C = np.vstack([q1s, q2s, q3s])
    D = np.vstack([q1w, q2w, q3w])
    # blocks, then a permutation making each block contiguous in q and in w
    n1, n2, n3 = q1s.shape[0], q2s.shape[0], q3s.shape[0]
    raw: list[tuple[str, list[int], list[int]]] = []
    if lft.kind == "additive":
        for g in lft.groups:
            pairs = [2 * k + e for k in g for e in (0, 1)]
            qi = pairs + ([] if single else [n1 + i for i in pairs])
            wi = [offs["w1"].start + i for i in pairs]
            if not single:
                wi += [offs["w2"].start + i for i in pairs]
            raw.append(("complex", qi, wi))
    else:
        raw.append(("full", list(range(n1)), list(range(offs["w1"].start, offs["w1"].stop))))
        if has_w:
            raw.append(
                ("full", list(range(n1, n1 + n2)), list(range(offs["w2"].start, offs["w2"].stop)))
            )
    if has_k:
        raw.append(
            (
                "real",
                list(range(n1 + n2, n1 + n2 + n3)),
                list(range(offs["w3"].start, offs["w3"].stop)),
            )
        )
    qperm = [i for _, qi, _ in raw for i in qi]
    wperm = [i for _, _, wi in raw for i in wi]
    C, D = C[qperm], D[qperm][:, wperm]
    B = B[:, wperm]
    blocks, oq, ow = [], 0, 0
    for kind, qi, wi in raw:
        blocks.append(_Block(kind, tuple(range(oq, oq + len(qi))), tuple(range(ow, ow + len(wi)))))
        oq += len(qi)
        ow += len(wi)
    # the channels' few independent directions: q1 = r R (.), q2 = r P L' (.), q3 = (.);
    # w enters through L w1, R' P w2 and w3 (the branches above)
    if lft.kind == "additive":
        Pb = np.kron(np.eye(N2 // 2), _P2)
        rL = np.repeat(lft.radii, 2)[:, None]
        Lq = sla.block_diag(rL * lft.R, *([rL * (Pb @ lft.L.T)] if n2 else []), np.eye(n3))
        Rw = sla.block_diag(lft.L, *([lft.R.T @ Pb] if n2 else []), np.eye(sizes["w3"]))
        Lq, Rw = Lq[qperm], Rw[:, wperm]
        core = _factored(C, B, D, Lq, Rw)
        if core is not None:
            return _LoopLft(A, B, C, D, tuple(blocks), nr, Lq, Rw, *core)
    return _LoopLft(A, B, C, D, tuple(blocks), nr)


_U2 = np.array([[1.0, 1.0], [1.0j, -1.0j]]) / math.sqrt(2.0)  # D(c) = U diag(c, conj c) U^H

#: D-scales of the points of a batch: the log of one diagonal scale per group (``ld``, (K, g))
#: then, per class of repeated blocks of the same size k, a full k x k scale of each block
#: ((K, n_blocks, k, k)); the scale of the error channels is ``D = Y diag(exp(ld))``
_Scales = list[NDArray]


def _take(sc: _Scales, k: NDArray) -> _Scales:
    return [a[k] for a in sc]


def _join(a: _Scales, b: _Scales) -> _Scales:
    return [np.concatenate([x, y]) for x, y in zip(a, b, strict=True)]


def _put(sc: _Scales, k: NDArray, new: _Scales) -> None:
    for a, b in zip(sc, new, strict=True):
        a[k] = b


def _herm(X: NDArray) -> NDArray:
    return np.swapaxes(X.conj(), -1, -2)


class _Certificate:
    """Structured small-gain certificate on circles ``|z| = rho`` (module docstring).

    The loop transfer ``M(z) = C (zI - A)^-1 B + D`` is written in the modal form
    ``sum_i R_i / (z - lambda_i) + D``; each repeated complex block ``D(delta)`` becomes
    ``diag(delta, conj delta)`` by the fixed unitary ``U`` of every cos/sin pair.  The
    D-scales commute with the relaxed structure: ``delta`` and ``conj delta`` independent
    complex scalars, each repeated as often as its block repeats it (``E du`` and ``E' q2``;
    the uniform set's every element; the weight factor's real scalar), so a repeated scalar
    can get a full k x k scale where the diagonal ones leave the gain at or above 1
    (``full_scales``; Packard and Doyle 1993; module docstring), else every entry has its own
    diagonal scale; a full block one scalar.  With ``M = Lq N Rw`` (:class:`_LoopLft`) the
    scaled gain is that of the small ``Lp^H N Lw`` (``Lp Lp^H = Lq^H D^H D Lq``, ``Lw Lw^H =
    Rw D^-1 D^-H Rw^H``; ``D Lq Lp^-H`` and ``D^-H Rw^H Lw^-H`` are isometries), so no
    eigenvalue problem is larger than the channels' independent directions.  A circle passes
    when every arc of it is covered: at the arc's midpoint ``z_c`` the scaled gain plus its
    variation over the arc (:meth:`_bounds`) is below 1; arcs that fail only by the variation
    term are halved.
    """

    max_samples = 2048
    initial_arcs = 12
    balance_steps = 6
    descent_steps = 8
    warm_steps = 8  # descent steps of pointwise() from the scales of its last call

    #: full D-scales on repeated scalars (else one diagonal scale per entry)
    full_scales = False

    def __init__(self, sys: _LoopLft, *, full_scales: bool | None = None) -> None:
        self.sys = sys
        full_scales = self.full_scales if full_scales is None else full_scales
        A, B, C, D = sys.A, sys.B, sys.C, sys.D
        lam, V = np.linalg.eig(A)
        self.lam = lam
        self.spectral_radius = float(np.max(np.abs(lam)))
        nq, nw = C.shape[0], B.shape[1]
        Uq = np.eye(nq, dtype=complex)
        Uw = np.eye(nw, dtype=complex)
        gq = np.empty(nq, dtype=int)
        gw = np.empty(nw, dtype=int)
        # repeated scalars of size k -> their (q entries, w entries)
        classes: dict[int, tuple[list[NDArray], list[NDArray]]] = {}
        g = 0
        for b in sys.blocks:
            qi, wi = np.array(b.q), np.array(b.w)
            if b.kind in ("complex", "real"):
                if b.kind == "complex":
                    Ub = np.kron(np.eye(qi.size // 2), _U2)
                    Uq[np.ix_(qi, qi)] = Ub
                    Uw[np.ix_(wi, wi)] = Ub
                    # delta then conj delta: the entries 0, 2, ... and 1, 3, ... of the block
                    parts = [(qi[0::2], wi[0::2]), (qi[1::2], wi[1::2])]
                else:
                    parts = [(qi, wi)]
                for pq, pw in parts:
                    if full_scales and pq.size > 1:
                        lq, lw = classes.setdefault(pq.size, ([], []))
                        lq.append(pq)
                        lw.append(pw)
                gq[qi] = g + np.arange(qi.size)
                gw[wi] = g + np.arange(wi.size)
                g += qi.size
            else:
                gq[qi] = g
                gw[wi] = g
                g += 1
        self.gq, self.gw, self.n_groups = gq, gw, g
        self.classes = [(np.array(cq), np.array(cw)) for cq, cw in classes.values()]
        # the groups whose diagonal scale a full block scale replaces (frozen in the descent)
        free = np.ones(g, dtype=bool)
        for cq, _ in self.classes:
            free[gq[cq.ravel()]] = False
        self._free = free.astype(float)
        # one-hot maps entry -> group: group sums are matrix products (no ufunc.at)
        self._Sq = np.zeros((nq, g))
        self._Sq[np.arange(nq), gq] = 1.0
        self._Sw = np.zeros((nw, g))
        self._Sw[np.arange(nw), gw] = 1.0
        if sys.Lq is not None and sys.Rw is not None:
            Lq, Rw = sys.Lq, sys.Rw
            Cc, Bc, Dc = cast(FloatArray, sys.Cc), cast(FloatArray, sys.Bc), sys.Dc
        else:
            Lq, Rw, Cc, Bc, Dc = np.eye(nq), np.eye(nw), C, B, D
        self.Lq = Uq.conj().T @ Lq  # (nq, rq)
        self.RwH = _herm(Rw @ Uw)  # (nw, rw)
        self.Cn = Cc @ V  # (rq, ns)
        self.Bn = np.linalg.solve(V, Bc)  # (ns, rw)
        self.Dn = np.asarray(Dc, dtype=complex)  # (rq, rw)
        self._Oq, self._Ow = self._pack(self.Lq), self._pack(self.RwH)
        self.solves = 0
        self.samples = 0
        self.peak_angles = np.zeros(0)  # where the last failing circle was worst
        self._warm: dict[Any, _Scales] = {}  # D-scales reused between circles
        N0 = self.Dn[None]
        sc0 = self._balance(N0, self._unit(1))
        fr = self._frame(sc0)
        self.infinity_gain = float(self._minimise(N0, sc0, self._gain(N0, fr))[1][0])

    # -- scales and the scaled gain --------------------------------------------------------
    def _unit(self, K: int) -> _Scales:
        """Unit D-scales for ``K`` points."""
        sc: _Scales = [np.zeros((K, self.n_groups))]
        for cq, _ in self.classes:
            nb, k = cq.shape
            sc.append(np.broadcast_to(np.eye(k, dtype=complex), (K, nb, k, k)).copy())
        return sc

    def _frame(self, sc: _Scales) -> tuple[Any, ...]:
        """``(dq, dw, Ys, Lp, Lw)`` of the scales ``sc`` (class docstring): the diagonal
        scales of the q and w entries, the full block scales (``None`` where all are the
        identity) and the Cholesky factors ``Lp Lp^H = Lq^H D^H D Lq``, ``Lw Lw^H = Rw D^-1
        D^-H Rw^H``.  With diagonal scales the Gram matrices are sums of the entries' fixed
        outer products (:meth:`_pack`; each channel row has a few nonzeros), else dense."""
        d = np.exp(sc[0])
        dq, dw = d[:, self.gq], d[:, self.gw]
        Ys = sc[1:]
        if any(not np.array_equal(Y, np.broadcast_to(np.eye(Y.shape[-1]), Y.shape)) for Y in Ys):
            DL = dq[:, :, None] * self.Lq[None]
            DR = self.RwH[None] / dw[:, :, None]
            for (cq, cw), Y in zip(self.classes, Ys, strict=True):
                DL[:, cq] = Y @ DL[:, cq]
                DR[:, cw] = _herm(np.linalg.inv(Y)) @ DR[:, cw]
            Pq, Pw = _herm(DL) @ DL, _herm(DR) @ DR
            return dq, dw, Ys, self._chol(Pq), self._chol(Pw)
        Pq = self._gram(self._Oq, dq**2)
        Pw = self._gram(self._Ow, dw**-2.0)
        return dq, dw, None, self._chol(Pq), self._chol(Pw)

    @staticmethod
    def _pack(Lrows: NDArray) -> tuple[NDArray, NDArray, NDArray]:
        """The outer products ``O_i = l_i^H l_i`` of the rows of ``Lrows`` on the pattern
        ``(a, b)`` where any is nonzero: ``(a, b, O[:, a, b])``."""
        O = Lrows.conj()[:, :, None] * Lrows[:, None, :]
        a, b = np.nonzero(np.any(O != 0, axis=0))
        return a, b, O[:, a, b]

    @staticmethod
    def _gram(pack: tuple[NDArray, NDArray, NDArray], weights: NDArray) -> NDArray:
        """``sum_i weights_i O_i`` per point, (K, r, r)."""
        a, b, O = pack
        r = int(max(a.max(initial=-1), b.max(initial=-1))) + 1
        G = np.zeros((weights.shape[0], r, r), dtype=complex)
        G[:, a, b] = weights @ O
        return G

    @staticmethod
    def _quad(pack: tuple[NDArray, NDArray, NDArray], X: NDArray) -> NDArray:
        """``l_i X l_i^H`` for every row ``i`` and point, (K, n) (real: ``X`` Hermitian)."""
        a, b, O = pack
        return (X[:, a, b] @ O.conj().T).real

    def _uv(self, fr: tuple[Any, ...], ut: NDArray, vt: NDArray) -> tuple[NDArray, NDArray]:
        """The channels' singular vectors ``u = D Lq Lp^-H ut``, ``v = D^-H Rw^H Lw^-H vt``
        of the frame's top pair ``(ut, vt)``."""
        dq, dw, Ys, Lp, Lw = fr
        yu = np.linalg.solve(_herm(Lp), ut[:, :, None])[..., 0]
        yv = np.linalg.solve(_herm(Lw), vt[:, :, None])[..., 0]
        u = dq * (yu @ self.Lq.T)
        v = (yv @ self.RwH.T) / dw
        for (cq, cw), Y in zip(self.classes if Ys else [], Ys or [], strict=True):
            u[:, cq] = (Y @ u[:, cq][..., None])[..., 0]
            v[:, cw] = (_herm(np.linalg.inv(Y)) @ v[:, cw][..., None])[..., 0]
        return u, v

    @staticmethod
    def _chol(G: NDArray) -> NDArray:
        """Lower triangular ``L`` with ``L L^H = G`` (+ a tiny identity), per point."""
        r = G.shape[-1]
        jit = 1e-13 * np.trace(G, axis1=-2, axis2=-1).real / r + 1e-300
        return np.linalg.cholesky(G + jit[:, None, None] * np.eye(r))

    def _core(self, z: NDArray) -> NDArray:
        """``N(z)`` at the points ``z``, (K, rq, rw)."""
        res = 1.0 / (z[:, None] - self.lam[None, :])
        return (self.Cn[None] * res[:, None, :]) @ self.Bn + self.Dn

    @staticmethod
    def _sigma(Ms: NDArray) -> NDArray:
        """Largest singular value of each of a stack (from the Hermitian ``Ms^H Ms``; its
        largest eigenvalue is accurate to round-off relative to itself), rounded up."""
        G = _herm(Ms) @ Ms
        return np.sqrt(np.maximum(np.linalg.eigvalsh(G)[:, -1], 0.0)) * (1.0 + 1e-12)

    def _gain(self, N: NDArray, fr: tuple[Any, ...]) -> NDArray:
        """Scaled gain ``sigma(D Lq N Rw D^-1)`` = ``sigma(Lp^H N Lw)``, rounded up."""
        Lp, Lw = fr[3], fr[4]
        return self._sigma(_herm(Lp) @ N @ Lw)

    def gain(self, z: ArrayLike, sc: _Scales) -> NDArray:
        """Scaled gain at the points ``z`` with the D-scales ``sc`` (one set per point)."""
        N = self._core(np.asarray(z, dtype=complex).ravel())
        return self._gain(N, self._frame(sc))

    def _balance(self, N: NDArray, sc: _Scales, steps: int | None = None) -> _Scales:
        """Osborne-type balancing of the group row and column norms of the scaled ``D M
        D^-1`` (the diagonal scales; the full ones are left as they are)."""
        ld = sc[0]
        Ys = sc[1:]
        for _ in range(self.balance_steps if steps is None else steps):
            dq, dw, Yf, Lp, Lw = self._frame([ld, *Ys])
            # squared row norms of D Lq N Lw and column norms of Lp^H N Rw D^-1 (the scaled
            # matrix in the two frames): with X = (N Lw)(N Lw)^H, Xw = (Lp^H N)^H (Lp^H N)
            NL, LN = N @ Lw, _herm(Lp) @ N
            if Yf is None:
                rows = dq**2 * self._quad(self._Oq, NL @ _herm(NL))
                cols = self._quad(self._Ow, _herm(LN) @ LN) / dw**2
            else:
                DL = dq[:, :, None] * self.Lq[None]
                DR = self.RwH[None] / dw[:, :, None]
                for (cq, cw), Y in zip(self.classes, Yf, strict=True):
                    DL[:, cq] = Y @ DL[:, cq]
                    DR[:, cw] = _herm(np.linalg.inv(Y)) @ DR[:, cw]
                rows = np.sum(np.abs(DL @ NL) ** 2, axis=2)
                cols = np.sum(np.abs(LN @ _herm(DR)) ** 2, axis=1)
            rows, cols = rows @ self._Sq, cols @ self._Sw
            ok = (rows > 1e-300) & (cols > 1e-300)
            ld = ld + np.where(
                ok, 0.25 * (np.log(np.where(ok, cols, 1)) - np.log(np.where(ok, rows, 1))), 0
            )
            ld = ld - ld.mean(axis=1, keepdims=True)
        return [ld, *sc[1:]]

    def _descend(
        self,
        N: NDArray,
        sc: _Scales,
        sig: NDArray,
        iterations: int | None = None,
        full: bool = False,
    ) -> tuple[_Scales, NDArray]:
        """Descent of the scaled gain over the D-scales from ``sc`` (value ``sig``): the
        log-diagonal scales by the gradient ``|u|^2 - |v|^2`` of the top singular pair, or
        (``full``) a full block scale ``Y`` by ``Y <- expm(-t (u u^H - v v^H)) Y`` on its
        entries, their diagonal scales held (the derivative of ``sigma(e^X F e^-X)`` is
        ``sigma Re tr X (u u^H - v v^H)``); returns the best scales and value (any D gives a
        valid bound)."""
        K = N.shape[0]
        full = full and bool(self.classes)
        best, best_sc = sig.copy(), [a.copy() for a in sc]
        step = np.full(K, 0.5)
        ks = np.arange(K)
        for _ in range(self.descent_steps if iterations is None else iterations):
            fr = self._frame(best_sc)
            F = _herm(fr[3]) @ N @ fr[4]
            _, V = np.linalg.eigh(_herm(F) @ F)
            vt = V[:, :, -1]
            ut = np.einsum("kqw,kw->kq", F, vt)
            u, v = self._uv(fr, ut, vt)  # back to the channels
            u /= np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-300)
            v /= np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-300)
            grad = np.abs(u) ** 2 @ self._Sq - np.abs(v) ** 2 @ self._Sw
            if not full:
                trial = [best_sc[0] - step[:, None] * grad, *best_sc[1:]]
            else:
                trial = [best_sc[0] - step[:, None] * grad * self._free]
            # a common factor of D changes nothing: centred, the scales cannot drift over the
            # circles that reuse them
            trial[0] = trial[0] - trial[0].mean(axis=1, keepdims=True)
            for (cq, cw), Y in zip(self.classes if full else [], best_sc[1:], strict=False):
                ub, vb = u[:, cq], v[:, cw]  # (K, nb, k)
                Z = ub[..., :, None] * ub[..., None, :].conj()
                Z = Z - vb[..., :, None] * vb[..., None, :].conj()
                w, Q = np.linalg.eigh(Z)
                E = (Q * np.exp(-step[:, None, None, None] * w[..., None, :])) @ _herm(Q)
                trial.append(E @ Y)
            s_t = self._gain(N, self._frame(trial))
            better = s_t < best
            best = np.where(better, s_t, best)
            _put(best_sc, ks[better], _take(trial, ks[better]))
            step = np.where(better, step * 1.5, step * 0.5)
        return best_sc, best

    def _minimise(
        self, N: NDArray, sc: _Scales, sig: NDArray, iterations: int | None = None
    ) -> tuple[_Scales, NDArray]:
        """:meth:`_descend` on the diagonal scales, then on the full block scales where the
        gain is still at or above 1 (never worse: the descent keeps its best)."""
        sc, sig = self._descend(N, sc, sig, iterations)
        k = np.nonzero(sig >= 1.0)[0]
        if self.classes and k.size:
            sc_k, sig_k = self._descend(N[k], _take(sc, k), sig[k], iterations, full=True)
            _put(sc, k, sc_k)
            sig[k] = sig_k
        return sc, sig

    def _bounds(
        self,
        z: NDArray,
        half: NDArray,
        rho: float,
        fr: tuple[Any, ...],
        N: NDArray,
        sig: NDArray,
    ) -> NDArray:
        """Bound of ``sigma(F(t))`` over each arc, ``F(t) = D M(z e^{jt}) D^-1``, ``|t| <=
        half`` (``sig = sigma(F(0))``, ``fr`` the :meth:`_frame` of the D-scales), the smaller
        of two that both hold.  Every product below is taken in the frame ``Lp^H (.) Lw`` (the
        isometries of the class docstring preserve the norms and largest eigenvalues):
        ``Cs = Lp^H Cn``, ``Bs = Bn Lw`` stand for ``D Lq Cn`` and ``Bn Rw D^-1``.

        * First order: ``F(t) - F(0) = Cs W Bs`` with ``W = diag((z - z') / ((z' - lambda_i)
          (z - lambda_i)))``, ``|W_ii| <= h / d_i^2`` (``h`` the chord to the arc's end,
          ``d_i`` a lower bound of the distance of ``lambda_i`` to the arc), so
          ``sigma(F(t)) <= sig + h ||Cs P^1/2|| ||P^1/2 Bs||``, ``P = diag(1 / d_i^2)`` (any
          diagonal ``E``, ``|E_ii| <= w_i``, has ``||Cs E Bs|| <= ||Cs diag(w)^1/2||
          ||diag(w)^1/2 Bs||``), or ``sig + h sum_i ||c_i|| ||b_i|| / d_i^2`` (modal).
        * Second order: with ``G = F^H F``, ``lambda_max(G(t)) <= lambda_max(G0 + t G1) + t^2
          / 2 sup ||G''||``; ``lambda_max`` of the affine ``G0 + t G1`` is convex in ``t``, so
          its largest value is at ``t = +-half``; ``||G''|| <= 2 ||F''|| ||F|| + 2 ||F'||^2``
          with ``||F|| <=`` the first-order bound, ``F' = j z dF/dz``, ``F'' = -z dF/dz - z^2
          d2F/dz2``, ``||dF/dz|| <=`` the same ``||Cs P^1/2|| ||P^1/2 Bs||`` and ``||d2F/dz2||
          <= 2 sum_i ||c_i|| ||b_i|| / d_i^3`` (modal form ``dF/dz = -sum_i c_i b_i' / (z -
          lambda_i)^2``).
        """
        Lp, Lw = fr[3], fr[4]
        LpH = _herm(Lp)
        h = 2.0 * rho * np.sin(0.5 * half)
        dist_c = np.abs(z[:, None] - self.lam[None, :])
        dist = np.maximum(dist_c - h[:, None], rho - np.abs(self.lam)[None, :])
        Cs = LpH @ self.Cn  # (K, rq, ns)
        Bs = self.Bn @ Lw  # (K, ns, rw)
        w2 = 1.0 / dist**2
        Gc = (Cs * w2[:, None, :]) @ _herm(Cs)
        Gb = _herm(Bs) @ (Bs * w2[:, :, None])
        fz_sup = np.sqrt(
            np.maximum(np.linalg.eigvalsh(Gc)[:, -1], 0.0)
            * np.maximum(np.linalg.eigvalsh(Gb)[:, -1], 0.0)
        )
        cb = np.linalg.norm(Cs, axis=1) * np.linalg.norm(Bs, axis=2)  # (K, ns)
        fz_sup = np.minimum(fz_sup, np.sum(cb * w2, axis=1))
        out = sig + h * fz_sup
        k = np.nonzero(out >= 1.0)[0]  # the second order only where the first does not cover
        if k.size:
            F0 = LpH[k] @ N[k] @ Lw[k]
            res2 = -1.0 / (z[k, None] - self.lam[None, :]) ** 2
            Ft = (1j * z[k])[:, None, None] * ((Cs[k] * res2[:, None, :]) @ Bs[k])
            G0 = _herm(F0) @ F0
            G1 = _herm(Ft) @ F0
            G1 = G1 + _herm(G1)
            hh = half[k, None, None]
            lin = np.maximum(
                np.linalg.eigvalsh(G0 + hh * G1)[:, -1], np.linalg.eigvalsh(G0 - hh * G1)[:, -1]
            )
            fzz_sup = 2.0 * np.sum(cb[k] / dist[k] ** 3, axis=1)
            ft_sup = rho * fz_sup[k]
            ftt_sup = rho * fz_sup[k] + rho**2 * fzz_sup
            g2 = 2.0 * ftt_sup * out[k] + 2.0 * ft_sup**2
            out[k] = np.minimum(out[k], np.sqrt(np.maximum(lin + 0.5 * half[k] ** 2 * g2, 0.0)))
        return out * (1.0 + 1e-12)

    def _arcs(
        self, rho: float, lo: NDArray, hi: NDArray, sc: _Scales | None = None
    ) -> tuple[NDArray, NDArray, _Scales]:
        """Certified gain over each arc [lo, hi] (angles, :meth:`_bounds`), the gain at its
        midpoint and the D-scales used (``sc``: a start, e.g. the parent arc's; then only
        two descent steps).  Midpoints at or above 1 end the circle (``inf``)."""
        mid = 0.5 * (lo + hi)
        z = rho * np.exp(1j * mid)
        N = self._core(z)
        warm = sc is not None
        if sc is None:
            sc = self._balance(N, self._unit(mid.size))
        fr = self._frame(sc)
        sig = self._gain(N, fr)
        half = 0.5 * (hi - lo)
        iters = 2 if warm else None
        self.samples += mid.size
        over = np.nonzero(sig >= 1.0)[0]
        if over.size:  # the circle fails unless the D-scales bring these below 1
            sc_o, sig[over] = self._minimise(N[over], _take(sc, over), sig[over], iters)
            _put(sc, over, sc_o)
            if np.any(sig >= 1.0):
                return np.full(mid.size, np.inf), sig, sc
            fr = self._frame(sc)
        b = self._bounds(z, half, rho, fr, N, sig)
        k = np.nonzero(b >= 1.0)[0]
        if k.size:  # better D-scales for the arcs not yet covered
            sc_n, sig_n = self._descend(N[k], _take(sc, k), sig[k], iters)
            b_n = self._bounds(z[k], half[k], rho, self._frame(sc_n), N[k], sig_n)
            better = b_n < b[k]
            kk = k[better]
            _put(sc, kk, _take(sc_n, np.nonzero(better)[0]))
            sig[kk], b[kk] = sig_n[better], b_n[better]
        return b, sig, sc

    def pointwise(self, rho: float, angles: NDArray) -> float:
        """Largest D-scaled gain at the points ``rho e^{j angles}`` (no arcs: an estimate of
        where the certificate can pass, used to place its next circle)."""
        th = np.asarray(angles, dtype=float)
        z = rho * np.exp(1j * th)
        N = self._core(z)
        key = th.tobytes()
        sc = self._warm.get(key)
        iters = None if sc is None else self.warm_steps
        if sc is None:  # else the scales of the last call at these angles (another circle)
            sc = self._balance(N, self._unit(z.size))
        sc, sig = self._minimise(N, sc, self._gain(N, self._frame(sc)), iters)
        if len(self._warm) > 64:  # a caller walking many angle sets: keep the memory small
            self._warm.clear()
        self._warm[key] = sc
        return float(sig.max())

    def passes(self, rho: float, budget: int | None = None) -> bool:
        """True if the certificate proves every radius of the set below ``rho`` within
        ``budget`` arcs (default :attr:`max_samples`; False is always safe)."""
        budget = self.max_samples if budget is None else budget
        self.solves += 1
        self.peak_angles = np.zeros(0)
        if self.spectral_radius >= rho or self.infinity_gain >= 1.0:
            return False
        edges = np.linspace(0.0, math.pi, self.initial_arcs + 1)
        lo, hi = edges[:-1], edges[1:]
        # the first arcs of every circle have the same midpoints: start from the scales the
        # last circle ended its first round with (D-scales vary slowly with the radius)
        sc = self._warm.get(("arcs", lo.size))
        used = 0
        while lo.size:
            bound, sig, sc = self._arcs(rho, lo, hi, sc)
            if used == 0:
                self._warm[("arcs", lo.size)] = [a.copy() for a in sc]
            used += lo.size
            if np.any(sig >= 1.0) or used > budget:
                self.peak_angles = 0.5 * (lo + hi)[np.argsort(-sig)[:3]]
                return False
            bad = np.nonzero(bound >= 1.0)[0]
            mid = 0.5 * (lo[bad] + hi[bad])
            lo, hi = np.concatenate([lo[bad], mid]), np.concatenate([mid, hi[bad]])
            sc = _join(_take(sc, bad), _take(sc, bad))
        return True


@dataclass(frozen=True, eq=False)
class GuaranteedBound:
    """Upper bound of the loop radius over an uncertainty set (module docstring).

    Attributes
    ----------
    radius : float
        Every model of the set has a loop radius per update below this (``inf`` if no
        certificate was found up to ``rho_max``).
    period : int
        Revolutions per update.
    solves : int
        Circles tested (over every leaf).
    samples : int
        Arcs evaluated over all circles.
    seconds : float
        Wall time of the bound.
    leaves : int
        Boxes of the set certified separately (1: one certificate for the whole set;
        more: the branch-and-bound subdivision of :mod:`hhc.analysis.subdivision`).
    outcome : str
        ``"single"`` (one certificate, no subdivision), ``"tight"`` (subdivided until the
        bounds were within the gap and decided), ``"diverges"`` (the subdivision found a model
        with radius >= 1), ``"budget"`` (undecided within the budget of leaves or seconds).
    lower : float
        Largest radius attained by a model known to the bound (the ``lower`` given, or a
        larger one found in a leaf); ``nan`` if none was given.
    lower_params : numpy.ndarray or None
        The parameters (in the set) of the model found in a leaf when it beats ``lower``.
    """

    radius: float
    period: int
    solves: int
    samples: int
    seconds: float
    leaves: int = 1
    outcome: str = "single"
    lower: float = math.nan
    lower_params: FloatArray | None = None

    @property
    def converges(self) -> bool:
        """True if every model of the set is proven to converge."""
        return self.radius < 1.0

    @property
    def decided(self) -> bool:
        """True if convergence is proven (``radius < 1``) or disproven (a model with
        ``lower >= 1``)."""
        return self.radius < 1.0 or self.lower >= 1.0

    @property
    def per_revolution(self) -> float:
        """``radius ** (1 / period)``."""
        return self.radius ** (1.0 / self.period)

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly fields (``None`` for an infinite bound)."""
        return {
            "radius": self.radius if math.isfinite(self.radius) else None,
            "period_revs": self.period,
            "solves": self.solves,
            "samples": self.samples,
            "seconds": self.seconds,
            "leaves": self.leaves,
            "outcome": self.outcome,
            "decided": self.decided,
        }


def _loop_system(
    plant: Any, design: HHCDesign, uset: UncertaintySet, T: ArrayLike | None
) -> tuple[_LoopLft, LiftedLoopPlant, FloatArray]:
    lp = _lift(plant, design)
    T0 = _nominal(plant, lp, T)
    Wz = _square(design.wz, T0.shape[0])
    return _loop_lft(lp, design, uset._lft(T0, Wz)), lp, T0


def _certificate(
    plant: Any, design: HHCDesign, uset: UncertaintySet, T: ArrayLike | None
) -> tuple[_Certificate, LiftedLoopPlant, FloatArray]:
    sys, lp, T0 = _loop_system(plant, design, uset, T)
    return _Certificate(sys), lp, T0


def _search(
    cert: _Certificate,
    lo: float,
    rtol: float,
    rho_max: float,
    fails: list[tuple[float, NDArray]] | None = None,
) -> float:
    """The smallest radius (to ``rtol``) the certificate passes above ``lo``, ``inf`` if none
    up to ``rho_max`` (:func:`guaranteed_radius`); each failing circle and its worst angles
    are appended to ``fails``."""

    def passes(rho: float, budget: int | None = None) -> bool:
        ok = cert.passes(rho, budget=budget)
        if not ok and fails is not None:
            fails.append((rho, np.array(cert.peak_angles, dtype=float)))
        return ok

    hi = math.inf
    # the first trial is the attained radius plus the tolerance: where the bound is tight one
    # certificate suffices.  Else rho_max is tried (a set that not even it certifies costs one
    # more circle, not a dozen), then steps that double from the first trial; a failing circle
    # usually stops at its first arcs, a passing one near its threshold costs the most arcs
    trial = lo * (1.0 + rtol)
    if trial <= rho_max:
        passed = passes(trial)
        # the failing circle's worst angles and their neighbours
        angles = np.concatenate([cert.peak_angles + d for d in (-math.pi / 48, 0.0, math.pi / 48)])
        if passed:
            hi = trial
        elif passes(rho_max, budget=256):
            # where the D-scaled gain at those angles falls below 1: the certificate cannot
            # pass below that, and passes just above it where the gain varies slowly; certify
            # there first
            a, b = trial, min(rho_max, 1.25 * trial)
            if angles.size and b > cert.spectral_radius:
                if cert.pointwise(b, angles) >= 1.0:
                    a, b = b, rho_max
                while b - a > 0.5 * rtol * b:
                    m = 0.5 * (a + b)
                    ok = m > cert.spectral_radius and cert.pointwise(m, angles) < 1.0
                    a, b = (a, m) if ok else (m, b)
                estimate = b * (1.0 + 0.5 * rtol)
                if estimate < rho_max:
                    lo = max(lo, b * (1.0 - 0.5 * rtol))
                    if passes(estimate):
                        hi = estimate
                    else:  # walk up from the estimate
                        lo = trial = estimate
            step = rtol
            while not math.isfinite(hi):
                step = min(2.0 * step, 0.25)
                lo, trial = trial, trial * (1.0 + step)
                if trial >= rho_max or passes(trial):
                    hi = min(trial, rho_max)
    if math.isfinite(hi):
        while hi - lo > rtol * hi:
            mid = 0.5 * (lo + hi)
            if passes(mid):
                hi = mid
            else:
                lo = mid
    return hi


def _root_box(uset: PerElementUncertainty | UniformUncertainty, T0: FloatArray) -> Box:
    """The set as a :class:`~hhc.analysis.subdivision.Box` (one element for a uniform set)."""
    if isinstance(uset, UniformUncertainty):
        return Box.symmetric([[uset.phase_deg]], [[uset.gain[0]]], [[uset.gain[1]]])
    ph, g1, g2 = uset.bounds(T0)
    return Box.symmetric(ph, g1, g2)


class _LeafEvaluator:
    """Certificate and lower bound of one box of a per-element or uniform set
    (:mod:`hhc.analysis.subdivision`).

    A box is the symmetric set of its half-widths around the nominal model with each element
    rotated by the centre of its phase range (``T'_ij = e^{j theta_ij} T_ij``): its
    certificate is :class:`_Certificate` on the loop of the same lifted true plant with the
    controller model described by ``T'``.

    Parameters
    ----------
    lp, design, uset, T0 :
        The lifted plant, the design, the whole set and its nominal model.
    rtol, rho_max, gap :
        As :func:`guaranteed_radius` (``gap = inf``: only decide whether every radius of a
        box is below ``target``, one circle per box, as :func:`guaranteed_phase_tolerance`
        needs).
    target : float
        Radius a box's bound must stay below (1: convergence).
    ascent : int
        Steps of gradient ascent of the radius inside each box (its lower bound).
    vertices : int
        Random vertices of each box whose radius starts that ascent.
    """

    def __init__(
        self,
        lp: LiftedLoopPlant,
        design: HHCDesign,
        uset: PerElementUncertainty | UniformUncertainty,
        T0: FloatArray,
        *,
        rtol: float = 2e-2,
        rho_max: float = 2.0,
        gap: float = 0.1,
        target: float = 1.0,
        ascent: int = 3,
        vertices: int = 4,
    ) -> None:
        self.lp, self.design, self.uset, self.T0 = lp, design, uset, T0
        self.rtol, self.rho_max, self.gap, self.target = rtol, rho_max, gap, target
        self.ascent, self.vertices = ascent, vertices
        self.Wz = _square(design.wz, T0.shape[0])
        self.uniform = isinstance(uset, UniformUncertainty)
        self.solves = 0
        self.samples = 0

    # models of a box: parameters of the box's symmetric set around T' <-> of the whole set
    def leaf(self, box: Box) -> tuple[PerElementUncertainty | UniformUncertainty, FloatArray]:
        """The box's symmetric set and rotated nominal model ``T'``."""
        rot = np.exp(1j * np.radians(box.rotation_deg))
        shape = (self.T0.shape[0] // 2, self.T0.shape[1] // 2)
        T_rot = _element_blocks(self.T0, np.broadcast_to(rot, shape))
        half = box.half_width_deg
        if self.uniform:
            g = (float(box.gain_lo[0, 0]), float(box.gain_hi[0, 0]))
            return UniformUncertainty(float(half[0, 0]), g), T_rot
        return PerElementUncertainty(half, np.stack([box.gain_lo, box.gain_hi], axis=-1)), T_rot

    def set_params(self, point: tuple[FloatArray, FloatArray]) -> FloatArray:
        """Parameters in the whole set of a model given by element phases [deg] and gains."""
        ph, g = point
        return np.concatenate([np.ravel(ph), np.ravel(g)])

    def radius(self, point: tuple[FloatArray, FloatArray]) -> float:
        model = self.uset.models(self.T0, self.set_params(point)[None])
        return float(_radii(self.lp, self.design, model)[0])

    def _lower(
        self, box: Box, leaf: UncertaintySet, T_rot: FloatArray, point: Any
    ) -> tuple[float, tuple[FloatArray, FloatArray]]:
        """The largest exact radius of the box's centre model, ``point`` (the best so far, if
        inside the box) and ``vertices`` random vertices of the box (seeded by the box's
        bounds: the same box draws the same vertices), raised by a few steps of ascent."""
        cands = [box.centre()] + ([point] if point is not None else [])
        if self.vertices:
            seed = zlib.crc32(np.concatenate([box.phase_lo, box.phase_hi, box.gain_lo]).tobytes())
            rng = np.random.default_rng(seed)
            for _ in range(self.vertices):
                up = rng.random((2, *box.shape)) < 0.5
                cands.append(
                    (
                        np.where(up[0], box.phase_hi, box.phase_lo),
                        np.where(up[1], box.gain_hi, box.gain_lo),
                    )
                )
        models = self.uset.models(self.T0, np.array([self.set_params(c) for c in cands]))
        radii = _radii(self.lp, self.design, models)
        i = int(np.argmax(radii))
        rho, (ph, g) = float(radii[i]), cands[i]
        if self.ascent:
            rot = box.rotation_deg
            x0 = np.concatenate([np.ravel(ph - rot), np.ravel(g)])
            rho_a, x, _ = _ascend(self.lp, self.design, leaf, T_rot, x0, self.ascent)
            if rho_a > rho:
                k = rot.size
                ph_a = x[:k].reshape(rot.shape) + rot
                pt = (ph_a, x[k:].reshape(rot.shape))
                rho_e = self.radius(pt)  # exact, in the whole set's parameters
                if rho_e > rho:
                    rho, (ph, g) = rho_e, pt
        return rho, (np.asarray(ph, dtype=float), np.asarray(g, dtype=float))

    def __call__(self, box: Box, lower: float, point: Any) -> LeafBound:
        """Certificate and lower bound of ``box``: is every radius in it below the goal
        ``min((1 + gap) lower, target)`` (``lower`` the best radius attained so far)?  If so
        the goal is its bound (:meth:`tighten` brings it down when it is the largest); if not
        the box has no bound (``inf``) and is scored for a split."""
        leaf, T_rot = self.leaf(box)
        lo, pt = self._lower(box, leaf, T_rot, point)
        sys = _loop_lft(self.lp, self.design, leaf._lft(T_rot, self.Wz))
        cert = _Certificate(sys)
        fails: list[tuple[float, NDArray]] = []
        goal = self.goal(max(lo, lower))
        upper = math.inf
        if lo < goal:
            if cert.passes(goal):
                upper = goal
            else:
                fails.append((goal, np.array(cert.peak_angles, dtype=float)))
        self.solves += cert.solves
        self.samples += cert.samples
        return self.bound(box, sys, cert, upper, lo, pt, fails)

    def goal(self, lower: float) -> float:
        """The radius a box must be certified below: ``(1 + gap) lower``, at most just below
        the target."""
        return min((1.0 + self.gap) * lower, self.target * (1.0 - 1e-9))

    def settle(self, box: Box, lb: LeafBound) -> LeafBound:
        """The box certified below the target if it can be (one circle), else as it was."""
        if lb.lower >= self.target:
            return lb
        leaf, T_rot = self.leaf(box)
        cert = _Certificate(_loop_lft(self.lp, self.design, leaf._lft(T_rot, self.Wz)))
        rho = self.target * (1.0 - 1e-9)
        ok = cert.passes(rho)
        self.solves += cert.solves
        self.samples += cert.samples
        return replace(lb, upper=rho) if ok else lb

    def tighten(self, box: Box, lb: LeafBound, lower: float) -> LeafBound:
        """The box's bound bisected (to ``rtol``) between just above ``lower`` (the best
        radius attained, a floor of the set's bound anyway) and its certified goal."""
        leaf, T_rot = self.leaf(box)
        cert = _Certificate(_loop_lft(self.lp, self.design, leaf._lft(T_rot, self.Wz)))
        a, hi = max(lb.lower, lower), lb.upper
        trial = a * (1.0 + self.rtol)
        if trial < hi and cert.passes(trial):
            hi = trial
        else:
            a = trial
            while hi - a > self.rtol * hi:
                mid = 0.5 * (a + hi)
                if cert.passes(mid):
                    hi = mid
                else:
                    a = mid
        self.solves += cert.solves
        self.samples += cert.samples
        return LeafBound(hi, lb.lower, lb.point, tight=True)

    def bound(
        self,
        box: Box,
        sys: _LoopLft,
        cert: _Certificate,
        upper: float,
        lower: float,
        point: tuple[FloatArray, FloatArray],
        fails: list[tuple[float, NDArray]],
        score: bool = False,
    ) -> LeafBound:
        """The box's :class:`~hhc.analysis.subdivision.LeafBound`, with the split scores from
        where its certificate failed (the direct term if its gain is >= 1, else the highest
        failing circle at its worst angle): the share of each element's scalars in the
        D-scaled gain there times the decrease of its relative disc radius by a split.  A box
        with a bound is scored only when ``score`` is set (the root, whose bound is loose)."""
        if math.isfinite(upper) and not score:
            return LeafBound(upper, lower, point, tight=not math.isfinite(self.gap))
        if cert.infinity_gain >= 1.0 or not fails:
            M = sys.D.astype(complex)
        else:
            rho, angles = max(fails, key=lambda f: f[0])
            z = rho * np.exp(1j * (float(angles[0]) if angles.size else 0.0))
            n = sys.A.shape[0]
            M = sys.C @ np.linalg.solve(z * np.eye(n) - sys.A, sys.B) + sys.D
        # the certificate's structure: each cos/sin pair of a complex block turned into
        # (delta, conj delta) by U, one scale per scalar (its q row and w column), one per
        # full block; element k owns the scalars of block k (all of block 0 when uniform)
        nq, nw = M.shape
        Uq, Uw = np.eye(nq, dtype=complex), np.eye(nw, dtype=complex)
        gq, gw = np.zeros(nq, dtype=int), np.zeros(nw, dtype=int)
        owner: list[int] = []
        for i, blk in enumerate(sys.blocks):
            qi, wi = np.array(blk.q), np.array(blk.w)
            if blk.kind == "complex":
                Ub = np.kron(np.eye(qi.size // 2), _U2)
                Uq[np.ix_(qi, qi)], Uw[np.ix_(wi, wi)] = Ub, Ub
            if blk.kind == "full":
                gq[qi], gw[wi] = len(owner), len(owner)
                owner.append(-1)
                continue
            gq[qi] = len(owner) + np.arange(qi.size)
            gw[wi] = len(owner) + np.arange(wi.size)
            owner += [(0 if self.uniform else i) if blk.kind == "complex" else -1] * qi.size
        gain, shares = structured_shares(Uq.conj().T @ M @ Uw, gq, gw)
        k = box.phase_lo.size
        owners = np.array(owner)
        per = np.array([float(shares[owners == e].sum()) for e in range(k)])
        failing = max(gain, cert.infinity_gain)
        scores = per[:, None] * _split_gains(box)
        # a finite bound here is the root's, from the full search: tight already
        return LeafBound(upper, lower, point, failing, scores, tight=math.isfinite(upper))


def _relative_radius(half: float, g1: float, g2: float) -> float:
    c0, r = enclosing_disc(half, (g1, g2))
    return r / c0


def _split_gains(box: Box) -> FloatArray:
    """``1 - ratio`` per element and direction: the relative decrease of the enclosing disc's
    relative radius ``r / c0`` from halving the element's phase range (column 0) or gain
    interval (column 1); for a gain split the larger of the two children's radii."""
    half = box.half_width_deg.ravel()
    g1, g2 = box.gain_lo.ravel(), box.gain_hi.ravel()
    out = np.zeros((half.size, 2))
    for k in range(half.size):
        r0 = _relative_radius(half[k], g1[k], g2[k])
        if r0 <= 0.0:
            continue
        gm = 0.5 * (g1[k] + g2[k])
        out[k, PHASE] = 1.0 - _relative_radius(0.5 * half[k], g1[k], g2[k]) / r0
        r_g = max(_relative_radius(half[k], g1[k], gm), _relative_radius(half[k], gm, g2[k]))
        out[k, GAIN] = 1.0 - r_g / r0
    return np.maximum(out, 0.0)


def _params_point(
    uset: PerElementUncertainty | UniformUncertainty, T0: FloatArray, params: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Element phases [deg] and gains of a model given by its parameters in the set."""
    x = np.ravel(np.asarray(params, dtype=float))
    if isinstance(uset, UniformUncertainty):
        return np.array([[x[0]]]), np.array([[x[1]]])
    shape = (T0.shape[0] // 2, T0.shape[1] // 2)
    k = shape[0] * shape[1]
    return x[:k].reshape(shape), x[k:].reshape(shape)


def guaranteed_radius(
    plant: Any,
    design: HHCDesign,
    uncertainty: UncertaintySet,
    T: ArrayLike | None = None,
    *,
    lower: float | None = None,
    lower_params: ArrayLike | None = None,
    rtol: float = 2e-2,
    rho_max: float = 2.0,
    subdivide: bool = False,
    max_leaves: int = 64,
    max_seconds: float = 60.0,
    gap: float = 0.1,
) -> GuaranteedBound:
    """Upper bound of the loop radius valid for every model of the set (module docstring).

    Bisection on the radius of the certificate, started just above ``lower`` (a radius
    known to be attained, e.g. :func:`worst_case`'s; default the nominal radius).  When that
    single certificate leaves the question open or loose (no bound, or a bound more than
    ``gap`` above ``lower``, or one at or above 1 with ``lower`` below 1), a per-element or
    uniform set is cut into boxes by the branch-and-bound of
    :mod:`hhc.analysis.subdivision` (each box's own certificate, worst box split first,
    until the bounds are within ``gap`` and decided, a model with radius >= 1 is found, or
    the budget is spent; see :attr:`GuaranteedBound.outcome`).

    Parameters
    ----------
    plant : DiscretePlant (or any plant with lifted maps)
    design : HHCDesign
    uncertainty : UncertaintySet
    T : array_like, shape (2p, 2m), optional
        Nominal model (default the plant's steady T-matrix), g units per degree.
    lower : float, optional
        A radius attained by a model of the set (> 0); the bound is searched above it.
    lower_params : array_like, optional
        The parameters in the set of that model (:attr:`SetWorstCase.params`): a start of the
        subdivision's search for larger radii in the box that holds it.
    rtol : float
        Relative width of the final bracket, in (0, 0.1].
    rho_max : float
        Largest radius tried (> 0); beyond it the bound is ``inf``.
    subdivide : bool
        Subdivide the set when the single certificate leaves the question open or loose
        (per-element and uniform sets; opt-in: it can take up to ``max_seconds``).
    max_leaves : int
        Budget of the subdivision: boxes, >= 1.
    max_seconds : float
        Budget of the subdivision: processor time [s], > 0.
    gap : float
        Relative gap ``bound / lower - 1`` the subdivision aims at, in (0, 10].

    Returns
    -------
    GuaranteedBound
    """
    t0 = time.perf_counter()
    _check_design(design)
    _check_set(uncertainty)
    rtol = check_real("rtol", rtol, lo=0.0, hi=0.1, lo_open=True)
    rho_max = check_real("rho_max", rho_max, lo=0.0, hi=1e3, lo_open=True)
    max_leaves = check_int("max_leaves", max_leaves, 1)
    max_seconds = check_real("max_seconds", max_seconds, lo=0.0, hi=math.inf, lo_open=True)
    gap = check_real("gap", gap, lo=0.0, hi=10.0, lo_open=True)
    sys, lp, T0 = _loop_system(plant, design, uncertainty, T)
    cert = _Certificate(sys)
    given = lower is not None
    if lower is None:
        lower = float(_radii(lp, design, T0[None])[0])
    lo = check_real("lower", lower, lo=0.0, hi=math.inf, lo_open=True)
    fails: list[tuple[float, NDArray]] = []
    hi = _search(cert, lo, rtol, rho_max, fails)
    loose = not math.isfinite(hi) or hi > (1.0 + gap) * lo or (hi >= 1.0 > lo)
    if not (
        subdivide and loose and isinstance(uncertainty, PerElementUncertainty | UniformUncertainty)
    ):
        return GuaranteedBound(
            radius=hi,
            period=lp.period,
            solves=cert.solves,
            samples=cert.samples,
            seconds=time.perf_counter() - t0,
            lower=lo if given else math.nan,
        )
    ev = _LeafEvaluator(lp, design, uncertainty, T0, rtol=rtol, rho_max=rho_max, gap=gap)
    root = _root_box(uncertainty, T0)
    point = None if lower_params is None else _params_point(uncertainty, T0, lower_params)
    if point is None or not root.contains(*point):
        point = root.centre()
    root_bound = ev.bound(root, sys, cert, hi, lo, point, fails, score=True)
    sub = branch_and_bound(
        root,
        ev,
        tighten=ev.tighten,
        settle=ev.settle,
        root_bound=root_bound,
        lower=lo,
        point=point,
        target=1.0,
        gap=gap,
        max_leaves=max_leaves,
        max_seconds=max_seconds,
    )
    found = sub.lower > lo
    return GuaranteedBound(
        radius=min(hi, sub.upper),
        period=lp.period,
        solves=cert.solves + ev.solves,
        samples=cert.samples + ev.samples,
        seconds=time.perf_counter() - t0,
        leaves=sub.leaves,
        outcome=sub.outcome,
        lower=sub.lower if (given or found) else math.nan,
        lower_params=ev.set_params(sub.point) if found else None,
    )


def _proven_below(
    plant: Any,
    design: HHCDesign,
    uset: PerElementUncertainty | UniformUncertainty,
    T: ArrayLike | None,
    rho: float,
    max_leaves: int,
    max_seconds: float,
) -> bool:
    """True if every radius of the set is proven below ``rho``: one certificate, else the
    subdivision (``max_leaves`` > 1) deciding box by box."""
    sys, lp, T0 = _loop_system(plant, design, uset, T)
    cert = _Certificate(sys)
    fails: list[tuple[float, NDArray]] = []
    if cert.passes(rho):
        return True
    if max_leaves <= 1:
        return False
    fails.append((rho, np.array(cert.peak_angles, dtype=float)))
    ev = _LeafEvaluator(lp, design, uset, T0, gap=math.inf, target=rho)
    root = _root_box(uset, T0)
    point = root.centre()
    lo = ev.radius(point)
    if lo >= rho:
        return False
    sub = branch_and_bound(
        root,
        ev,
        root_bound=ev.bound(root, sys, cert, math.inf, lo, point, fails),
        lower=lo,
        point=point,
        target=rho,
        gap=math.inf,
        max_leaves=max_leaves,
        max_seconds=max_seconds,
    )
    return sub.upper <= rho


def _phase_set(uncertainty: Any, purpose: str) -> PerElementUncertainty | UniformUncertainty:
    """The set whose phase bound is to ``purpose`` (default per-element +-20 deg x 0.9-1.1)."""
    uset = PerElementUncertainty(20.0, (0.9, 1.1)) if uncertainty is None else uncertainty
    if not isinstance(uset, PerElementUncertainty | UniformUncertainty):
        raise InputError(
            "uncertainty must be a PerElementUncertainty or UniformUncertainty (a phase bound "
            f"to {purpose}); got {type(uset).__name__}"
        )
    return uset


def guaranteed_phase_tolerance(
    plant: Any,
    design: HHCDesign,
    uncertainty: UncertaintySet | None = None,
    T: ArrayLike | None = None,
    *,
    rho: float = 1.0,
    tol_deg: float = 0.25,
    phase_max: float = 89.0,
    subdivide: bool = False,
    max_leaves: int = 16,
    max_seconds: float = 10.0,
) -> float:
    """Largest phase bound for which the certificate proves every loop radius below ``rho``.

    The phase bound of ``uncertainty`` (default a :class:`PerElementUncertainty` with gain
    0.9-1.1; its gain interval is kept) is bisected on the certificate; where the single
    certificate fails, the set is subdivided (:mod:`hhc.analysis.subdivision`, each box
    certified at ``rho``) within a budget of ``max_leaves`` boxes and ``max_seconds`` per
    phase bound tried.

    Parameters
    ----------
    plant : DiscretePlant (or any plant with lifted maps)
    design : HHCDesign
    uncertainty : PerElementUncertainty or UniformUncertainty, optional
        The set whose phase bound is varied.
    T : array_like, shape (2p, 2m), optional
        Nominal model (default the plant's steady T-matrix).
    rho : float
        Radius to guarantee (1: convergence), in (0, 2].
    tol_deg : float
        Bisection tolerance [deg], > 0.
    phase_max : float
        Largest phase bound tried [deg], in (0, 180).
    subdivide : bool
        Subdivide the set where one certificate does not prove it (opt-in: each phase bound
        tried can then take up to ``max_seconds``).
    max_leaves : int
        Budget of boxes of each subdivision, >= 1.
    max_seconds : float
        Budget of processor time of each subdivision [s], > 0.

    Returns
    -------
    float
        Degrees; 0 if even the zero-phase set (the gain interval alone) is not proven.
    """
    _check_design(design)
    uset = _phase_set(uncertainty, "vary")
    rho = check_real("rho", rho, lo=0.0, hi=2.0, lo_open=True)
    tol_deg = check_real("tol_deg", tol_deg, lo=0.0, hi=45.0, lo_open=True)
    phase_max = check_real("phase_max", phase_max, lo=0.0, hi=179.0, lo_open=True)
    leaves = check_int("max_leaves", max_leaves, 1) if subdivide else 1
    max_seconds = check_real("max_seconds", max_seconds, lo=0.0, hi=math.inf, lo_open=True)

    def ok(ph: float) -> bool:
        return _proven_below(plant, design, uset.with_phase(ph), T, rho, leaves, max_seconds)

    if not ok(0.0):
        return 0.0
    if ok(phase_max):
        return phase_max
    lo, hi = 0.0, phase_max
    while hi - lo > tol_deg:
        mid = 0.5 * (lo + hi)
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return lo


@dataclass(frozen=True, eq=False)
class UncertaintyReport:
    """Worst case found, guaranteed bound and guaranteed phase tolerance of one design.

    Attributes
    ----------
    uncertainty : UncertaintySet
        The set analysed.
    worst : SetWorstCase
        Lower bound, attained by its model.
    bound : GuaranteedBound
        Upper bound.
    phase_tolerance_deg : float or None
        Largest phase bound of the same kind of set (its gain interval kept) proven to
        converge; ``None`` for a norm-bounded set or when not requested.
    notes : tuple of str
        Where the set diverges (the identified controllers as the remedy) or the bounds are
        more than 10 % apart.
    fixed_gain : FixedGainLimit or None
        What holds for every fixed gain (:mod:`hhc.analysis.fixed_gain`): a singular member of
        the set (no integral-action gain can be guaranteed), or the design family searched.
    """

    uncertainty: UncertaintySet
    worst: SetWorstCase
    bound: GuaranteedBound
    phase_tolerance_deg: float | None = None
    notes: tuple[str, ...] = field(default=())
    fixed_gain: FixedGainLimit | None = None

    @property
    def gap(self) -> float:
        """Relative gap ``bound / worst - 1`` (``inf`` without a finite bound)."""
        return self.bound.radius / self.worst.radius - 1.0

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly fields: ``worst_radius_found``, ``guaranteed_radius`` and
        ``guaranteed_phase_tolerance_deg`` first."""
        g = self.bound.radius
        return {
            "worst_radius_found": self.worst.radius,
            "guaranteed_radius": g if math.isfinite(g) else None,
            "guaranteed_phase_tolerance_deg": self.phase_tolerance_deg,
            "gap": self.gap if math.isfinite(self.gap) else None,
            "uncertainty": self.uncertainty.as_dict(),
            "worst": self.worst.as_dict(),
            "bound": self.bound.as_dict(),
            "notes": list(self.notes),
            "fixed_gain": None if self.fixed_gain is None else self.fixed_gain.as_dict(),
        }


#: the design family :func:`_fixed_gain_limit` searches where a design diverges on the set
FAMILY_ALPHAS = (0.1, 0.3, 0.5)
FAMILY_WUS = (0.0, 0.1, 0.3)
FAMILY_SETTLE_REVS = (0,)


def _integral(design: HHCDesign) -> bool:
    """True if the design has integral action (no control weight: ``Ku = 0``)."""
    return bool(np.all(np.asarray(design.wu) == 0.0))


def _relative(design: HHCDesign, T: FloatArray) -> HHCDesign:
    """``design`` with relative weights (``wdu`` divided by ``kappa = trace(T' Wz T) / 2m``
    when it was absolute), so that a grid's ``wu`` means the same on every plant."""
    if design.relative:
        return design
    kappa = float(np.trace(T.T @ _square(design.wz, T.shape[0]) @ T)) / T.shape[1]
    return replace(design, wdu=np.asarray(design.wdu) / kappa, relative=True)


def _near_singular(
    plant: Any,
    design: HHCDesign,
    uset: PerElementUncertainty,
    T0: FloatArray,
    params: FloatArray,
    wc: SetWorstCase,
) -> SetWorstCase:
    """``wc``, or a model of the set near the singular model ``params`` where its radius is
    larger.  Without weights (``wu = wdu = 0``) the gain is the model's inverse, which grows
    without bound towards a singular model: the loop diverges there for every ``alpha``
    (quasi-statically ``det(alpha T_hat^-1 T) -> inf``), but a random search rarely comes
    close.  The segment from the singular model to the nominal one (inside the set, which is
    convex in its parameters) is sampled at geometric distances."""
    if not (_integral(design) and np.all(np.asarray(design.wdu) == 0.0)):
        return wc
    ph, g1, g2 = uset.bounds(T0)
    g_nom = np.clip(1.0, g1, g2).ravel()
    x_nom = np.concatenate([np.zeros(ph.size), g_nom])
    ts = np.geomspace(1e-5, 1e-1, 9)
    X = uset.project(T0, params[None] + ts[:, None] * (x_nom - params)[None])
    r = np.zeros(ts.size)
    for j, model in enumerate(uset.models(T0, X)):
        with contextlib.suppress(InputError):  # a model too close to singular for its gain
            r[j] = sampled_radii(plant, design, model[None])[0]
    i = int(np.argmax(r))
    if r[i] <= wc.radius:
        return wc
    return replace(
        wc,
        radius=float(r[i]),
        model=uset.models(T0, X[i][None])[0],
        params=X[i],
        evaluations=wc.evaluations + ts.size,
    )


def _fixed_gain_limit(
    plant: Any,
    design: HHCDesign,
    uset: UncertaintySet,
    T: ArrayLike | None,
    wc: SetWorstCase,
    n_samples: int = 100,
) -> tuple[FixedGainLimit, SetWorstCase]:
    """What can be said of every fixed gain over the set (:mod:`hhc.analysis.fixed_gain`),
    and the worst case found, raised to a constructed model near a singular model of the set
    where that diverges more.

    For a per-element set around a square T: a singular rotor ``T'`` (``T = c o T'``: no
    integral-action gain can be guaranteed) and a singular model ``T_hat = c o T`` (the
    unweighted designs' gain is unbounded near it).  Where this design diverges, each design
    of the family ``FAMILY_*`` is searched too (worst case, and the certificate where none
    diverges (``n_samples`` samples each, one ascent), and the fastest of those with no
    diverging model found that the certificate proves to converge."""
    T0 = steady_tmatrix(plant) if T is None else _tmatrix(T)
    singular = None
    model_params = None
    if not isinstance(uset, PerElementUncertainty):
        why = f"a {uset.as_dict()['kind']} set around a nonsingular T has no singular member"
    elif T0.shape[0] != T0.shape[1]:
        why = "not attempted for a wide T (its designs carry a control weight)"
    else:
        why = ""
        ph, g1, g2 = uset.bounds(T0)
        singular = singular_member(T0, ph, g1, g2)
        # a singular model c o T = T / d, d = 1 / c in the inverted box
        inv = singular_member(T0, ph, 1.0 / g2, 1.0 / g1)
        if inv is not None:
            k = ph.size
            model_params = np.concatenate([-inv.params[:k], 1.0 / inv.params[k:]])
            model_params = uset.project(T0, model_params[None])[0]

    def worst_of(d: HHCDesign, found: SetWorstCase) -> SetWorstCase:
        if model_params is None:
            return found
        return _near_singular(plant, d, cast(PerElementUncertainty, uset), T0, model_params, found)

    wc = worst_of(design, wc)
    family = None
    if wc.radius >= 1.0:
        designs = [
            replace(_relative(design, T0), alpha=a, wu=w, settle_revs=s).for_model(T0)
            for s in FAMILY_SETTLE_REVS
            for w in FAMILY_WUS
            for a in FAMILY_ALPHAS
        ]

        def worst(d: HHCDesign) -> dict[str, Any]:
            found = worst_case(plant, d, uset, T0, n_samples=n_samples, n_starts=1, iterations=10)
            r = worst_of(d, found)
            return {
                "worst_radius": r.radius,
                "nominal_radius": r.nominal_radius ** (1 / r.period),
                "wu_abs": float(np.max(d.weights(T0).Wu)),  # the [controller] wu [1/deg^2]
            }

        found_rows = family_search(designs, worst).rows
        family = FamilySearch(found_rows)
        # certify the fastest design with no diverging model found, trying them by speed
        order = sorted(
            (i for i, row in enumerate(found_rows) if row["worst_radius"] < 1.0),
            key=lambda i: found_rows[i]["nominal_radius"],
        )
        for i in order:
            row, d = found_rows[i], designs[i]
            if _certificate(plant, d, uset, T0)[0].passes(1.0):
                g = guaranteed_radius(plant, d, uset, T0, lower=row["worst_radius"]).radius
                rows = list(found_rows)
                rows[i] = row | {"guaranteed_radius": g if math.isfinite(g) else None}
                family = FamilySearch(tuple(rows))
                break
    return FixedGainLimit(singular, family, why, model_params is not None), wc


def _bound_notes(
    plant: Any,
    design: HHCDesign,
    uset: UncertaintySet,
    T: ArrayLike | None,
    wc: SetWorstCase,
    bound: GuaranteedBound,
    limit: FixedGainLimit | None = None,
) -> tuple[str, ...]:
    """Where the set diverges or convergence is not proven, each claim worded as strong as it
    was shown (a proof for every integral-action gain, a search over a design family, or this
    design alone), and where and why the bounds are more than 10 % apart (notes of
    :class:`UncertaintyReport`)."""
    notes: list[str] = []
    if limit is not None and limit.singular is not None:
        notes.append(
            limit.notes()[0]
            + (
                ""
                if _integral(design)
                else " (this design has a control weight, wu > 0: the proof does not cover it)"
            )
        )
    unweighted = _integral(design) and bool(np.all(np.asarray(design.wdu) == 0.0))
    if limit is not None and limit.singular_model and unweighted:
        notes.append(
            "the set also holds a singular model: without weights (wu = wdu = 0) the gain is "
            "the model's inverse, unbounded near it, so for every alpha a model of the set "
            "diverges on this rotor (settled loop: det(alpha T_hat^-1 T) grows without bound)"
        )
    if wc.radius >= 1.0:
        # settled (quasi-static) loop u+ = u - alpha (K T + Ku) u: an eigenvalue of K T + Ku
        # with a negative real part diverges for every alpha > 0 and every settle time
        T0 = steady_tmatrix(plant) if T is None else _tmatrix(T)
        K, Ku = model_gains(design, wc.model[None])
        worst_mode = float(np.min(np.linalg.eigvals(K[0] @ T0 + Ku[0]).real))
        any_alpha = (
            f"; with that model an eigenvalue of K T + Ku has real part {worst_mode:.3g} < 0, "
            "so no relaxation alpha or settle time of this weighting converges on it"
            if worst_mode < 0
            else ""
        )
        notes.append(
            f"with this design a model of the set diverges (radius {wc.radius:.4g} at that "
            f"model){any_alpha}"
        )
        remedy = REMEDY
        if limit is not None and limit.family is not None:
            notes.extend(limit.notes()[1 if limit.singular is not None else 0 :])
            if limit.family.guaranteed:
                remedy = "set that design, or use the identified controllers (hhc-rls, hhc-kalman)"
        notes[-1] += f"; {remedy}"
        return tuple(notes)
    if notes:
        notes[-1] += f"; {REMEDY}"
    g = bound.radius
    if g >= 1.0:
        notes.append(
            f"convergence is not guaranteed over the set (guaranteed radius "
            f"{'inf' if not math.isfinite(g) else format(g, '.4g')}, worst found "
            f"{wc.radius:.4g}): this design may diverge on a model of the set; {REMEDY}"
        )
    if not math.isfinite(g) or g > 1.1 * wc.radius:
        cert, _, _ = _certificate(plant, design, uset, T)
        if cert.infinity_gain >= 1.0:
            why = (
                f"the certificate's direct term has scaled gain {cert.infinity_gain:.3g} >= 1: "
                "the complex discs that enclose each element's phase x gain set (gains "
                "c0 +- r, wider than the interval) hold a model whose update is singular, "
                "so no radius is certified"
            )
        else:
            why = (
                "the certificate relaxes each element's phase x gain set to an enclosing disc "
                "(and a repeated or conjugate error to independent scalars) with frequency-"
                "wise D-scales; the worst case found is a lower bound from sampling and ascent"
            )
        gap = "no finite bound" if not math.isfinite(g) else f"bounds {g / wc.radius - 1:.0%} apart"
        if bound.outcome == "budget":
            why += (
                f"; subdivided into {bound.leaves} boxes of phase x gain without deciding (where "
                "every element's error matters alike, each element's range must be cut: of the "
                "order of 2^elements boxes)"
            )
        elif bound.outcome == "single":
            why += "; subdividing the set (hhc margins --subdivide) may decide it"
        notes.append(f"{gap} (worst found {wc.radius:.4g}): {why}")
    elif bound.leaves > 1:
        notes.append(
            f"guaranteed radius {g:.4g} from {bound.leaves} boxes of the set (one certificate's "
            "enclosing discs were too wide to decide it)"
        )
    return tuple(notes)


def analyze_uncertainty(
    plant: Any,
    design: HHCDesign,
    uncertainty: UncertaintySet,
    T: ArrayLike | None = None,
    *,
    phase_tolerance: bool = True,
    n_samples: int = 200,
    seed: int = 0,
    subdivide: bool = False,
    max_leaves: int = 64,
) -> UncertaintyReport:
    """:func:`worst_case`, :func:`guaranteed_radius` and (for a per-element or uniform set)
    :func:`guaranteed_phase_tolerance` of one design.

    Where the bound's subdivision finds a model with a larger radius than the search of
    :func:`worst_case`, that model is the report's worst case.

    Parameters
    ----------
    plant : DiscretePlant (or any plant with lifted maps)
    design : HHCDesign
    uncertainty : UncertaintySet
    T : array_like, shape (2p, 2m), optional
        Nominal model (default the plant's steady T-matrix).
    phase_tolerance : bool
        Also bisect the guaranteed phase tolerance.
    n_samples : int
        Samples of the worst-case search.
    seed : int
        Seed of the samples.
    subdivide : bool
        Subdivide the set where one certificate leaves the bound open or loose
        (:func:`guaranteed_radius`, :func:`guaranteed_phase_tolerance`; opt-in, it costs up
        to a minute per design).
    max_leaves : int
        Budget of boxes of the bound's subdivision, >= 1.

    Returns
    -------
    UncertaintyReport
    """
    wc = worst_case(plant, design, uncertainty, T, n_samples=n_samples, seed=seed)
    limit, wc = _fixed_gain_limit(plant, design, uncertainty, T, wc, min(n_samples, 100))
    bound = guaranteed_radius(
        plant,
        design,
        uncertainty,
        T,
        lower=wc.radius,
        lower_params=wc.params,
        subdivide=subdivide,
        max_leaves=max_leaves,
    )
    if bound.lower_params is not None and bound.lower > wc.radius:
        T0 = steady_tmatrix(plant) if T is None else _tmatrix(T)
        model = uncertainty.models(T0, bound.lower_params[None])[0]
        wc = replace(wc, radius=bound.lower, model=model, params=bound.lower_params)
    notes = list(_bound_notes(plant, design, uncertainty, T, wc, bound, limit))
    tol = None
    if phase_tolerance and isinstance(uncertainty, PerElementUncertainty | UniformUncertainty):
        tol = guaranteed_phase_tolerance(plant, design, uncertainty, T, subdivide=subdivide)
    return UncertaintyReport(uncertainty, wc, bound, tol, tuple(notes), limit)


# ----------------------------------------------------------------------------------------------
# robust design against a declared set
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class SetDesign:
    """The design of :func:`design_for_set` and what it guarantees.

    Attributes
    ----------
    design : HHCDesign
        The best design (relative weights; :meth:`HHCDesign.for_model` adds the automatic
        weight of a wide T).
    phase_tolerance_deg : float
        Its guaranteed per-element (or uniform) phase tolerance at the set's gain interval,
        the smallest over the plants [deg].
    radius_per_rev : float
        Its nominal (exact-model) loop radius per revolution, the largest over the plants.
    default_phase_tolerance_deg, default_radius_per_rev : float
        The same for the toolbox defaults (``HHCDesign()``).
    candidates : tuple of dict
        Every design tried: ``alpha``, ``wu``, ``settle_revs``, ``radius_per_rev``,
        ``phase_tolerance_deg`` (``None`` when too slow) and ``all_plants`` (``False``: the
        scoring stopped at a plant where it fell below the best, so it is at most that).
    """

    design: HHCDesign
    phase_tolerance_deg: float
    radius_per_rev: float
    default_phase_tolerance_deg: float
    default_radius_per_rev: float
    candidates: tuple[dict[str, Any], ...]

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly fields."""
        return {
            "design": self.design.as_dict(),
            "phase_tolerance_deg": self.phase_tolerance_deg,
            "radius_per_rev": self.radius_per_rev,
            "default_phase_tolerance_deg": self.default_phase_tolerance_deg,
            "default_radius_per_rev": self.default_radius_per_rev,
            "candidates": list(self.candidates),
        }


def design_for_set(
    plants: Any,
    uncertainty: UncertaintySet | None = None,
    *,
    max_radius_per_rev: float = 0.7,
    alphas: tuple[float, ...] = (0.3, 0.4, 0.5, 0.6, 0.7),
    wus: tuple[float, ...] = (0.0, 1e-3, 1e-2),
    settle_revs: tuple[int, ...] = (0,),
    tol_deg: float = 0.5,
) -> SetDesign:
    """Choose ``alpha``, the relative control weight ``wu`` and the settle time that maximise
    the guaranteed phase tolerance over a declared set, at a stated convergence speed.

    Every combination of the grids whose nominal loop radius per revolution is at most
    ``max_radius_per_rev`` on every plant is scored by :func:`guaranteed_phase_tolerance`
    (the certificate at radius 1, the set's gain interval kept), the smallest over the plants;
    the largest score wins, ties going to the faster nominal loop.  A plant is skipped once a
    candidate's score on it falls below the best so far (it cannot win).  The phase tolerance
    is a guaranteed one (a certificate), so the winner is proven to converge for every model of
    the set with a phase bound up to it.

    Parameters
    ----------
    plants : plant or sequence of plants
        DiscretePlant(s) (or any plant with lifted maps); the design must hold on all.
    uncertainty : PerElementUncertainty or UniformUncertainty, optional
        Its kind and gain interval (default per-element, 0.9-1.1).
    max_radius_per_rev : float
        Convergence speed: largest nominal radius per revolution, in (0, 1).
    alphas : tuple of float
        Relaxation factors tried, each in (0, 1].
    wus : tuple of float
        Relative control weights tried (multiples of ``trace(T' Wz T) / 2m``), each >= 0.
    settle_revs : tuple of int
        Settle times tried [rev], each >= 0 (one update per settle + 1 revolutions).
    tol_deg : float
        Bisection tolerance of the phase tolerance [deg], > 0.

    Returns
    -------
    SetDesign

    Raises
    ------
    InputError
        If an argument is out of range or no candidate is fast enough.
    """
    plist = list(plants) if isinstance(plants, list | tuple) else [plants]
    if not plist:
        raise InputError("plants must hold at least one plant")
    uset = _phase_set(uncertainty, "guarantee")
    speed = check_real("max_radius_per_rev", max_radius_per_rev, lo=0.0, hi=1.0, lo_open=True)
    tol_deg = check_real("tol_deg", tol_deg, lo=0.0, hi=45.0, lo_open=True)
    if not (alphas and wus and settle_revs):
        raise InputError("alphas, wus and settle_revs must each hold at least one value")
    Ts = [steady_tmatrix(p) for p in plist]

    def score(base: HHCDesign, best: float, fast_only: bool = True) -> tuple[float, Any, bool]:
        """Nominal radius per revolution, guaranteed tolerance (``None``: too slow) and
        whether every plant was scored (not when one already fell below ``best``)."""
        per_rev = 0.0
        designs = [base.for_model(T) for T in Ts]
        for p, d, T in zip(plist, designs, Ts, strict=True):
            lp = _lift(p, d)
            per_rev = max(per_rev, float(_radii(lp, d, T[None])[0]) ** (1.0 / lp.period))
        if fast_only and per_rev > speed:
            return per_rev, None, True
        tol = math.inf
        for k, (p, d, T) in enumerate(zip(plist, designs, Ts, strict=True)):
            tol = min(tol, guaranteed_phase_tolerance(p, d, uset, T, tol_deg=tol_deg))
            if tol < best:
                return per_rev, tol, k == len(plist) - 1
        return per_rev, tol, True

    default_rate, default_tol, _ = score(HHCDesign(), -1.0, fast_only=False)
    rows: list[dict[str, Any]] = []
    best: tuple[float, float, HHCDesign] | None = None
    for s in settle_revs:
        for w in wus:
            for a in alphas:
                d = HHCDesign(alpha=a, settle_revs=s, wu=w)
                rate, tol, complete = score(d, -1.0 if best is None else best[0])
                rows.append(
                    {
                        "alpha": d.alpha,
                        "wu": float(w),
                        "settle_revs": d.settle_revs,
                        "radius_per_rev": rate,
                        "phase_tolerance_deg": tol,
                        "all_plants": complete,  # False: at most this (below the best)
                    }
                )
                if tol is not None and (best is None or (tol, -rate) > (best[0], -best[1])):
                    best = (tol, rate, d)
    if best is None:
        raise InputError(
            f"no design of the grid converges as fast as max_radius_per_rev = {speed:g} on "
            "every plant; allow a slower loop"
        )
    return SetDesign(
        design=best[2],
        phase_tolerance_deg=best[0],
        radius_per_rev=best[1],
        default_phase_tolerance_deg=default_tol,
        default_radius_per_rev=default_rate,
        candidates=tuple(rows),
    )


#: the grid :func:`fastest_guaranteed_design` (and ``[controller] design = "robust"``) tries
ROBUST_ALPHAS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
ROBUST_WUS = (0.0, 0.01, 0.1, 0.3, 1.0)
ROBUST_SETTLE_REVS = (0, 1)
#: the set ``[controller] design = "robust"`` designs against where a run declares none
#: (``[controller.uncertainty]`` keys): every element's phase within +-20 deg, gain 0.9-1.1
ROBUST_SET: dict[str, Any] = {"kind": "per-element", "phase_deg": 20.0, "gain": (0.9, 1.1)}


@dataclass(frozen=True, eq=False)
class GuaranteedDesign:
    """The fastest design of a grid proven to converge over a declared set
    (:func:`fastest_guaranteed_design`).

    Attributes
    ----------
    design : HHCDesign or None
        The winner (relative weights), ``None`` if no design of the grid is proven.
    radius_per_rev : float or None
        Its nominal (exact-model) loop radius per revolution, the largest over the plants.
    guaranteed_radius : float or None
        Its guaranteed loop radius per update over the set, the largest over the plants.
    tried : int
        Designs whose certificate was evaluated (fastest first, up to the winner).
    """

    design: HHCDesign | None
    radius_per_rev: float | None
    guaranteed_radius: float | None
    tried: int

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly fields."""
        return {
            "design": None if self.design is None else self.design.as_dict(),
            "radius_per_rev": self.radius_per_rev,
            "guaranteed_radius": self.guaranteed_radius,
            "tried": self.tried,
        }


def fastest_guaranteed_design(
    plants: Any,
    uncertainty: UncertaintySet,
    *,
    base: HHCDesign | None = None,
    alphas: tuple[float, ...] = ROBUST_ALPHAS,
    wus: tuple[float, ...] = ROBUST_WUS,
    settle_revs: tuple[int, ...] = ROBUST_SETTLE_REVS,
) -> GuaranteedDesign:
    """The fastest design of the grid ``alpha x wu x settle`` (relative ``wu``) at the smallest
    control weight whose certificate proves convergence over the declared set itself on every
    plant.

    Where :func:`design_for_set` maximises the phase tolerance at a stated speed, this answers
    the question a run with a declared set asks: at the set declared, which design is
    guaranteed to converge, leaves the least vibration and converges fastest?  A control weight
    buys robustness (it bounds the gain of every model of the set: where a model near a
    singular one makes an unweighted gain unbounded, only a weighted one can be certified)
    with vibration: the loop converges to the weighted optimum, which leaves a part of the
    disturbance (``T (T' Wz T + Wu)^-1 T' Wz``, larger for larger ``wu``); the nominal speed
    does not see the weight (quasi-statically ``K T + Ku = I`` for a square T).  So candidates
    are sorted by their relative ``wu``, then by their nominal radius per revolution (largest
    over the plants), and certified in that order; the first whose certificate passes on the
    unit circle and whose guaranteed radius, bisected between the nominal radius and 1, is
    below 1 wins.

    Parameters
    ----------
    plants : plant or sequence of plants
        DiscretePlant(s) (or any plant with lifted maps).
    uncertainty : UncertaintySet
        The declared set (around each plant's steady T-matrix).
    base : HHCDesign, optional
        Design whose other fields (``wz``, ``wdu``, ``update_every``, ``average``) are kept
        (default :class:`HHCDesign`'s).
    alphas, wus, settle_revs : tuple
        The grid (``alpha`` in (0, 1], relative ``wu`` >= 0, settle >= 0 rev).

    Returns
    -------
    GuaranteedDesign
    """
    plist = list(plants) if isinstance(plants, list | tuple) else [plants]
    if not plist:
        raise InputError("plants must hold at least one plant")
    _check_set(uncertainty)
    if not (alphas and wus and settle_revs):
        raise InputError("alphas, wus and settle_revs must each hold at least one value")
    b = HHCDesign() if base is None else base
    _check_design(b)
    Ts = [steady_tmatrix(p) for p in plist]
    b = _relative(b, Ts[0])
    cands = []
    for s in settle_revs:
        for w in wus:
            for a in alphas:
                d = replace(b, alpha=a, wu=w, settle_revs=s)
                per_rev, nominal = 0.0, []
                for p, T in zip(plist, Ts, strict=True):
                    dm = d.for_model(T)
                    lp = _lift(p, dm)
                    nominal.append(float(_radii(lp, dm, T[None])[0]))
                    per_rev = max(per_rev, nominal[-1] ** (1 / lp.period))
                cands.append((per_rev, float(np.max(d.wu)), d, nominal))
    # the smallest control weight first (its optimum leaves the least vibration; the nominal
    # speed does not see the weight: quasi-statically K T + Ku = I for a square T), then the
    # fastest
    cands.sort(key=lambda c: (c[1], c[0]))
    for k, (per_rev, _, d, nominal) in enumerate(cands):
        if per_rev >= 1.0:
            break
        certs = [
            _certificate(p, d.for_model(T), uncertainty, T)[0]
            for p, T in zip(plist, Ts, strict=True)
        ]
        if all(cert.passes(1.0) for cert in certs):
            g = max(_bracket(cert, lo, 1.0) for cert, lo in zip(certs, nominal, strict=True))
            if g < 1.0:  # the bracket's upper end, proven below 1 (not only the unit circle)
                return GuaranteedDesign(d, per_rev, g, k + 1)
    return GuaranteedDesign(None, None, None, len(cands))


def _bracket(cert: _Certificate, lo: float, hi: float, rtol: float = 2e-2) -> float:
    """The smallest radius (to ``rtol``) in ``(lo, hi]`` that ``cert`` passes, bisected from a
    circle ``hi`` it passes and a radius ``lo`` attained (the nominal model's): every pass
    proves every model's radius below that circle.  (:func:`guaranteed_radius` brackets from
    the attained radius upwards, through ``rho_max``; where the certificate needs more arcs
    there than its budget allows, it gives up with ``inf`` although the unit circle passes.)"""
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if cert.passes(mid):
            hi = mid
        else:
            lo = mid
    return hi
