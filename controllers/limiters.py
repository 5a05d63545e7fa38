"""Actuator limits inside the HHC update: the position frame, naive clipping, probe margins, and
the transition governor that keeps every blade within its limit at every instant.

The blade-frame limits apply to the actuator *positions*, which lag the commands (a 10/rev
servo and the half-step hold lag ~33 deg at 3/rev).  Both HHC limiters therefore work on the
steady-state position harmonics ``v = P u`` (:meth:`hhc.core.discrete.DiscretePlant.position_map`,
exact at the samples):

* :class:`PositionLimitedAllocator` runs the convex
  :class:`~hhc.controllers.allocation.FlapLimitedAllocator` in the coordinates ``v`` (model
  ``T P^-1``, weights transformed so that the cost is unchanged) and maps the increment back;
* :class:`ClippedHHCAllocator` computes the unconstrained HHC optimum; where a group exceeds
  its limit it returns the better (on the model's cost) of the optimum with that group's
  position harmonics scaled down to the limit (held there, the other groups re-optimised), and
  the cost's minimiser with every group's blade amplitudes bounded (multipliers found by
  Newton's method), which turns the command away from weak directions and moves the load
  between groups.

Without the map the allocator would bound the commands while the blades see a phase-rotated
mixture of them, which can exceed the limit in steady state.  :func:`probe_margin` is the
share of a limit an identified HHC reserves for its probing input.

Both limiters bound steady states.  With the groups' hold ripple (:func:`actuator_groups` with
``steps_per_rev``) the steady bound covers the positions between samples too; the transient
after each update (servo overshoot, the step from the old to the new command) is bounded and
limited by :class:`TransitionGovernor`, which shortens the step of
:class:`~hhc.controllers.TMatrixController` when it must.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hhc._validation import check_real
from hhc.core.bladeframe import (
    BladePeak,
    blade_deflection_histories,
    peak_blade_deflection,
    rotating_frame_matrix,
)
from hhc.core.harmonics import sampling_error_factor
from hhc.core.intersample import HoldEnvelope, hold_envelope, min_steps_per_rev
from hhc.errors import InputError

from .base import Allocator
from .tmatrix import HHCWeights, automatic_wu, optimal_gain

__all__ = [
    "N_GROUP_INPUTS",
    "ActuatorGroup",
    "ClippedHHCAllocator",
    "PositionFrame",
    "TransitionGovernor",
    "actuator_groups",
    "amplitude_sum",
    "default_weights",
    "group_envelopes",
    "group_peaks",
    "limiter_bounds",
    "limiter_headroom",
    "probe_margin",
]


def actuator_groups(
    plant, *, rate_limit_deg: float | None = None, steps_per_rev: int | None = None
) -> list:
    """One :class:`ActuatorGroup` per plant actuator group.

    Each carries the group's blade-frame limit and trim; its indices point into the
    interleaved N/rev command harmonic vector ``[x1_Nc, x1_Ns, ...]``.

    Parameters
    ----------
    plant : Plant
        The plant whose :attr:`~hhc.core.plant.Plant.groups` are converted.
    rate_limit_deg : float, optional
        Bound on the blade-deflection change per HHC update (degrees), the same for every
        group; ``None``: no rate limit.
    steps_per_rev : int, optional
        Held command steps per revolution: each group then carries its actuator's hold ripple
        (:func:`hhc.core.intersample.hold_envelope`), so that the limits hold between samples;
        ``None``: the position harmonics only (ripple 0).

    Returns
    -------
    list of ActuatorGroup
    """
    envelopes = group_envelopes(plant, steps_per_rev) if steps_per_rev is not None else {}
    return [
        ActuatorGroup(
            g.name,
            tuple(2 * i + k for i in g.index for k in (0, 1)),
            g.actuator.limit_deg,
            rate_limit_deg=rate_limit_deg,
            trim_deg=tuple(g.actuator.trim_deg),
            ripple=envelopes[g.name].ripple if envelopes else 0.0,
        )
        for g in plant.groups
    ]


def group_envelopes(plant, steps_per_rev: int) -> dict[str, HoldEnvelope]:
    """The hold envelope of every actuator group's servo (:func:`hold_envelope`).

    Parameters
    ----------
    plant : Plant
        The plant (its groups' actuators and the harmonic N).
    steps_per_rev : int
        Held command steps per revolution K.

    Returns
    -------
    dict of str to HoldEnvelope
        Group name -> envelope.

    Raises
    ------
    InputError
        If ``steps_per_rev`` is not an integer above ``2 (N + 1)``, or a servo's hold ripple
        at ``steps_per_rev`` is 1 or more (the limits cannot be bounded between samples); the
        message names the fewest steps that suffice
        (:func:`hhc.core.intersample.min_steps_per_rev`).
    """
    N = plant.harmonic
    if isinstance(steps_per_rev, bool) or not isinstance(steps_per_rev, int | np.integer):
        raise InputError(f"steps_per_rev must be an integer; got {steps_per_rev!r}")
    if steps_per_rev <= 2 * (N + 1):
        need = max(
            min_steps_per_rev(g.actuator.bandwidth_per_rev, g.actuator.damping, N)
            for g in plant.groups
        )
        raise InputError(
            f"steps_per_rev = {steps_per_rev} is too few for the blade limits at {N}/rev: the "
            f"blade sees up to {N + 1}/rev, so it must be > 2 (N + 1) = {2 * (N + 1)}, and the "
            f"servos' hold ripple below 1; use steps_per_rev >= {need}"
        )
    out = {}
    for g in plant.groups:
        bw, zeta = g.actuator.bandwidth_per_rev, g.actuator.damping
        env = hold_envelope(bw, zeta, N, int(steps_per_rev))
        if env.ripple >= 1.0:
            need = min_steps_per_rev(bw, zeta, plant.harmonic)
            raise InputError(
                f"steps_per_rev = {steps_per_rev} is too few for the limits of the {g.name} "
                f"servo ({bw:g}/rev, damping {zeta:g}): its hold ripple between samples is "
                f"{env.ripple:.3f} of the command (must be < 1); use steps_per_rev >= {need}"
            )
        out[g.name] = env
    return out


def amplitude_sum(v6) -> np.ndarray:
    """Sum of the blade (N-1), N and (N+1)/rev amplitudes of one actuator's N/rev harmonics.

    ``A_{N-1} + A_N + A_{N+1}`` (the same for every blade); it bounds the modulus of the
    complex blade signal, hence the hold ripple and the transients (:class:`TransitionGovernor`).

    Parameters
    ----------
    v6 : array_like, shape (..., 6)
        ``[x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns]`` (degrees).

    Returns
    -------
    numpy.ndarray
        Shape ``v6.shape[:-1]`` [deg].
    """
    cs = np.asarray(v6, dtype=float) @ _ROTATING_T
    return np.hypot(cs[..., 0::2], cs[..., 1::2]).sum(axis=-1)


#: rotating_frame_matrix().T, kept (read-only): its entries 0, +-1/2, 1 and at most two terms
#: per sum make ``v6 @ R.T`` the same to the bit whether one command or a stack is mapped
_ROTATING_T = rotating_frame_matrix().T.copy()
_ROTATING_T.flags.writeable = False


def default_weights(T: np.ndarray) -> HHCWeights:
    """Default HHC weights for a T-matrix: ``Wz = I`` and the automatic control weight
    (:func:`hhc.controllers.tmatrix.automatic_wu`: none for a T of full column rank, a small
    Tikhonov weight for a wide T).

    Parameters
    ----------
    T : numpy.ndarray, shape (2p, 2m)
        T-matrix (g units per degree).

    Returns
    -------
    HHCWeights
    """
    return HHCWeights(Wu=automatic_wu(T))


#: the N/rev inputs of one actuator group: [x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns]
N_GROUP_INPUTS = 6


@dataclass(frozen=True)
class ActuatorGroup:
    """One actuator (root pitch or one servoflap) and its blade-frame limits.

    Parameters
    ----------
    name : str
        e.g. ``'root_pitch'``, ``'servoflap1'``.
    indices : slice or sequence of 6 ints
        Positions in ``u`` of ``[x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns]`` for this actuator
        (e.g. ``slice(0, 6)`` for the first actuator).  Stored as a tuple of ints.
    limit_deg : float > 0
        Bound on the blade deflection ``|delta_q(psi)|`` (deg), trim included.
    rate_limit_deg : float > 0 or None
        Bound on the change of the blade deflection per HHC update, ``|H(psi) du_g|`` (deg).
    trim_deg : (trim_0, trim_c, trim_s)
        Steady (0/rev fixed-frame) part of the actuator command (deg).  A trim whose peak
        ``|trim_0| + hypot(trim_c, trim_s)`` reaches the limit is accepted here; the allocator
        then reports 'infeasible'.
    ripple : float, optional
        The hold ripple factor eps of the group's actuator, in [0, 1)
        (:attr:`hhc.core.intersample.HoldEnvelope.ripple`): between samples the steady blade
        deflection exceeds that of the position harmonics by at most eps times the sum of
        their blade amplitudes, so the limit is imposed on ``peak + eps x amplitudes``
        (module docstring).  0: the position harmonics only.
    """

    name: str
    indices: tuple[int, ...]  # a slice or sequence is accepted and stored as a tuple
    limit_deg: float
    rate_limit_deg: float | None = None
    trim_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ripple: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InputError(f"ActuatorGroup name must be a non-empty str, got {self.name!r}")
        idx: Any = self.indices
        if isinstance(idx, slice):
            if idx.stop is None or (idx.start is not None and idx.start < 0) or idx.stop < 0:
                raise InputError(
                    f"ActuatorGroup {self.name!r}: slice indices need explicit, non-negative "
                    f"bounds, got {idx!r}"
                )
            idx = tuple(range(idx.start or 0, idx.stop, idx.step or 1))
        else:
            try:
                arr = np.asarray(idx)
            except (TypeError, ValueError) as exc:  # ragged or non-numeric sequences
                raise InputError(f"ActuatorGroup {self.name!r}: bad indices {idx!r}") from exc
            if arr.ndim != 1 or not (np.issubdtype(arr.dtype, np.integer) or arr.size == 0):
                raise InputError(
                    f"ActuatorGroup {self.name!r}: indices must be a 1-D sequence of ints, "
                    f"got {self.indices!r}"
                )
            idx = tuple(int(i) for i in arr)
        if len(idx) != N_GROUP_INPUTS:
            raise InputError(
                f"ActuatorGroup {self.name!r}: needs exactly 6 indices "
                f"(x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns), got {len(idx)}"
            )
        if min(idx) < 0 or len(set(idx)) != len(idx):
            raise InputError(
                f"ActuatorGroup {self.name!r}: indices must be distinct and >= 0, got {idx}"
            )
        object.__setattr__(self, "indices", idx)
        for key in ("limit_deg", "rate_limit_deg"):  # a rate limit may be None (none)
            if key == "limit_deg" or self.rate_limit_deg is not None:
                value = check_real(f"{self.name} {key}", getattr(self, key), lo=0.0, lo_open=True)
                object.__setattr__(self, key, value)
        trim = np.asarray(self.trim_deg, dtype=float)
        if trim.shape != (3,) or not np.all(np.isfinite(trim)):
            raise InputError(
                f"ActuatorGroup {self.name!r}: trim_deg must be 3 finite numbers "
                f"(trim_0, trim_c, trim_s), got {self.trim_deg!r}"
            )
        object.__setattr__(self, "trim_deg", tuple(float(t) for t in trim))
        rip = check_real(f"{self.name} ripple", self.ripple, lo=0.0, hi=1.0, hi_open=True)
        object.__setattr__(self, "ripple", rip)

    @classmethod
    def for_actuator(cls, name: str, position: int, limit_deg: float, **kwargs) -> ActuatorGroup:
        """Group for the ``position``-th actuator (0-based) in ``u``: ``slice(6p, 6p + 6)``.

        Parameters
        ----------
        name : str
            Group name.
        position : int
            0-based actuator position p in ``u`` (its six entries are ``6p .. 6p + 5``).
        limit_deg : float
            Blade-deflection limit (degrees), > 0.
        **kwargs
            ``rate_limit_deg``, ``trim_deg`` and ``ripple`` (see :class:`ActuatorGroup`).

        Returns
        -------
        ActuatorGroup
        """
        if not isinstance(position, int | np.integer) or position < 0:
            raise InputError(f"position must be an int >= 0, got {position!r}")
        return cls(name, tuple(range(6 * position, 6 * position + 6)), limit_deg, **kwargs)

    @property
    def trim_peak_deg(self) -> float:
        """``max_psi |trim(psi)| = |trim_0| + hypot(trim_c, trim_s)`` (same for every blade)."""
        t0, tc, ts = self.trim_deg
        return abs(t0) + math.hypot(tc, ts)


def group_peaks(v, groups, n_blades: int, n_harmonic: int) -> dict[str, float]:
    """Steady peak blade deflection of every actuator group (trim included).

    Parameters
    ----------
    v : array_like, shape (2m,)
        Position (or command) harmonic vector (degrees); each group reads its six entries.
    groups : sequence of ActuatorGroup
        The groups (indices into ``v``, trims).
    n_blades : int
        Number of blades.
    n_harmonic : int
        HHC harmonic N (per rev).

    Returns
    -------
    dict of str to float
        Group name -> ``max_{blades, psi} |delta|`` (degrees,
        :func:`hhc.core.bladeframe.peak_blade_deflection`).
    """
    v = np.asarray(v, dtype=float)
    return {
        g.name: float(
            peak_blade_deflection(v[list(g.indices)], n_blades, n_harmonic, trim=g.trim_deg)
        )
        for g in groups
    }


def limiter_bounds(frame, u) -> dict[str, dict[str, float]]:
    """What a limiter's bound says of a command, per actuator group.

    The steady limiters (:class:`ClippedHHCAllocator`, the convex allocation) keep
    ``peak + eps x S`` within their group limit, ``peak`` the steady blade peak of the
    positions ``P u`` (trim included), ``S`` the sum of their blade amplitudes
    (:func:`amplitude_sum`) and ``eps`` the hold ripple; the group limit is the blade limit
    less what transients and probing must leave free.  At few steps per revolution ``eps``
    is large (0.60 for a 10/rev servo at 12 steps, 0.07 at 24) and the bound far above the
    blade's actual peak: a limiter at its bound may hold the command well below the limit.

    Parameters
    ----------
    frame : PositionFrame
        The limiter (its position map and groups, limits as the limiter uses them).
    u : array_like, shape (2m,)
        Command harmonic vector (degrees).

    Returns
    -------
    dict of str to dict
        Group name -> ``{"bound_deg", "steady_peak_deg", "amplitude_sum_deg", "ripple",
        "limit_deg"}`` (the limiter's own limit, degrees).
    """
    v = frame.positions(u)
    out = {}
    for g in frame.groups:
        vg = v[list(g.indices)]
        peak = float(peak_blade_deflection(vg, frame.n_blades, frame.n_harmonic, trim=g.trim_deg))
        S = float(amplitude_sum(vg))
        out[g.name] = {
            "bound_deg": peak + g.ripple * S,
            "steady_peak_deg": peak,
            "amplitude_sum_deg": S,
            "ripple": float(g.ripple),
            "limit_deg": float(g.limit_deg),
        }
    return out


#: a steady limiter is at its bound when the bound reaches this share of its limit
AT_BOUND = 0.99
#: headroom (share of the limit) below which a held command is not noted
NOTE_HEADROOM = 0.05


def limiter_headroom(
    allocator, transition, u, peaks, limits, steps_per_rev: int
) -> tuple[dict[str, float] | None, str | None]:
    """Which limiter held a run's final command below its blade limit, and by how much.

    A group is *held* when the steady limiter's bound of the final command (``allocator``, a
    :class:`PositionFrame`: :func:`limiter_bounds`) is at its limit (:data:`AT_BOUND`) or the
    transition governor shortened the last update's step of that group
    (:attr:`TransitionGovernor.last_fraction` < 1).  Its headroom is the blade limit less the
    run's peak deflection at every instant.  The note names the limiter, the headroom and
    why: at few steps per revolution both bounds are conservative (the hold ripple ``eps``
    between samples and the switching envelope of a step), so the command can be held far
    below what the limits allow (issue 18: at 12 steps per revolution ``hhc-clipped`` and
    ``allocation`` reach about 50 % with peaks of 1.7 of 5 deg, plain ``hhc`` 100 %).

    Parameters
    ----------
    allocator : object
        The controller's allocator (a :class:`PositionFrame` limiter, or anything else).
    transition : TransitionGovernor or None
        The controller's transition governor.
    u : array_like, shape (2m,)
        The final command without probing (degrees).
    peaks, limits : mapping of str to float
        The run's peak blade deflection at every instant and the blade limits per group
        (degrees).
    steps_per_rev : int
        The simulation's steps per revolution (for the note).

    Returns
    -------
    held : dict of str to float, or None
        Group -> headroom [deg] of the held groups (empty: none held); ``None`` when the
        controller has no limiter.
    note : str or None
        One sentence per held group whose headroom exceeds :data:`NOTE_HEADROOM` of its limit.
    """
    steady = isinstance(allocator, PositionFrame)
    if not steady and not isinstance(transition, TransitionGovernor):
        return None, None
    bounds = limiter_bounds(allocator, u) if steady else {}
    fractions = transition.last_fraction if isinstance(transition, TransitionGovernor) else {}
    held: dict[str, float] = {}
    notes = []
    for g, limit in limits.items():
        b = bounds.get(g)
        at_bound = b is not None and b["bound_deg"] >= AT_BOUND * b["limit_deg"]
        lam = float(fractions.get(g, 1.0))
        if not (at_bound or lam < 1.0):
            continue
        head = float(limit) - float(peaks[g])
        held[g] = head
        if head <= NOTE_HEADROOM * float(limit):
            continue
        why = []
        if b is not None and at_bound:
            why.append(
                f"the steady limiter is at its bound ({b['steady_peak_deg']:.3g} deg steady "
                f"peak + hold ripple {b['ripple']:.2f} x {b['amplitude_sum_deg']:.3g} deg of "
                f"blade amplitudes = {b['bound_deg']:.3g} of {b['limit_deg']:.3g} deg)"
            )
        if lam < 1.0:
            why.append(
                f"the transition governor shortened the last step to {lam:.3g} of it "
                f"({transition.limited_count} updates shortened)"
            )
        notes.append(
            f"{g}: a limiter held the command {head:.3g} deg below the {float(limit):g} deg "
            f"limit (peak {float(peaks[g]):.3g} deg): {' and '.join(why)}; these bounds of the "
            f"motion between samples are conservative at {steps_per_rev} steps per revolution"
            " -- more steps per revolution let the command reach what the limit allows."
        )
    return held, " ".join(notes) or None


class PositionFrame:
    """Actuator groups seen through a position map: the positions ``v = P u`` of the commands
    (``P = None``: the identity), and their steady peaks per group.

    Attributes
    ----------
    P : numpy.ndarray, shape (2m, 2m), or None
        Position map (:meth:`hhc.core.discrete.DiscretePlant.position_map`).
    groups : tuple of ActuatorGroup
        The actuator groups (indices into the harmonic vector).
    n_blades, n_harmonic : int
        Blades and HHC harmonic N.
    """

    def _frame(self, P, groups, n_blades: int, n_harmonic: int) -> None:
        self.P = None if P is None else np.asarray(P, dtype=float)
        self.groups = tuple(groups)
        self.n_blades, self.n_harmonic = int(n_blades), int(n_harmonic)

    def positions(self, u) -> np.ndarray:
        """The positions ``P u`` of the command ``u`` (2m,), degrees.

        Parameters
        ----------
        u : array_like, shape (2m,)
            Command harmonic vector (degrees).

        Returns
        -------
        numpy.ndarray, shape (2m,)
        """
        u = np.asarray(u, dtype=float)
        return u if self.P is None else self.P @ u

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
        return group_peaks(self.positions(u), self.groups, self.n_blades, self.n_harmonic)


class ClippedHHCAllocator(Allocator, PositionFrame):
    """Naive limiting of the fixed-gain T-matrix HHC (the ``hhc-clipped`` controller).

    ``solve(z, u, T)`` computes the unconstrained HHC optimum ``u + du*`` with
    ``du* = -(T' Wz T + Wu + Wdu)^-1 (T' Wz z + Wu u)`` (the fixed-gain law of
    :class:`~hhc.controllers.TMatrixController`); then, for each actuator group whose steady peak
    blade deflection (positions ``P u``, :func:`hhc.core.bladeframe.peak_blade_deflection`, trim
    included, plus the hold ripple ``eps x`` :func:`amplitude_sum` of a group with a ripple)
    exceeds its limit, scales that group's harmonics down until it equals the limit (the trim
    is not scaled); with several groups the scaled group is held there and the others
    re-optimised.  A second candidate, the HHC cost's minimiser with each group's blade
    amplitudes bounded where its peak reaches the limit, scaled exactly to the limits, is
    formed too, and the candidate of lower HHC cost is applied (:meth:`solve`).  It returns
    ``(clipped - u, 'optimal')``; ``clip_count`` counts the updates that clipped.  The scaled
    command keeps the *direction* of the unconstrained optimum, which is not the best command
    within the limit where T is ill-conditioned; the bounded one changes it.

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
        self._frame(P, groups, n_blades, n_harmonic)
        self.P_inv = None if self.P is None else np.linalg.inv(self.P)
        self._gain_T: np.ndarray | None = None
        self._gain: tuple[np.ndarray, np.ndarray] | None = None
        self.clip_count = 0
        self.last_status: str | None = None
        self._peak = BladePeak.of(self.n_blades, self.n_harmonic)

    def _gains(self, T: np.ndarray):
        if self._gain_T is None or not np.array_equal(T, self._gain_T):
            self._gain = optimal_gain(T, self.weights)
            self._gain_T = T.copy()
        return self._gain

    def _group_scale(self, g, vg) -> float:
        """The factor in [0, 1] that brings one group's positions ``vg`` (6,) within its limit
        (1: within it already); the trim is not scaled."""
        amps = float(amplitude_sum(vg))
        rip = g.ripple * amps
        # the peak is at most the trim's plus the three blade harmonics' amplitudes: within
        # the limit with the ripple, that bound settles it without the peak search
        if g.trim_peak_deg + amps + rip <= g.limit_deg:
            return 1.0
        peak = float(peak_blade_deflection(vg, self.n_blades, self.n_harmonic, trim=g.trim_deg))
        if peak + rip <= g.limit_deg:
            return 1.0
        free = g.limit_deg - g.trim_peak_deg
        dyn = float(peak_blade_deflection(vg, self.n_blades, self.n_harmonic)) + rip
        # the peak of trim + s * dynamic, plus the ripple eps * s * amplitudes, is
        # <= trim peak + s * (dynamic peak + eps * amplitudes) = limit
        return max(0.0, free) / dyn if dyn > 0 else 0.0

    def _limit_scale(self, g, vg) -> float:
        """The factor (any size) that takes one group's dynamic positions ``vg`` to its limit,
        ``(limit - trim peak) / (dynamic peak + eps x amplitude sum)``."""
        rip = g.ripple * float(amplitude_sum(vg))
        dyn = float(self._peak(vg, (0.0, 0.0, 0.0))) + rip
        return max(0.0, g.limit_deg - g.trim_peak_deg) / dyn if dyn > 0 else 1.0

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
        v = self.positions(u).copy()
        clipped = False
        for g in self.groups:
            idx = list(g.indices)
            s = self._group_scale(g, v[idx])
            if s < 1.0:
                v[idx] = s * v[idx]
                clipped = True
        if not clipped:
            return u
        self.clip_count += 1
        return v if self.P_inv is None else self.P_inv @ v

    def _constrained_target(self, H, grad, u, fixed_idx, fixed_v) -> np.ndarray:
        """The command ``u + du`` minimising the HHC cost ``du' H du / 2 + grad' du`` with the
        positions ``fixed_idx`` held at ``fixed_v`` (``(P (u + du))[fixed_idx] = fixed_v``),
        from the KKT system of the equality-constrained quadratic."""
        n = u.size
        P = np.eye(n) if self.P is None else self.P
        A = P[fixed_idx]
        b = np.asarray(fixed_v) - A @ u
        kkt = np.block([[H, A.T], [A, np.zeros((A.shape[0], A.shape[0]))]])
        sol = np.linalg.solve(kkt, np.concatenate([-grad, b]))
        return u + sol[:n]

    def _held_target(self, H, grad, u, v, held_groups=()) -> np.ndarray:
        """Positions of the held-and-re-optimised command from the positions ``v``: the groups
        ``held_groups`` and every group over its limit (scaled down to it) are held, the others
        re-optimised for the same cost with the held positions fixed; a re-optimised group
        over its limit is scaled and held in turn."""
        v = np.array(v, dtype=float)
        for g in held_groups:  # exactly at the limit (an active bound: the cost wants more)
            idx = list(g.indices)
            v[idx] *= self._limit_scale(g, v[idx])
        held: list[int] = [i for g in held_groups for i in g.indices]
        held_v: list[float] = list(v[held])
        free = [g for g in self.groups if g not in held_groups]
        first = bool(held)
        while free:
            over = [(g, self._group_scale(g, v[list(g.indices)])) for g in free]
            over = [(g, s) for g, s in over if s < 1.0]
            if not over and not first:
                break
            first = False
            for g, s in over:
                idx = list(g.indices)
                held += idx
                held_v += list(s * v[idx])
                free.remove(g)
            if not free:
                v[held] = held_v
                break
            v = self.positions(self._constrained_target(H, grad, u, held, held_v))
            v[held] = held_v  # exact, not up to the solve's round-off
        return v

    def _blade_maps(self, n: int) -> list[np.ndarray]:
        """Per group the map (6, 2m) of a command to its blade (N-1), N, (N+1)/rev cos/sin."""
        P = np.eye(n) if self.P is None else self.P
        R = rotating_frame_matrix()
        return [R @ P[list(g.indices)] for g in self.groups]

    def _multiplier_target(self, H, grad, u, target) -> tuple[np.ndarray, list] | None:
        """Positions of the jointly allocated command (:meth:`solve`) and the groups whose
        bound is active, or ``None`` where a group's trim leaves it no room or the Newton
        system is singular (the held command is then used).

        The HHC cost ``du' H du / 2 + grad' du`` plus ``mu_g / 2 x`` a quadratic majorant of
        each group's squared amplitude sum ``S_g^2`` (iteratively reweighted, tight at the
        current command: ``S^2 <= sum_k A_k^2 S / A_k``) is minimised in closed form; the
        multipliers ``mu_g >= 0`` are found by Newton's method (projected on ``mu >= 0``) so
        that every active group meets ``S_g = b_g``, the amplitude sum at which its steady
        peak plus ripple equals its limit (``b_g = (limit - trim peak) / (kappa_g + eps_g)``,
        ``kappa_g`` the exact peak per amplitude sum at the current command, re-evaluated
        ``_OUTER`` times).  At convergence this is the KKT point of the cost with the
        amplitude-sum bounds, the convex allocation's problem with each peak modelled as
        ``kappa_g S_g``."""
        n = u.size
        maps = self._blade_maps(n)
        G = len(self.groups)
        free_room = np.array([g.limit_deg - g.trim_peak_deg for g in self.groups])
        if np.any(free_room <= 0.0):
            return None
        eps = np.array([g.ripple for g in self.groups])
        Hs = 0.5 * (H + H.T)
        mu = np.zeros(G)
        x = np.asarray(target, dtype=float)

        def amplitudes(x):
            c = [(M @ x).reshape(3, 2) for M in maps]
            A = [np.hypot(ci[:, 0], ci[:, 1]) for ci in c]
            return c, A

        def kappas(x):
            v = self.positions(x)
            out = np.empty(G)
            for k, g in enumerate(self.groups):
                vg = v[list(g.indices)]
                S = float(amplitude_sum(vg))
                dyn = float(self._peak(vg, (0.0, 0.0, 0.0))) if S > 0 else 0.0
                out[k] = dyn / S if S > 0 else 1.0
            return out

        kappa = None
        for _ in range(self._OUTER):
            k_new = kappas(x)
            if kappa is not None and np.all(np.abs(k_new - kappa) <= self._TOL * kappa):
                break  # the peak per amplitude sum has settled
            kappa = k_new
            bound = free_room / (kappa + eps)
            for _ in range(self._NEWTON):
                c, A = amplitudes(x)
                S = np.array([a.sum() for a in A])
                Q = []
                for k in range(G):  # the majorant, tight at x (weights S / A_k)
                    a = np.maximum(A[k], 1e-12 * S[k])
                    w = S[k] / a if S[k] > 0 else np.ones(3)
                    Q.append(maps[k].T @ (np.repeat(w, 2)[:, None] * maps[k]))
                active = [k for k in range(G) if mu[k] > 0 or S[k] > bound[k]]
                r = (S - bound)[active] / bound[active]
                if not active or np.abs(r).max() < self._TOL:
                    break
                Amat = Hs + sum(mu[k] * Q[k] for k in range(G))
                # dS_g/dmu_h = -grad_x(S_g)' Amat^-1 Q_h x: Newton on S_g(mu) = b_g, mu >= 0
                gS = np.array(
                    [maps[k].T @ (c[k] / np.maximum(A[k], 1e-300)[:, None]).ravel() for k in active]
                )
                sol = np.linalg.solve(Amat, np.column_stack([Q[h] @ x for h in active]))
                J = -(gS @ sol) / bound[active][:, None]
                try:
                    step = np.linalg.solve(J, -r)
                except np.linalg.LinAlgError:
                    return None
                for i, k in enumerate(active):
                    cap = 20.0 * mu[k] if mu[k] > 0 else math.inf
                    mu[k] = min(max(0.0, mu[k] + step[i]), cap)
                Amat = Hs + sum(mu[k] * Q[k] for k in range(G))
                x = u + np.linalg.solve(Amat, -(grad + sum(mu[k] * Q[k] @ u for k in range(G))))
        return self.positions(x), [g for k, g in enumerate(self.groups) if mu[k] > 0]

    #: most evaluations of the peak per amplitude sum, Newton steps per evaluation, and the
    #: relative tolerance of both (the active groups are then scaled exactly to their limits,
    #: so the tolerance sets the direction of the command only)
    _OUTER, _NEWTON, _TOL = 5, 20, 1e-3

    def solve(self, z_meas, u_curr, T) -> tuple[np.ndarray, str]:
        """The unconstrained HHC increment, limited group by group; on several groups the
        limited command is allocated jointly.

        The unconstrained optimum ``u + du*`` is computed first and returned when every group
        is within its limit.  Otherwise two commands within every limit are formed and the one
        of lower HHC cost (on the model) is returned:

        * *held*: a group over its limit is scaled down to it (its positions keep their
          direction) and held there; the groups within their limits are re-optimised for the
          same cost with the held positions fixed (an equality-constrained quadratic), so
          that they make up what the held group cannot give; a re-optimised group that now
          exceeds its limit is scaled and held in turn (with one group: the group-wise scaling
          of :meth:`clip`);
        * *joint*: the minimiser of the cost with every group's blade amplitude sum bounded
          where its peak plus ripple reaches its limit (:meth:`_multiplier_target`, Newton on
          the multipliers; the peak per amplitude sum taken from the command), scaled exactly
          to the limits.  It moves the load between the groups, which the held command cannot:
          at 0.9 x capacity on ``both`` with the exact model the held command settles at
          82.8-91.9 %, the joint one at 96.4-99.0 % (the convex allocation 97-99.9 %); on one
          ill-conditioned group it turns the command away from the weak direction (the H-34's
          servoflap at mu = 0.3, cond T = 15: 73.0 % -> 92.7 % at 0.9 x capacity).

        Scaling the groups independently and leaving the others at the unconstrained optimum
        settles well short of the authority on several groups (76-88 % on ``both`` at 0.8-0.9
        x capacity).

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
            Limited command minus ``u_curr`` (degrees).
        status : str
            Always ``'optimal'``.
        """
        T = np.asarray(T, dtype=float)
        u = np.asarray(u_curr, dtype=float)
        z = np.asarray(z_meas, dtype=float)
        K, Ku = self._gains(T)
        target = u - (K @ z + Ku @ u)
        self.last_status = "optimal"
        v0 = self.positions(target)
        if all(self._group_scale(g, v0[list(g.indices)]) >= 1.0 for g in self.groups):
            return target - u, "optimal"
        Wz, Wu, _ = self.weights.matrices(*T.shape)
        grad = T.T @ Wz @ z + Wu @ u
        H = self.weights.hessian(T)
        candidates = [self._held_target(H, grad, u, v0)]
        joint = self._multiplier_target(H, grad, u, target)
        if joint is not None and np.all(np.isfinite(joint[0])):
            # the active groups scaled exactly to their limits and held, the others
            # re-optimised with them fixed (as in the held command)
            candidates.append(self._held_target(H, grad, u, joint[0], joint[1]))

        def cost(v):
            du = (v if self.P_inv is None else self.P_inv @ v) - u
            return float(du @ H @ du / 2 + grad @ du)

        v = min(candidates, key=cost)
        self.clip_count += 1
        return (v if self.P_inv is None else self.P_inv @ v) - u, "optimal"


class TransitionGovernor(PositionFrame):
    """Shortens an HHC step so that every blade stays within its limit at every instant.

    :class:`~hhc.controllers.TMatrixController` (``transition=``) calls :meth:`fraction` with the
    applied command ``u_old`` and the candidate ``u_new`` of an update (relaxation and probing
    included) and applies ``u_old + lam (u_new - u_old)`` group by group, ``lam`` the largest
    step fraction in [0, 1] for which the bound below stays within the limit.

    The argument (one actuator group; positions ``v = P u``; time ``t`` from the update, at a
    revolution start; ``tau = t mod h``).  The servos are settled at ``v_old`` (updates are a
    revolution or more apart; what earlier updates leave is bounded by ``r`` below).  By
    linearity and because every MBC channel has the same servo, the blade deflection is
    *exactly* ``delta(t) = trim + Re{omega(tau) [Z_old(t) + s(t) Z_d(t)]}``, with ``Z_v`` the
    complex blade signal of ``v`` (``Re Z_v + trim = p_v`` the ideal N/rev deflection,
    ``|Z_v| <= S(v)`` the sum of blade amplitudes, :func:`amplitude_sum`), ``d = v_new - v_old``
    and ``omega``, ``s`` the servo's hold ripple and switching envelope
    (:class:`hhc.core.intersample.HoldEnvelope`).  With ``sigma = clip(Re s, 0, 1)``:

        Z_old + s Z_d = (1 - sigma) Z_old + sigma Z_new + (s - sigma) Z_d,

    so, since ``trim + Re{omega Z_v} = p_v + Re{(omega - 1) Z_v}`` and ``|omega - 1| <= eps``,

        |delta(t)| <= (1 - sigma) B_old(t) + sigma F_new + (1 + eps) e(t) S(d) + r,

    where ``F_v = max_t |p_v| + eps S(v)`` bounds the steady continuous peak,
    ``B_old(t) = max_blades |p_old(t)| + eps S(v_old) <= F_old`` and ``e = |s - sigma|``.  On
    each interval ``I_i`` of the envelope's window a row ``(a, c)`` (``sigma <= a``,
    ``e <= (c / a) sigma``) gives
    ``|delta| <= max(b_i, (1 - a) b_i + a F_new + c (1 + eps) S(d)) + r`` (the first where
    ``F_new < b_i``, as ``sigma -> 0``) with
    ``b_i = min(F_old, sup_{I_i} B_old)``, evaluated at 9 instants of ``I_i`` plus the
    interpolation error ``spacing^2 / 8 x D^2 max|p_old|`` (Bernstein: ``|p''| <= D^2 max|p|``
    for the trigonometric polynomial ``p`` of degree ``D = N + 1``); after the window
    ``|delta| <= F_new + (1 + eps) tail S(d) + r``.  Earlier updates, each a revolution or more
    old with a step ``S <= 2 sqrt(6) (limit + max|trim|)`` (Parseval), leave
    ``r <= (1 + eps) 2 sqrt(6) (limit + max|trim|) remnant``.

    For the shortened step ``lam d``: ``S = lam S(d)`` and ``F(v_old + lam d)`` is evaluated
    exactly (the peak of the trigonometric polynomial, plus ``eps S``).  Every bound is convex
    in ``lam`` (``F`` is a maximum of affine functions), so the admissible fractions form an
    interval ``[0, lam*]``: the whole step is taken when it is admissible, otherwise the
    largest admissible of ``k / 32``.  The steady limiters (ripple included) keep
    ``F_old <= limit - r``, so ``lam = 0`` (no step) is always admissible and the step
    ``u_old -> u_old + lam (u_new - u_old)`` keeps ``|delta(t)| <= limit`` at every instant
    until the next update.  Exact: the decomposition and ``F``; bounds: ``|Z| <= S``, the ripple
    ``eps``, the envelope's interval bounds and ``b_i``.  It costs no steady authority: the
    bounds exceed the steady ones in proportion to the step ``S(d)``, which vanishes as the
    loop converges.  What it costs is speed where a step must run along a limit: at
    ``alpha = 1`` a drifting disturbance beyond capacity is tracked less closely (the bound is
    blind to the sign of the transient's quadrature part).

    Parameters
    ----------
    P : array_like, shape (2m, 2m), or None
        Position map (:meth:`hhc.core.discrete.DiscretePlant.position_map`); ``None``: the
        identity.
    groups : sequence of ActuatorGroup
        The actuator groups with their full limits, trims and hold ripples
        (:func:`actuator_groups` with ``steps_per_rev``).
    n_blades : int
        Number of blades.
    n_harmonic : int
        HHC harmonic N (per rev).
    envelopes : mapping of str to HoldEnvelope
        Each group's servo envelope at the simulation's steps per revolution
        (:func:`group_envelopes`).

    Attributes
    ----------
    limited_count : int
        Updates whose step was shortened.
    """

    _POINTS = 9  # instants per interval for the old command's deflection
    _GRID = 32  # step fractions tried when the whole step is not admissible
    _SAMPLES = 256  # azimuths of the peaks' upper bounds: sec(pi (N + 1) / 256), 0.12 % at N = 3

    def __init__(self, P, groups, n_blades: int, n_harmonic: int, envelopes) -> None:
        self._frame(P, groups, n_blades, n_harmonic)
        missing = [g.name for g in self.groups if g.name not in envelopes]
        if missing:
            raise InputError(f"TransitionGovernor: no hold envelope for group(s) {missing}")
        self.envelopes = {g.name: envelopes[g.name] for g in self.groups}
        for g in self.groups:
            env = self.envelopes[g.name]
            if not math.isfinite(env.remnant) or not math.isfinite(env.tail):
                raise InputError(
                    f"TransitionGovernor: the {g.name} servo does not settle within the "
                    "envelope's horizon; no transition bound"
                )
            if abs(env.ripple - g.ripple) > 1e-12:
                raise InputError(
                    f"TransitionGovernor: group {g.name} ripple {g.ripple} differs from its "
                    f"envelope's {env.ripple}; build both at the same steps per revolution"
                )
        self.limited_count = 0
        self.last_fraction: dict[str, float] = {}
        #: each group's entries of the command, as an index array (the same entries as
        #: ``list(g.indices)``, without the list's conversion on every call)
        self._index = {g.name: np.array(g.indices, dtype=np.intp) for g in self.groups}
        # per group: the old command's deflection at 9 instants of every interval, as a linear
        # map of its harmonics and trim, (nb, I, 9, 6) and (nb, I, 9, 3)
        self._maps = {}
        # per group: what the whole-step tests use of the envelope's rows (max(1 - a, 0), a,
        # c, the interval of each) and the remnant r
        self._clear: dict[str, tuple] = {}
        for g in self.groups:
            env = self.envelopes[g.name]
            self._maps[g.name] = _interval_maps(
                env.edges.tobytes(), self.n_blades, self.n_harmonic, self._POINTS
            )
            a, c = env.rows[:, 1], env.rows[:, 2]
            i = env.rows[:, 0].astype(int)
            self._clear[g.name] = (np.maximum(1 - a, 0), a, c, i, self.remnant_deg(g))
        # (applied command, {group: (bound of its F, whether it is the exact F)})
        self._next: tuple | None = None
        # every blade's deflection at _SAMPLES azimuths, as maps of (v, trim): upper bounds of
        # the peaks by sampling_error_factor
        self._samples = _sample_maps(self.n_blades, self.n_harmonic, self._SAMPLES)
        self._peak = BladePeak.of(self.n_blades, self.n_harmonic)

    def remnant_deg(self, g) -> float:
        """The bound r [deg] of what updates a revolution or more old leave (class docstring).

        Parameters
        ----------
        g : ActuatorGroup
            One of :attr:`groups`.

        Returns
        -------
        float
        """
        env = self.envelopes[g.name]
        return (1 + g.ripple) * 2 * math.sqrt(6) * (g.limit_deg + g.trim_peak_deg) * env.remnant

    def _old_terms(self, g, v_old, F_old=None):
        """(F_old, S(v_old), b (I,)) of one group (class docstring); ``F_old`` when a bound is
        known (carried from the last applied step)."""
        N, eps = self.n_harmonic, g.ripple
        S_old = float(amplitude_sum(v_old))
        if F_old is None:
            F_old = float(self._peak(v_old, g.trim_deg)) + eps * S_old
        H, Tm, spacing = self._maps[g.name]
        d = np.abs(H @ v_old + Tm @ np.asarray(g.trim_deg))  # (nb, I, 9)
        p_max = float(d.max())
        # interpolation error between instants (Bernstein: |p''| <= D^2 max|p|), with
        # max|p| <= grid max / (1 - spacing^2 D^2 / 8)
        kappa = spacing**2 / 8 * (N + 1) ** 2
        pad = kappa * min(F_old, p_max / (1.0 - kappa)) if kappa < 1 else math.inf
        b = np.minimum(F_old, d.max(axis=(0, 2)) + pad + eps * S_old)
        return F_old, S_old, b

    def _steady(self, g, v) -> np.ndarray:
        """F = peak + eps S of the commands v (..., 6) (exact peaks)."""
        return self._peak(v, g.trim_deg) + g.ripple * amplitude_sum(v)

    def _bounds(self, g, F_old, b, F_lam, lam, S_d) -> np.ndarray:
        """Bounds (L, J) of the peak (without r) over the transition of the steps lam (L,) with
        steady bounds F_lam (L,): the intervals' b_i, the rows, the tail."""
        env = self.envelopes[g.name]
        w = (1 + g.ripple) * S_d * np.asarray(lam, dtype=float)[:, None]
        F = np.asarray(F_lam, dtype=float)[:, None]
        i, a, c = env.rows[:, 0].astype(int), env.rows[:, 1], env.rows[:, 2]
        rows = (1 - a) * b[i] + a * F + c * w
        return np.concatenate([np.broadcast_to(b, (F.shape[0], b.size)), rows, F + env.tail * w], 1)

    def peak_bound(self, u_old, u_new) -> dict[str, float]:
        """Bound of every blade's deflection at every instant after the step u_old -> u_new.

        Parameters
        ----------
        u_old : array_like, shape (2m,)
            The settled command harmonic vector (degrees).
        u_new : array_like, shape (2m,)
            The new one, applied from the update on.

        Returns
        -------
        dict of str to float
            Group name -> bound [deg] of ``max_t max_blades |delta(t)|`` until the next update
            (trim included), when ``u_old`` was reached by steps within this bound.
        """
        v_old, v_new = self.positions(u_old), self.positions(u_new)
        out = {}
        for g in self.groups:
            idx = list(g.indices)
            F_old, _, b = self._old_terms(g, v_old[idx])
            F_new = self._steady(g, v_new[idx])
            S_d = float(amplitude_sum(v_new[idx] - v_old[idx]))
            bounds = self._bounds(g, F_old, b, [F_new], [1.0], S_d)
            out[g.name] = float(bounds.max()) + self.remnant_deg(g)
        return out

    def _whole_step_clear(self, g, vo, d) -> bool:
        """Whether the whole step is admissible by amplitudes alone, before any exact peak.

        ``F_v <= max|trim| + (1 + eps) S(v)`` and ``0 <= b_i <= F_old``, so every bound of the
        class docstring is at most ``max(1 - a, 0) F_old + a F_new + c (1 + eps) S(d)`` on a
        row, ``F_old`` on an interval and ``F_new + tail (1 + eps) S(d)`` after the window,
        with those upper bounds of ``F``: within the limit, the exact bounds are too, and the
        exact computation would take the whole step (``lam = 1``) as well.
        """
        env, eps = self.envelopes[g.name], g.ripple
        S_old, S_new, S_d = amplitude_sum(np.array((vo, vo + d, d))).tolist()
        trim = g.trim_peak_deg
        F_old = trim + (1 + eps) * S_old
        F_new = trim + (1 + eps) * S_new
        w = (1 + eps) * S_d
        keep, a, c, _, remnant = self._clear[g.name]
        worst = max(F_old, F_new + env.tail * w, *(keep * F_old + a * F_new + c * w).tolist())
        return worst <= g.limit_deg - remnant

    def _steady_bound(self, g, v) -> float:
        """An upper bound of ``F = peak + eps S`` of one command ``v`` (6,) without its exact
        peak: the deflection of every blade at ``_SAMPLES`` equispaced azimuths times
        ``sampling_error_factor(N + 1, _SAMPLES)`` (the Bernstein-Szego bound of a
        trigonometric polynomial of degree ``N + 1`` by its samples), plus ``eps S(v)``."""
        Hs, Ts, factor = self._samples
        p = Hs @ v + Ts @ np.asarray(g.trim_deg, dtype=float)
        return factor * float(np.abs(p).max()) + g.ripple * float(amplitude_sum(v))

    def _bounds_clear(self, g, b, F_new, S_d) -> bool:
        """Whether the bounds of :meth:`_bounds` for the whole step hold with ``b`` and
        ``F_new`` upper bounds of the exact ones: each row's ``(1 - a) b_i`` taken as
        ``max(1 - a, 0) b_i`` (``b >= 0``), so every bound is at least the exact one and within
        the limit the exact computation takes the whole step too."""
        env = self.envelopes[g.name]
        keep, a, c, i, remnant = self._clear[g.name]
        w = (1 + g.ripple) * S_d
        worst = max(
            max(b.tolist()), F_new + env.tail * w, *(keep * b[i] + a * F_new + c * w).tolist()
        )
        return worst <= g.limit_deg - remnant

    def fraction(self, u_old, u_new) -> np.ndarray:
        """Step fraction per command entry that keeps every blade within its limit.

        Parameters
        ----------
        u_old : array_like, shape (2m,)
            The applied (settled) command harmonic vector (degrees).
        u_new : array_like, shape (2m,)
            The candidate command (degrees).

        Returns
        -------
        numpy.ndarray, shape (2m,)
            ``lam`` in [0, 1] for the entries of each group (1 outside every group).  When the
            old command is itself over a limit (no bound can hold) its group's ``lam`` is 1.
        """
        u_old = np.asarray(u_old, dtype=float)
        u_new = np.asarray(u_new, dtype=float)
        lam = np.ones(u_old.shape)
        v_old, v_new = self.positions(u_old), self.positions(u_new)
        nxt = self._next  # (array_equal without its wrappers: the same shape and every entry)
        known = {}
        if nxt is not None and nxt[0].shape == u_old.shape and bool((nxt[0] == u_old).all()):
            known = nxt[1]
        F_next = {}
        limited = False
        for g in self.groups:
            idx = self._index[g.name]
            vo = v_old[idx]
            d = v_new[idx] - vo
            if not d.any():
                self.last_fraction[g.name] = 1.0
                if g.name in known:
                    F_next[g.name] = known[g.name]
                continue
            if self._whole_step_clear(g, vo, d):
                self.last_fraction[g.name] = 1.0  # (F of the new command left to the next call)
                continue
            F_known, exact = known.get(g.name, (None, False))
            S_d = float(amplitude_sum(d))
            # the bounds with upper bounds of F (sampled peaks), before any exact peak
            F_ub = self._steady_bound(g, vo + d)
            F_old_ub = F_known if F_known is not None else self._steady_bound(g, vo)
            if self._bounds_clear(g, self._old_terms(g, vo, F_old_ub)[2], F_ub, S_d):
                self.last_fraction[g.name] = 1.0
                F_next[g.name] = (F_ub, False)
                continue
            F_old, _, b = self._old_terms(g, vo, F_known if exact else None)
            L = g.limit_deg - self.remnant_deg(g)
            F_new = float(self._steady(g, vo + d))
            f, F_f = 1.0, F_new
            if np.any(b > L + 1e-9 * g.limit_deg):
                pass  # the old command is over the limit: nothing to keep
            elif self._bounds(g, F_old, b, [F_new], [1.0], S_d).max() > L:
                # the largest step of a grid that keeps every bound (the admissible steps form
                # an interval [0, lam*]: the bounds are convex in lam), with F exact
                grid = np.arange(self._GRID, 0, -1) / self._GRID
                F_grid = self._steady(g, vo[None, :] + grid[:, None] * d[None, :])
                ok = self._bounds(g, F_old, b, F_grid, grid, S_d).max(axis=1) <= L
                f, F_f = (float(grid[ok][0]), float(F_grid[ok][0])) if ok.any() else (0.0, F_old)
            self.last_fraction[g.name] = f
            lam[idx] = f
            limited |= f < 1.0
            F_next[g.name] = (F_f, True)
        self.limited_count += limited
        # the command TMatrixController applies (same expression), with the bound of its F
        self._next = (u_old + lam * (u_new - u_old), F_next)
        return lam


@functools.lru_cache(maxsize=16)
def _sample_maps(n_blades: int, n_harmonic: int, k: int) -> tuple:
    """Every blade's deflection at ``k`` equispaced azimuths as maps of the harmonics (k nb, 6)
    and the trim (k nb, 3), with ``sampling_error_factor(N + 1, k)``: the same for every
    governor of a rotor's blade count and harmonic (read-only)."""
    psi = 2 * np.pi * np.arange(k) / k
    Hs = blade_deflection_histories(np.eye(6), n_blades, n_harmonic, psi)
    Ts = blade_deflection_histories(np.zeros((3, 6)), n_blades, n_harmonic, psi, trim=np.eye(3))
    Hs = np.ascontiguousarray(Hs.reshape(6, -1).T)
    Ts = np.ascontiguousarray(Ts.reshape(3, -1).T)
    Hs.flags.writeable = False
    Ts.flags.writeable = False
    return Hs, Ts, float(sampling_error_factor(n_harmonic + 1, k))


@functools.lru_cache(maxsize=16)
def _interval_maps(edges: bytes, n_blades: int, n_harmonic: int, k: int) -> tuple:
    """The old command's deflection at ``k`` instants of every interval of an envelope's window
    (``edges``, float64 bytes) as linear maps of its harmonics and trim, (nb, I, k, 6) and
    (nb, I, k, 3), and the spacing of the instants: the same for every governor of a servo
    (read-only)."""
    e = np.frombuffer(edges, dtype=np.float64)
    t = e[:-1, None] + np.diff(e)[:, None] * np.arange(k)[None] / (k - 1)
    H = blade_deflection_histories(np.eye(6), n_blades, n_harmonic, t)
    Tm = blade_deflection_histories(np.zeros((3, 6)), n_blades, n_harmonic, t, trim=np.eye(3))
    H, Tm = np.moveaxis(H, 0, -1), np.moveaxis(Tm, 0, -1)
    H.flags.writeable = False
    Tm.flags.writeable = False
    return H, Tm, float(np.max(np.diff(e))) / (k - 1)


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
