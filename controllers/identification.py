"""Online identification of the HHC T-matrix.

Two linear harmonic models are supported (see ``docs/conventions.md`` for the layout of the
harmonic vectors ``z`` (2p,) and ``u`` (2m,)):

``model="global"``
    ``z_k = z0 + T u_k + v_k``; regressor ``phi_k = [1, u_k]``, both ``z0`` and ``T`` are estimated.
``model="difference"`` (local model)
    ``z_k - z_{k-1} = T (u_k - u_{k-1}) + w_k``; regressor ``phi_k = u_k - u_{k-1}``, only ``T`` is
    estimated. Note that ``w_k = v_k - v_{k-1}`` has twice the variance of the measurement noise and
    is correlated between consecutive samples.

Both identifiers are fed absolute pairs through ``update(u, z)``; in difference mode they form the
differences themselves from the previously supplied pair.

References
----------
Johnson, W., "Self-Tuning Regulators for Multicyclic Control of Helicopter Vibration",
NASA TP-1996, 1982.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from hhc._validation import FloatArray, check_int, check_real, check_weight
from hhc.errors import InputError

from .base import Identifier

ModelKind = Literal["global", "difference"]

__all__ = [
    "KalmanTIdentifier",
    "ProbingSignal",
    "RLSIdentifier",
]


# ----------------------------------------------------------------------------------------------
# validation helpers
# ----------------------------------------------------------------------------------------------
def _check_model(model: object) -> ModelKind:
    if model not in ("global", "difference"):
        raise InputError(f"model must be one of 'global', 'difference'; got {model!r}")
    return model  # type: ignore[return-value]


def _check_array(name: str, value: ArrayLike, shape: tuple[int, ...]) -> FloatArray:
    if np.iscomplexobj(value):
        raise InputError(f"{name} must be real; got a complex array")
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a real array of shape {shape}; got {value!r}") from exc
    if arr.shape != shape:
        raise InputError(f"{name} must have shape {shape}; got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite; got NaN or inf entries")
    return arr


# ----------------------------------------------------------------------------------------------
# probing signal
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ProbingSignal:
    """Deterministic excitation added to the HHC command while identifying T.

    Parameters
    ----------
    n_inputs : int
        Length of the command vector (2m), >= 1.
    amplitude : float
        Excitation amplitude in degrees, >= 0 (0 disables probing).
    mode : {"random", "rotate"}
        ``"random"``: every entry is ``+-amplitude`` with a sign drawn from a generator seeded by
        ``(seed, k)``, so sample ``k`` is reproducible independently of call order.
        ``"rotate"``: sample ``k`` excites only channel ``k mod n_inputs`` with ``+amplitude`` on
        even sweeps through the channels and ``-amplitude`` on odd sweeps (zero mean over
        ``2 n_inputs`` samples).
    seed : int
        Seed for ``mode="random"`` (integer >= 0).
    """

    n_inputs: int
    amplitude: float
    mode: Literal["random", "rotate"] = "random"
    seed: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_inputs", check_int("n_inputs", self.n_inputs, 1))
        amp = check_real("amplitude", self.amplitude)
        if amp < 0.0:
            raise InputError(f"amplitude must be >= 0 (degrees); got {amp}")
        object.__setattr__(self, "amplitude", amp)
        if self.mode not in ("random", "rotate"):
            raise InputError(f"mode must be one of 'random', 'rotate'; got {self.mode!r}")
        object.__setattr__(self, "seed", check_int("seed", self.seed, 0))

    def sample(self, k: int) -> FloatArray:
        """Return the k-th probing vector (shape ``(n_inputs,)``, degrees).

        Parameters
        ----------
        k : int
            Sample index, >= 0.

        Returns
        -------
        numpy.ndarray
            Excitation to add to the command.
        """
        k = check_int("k", k, 0)
        out = np.zeros(self.n_inputs)
        if self.amplitude == 0.0:
            return out
        if self.mode == "rotate":
            sign = 1.0 if (k // self.n_inputs) % 2 == 0 else -1.0
            out[k % self.n_inputs] = sign * self.amplitude
            return out
        rng = np.random.default_rng((self.seed, k))
        return self.amplitude * rng.choice(np.array([-1.0, 1.0]), size=self.n_inputs)

    __call__ = sample


# ----------------------------------------------------------------------------------------------
# identifiers
# ----------------------------------------------------------------------------------------------
class _LinearHarmonicIdentifier(Identifier):
    """Bookkeeping shared by the identifiers (shapes, model kind, difference memory)."""

    _P0: FloatArray  # the initial covariance, set by each identifier

    def __init__(
        self,
        n_outputs: int,
        n_inputs: int,
        initial_T: ArrayLike | None,
        initial_z0: ArrayLike | None,
        model: ModelKind,
    ) -> None:
        self.n_outputs: int = check_int("n_outputs", n_outputs, 1)
        self.n_inputs: int = check_int("n_inputs", n_inputs, 1)
        self.model: ModelKind = _check_model(model)
        shape_T = (self.n_outputs, self.n_inputs)
        self._initial_T = (
            np.zeros(shape_T)
            if initial_T is None
            else _check_array("initial_T", initial_T, shape_T)
        )
        self._initial_z0 = (
            np.zeros(self.n_outputs)
            if initial_z0 is None
            else _check_array("initial_z0", initial_z0, (self.n_outputs,))
        )
        self._M: FloatArray = np.zeros((self.n_outputs, self.n_regressors))
        self._prev: tuple[FloatArray, FloatArray] | None = None
        self._last: tuple[FloatArray, FloatArray] | None = None
        self.n_updates: int = 0
        self.last_residual: FloatArray | None = None

    @property
    def n_regressors(self) -> int:
        """Number of regressor entries: ``1 + n_inputs`` (global) or ``n_inputs`` (difference)."""
        return self.n_inputs + (1 if self.model == "global" else 0)

    def reset(
        self, initial_T: ArrayLike | None = None, initial_z0: ArrayLike | None = None
    ) -> None:
        """Forget all data; optionally replace the initial guesses.

        Parameters
        ----------
        initial_T, initial_z0 : array_like, optional
            New initial guesses (kept for later resets); the previous ones if omitted.
        """
        self._reset_common(initial_T, initial_z0)
        self._P = self._P0.copy()

    def _reset_common(self, initial_T: ArrayLike | None, initial_z0: ArrayLike | None) -> None:
        if initial_T is not None:
            self._initial_T = _check_array("initial_T", initial_T, (self.n_outputs, self.n_inputs))
        if initial_z0 is not None:
            self._initial_z0 = _check_array("initial_z0", initial_z0, (self.n_outputs,))
        if self.model == "global":
            self._M = np.column_stack([self._initial_z0, self._initial_T])
        else:
            self._M = self._initial_T.copy()
        self._prev = None
        self._last = None
        self.n_updates = 0
        self.last_residual = None

    def _regression_pair(self, u: ArrayLike, z: ArrayLike) -> tuple[FloatArray, FloatArray] | None:
        u_arr = _check_array("u", u, (self.n_inputs,))
        z_arr = _check_array("z", z, (self.n_outputs,))
        self._last = (u_arr, z_arr)
        if self.model == "global":
            return np.concatenate([[1.0], u_arr]), z_arr
        prev, self._prev = self._prev, (u_arr, z_arr)
        if prev is None:
            return None
        phi = u_arr - prev[0]
        if not np.any(phi):
            return None  # no excitation: nothing to learn, avoid covariance wind-up
        return phi, z_arr - prev[1]

    @property
    def T(self) -> FloatArray:
        """Current estimate of T, shape ``(n_outputs, n_inputs)`` (a copy)."""
        return (self._M[:, 1:] if self.model == "global" else self._M).copy()

    @property
    def z0(self) -> FloatArray:
        """Current estimate of the uncontrolled response z0 (a copy).

        In difference mode z0 is not identified; ``z_last - T u_last`` from the most recent pair is
        returned (``initial_z0`` before any data).
        """
        if self.model == "global":
            return self._M[:, 0].copy()
        if self._last is None:
            return self._initial_z0.copy()
        u_last, z_last = self._last
        return z_last - self.T @ u_last

    def predict(self, u: ArrayLike) -> FloatArray:
        """Predicted response ``z0 + T u`` of the current estimate."""
        u_arr = _check_array("u", u, (self.n_inputs,))
        return self.z0 + self.T @ u_arr


class RLSIdentifier(_LinearHarmonicIdentifier):
    """Recursive least squares with exponential forgetting for the T-matrix.

    All outputs share one regressor and hence one covariance matrix ``P`` (n_reg x n_reg); the
    parameter matrix ``M = [z0, T]`` (global) or ``M = T`` (difference) is updated as::

        e = y - M phi;  g = P phi / (lambda + phi' P phi);  M += e g';  P = (P - g phi' P) / lambda

    Parameters
    ----------
    n_outputs, n_inputs : int
        Sizes 2p and 2m of z and u (>= 1).
    forgetting : float
        Forgetting factor lambda in (0, 1]; the effective memory is about ``1 / (1 - lambda)``
        samples.
    initial_T : array_like, optional
        Initial guess of T (n_outputs, n_inputs); zeros if omitted.
    p0 : float or array_like
        Initial covariance: scalar (times identity), 1-D diagonal or (n_reg, n_reg) symmetric
        positive definite matrix. Large values mean little confidence in ``initial_T``.
    initial_z0 : array_like, optional
        Initial guess of z0 (global model); zeros if omitted.
    model : {"global", "difference"}
        Regression model, see the module docstring.
    max_trace : float, optional
        If given (> 0), ``P`` is scaled down whenever its trace exceeds this value (guards against
        covariance wind-up under poor excitation with ``forgetting < 1``).
    """

    def __init__(
        self,
        n_outputs: int,
        n_inputs: int,
        forgetting: float = 0.98,
        initial_T: ArrayLike | None = None,
        p0: ArrayLike = 1e3,
        *,
        initial_z0: ArrayLike | None = None,
        model: ModelKind = "global",
        max_trace: float | None = None,
    ) -> None:
        super().__init__(n_outputs, n_inputs, initial_T, initial_z0, model)
        lam = check_real("forgetting", forgetting)
        if not 0.0 < lam <= 1.0:
            raise InputError(f"forgetting must be in (0, 1]; got {lam}")
        self.forgetting: float = lam
        self._P0 = np.array(check_weight("p0", p0, self.n_regressors, definite=True))
        if max_trace is not None:
            max_trace = check_real("max_trace", max_trace, lo=0.0, lo_open=True)
        self.max_trace: float | None = max_trace
        self._P = self._P0.copy()
        self.reset()

    @property
    def covariance(self) -> FloatArray:
        """Current (scaled) covariance ``P`` of the regression, shape (n_reg, n_reg)."""
        return self._P.copy()

    def update(self, u: ArrayLike, z: ArrayLike) -> None:
        """Incorporate one measured pair (absolute command ``u``, harmonic response ``z``).

        Parameters
        ----------
        u : array_like, shape (n_inputs,)
            Command that was applied while ``z`` was measured.
        z : array_like, shape (n_outputs,)
            Measured harmonic vector.
        """
        pair = self._regression_pair(u, z)
        if pair is None:
            return
        phi, y = pair
        err = y - self._M @ phi
        p_phi = self._P @ phi
        gain = p_phi / (self.forgetting + phi @ p_phi)
        self._M = self._M + np.outer(err, gain)
        P = (self._P - np.outer(gain, p_phi)) / self.forgetting
        P = 0.5 * (P + P.T)
        if self.max_trace is not None:
            tr = float(np.trace(P))
            if tr > self.max_trace:
                P *= self.max_trace / tr
        self._P = P
        self.last_residual = err
        self.n_updates += 1


class KalmanTIdentifier(_LinearHarmonicIdentifier):
    """Kalman-filter estimate of the T-matrix entries (Johnson 1982).

    The unknown entries ``x = vec_row(M)`` with ``M = T`` (difference model) or ``M = [z0, T]``
    (global model) are a random walk ``x_{k+1} = x_k + w_k``, ``w ~ N(0, Q)``, observed through
    ``y_k = (I kron phi_k') x_k + v_k``, ``v ~ N(0, R)`` with ``y = dz, phi = du`` (difference) or
    ``y = z, phi = [1, u]`` (global). The covariance update uses the Joseph form.

    Parameters
    ----------
    n_outputs, n_inputs : int
        Sizes 2p and 2m of z and u (>= 1).
    Q : float or array_like
        Process-noise covariance of the state (n_state = n_outputs * n_reg): scalar (times
        identity), 1-D diagonal or full symmetric positive semidefinite matrix. ``Q = 0`` gives
        (weighted) least squares without forgetting.
    R : float or array_like
        Measurement-noise covariance (n_outputs): scalar, 1-D diagonal or symmetric positive
        definite matrix. In difference mode use twice the single-measurement noise variance.
    P0 : float or array_like
        Initial state covariance (n_state): scalar, 1-D diagonal or SPD matrix.
    initial_T : array_like, optional
        Initial guess of T; zeros if omitted.
    initial_z0 : array_like, optional
        Initial guess of z0 (global model); zeros if omitted.
    model : {"difference", "global"}
        Measurement model, see the module docstring.
    """

    def __init__(
        self,
        n_outputs: int,
        n_inputs: int,
        Q: ArrayLike = 1e-6,
        R: ArrayLike = 1e-4,
        P0: ArrayLike = 1.0,
        initial_T: ArrayLike | None = None,
        *,
        initial_z0: ArrayLike | None = None,
        model: ModelKind = "difference",
    ) -> None:
        super().__init__(n_outputs, n_inputs, initial_T, initial_z0, model)
        n_state = self.n_outputs * self.n_regressors
        self._Q = np.array(check_weight("Q", Q, n_state, definite=False))
        self._R = np.array(check_weight("R", R, self.n_outputs, definite=True))
        self._P0 = np.array(check_weight("P0", P0, n_state, definite=True))
        self._P = self._P0.copy()
        self.reset()

    @property
    def n_states(self) -> int:
        """Number of estimated entries, ``n_outputs * n_regressors``."""
        return self.n_outputs * self.n_regressors

    @property
    def covariance(self) -> FloatArray:
        """Current state covariance, shape (n_states, n_states), row-major ordering of M."""
        return self._P.copy()

    @property
    def T_std(self) -> FloatArray:
        """One-sigma uncertainty of the T entries, shape (n_outputs, n_inputs)."""
        std = np.sqrt(np.clip(np.diag(self._P), 0.0, None)).reshape(self._M.shape)
        return std[:, 1:].copy() if self.model == "global" else std

    def update(self, u: ArrayLike, z: ArrayLike) -> None:
        """Incorporate one measured pair (absolute command ``u``, harmonic response ``z``).

        Parameters
        ----------
        u : array_like, shape (n_inputs,)
            Command that was applied while ``z`` was measured.
        z : array_like, shape (n_outputs,)
            Measured harmonic vector.
        """
        pair = self._regression_pair(u, z)
        if pair is None:
            return
        phi, y = pair
        P = self._P + self._Q  # time update (random walk)
        H = np.kron(np.eye(self.n_outputs), phi[None, :])
        x = self._M.ravel()
        err = y - H @ x
        HP = H @ P
        S = HP @ H.T + self._R
        K = np.linalg.solve(S, HP).T  # P H' S^-1 (S, P symmetric)
        x = x + K @ err
        IKH = np.eye(P.shape[0]) - K @ H
        P = IKH @ P @ IKH.T + K @ self._R @ K.T
        self._P = 0.5 * (P + P.T)
        self._M = x.reshape(self._M.shape)
        self.last_residual = err
        self.n_updates += 1
