"""Disturbances and measurement noise for simulations.

* :class:`HubDisturbance`: output-additive N/rev hub loads in CT, CM, CL, amplitudes in g units
  (see :mod:`hhc.core.plant`: CT in units of C_T0, CM and CL in units of e C_T0), with optional slow
  drift (amplitude growth and phase rotation per revolution) and a step change at a given
  revolution (as when the flight condition changes).
* :class:`AirloadDisturbance`: an N/rev uniform angle-of-attack perturbation over the
  aerodynamic span (fixed-frame alpha_0, alpha_c, alpha_s in degrees; (N-1), N, (N+1)/rev in the
  blade frame) that reaches the hub through the rotor's own dynamics.
* :class:`Noise`: white measurement noise on the sampled hub loads, in g units, seeded.

Each disturbance produces, per revolution, its (cos, sin) coefficients: constant within a
revolution, so the simulation integrates the sinusoid *exactly* over each step (the
disturbance generator is part of the discretization, not a zero- or first-order hold).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hhc._validation import is_number
from hhc.errors import InputError

__all__ = ["AirloadDisturbance", "Disturbance", "HubDisturbance", "Noise"]


def _three(name: str, v) -> tuple[float, float, float]:
    try:
        items = list(v)
    except TypeError as exc:
        raise InputError(
            f"{name} must be three numbers (CT, CM, CL or 0, c, s); got {v!r}"
        ) from exc
    if len(items) != 3 or not all(is_number(x) and math.isfinite(x) for x in items):
        raise InputError(f"{name} must be three finite numbers; got {v!r}")
    a, b, c = (float(x) for x in items)
    return a, b, c


@dataclass(frozen=True)
class _Harmonic3:
    amplitude: tuple[float, float, float] = (0.0, 0.0, 0.0)
    phase_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    growth_per_rev: float = 0.0
    phase_rate_deg_per_rev: float = 0.0
    step_rev: int | None = None
    step_scale: float = 1.0
    step_phase_deg: float = 0.0

    def _validate(self, label: str) -> None:
        object.__setattr__(self, "amplitude", _three(f"{label} amplitude", self.amplitude))
        object.__setattr__(self, "phase_deg", _three(f"{label} phase_deg", self.phase_deg))
        if any(a < 0 for a in self.amplitude):
            raise InputError(f"{label} amplitudes must be >= 0 (use the phase for sign)")
        for name in ("growth_per_rev", "phase_rate_deg_per_rev", "step_scale", "step_phase_deg"):
            v = getattr(self, name)
            if not is_number(v) or not math.isfinite(v):
                raise InputError(f"{label} {name} = {v!r} must be a finite number")
        if self.growth_per_rev <= -1.0:
            raise InputError(f"{label} growth_per_rev must be > -1")
        if self.step_scale < 0:
            raise InputError(f"{label} step_scale must be >= 0")
        if self.step_rev is not None and (
            isinstance(self.step_rev, bool)
            or not isinstance(self.step_rev, int)
            or self.step_rev < 0
        ):
            raise InputError(f"{label} step_rev must be a non-negative integer")

    def coefficients(self, revolutions: int) -> np.ndarray:
        """(revolutions, 6): interleaved [x1_c, x1_s, x2_c, x2_s, x3_c, x3_s] per revolution,
        x = A cos(N psi + phase) = A cos(phase) cos(N psi) - A sin(phase) sin(N psi)."""
        r = np.arange(revolutions)
        amp = np.asarray(self.amplitude)[None, :] * (1.0 + self.growth_per_rev) ** r[:, None]
        ph = (
            np.radians(np.asarray(self.phase_deg))[None, :]
            + np.radians(self.phase_rate_deg_per_rev) * r[:, None]
        )
        if self.step_rev is not None:
            after = r >= self.step_rev
            amp = np.where(after[:, None], amp * self.step_scale, amp)
            ph = np.where(after[:, None], ph + math.radians(self.step_phase_deg), ph)
        out = np.empty((revolutions, 6))
        out[:, 0::2] = amp * np.cos(ph)
        out[:, 1::2] = -amp * np.sin(ph)
        return out


@dataclass(frozen=True)
class HubDisturbance(_Harmonic3):
    """Output-additive N/rev hub loads: amplitude (CT, CM, CL) in g units, phases in deg.

    Added to the sampled hub loads; g units are CT / C_T0 and CM, CL / (e C_T0) (see
    :attr:`hhc.core.plant.Plant.g_reference`).

    Parameters
    ----------
    amplitude : (float, float, float), optional
        N/rev amplitudes A_i >= 0 of CT, CM, CL in g units (use the phase for sign).
    phase_deg : (float, float, float), optional
        Phases phi_i (degrees) of ``x_i = A_i cos(N psi + phi_i)``, psi = Omega t.
    growth_per_rev : float, optional
        Amplitude growth per revolution g > -1: at revolution r the amplitudes are
        ``A (1 + g)^r`` (slow drift).
    phase_rate_deg_per_rev : float, optional
        Phase drift (degrees per revolution) added to every phase: ``phi + rate r``.
    step_rev : int, optional
        Revolution (0-based) from which the step change applies (``None``: no step).
    step_scale : float, optional
        Factor >= 0 on the amplitudes from ``step_rev`` on.
    step_phase_deg : float, optional
        Phase (degrees) added to every phase from ``step_rev`` on.

    Raises
    ------
    InputError
        If a value is not finite, an amplitude or ``step_scale`` is negative,
        ``growth_per_rev <= -1`` or ``step_rev`` is not a non-negative integer.
    """

    def __post_init__(self) -> None:
        self._validate("hub disturbance")


@dataclass(frozen=True)
class AirloadDisturbance(_Harmonic3):
    """N/rev uniform angle-of-attack airload: amplitude (alpha_0, alpha_c, alpha_s) in deg.

    Fixed-frame MBC components of an angle-of-attack perturbation over the aerodynamic span
    ((N-1), N, (N+1)/rev in the blade frame); it reaches the hub through the rotor dynamics.

    Parameters
    ----------
    amplitude : (float, float, float), optional
        N/rev amplitudes A_i >= 0 of alpha_0, alpha_c, alpha_s in degrees (use the phase for
        sign).
    phase_deg : (float, float, float), optional
        Phases phi_i (degrees) of ``x_i = A_i cos(N psi + phi_i)``, psi = Omega t.
    growth_per_rev : float, optional
        Amplitude growth per revolution g > -1: at revolution r the amplitudes are
        ``A (1 + g)^r`` (slow drift).
    phase_rate_deg_per_rev : float, optional
        Phase drift (degrees per revolution) added to every phase: ``phi + rate r``.
    step_rev : int, optional
        Revolution (0-based) from which the step change applies (``None``: no step).
    step_scale : float, optional
        Factor >= 0 on the amplitudes from ``step_rev`` on.
    step_phase_deg : float, optional
        Phase (degrees) added to every phase from ``step_rev`` on.

    Raises
    ------
    InputError
        If a value is not finite, an amplitude or ``step_scale`` is negative,
        ``growth_per_rev <= -1`` or ``step_rev`` is not a non-negative integer.
    """

    def __post_init__(self) -> None:
        self._validate("airload disturbance")


@dataclass(frozen=True)
class Noise:
    """White measurement noise on the sampled CT, CM, CL, standard deviation in g units.

    Parameters
    ----------
    std_g : (float, float, float), optional
        Standard deviations >= 0 of the CT, CM, CL samples in g units (CT / C_T0, CM and
        CL / (e C_T0)).
    seed : int, optional
        Seed of the random generator (``numpy.random.default_rng``).

    Raises
    ------
    InputError
        If a deviation is negative or not finite, or the seed is not an integer.
    """

    std_g: tuple[float, float, float] = (0.0, 0.0, 0.0)
    seed: int = 0

    def __post_init__(self) -> None:
        std = _three("noise std_g", self.std_g)
        if any(s < 0 for s in std):
            raise InputError("noise std_g must be >= 0")
        object.__setattr__(self, "std_g", std)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise InputError("noise seed must be an integer")


@dataclass(frozen=True)
class Disturbance:
    """The disturbances of one simulation (either may be ``None``).

    Parameters
    ----------
    hub : HubDisturbance, optional
        Output-additive N/rev hub loads (g units).
    airload : AirloadDisturbance, optional
        N/rev uniform angle-of-attack airload (deg).
    """

    hub: HubDisturbance | None = None
    airload: AirloadDisturbance | None = None

    def __post_init__(self) -> None:
        if self.hub is not None and not isinstance(self.hub, HubDisturbance):
            raise InputError(f"Disturbance hub must be a HubDisturbance; got {self.hub!r}")
        if self.airload is not None and not isinstance(self.airload, AirloadDisturbance):
            raise InputError(
                f"Disturbance airload must be an AirloadDisturbance; got {self.airload!r}"
            )
