"""The actuator positions between samples: the exact intra-step response of the servos.

The actuators of :mod:`hhc.core.plant` are second-order servos, one per fixed-frame MBC
channel, driven by zero-order-held commands; nothing drives them but their commands (the rotor
does not feed back into them).  Their state between two samples is therefore an exact function
of their state at the sample and of the held command (psi-time, ``0 <= tau < h``):

    x_a(t_j + tau) = E(tau) x_a(t_j) + G(tau) v_j,
    E(tau) = expm(A_a tau),   G(tau) = int_0^tau expm(A_a s) ds B_a

(one augmented matrix exponential, :func:`intersample_maps`).  A plant whose N/rev commands are
applied as continuous sinusoids instead of held samples
(:meth:`hhc.core.discrete.PeriodicDiscretePlant.continuous_commands`) adds the quadrature term
``G_q(tau) w_j`` of the sinusoid, with ``w_j = -x_Nc sin N psi_j + x_Ns cos N psi_j``.

:class:`IntersampleMaps` holds these maps at ``points`` equispaced instants of every step and
turns the actuator states and commands at the samples into the positions at those instants;
:class:`RunDeflection` turns a simulated run's recorded states into the continuous blade deflection
and its peak (:attr:`hhc.core.results.SimulationResult.peak_deflection`).

The same response, for one servo channel and a unit complex N/rev command, gives the two
factors that keep the limits at every instant (:class:`HoldEnvelope`, :func:`hold_envelope`):
the hold's ripple ``omega(tau)`` (the steady position at ``t_j + tau`` is
``Re{g(0) omega(tau) e^{jNt}}``, ``omega = 1`` at the samples) and the switching envelope
``s(t)`` (switched on at ``t = 0`` from rest: ``Re{g(0) omega(tau) s(t) e^{jNt}}``).  Every MBC
channel of an actuator has the same servo, so both act on a whole actuator group alike; the
limiters (:mod:`hhc.controllers.limiters`, :mod:`hhc.controllers.allocation`) build their
bounds on them.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from hhc._memo import ObjectMemo
from hhc._validation import check_int, check_real
from hhc.errors import InputError

__all__ = [
    "DEFAULT_POINTS_PER_STEP",
    "REFINE_FACTOR",
    "ActuatorBlock",
    "HoldEnvelope",
    "IntersampleMaps",
    "PEAK_CANDIDATES",
    "RunDeflection",
    "actuator_block",
    "hold_envelope",
    "intersample_maps",
    "min_steps_per_rev",
    "padded_max",
]

#: exact sub-sample instants per control step of the continuous blade deflection
DEFAULT_POINTS_PER_STEP = 16
#: denser instants (this factor) in the steps around each revolution's peak
REFINE_FACTOR = 16


@dataclass(frozen=True)
class ActuatorBlock:
    """The actuators of a plant as their own LTI system (psi time).

    Parameters
    ----------
    A : numpy.ndarray, shape (na, na)
        Actuator state matrix (positions in rad, rates in rad per rad of azimuth).
    B : numpy.ndarray, shape (na, m)
        Input matrix of the commands [deg].
    C : numpy.ndarray, shape (m, na)
        Actuator positions [deg], in input order.
    states : numpy.ndarray of int, shape (na,)
        Where the actuator states sit in the plant state.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    states: np.ndarray


def actuator_block(plant, states) -> ActuatorBlock:
    """The actuator block of a plant (:class:`~hhc.core.plant.Plant` or a periodic plant).

    Parameters
    ----------
    plant : Plant or hhc.core.periodic.PeriodicPlant
        The plant.
    states : array_like of int
        Indices of the actuator states in the plant state
        (:attr:`hhc.core.discrete.DiscretePlant.actuator_states`).

    Returns
    -------
    ActuatorBlock

    Raises
    ------
    InputError
        If the actuator states are driven by other states (then the positions between samples
        would depend on the rotor, which no plant of this toolbox does).
    """
    act = np.asarray(states, dtype=int)

    def make() -> ActuatorBlock:
        block = _actuator_block(plant, act)
        for a in (block.A, block.B, block.C, block.states):
            a.flags.writeable = False  # shared by every user of the plant
        return block

    return _BLOCKS.get(plant, act.tobytes(), make)


#: actuator blocks by (plant id, states), while the plant lives: a periodic plant's block
#: costs an evaluation of its matrices, and every IntersampleMaps of a run (1, 16, 256
#: instants per step) and every run of a shared plant need the same one
_BLOCKS = ObjectMemo(None)


#: IntersampleMaps by actuator block (matrices and states), step, instants per step, hold and
#: harmonic, the most recently used last: the plants of a sweep or a comparison share their
#: actuators, and a run's continuous peaks need the maps at 16 and 256 instants per step
_MAPS: dict[tuple, IntersampleMaps] = {}
_MAPS_KEPT = 32


def _actuator_block(plant, act: np.ndarray) -> ActuatorBlock:
    source, rows = plant, act
    lti = _lti_states(plant, act)
    if lti is not None:  # a periodic plant: its servos are its LTI plant's (the same bits)
        source, rows = plant.lti, lti
    if hasattr(source, "A"):
        A, B = np.asarray(source.A), np.asarray(source.B)
    else:  # a periodic plant: the actuator block is the same at every azimuth
        M = source.matrices(np.zeros(1))
        A, B = M.A[0], M.B[0]
    rest = np.setdiff1d(np.arange(A.shape[0]), rows)
    if rest.size and np.any(A[np.ix_(rows, rest)]):
        raise InputError("the actuator states are driven by the rotor states; no exact hold map")
    return ActuatorBlock(
        A=A[np.ix_(rows, rows)].copy(),
        B=B[rows].copy(),
        C=np.asarray(plant.C_pos)[:, act].copy(),
        states=act.copy(),
    )


def _lti_states(plant, act: np.ndarray) -> np.ndarray | None:
    """Where a periodic plant's actuator states ``act`` sit in its LTI plant (the same
    servos, after the LTI rotor's states: :meth:`hhc.core.periodic.PeriodicPlant.of`), or None
    (an LTI plant, or states that are not the LTI plant's actuators).  Its matrices are
    constant: no evaluation of the periodic rotor at an azimuth."""
    lti = getattr(plant, "lti", None)
    if lti is None or not hasattr(lti, "A") or not act.size:
        return None
    nr = dict(lti.info.get("blocks", ())).get("rotor")
    nz = plant.n_rotor_states
    if nr is None or np.any(act < nz):
        return None
    rows = act - nz + nr
    if np.any(rows >= len(lti.state_names)):
        return None
    if [plant.state_names[i] for i in act] != [lti.state_names[i] for i in rows]:
        return None
    return rows


def intersample_maps(
    A, B, h: float, points: int, *, omega: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact maps from a sample to ``points`` equispaced instants ``tau_i = i h / points``.

    For x' = A x + B u(t_j + s) with ``u(t_j + s) = v cos(omega s) + w sin(omega s)`` (a held
    command for ``omega = 0``): ``x(t_j + tau_i) = E_i x(t_j) + G_i v + Gq_i w``, from the
    exponential of ``[[A, B, 0], [0, 0, omega I], [0, -omega I, 0]] tau`` (Van Loan).

    Parameters
    ----------
    A : array_like, shape (n, n)
        System matrix (per unit of psi).
    B : array_like, shape (n, m)
        Input matrix.
    h : float
        Step [rad of azimuth], > 0.
    points : int
        Instants per step, >= 1 (``tau_0 = 0`` is the sample itself).
    omega : float, optional
        Frequency of the input within the step (rad per rad); 0: zero-order hold.

    Returns
    -------
    E, G, Gq : numpy.ndarray
        Shapes (points + 1, n, n), (points + 1, n, m), (points + 1, n, m) at ``tau_0 = 0`` ..
        ``tau_points = h`` (the whole step); ``Gq`` is zero for a hold.

    Raises
    ------
    InputError
        If ``h`` is not positive or ``points`` not a positive integer.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    check_int("points (instants per step)", points, 1)
    check_real("step h", h, lo=0.0, lo_open=True)
    n, m = B.shape
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n], M[:n, n : n + m] = A, B
    M[n : n + m, n + m :] = omega * np.eye(m)
    M[n + m :, n : n + m] = -omega * np.eye(m)
    # exact recursion: F(tau_{i+1}) = F(d) F(tau_i) with F the augmented transition matrix;
    # entry ``points`` is the whole step (tau = h)
    Fd = scipy.linalg.expm(M * (h / points))
    F = np.empty((points + 1, n + 2 * m, n + 2 * m))
    F[0] = np.eye(n + 2 * m)
    for i in range(1, points + 1):
        F[i] = Fd @ F[i - 1]
    return F[:, :n, :n].copy(), F[:, :n, n : n + m].copy(), F[:, :n, n + m :].copy()


@dataclass(frozen=True)
class IntersampleMaps:
    """Actuator states at the samples and positions [deg] at exact instants between them.

    Build it with :meth:`of`.  :meth:`sample_states` runs the actuators over whole revolutions
    from their state at the start and the commands; :meth:`positions` gives the positions at
    ``t_j + i h / points``, ``i = 0..points-1``, from the states and commands at the samples.

    Parameters
    ----------
    block : ActuatorBlock
        The actuators.
    step : float
        Control step h [rad].
    points : int
        Instants per step.
    CE : numpy.ndarray, shape (points, m, na)
        ``C E(tau_i)``.
    CG : numpy.ndarray, shape (points, m, m)
        ``C G(tau_i)``.
    CGq : numpy.ndarray, shape (points, m, m), or None
        ``C Gq(tau_i)`` for continuous sinusoidal commands; ``None`` for held commands.
    Phi, Gamma : numpy.ndarray
        One step of the actuators, (na, na) and (na, m).
    Gamma_q : numpy.ndarray, shape (na, m), or None
        The quadrature command's part of one step (continuous commands only).
    harmonic : int
        The commands' harmonic N (per rev).
    """

    block: ActuatorBlock
    step: float
    points: int
    CE: np.ndarray
    CG: np.ndarray
    CGq: np.ndarray | None
    Phi: np.ndarray
    Gamma: np.ndarray
    Gamma_q: np.ndarray | None
    harmonic: int

    @classmethod
    def of(cls, dp, points: int = DEFAULT_POINTS_PER_STEP) -> IntersampleMaps:
        """The maps of a discretized plant.

        Parameters
        ----------
        dp : hhc.core.discrete.DiscretePlant
            The plant (held commands, or continuous ones for a periodic plant's
            :meth:`~hhc.core.discrete.PeriodicDiscretePlant.continuous_commands`).
        points : int, optional
            Instants per step (>= 1).

        Returns
        -------
        IntersampleMaps
        """
        block = actuator_block(dp.plant, dp.actuator_states)
        N = dp.plant.harmonic
        continuous = getattr(dp, "commands", "zoh") != "zoh"
        points = int(points)
        # the maps depend only on the actuators, the step and the hold: the plants of a sweep
        # over flap spans (and their actuator subsets) share them
        key = (
            tuple(a.tobytes() + bytes(str(a.shape), "ascii") for a in (block.A, block.B, block.C)),
            block.states.tobytes(),
            float(dp.dt),
            points,
            continuous,
            int(N),
        )
        kept = _MAPS.get(key)
        if kept is not None:
            _MAPS[key] = _MAPS.pop(key)  # the most recently used last
            return kept if kept.block is block else dataclasses.replace(kept, block=block)
        E, G, Gq = intersample_maps(
            block.A, block.B, dp.dt, points, omega=float(N) if continuous else 0.0
        )
        C = block.C
        maps = cls(
            block=block,
            step=dp.dt,
            points=points,
            CE=np.einsum("mn,ink->imk", C, E[:-1]),
            CG=np.einsum("mn,ink->imk", C, G[:-1]),
            CGq=np.einsum("mn,ink->imk", C, Gq[:-1]) if continuous else None,
            Phi=E[-1],
            Gamma=G[-1],
            Gamma_q=Gq[-1] if continuous else None,
            harmonic=N,
        )
        for a in (maps.CE, maps.CG, maps.CGq, maps.Phi, maps.Gamma, maps.Gamma_q):
            if a is not None:
                a.flags.writeable = False  # shared by every plant with these actuators
        while len(_MAPS) >= _MAPS_KEPT:
            _MAPS.pop(next(iter(_MAPS)))
        _MAPS[key] = maps
        return maps

    def quadrature(self, U, K: int) -> np.ndarray | None:
        """Quadrature commands ``w_j = -x_Nc sin N psi_j + x_Ns cos N psi_j`` (continuous
        commands only; ``None`` for held ones).

        Parameters
        ----------
        U : array_like, shape (R, 2m)
            Command harmonic vectors per revolution [deg].
        K : int
            Steps per revolution.

        Returns
        -------
        numpy.ndarray, shape (R, K, m), or None
        """
        if self.CGq is None:
            return None
        U = np.asarray(U, dtype=float)
        psi = self.step * np.arange(K)
        c, s = np.cos(self.harmonic * psi), np.sin(self.harmonic * psi)
        return -U[:, None, 0::2] * s[None, :, None] + U[:, None, 1::2] * c[None, :, None]

    def sample_states(self, xa0, v, w=None) -> np.ndarray:
        """Actuator states at every sample of R revolutions (exact recursion).

        Parameters
        ----------
        xa0 : array_like, shape (R, na)
            Actuator states at the start of each revolution.
        v : array_like, shape (R, K, m)
            Held commands of each step [deg].
        w : array_like, shape (R, K, m), optional
            Quadrature commands (continuous commands only).

        Returns
        -------
        numpy.ndarray, shape (R, K, na)
        """
        v = np.asarray(v, dtype=float)
        R, K, _ = v.shape
        xa = np.empty((R, K, self.Phi.shape[0]))
        x = np.asarray(xa0, dtype=float)
        PhiT, GamT = self.Phi.T, self.Gamma.T
        for j in range(K):
            xa[:, j] = x
            x = x @ PhiT + v[:, j] @ GamT
            if self.Gamma_q is not None and w is not None:
                x = x + w[:, j] @ self.Gamma_q.T
        return xa

    def positions(self, xa, v, w=None) -> np.ndarray:
        """Positions [deg] at the sub-sample instants.

        Parameters
        ----------
        xa : array_like, shape (..., na)
            Actuator states at the samples.
        v : array_like, shape (..., m)
            Commands held over the steps that start there [deg] (for continuous commands: their
            value at the sample).
        w : array_like, shape (..., m), optional
            Quadrature commands (continuous commands only).

        Returns
        -------
        numpy.ndarray, shape (..., points, m)
            Position at ``t_j + i h / points``.
        """
        xa, v = np.asarray(xa, dtype=float), np.asarray(v, dtype=float)
        P, m = self.points, self.CG.shape[1]
        out = xa @ self.CE.reshape(P * m, -1).T + v @ self.CG.reshape(P * m, m).T
        if self.CGq is not None and w is not None:
            out += np.asarray(w, dtype=float) @ self.CGq.reshape(P * m, m).T
        return out.reshape(*xa.shape[:-1], P, m)


# ---------------------------------------------------------------------------------------------
# hold ripple and switching envelope of one servo channel (the limiters' bounds)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class HoldEnvelope:
    """How far one servo's continuous response to held N/rev commands departs from the steady
    position harmonics, between samples and after a command update.

    Build it with :func:`hold_envelope`.  For a unit complex command harmonic held at K steps
    per revolution, the position at ``t = t_j + tau`` is in steady state
    ``Re{g(0) omega(tau) e^{jNt}}`` and, switched on at ``t = 0`` from rest,
    ``Re{g(0) omega(tau) s(t) e^{jNt}}`` (``g(0)``: the position map's gain at the samples):

    * ``omega(tau) = g(tau) e^{-jN tau} / g(0)`` is the hold's ripple factor (``omega = 1`` at
      the samples); ``ripple = sup |omega - 1|``;
    * ``s(t)`` is the switching envelope (``s(0) = 0``, ``s -> 1``).

    With ``sigma = clip(Re s, 0, 1)`` and ``e = |s - sigma|`` (the distance of ``s`` to the
    segment [0, 1]), each row ``(i, a, c)`` of ``rows`` states: on the interval
    ``[edges[i], edges[i + 1]]`` after an update, every instant has a ``sigma`` and ``e`` with
    ``(1 - sigma) b + sigma F + e S <= (1 - a) b + a F + c S`` whenever ``F >= b >= 0`` and
    ``S >= 0`` -- it comes from ``sigma <= a`` and ``e <= (c / a) sigma`` (``a = sup sigma``,
    ``c / a = sup e / sigma``), or, where ``Re s`` reaches 0 (a servo lagging the command by
    90 deg or more), from two rows with ``a`` the bounds of ``sigma`` and ``c = sup e``.  After
    the window ``|s - 1| <= tail``; ``remnant`` bounds
    ``sum_k sup_{[2 pi k, 2 pi (k + 1)]} |s - 1|`` (k >= 1), what earlier updates leave.
    Every bound is a maximum over 256 exact instants per step, each segment between two of them
    padded by half a spacing times 1.25 x the largest slope of it and its neighbours.

    Parameters
    ----------
    ripple : float
        ``sup_tau |omega(tau) - 1|``.
    edges : numpy.ndarray, shape (I + 1,)
        Interval edges [rad after the update], from 0.
    rows : numpy.ndarray, shape (J, 3)
        ``(interval index, a, c)`` per row (above).
    tail : float
        ``sup_{t >= edges[-1]} |s(t) - 1|``.
    remnant : float
        Bound of what earlier updates leave, per unit of their step (above).
    gain : complex
        ``g(0)``, the position per held command harmonic at the samples.
    """

    ripple: float
    edges: np.ndarray
    rows: np.ndarray
    tail: float
    remnant: float
    gain: complex


_ENVELOPE_POINTS = 256  # instants per step for the envelope's bounds
_PAD = 1.25  # safety on the slope of the Lipschitz pad
_ROUND_OFF = 1e-13  # |s - 1| below this is the envelope's round-off floor


def padded_max(values: np.ndarray, spacing: float) -> float:
    """A continuous sup from samples: on each segment between two samples, the larger end value
    plus half a spacing x 1.25 x the largest finite-difference slope of that segment and its
    neighbours (a local Lipschitz bound).

    Parameters
    ----------
    values : numpy.ndarray, shape (n,)
        Equispaced samples of the function.
    spacing : float
        Their spacing.

    Returns
    -------
    float
    """
    f = np.asarray(values, dtype=float)
    if f.size < 2:
        return float(f.max())
    slope = np.abs(np.diff(f)) / spacing
    local = np.maximum(
        slope, np.maximum(np.r_[slope[:1], slope[:-1]], np.r_[slope[1:], slope[-1:]])
    )
    return float(np.max(np.maximum(f[:-1], f[1:]) + 0.5 * spacing * _PAD * local))


def hold_envelope(
    bandwidth_per_rev: float,
    damping: float,
    harmonic: int,
    steps_per_rev: int,
    *,
    tail_target: float = 1e-3,
    intervals_per_step: int = 2,
    max_revolutions: int = 60,
) -> HoldEnvelope:
    """The :class:`HoldEnvelope` of a second-order servo ``y'' = w^2 (u - y) - 2 zeta w y'``.

    Parameters
    ----------
    bandwidth_per_rev : float
        Natural frequency w (per rev), > 0.
    damping : float
        Damping ratio zeta, > 0.
    harmonic : int
        The command harmonic N (per rev), >= 1.
    steps_per_rev : int
        Held steps per revolution K, > 2 (N + 1).
    tail_target : float, optional
        The window after an update ends where ``|s - 1|`` stays below this (at most one
        revolution).
    intervals_per_step : int, optional
        Intervals of the window per control step (a divisor of 256).
    max_revolutions : int, optional
        Horizon of the envelope for the remnant bound (beyond it the servo's own decay rate
        per revolution, doubled, bounds the rest).

    Returns
    -------
    HoldEnvelope

    Raises
    ------
    InputError
        On a non-positive bandwidth or damping, or a bad harmonic, step count or interval
        count.
    """
    w, z = float(bandwidth_per_rev), float(damping)
    if not (math.isfinite(w) and w > 0 and math.isfinite(z) and z > 0):
        raise InputError(f"servo bandwidth {w!r} and damping {z!r} must be finite and > 0")
    N, K = int(harmonic), int(steps_per_rev)
    if N < 1 or K <= 2 * (N + 1):
        raise InputError(f"harmonic {harmonic!r} >= 1 and steps_per_rev {K!r} > 2 (N + 1)")
    if intervals_per_step < 1 or _ENVELOPE_POINTS % int(intervals_per_step):
        raise InputError(f"intervals_per_step = {intervals_per_step!r} must divide 256")
    return _hold_envelope(
        w, z, N, K, float(tail_target), int(intervals_per_step), int(max_revolutions)
    )


@functools.lru_cache(maxsize=64)
def _hold_envelope(w, z, N, K, tail_target, per_step, max_revs) -> HoldEnvelope:
    A = np.array([[0.0, 1.0], [-(w**2), -2.0 * z * w]])
    B = np.array([[0.0], [w**2]])
    C = np.array([1.0, 0.0])
    h, M = 2 * math.pi / K, _ENVELOPE_POINTS
    dt = h / M
    E, G, _ = intersample_maps(A, B, h, M)
    Phi, Gam = E[-1], G[-1, :, 0]
    zN = np.exp(1j * N * h)
    X = np.linalg.solve(zN * np.eye(2) - Phi, Gam)  # steady state at sample 0, unit phasor
    g0 = complex(C @ X)
    tau = h * np.arange(M) / M
    CG = G[:-1, :, 0] @ C  # (M,) position of the held unit command after tau, from rest
    CE = np.einsum("k,ikl->il", C, E[:-1])  # (M, 2)
    g_tau = CE @ X + CG  # g(tau)
    omega = g_tau * np.exp(-1j * N * tau) / g0
    ripple = padded_max(np.append(np.abs(omega - 1.0), 0.0), dt)
    # the envelope over the revolutions after a switch-on from rest (commands z^j)
    zj = zN ** np.arange(K)
    x = np.zeros(2, dtype=complex)
    revs = []
    for _ in range(max_revs):
        xs = np.empty((K, 2), dtype=complex)
        for j in range(K):
            xs[j] = x
            x = Phi @ x + Gam * zj[j]
        rest = xs @ CE.T + zj[:, None] * CG[None, :]
        revs.append((rest / (g_tau[None, :] * zj[:, None])).ravel())
        if len(revs) > 1 and np.max(np.abs(revs[-1] - 1.0)) < _ROUND_OFF:
            break
    s_all = np.concatenate(revs)
    dev = np.abs(s_all - 1.0)
    per_rev, step_len = K * M, M // per_step
    # the window: up to where |s - 1| stays below tail_target (at most one revolution)
    after = np.maximum.accumulate(dev[::-1])[::-1]  # sup over t' >= t
    below = np.nonzero(after[:per_rev] <= tail_target)[0]
    first = int(below[0]) if below.size else per_rev
    n_int = min(-(-first // step_len), per_rev // step_len)
    end = n_int * step_len
    tail = padded_max(dev[end:], dt)
    sigma = np.clip(s_all.real, 0.0, 1.0)
    e = np.abs(s_all - sigma)
    rows = []
    for i in range(n_int):
        a, b = i * step_len, (i + 1) * step_len + 1
        hi = min(1.0, padded_max(sigma[a:b], dt))
        sl = slice(max(a, 1), b)  # e / sigma -> |tan arg s| as t -> 0+ (finite)
        if np.all(sigma[sl] > 1e-9):
            rows.append((i, hi, hi * padded_max(e[sl] / sigma[sl], dt)))
        else:  # Re s reaches 0: the bounds of sigma and of e separately
            lo = max(0.0, -padded_max(-sigma[a:b], dt))
            eh = padded_max(e[a:b], dt)
            rows += [(i, lo, eh), (i, hi, eh)]
    # what earlier updates leave: sup |s - 1| over each later revolution, summed; beyond the
    # horizon the free response decays per revolution like exp(2 pi alpha) (alpha the servo's
    # spectral abscissa), taken twice over
    later = [padded_max(dev[k * per_rev : (k + 1) * per_rev], dt) for k in range(1, len(revs))]
    remnant = float(np.sum(later)) + _ROUND_OFF
    q = 2.0 * math.exp(2 * math.pi * float(np.max(np.linalg.eigvals(A).real)))
    if later and later[-1] >= _ROUND_OFF:
        remnant = math.inf if q >= 1.0 else remnant + later[-1] * q / (1.0 - q)
    return HoldEnvelope(
        ripple=ripple,
        edges=dt * step_len * np.arange(n_int + 1),
        rows=np.array(rows, dtype=float).reshape(-1, 3),
        tail=tail,
        remnant=remnant,
        gain=g0,
    )


# ---------------------------------------------------------------------------------------------
# the blade deflection of a run between its samples, and its continuous peak
# ---------------------------------------------------------------------------------------------
#: local maxima of each revolution's deflection grid refined by :meth:`RunDeflection.peaks`
#: (per actuator group)
PEAK_CANDIDATES = 8


@functools.lru_cache(maxsize=8)
def _blade_trig(K: int, P: int, nb: int) -> tuple[np.ndarray, np.ndarray]:
    """cos psi_q and sin psi_q, (nb, K P), at the K P instants ``t_j + i h / P`` of one
    revolution (psi_q = psi + 2 pi q / N, psi = 2 pi / K (j + i / P)): the factors of
    :func:`hhc.core.bladeframe.mbc_to_blades`, evaluated once per grid (read-only)."""
    jj, ii = np.divmod(np.arange(K * P), P)
    psi = (2 * math.pi / K) * (jj + ii / P)
    psi_q = psi[None, :] + (2 * math.pi * np.arange(nb) / nb)[:, None]
    c, s = np.cos(psi_q), np.sin(psi_q)
    c.flags.writeable = False
    s.flags.writeable = False
    return c, s


def _top_local_maxima(a: np.ndarray, loc: np.ndarray, top: int) -> np.ndarray:
    """Per row of ``a`` (R, L), the indices of its ``top`` largest entries among the local
    maxima ``loc`` (R, L): ``np.argpartition(where(loc, a, -inf), L - top)[:, L - top:]``.

    A row has a few tens of local maxima: they are gathered and partitioned on their own, and
    the set of the ``top`` largest is unique unless the top-th and the next are equal or there
    are fewer than ``top``; those rows (and only those) take the partition of the whole row, so
    every row gets the same set of indices as that partition."""
    R, L = a.shape
    count = loc.sum(axis=1)
    W = min(int(count.max()), 64) if R else 0
    if W <= top:  # no row has more local maxima than are kept: the whole rows
        score = np.where(loc, a, -np.inf)
        return np.argpartition(score, L - top, axis=1)[:, L - top :]
    # the local maxima of each row, packed to the left (at most W: a row with more, e.g. a
    # constant one, is partitioned whole): values (R, W) and their indices
    slot = np.cumsum(loc, axis=1) - 1
    rr, cc = np.nonzero(loc & (slot < W))
    vals = np.full((R, W), -np.inf)
    where = np.zeros((R, W), dtype=np.int64)
    vals[rr, slot[rr, cc]] = a[rr, cc]
    where[rr, slot[rr, cc]] = cc
    part = np.partition(vals, (W - top - 1, W - top), axis=1)
    ambiguous = (count <= top) | (count > W) | (part[:, W - top - 1] == part[:, W - top])
    pick = np.argpartition(vals, W - top, axis=1)[:, W - top :]
    idx = np.take_along_axis(where, pick, axis=1)
    rows = np.flatnonzero(ambiguous)
    if rows.size:
        score = np.where(loc[rows], a[rows], -np.inf)
        idx[rows] = np.argpartition(score, L - top, axis=1)[:, L - top :]
    return idx


#: the group terms of :func:`_group_terms` by the maps' (shared) position map
_TERMS = ObjectMemo(16)


def _group_terms(g, maps: IntersampleMaps, quad: bool):
    """T (P, 3, k), T with the step's end (P + 1, 3, k) and the columns (servo states,
    commands, quadrature commands) of group ``g`` in ``maps`` (:meth:`RunDeflection._terms`)."""
    rows = list(g.index)
    CE, CG = maps.CE[:, rows], maps.CG[:, rows]  # (P, 3, na), (P, 3, m)
    sa = np.flatnonzero(np.any(CE != 0.0, axis=(0, 1)))  # the group's servo states
    sv = np.flatnonzero(np.any(CG != 0.0, axis=(0, 1)))  # and its commands
    C = maps.block.C[rows]
    parts_T = [CE[..., sa], CG[..., sv]]
    ends = [(C @ maps.Phi)[:, sa], (C @ maps.Gamma)[:, sv]]
    sq = np.zeros(0, dtype=np.int64)
    if quad and maps.CGq is not None and maps.Gamma_q is not None:
        CQ = maps.CGq[:, rows]
        sq = np.flatnonzero(np.any(CQ != 0.0, axis=(0, 1)))
        parts_T.append(CQ[..., sq])
        ends.append((C @ maps.Gamma_q)[:, sq])
    T = np.concatenate(parts_T, axis=2)  # (P, 3, k)
    T_end = np.concatenate([T, np.concatenate(ends, axis=1)[None]], axis=0)
    for x in (T, T_end, sa, sv, sq):
        x.flags.writeable = False
    return T, T_end, (sa, sv, sq)


#: relative margin below a revolution's grid peak within which a refinement window is kept
#: (:meth:`RunDeflection._may_exceed`): far above the round-off of the bound and of the
#: refined values (1e-15 relative), far below what the refinement adds (1e-6 deg)
_PRUNE_MARGIN = 1e-9

#: the interval tables of :func:`_interval_tables` by the fine maps' (shared) position map
#: (1.7 MB per actuator group at K = 64, M = 16, refine = 16)
_TABLES = ObjectMemo(8)


def _interval_tables(run: RunDeflection, g, maps: IntersampleMaps, M: int, refine: int):
    """W0, W1, q, rho, each (K, M, N_blades, k + 3): per in-revolution grid interval (step
    jr, interval i0 of its M) and blade, the coefficients of the step's terms z (those of
    :meth:`RunDeflection._terms`, then the three trims) in the deflection at the interval's
    two ends (W0, W1), in the parabola ``Q = q z`` fitted at its middle fine instant, and the
    largest magnitude over its fine instants of what is left after chord and parabola (rho):
    at fine instant o (t = o / refine) the coefficients are exactly
    ``(1 - t) W0 + t W1 + q t (1 - t) + e(o)`` with ``|e(o)| <= rho``.

    The tables depend on the servos' maps, the group's channels and the grids only: kept per
    fine position map (shared by the plants of a sweep with the same actuators)."""
    K, nb = run.steps_per_rev, run.n_blades
    P = M * refine

    def make():
        T, _ = run._terms(g, maps, end=True)  # (P + 1, 3, k)
        k = T.shape[2]
        Tt = np.zeros((P + 1, 3, k + 3))
        Tt[:, :, :k] = T
        Tt[:, [0, 1, 2], [k, k + 1, k + 2]] = 1.0  # the trims, constant positions
        cos_q, sin_q = _blade_trig(K, P, nb)  # (nb, K P)
        at = (np.arange(K)[:, None] * P + np.arange(P + 1)[None, :]) % (K * P)  # (K, P + 1)
        phi = np.stack([np.ones((nb, K, P + 1)), cos_q[:, at], sin_q[:, at]], axis=-1)
        # W[j, p, b, i] = sum_c phi[b, j, p, c] Tt[p, c, i]: one product per instant p
        W = phi.transpose(2, 0, 1, 3).reshape(P + 1, nb * K, 3) @ Tt  # (P + 1, nb K, k + 3)
        W = W.reshape(P + 1, nb, K, k + 3).transpose(2, 0, 1, 3)  # (K, P + 1, nb, k + 3)
        ends = W[:, ::refine]  # (K, M + 1, nb, k + 3): the grid instants, step end included
        W0, W1 = ends[:, :M], ends[:, 1:]
        inner = W[:, :P].reshape(K, M, refine, nb, k + 3)
        t = (np.arange(refine) / refine)[None, None, :, None, None]
        e = inner - (1.0 - t) * W0[:, :, None] - t * W1[:, :, None]  # (o = 0 is exactly 0)
        mid = refine // 2
        cm = (mid / refine) * (1.0 - mid / refine)
        q = e[:, :, mid] / cm if cm > 0 else np.zeros_like(W0)
        rho = np.abs(e - q[:, :, None] * (t * (1.0 - t))).max(axis=2)
        out = tuple(np.ascontiguousarray(a) for a in (W0, W1, q, rho))
        for a in out:
            a.flags.writeable = False
        return out

    key = (tuple(g.index), K, M, refine, nb, run.quadrature is not None)
    return _TABLES.get(maps.CE, key, make)


@dataclass(frozen=True)
class RunDeflection:
    """The blade deflections of a simulated run at exact instants between its samples.

    Built by :class:`hhc.core.results.SimulationResult` from what the simulation recorded: the
    actuator states and held commands at every sample (and the quadrature command of continuous
    sinusoidal commands) and the plant's :class:`IntersampleMaps` at any number of instants per
    step.

    Parameters
    ----------
    maps : callable
        ``points -> IntersampleMaps`` of the run's discretized plant (each built once).
    actuator_states : numpy.ndarray, shape (S, na)
        Actuator states at the S samples.
    commands : numpy.ndarray, shape (S, m)
        Held commands [deg] at the samples.
    quadrature : numpy.ndarray, shape (S, m), or None
        Quadrature command of continuous sinusoidal commands (``None``: held commands).
    groups : tuple of hhc.core.plant.ActuatorGroupInfo
        The actuator groups (input positions, trims).
    n_blades : int
        Blade count N.
    steps_per_rev : int
        Samples per revolution K.
    """

    maps: Callable[[int], IntersampleMaps]
    actuator_states: np.ndarray
    commands: np.ndarray
    quadrature: np.ndarray | None
    groups: tuple
    n_blades: int
    steps_per_rev: int

    @property
    def revolutions(self) -> int:
        return self.commands.shape[0] // self.steps_per_rev

    def chunks(self, points: int, max_instants: int = 1 << 16):
        """Yield ``(r0, r1, psi, positions)`` for revolutions r0..r1-1: in-revolution azimuths
        (K M,) and positions (r1 - r0, K M, m) at M = ``points`` exact instants per step.

        Parameters
        ----------
        points : int
            Instants per step M (>= 1).
        max_instants : int, optional
            Instants evaluated at once (memory bound).

        Yields
        ------
        tuple
            ``(r0, r1, psi, positions)``.
        """
        maps = self.maps(int(points))
        R, K, M = self.revolutions, self.steps_per_rev, maps.points
        psi = (np.arange(K * M) / M) * (2 * math.pi / K)
        xa, v, w = self.actuator_states, self.commands, self.quadrature
        chunk = max(1, max_instants // (K * M))
        for r0 in range(0, R, chunk):
            r1 = min(R, r0 + chunk)
            sl = slice(r0 * K, r1 * K)
            pos = maps.positions(xa[sl], v[sl], None if w is None else w[sl])
            yield r0, r1, psi, pos.reshape(r1 - r0, K * M, -1)

    def deflection(self, g, pos: np.ndarray, psi: np.ndarray) -> np.ndarray:
        """(N_blades, revs, L) deflection of group ``g`` from positions (revs, L, m) at the
        in-revolution azimuths ``psi`` (L,) [rad] (``x_0 + x_c cos psi_q + x_s sin psi_q``,
        trim included).  The trig factors are evaluated once per azimuth, not per revolution:
        :func:`hhc.core.bladeframe.mbc_to_blades` (which broadcasts them over the revolutions)
        makes the continuous peaks 1.7 times slower.

        Parameters
        ----------
        g : hhc.core.plant.ActuatorGroupInfo
            The actuator group.
        pos : numpy.ndarray, shape (revs, L, m)
            Positions [deg].
        psi : numpy.ndarray, shape (L,)
            In-revolution azimuths [rad].

        Returns
        -------
        numpy.ndarray, shape (N_blades, revs, L)
        """
        i0, ic, is_ = g.index
        t0, tc, ts = g.actuator.trim_deg
        nb = self.n_blades
        psi_q = np.asarray(psi)[None, :] + (2 * math.pi / nb) * np.arange(nb)[:, None]
        c, s = np.cos(psi_q)[:, None, :], np.sin(psi_q)[:, None, :]
        d = (pos[None, :, :, i0] + t0) + (pos[None, :, :, ic] + tc) * c
        d += (pos[None, :, :, is_] + ts) * s
        return d

    def peaks(self, points_per_step: int, refine: int, *, prune: bool = True) -> dict:
        """Actuator group -> (R,) peak over blades of the deflection at ``points_per_step``
        instants per step, refined ``refine`` times around each revolution's
        ``PEAK_CANDIDATES`` largest local maxima (see
        :meth:`hhc.core.results.SimulationResult.continuous_peaks`).

        Parameters
        ----------
        points_per_step : int
            Instants per step M (>= 1).
        refine : int
            Refinement factor (>= 1; 1: none).
        prune : bool, optional
            Refine only the candidates whose window may exceed the revolution's grid peak
            (:meth:`_may_exceed`, default; the same peaks exactly); False refines every one.

        Returns
        -------
        dict of str to numpy.ndarray
        """
        M = points_per_step
        R, K = self.revolutions, self.steps_per_rev
        L = K * M  # grid instants per revolution
        top = min(PEAK_CANDIDATES, L)
        peak = {g.name: np.empty(R) for g in self.groups}
        cand = {g.name: np.empty((R, top), dtype=np.int64) for g in self.groups}
        for r0, r1, psi, pos in self.chunks(M):
            for g in self.groups:
                a = np.abs(self.deflection(g, pos, psi)).max(axis=0)  # (revs, K M)
                peak[g.name][r0:r1] = a.max(axis=1)
                if refine > 1:
                    # local maxima along time (a revolution's ends count as one-sided)
                    loc = np.ones_like(a, dtype=bool)
                    loc[:, 1:] &= a[:, 1:] >= a[:, :-1]
                    loc[:, :-1] &= a[:, :-1] >= a[:, 1:]
                    idx = _top_local_maxima(a, loc, top)
                    cand[g.name][r0:r1] = idx + (np.arange(r0, r1) * L)[:, None]
        if refine > 1:
            for g in self.groups:
                grid = cand[g.name].ravel()
                if prune:
                    grid = grid[self._may_exceed(g, grid, peak[g.name], M, refine)]
                if grid.size:
                    peak[g.name] = np.maximum(peak[g.name], self._refined_peak(g, grid, M, refine))
        return peak

    def _terms(self, g, maps: IntersampleMaps, end: bool = False):
        """The group's positions as ``pos(t_j + tau_p) = T[p] @ Z[j]``: T (P, 3, k) (with
        ``end``: (P + 1, 3, k), the last row at the end of the step, tau = h) and Z (S, k).

        The group's positions depend only on its own servo states and commands (the
        actuators are uncoupled: the other columns of its maps are exact zeros, so they are
        left out); T and the columns are kept per maps and group (:data:`_TERMS`)."""
        w = self.quadrature
        quad = w is not None and maps.CGq is not None
        T, T_end, (sa, sv, sq) = _TERMS.get(
            maps.CE, (tuple(g.index), quad), lambda: _group_terms(g, maps, quad)
        )
        parts_Z = [self.actuator_states[:, sa], self.commands[:, sv]]
        if w is not None and quad:
            parts_Z.append(w[:, sq])
        Z = np.concatenate(parts_Z, axis=1)
        return (T_end if end else T), Z

    def interval_bounds(
        self, g, intervals: np.ndarray, points_per_step: int, refine: int
    ) -> np.ndarray:
        """Upper bounds of the group's peak over blades at the fine instants of grid intervals.

        Interval k runs from grid instant k (of the run's ``S M``, M = ``points_per_step``) to
        k + 1 and holds the fine instants ``k refine + o``, o = 0..refine - 1, of
        :meth:`_refined_peak` (and its end, tau at the next grid instant, from the step's own
        terms).  On it blade b's deflection at o (t = o / refine) is exactly
        ``(1 - t) d0 + t d1 + Q t (1 - t) + r(o)``: the chord between the interval's ends, a
        parabola and a remainder; with the tables of :func:`_interval_tables` (per
        in-revolution interval, over its ``refine + 1`` fine instants) ``d0 = W0 z``,
        ``d1 = W1 z``, ``Q = q z`` and ``|r(o)| <= rho |z|`` for the step's terms z (servo
        states, commands, trims).  The bound is the parabola's largest magnitude on
        ``[0, 1]`` (at an end or at its vertex) plus ``rho |z|``: above the interval's true
        maximum by the remainder's bound and the parabola's rise between fine instants only
        (third order in the grid interval; below 1e-5 of the peak on hard random commands,
        tests/test_intersample.py).

        Parameters
        ----------
        g : hhc.core.plant.ActuatorGroupInfo
            The actuator group.
        intervals : array_like of int
            Interval indices k, ``0 <= k < S M``.
        points_per_step : int
            Grid instants per step M (>= 1).
        refine : int
            Fine instants per grid interval (>= 1).

        Returns
        -------
        numpy.ndarray
            One bound per interval [deg].
        """
        K, M = self.steps_per_rev, int(points_per_step)
        maps = self.maps(M * refine)
        W0, W1, q, rho = _interval_tables(self, g, maps, M, refine)
        Z = self._terms(g, maps)[1]
        trim = np.broadcast_to(np.asarray(g.actuator.trim_deg, dtype=float), (Z.shape[0], 3))
        j, i0 = np.divmod(np.asarray(intervals, dtype=np.int64), M)  # step, interval in it
        jr = j % K
        z = np.concatenate([Z, trim], axis=1)[j]  # (n, k + 3)
        d0 = np.einsum("nbi,ni->nb", W0[jr, i0], z)
        d1 = np.einsum("nbi,ni->nb", W1[jr, i0], z)
        Q = np.einsum("nbi,ni->nb", q[jr, i0], z)
        r = np.einsum("nbi,ni->nb", rho[jr, i0], np.abs(z))
        curved = Q != 0.0
        t = np.where(curved, 0.5 + (d1 - d0) / (2.0 * np.where(curved, Q, 1.0)), 0.0)
        t = np.clip(t, 0.0, 1.0)  # the parabola's vertex, or an end
        f = d0 + (d1 - d0) * t + Q * t * (1.0 - t)
        return (np.maximum(np.maximum(np.abs(d0), np.abs(d1)), np.abs(f)) + r).max(axis=1)

    def _may_exceed(self, g, grid: np.ndarray, best: np.ndarray, M: int, refine: int) -> np.ndarray:
        """Which refinement windows of :meth:`_refined_peak` around the grid instants
        ``grid`` may hold an instant above ``best`` (R,), the grid peak of its revolution:
        a boolean mask, False only where every fine instant of the window is provably below
        it (:meth:`interval_bounds` of the two intervals beside the instant, each against
        the peak of its own revolution).  Those windows cannot change the peak, which is then
        exactly the same (the maximum of the same values)."""
        K = self.steps_per_rev
        k = np.concatenate([grid - 1, grid])  # the intervals left and right of each instant
        valid = k >= 0  # the run's first instant has none on its left
        k = np.where(valid, k, 0)
        bound = self.interval_bounds(g, k, M, refine)
        ref = best[k // (M * K)]
        # the round-off of the bound and of the refined values (1e-15 relative) is far inside
        over = valid & (bound >= ref - _PRUNE_MARGIN * np.maximum(1.0, np.abs(ref)))
        n = grid.size
        return over[:n] | over[n:]

    def _refined_peak(self, g, grid: np.ndarray, M: int, refine: int) -> np.ndarray:
        """(R,) peak of group ``g`` at the ``M refine`` instants per step that lie within one
        grid interval (``h / M``) of the run grid instants ``grid`` (indices over the run's
        ``S M`` instants), each instant counted in its own revolution.

        The group's positions are its own servos' (:meth:`_terms`), and the blade-angle
        factors cos, sin psi_q of the fine instants come from a table over one revolution
        (:func:`_blade_trig`)."""
        R, K, nb = self.revolutions, self.steps_per_rev, self.n_blades
        P = M * refine  # fine instants per step
        maps = self.maps(P)
        total = R * K * P
        fine = (grid[:, None] * refine + np.arange(-refine + 1, refine)).ravel()
        fine = np.clip(fine, 0, total - 1)  # (repeats are harmless: a maximum)
        j, p = np.divmod(fine, P)  # step of the run, instant within the step
        T, Z = self._terms(g, maps)  # (P, 3, k), (S, k)
        # each MBC channel's position depends on its own servo's states and command only: with
        # as many columns w < k each, the sums run over those (the rest are exact zeros)
        used = [np.flatnonzero(np.any(T[:, c] != 0.0, axis=0)) for c in range(T.shape[1])]
        if len({u.size for u in used}) == 1 and used[0].size < T.shape[2]:
            cols = np.array(used)  # (3, w)
            Tc = T[:, np.arange(cols.shape[0])[:, None], cols]  # (P, 3, w)
            pos = np.einsum("ncw,ncw->nc", Tc[p], Z[:, cols][j])
        else:
            pos = np.einsum("nck,nk->nc", T[p], Z[j])
        pos += np.asarray(g.actuator.trim_deg)[None, :]
        # in-revolution azimuth of blade 1: instant (j mod K) P + p of the revolution's K P
        cos_q, sin_q = _blade_trig(K, P, nb)
        at = (j % K) * P + p
        d = pos[None, :, 0] + pos[None, :, 1] * cos_q[:, at] + pos[None, :, 2] * sin_q[:, at]
        out = np.full(R, -np.inf)
        np.maximum.at(out, j // K, np.abs(d).max(axis=0))
        return out

    def blade_deflection(self, points_per_step: int) -> tuple[np.ndarray, dict]:
        """Blade deflections at ``points_per_step`` exact instants of every step.

        Parameters
        ----------
        points_per_step : int
            Instants per step M (>= 1).

        Returns
        -------
        psi : numpy.ndarray, shape (S M,)
            Azimuth of every instant [rad].
        deflection : dict of str to numpy.ndarray
            Actuator group -> (N_blades, S M) blade deflection [deg] (trim included).
        """
        M = points_per_step
        S = self.revolutions * self.steps_per_rev
        psi = (np.arange(S * M) / M) * (2 * math.pi / self.steps_per_rev)
        parts: dict[str, list] = {g.name: [] for g in self.groups}
        for _, _, psi_rev, pos in self.chunks(M):
            for g in self.groups:
                d = self.deflection(g, pos, psi_rev)
                parts[g.name].append(d.reshape(d.shape[0], -1))
        return psi, {k: np.concatenate(v, axis=1) for k, v in parts.items()}


def min_steps_per_rev(
    bandwidth_per_rev: float, damping: float, harmonic: int, *, max_steps: int = 1024
) -> int:
    """The fewest held steps per revolution for which the servo's hold ripple is below 1.

    The limiters bound the blade deflection between samples by the position harmonics' peak
    plus ``ripple`` times their amplitudes (:class:`HoldEnvelope`); with a ripple of 1 or more
    the hold's deviation between samples can be as large as the harmonics themselves and no
    steady bound of that form exists.  The ripple falls as the step count grows; this is the
    smallest ``K > 2 (N + 1)`` with ``ripple < 1``.

    Parameters
    ----------
    bandwidth_per_rev : float
        Servo natural frequency (per rev), > 0.
    damping : float
        Servo damping ratio, > 0.
    harmonic : int
        The command harmonic N (per rev), >= 1.
    max_steps : int, optional
        Largest step count tried.

    Returns
    -------
    int

    Raises
    ------
    InputError
        If no step count up to ``max_steps`` gives a ripple below 1.
    """
    N = int(harmonic)
    for K in range(2 * (N + 1) + 1, int(max_steps) + 1):
        if hold_envelope(bandwidth_per_rev, damping, N, K).ripple < 1.0:
            return K
    raise InputError(
        f"no steps_per_rev up to {max_steps} gives the servo (bandwidth {bandwidth_per_rev} "
        f"/rev, damping {damping}) a hold ripple below 1"
    )
