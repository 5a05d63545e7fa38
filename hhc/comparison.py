"""Actuator x controller comparison on one N/rev hub disturbance (the toolbox's main job).

:func:`compare` closes the loop on the *same* disturbance for every actuator set
(``swashplate``, ``servoflap``, ``both``) and every controller:

``hhc``
    fixed-gain T-matrix HHC (:class:`~hhc.controllers.hhc.TMatrixHHC`) whose command is
    clipped naively: the unconstrained optimum is scaled down, actuator group by actuator group,
    until the peak blade deflection of that group (:func:`hhc.harmonics.peak_blade_deflection`,
    continuous azimuth, every blade) fits its limit (:class:`ClippedHHCAllocator`);
``allocation``
    T-matrix HHC whose update is the convex flap-limited allocation
    (:class:`~hhc.controllers.allocation.FlapLimitedAllocator`; with ``both`` one combined
    problem, each actuator group with its own limit);
``lqg``
    the sampled-data LQG (:class:`~hhc.controllers.lqg.LQGController`), which knows nothing of
    the limits.

Model and limits
----------------
The controllers' model T is the discretized plant's, ``discretize(plant, K).tmatrix()``: it is
what the sampled-data loop (zero-order-held commands, sampled hub loads) realizes exactly.
The blade-frame limits apply to the actuator *positions*, which lag the commands (a 10/rev servo
and the half-step hold lag ~33 deg at 3/rev; the swashplate servo at 8/rev ~40 deg).  Both HHC
limiters therefore work on the steady-state position harmonics ``v = P u``
(:func:`position_map`, exact at the samples): :class:`PositionLimitedAllocator` runs the
convex allocator in the coordinates ``v`` (model ``T P^-1``) and maps the increment back; the
clipper scales ``v``.  Without the map the allocator would bound the commands while the blades
see a phase-rotated mixture of them, which can exceed the limit in steady state.

Default disturbance (why these numbers)
---------------------------------------
:data:`DEFAULT_DISTURBANCE` is a 3/rev hub load of 0.05 g vibratory thrust with 0.02 g pitch and
0.02 g roll moment (g units of :mod:`hhc.plant`: CT in C_T0, CM and CL in e C_T0), all at phase
0.  Measured on the model CH-47 at mu = 0.2 (0.6-0.8 R servoflap, discretized T at 64 steps/rev),
cancelling it exactly takes a peak blade deflection of 3.56 deg of servoflap (71 % of +-5 deg),
1.56 deg of root pitch (52 % of +-3 deg), or 1.0 deg pitch + 0.75 deg flap together, so every
actuator can cancel it and the comparison shows the controllers, not the saturation.  Per g the
flap alone needs ~86 deg for CT, ~96 deg for CM and ~75 deg for CL; 0.05 g CT alone would take
4.3 deg (too close to the limit to leave room for the loop transient); the 0.02 g moments at
phase 0 partly relieve the flap (with the moments at 180 deg the flap would need 6.1 deg).

Authority
---------
``authority_g[actuator]`` is the largest disturbance of the given shape (all amplitudes scaled
together, relative phases fixed) that the actuator set can reduce by 90 % in steady state
without exceeding its limits, as the CT amplitude in g (for a disturbance without CT: the
Euclidean norm of its g amplitudes).  It is the single SOCP
:meth:`FlapLimitedAllocator.max_feasible_scale` in position coordinates, with the vibration
index's own weighting (Wz = I), whatever the controller weights.

Everything here returns data; :mod:`hhc.compare_plots` draws it.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hhc.disturbance import HubDisturbance
from hhc.harmonics import peak_blade_deflection
from hhc.models import FlightCondition, RotorInputError
from hhc.plant import ACTUATOR_CHOICES, Actuator

__all__ = [
    "ACTUATORS",
    "AUTHORITY_REDUCTION",
    "CONTROLLERS",
    "DEFAULT_DISTURBANCE",
    "ClippedHHCAllocator",
    "CompareError",
    "ComparisonResult",
    "PositionLimitedAllocator",
    "RunRecord",
    "actuator_groups",
    "compare",
    "default_weights",
    "position_map",
    "table",
]

#: Controllers compared by default (order of the table).
CONTROLLERS = ("hhc", "hhc-rls", "allocation", "lqg")
#: Actuator sets compared by default.
ACTUATORS = ACTUATOR_CHOICES
#: Reduction that defines the authority (90 %).
AUTHORITY_REDUCTION = 0.9
#: The default 3/rev hub disturbance (module docstring): amplitudes (CT, CM, CL) in g, phases deg.
DEFAULT_DISTURBANCE = HubDisturbance(amplitude=(0.05, 0.02, 0.02), phase_deg=(0.0, 0.0, 0.0))
DEFAULT_REVOLUTIONS = 60
#: Relative Tikhonov weight of :func:`default_weights` for a wide (rank-deficient) T.
WU_REGULARIZATION = 1e-4


class CompareError(RotorInputError):
    """Invalid comparison arguments."""


# ----------------------------------------------------------------------------------------------
# building blocks
# ----------------------------------------------------------------------------------------------
def position_map(dp) -> np.ndarray:
    """Steady-state N/rev actuator-position harmonics per N/rev command harmonic, (2m, 2m).

    ``v = P u``: with the interleaved command harmonic vector ``u`` (deg) held by the zero-order
    hold of the discretized plant ``dp``, the actuator positions settle to N/rev sinusoids whose
    interleaved (cos, sin) harmonics are ``v`` -- exactly at the samples (a sampled sinusoid
    through an LTI system).  P is block diagonal, one 2x2 gain-and-lag block per MBC channel.
    """
    pl = dp.plant
    K, m, n, N = dp.steps_per_rev, pl.n_inputs, pl.n_states, pl.harmonic
    psi = dp.dt * np.arange(K)
    an = np.zeros((2 * m, K, m))
    for i in range(m):
        an[2 * i, :, i] = 2.0 / K * np.cos(N * psi)
        an[2 * i + 1, :, i] = 2.0 / K * np.sin(N * psi)
    x_ss = np.linalg.solve(np.eye(n) - dp.Phi_rev, dp.L_u)  # start-of-revolution state per u
    pos = dp.O_pos.reshape(K * m, n) @ x_ss + dp.Hpos_u.reshape(K * m, 2 * m)
    return an.reshape(2 * m, K * m) @ pos


def actuator_groups(plant, *, rate_limit_deg: float | None = None) -> list:
    """One :class:`~hhc.controllers.allocation.ActuatorGroup` per plant actuator group (its
    blade-frame limit and trim; indices into the interleaved harmonic vector)."""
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
    """``HHCWeights()`` (Wz = I, no control weighting) for a T of full column rank; for a wide
    T (``both``: 12 inputs, 6 outputs) a Tikhonov ``Wu = 1e-4 x mean eig(T'T)``, which picks the
    (nearly) minimum-norm cancelling command and leaves < 0.01 % of the vibration."""
    from hhc.controllers.hhc import HHCWeights

    ev = np.linalg.eigvalsh(T.T @ T)
    if ev[0] > 1e-8 * ev[-1]:
        return HHCWeights()
    return HHCWeights(Wz=1.0, Wu=WU_REGULARIZATION * float(np.mean(ev)))


def _group_slices(groups) -> list[tuple[Any, list[int]]]:
    return [(g, list(g.indices)) for g in groups]


class PositionLimitedAllocator:
    """A :class:`FlapLimitedAllocator` that bounds the steady actuator *positions*.

    ``solve(z, u, T)`` solves the allocation in the position coordinates ``v = P u`` (model
    ``T P^-1``, weights transformed so that the cost is unchanged) and returns the command
    increment ``du = P^-1 dv``.  Same interface as the allocator (``solve``, ``last_status``,
    ``max_feasible_scale``, ``blade_peaks``), so it plugs into ``TMatrixHHC(allocator=...)``.

    Parameters
    ----------
    P : (2m, 2m) position map (:func:`position_map`)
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
            raise CompareError(f"position map P must be a finite square matrix; got {self.P.shape}")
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
        u = np.asarray(u_curr, dtype=float)
        dv, status = self.inner.solve(z_meas, self.P @ u, np.asarray(T, float) @ self.P_inv)
        return self.P_inv @ dv, status

    def max_feasible_scale(self, z_dist, T, target_reduction: float = AUTHORITY_REDUCTION):
        """Authority scale (see ``FlapLimitedAllocator.max_feasible_scale``) of the positions."""
        return self.inner.max_feasible_scale(
            z_dist, np.asarray(T, float) @ self.P_inv, target_reduction
        )

    def blade_peaks(self, u) -> dict[str, float]:
        """Steady-state peak blade deflection per group for the command ``u`` (positions)."""
        return self.inner.blade_peaks(self.P @ np.asarray(u, dtype=float))


class ClippedHHCAllocator:
    """Naive limiting of the fixed-gain T-matrix HHC (the ``hhc`` controller of :func:`compare`).

    ``solve(z, u, T)`` computes the unconstrained HHC optimum ``u + du*`` with
    ``du* = -(T' Wz T + Wu + Wdu)^-1 (T' Wz z + Wu u)`` (the fixed-gain law of
    :class:`~hhc.controllers.hhc.TMatrixHHC`); then, for each actuator group whose steady peak
    blade deflection (positions ``P u``, :func:`hhc.harmonics.peak_blade_deflection`, trim
    included) exceeds its limit, scales that group's harmonics down until the peak equals the
    limit (the trim is not scaled).  It returns ``(clipped - u, 'optimal')``; ``clip_count``
    counts the updates that clipped.  Unlike the convex allocation the scaled command keeps the
    *direction* of the unconstrained optimum, which is not the best command within the limit.

    Parameters are those of :class:`PositionLimitedAllocator` (``P=None``: identity).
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
        """The command ``u`` with every over-limit group scaled down to its limit."""
        u = np.asarray(u, dtype=float)
        v = u.copy() if self.P is None else self.P @ u
        clipped = False
        for g, idx in _group_slices(self.groups):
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
        T = np.asarray(T, dtype=float)
        u = np.asarray(u_curr, dtype=float)
        K, Ku = self._gains(T)
        target = u - (K @ np.asarray(z_meas, dtype=float) + Ku @ u)
        self.last_status = "optimal"
        return self.clip(target) - u, "optimal"

    def blade_peaks(self, u) -> dict[str, float]:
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
def _num(x) -> float | None:
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


@dataclass(frozen=True)
class RunRecord:
    """One closed-loop run of :func:`compare`.

    Vibration values are the N/rev vibration index (Euclidean norm of the hub-load harmonics in
    g units), baseline = open loop; deflections are blade-frame degrees per actuator group.

    Attributes
    ----------
    actuator, controller : names (:data:`ACTUATORS`, :data:`CONTROLLERS`)
    vibration_reduction_percent : 100 (1 - final / baseline), last 10 % of the run
    baseline_vibration_g, final_vibration_g : vibration index [g]
    peak_deflection_deg : largest simulated blade deflection (every blade, every sample) [deg]
    steady_peak_deg : continuous-azimuth peak of the final command's steady position harmonics
    limit_deg : blade-frame limits [deg]
    limit_violations : revolutions in which the simulated deflection exceeded the limit
    converged_rev : first revolution within 5 % of the achieved reduction (``None``: none)
    predicted_spectral_radius : unconstrained HHC loop contraction with the plant's T
        (HHC variants; ``None`` for LQG)
    clipped_updates : updates the naive clipper scaled (``hhc``), else ``None``
    events : controller and limit events counted over the run
    elapsed_s : wall time of building the controller and simulating [s]
    simulation : the :class:`~hhc.simulation.SimulationResult` (not in :meth:`as_dict`)
    """

    actuator: str
    controller: str
    vibration_reduction_percent: float
    baseline_vibration_g: float
    final_vibration_g: float
    peak_deflection_deg: dict
    steady_peak_deg: dict
    limit_deg: dict
    limit_violations: dict
    converged_rev: int | None
    predicted_spectral_radius: float | None
    clipped_updates: int | None
    events: int
    elapsed_s: float
    simulation: Any = field(default=None, repr=False, compare=False)

    @property
    def total_violations(self) -> int:
        return int(sum(self.limit_violations.values()))

    def as_dict(self) -> dict:
        return {
            "actuator": self.actuator,
            "controller": self.controller,
            "vibration_reduction_percent": _num(self.vibration_reduction_percent),
            "baseline_vibration_g": _num(self.baseline_vibration_g),
            "final_vibration_g": _num(self.final_vibration_g),
            "peak_deflection_deg": {k: _num(v) for k, v in self.peak_deflection_deg.items()},
            "steady_peak_deg": {k: _num(v) for k, v in self.steady_peak_deg.items()},
            "limit_deg": {k: _num(v) for k, v in self.limit_deg.items()},
            "limit_violations": {k: int(v) for k, v in self.limit_violations.items()},
            "converged_rev": self.converged_rev,
            "predicted_spectral_radius": _num(self.predicted_spectral_radius),
            "clipped_updates": self.clipped_updates,
            "events": int(self.events),
            "elapsed_s": _num(self.elapsed_s),
        }


def _disturbance_dict(d: HubDisturbance) -> dict:
    return {
        "kind": "hub",
        "harmonic_per_rev": None,
        "amplitude_g": {"CT": d.amplitude[0], "CM": d.amplitude[1], "CL": d.amplitude[2]},
        "phase_deg": {"CT": d.phase_deg[0], "CM": d.phase_deg[1], "CL": d.phase_deg[2]},
        "growth_per_rev": d.growth_per_rev,
        "phase_rate_deg_per_rev": d.phase_rate_deg_per_rev,
        "step_rev": d.step_rev,
        "step_scale": d.step_scale,
        "step_phase_deg": d.step_phase_deg,
    }


@dataclass(frozen=True)
class ComparisonResult:
    """Result of :func:`compare`: every run, the authorities and the setting.

    ``runs`` in the order actuator-major, controller-minor; ``authority_g`` and
    ``authority_scale`` per actuator set (``authority_g = scale x CT amplitude``, module
    docstring); ``limits_deg`` per actuator group; ``timings_s`` the wall time per stage.
    """

    rotor: dict
    flight: dict
    disturbance: HubDisturbance
    runs: tuple[RunRecord, ...]
    authority_g: dict
    authority_scale: dict
    limits_deg: dict
    revolutions: int
    steps_per_rev: int
    harmonic: int
    settings: dict
    timings_s: dict
    elapsed_s: float

    def __post_init__(self) -> None:
        if not isinstance(self.disturbance, HubDisturbance):
            raise CompareError("ComparisonResult disturbance must be a HubDisturbance")
        object.__setattr__(self, "runs", tuple(self.runs))
        for r in self.runs:
            if not isinstance(r, RunRecord):
                raise CompareError("ComparisonResult runs must be RunRecord instances")

    @property
    def actuators(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(r.actuator for r in self.runs))

    @property
    def controllers(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(r.controller for r in self.runs))

    def run(self, actuator: str, controller: str) -> RunRecord:
        """The run of one actuator set and controller."""
        for r in self.runs:
            if r.actuator == actuator and r.controller == controller:
                return r
        raise CompareError(
            f"no run for actuator {actuator!r} and controller {controller!r}; have "
            + ", ".join(f"{r.actuator}/{r.controller}" for r in self.runs)
        )

    def as_dict(self) -> dict:
        """JSON-ready summary (non-finite numbers become ``None``)."""
        dist = _disturbance_dict(self.disturbance)
        dist["harmonic_per_rev"] = self.harmonic
        return {
            "runs": [r.as_dict() for r in self.runs],
            "authority_g": {k: _num(v) for k, v in self.authority_g.items()},
            "authority_scale": {k: _num(v) for k, v in self.authority_scale.items()},
            "authority_reduction_percent": 100.0 * AUTHORITY_REDUCTION,
            "disturbance": dist,
            "rotor": self.rotor,
            "flight": self.flight,
            "limits_deg": dict(self.limits_deg),
            "revolutions": self.revolutions,
            "steps_per_rev": self.steps_per_rev,
            "settings": self.settings,
            "timings_s": {k: _num(v) for k, v in self.timings_s.items()},
            "elapsed_s": _num(self.elapsed_s),
        }


# ----------------------------------------------------------------------------------------------
# compare
# ----------------------------------------------------------------------------------------------
def _choices(name: str, values, allowed) -> tuple[str, ...]:
    if isinstance(values, str):
        values = (values,)
    try:
        vals = tuple(values)
    except TypeError as exc:
        raise CompareError(f"{name} must be a sequence of names from {allowed}") from exc
    if not vals:
        raise CompareError(f"give at least one of {name}: {', '.join(allowed)}")
    for v in vals:
        if v not in allowed:
            raise CompareError(f"{name[:-1]} {v!r} unknown; choose from {', '.join(allowed)}")
    if len(set(vals)) != len(vals):
        raise CompareError(f"{name} {vals} has duplicates")
    return vals


def _positive(name: str, v) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating):
        raise CompareError(f"{name} = {v!r} must be a positive number")
    if not math.isfinite(float(v)) or float(v) <= 0:
        raise CompareError(f"{name} = {v!r} must be a positive finite number")
    return float(v)


def _structure(rotor):
    from hhc.models import RotorProperties, RotorStructure, rotor_structure

    if isinstance(rotor, RotorStructure):
        return rotor
    if isinstance(rotor, str | RotorProperties):
        return rotor_structure(rotor)
    raise CompareError(
        "rotor must be a built-in rotor name, a rotor file path, RotorProperties or a "
        f"RotorStructure; got {type(rotor).__name__}"
    )


def authority_scale(dp, disturbance: HubDisturbance, P=None, *, reduction=AUTHORITY_REDUCTION):
    """Largest scale s such that ``s x disturbance`` is reduced by ``reduction`` within the
    plant's actuator limits (steady state, convex allocation with Wz = I)."""
    from hhc.controllers.hhc import HHCWeights

    pl = dp.plant
    P = position_map(dp) if P is None else P
    alloc = PositionLimitedAllocator(
        P, actuator_groups(pl), HHCWeights(), pl.n_blades, pl.harmonic, compiled=False
    )
    z = disturbance.coefficients(1)[0]
    return float(alloc.max_feasible_scale(z, dp.tmatrix(), reduction))


def _authority_g(scale: float, disturbance: HubDisturbance) -> float:
    ct = disturbance.amplitude[0]
    return scale * (ct if ct > 0 else float(np.linalg.norm(disturbance.amplitude)))


PROBE_DEG = 0.02  # probing amplitude of the identified HHC ('hhc-rls')


def _probe_margin(P, indices) -> float:
    """Worst-case steady blade deflection [deg] of the +-PROBE_DEG probing input."""
    gain = 1.0 if P is None else float(np.linalg.norm(np.asarray(P)[np.ix_(indices, indices)], 2))
    return 3.0 * math.sqrt(2.0) * PROBE_DEG * gain


def _build_controller(name, dp, T, P, weights, alpha, lqg_options):
    from hhc.controllers.hhc import TMatrixHHC

    pl = dp.plant
    if name == "lqg":
        try:
            from hhc.controllers.lqg import LQGController
        except ImportError as exc:  # pragma: no cover - the LQG module is part of the package
            raise CompareError(f"controller 'lqg' needs hhc.controllers.lqg: {exc}") from exc
        return LQGController(pl, **dict(lqg_options or {})), None
    groups = actuator_groups(pl)
    if name == "hhc-rls":
        # the probing input rides on top of the clipped command: reserve its worst-case blade
        # deflection, |x_0| + |x_c| + |x_s| <= 3 sqrt(2) a (each harmonic pair of amplitude
        # <= sqrt(2) a) times the largest gain of the actuator at N/rev
        groups = [
            dataclasses.replace(g, limit_deg=g.limit_deg - _probe_margin(P, g.indices))
            for g in groups
        ]
    if name in ("hhc", "hhc-rls"):
        limiter = ClippedHHCAllocator(P, groups, weights, pl.n_blades, pl.harmonic)
    else:
        limiter = PositionLimitedAllocator(P, groups, weights, pl.n_blades, pl.harmonic)
    if name == "hhc-rls":
        # identified online: recursive least squares on the difference model dz = T du with
        # forgetting, started from the model's T, small probing for excitation, and one
        # revolution's wait so the identified pairs are settled
        from hhc.controllers.identification import RLSIdentifier

        ident = RLSIdentifier(
            T.shape[0], T.shape[1], forgetting=0.98, initial_T=T, model="difference", p0=10.0
        )
        ctl = TMatrixHHC(
            T,
            weights=weights,
            alpha=alpha,
            allocator=limiter,
            identifier=ident,
            probing=PROBE_DEG,
            settle_revs=1,
        )
        return ctl, limiter
    return TMatrixHHC(T, weights=weights, alpha=alpha, allocator=limiter), limiter


def compare(
    rotor="ch47-model",
    mu: float = 0.2,
    *,
    disturbance: HubDisturbance | None = None,
    controllers: Sequence[str] = CONTROLLERS,
    actuators: Sequence[str] = ACTUATORS,
    revolutions: int = DEFAULT_REVOLUTIONS,
    steps_per_rev: int = 64,
    servoflap_limit_deg: float = 5.0,
    root_pitch_limit_deg: float = 3.0,
    flap_span: tuple[float, float] | None = None,
    alpha: float = 1.0,
    weights=None,
    lqg_options: Mapping | None = None,
    alpha_d_deg: float | None = None,
    authority: bool = True,
    progress: Callable[[str], None] | None = None,
) -> ComparisonResult:
    """Close the loop on one N/rev hub disturbance for every actuator set x controller.

    Parameters
    ----------
    rotor : built-in rotor name, rotor file, ``RotorProperties`` or a ``RotorStructure``
        (pass a structure to reuse its modes across calls).
    mu : advance ratio (edgewise flight unless ``alpha_d_deg`` is given).
    disturbance : N/rev hub disturbance, amplitudes (CT, CM, CL) in g; default
        :data:`DEFAULT_DISTURBANCE` (module docstring).
    controllers : any of ``'hhc'`` (fixed gain, naively clipped), ``'hhc-rls'`` (identified
        online by recursive least squares from the model's T, clipped likewise),
        ``'allocation'`` (convex
        flap-limited allocation), ``'lqg'``.
    actuators : any of ``'swashplate'``, ``'servoflap'``, ``'both'``.
    revolutions, steps_per_rev : simulation length and samples per revolution.
    servoflap_limit_deg, root_pitch_limit_deg : blade-frame limits +-deg.
    flap_span : (r1, r2) servoflap span r/R replacing the rotor file's flap.
    alpha : HHC relaxation factor in (0, 1].
    weights : ``HHCWeights`` of both HHC variants (default :func:`default_weights`).
    lqg_options : keyword options of ``LQGController`` (default its defaults).
    authority : compute the authority of each actuator set (one SOCP each).
    progress : called with a short message per stage (e.g. ``print`` to stderr).

    Returns
    -------
    ComparisonResult
    """
    from hhc.models import build_model
    from hhc.plant import SERVOFLAP_DEFAULT, SWASHPLATE_DEFAULT, make_plant
    from hhc.simulation import discretize, simulate

    t_start = time.perf_counter()
    note = progress if progress is not None else (lambda _msg: None)
    disturbance = DEFAULT_DISTURBANCE if disturbance is None else disturbance
    if not isinstance(disturbance, HubDisturbance):
        raise CompareError(
            f"disturbance must be a HubDisturbance; got {type(disturbance).__name__}"
        )
    if not any(a > 0 for a in disturbance.amplitude):
        raise CompareError("the disturbance is zero: give at least one positive amplitude")
    ctrls = _choices("controllers", controllers, CONTROLLERS)
    acts = _choices("actuators", actuators, ACTUATORS)
    if isinstance(revolutions, bool) or not isinstance(revolutions, int | np.integer):
        raise CompareError(f"revolutions = {revolutions!r} must be an integer >= 10")
    if revolutions < 10:
        raise CompareError(
            f"revolutions = {revolutions} is too short to judge convergence; give >= 10"
        )
    flap_lim = _positive("servoflap_limit_deg", servoflap_limit_deg)
    pitch_lim = _positive("root_pitch_limit_deg", root_pitch_limit_deg)
    flaps = None if flap_span is None else [tuple(float(r) for r in flap_span)]
    swash = Actuator(
        SWASHPLATE_DEFAULT.bandwidth_per_rev, SWASHPLATE_DEFAULT.damping, limit_deg=pitch_lim
    )
    servo = Actuator(
        SERVOFLAP_DEFAULT.bandwidth_per_rev, SERVOFLAP_DEFAULT.damping, limit_deg=flap_lim
    )
    timings: dict[str, float] = {}

    t0 = time.perf_counter()
    st = _structure(rotor)
    flight = FlightCondition(mu=mu, alpha_d_deg=alpha_d_deg)
    try:
        model = build_model(st, flight, flaps=flaps)
    except ValueError as exc:
        raise CompareError(f"cannot build the rotor model: {exc}") from exc
    timings["model"] = time.perf_counter() - t0
    note(f"{st.props.name}, mu = {mu:g}: model built in {timings['model']:.2f} s")

    runs: list[RunRecord] = []
    auth_scale: dict[str, float] = {}
    limits: dict[str, float] = {}
    harmonic = st.props.blades
    for act in acts:
        t0 = time.perf_counter()
        plant = make_plant(model, actuators=act, swashplate=swash, servoflap=servo)
        dp = discretize(plant, steps_per_rev)
        T = dp.tmatrix()
        P = position_map(dp)
        harmonic = plant.harmonic
        for g in plant.groups:
            limits[g.name] = g.actuator.limit_deg
        w = default_weights(T) if weights is None else weights
        timings[f"{act}/plant"] = time.perf_counter() - t0
        if authority:
            t0 = time.perf_counter()
            auth_scale[act] = authority_scale(dp, disturbance, P)
            timings[f"{act}/authority"] = time.perf_counter() - t0
        for name in ctrls:
            note(f"{act} / {name}: {revolutions} revolutions x {dp.steps_per_rev} steps")
            t0 = time.perf_counter()
            controller, limiter = _build_controller(name, dp, T, P, w, alpha, lqg_options)
            sim = simulate(dp, controller, revolutions=revolutions, disturbance=disturbance)
            elapsed = time.perf_counter() - t0
            timings[f"{act}/{name}"] = elapsed
            runs.append(_record(act, name, sim, controller, limiter, T, P, elapsed))
    auth_g = {a: _authority_g(s, disturbance) for a, s in auth_scale.items()}
    fl = model.flight
    result = ComparisonResult(
        rotor=st.props.summary() | {"flaps": [list(f) for f in model.flaps]},
        flight={"mu": fl.mu, "alpha_d_deg": fl.alpha_d_deg, "ct_sigma": fl.ct_sigma},
        disturbance=disturbance,
        runs=tuple(runs),
        authority_g=auth_g,
        authority_scale=auth_scale,
        limits_deg=limits,
        revolutions=int(revolutions),
        steps_per_rev=int(steps_per_rev),
        harmonic=int(harmonic),
        settings={
            "alpha": float(alpha),
            "weights": "default" if weights is None else "user",
            "lqg_options": dict(lqg_options or {}),
            "controller_model": "discretize(plant, steps_per_rev).tmatrix()",
            "limits_on": "actuator positions (steady-state position map)",
        },
        timings_s=timings,
        elapsed_s=time.perf_counter() - t_start,
    )
    note(f"compare done in {result.elapsed_s:.2f} s")
    return result


def _record(act, name, sim, controller, limiter, T, P, elapsed) -> RunRecord:
    s = sim.summary()
    pl = sim.plant
    v_final = P @ sim.u_history[-1]
    steady = {}
    for g in pl.groups:
        idx = [2 * i + k for i in g.index for k in (0, 1)]
        steady[g.name] = float(
            peak_blade_deflection(v_final[idx], pl.n_blades, pl.harmonic, trim=g.actuator.trim_deg)
        )
    rho = None
    if hasattr(controller, "predicted_spectral_radius"):
        try:
            rho = float(controller.predicted_spectral_radius(T))
        except ValueError:
            rho = None
    return RunRecord(
        actuator=act,
        controller=name,
        vibration_reduction_percent=float(s["vibration_reduction_percent"]),
        baseline_vibration_g=float(s["baseline_vibration"]),
        final_vibration_g=float(s["final_vibration"]),
        peak_deflection_deg=dict(s["peak_actuator_deg"]),
        steady_peak_deg=steady,
        limit_deg=dict(s["actuator_limit_deg"]),
        limit_violations=dict(s["limit_violations"]),
        converged_rev=s["converged_rev"],
        predicted_spectral_radius=rho,
        clipped_updates=limiter.clip_count if isinstance(limiter, ClippedHHCAllocator) else None,
        events=int(s["events"]),
        elapsed_s=float(elapsed),
        simulation=sim,
    )


# ----------------------------------------------------------------------------------------------
# text table
# ----------------------------------------------------------------------------------------------
_SHORT = {"swashplate": "pitch", "servoflap": "flap"}


def _peak_text(r: RunRecord) -> str:
    parts = []
    for g, lim in r.limit_deg.items():
        label = f"{_SHORT.get(g, g)} " if len(r.limit_deg) > 1 else ""
        parts.append(f"{label}{r.peak_deflection_deg[g]:.2f}/{lim:g}")
    return ", ".join(parts)


def table(result: ComparisonResult) -> str:
    """Readable table: actuator, controller, reduction %, peak deflection vs limit,
    revolutions to converge, limit violations; then the authorities."""
    d = result.disturbance
    amp = ", ".join(
        f"{n} {a:g} g @ {p:g} deg"
        for n, a, p in zip(("CT", "CM", "CL"), d.amplitude, d.phase_deg, strict=True)
    )
    base = result.runs[0].baseline_vibration_g if result.runs else float("nan")
    head = [
        f"{result.rotor['name']}, mu = {result.flight['mu']:g}: {result.harmonic}/rev hub "
        f"disturbance {amp}; open-loop vibration index {base:.4f} g",
        f"{result.revolutions} revolutions x {result.steps_per_rev} steps; limits: "
        + ", ".join(f"{g} +-{v:g} deg" for g, v in result.limits_deg.items()),
        "",
        f"{'actuator':<11} {'controller':<11} {'reduction %':>11}  "
        f"{'peak/limit [deg]':<24} {'converged [rev]':>15} {'violations':>10}",
    ]
    rows = []
    for r in result.runs:
        conv = "-" if r.converged_rev is None else str(r.converged_rev)
        rows.append(
            f"{r.actuator:<11} {r.controller:<11} {r.vibration_reduction_percent:>11.1f}  "
            f"{_peak_text(r):<24} {conv:>15} {r.total_violations:>10d}"
        )
    tail = []
    if result.authority_g:
        tail = [
            "",
            f"authority (largest disturbance of this shape reduced by "
            f"{100 * AUTHORITY_REDUCTION:.0f} % within the limits, CT amplitude):",
            "  "
            + ", ".join(
                f"{a} {v:.3f} g (x{result.authority_scale[a]:.2f})"
                for a, v in result.authority_g.items()
            ),
        ]
    return "\n".join(head + rows + tail)
