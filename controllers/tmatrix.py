"""Classical T-matrix higher-harmonic control (HHC).

The rotor is represented by its quasi-static N/rev harmonic response ``z = z0 + T u`` (see
``docs/conventions.md``: ``z = [CT_Nc, CT_Ns, CM_Nc, CM_Ns, CL_Nc, CL_Ns]`` (2p,), ``u`` the
interleaved cos/sin harmonics of the chosen inputs in degrees (2m,), ``T`` real (2p x 2m)).

At every update the controller minimises the local quadratic cost

    J(du) = z' Wz z + u' Wu u + du' Wdu du,   z = z_meas + T du,   u = u_curr + du,

whose minimiser is (Johnson 1982; Patt et al. 2005)

    du* = -(T' Wz T + Wu + Wdu)^-1 (T' Wz z_meas + Wu u_curr) = -(K z_meas + Ku u_curr),

and applies the relaxed update ``u_{k+1} = u_k + alpha du*``. On a plant with true matrix
``T_true`` and a controller model ``T_hat`` this is the affine iteration
``u_{k+1} = Phi u_k - alpha K z0`` with ``Phi = I - alpha (K T_true + Ku)``; it converges iff the
spectral radius of ``Phi`` is below one.

Sign convention: the gains returned by :func:`optimal_gain` are those *without* the minus sign,
``du* = -(K z_meas + Ku u_curr)``.

Phase errors: :func:`rotate_phase` multiplies every 2x2 harmonic block of ``T`` by the rotation
that corresponds to multiplying the complex frequency response by ``exp(j phi)``. With
``Wu = Wdu = 0``, any ``Wz`` and any full-column-rank ``T``, the rotated model gives
``K T = R(-phi)`` exactly, so ``rho = |1 - alpha exp(j phi)|`` and the loop converges iff
``cos(phi) > alpha / 2`` (``|phi| < 60 deg`` for ``alpha = 1``).

References
----------
Johnson, W., "Self-Tuning Regulators for Multicyclic Control of Helicopter Vibration",
NASA TP-1996, 1982.
Patt, D., Liu, L., Chandrasekar, J., Bernstein, D. S., Friedmann, P. P., "Higher-Harmonic-Control
Algorithm for Helicopter Vibration Reduction Revisited", J. Guidance, Control, and Dynamics
28(5), 2005.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike

from hhc import defaults
from hhc._validation import FloatArray, check_int, check_real, check_weight
from hhc.errors import InputError

from .base import Allocator, HarmonicController, Identifier
from .identification import ProbingSignal

__all__ = [
    "HHCDesign",
    "HHCWeights",
    "TMatrixController",
    "automatic_wu",
    "fixed_point",
    "hessian",
    "local_cost",
    "max_phase_error_deg",
    "optimal_gain",
    "optimal_increment",
    "phase_margins_deg",
    "rotate_phase",
    "spectral_radius_vs_phase",
    "update_map",
]

#: the design defaults (:data:`hhc.defaults.HHC_DESIGN`), one value each
_DEFAULT = defaults.HHC_DESIGN

#: relative tolerance of the Hessian's positive-definiteness test
_EIG_RTOL = 1e-12


# ----------------------------------------------------------------------------------------------
# validation helpers
# ----------------------------------------------------------------------------------------------
def _as_T(T: ArrayLike, name: str = "T") -> FloatArray:
    """Validate a real (2p, 2m) T-matrix with even, non-zero dimensions and finite entries."""
    if np.iscomplexobj(T):
        raise InputError(
            f"{name} must be real (2p, 2m); got a complex array (use t_matrix_from_complex)"
        )
    try:
        arr = np.array(T, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a real 2-D array of shape (2p, 2m)") from exc
    if arr.ndim != 2 or arr.shape[0] == 0 or arr.shape[1] == 0:
        raise InputError(f"{name} must be a 2-D array of shape (2p, 2m); got shape {arr.shape}")
    if arr.shape[0] % 2 or arr.shape[1] % 2:
        raise InputError(
            f"{name} must have even dimensions (2p, 2m) (cos/sin pairs); got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        bad = [tuple(int(i) for i in ij) for ij in np.argwhere(~np.isfinite(arr))[:3]]
        raise InputError(f"{name} must be finite; got NaN or inf at entries {bad}")
    big = float(np.abs(arr).max())
    if big > _T_MAX:  # T' T would overflow in the design's Hessian and eigenvalues
        raise InputError(
            f"{name} entries must be at most {_T_MAX:g} in magnitude (g per degree: a rotor's "
            f"are of order 1e-3 to 1); got {big:g}"
        )
    return arr


#: the largest T-matrix entry accepted: products T' Wz T stay finite (1e100^2 << 1.8e308)
_T_MAX = 1e100


def _as_vector(name: str, value: ArrayLike, n: int) -> FloatArray:
    if np.iscomplexobj(value):
        raise InputError(f"{name} must be a real vector of shape ({n},); got complex")
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a real vector of shape ({n},)") from exc
    if arr.shape != (n,):
        raise InputError(f"{name} must have shape ({n},); got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite; got NaN or inf")
    return arr


def _check_alpha(alpha: object) -> float:
    return check_real("alpha", alpha, lo=0.0, hi=1.0, lo_open=True)


def _check_bool(name: str, value: object) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise InputError(f"{name} must be True or False; got {value!r}")
    return bool(value)


def _as_pair(T_true: ArrayLike, T_hat: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Plant and controller T-matrices of the same shape."""
    Tt, Th = _as_T(T_true, "T_true"), _as_T(T_hat, "T_hat")
    if Tt.shape != Th.shape:
        raise InputError(f"T_hat must have the shape of T_true {Tt.shape}; got shape {Th.shape}")
    return Tt, Th


def _check_weights(weights: object) -> HHCWeights:
    if weights is None:
        return HHCWeights()
    if not isinstance(weights, HHCWeights):
        raise InputError(f"weights must be an HHCWeights instance; got {type(weights)!r}")
    return weights


def _spectral_radius(A: FloatArray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(A))))


# ----------------------------------------------------------------------------------------------
# weights
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class HHCWeights:
    """Weights of the HHC cost ``J = z' Wz z + u' Wu u + du' Wdu du``.

    Each weight may be a scalar (times identity), a 1-D diagonal or a full symmetric matrix; the
    size is fixed only when combined with a T-matrix (:meth:`matrices`, :meth:`hessian`). After
    construction the fields hold read-only arrays (0-d for scalars, 2-D otherwise).

    Parameters
    ----------
    Wz : float or array_like
        Output weight (2p x 2p), symmetric positive definite.
    Wu : float or array_like
        Control-amplitude weight (2m x 2m), symmetric positive semidefinite.
    Wdu : float or array_like
        Control-rate weight (2m x 2m), symmetric positive semidefinite.

    Raises
    ------
    InputError
        If a weight is not symmetric, not (semi)definite, non-finite or badly shaped.

    Notes
    -----
    The Hessian ``T' Wz T + Wu + Wdu`` must also be positive definite; this is checked by
    :meth:`hessian` (and hence by every function that combines the weights with a T-matrix).
    """

    Wz: ArrayLike = 1.0
    Wu: ArrayLike = 0.0
    Wdu: ArrayLike = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "Wz", check_weight("Wz", self.Wz, definite=True))
        object.__setattr__(self, "Wu", check_weight("Wu", self.Wu, definite=False))
        object.__setattr__(self, "Wdu", check_weight("Wdu", self.Wdu, definite=False))

    @staticmethod
    def _expand(name: str, W: FloatArray, n: int, label: str) -> FloatArray:
        if W.ndim == 0:
            return float(W) * np.eye(n)
        if W.shape != (n, n):
            raise InputError(
                f"{name} must be ({label} x {label}) = ({n}, {n}) to match T; got shape {W.shape}"
            )
        return np.array(W)

    def matrices(self, n_outputs: int, n_inputs: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Return full ``(Wz, Wu, Wdu)`` for ``n_outputs = 2p`` and ``n_inputs = 2m``.

        Parameters
        ----------
        n_outputs, n_inputs : int
            Lengths of z and u.

        Returns
        -------
        tuple of numpy.ndarray
            ``Wz`` (n_outputs, n_outputs), ``Wu`` and ``Wdu`` (n_inputs, n_inputs), writable copies.
        """
        n_outputs = check_int("n_outputs", n_outputs, 1)
        n_inputs = check_int("n_inputs", n_inputs, 1)
        return (
            self._expand("Wz", self.Wz, n_outputs, "2p"),  # type: ignore[arg-type]
            self._expand("Wu", self.Wu, n_inputs, "2m"),  # type: ignore[arg-type]
            self._expand("Wdu", self.Wdu, n_inputs, "2m"),  # type: ignore[arg-type]
        )

    def hessian(self, T: ArrayLike) -> FloatArray:
        """Return ``T' Wz T + Wu + Wdu`` after checking that it is positive definite.

        Parameters
        ----------
        T : array_like, shape (2p, 2m)
            T-matrix.

        Returns
        -------
        numpy.ndarray
            Symmetric positive definite Hessian (2m, 2m).

        Raises
        ------
        InputError
            If T is invalid, the weight sizes do not match, or the Hessian is not positive
            definite (T column-rank deficient and ``Wu + Wdu`` singular on its null space).
        """
        T = _as_T(T)
        Wz, Wu, Wdu = self.matrices(*T.shape)
        H = T.T @ Wz @ T + Wu + Wdu
        H = 0.5 * (H + H.T)
        eig = np.linalg.eigvalsh(H)
        if not (eig[0] > _EIG_RTOL * float(np.max(np.abs(eig))) and eig[0] > 0.0):
            raise InputError(
                "Hessian T'WzT + Wu + Wdu must be positive definite (T full column rank or "
                f"Wu + Wdu > 0 on its null space); smallest eigenvalue {float(eig[0]):.6g}"
            )
        return H


def hessian(T: ArrayLike, weights: HHCWeights | None = None) -> FloatArray:
    """Return the validated Hessian ``T' Wz T + Wu + Wdu`` (see :meth:`HHCWeights.hessian`).

    Parameters
    ----------
    T : array_like, shape (2p, 2m)
        T-matrix.
    weights : HHCWeights, optional
        Cost weights; ``HHCWeights()`` (``Wz = I``, ``Wu = Wdu = 0``) if omitted.

    Returns
    -------
    numpy.ndarray, shape (2m, 2m)
        Symmetric positive definite Hessian.

    Raises
    ------
    InputError
        If T or the weights are invalid or the Hessian is not positive definite.
    """
    return _check_weights(weights).hessian(T)


# ----------------------------------------------------------------------------------------------
# algebra
# ----------------------------------------------------------------------------------------------
def rotate_phase(T: ArrayLike, phi_deg: float) -> FloatArray:
    """Rotate every 2x2 harmonic block of T by ``phi_deg`` (complex G times ``exp(j phi)``).

    Each block ``B_ij`` becomes ``B_ij @ [[cos phi, sin phi], [-sin phi, cos phi]]``, i.e.
    ``T @ kron(I_m, R(phi))``. For blocks with the complex structure of conventions.md this is
    exactly ``G_ij exp(j phi)``; for general real blocks it is a phase shift of the inputs.

    Parameters
    ----------
    T : array_like, shape (2p, 2m)
        T-matrix.
    phi_deg : float
        Rotation angle in degrees.

    Returns
    -------
    numpy.ndarray
        Rotated T-matrix.
    """
    T = _as_T(T)
    phi = math.radians(float(phi_deg))
    c, s = math.cos(phi), math.sin(phi)
    R = np.kron(np.eye(T.shape[1] // 2), np.array([[c, s], [-s, c]]))
    return T @ R


def optimal_gain(T: ArrayLike, weights: HHCWeights | None = None) -> tuple[FloatArray, FloatArray]:
    """HHC gains ``K = H^-1 T' Wz`` and ``Ku = H^-1 Wu`` with ``H = T' Wz T + Wu + Wdu``.

    Parameters
    ----------
    T : array_like, shape (2p, 2m)
        (Model) T-matrix.
    weights : HHCWeights, optional
        Cost weights; ``HHCWeights()`` (``Wz = I``, ``Wu = Wdu = 0``) if omitted.

    Returns
    -------
    K : numpy.ndarray, shape (2m, 2p)
    Ku : numpy.ndarray, shape (2m, 2m)
        Such that the optimal increment is ``du* = -(K z_meas + Ku u_curr)``.
    """
    weights = _check_weights(weights)
    T = _as_T(T)
    H = weights.hessian(T)
    Wz, Wu, _ = weights.matrices(*T.shape)
    chol = sla.cho_factor(H)
    K = sla.cho_solve(chol, T.T @ Wz)
    Ku = sla.cho_solve(chol, Wu)
    return K, Ku


def optimal_increment(
    T: ArrayLike, weights: HHCWeights | None, z_meas: ArrayLike, u_curr: ArrayLike
) -> FloatArray:
    """Minimiser ``du*`` of the local HHC cost.

    ``J(du) = z' Wz z + u' Wu u + du' Wdu du`` with ``z = z_meas + T du``, ``u = u_curr + du``.

    Parameters
    ----------
    T : array_like, shape (2p, 2m)
        (Model) T-matrix.
    weights : HHCWeights or None
        Cost weights (None: ``HHCWeights()``).
    z_meas : array_like, shape (2p,)
        Measured harmonic vector at the current command.
    u_curr : array_like, shape (2m,)
        Current command (degrees).

    Returns
    -------
    numpy.ndarray, shape (2m,)
        ``du* = -(T' Wz T + Wu + Wdu)^-1 (T' Wz z_meas + Wu u_curr)``.
    """
    T = _as_T(T)
    z = _as_vector("z_meas", z_meas, T.shape[0])
    u = _as_vector("u_curr", u_curr, T.shape[1])
    K, Ku = optimal_gain(T, weights)
    return -(K @ z + Ku @ u)


def local_cost(
    T: ArrayLike,
    weights: HHCWeights | None,
    z_meas: ArrayLike,
    u_curr: ArrayLike,
    du: ArrayLike,
) -> float:
    """Evaluate ``J(du)`` of the local model (see :func:`optimal_increment`).

    ``J(du) = z' Wz z + u' Wu u + du' Wdu du`` with ``z = z_meas + T du``, ``u = u_curr + du``.

    Parameters
    ----------
    T : array_like, shape (2p, 2m)
        (Model) T-matrix.
    weights : HHCWeights or None
        Cost weights (None: ``HHCWeights()``).
    z_meas : array_like, shape (2p,)
        Measured harmonic vector at the current command.
    u_curr : array_like, shape (2m,)
        Current command (degrees).
    du : array_like, shape (2m,)
        Increment (degrees).

    Returns
    -------
    float
    """
    weights = _check_weights(weights)
    T = _as_T(T)
    z_m = _as_vector("z_meas", z_meas, T.shape[0])
    u_c = _as_vector("u_curr", u_curr, T.shape[1])
    d = _as_vector("du", du, T.shape[1])
    Wz, Wu, Wdu = weights.matrices(*T.shape)
    z = z_m + T @ d
    u = u_c + d
    return float(z @ Wz @ z + u @ Wu @ u + d @ Wdu @ d)


def update_map(
    T_true: ArrayLike,
    T_hat: ArrayLike,
    weights: HHCWeights | None = None,
    alpha: float = _DEFAULT["alpha"],
) -> tuple[FloatArray, float]:
    """Linear part of the closed-loop HHC iteration on the quasi-static plant.

    With ``z_k = z0 + T_true u_k`` and ``u_{k+1} = u_k + alpha du*(T_hat)``:
    ``u_{k+1} = Phi u_k - alpha K z0`` with ``Phi = I - alpha (K T_true + Ku)``.

    Parameters
    ----------
    T_true : array_like, shape (2p, 2m)
        Plant T-matrix.
    T_hat : array_like, shape (2p, 2m)
        Controller model used for the gain.
    weights : HHCWeights, optional
        Cost weights.
    alpha : float
        Relaxation factor in (0, 1].

    Returns
    -------
    Phi : numpy.ndarray, shape (2m, 2m)
        Iteration matrix.
    rho : float
        Its spectral radius; the iteration converges iff ``rho < 1`` and the error
        ``||u_k - u_inf||`` asymptotically contracts by ``rho`` per update.
    """
    alpha = _check_alpha(alpha)
    Tt, Th = _as_pair(T_true, T_hat)
    K, Ku = optimal_gain(Th, weights)
    Phi = np.eye(Tt.shape[1]) - alpha * (K @ Tt + Ku)
    return Phi, _spectral_radius(Phi)


def fixed_point(
    T_true: ArrayLike,
    T_hat: ArrayLike,
    weights: HHCWeights | None,
    z0: ArrayLike,
) -> FloatArray:
    """Converged command ``u_inf`` of the HHC iteration (independent of alpha).

    Solves ``(K T_true + Ku) u = -K z0``. With ``T_hat = T_true`` this is the minimiser of
    ``z' Wz z + u' Wu u``; with a model error and ``Wu != 0`` it is biased.

    Parameters
    ----------
    T_true, T_hat : array_like, shape (2p, 2m)
        Plant and controller T-matrices.
    weights : HHCWeights or None
        Cost weights.
    z0 : array_like, shape (2p,)
        Uncontrolled harmonic response.

    Returns
    -------
    numpy.ndarray, shape (2m,)
    """
    Tt, Th = _as_pair(T_true, T_hat)
    z = _as_vector("z0", z0, Tt.shape[0])
    K, Ku = optimal_gain(Th, weights)
    A = K @ Tt + Ku
    try:
        return np.asarray(np.linalg.solve(A, -K @ z), dtype=np.float64)
    except np.linalg.LinAlgError as exc:
        raise InputError(
            "T_hat/T_true give no unique fixed point: K T_true + Ku is singular"
        ) from exc


def spectral_radius_vs_phase(
    T_true: ArrayLike,
    weights: HHCWeights | None,
    alpha: float,
    phi_deg: ArrayLike,
    T_hat: ArrayLike | None = None,
) -> FloatArray:
    """Spectral radius of the update map for ``rotate_phase(T_hat, phi)``, vectorised over phi.

    Parameters
    ----------
    T_true : array_like, shape (2p, 2m)
        Plant T-matrix.
    weights : HHCWeights or None
        Cost weights.
    alpha : float
        Relaxation factor in (0, 1].
    phi_deg : array_like
        Phase rotation(s) of the model in degrees.
    T_hat : array_like, optional
        Unrotated controller model (default ``T_true``).

    Returns
    -------
    numpy.ndarray
        ``rho(phi)``, same shape as ``phi_deg``.
    """
    Th = _as_T(T_true if T_hat is None else T_hat, "T_hat")
    phis = np.asarray(phi_deg, dtype=float)
    out = np.array(
        [update_map(T_true, rotate_phase(Th, float(p)), weights, alpha)[1] for p in phis.ravel()]
    )
    return out.reshape(phis.shape)


def phase_margins_deg(
    T_true: ArrayLike,
    weights: HHCWeights | None = None,
    alpha: float = _DEFAULT["alpha"],
    T_hat: ArrayLike | None = None,
    *,
    resolution_deg: float = 0.5,
    tol_deg: float = 1e-9,
) -> tuple[float, float]:
    """Phase-error margins of the HHC loop in the negative and positive direction.

    For each direction ``s = -1, +1`` returns the largest ``phi >= 0`` such that
    ``rho(s phi') < 1`` for all ``0 <= phi' < phi`` (model ``rotate_phase(T_hat, s phi')``).
    The first crossing is located by a scan with step ``resolution_deg`` and refined by
    bisection to ``tol_deg``.

    Parameters
    ----------
    T_true : array_like, shape (2p, 2m)
        Plant T-matrix.
    weights : HHCWeights, optional
        Cost weights.
    alpha : float
        Relaxation factor in (0, 1].
    T_hat : array_like, optional
        Unrotated controller model (default ``T_true``).
    resolution_deg : float
        Scan step in degrees, in (0, 180].
    tol_deg : float
        Bisection tolerance in degrees, > 0.

    Returns
    -------
    (float, float)
        Margins (magnitudes, degrees) for negative and positive rotations; 0 if the unrotated
        loop is already unstable, 180 if it stays stable for every rotation.
    """
    alpha = _check_alpha(alpha)
    weights = _check_weights(weights)
    Tt = _as_T(T_true, "T_true")
    Th = Tt if T_hat is None else _as_T(T_hat, "T_hat")
    res = check_real("resolution_deg", resolution_deg, lo=0.0, hi=180.0, lo_open=True)
    tol = check_real("tol_deg", tol_deg, lo=0.0, lo_open=True)

    def rho(phi: float) -> float:
        return update_map(Tt, rotate_phase(Th, phi), weights, alpha)[1]

    if rho(0.0) >= 1.0:
        return 0.0, 0.0
    grid = np.append(np.arange(res, 180.0, res), 180.0)
    margins = []
    for sign in (-1.0, 1.0):
        lo, hi = 0.0, None
        for phi in grid:
            if rho(sign * phi) >= 1.0:
                hi = float(phi)
                break
            lo = float(phi)
        if hi is None:
            margins.append(180.0)
            continue
        while hi - lo > tol:
            mid = 0.5 * (lo + hi)
            if rho(sign * mid) < 1.0:
                lo = mid
            else:
                hi = mid
        margins.append(0.5 * (lo + hi))
    return margins[0], margins[1]


def max_phase_error_deg(
    T_true: ArrayLike,
    weights: HHCWeights | None = None,
    alpha: float = _DEFAULT["alpha"],
    T_hat: ArrayLike | None = None,
    *,
    resolution_deg: float = 0.5,
    tol_deg: float = 1e-9,
) -> float:
    """Largest uniform phase error of the model tolerated by the HHC loop (degrees).

    The model ``rotate_phase(T_hat, phi)`` (default ``T_hat = T_true``) gives ``rho(phi) < 1``
    for all ``|phi| <`` the returned value; it is the smaller of :func:`phase_margins_deg`.
    For ``Wu = Wdu = 0`` and full-column-rank T the exact answer is ``arccos(alpha / 2)``
    (60 deg at ``alpha = 1``).

    Parameters
    ----------
    T_true : array_like, shape (2p, 2m)
        Plant T-matrix.
    weights : HHCWeights, optional
        Cost weights.
    alpha : float
        Relaxation factor in (0, 1].
    T_hat : array_like, optional
        Unrotated controller model (default ``T_true``).
    resolution_deg : float
        Scan step in degrees, in (0, 180] (see :func:`phase_margins_deg`).
    tol_deg : float
        Bisection tolerance in degrees, > 0.

    Returns
    -------
    float
        Margin in degrees in [0, 180].
    """
    neg, pos = phase_margins_deg(
        T_true, weights, alpha, T_hat, resolution_deg=resolution_deg, tol_deg=tol_deg
    )
    return min(neg, pos)


# ----------------------------------------------------------------------------------------------
# the design: relaxation, timing and the weighting rule
# ----------------------------------------------------------------------------------------------
def _wide(T: FloatArray) -> bool:
    """``T' T`` singular: more inputs than the T-matrix resolves (e.g. swashplate and servoflap
    together), so the cost needs a control weight to pick among them."""
    ev = np.linalg.eigvalsh(T.T @ T)
    return T.shape[1] > T.shape[0] or not ev[0] > 1e-8 * ev[-1]


def _full_wz(wz: ArrayLike, T: FloatArray) -> FloatArray:
    return HHCWeights(wz).matrices(T.shape[0], T.shape[1])[0]


def automatic_wu(T: ArrayLike, wz: ArrayLike = _DEFAULT["wz"]) -> float:
    """The automatic control weight: 0 for a T of full column rank, else the Tikhonov
    ``Wu = WIDE_T_WU x kappa`` (:data:`hhc.defaults.WIDE_T_WU`, ``kappa = trace(T' Wz T) / 2m``
    as the mean eigenvalue of ``T' Wz T``), which
    picks the (nearly) minimum-norm cancelling command and leaves < 0.01 % of the vibration.

    Scale-free: scaling ``wz`` scales the weight with it, so the controller is unchanged.

    Parameters
    ----------
    T : array_like, shape (2p, 2m)
        Controller model (g units per degree).
    wz : float or array_like
        Output weight.

    Returns
    -------
    float
        Absolute ``Wu`` [1/deg^2].
    """
    T = _as_T(T)
    if not _wide(T):
        return 0.0
    Wz = _full_wz(wz, T)
    return defaults.WIDE_T_WU * float(np.mean(np.linalg.eigvalsh(T.T @ Wz @ T)))


@dataclass(frozen=True, eq=False)
class HHCDesign:
    """An HHC design: relaxation, timing and the rule that sets the weights from a model.

    The one set of T-matrix HHC parameters: :class:`TMatrixController` holds one (:attr:`design`),
    the registry's HHC options build one, and the loop analysis (:mod:`hhc.analysis.loop`)
    and the robust design (:mod:`hhc.analysis.loop_design`) take one.  Defaults:
    :data:`hhc.defaults.HHC_DESIGN`.

    Parameters
    ----------
    alpha : float
        Relaxation factor in (0, 1].
    settle_revs : int
        Revolutions discarded after each command change (>= 0).
    update_every : int
        Minimum revolutions between updates (>= 1).
    average : bool
        Average the settled revolutions of an interval.
    wz : float or array_like
        Output weight Wz (scalar, diagonal or (2p, 2p) matrix), positive definite.
    wu, wdu : float or array_like
        Control-amplitude and control-rate weights.  With ``relative=True`` (default) they are
        multiples of ``kappa = trace(T_hat' Wz T_hat) / 2m`` of the model they are applied to
        (the automatic rule :func:`automatic_wu` is ``wu = WIDE_T_WU``),
        so a gain error of the model scales the gains exactly; with ``relative=False`` they
        are absolute.
    relative : bool
        See ``wu``.

    Raises
    ------
    InputError
        If a field is out of range (the message names it).
    """

    alpha: float = _DEFAULT["alpha"]
    settle_revs: int = _DEFAULT["settle_revs"]
    update_every: int = _DEFAULT["update_every"]
    average: bool = _DEFAULT["average"]
    # array_like in, read-only arrays after validation (0-d for a scalar)
    wz: Any = _DEFAULT["wz"]
    wu: Any = _DEFAULT["wu"]
    wdu: Any = _DEFAULT["wdu"]
    relative: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "alpha", _check_alpha(self.alpha))
        object.__setattr__(self, "settle_revs", check_int("settle_revs", self.settle_revs, 0))
        object.__setattr__(self, "update_every", check_int("update_every", self.update_every, 1))
        object.__setattr__(self, "average", _check_bool("average", self.average))
        object.__setattr__(self, "relative", _check_bool("relative", self.relative))
        w = HHCWeights(self.wz, self.wu, self.wdu)  # validates symmetry and definiteness
        object.__setattr__(self, "wz", w.Wz)
        object.__setattr__(self, "wu", w.Wu)
        object.__setattr__(self, "wdu", w.Wdu)

    @classmethod
    def of(cls, controller: TMatrixController) -> HHCDesign:
        """The design of an existing controller (its weights absolute).

        Parameters
        ----------
        controller : TMatrixController
            The controller.

        Returns
        -------
        HHCDesign
        """
        if not isinstance(controller, TMatrixController):
            raise InputError(
                f"controller must be a TMatrixController; got {type(controller).__name__}"
            )
        return controller.design

    @property
    def period(self) -> int:
        """Revolutions per update, ``max(update_every, settle_revs + 1)``."""
        return max(self.update_every, self.settle_revs + 1)

    @property
    def timing(self) -> dict[str, Any]:
        """``settle_revs``, ``update_every`` and ``average`` (the keywords of
        :func:`hhc.analysis.loop.lift_plant`)."""
        return {
            "settle_revs": self.settle_revs,
            "update_every": self.update_every,
            "average": self.average,
        }

    def weights(self, T_hat: ArrayLike) -> HHCWeights:
        """The cost weights this design uses with the model ``T_hat`` (2p, 2m).

        Parameters
        ----------
        T_hat : array_like, shape (2p, 2m)
            Controller model (g units per degree).

        Returns
        -------
        HHCWeights
            Absolute weights (``Wu = wu kappa`` etc. when ``relative``).
        """
        if not self.relative:  # the same (immutable) weights for every model: built once
            kept = self.__dict__.get("_absolute_weights")
            if kept is None:
                kept = self.__dict__["_absolute_weights"] = HHCWeights(self.wz, self.wu, self.wdu)
            return kept
        T = _as_T(T_hat)
        kappa = float(np.trace(T.T @ _full_wz(self.wz, T) @ T)) / T.shape[1]
        return HHCWeights(self.wz, kappa * self.wu, kappa * self.wdu)

    def for_model(self, T: ArrayLike) -> HHCDesign:
        """This design with the automatic control weight when it has none and ``T`` is wide
        (``T' T`` singular): ``wu = WIDE_T_WU`` relative (:func:`automatic_wu` absolute).

        Parameters
        ----------
        T : array_like, shape (2p, 2m)
            Controller model (g units per degree).

        Returns
        -------
        HHCDesign
        """
        if np.any(self.wu) or np.any(self.wdu) or not _wide(_as_T(T)):
            return self
        wu = defaults.WIDE_T_WU if self.relative else automatic_wu(T, self.wz)
        return self.replace(wu=wu)

    def controller(self, T_hat: ArrayLike, **options: Any) -> TMatrixController:
        """A :class:`TMatrixController` with this design on the model ``T_hat``.

        Parameters
        ----------
        T_hat : array_like, shape (2p, 2m)
            Controller model (g units per degree).
        **options
            Further keywords of ``TMatrixController`` (``allocator``, ``identifier``, ``u0``, ...).

        Returns
        -------
        TMatrixController
        """
        return TMatrixController(
            T_hat, weights=self.weights(T_hat), alpha=self.alpha, **self.timing, **options
        )

    def replace(self, **changes: Any) -> HHCDesign:
        """A copy with some fields changed (validated).

        Parameters
        ----------
        **changes
            Field values (``alpha``, ``settle_revs``, ``update_every``, ``average``, ``wz``,
            ``wu``, ``wdu``, ``relative``).

        Returns
        -------
        HHCDesign
        """
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly fields (weights as scalars or nested lists)."""

        def w(a: Any) -> Any:
            return float(a) if a.ndim == 0 else a.tolist()

        return {
            "alpha": self.alpha,
            **self.timing,
            "period_revs": self.period,
            "wz": w(self.wz),
            "wu": w(self.wu),
            "wdu": w(self.wdu),
            "relative_weights": self.relative,
        }


# ----------------------------------------------------------------------------------------------
# controller
# ----------------------------------------------------------------------------------------------
class TMatrixController(HarmonicController):
    """Discrete T-matrix HHC with optional online identification and external allocation.

    Parameters
    ----------
    T : array_like, shape (2p, 2m), optional
        Fixed controller model. With ``identifier`` it is the initial guess (the identifier is
        reset to it).
    weights : HHCWeights, optional
        Cost weights (default ``Wz = I``, ``Wu = Wdu = 0``).
    alpha : float
        Relaxation factor in (0, 1].  The timing and relaxation defaults are those of
        :class:`HHCDesign` (:data:`hhc.defaults.HHC_DESIGN`: alpha 0.5, every revolution).
    update_every : int
        Minimum number of revolutions between two updates, >= 1.
    settle_revs : int
        Revolutions discarded after every command change before a measurement is used, >= 0.
    identifier : Identifier, optional
        Online identifier (e.g. :class:`~hhc.controllers.identification.RLSIdentifier`). It is
        fed every used pair ``(u applied, z)`` before the gain is computed from its current T.
    allocator : Allocator, optional
        Object with ``solve(z_meas, u_curr, T) -> (du, status)``; when given, ``du`` comes from
        it (it owns the input limits). A status other than ``"optimal"`` (or a malformed du)
        holds the last command and appends an event.
    probing : float or ProbingSignal, optional
        Excitation (degrees) added to the command while identifying; a float is the amplitude
        of a seeded ``ProbingSignal(mode="random", seed=0)``. Requires ``identifier``.
    u0 : array_like, shape (2m,), optional
        Initial command (default zeros).
    average : bool
        If True, the measurement used at an update is the mean of all settled revolutions since
        the last command change; otherwise the last revolution's measurement.
    transition : object, optional
        A governor with ``fraction(u_old, u_new) -> lam`` (per command entry, in [0, 1], e.g.
        :class:`~hhc.controllers.limiters.TransitionGovernor`): every update's step is
        shortened to ``u_old + lam (u_new - u_old)``, probing included, so that the transient
        stays within the actuator limits.

    Attributes
    ----------
    n_inputs, n_outputs : int
        2m and 2p.
    events : list of dict
        ``{'rev', 'kind', 'detail'}`` records (allocator status, held commands, bad data).
    history : list of dict
        One record per update attempt: ``rev``, ``u`` (command returned), ``u_prev`` (command
        under which ``z`` was measured), ``z``, ``du``, ``J`` (measured ``z'Wz z + u'Wu u``),
        ``rho_est`` (predicted spectral radius of the controller vs its own model), ``status``,
        ``T_hat``.

    Notes
    -----
    Timing: the command returned by ``update(rev, z)`` applies from revolution ``rev + 1``. A
    measurement at ``rev`` is used iff at least ``settle_revs`` revolutions of the current
    command have already elapsed (``rev - rev_change >= settle_revs``, where ``rev_change`` is
    the first revolution of that command; the initial command starts at revolution 0) and at
    least ``update_every`` revolutions have passed since the previous update attempt. The
    update period is therefore ``max(update_every, settle_revs + 1)`` revolutions.

    Update with probing p_k: the estimated optimum ``u_applied + du*`` is relaxed from the
    unprobed command, ``u_cmd <- u_cmd + alpha (u_applied + du* - u_cmd)`` and the next command
    is ``u_cmd + p_{k+1}``. Without probing this is ``u <- u + alpha du*``.  A ``transition``
    governor then shortens both parts by its fraction ``lam``: the command to
    ``u_cmd + lam (u_cmd' - u_cmd)`` and the applied probe to ``p + lam (p_{k+1} - p)`` (a
    convex combination of probes, so within the probe's amplitude).
    """

    def __init__(
        self,
        T: ArrayLike | None = None,
        *,
        weights: HHCWeights | None = None,
        alpha: float = _DEFAULT["alpha"],
        update_every: int = _DEFAULT["update_every"],
        settle_revs: int = _DEFAULT["settle_revs"],
        identifier: Identifier | None = None,
        allocator: Allocator | None = None,
        probing: float | ProbingSignal | None = None,
        u0: ArrayLike | None = None,
        average: bool = _DEFAULT["average"],
        transition: Any = None,
    ) -> None:
        if T is None and identifier is None:
            raise InputError("T or identifier must be given (both None)")
        self._weights = _check_weights(weights)
        w = self._weights
        self._design = HHCDesign(
            alpha, settle_revs, update_every, average, w.Wz, w.Wu, w.Wdu, relative=False
        )

        self._T0: FloatArray | None = None if T is None else _as_T(T)
        if identifier is not None:
            for attr in ("n_outputs", "n_inputs", "T", "update", "reset"):
                if not hasattr(identifier, attr):
                    raise InputError(f"identifier must provide '{attr}'")
            shape = (int(identifier.n_outputs), int(identifier.n_inputs))
            if self._T0 is not None and self._T0.shape != shape:
                raise InputError(f"identifier shape {shape} must match T shape {self._T0.shape}")
            if shape[0] % 2 or shape[1] % 2:
                raise InputError(
                    f"identifier sizes must be even (2p, 2m) (cos/sin pairs); got {shape}"
                )
        else:
            assert self._T0 is not None
            shape = self._T0.shape
        self._identifier = identifier
        self.n_outputs: int = shape[0]
        self.n_inputs: int = shape[1]

        # weight sizes are checked always, the Hessian whenever a model is known up front
        self._weights.matrices(self.n_outputs, self.n_inputs)
        self._Wz, self._Wu, _ = self._weights.matrices(self.n_outputs, self.n_inputs)
        self._gain: tuple[FloatArray, FloatArray] | None = None
        if self._T0 is not None:
            self._weights.hessian(self._T0)

        if allocator is not None and not callable(getattr(allocator, "solve", None)):
            raise InputError("allocator must provide solve(z_meas, u_curr, T)")
        self._allocator = allocator
        if transition is not None and not callable(getattr(transition, "fraction", None)):
            raise InputError("transition must provide fraction(u_old, u_new)")
        self._transition = transition

        if probing is not None and identifier is None:
            raise InputError("probing requires identifier= (probing is only used when identifying)")
        if probing is None or isinstance(probing, ProbingSignal):
            self._probe = probing
        else:
            if isinstance(probing, bool) or not isinstance(probing, numbers.Real):
                raise InputError(
                    "probing must be an amplitude >= 0 (degrees) or a ProbingSignal; "
                    f"got {probing!r}"
                )
            if not (float(probing) >= 0.0 and math.isfinite(float(probing))):
                raise InputError(f"probing amplitude must be finite and >= 0; got {probing!r}")
            self._probe = ProbingSignal(self.n_inputs, float(probing), mode="random", seed=0)
        if self._probe is not None and self._probe.n_inputs != self.n_inputs:
            raise InputError(
                f"probing n_inputs must be {self.n_inputs}; got {self._probe.n_inputs}"
            )

        self._u0 = np.zeros(self.n_inputs) if u0 is None else _as_vector("u0", u0, self.n_inputs)
        self.events: list[dict[str, Any]] = []
        self.history: list[dict[str, Any]] = []
        self.reset()

    # -- read-only parameters ------------------------------------------------------------------
    @property
    def design(self) -> HHCDesign:
        """Relaxation, timing and (absolute) weights."""
        return self._design

    @property
    def weights(self) -> HHCWeights:
        """Cost weights."""
        return self._weights

    @property
    def alpha(self) -> float:
        """Relaxation factor."""
        return self._design.alpha

    @property
    def update_every(self) -> int:
        """Minimum revolutions between updates."""
        return self._design.update_every

    @property
    def settle_revs(self) -> int:
        """Revolutions discarded after a command change."""
        return self._design.settle_revs

    @property
    def average(self) -> bool:
        """Whether an update uses the mean of the settled revolutions since the last change."""
        return self._design.average

    @property
    def identifier(self) -> Identifier | None:
        """The online identifier (or None)."""
        return self._identifier

    @property
    def allocator(self) -> Allocator | None:
        """The allocator that chooses the increment (or None: the fixed-gain law)."""
        return self._allocator

    @property
    def transition(self) -> Any:
        """The transition governor that shortens the steps (or None)."""
        return self._transition

    @property
    def T_hat(self) -> FloatArray:
        """Current controller model (a copy)."""
        return self._T_hat.copy()

    @property
    def u(self) -> FloatArray:
        """Command currently applied (including probing), a copy."""
        return self._u_applied.copy()

    @property
    def u_cmd(self) -> FloatArray:
        """Current HHC command without the probing excitation, a copy."""
        return self._u_cmd.copy()

    # -- interface -------------------------------------------------------------------------------
    def _probe_sample(self, k: int) -> FloatArray:
        if self._probe is None:
            return np.zeros(self.n_inputs)
        return self._probe.sample(k)

    def reset(self) -> None:
        """Return to the initial state (command ``u0``, initial model, empty logs)."""
        if self._identifier is not None:
            if self._T0 is not None:
                self._identifier.reset(initial_T=self._T0)
            else:
                self._identifier.reset()
            self._T_hat = np.array(self._identifier.T, dtype=float)
        else:
            assert self._T0 is not None
            self._T_hat = self._T0.copy()
        self._gain = None
        self._rho_gain: tuple[FloatArray, FloatArray] | None = None
        self._rho_self = float("nan")
        self._k_probe = 0
        self._u_cmd = self._u0.copy()
        self._u_applied = self._u_cmd + self._probe_sample(0)
        self._rev_change = 0
        self._rev_last_update: int | None = None
        self._rev_last_seen: int | None = None
        self._buffer: list[FloatArray] = []
        self.events = []
        self.history = []

    def initial_command(self) -> FloatArray:
        """Command to apply from revolution 0, shape ``(n_inputs,)``."""
        return self._u_applied.copy()

    @property
    def gain(self) -> tuple[FloatArray, FloatArray]:
        """``(K, Ku)`` of the current model (:func:`optimal_gain` of :attr:`T_hat` and
        :attr:`weights`), copies of the ones the updates use (computed once per model)."""
        K, Ku = self._current_gain()
        return K.copy(), Ku.copy()

    def _current_gain(self) -> tuple[FloatArray, FloatArray]:
        if self._gain is None:
            self._gain = optimal_gain(self._T_hat, self._weights)
        return self._gain

    def quasi_static_spectral_radius(self, T_true: ArrayLike | None = None) -> float:
        """Quasi-static per-update contraction ``rho(I - alpha (K T_true + Ku))``.

        The loop as if the rotor settled completely between updates (Johnson 1982).  The exact
        sampled-data value, rotor and actuator dynamics, settle time and averaging included, is
        :func:`hhc.analysis.loop.loop_spectral_radius` (what ``hhc run``, ``compare`` and
        ``sweep`` report as ``predicted_spectral_radius``); the two agree when the rotor
        settles fully between updates.

        Parameters
        ----------
        T_true : array_like, shape (2p, 2m), optional
            Plant T-matrix (g units per degree); the controller's own model if omitted.

        Returns
        -------
        float
            Spectral radius of ``I - alpha (K T_true + Ku)`` for the current model.

        Raises
        ------
        InputError
            If the current model gives a non-positive-definite Hessian or T_true is invalid.
        """
        Tt = self._T_hat if T_true is None else _as_T(T_true, "T_true")
        if Tt.shape != self._T_hat.shape:
            raise InputError(f"T_true must have shape {self._T_hat.shape}; got shape {Tt.shape}")
        K, Ku = self._current_gain()
        return _spectral_radius(np.eye(self.n_inputs) - self._design.alpha * (K @ Tt + Ku))

    def _event(self, rev: int, kind: str, detail: str) -> None:
        self.events.append({"rev": rev, "kind": kind, "detail": detail})

    def update(self, rev: int, z: ArrayLike) -> FloatArray:
        """Process the measurement of revolution ``rev``; return the command for ``rev + 1``.

        Parameters
        ----------
        rev : int
            0-based revolution index (strictly increasing between resets).
        z : array_like, shape (n_outputs,)
            Measured N/rev harmonic vector of that revolution.

        Returns
        -------
        numpy.ndarray, shape (n_inputs,)
            Command to apply from the next revolution on (the held command when it is not time
            to update).
        """
        if type(rev) is not int or rev < 0:  # fast path for the simulator's plain ints
            rev = check_int("rev", rev, 0)
        if self._rev_last_seen is not None and rev <= self._rev_last_seen:
            raise InputError(
                f"rev must increase between calls (> {self._rev_last_seen}); got {rev}"
            )
        self._rev_last_seen = rev
        if np.iscomplexobj(z):
            raise InputError(f"z must be a real vector of shape ({self.n_outputs},)")
        z_arr = np.array(z, dtype=float)
        if z_arr.shape != (self.n_outputs,):
            raise InputError(f"z must have shape ({self.n_outputs},); got shape {z_arr.shape}")
        if not np.isfinite(z_arr).all():
            self._event(rev, "bad_measurement", "non-finite z ignored; command held")
            return self._u_applied.copy()

        if rev - self._rev_change < self._design.settle_revs:
            return self._u_applied.copy()
        if self._design.average:
            self._buffer.append(z_arr)
        last = self._rev_last_update
        if last is not None and rev - last < self._design.update_every:
            return self._u_applied.copy()
        self._rev_last_update = rev
        z_used = np.mean(self._buffer, axis=0) if self._design.average else z_arr
        return self._do_update(rev, z_used)

    def _record(
        self, rev: int, u_prev: FloatArray, z: FloatArray, du: FloatArray | None, status: str
    ) -> None:
        # the self-predicted radius changes only when the model (hence the gain) changes
        if self._rho_gain is not self._gain or self._gain is None:
            try:
                self._rho_self = self.quasi_static_spectral_radius()
            except InputError:
                self._rho_self = float("nan")
            self._rho_gain = self._gain
        rho = self._rho_self
        self.history.append(
            {
                "rev": rev,
                "u": self._u_applied.copy(),
                "u_prev": u_prev,
                "z": z.copy(),
                "du": None if du is None else du.copy(),
                "J": float(z @ self._Wz @ z + u_prev @ self._Wu @ u_prev),
                "rho_est": rho,
                "status": status,
                # T_hat is replaced, never modified in place, so the reference is a snapshot
                "T_hat": self._T_hat,
            }
        )

    def _hold(
        self,
        rev: int,
        u_prev: FloatArray,
        z: FloatArray,
        kind: str,
        detail: str,
        status: str,
        du: FloatArray | None = None,
    ) -> FloatArray:
        self._event(rev, kind, detail)
        self._record(rev, u_prev, z, du, status)
        return self._u_applied.copy()

    def _do_update(self, rev: int, z: FloatArray) -> FloatArray:
        u_prev = self._u_applied.copy()
        if self._identifier is not None:
            self._identifier.update(u_prev.copy(), z.copy())
            T_new = np.array(self._identifier.T, dtype=float)
            if T_new.shape != self._T_hat.shape or not np.isfinite(T_new).all():
                return self._hold(
                    rev,
                    u_prev,
                    z,
                    "identifier_invalid",
                    "identifier returned a non-finite or misshaped T; command held",
                    "identifier_invalid",
                )
            self._T_hat = T_new
            self._gain = None

        if self._allocator is not None:
            du_raw, status = self._allocator.solve(z.copy(), u_prev.copy(), self._T_hat.copy())
            status = str(status)
            if status != "optimal":
                return self._hold(
                    rev,
                    u_prev,
                    z,
                    "allocator_status",
                    f"allocator status '{status}'; command held",
                    status,
                )
            du = np.array(du_raw, dtype=float)
            if du.shape != (self.n_inputs,) or not np.isfinite(du).all():
                return self._hold(
                    rev,
                    u_prev,
                    z,
                    "allocator_invalid",
                    f"allocator returned du of shape {du.shape} or non-finite; command held",
                    "allocator_invalid",
                )
        else:
            try:
                K, Ku = self._current_gain()
            except InputError as exc:
                return self._hold(
                    rev, u_prev, z, "gain_unavailable", f"{exc}; command held", "gain_unavailable"
                )
            du = -(K @ z + Ku @ u_prev)
            status = "optimal"

        u_cmd = self._u_cmd + self._design.alpha * (u_prev + du - self._u_cmd)
        self._k_probe += 1
        u_new = u_cmd + self._probe_sample(self._k_probe)
        if self._transition is not None:
            lam = np.asarray(self._transition.fraction(u_prev.copy(), u_new.copy()), float)
            if lam.shape != u_new.shape or not ((lam >= 0) & (lam <= 1)).all():
                raise InputError(f"transition fraction must be {u_new.shape} in [0, 1]")
            u_new = u_prev + lam * (u_new - u_prev)
            u_cmd = self._u_cmd + lam * (u_cmd - self._u_cmd)
        self._u_cmd = u_cmd
        if (u_new != self._u_applied).any():
            self._rev_change = rev + 1
            self._buffer = []
        self._u_applied = u_new
        self._record(rev, u_prev, z, du, status)
        return self._u_applied.copy()
