"""Servoflap hinge-moment and flap-rate limits for the allocation (issue 19 item 5).

:func:`actuator_load_limits` turns a plant's servoflap limits
(:attr:`hhc.core.plant.Actuator.hinge_moment_limit_Nm`,
:attr:`~hhc.core.plant.Actuator.flap_rate_limit_deg_s`) into
:class:`~hhc.controllers.allocation.BladeLoadLimit` objects on the actuator positions ``v``
(the N/rev position harmonics the :class:`~hhc.controllers.allocation.PositionLimitedAllocator`
chooses), which the allocator holds at every instant of every blade as it holds the deflection
limit.

Hinge moment
    At the N/rev steady state the hinge moment of flap k on blade q is linear in the position
    harmonics of every input (the flap's own, and the root pitch's through the blade's motion
    at the flap): :func:`hhc.models.actuator_loads.hinge_moment_map` (aerodynamic + inertial +
    centrifugal, per blade, N m), plus the hinge moment of the actuators' trims (0 and 1/rev).
    The map is the hover one: in forward flight the blade's loads have periodic coefficients
    that the harmonic transfer functions do not carry, so a hinge-moment limit needs
    ``flight.mu = 0`` (an :class:`~hhc.errors.InputError` says so).  The trim of the rotor
    itself (the steady collective's hinge moment) is not in the perturbation model: only the
    ``trim_deg`` of the actuators enters, as it does for the deflection limit.

Flap rate
    The flap rate on blade q is d delta_q / dt = Omega d delta_q / dpsi, exactly the derivative
    of the deflection polynomial (:func:`hhc.core.bladeframe.blade_deflection_matrix`): per
    degree of ``x0_N``, ``xc_N``, ``xs_N`` it has the blade harmonics (N - 1), N, (N + 1)/rev
    times i nu Omega, and the cyclic trim adds a 1/rev rate.  Any flight condition.

Between samples (``steps_per_rev`` given)
    The servo driven by the held command departs from its steady N/rev motion: per MBC channel
    the position is ``Re{omega(tau) X e^{jNt}}`` and the rate ``Re{jN rho(tau) X e^{jNt}}``
    (:class:`~hhc.core.intersample.HoldEnvelope`; :func:`hold_rate_ripple` gives
    ``eps_r = sup |rho - 1|``, 0.080 for the 10/rev servoflap at 64 steps per revolution,
    while ``eps = sup |omega - 1|`` is 0.0028).  The blade rate adds the rotation of the
    cyclic positions, so ``|rate - steady rate| <= Omega (N eps_r + eps) (A_{N-1} + A_N +
    A_{N+1})``, the flap-rate limit's ripple term (exact bound, held like the deflection's).
    The hinge moment is linear in the flap's own deflection, rate and acceleration and in the
    blade's motion at the flap: ``H = k0 eta + k1 eta' + k2 eta'' + H_blade`` (' = d/dpsi;
    :func:`hhc.models.actuator_loads.servoflap_own_hinge_coefficients`).  The servo's
    acceleration per MBC channel is ``Re{(jN)^2 alpha(tau) X e^{jNt}}``
    (:func:`hold_acceleration_ripple`: ``eps_a = sup |alpha - 1|`` = 2.0 at 64 steps per
    revolution, 0.43 at 256: a held staircase makes the acceleration jump at every step), and
    the blade's acceleration adds the rotation of the cyclic positions twice, so on blade q::

        |H - H_steady| <= (|k0| eps + |k1| (N eps_r + eps) + |k2| (N^2 eps_a + 2 N eps_r + eps))
                          (A_{N-1} + A_N + A_{N+1})

    per degree of the group's blade amplitudes: the hinge-moment limit's ripple term, held as
    the rate's.  It bounds the flap's own terms exactly; the blade's motion at the flap
    (``H_blade``: its elastic flap and torsion, driven by the flap's loads) is filtered by the
    blade and not in the ripple.  Measured on the simulated model CH-47 at 64 steps per
    revolution (tests/test_hinge_ripple.py: the run's held commands replayed through the exact
    plant at 128 instants per step, the hinge moment of the full state): the whole departure
    is 0.93 x the bound, and a limit at 0.6 x the free peak holds over the whole run,
    transients included, with the peak at 0.80 x the limit (1.19 x over it without the
    ripple).  The root pitch's own servo ripple (``theta_r''`` of a swashplate group in the
    flap's hinge moment) is not in the ripple: a ripple multiplies one group's amplitudes.
    k0, k1, k2 are the quasi-steady hinge moment's (that of the simulated time histories).

Transients after an update (the step between commands) are bounded for the deflection only
(:class:`~hhc.controllers.limiters.TransitionGovernor`).
"""

from __future__ import annotations

import math

import numpy as np

from hhc.core.intersample import hold_envelope, intersample_maps, padded_max
from hhc.errors import InputError
from hhc.models.actuator_loads import hinge_moment_map, servoflap_own_hinge_coefficients

from .allocation import BladeLoadLimit

__all__ = [
    "actuator_load_limits",
    "flap_rate_limit",
    "hinge_moment_limit",
    "hinge_moment_ripple",
    "hold_acceleration_ripple",
    "hold_rate_ripple",
]

_POINTS = 256  # instants per step for the rate ripple's sup


def _hold_servo(w: float, z: float, N: int, K: int):
    """The unit phasor held at K steps per revolution through the servo ``y'' = w^2 (u - y) -
    2 zeta w y'``: (tau, position, rate, acceleration at ``_POINTS + 1`` instants of a step,
    the position gain g(0) at the sample)."""
    A = np.array([[0.0, 1.0], [-(w**2), -2.0 * z * w]])
    B = np.array([[0.0], [w**2]])
    h = 2 * math.pi / K
    E, G, _ = intersample_maps(A, B, h, _POINTS)
    X = np.linalg.solve(np.exp(1j * N * h) * np.eye(2) - E[-1], G[-1, :, 0])
    tau = h * np.arange(_POINTS + 1) / _POINTS
    state = np.einsum("ikl,l->ik", E, X) + G[:, :, 0]  # (points, 2): position, rate
    acc = w**2 * (1.0 - state[:, 0]) - 2.0 * z * w * state[:, 1]  # the held command is 1
    return tau, state[:, 0], state[:, 1], acc, complex(X[0])


def hold_rate_ripple(
    bandwidth_per_rev: float, damping: float, harmonic: int, steps_per_rev: int
) -> float:
    """``sup_tau |rho(tau) - 1|``: a held N/rev command's servo rate against the steady one.

    For the second-order servo ``y'' = w^2 (u - y) - 2 zeta w y'`` driven by the unit phasor
    held at K steps per revolution, the steady rate at ``t = t_j + tau`` is
    ``Re{jN g(0) rho(tau) e^{jNt}}`` (``rho = 1`` for a smooth command).  The sup is over 256
    exact instants per step, each segment padded by half a spacing x 1.25 x its largest
    slope (a local Lipschitz bound, as :func:`hhc.core.intersample.hold_envelope`'s).

    Parameters
    ----------
    bandwidth_per_rev : float
        Servo natural frequency (per rev), > 0.
    damping : float
        Servo damping ratio, > 0.
    harmonic : int
        N (per rev), >= 1.
    steps_per_rev : int
        Held steps per revolution, > 2 (N + 1).

    Returns
    -------
    float
    """
    hold_envelope(bandwidth_per_rev, damping, harmonic, steps_per_rev)  # validates the args
    N, K = int(harmonic), int(steps_per_rev)
    tau, _, rate, _, g0 = _hold_servo(float(bandwidth_per_rev), float(damping), N, K)
    f = np.abs(rate * np.exp(-1j * N * tau) / (1j * N * g0) - 1.0)
    return padded_max(f, tau[1])


def hold_acceleration_ripple(
    bandwidth_per_rev: float, damping: float, harmonic: int, steps_per_rev: int
) -> float:
    """``sup_tau |alpha(tau) - 1|``: a held N/rev command's servo acceleration against the
    steady one.

    The servo of :func:`hold_rate_ripple` driven by the held unit phasor has the acceleration
    ``w^2 (u - y) - 2 zeta w y'`` at ``t = t_j + tau``, in steady state
    ``Re{(jN)^2 g(0) alpha(tau) e^{jNt}}`` (``alpha = 1`` for a smooth command; it jumps at
    every step, where the held command does).  The sup is over 256 exact instants per step
    (both one-sided limits at the step: the first and last instants), padded as
    :func:`hold_rate_ripple`'s.

    Parameters
    ----------
    bandwidth_per_rev : float
        Servo natural frequency (per rev), > 0.
    damping : float
        Servo damping ratio, > 0.
    harmonic : int
        N (per rev), >= 1.
    steps_per_rev : int
        Held steps per revolution, > 2 (N + 1).

    Returns
    -------
    float
    """
    hold_envelope(bandwidth_per_rev, damping, harmonic, steps_per_rev)  # validates the args
    N, K = int(harmonic), int(steps_per_rev)
    tau, _, _, acc, g0 = _hold_servo(float(bandwidth_per_rev), float(damping), N, K)
    f = np.abs(acc * np.exp(-1j * N * tau) / (-(N**2) * g0) - 1.0)
    return padded_max(f, tau[1])


def _trim_vector(plant) -> np.ndarray:
    """Each plant input's steady value (deg): its group's actuator trim."""
    t = np.zeros(plant.n_inputs)
    for g in plant.groups:
        t[list(g.index)] = g.actuator.trim_deg
    return t


def _flap_index(plant, group) -> int:
    flaps = [x for x in plant.model.angle_input_names if x.endswith("_0") and x != "theta_0"]
    return flaps.index(group.inputs[0])


def hinge_moment_ripple(plant, group, steps_per_rev: int) -> float:
    """The hinge moment's between-sample departure per degree of the group's blade amplitudes.

    ``(pi / 180) (|k0| eps + |k1| (N eps_r + eps) + |k2| (N^2 eps_a + 2 N eps_r + eps))``
    (module docstring): the flap's own terms under the held command, an exact bound of them.

    Parameters
    ----------
    plant : hhc.core.plant.Plant
        The design plant.
    group : hhc.core.plant.ActuatorGroupInfo
        A servoflap group of the plant.
    steps_per_rev : int
        Held command steps per revolution.

    Returns
    -------
    float
        N m per degree of ``A_{N-1} + A_N + A_{N+1}``.
    """
    return _own_ripple(plant, group, group, steps_per_rev)


def _own_ripple(plant, flap_group, group, steps_per_rev: int) -> float:
    """The ripple of ``group``'s servo in ``flap_group``'s hinge moment, N m per degree of
    ``group``'s blade amplitudes: the flap's own terms, or the root pitch's (a swashplate)."""
    act, N = group.actuator, plant.harmonic
    args = (act.bandwidth_per_rev, act.damping, N, steps_per_rev)
    eps = hold_envelope(*args).ripple
    eps_r = hold_rate_ripple(*args)
    eps_a = hold_acceleration_ripple(*args)
    motion = "theta_r" if group.name == "swashplate" else "eta"
    k0, k1, k2 = np.abs(
        servoflap_own_hinge_coefficients(plant.model, _flap_index(plant, flap_group), motion=motion)
    )
    dev = k0 * eps + k1 * (N * eps_r + eps) + k2 * (N**2 * eps_a + 2 * N * eps_r + eps)
    return float(math.radians(dev))


def hinge_moment_limit(
    plant, group, limit_Nm: float, *, steps_per_rev: int | None = None
) -> BladeLoadLimit:
    """The hinge-moment limit of one servoflap group on the plant's position harmonics.

    Parameters
    ----------
    plant : hhc.core.plant.Plant
        The (hover) design plant.
    group : hhc.core.plant.ActuatorGroupInfo
        A servoflap group of the plant.
    limit_Nm : float
        The bound +-limit on the blade's hinge moment [N m].
    steps_per_rev : int, optional
        Held command steps per revolution: the limit then covers the flap's own terms between
        samples too (:func:`hinge_moment_ripple`), and a swashplate group's root-pitch terms
        (a second ripple term); ``None``: the steady N/rev moment only.

    Returns
    -------
    BladeLoadLimit
        Named ``<group>_hinge_moment``, in N m.

    Raises
    ------
    InputError
        Forward flight or a quasi-static inflow (no harmonic hinge-moment map).
    """
    model = plant.model
    if model.flight.mu != 0.0 or model.inflow_model not in ("dynamic", "off"):
        raise InputError(
            f"{group.name} hinge_moment_limit_Nm needs hover (flight.mu = 0, got "
            f"{model.flight.mu:g}) and inflow 'dynamic' or 'off' (got {model.inflow_model!r}): "
            "the hinge moment's N/rev transfer functions are those of the hover rotor; "
            "remove the key or fly in hover"
        )
    hm = hinge_moment_map(
        model, plant.input_names, flap=_flap_index(plant, group), harmonic=plant.harmonic
    )
    freqs = np.concatenate([hm.trim_frequencies, hm.frequencies])
    nb, f0, f = hm.coefficients.shape[0], hm.trim_frequencies.size, hm.frequencies.size
    coef = np.zeros((nb, f0 + f, hm.coefficients.shape[2]), complex)
    coef[:, f0:] = hm.coefficients
    offset = np.zeros((nb, f0 + f), complex)
    offset[:, :f0] = hm.trim_coefficients @ _trim_vector(plant)
    ripple = 0.0 if steps_per_rev is None else hinge_moment_ripple(plant, group, steps_per_rev)
    extra: tuple = ()
    if steps_per_rev is not None:  # the root pitch's servo ripple in the flap's hinge moment
        extra = tuple(
            (
                _own_ripple(plant, group, g, steps_per_rev),
                tuple(2 * i + k for i in g.index for k in (0, 1)),
            )
            for g in plant.groups
            if g.name == "swashplate"
        )
    return BladeLoadLimit(
        f"{group.name}_hinge_moment",
        limit_Nm,
        freqs,
        coef,
        offset,
        unit="N m",
        ripple=ripple,
        ripple_indices=tuple(2 * i + k for i in group.index for k in (0, 1)),
        extra_ripples=extra,
    )


def flap_rate_limit(
    plant, group, limit_deg_s: float, *, steps_per_rev: int | None = None
) -> BladeLoadLimit:
    """The flap-rate limit of one servoflap group on the plant's position harmonics.

    Parameters
    ----------
    plant : hhc.core.plant.Plant
        The design plant.
    group : hhc.core.plant.ActuatorGroupInfo
        A servoflap group of the plant.
    limit_deg_s : float
        The bound +-limit on the blade's flap rate [deg/s].
    steps_per_rev : int, optional
        Held command steps per revolution: the limit then covers the servo's rate between
        samples too (module docstring); ``None``: the steady N/rev rate only.

    Returns
    -------
    BladeLoadLimit
        Named ``<group>_flap_rate``, in deg/s.
    """
    nb, N = plant.n_blades, plant.harmonic
    om = plant.omega  # rad/s: d/dt = Omega d/dpsi
    freqs = np.array([1.0, N - 1.0, float(N), N + 1.0])
    coef = np.zeros((nb, freqs.size, 2 * plant.n_inputs), complex)
    offset = np.zeros((nb, freqs.size), complex)
    i0, ic, is_ = group.index
    trim = np.asarray(group.actuator.trim_deg, float)
    cs = np.array([1.0, -1j])  # x_Nc cos N psi + x_Ns sin N psi = Re((x_Nc - i x_Ns) e^{iN psi})
    for q in range(nb):
        ph = np.exp(2j * math.pi * q / nb)  # blade q at psi + 2 pi q / N_b
        # delta_q = x0 + xc cos psi_q + xs sin psi_q; cos psi_q = Re(ph e^{i psi}),
        # sin psi_q = Re(-i ph e^{i psi}); Re(a) Re(b) = Re(a b + a conj(b)) / 2
        coef[q, 2, 2 * i0 : 2 * i0 + 2] = cs  # N/rev
        coef[q, 3, 2 * ic : 2 * ic + 2] = 0.5 * ph * cs  # (N + 1)/rev
        coef[q, 1, 2 * ic : 2 * ic + 2] = 0.5 * np.conj(ph) * cs  # (N - 1)/rev
        coef[q, 3, 2 * is_ : 2 * is_ + 2] = -0.5j * ph * cs
        coef[q, 1, 2 * is_ : 2 * is_ + 2] = 0.5j * np.conj(ph) * cs
        offset[q, 0] = (trim[1] - 1j * trim[2]) * ph  # the cyclic trim at 1/rev
    rate = 1j * freqs[None, :] * om  # d/dt of e^{i nu Omega t}
    coef *= rate[:, :, None]
    offset *= rate
    ripple = 0.0
    if steps_per_rev is not None:  # Omega (N eps_r + eps) per degree of blade amplitude
        act = group.actuator
        args = (act.bandwidth_per_rev, act.damping, N, steps_per_rev)
        ripple = om * (N * hold_rate_ripple(*args) + hold_envelope(*args).ripple)
    return BladeLoadLimit(
        f"{group.name}_flap_rate",
        limit_deg_s,
        freqs,
        coef,
        offset,
        unit="deg/s",
        ripple=ripple,
        ripple_indices=tuple(2 * i + k for i in group.index for k in (0, 1)),
    )


def actuator_load_limits(plant, *, steps_per_rev: int | None = None) -> list[BladeLoadLimit]:
    """The hinge-moment and flap-rate limits of the plant's servoflap groups.

    Parameters
    ----------
    plant : hhc.core.plant.Plant
        The design plant; its groups' :class:`~hhc.core.plant.Actuator` carry the limits.
    steps_per_rev : int, optional
        Held command steps per revolution: the flap-rate and hinge-moment limits then cover the
        servo between samples (:func:`flap_rate_limit`, :func:`hinge_moment_limit`).

    Returns
    -------
    list of BladeLoadLimit
        On the plant's interleaved N/rev position harmonics (degrees); empty without limits.

    Raises
    ------
    InputError
        A limit on the swashplate (it has no flap), or a hinge-moment limit outside hover.
    """
    out = []
    for g in plant.groups:
        act = g.actuator
        hm = getattr(act, "hinge_moment_limit_Nm", None)
        fr = getattr(act, "flap_rate_limit_deg_s", None)
        if not g.name.startswith("servoflap"):
            if hm is not None or fr is not None:
                raise InputError(
                    f"actuator {g.name!r}: hinge_moment_limit_Nm and flap_rate_limit_deg_s "
                    "apply to a servoflap only"
                )
            continue
        if hm is not None:
            out.append(hinge_moment_limit(plant, g, hm, steps_per_rev=steps_per_rev))
        if fr is not None:
            out.append(flap_rate_limit(plant, g, fr, steps_per_rev=steps_per_rev))
    return out
