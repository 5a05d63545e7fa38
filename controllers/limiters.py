"""Actuator limits inside the HHC update: the position frame, naive clipping, probe margins.

The blade-frame limits apply to the actuator *positions*, which lag the commands (a 10/rev
servo and the half-step hold lag ~33 deg at 3/rev).  Both HHC limiters therefore work on the
steady-state position harmonics ``v = P u`` (:meth:`hhc.core.discrete.DiscretePlant.position_map`,
exact at the samples):

* :class:`PositionLimitedAllocator` runs the convex
  :class:`~hhc.controllers.allocation.FlapLimitedAllocator` in the coordinates ``v`` (model
  ``T P^-1``, weights transformed so that the cost is unchanged) and maps the increment back;
* :class:`ClippedHHCAllocator` computes the unconstrained HHC optimum and scales each actuator
  group's position harmonics down until its peak blade deflection fits the limit.

Without the map the allocator would bound the commands while the blades see a phase-rotated
mixture of them, which can exceed the limit in steady state.  :func:`probe_margin` is the
share of a limit an identified HHC reserves for its probing input.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hhc.core.bladeframe import peak_blade_deflection, rotating_frame_matrix
from hhc.errors import InputError

from .base import Allocator

__all__ = [
    "WU_REGULARIZATION",
    "ClippedHHCAllocator",
    "PositionLimitedAllocator",
    "actuator_groups",
    "default_weights",
    "probe_margin",
]

#: Relative Tikhonov weight of :func:`default_weights` for a wide (rank-deficient) T.
WU_REGULARIZATION = 1e-4

#: u6 -> the (N-1), N, (N+1)/rev cos/sin parts of a blade's deflection (amplitudes per blade)
_ROTATING = rotating_frame_matrix()


def actuator_groups(plant, *, rate_limit_deg: float | None = None) -> list:
    """One :class:`~hhc.controllers.allocation.ActuatorGroup` per plant actuator group.

    Each carries the group's blade-frame limit and trim; its indices point into the
    interleaved N/rev command harmonic vector ``[x1_Nc, x1_Ns, ...]``.

    Parameters
    ----------
    plant : Plant
        The plant whose :attr:`~hhc.core.plant.Plant.groups` are converted.
    rate_limit_deg : float, optional
        Bound on the blade-deflection change per HHC update (degrees), the same for every
        group; ``None``: no rate limit.

    Returns
    -------
    list of ActuatorGroup
    """
    from hhc.controllers.allocation import ActuatorGroup

    return [
        ActuatorGroup(
            g.name,
            tuple(2 * i + k for i in g.index for k in (0, 1)),
            g.actuator.limit_deg,
            rate_limit_deg=rate_limit_deg,
            trim_deg=tuple(g.actuator.trim_deg),
        )
        for g in plant.groups
    ]


def default_weights(T: np.ndarray):
    """Default HHC weights for a T-matrix.

    ``HHCWeights()`` (Wz = I, no control weighting) for a T of full column rank; for a wide
    T (``both``: 12 inputs, 6 outputs) a Tikhonov ``Wu = 1e-4 x mean eig(T'T)``, which picks the
    (nearly) minimum-norm cancelling command and leaves < 0.01 % of the vibration.

    Parameters
    ----------
    T : numpy.ndarray, shape (2p, 2m)
        T-matrix (g units per degree).

    Returns
    -------
    HHCWeights
    """
    from hhc.controllers.hhc import HHCWeights

    ev = np.linalg.eigvalsh(T.T @ T)
    if ev[0] > 1e-8 * ev[-1]:
        return HHCWeights()
    return HHCWeights(Wz=1.0, Wu=WU_REGULARIZATION * float(np.mean(ev)))


def _group_slices(groups) -> list[tuple[Any, list[int]]]:
    return [(g, list(g.indices)) for g in groups]


class PositionLimitedAllocator(Allocator):
    """A :class:`FlapLimitedAllocator` that bounds the steady actuator *positions*.

    ``solve(z, u, T)`` solves the allocation in the position coordinates ``v = P u`` (model
    ``T P^-1``, weights transformed so that the cost is unchanged) and returns the command
    increment ``du = P^-1 dv``.  Same interface as the allocator (``solve``, ``last_status``,
    ``max_feasible_scale``, ``blade_peaks``), so it plugs into ``TMatrixHHC(allocator=...)``.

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
        from hhc.controllers.allocation import FlapLimitedAllocator

        self.P = np.asarray(P, dtype=float)
        m2 = self.P.shape[0]
        if self.P.shape != (m2, m2) or not np.all(np.isfinite(self.P)):
            raise InputError(f"position map P must be a finite square matrix; got {self.P.shape}")
        self.P_inv = np.linalg.inv(self.P)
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
        self.groups = self.inner.groups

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
        dv, status = self.inner.solve(z_meas, self.P @ u, np.asarray(T, float) @ self.P_inv)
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

    def blade_peaks(self, u) -> dict[str, float]:
        """Steady-state peak blade deflection per group for the command ``u`` (positions).

        Parameters
        ----------
        u : array_like, shape (2m,)
            Command harmonic vector (degrees); the positions are ``P u``.

        Returns
        -------
        dict of str to float
            Group name -> peak blade deflection (degrees, trim included).
        """
        return self.inner.blade_peaks(self.P @ np.asarray(u, dtype=float))


class ClippedHHCAllocator(Allocator):
    """Naive limiting of the fixed-gain T-matrix HHC (the ``hhc-clipped`` controller).

    ``solve(z, u, T)`` computes the unconstrained HHC optimum ``u + du*`` with
    ``du* = -(T' Wz T + Wu + Wdu)^-1 (T' Wz z + Wu u)`` (the fixed-gain law of
    :class:`~hhc.controllers.hhc.TMatrixHHC`); then, for each actuator group whose steady peak
    blade deflection (positions ``P u``, :func:`hhc.core.bladeframe.peak_blade_deflection`, trim
    included) exceeds its limit, scales that group's harmonics down until the peak equals the
    limit (the trim is not scaled).  It returns ``(clipped - u, 'optimal')``; ``clip_count``
    counts the updates that clipped.  Unlike the convex allocation the scaled command keeps the
    *direction* of the unconstrained optimum, which is not the best command within the limit.

    Parameters
    ----------
    P : array_like, shape (2m, 2m), or None
        Position map (:meth:`hhc.core.discrete.DiscretePlant.position_map`); ``None``: the
        identity (limits on the commands).
    groups : sequence of ActuatorGroup
        Actuator groups (:func:`actuator_groups`), indices into the command harmonic vector.
    weights : HHCWeights
        HHC cost weights in command coordinates.
    n_blades : int
        Number of blades.
    n_harmonic : int
        HHC harmonic N (per rev).
    """

    def __init__(self, P, groups, weights, n_blades: int, n_harmonic: int) -> None:
        self.weights = weights
        self.groups = tuple(groups)
        self.n_blades, self.n_harmonic = int(n_blades), int(n_harmonic)
        self.P = None if P is None else np.asarray(P, dtype=float)
        self.P_inv = None if P is None else np.linalg.inv(self.P)
        self._gain_T: np.ndarray | None = None
        self._gain = None
        self.clip_count = 0
        self.last_status: str | None = None

    def _gains(self, T: np.ndarray):
        from hhc.controllers.hhc import optimal_gain

        if self._gain_T is None or not np.array_equal(T, self._gain_T):
            self._gain = optimal_gain(T, self.weights)
            self._gain_T = T.copy()
        return self._gain

    def clip(self, u) -> np.ndarray:
        """The command ``u`` with every over-limit group scaled down to its limit.

        Increments :attr:`clip_count` when a group was scaled.

        Parameters
        ----------
        u : array_like, shape (2m,)
            Command harmonic vector (degrees).

        Returns
        -------
        numpy.ndarray, shape (2m,)
            The clipped command (``u`` itself if nothing exceeded its limit).
        """
        u = np.asarray(u, dtype=float)
        v = u.copy() if self.P is None else self.P @ u
        clipped = False
        for g, idx in _group_slices(self.groups):
            # the peak is at most the trim's plus the three blade harmonics' amplitudes: below
            # the limit that bound settles it without the peak search
            c = _ROTATING @ v[idx]
            bound = g.trim_peak_deg + float(np.hypot(c[0::2], c[1::2]).sum())
            if bound <= g.limit_deg:
                continue
            peak = float(
                peak_blade_deflection(v[idx], self.n_blades, self.n_harmonic, trim=g.trim_deg)
            )
            if peak > g.limit_deg:
                free = g.limit_deg - g.trim_peak_deg
                dyn = float(peak_blade_deflection(v[idx], self.n_blades, self.n_harmonic))
                s = max(0.0, free) / dyn if dyn > 0 else 0.0
                # the peak of trim + s * dynamic is <= trim peak + s * dynamic peak = limit
                v[idx] = s * v[idx]
                clipped = True
        if not clipped:
            return u
        self.clip_count += 1
        return v if self.P_inv is None else self.P_inv @ v

    def solve(self, z_meas, u_curr, T) -> tuple[np.ndarray, str]:
        """The unconstrained HHC increment, clipped group by group to the limits.

        Parameters
        ----------
        z_meas : array_like, shape (2p,)
            Measured N/rev hub-load harmonic vector (g units).
        u_curr : array_like, shape (2m,)
            Current command harmonic vector (degrees).
        T : array_like, shape (2p, 2m)
            Model T-matrix (g per degree).

        Returns
        -------
        du : numpy.ndarray, shape (2m,)
            ``clip(u + du*) - u`` (degrees).
        status : str
            Always ``'optimal'``.
        """
        T = np.asarray(T, dtype=float)
        u = np.asarray(u_curr, dtype=float)
        K, Ku = self._gains(T)
        target = u - (K @ np.asarray(z_meas, dtype=float) + Ku @ u)
        self.last_status = "optimal"
        return self.clip(target) - u, "optimal"

    def blade_peaks(self, u) -> dict[str, float]:
        """Steady-state peak blade deflection per group for the command ``u``.

        Parameters
        ----------
        u : array_like, shape (2m,)
            Command harmonic vector (degrees); the positions are ``P u``.

        Returns
        -------
        dict of str to float
            Group name -> peak blade deflection (degrees, trim included).
        """
        v = np.asarray(u, dtype=float)
        v = v if self.P is None else self.P @ v
        return {
            g.name: float(
                peak_blade_deflection(v[idx], self.n_blades, self.n_harmonic, trim=g.trim_deg)
            )
            for g, idx in _group_slices(self.groups)
        }


# ----------------------------------------------------------------------------------------------
# results
# ----------------------------------------------------------------------------------------------


def probe_margin(P, indices, probe_deg: float) -> float:
    """Worst-case steady blade deflection [deg] of a +-``probe_deg`` probing input.

    Each probing harmonic pair has amplitude <= sqrt(2) a, so the blade deflection
    ``|x_0| + |x_c| + |x_s|`` is at most 3 sqrt(2) a, times the largest gain of the actuator
    at N/rev (the norm of its block of the position map ``P``; 1 without a map).

    Parameters
    ----------
    P : array_like, shape (2m, 2m), or None
        Position map.
    indices : sequence of int
        The group's entries in the harmonic vector.
    probe_deg : float
        Probing amplitude [deg].

    Returns
    -------
    float
        Margin [deg].
    """
    gain = 1.0 if P is None else float(np.linalg.norm(np.asarray(P)[np.ix_(indices, indices)], 2))
    return 3.0 * math.sqrt(2.0) * float(probe_deg) * gain
