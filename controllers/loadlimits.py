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
    The hinge moment's ripple is **not** bounded: it holds the flap acceleration, whose
    departure between samples is ``(jN)^2 (alpha(tau) - 1)`` with ``sup |alpha - 1|`` = 2.0
    at 64 steps per revolution (0.43 at 256; a held staircase makes the servo's acceleration
    jump at every step), and the flap's own acceleration terms are 28 % (model CH-47) to 41 %
    (H-34) of the N/rev hinge moment: the hinge-moment limit holds for the steady N/rev motion
    (the smooth command), not for the servo's response to the staircase.

Transients after an update (the step between commands) are bounded for the deflection only
(:class:`~hhc.controllers.limiters.TransitionGovernor`).
"""

from __future__ import annotations

import math

import numpy as np

from hhc.core.intersample import hold_envelope, intersample_maps
from hhc.errors import InputError
from hhc.models.actuator_loads import hinge_moment_map

from .allocation import BladeLoadLimit

__all__ = ["actuator_load_limits", "flap_rate_limit", "hinge_moment_limit", "hold_rate_ripple"]

_POINTS = 256  # instants per step for the rate ripple's sup
_PAD = 1.25  # safety on the slope of the Lipschitz pad (as hhc.core.intersample's)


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
    w, z, N, K = float(bandwidth_per_rev), float(damping), int(harmonic), int(steps_per_rev)
    A = np.array([[0.0, 1.0], [-(w**2), -2.0 * z * w]])
    B = np.array([[0.0], [w**2]])
    h = 2 * math.pi / K
    E, G, _ = intersample_maps(A, B, h, _POINTS)
    X = np.linalg.solve(np.exp(1j * N * h) * np.eye(2) - E[-1], G[-1, :, 0])
    g0 = complex(X[0])
    tau = h * np.arange(_POINTS + 1) / _POINTS
    rate = np.einsum("ikl,l->ik", E, X)[:, 1] + G[:, 1, 0]
    f = np.abs(rate * np.exp(-1j * N * tau) / (1j * N * g0) - 1.0)
    slope = np.abs(np.diff(f)) / (h / _POINTS)
    local = np.maximum(
        slope, np.maximum(np.r_[slope[:1], slope[:-1]], np.r_[slope[1:], slope[-1:]])
    )
    return float(np.max(np.maximum(f[:-1], f[1:]) + 0.5 * (h / _POINTS) * _PAD * local))


def _trim_vector(plant) -> np.ndarray:
    """Each plant input's steady value (deg): its group's actuator trim."""
    t = np.zeros(plant.n_inputs)
    for g in plant.groups:
        t[list(g.index)] = g.actuator.trim_deg
    return t


def _flap_index(plant, group) -> int:
    flaps = [x for x in plant.model.angle_input_names if x.endswith("_0") and x != "theta_0"]
    return flaps.index(group.inputs[0])


def hinge_moment_limit(plant, group, limit_Nm: float) -> BladeLoadLimit:
    """The hinge-moment limit of one servoflap group on the plant's position harmonics.

    Parameters
    ----------
    plant : hhc.core.plant.Plant
        The (hover) design plant.
    group : hhc.core.plant.ActuatorGroupInfo
        A servoflap group of the plant.
    limit_Nm : float
        The bound +-limit on the blade's hinge moment [N m].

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
    return BladeLoadLimit(f"{group.name}_hinge_moment", limit_Nm, freqs, coef, offset, unit="N m")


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
        Held command steps per revolution: the flap-rate limit then covers the servo between
        samples (:func:`flap_rate_limit`).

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
            out.append(hinge_moment_limit(plant, g, hm))
        if fr is not None:
            out.append(flap_rate_limit(plant, g, fr, steps_per_rev=steps_per_rev))
    return out
