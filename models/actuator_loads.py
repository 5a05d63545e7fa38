"""What each actuator must deliver: servoflap hinge moment and power, pitch-link moment and
power, the centrifugal load on a blade-mounted actuator (issue 19; thesis Ch. 1, Sec. 3.3.2).

The rotor model (thesis Ch. 2) answers how far the hub load moves per degree of input; this
module answers what that degree costs the actuator.  Everything here post-processes a steady
harmonic blade motion at frequency omega (per rev): the modal amplitudes, root pitch, flap
angles and inflow of one blade, from the model's own frequency response
(:func:`blade_response`) or in vacuo (:func:`blade_response_in_vacuo`).  Results are per
blade, in SI units (N m, W, g) whatever the rotor file's units: the ft-slug-s rotors are
converted with :data:`SI_SCALE`.

Signs and conventions
---------------------
Harmonic quantities are complex amplitudes X of x(t) = Re(X exp(i omega Omega t)).  Blade
kinematics follow the model: flap deflection w up, torsion theta nose up (about the pitch
axis, the quarter chord), servoflap eta trailing edge down.  Both actuator loads are the
moment the *actuator applies*: the servoflap actuator's moment on the flap about its hinge in
the eta sense, the pitch link's torque on the blade at the root, nose up.  Actuator power is
that moment times the rate it drives (eta_dot, theta_r_dot): positive when the actuator does
work.

Servoflap hinge moment (per unit span, integrated over the flap span)
--------------------------------------------------------------------
With flap mass per span m_f, static moment S_f and inertia I_f about the hinge (flap cg aft of
the hinge positive) and the hinge a distance x_hp aft of the pitch axis, a flap point s aft of
the hinge moves down by z = -(w - x_hp theta - s (theta + eta)); Lagrange's equation for eta
and the centrifugal (propeller-moment) field Omega^2 y in the disk plane give the moment the
actuator must apply::

    H = I_f (eta_ddot + theta_ddot) + S_f (x_hp theta_ddot - w_ddot)      inertial
        + Omega^2 (I_f + x_hp S_f) (theta + eta)                          centrifugal
        - H_aero                                                          aerodynamic

theta is the total pitch at the flap station (root pitch + elastic twist); w, theta are the
blade's modal motion there.  H_aero = 1/2 rho V^2 c^2 c_h with the quasi-steady thin-airfoil
coefficients of :mod:`hhc.models.flap_aero` (angle of attack theta - (lambda + w_dot)/u_T as
in thesis Eq. 2.36, rates and apparent mass included), integrated over the flap span clipped
at the tip-loss station B as the model's flap loads are (models/integrals.py).

Pitch-link moment
-----------------
The root torsion moment the pitch link reacts, by **force summation** (the mode-acceleration
method): the link torque balances the blade's inertial torque against the applied ones::

    T_link = int_e^R (I_theta theta_ddot - m x_cg w_ddot) dr - int m_aero dr - int m_prop dr

I_theta = I_cg + m x_cg^2 (about the pitch axis), m_aero the model's aerodynamic moments (the
servoflap's p-bar moment, Eq. 2.50, and the quasi-steady pitch damping), m_prop = -Omega^2
I_theta theta the propeller moment (a thin section: its chordwise second moment is its polar
one).  The model's dynamics leave the propeller moment out (thesis Sec. 2.3: K_00 is taken as
zero); it is added here as a load on the computed motion, which is what a pitch link must
hold against even in vacuo.  The **modal internal moment** (mode displacement) is the
finite-element reaction at the root, K_row(root) u + M_row(root) u_ddot - f_root on the modal
displacement u (a rigid link), or the pitch-link spring torque (a finite link).  It satisfies
no equilibrium by itself and converges to the force summation (without the propeller moment,
which the dynamics lack) as modes are added (:attr:`PitchLinkLoads.modal`).

Harmonic responses need hover: in forward flight the blade's section loads have periodic
coefficients that the constant-coefficient MBC model drops, so the LTI model defines no
per-blade harmonic response.  In hover a collective input at omega is every blade's harmonic
at omega (:func:`blade_response`); a cyclic one reaches each blade at omega +- 1
(:func:`blade_harmonics`).  The load operators themselves (:func:`servoflap_hinge_moment`,
:func:`pitch_link_moment`) take any :class:`BladeMotion`, forward flight included (u_T and u_P
of thesis Eqs. 2.25-2.27 from the blade's azimuth): give them a simulated blade's time history.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from hhc._validation import check_array, is_number
from hhc.conventions import DEG
from hhc.errors import ModelError, RotorInputError

from .fem import assemble
from .flap_aero import FlapSectionAero, flap_section_aero
from .integrals import span_quadrature
from .properties import RotorProperties, Servoflap
from .statespace import RotorModel, RotorStructure

__all__ = [
    "G0",
    "SI_SCALE",
    "BladeMotion",
    "BladeResponse",
    "FlapMass",
    "PitchLinkLoads",
    "PowerStats",
    "ServoflapLoads",
    "actuator_authority",
    "blade_harmonics",
    "blade_response",
    "blade_response_in_vacuo",
    "combine_harmonics",
    "default_flap_mass",
    "harmonic_power",
    "harmonic_time_history",
    "pitch_link_history",
    "pitch_link_loads",
    "pitch_link_moment",
    "power_stats",
    "servoflap_hinge_moment",
    "servoflap_history",
    "servoflap_loads",
]

#: standard gravity [m/s^2]
G0 = 9.80665
#: SI value of the unit of length, mass and force of each rotor-file unit system
SI_SCALE = {
    "ft-slug-s": {"length": 0.3048, "mass": 14.593902937, "force": 4.4482216152605},
    "m-kg-s": {"length": 1.0, "mass": 1.0, "force": 1.0},
}
#: pitch axis x_p / c of the rotor files (the quarter chord, thesis Sec. 2.1)
PITCH_AXIS = 0.25


def _si(props: RotorProperties) -> dict[str, float]:
    """Length, mass, force, inertia and density scales to SI of the rotor's unit system."""
    s = SI_SCALE[props.units]
    length, mass = s["length"], s["mass"]
    return {
        "length": length,
        "mass": mass,
        "force": s["force"],
        "inertia": mass * length**2,
        "density": mass / length**3,
        "mass_per_length": mass / length,
    }


# -- flap mass properties ----------------------------------------------------------------------
@dataclass(frozen=True)
class FlapMass:
    """Servoflap section mass properties about its hinge, per unit span, SI.

    Parameters
    ----------
    mass : float
        Flap mass per span m_f [kg/m], >= 0.
    static_moment : float
        First moment about the hinge S_f = int s dm per span [kg m/m], s aft of the hinge
        positive.
    inertia : float
        Second moment about the hinge I_f = int s^2 dm per span [kg m^2/m]; at least
        S_f^2 / m_f (the Cauchy-Schwarz bound: no mass distribution has less).

    Raises
    ------
    RotorInputError
        If a value is not finite, the mass is negative or the inertia below S_f^2 / m_f.
    """

    mass: float
    static_moment: float
    inertia: float

    def __post_init__(self) -> None:
        for name in ("mass", "static_moment", "inertia"):
            v = getattr(self, name)
            if not is_number(v) or not math.isfinite(v):
                raise RotorInputError(f"servoflap {name} must be a finite number; got {v!r}")
        if self.mass < 0 or self.inertia < 0:
            raise RotorInputError(
                f"servoflap mass = {self.mass!r} and inertia = {self.inertia!r} must be >= 0"
            )
        if self.mass == 0 and (self.static_moment != 0 or self.inertia != 0):
            raise RotorInputError("a massless servoflap has no static moment or inertia")
        if self.mass > 0 and self.inertia < self.static_moment**2 / self.mass * (1 - 1e-12):
            raise RotorInputError(
                f"servoflap inertia = {self.inertia!r} kg m^2/m is below static_moment^2 / mass "
                f"= {self.static_moment**2 / self.mass!r}: no mass distribution has that; "
                "check the values"
            )


def _mean_on(table, a: float, b: float) -> float:
    """Mean of a piecewise-linear SpanTable over [a, b] (exact: trapezoids on its stations)."""
    x = np.concatenate(([a], table.stations[(table.stations > a) & (table.stations < b)], [b]))
    y = table(x)
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)) / (b - a))


def default_flap_mass(
    props: RotorProperties, flap: Servoflap, *, mass_fraction: float | None = None
) -> FlapMass:
    """Flap mass properties of a plausible construction (an assumption, stated here).

    The flap is taken as a uniform-density plate of chord c_f = E c (E the chord fraction)
    hinged at its leading edge, carrying ``mass_fraction`` of the blade's section mass over
    the flap span (default E: the blade's mass spread uniformly over the chord, the flap
    taking its chord share).  Then m_f = mass_fraction m, S_f = m_f c_f / 2,
    I_f = m_f c_f^2 / 3.  Real trailing-edge flaps (honeycomb, a light skin) are lighter than
    that share; a leading-edge balance weight moves S_f toward zero.

    Parameters
    ----------
    props : RotorProperties
        The rotor (mass table, chord, radius, units).
    flap : Servoflap
        The flap (span and chord fraction).
    mass_fraction : float, optional
        Share of the blade section mass in the flap, in [0, 1]; default the chord fraction.

    Returns
    -------
    FlapMass
        SI values per unit span.
    """
    E = flap.chord_fraction
    frac = E if mass_fraction is None else mass_fraction
    if not is_number(frac) or not 0.0 <= frac <= 1.0:
        raise RotorInputError(f"servoflap mass_fraction = {frac!r} must lie in [0, 1]")
    si = _si(props)
    m_blade = _mean_on(props.tables["mass"], flap.inner, flap.outer) * si["mass_per_length"]
    m_f = float(frac) * m_blade
    c_f = E * props.chord * props.radius * si["length"]
    return FlapMass(mass=m_f, static_moment=m_f * c_f / 2.0, inertia=m_f * c_f**2 / 3.0)


# -- blade motion ------------------------------------------------------------------------------
@dataclass(frozen=True)
class BladeMotion:
    """One blade's motion at K instants (a time history) or K frequencies (harmonic amplitudes).

    Nondimensional as the model is: time psi = Omega t (rates per radian of azimuth), w in
    units of R.  Real arrays are a time history; complex ones harmonic amplitudes (then the
    rates are i omega x and the accelerations -omega^2 x, :meth:`BladeResponse.motion`).

    Parameters
    ----------
    structure : RotorStructure
        The rotor (modes, integrals) the motion belongs to.
    flaps : tuple of Servoflap
        The blade's servoflaps, in the order of the ``eta`` columns.
    modal, modal_rate, modal_acc : numpy.ndarray, shape (K, n_modes)
        Elastic modal amplitudes a_L and their first and second psi-derivatives.
    theta_r, theta_r_rate, theta_r_acc : numpy.ndarray, shape (K,)
        Root (rigid) pitch [rad] and its derivatives.
    eta, eta_rate, eta_acc : numpy.ndarray, shape (K, n_flaps)
        Servoflap angles [rad] (trailing edge down) and their derivatives.
    inflow : numpy.ndarray, shape (K,)
        Uniform inflow perturbation lambda_0 (of Omega R).
    inflow_r : numpy.ndarray, shape (K,), optional
        Coefficient of r in the blade's inflow (lambda_c cos psi + lambda_s sin psi of the
        linear inflow, thesis Eq. 2.55, at this blade); default zero.
    mu : float, optional
        Advance ratio: u_T = r + mu sin(psi_blade), u_P = lambda + mu w' cos(psi_blade) +
        w_dot (thesis Eqs. 2.25-2.27) in the section loads.
    azimuth : numpy.ndarray, shape (K,), optional
        The blade's azimuth psi_blade [rad] at each instant (needed for mu > 0).
    aerodynamic : bool, optional
        False for a blade in vacuo (no aerodynamic loads).
    """

    structure: RotorStructure
    flaps: tuple[Servoflap, ...]
    modal: np.ndarray
    modal_rate: np.ndarray
    modal_acc: np.ndarray
    theta_r: np.ndarray
    theta_r_rate: np.ndarray
    theta_r_acc: np.ndarray
    eta: np.ndarray
    eta_rate: np.ndarray
    eta_acc: np.ndarray
    inflow: np.ndarray
    inflow_r: np.ndarray | None = None
    mu: float = 0.0
    azimuth: np.ndarray | None = None
    aerodynamic: bool = True

    def __post_init__(self) -> None:
        k = np.shape(self.theta_r)[0] if np.ndim(self.theta_r) == 1 else -1
        nm, nf = self.structure.n_modes, len(self.flaps)
        shapes = {
            "modal": (k, nm), "modal_rate": (k, nm), "modal_acc": (k, nm),
            "theta_r": (k,), "theta_r_rate": (k,), "theta_r_acc": (k,),
            "eta": (k, nf), "eta_rate": (k, nf), "eta_acc": (k, nf), "inflow": (k,),
        }  # fmt: skip
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise RotorInputError(
                    f"BladeMotion.{name} has shape {np.shape(getattr(self, name))}; "
                    f"expected {shape}"
                )
        if self.inflow_r is not None and np.shape(self.inflow_r) != (k,):
            raise RotorInputError(
                f"BladeMotion.inflow_r has shape {np.shape(self.inflow_r)}; expected ({k},)"
            )
        if not is_number(self.mu) or not 0.0 <= self.mu <= 1.0:
            raise RotorInputError(f"BladeMotion.mu = {self.mu!r} must lie in [0, 1]")
        if self.mu > 0 and (self.azimuth is None or np.shape(self.azimuth) != (k,)):
            raise RotorInputError(
                f"BladeMotion with mu = {self.mu} needs the blade azimuth, shape ({k},)"
            )

    @property
    def n_samples(self) -> int:
        """K, the number of instants or frequencies."""
        return int(np.shape(self.theta_r)[0])

    def section(self, r: np.ndarray) -> dict[str, np.ndarray]:
        """Section motion at stations r/R, each (K, P).

        Parameters
        ----------
        r : numpy.ndarray, shape (P,)
            Stations r/R in [e, 1].

        Returns
        -------
        dict of str to numpy.ndarray
            ``w``, ``w_rate``, ``w_acc`` (units of R, per psi), ``slope`` (w'), ``theta``,
            ``theta_rate``, ``theta_acc`` (total pitch: root pitch + elastic twist, rad),
            ``u_T`` (tangential velocity / Omega R) and ``u_P`` (normal velocity / Omega R).
        """
        W, S, T = self.structure.modes.evaluate(r)
        out = {
            "w": self.modal @ W.T,
            "w_rate": self.modal_rate @ W.T,
            "w_acc": self.modal_acc @ W.T,
            "slope": self.modal @ S.T,
            "theta": self.modal @ T.T + self.theta_r[:, None],
            "theta_rate": self.modal_rate @ T.T + self.theta_r_rate[:, None],
            "theta_acc": self.modal_acc @ T.T + self.theta_r_acc[:, None],
        }
        u_T = np.broadcast_to(r[None, :], (self.n_samples, r.size)).astype(float)
        u_P = self.inflow[:, None] + out["w_rate"]
        if self.inflow_r is not None:
            u_P = u_P + self.inflow_r[:, None] * r[None, :]
        if self.mu > 0:
            psi = np.asarray(self.azimuth, float)[:, None]
            u_T = u_T + self.mu * np.sin(psi)
            u_P = u_P + self.mu * np.cos(psi) * out["slope"]
        out["u_T"] = u_T
        out["u_P"] = u_P
        return out


# -- harmonic blade motion ---------------------------------------------------------------------
@dataclass(frozen=True)
class BladeResponse:
    """Steady harmonic motion of one blade at frequencies omega (per rev), nondimensional.

    x(psi) = Re(X exp(i omega psi)), psi = Omega t; every array's first axis is frequency.

    Parameters
    ----------
    structure : RotorStructure
        The rotor (modes, integrals) the motion belongs to.
    flaps : tuple of Servoflap
        The blade's servoflaps, in the order of ``eta``.
    omega : numpy.ndarray, shape (F,)
        Frequencies omega / Omega (per rev), >= 0.
    modal : numpy.ndarray, complex, shape (F, n_modes)
        Elastic modal amplitudes a_L (the modes of ``structure.modes``, w in units of R).
    theta_r : numpy.ndarray, complex, shape (F,)
        Root (rigid) pitch [rad].
    eta : numpy.ndarray, complex, shape (F, n_flaps)
        Servoflap angles [rad], trailing edge down.
    inflow : numpy.ndarray, complex, shape (F,)
        Uniform inflow perturbation lambda_0 (of Omega R).
    aerodynamic : bool
        False for a blade in vacuo (no aerodynamic loads in the actuator loads either).
    inflow_r : numpy.ndarray, complex, shape (F,), optional
        Coefficient of r in the blade's inflow (the cyclic inflow at this blade); default zero.
    """

    structure: RotorStructure
    flaps: tuple[Servoflap, ...]
    omega: np.ndarray
    modal: np.ndarray
    theta_r: np.ndarray
    eta: np.ndarray
    inflow: np.ndarray
    aerodynamic: bool = True
    inflow_r: np.ndarray | None = None

    def __post_init__(self) -> None:
        nf = self.omega.shape[0]
        nm = self.structure.n_modes
        shapes = {
            "modal": (nf, nm),
            "theta_r": (nf,),
            "eta": (nf, len(self.flaps)),
            "inflow": (nf,),
        }
        if self.inflow_r is not None:
            shapes["inflow_r"] = (nf,)
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise RotorInputError(
                    f"BladeResponse.{name} has shape {np.shape(getattr(self, name))}; "
                    f"expected {shape}"
                )

    def scaled(self, factor: complex) -> BladeResponse:
        """The response to ``factor`` times the input (a complex factor shifts its phase:
        x_c cos w psi + x_s sin w psi is Re((x_c - i x_s) e^{i w psi})).

        Parameters
        ----------
        factor : complex
            Input multiplier.

        Returns
        -------
        BladeResponse
        """
        f = complex(factor)
        return dataclasses.replace(
            self,
            modal=f * self.modal,
            theta_r=f * self.theta_r,
            eta=f * self.eta,
            inflow=f * self.inflow,
            inflow_r=None if self.inflow_r is None else f * self.inflow_r,
        )

    def motion(self) -> BladeMotion:
        """The harmonic amplitudes as a :class:`BladeMotion` (rates i omega x, accelerations
        -omega^2 x, per rev).

        Returns
        -------
        BladeMotion
            Complex amplitudes, one sample per frequency.
        """
        s = 1j * self.omega
        s1, s2 = s[:, None], (s * s)[:, None]
        return BladeMotion(
            structure=self.structure,
            flaps=self.flaps,
            modal=self.modal,
            modal_rate=s1 * self.modal,
            modal_acc=s2 * self.modal,
            theta_r=self.theta_r,
            theta_r_rate=s * self.theta_r,
            theta_r_acc=s * s * self.theta_r,
            eta=self.eta,
            eta_rate=s1 * self.eta,
            eta_acc=s2 * self.eta,
            inflow=self.inflow,
            inflow_r=self.inflow_r,
            aerodynamic=self.aerodynamic,
        )


def _flaps_of(model: RotorModel) -> tuple[Servoflap, ...]:
    props = model.structure.props
    if tuple(f.span for f in props.servoflaps) == tuple(model.flaps):
        return props.servoflaps
    return props.with_servoflaps(model.flaps).servoflaps


def _check_omega(omega_per_rev) -> np.ndarray:
    w = np.atleast_1d(check_array(omega_per_rev, "omega_per_rev", error=RotorInputError))
    if w.ndim != 1 or np.any(w < 0):
        raise RotorInputError("omega_per_rev must be >= 0 (one frequency or a 1-d array, per rev)")
    return w.astype(float)


def blade_response(
    model: RotorModel, input: str, omega_per_rev, *, amplitude_deg: float = 1.0
) -> BladeResponse:
    """A blade's harmonic motion under a collective input at frequency omega, from the model.

    Solves the model's angle-form frequency response (:meth:`RotorModel.angle_form`) for the
    states and keeps the collective ones: in hover each blade moves as the collective
    coordinates do (MBC), so they are the blade's rotating-frame harmonic.

    Parameters
    ----------
    model : RotorModel
        A hover model (``flight.mu == 0``) with dynamic inflow or none (``inflow`` =
        ``"dynamic"`` or ``"off"``).
    input : str
        A collective input of :attr:`RotorModel.angle_input_names`: ``"theta_0"`` or a
        servoflap's ``"eta_0"`` (``"eta1_0"``, ... with several flaps).
    omega_per_rev : float or array_like
        Frequencies omega / Omega (per rev), >= 0.
    amplitude_deg : float, optional
        Input amplitude [deg] (loads are linear in it; power quadratic).

    Returns
    -------
    BladeResponse

    Raises
    ------
    RotorInputError
        If the model is not in hover, has quasi-static inflow, or ``input`` is not a
        collective input.
    """
    j, amp, collective = _check_input(model, input, amplitude_deg)
    if input not in collective:
        raise RotorInputError(
            f"input {input!r}: blade_response takes a collective input, one of "
            f"{', '.join(collective)} (blade_harmonics takes any)"
        )
    w = _check_omega(omega_per_rev)
    X = _state_response(model, j, w) * amp
    nm = model.structure.n_modes
    state_names = model.state_names[: X.shape[1]]
    inflow = (
        X[:, state_names.index("lambda_0")]
        if "lambda_0" in state_names
        else np.zeros(w.size, complex)
    )
    flaps = _flaps_of(model)
    theta_r = np.full(w.size, amp if input == "theta_0" else 0.0, dtype=complex)
    eta = np.zeros((w.size, len(flaps)), dtype=complex)
    if input != "theta_0":
        eta[:, (j - 3) // 3] = amp
    return BladeResponse(
        structure=model.structure,
        flaps=flaps,
        omega=w,
        modal=X[:, :nm],
        theta_r=theta_r,
        eta=eta,
        inflow=inflow,
    )


def _check_input(model: RotorModel, input: str, amplitude_deg) -> tuple[int, float, list[str]]:
    """(input index, amplitude in rad, the collective inputs) after checking the model."""
    if model.flight.mu != 0.0:
        raise RotorInputError(
            f"actuator loads from the modal response need hover (mu = 0); got mu = "
            f"{model.flight.mu}: in forward flight the blade's loads have periodic "
            "coefficients that the constant-coefficient model drops"
        )
    if model.inflow_model not in ("dynamic", "off"):
        raise RotorInputError(
            f"actuator loads need inflow = 'dynamic' or 'off'; got {model.inflow_model!r} "
            "(the quasi-static inflow is not a state of the model)"
        )
    names = model.angle_input_names
    if input not in names:
        raise RotorInputError(
            f"input {input!r}: actuator loads take an angle input, one of {', '.join(names)}"
        )
    if not is_number(amplitude_deg) or not math.isfinite(amplitude_deg):
        raise RotorInputError(f"amplitude_deg = {amplitude_deg!r} must be a finite number")
    collective = [n for n in names if n.endswith("_0")]
    return names.index(input), float(amplitude_deg) * DEG, collective


def _state_response(model: RotorModel, j: int, w: np.ndarray) -> np.ndarray:
    """States (F, n) of the angle form (:meth:`RotorModel.angle_form`) per radian of input j."""
    A, (B0, B1, B2), _, _ = model.angle_form()
    n = A.shape[0]
    X = np.empty((w.size, n), dtype=complex)
    for i, wi in enumerate(w):
        s = 1j * wi
        X[i] = np.linalg.solve(s * np.eye(n) - A, B0[:, j] + s * B1[:, j] + s * s * B2[:, j])
    return X


def blade_harmonics(
    model: RotorModel,
    input: str,
    omega_per_rev: float,
    *,
    amplitude_deg: float = 1.0,
    blade: int = 0,
) -> tuple[BladeResponse, ...]:
    """One blade's rotating-frame harmonics under any fixed-frame input at omega (hover).

    Blade q at psi_q = psi + 2 pi q / N moves as x_0 + x_c cos psi_q + x_s sin psi_q
    (multi-blade coordinates, thesis App. B) with every MBC coordinate x = Re(X e^{i omega
    psi}): the collective part is a harmonic at omega, the cyclic parts harmonics at
    omega + 1 (amplitude (X_c - i X_s) e^{i phi_q} / 2) and |omega - 1| (amplitude
    (X_c + i X_s) e^{-i phi_q} / 2, conjugated when omega < 1), phi_q = 2 pi q / N.  A
    fixed-frame N/rev input reaches the blade at (N-1), N and (N+1)/rev.  The cyclic inflow
    lambda_c r cos psi + lambda_s r sin psi enters as ``inflow_r``.

    Parameters
    ----------
    model : RotorModel
        A hover model with dynamic inflow or none (see :func:`blade_response`).
    input : str
        One of :attr:`RotorModel.angle_input_names` (``theta_0``, ``theta_c``, ``theta_s``,
        ``eta_0``, ``eta_c``, ``eta_s``, ...).
    omega_per_rev : float
        Fixed-frame frequency omega / Omega (per rev), >= 0.
    amplitude_deg : float, optional
        Input amplitude [deg].
    blade : int, optional
        Blade index q, 0 .. N - 1.

    Returns
    -------
    tuple of BladeResponse
        One single-frequency response per distinct rotating-frame frequency, ascending; loads
        of the blade are the sums of the loads of the components
        (:func:`servoflap_history`, :func:`pitch_link_history`).
    """
    j, amp, _ = _check_input(model, input, amplitude_deg)
    w = float(_check_omega(omega_per_rev)[0])
    nb = model.structure.props.blades
    if not isinstance(blade, int) or isinstance(blade, bool) or not 0 <= blade < nb:
        raise RotorInputError(f"blade = {blade!r} must be an index 0..{nb - 1}")
    X = _state_response(model, j, np.array([w]))[0] * amp
    nm = model.structure.n_modes
    names = model.state_names[: X.size]
    flaps = _flaps_of(model)
    n_in = 3 + 3 * len(flaps)
    u = np.zeros(n_in, complex)
    u[j] = amp  # the angle inputs, [theta_0, theta_c, theta_s, eta_0, eta_c, eta_s, ...]

    def part(b: int) -> dict[str, np.ndarray]:
        lam = names.index(f"lambda_{'0cs'[b]}") if "lambda_0" in names else None
        return {
            "modal": X[b * nm : (b + 1) * nm],
            "theta_r": u[b : b + 1],
            "eta": u[3 + b :: 3],
            "lam": np.array([X[lam] if lam is not None else 0.0], complex),
        }

    p0, pc, ps = part(0), part(1), part(2)
    phase = np.exp(2j * np.pi * blade / nb)
    comps: dict[float, dict[str, np.ndarray]] = {}

    def add(nu: float, amps: dict[str, np.ndarray], inflow_key: str) -> None:
        if nu < 0:
            nu, amps = -nu, {k: np.conj(v) for k, v in amps.items()}
        acc = comps.setdefault(
            nu,
            {
                "modal": np.zeros(nm, complex),
                "theta_r": np.zeros(1, complex),
                "eta": np.zeros(len(flaps), complex),
                "inflow": np.zeros(1, complex),
                "inflow_r": np.zeros(1, complex),
            },
        )
        for key in ("modal", "theta_r", "eta"):
            acc[key] = acc[key] + amps[key]
        acc[inflow_key] = acc[inflow_key] + amps["lam"]

    add(w, p0, "inflow")
    up = {k: 0.5 * (pc[k] - 1j * ps[k]) * phase for k in p0}
    down = {k: 0.5 * (pc[k] + 1j * ps[k]) / phase for k in p0}
    add(w + 1.0, up, "inflow_r")
    add(w - 1.0, down, "inflow_r")
    out = []
    for nu in sorted(comps):
        c = comps[nu]
        if not any(np.any(v != 0) for v in c.values()):
            continue
        out.append(
            BladeResponse(
                structure=model.structure,
                flaps=flaps,
                omega=np.array([nu]),
                modal=c["modal"][None, :],
                theta_r=c["theta_r"],
                eta=c["eta"][None, :],
                inflow=c["inflow"],
                inflow_r=c["inflow_r"],
            )
        )
    return tuple(out)


def combine_harmonics(*groups) -> tuple[BladeResponse, ...]:
    """Superpose single-frequency responses of one blade (several inputs at once).

    Parameters
    ----------
    *groups : sequence of BladeResponse
        Tuples from :func:`blade_harmonics` (scaled by each input's complex amplitude with
        :meth:`BladeResponse.scaled`), all of the same blade and rotor.

    Returns
    -------
    tuple of BladeResponse
        One response per distinct frequency (the sum of those at that frequency), ascending.
    """
    by_freq: dict[float, BladeResponse] = {}
    for group in groups:
        for comp in group:
            nu = float(comp.omega[0])
            if nu not in by_freq:
                by_freq[nu] = comp
                continue
            acc = by_freq[nu]
            ri = [np.zeros(1, complex) if x is None else x for x in (acc.inflow_r, comp.inflow_r)]
            by_freq[nu] = dataclasses.replace(
                acc,
                modal=acc.modal + comp.modal,
                theta_r=acc.theta_r + comp.theta_r,
                eta=acc.eta + comp.eta,
                inflow=acc.inflow + comp.inflow,
                inflow_r=ri[0] + ri[1],
            )
    return tuple(by_freq[k] for k in sorted(by_freq))


def servoflap_history(
    components,
    psi,
    flap: int = 0,
    *,
    aero: FlapSectionAero | None = None,
    mass: FlapMass | None = None,
) -> dict[str, np.ndarray]:
    """Time histories of a servoflap's hinge moment, rate and power from harmonic components.

    Parameters
    ----------
    components : sequence of BladeResponse
        Single-frequency responses of one blade (:func:`blade_harmonics`).
    psi : array_like, shape (T,)
        Azimuths psi = Omega t [rad] (a whole number of revolutions for power statistics).
    flap : int, optional
        Flap index (0-based).
    aero : FlapSectionAero, optional
        Section aerodynamics (default from the flap's chord fraction).
    mass : FlapMass, optional
        Flap mass properties (default :func:`default_flap_mass`).

    Returns
    -------
    dict of str to numpy.ndarray, shape (T,)
        ``hinge_moment`` [N m], ``eta`` [rad], ``flap_rate`` [rad/s], ``power`` [W]; use
        :func:`power_stats` on ``power``.
    """
    psi = np.asarray(psi, float)
    h = np.zeros(psi.shape)
    eta = np.zeros(psi.shape)
    rate = np.zeros(psi.shape)
    for comp in components:
        sl = servoflap_loads(comp, flap, aero=aero, mass=mass)
        nu = float(comp.omega[0])
        h += harmonic_time_history(sl.hinge_moment[0], nu, psi)
        eta += harmonic_time_history(sl.eta[0], nu, psi)
        rate += harmonic_time_history(sl.flap_rate[0], nu, psi)
    return {"hinge_moment": h, "eta": eta, "flap_rate": rate, "power": h * rate}


def pitch_link_history(components, psi) -> dict[str, np.ndarray]:
    """Time histories of the pitch-link torque, root-pitch rate and power from harmonics.

    Parameters
    ----------
    components : sequence of BladeResponse
        Single-frequency responses of one blade (:func:`blade_harmonics`).
    psi : array_like, shape (T,)
        Azimuths psi = Omega t [rad].

    Returns
    -------
    dict of str to numpy.ndarray, shape (T,)
        ``moment`` [N m], ``theta_r`` [rad], ``pitch_rate`` [rad/s], ``power`` [W].
    """
    psi = np.asarray(psi, float)
    m = np.zeros(psi.shape)
    th = np.zeros(psi.shape)
    rate = np.zeros(psi.shape)
    for comp in components:
        pl = pitch_link_loads(comp)
        nu = float(comp.omega[0])
        om = comp.structure.props.omega
        m += harmonic_time_history(pl.moment[0], nu, psi)
        th += harmonic_time_history(pl.theta_r[0], nu, psi)
        rate += harmonic_time_history(1j * nu * om * pl.theta_r[0], nu, psi)
    return {"moment": m, "theta_r": th, "pitch_rate": rate, "power": m * rate}


def blade_response_in_vacuo(
    structure: RotorStructure, omega_per_rev, *, theta_r=0.0, eta=()
) -> BladeResponse:
    """The blade's harmonic motion in vacuo (no air): the model's undamped modal equations.

    (K_LL - omega^2 M_LL) a = omega^2 M_L0 theta_r (thesis Eq. 2.20 without Q_L); the
    servoflaps, massless in the model, do not move the blade.

    Parameters
    ----------
    structure : RotorStructure
        The rotor.
    omega_per_rev : float or array_like
        Frequencies omega / Omega (per rev), >= 0, away from the blade's natural frequencies.
    theta_r : complex, optional
        Root-pitch amplitude [rad].
    eta : sequence of complex, optional
        Servoflap amplitudes [rad], one per flap of the rotor file (default zeros).

    Returns
    -------
    BladeResponse
        With ``aerodynamic=False``.
    """
    w = _check_omega(omega_per_rev)
    modes = structure.modes
    flaps = structure.props.servoflaps
    eta_v = np.zeros(len(flaps), complex)
    eta_in = np.asarray(eta, dtype=complex).ravel()
    if eta_in.size not in (0, len(flaps)):
        raise RotorInputError(f"eta has {eta_in.size} values; the rotor has {len(flaps)} flaps")
    if eta_in.size:
        eta_v[:] = eta_in
    modal = np.empty((w.size, structure.n_modes), complex)
    for i, wi in enumerate(w):
        modal[i] = np.linalg.solve(
            modes.K_LL - wi**2 * modes.M_LL, wi**2 * modes.M_L0 * complex(theta_r)
        )
    return BladeResponse(
        structure=structure,
        flaps=flaps,
        omega=w,
        modal=modal,
        theta_r=np.full(w.size, complex(theta_r)),
        eta=np.tile(eta_v, (w.size, 1)),
        inflow=np.zeros(w.size, complex),
        aerodynamic=False,
    )


# -- power of a harmonic load ------------------------------------------------------------------
@dataclass(frozen=True)
class PowerStats:
    """Power of a harmonic moment M driving a harmonic angle x at omega: P(t) = M(t) x_dot(t).

    Parameters
    ----------
    mean : numpy.ndarray
        Mean power 1/2 omega Im(M conj(x)) [W]: the net work per unit time.
    mean_abs : numpy.ndarray
        Mean of |P(t)| [W]: what an actuator that cannot recover energy must supply.
    peak : numpy.ndarray
        max |P(t)| [W].
    """

    mean: np.ndarray
    mean_abs: np.ndarray
    peak: np.ndarray


def harmonic_power(moment, angle, omega) -> PowerStats:
    """Mean, mean absolute and peak power of M(t) = Re(M e^{i w t}) driving Re(x e^{i w t}).

    P(t) = P_mean + A cos(2 w t + phi) with P_mean = 1/2 w Im(M conj(x)) and A = 1/2 w |M| |x|;
    the mean of |P| is A (2/pi) (q asin q + sqrt(1 - q^2)), q = P_mean / A, for |q| < 1.

    Parameters
    ----------
    moment : complex or array_like
        Moment amplitude M [N m].
    angle : complex or array_like
        Angle amplitude x [rad].
    omega : float or array_like
        Angular frequency w [rad/s].

    Returns
    -------
    PowerStats
    """
    M, x, w = np.broadcast_arrays(
        np.asarray(moment, complex), np.asarray(angle, complex), np.asarray(omega, float)
    )
    mean = 0.5 * w * np.imag(M * np.conj(x))
    amp = 0.5 * w * np.abs(M) * np.abs(x)
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.clip(np.where(amp > 0, mean / amp, 0.0), -1.0, 1.0)
    mean_abs = amp * (2.0 / np.pi) * (q * np.arcsin(q) + np.sqrt(1.0 - q * q))
    return PowerStats(mean=mean, mean_abs=mean_abs, peak=np.abs(mean) + amp)


def harmonic_time_history(amplitude, omega, t) -> np.ndarray:
    """x(t) = Re(X exp(i w t)) on times t (a load's time history from its harmonic).

    Parameters
    ----------
    amplitude : complex or array_like, shape (...)
        Complex amplitudes X.
    omega : float
        Angular frequency w [rad/s] (or per rev, with t in psi).
    t : array_like, shape (T,)
        Times [s] (or azimuth psi [rad]).

    Returns
    -------
    numpy.ndarray, shape (..., T)
    """
    X = np.asarray(amplitude, complex)
    tt = np.asarray(t, float)
    return np.real(X[..., None] * np.exp(1j * float(omega) * tt))


# -- servoflap ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class ServoflapLoads:
    """Loads and power of one servoflap actuator, per blade, SI (arrays over frequency).

    Parameters
    ----------
    omega : numpy.ndarray, shape (F,)
        Frequencies (per rev).
    hinge_moment : numpy.ndarray, complex, shape (F,)
        Moment the actuator applies on the flap [N m] (eta sense): the sum of the parts below.
    aerodynamic : numpy.ndarray, complex, shape (F,)
        -H_aero, the actuator's share against the air [N m].
    inertial : numpy.ndarray, complex, shape (F,)
        I_f (eta_ddot + theta_ddot) + S_f (x_hp theta_ddot - w_ddot) [N m].
    centrifugal : numpy.ndarray, complex, shape (F,)
        Omega^2 (I_f + x_hp S_f) (theta + eta), the propeller moment held [N m].
    eta : numpy.ndarray, complex, shape (F,)
        Flap angle [rad].
    flap_rate : numpy.ndarray, complex, shape (F,)
        eta_dot [rad/s].
    power : PowerStats
        Actuator power H eta_dot [W].
    centrifugal_g_mid, centrifugal_g_outer : float
        Centrifugal acceleration Omega^2 r at the flap's mid-span and outer edge [g].
    mass : FlapMass
        The flap mass properties used.
    """

    omega: np.ndarray
    hinge_moment: np.ndarray
    aerodynamic: np.ndarray
    inertial: np.ndarray
    centrifugal: np.ndarray
    eta: np.ndarray
    flap_rate: np.ndarray
    power: PowerStats
    centrifugal_g_mid: float
    centrifugal_g_outer: float
    mass: FlapMass


def _flap_index(flaps, flap) -> int:
    if not isinstance(flap, int) or isinstance(flap, bool) or not 0 <= flap < len(flaps):
        raise RotorInputError(
            f"flap = {flap!r} must be an index 0..{len(flaps) - 1} of the blade's flaps"
        )
    return flap


def servoflap_hinge_moment(
    motion: BladeMotion,
    flap: int = 0,
    *,
    aero: FlapSectionAero | None = None,
    mass: FlapMass | None = None,
) -> dict[str, np.ndarray]:
    """The moment the servoflap actuator applies on its flap at each sample, SI.

    H = inertial + centrifugal - H_aero (module docstring), integrated over the flap span; a
    time history for a real motion, complex amplitudes for a harmonic one.

    Parameters
    ----------
    motion : BladeMotion
        The blade's motion.
    flap : int, optional
        Index of the flap in ``motion.flaps`` (0-based).
    aero : FlapSectionAero, optional
        Section aerodynamics; default :func:`~hhc.models.flap_aero.flap_section_aero` of the
        flap's chord fraction about the quarter-chord pitch axis.
    mass : FlapMass, optional
        Flap mass properties; default :func:`default_flap_mass`.

    Returns
    -------
    dict of str to numpy.ndarray, shape (K,)
        ``total``, ``aerodynamic`` (-H_aero), ``inertial``, ``centrifugal`` [N m].
    """
    k = _flap_index(motion.flaps, flap)
    st = motion.structure
    props = st.props
    fl = motion.flaps[k]
    aero = flap_section_aero(fl.chord_fraction, pitch_axis=PITCH_AXIS) if aero is None else aero
    mass = default_flap_mass(props, fl) if mass is None else mass
    si = _si(props)
    R = props.radius * si["length"]
    rho = props.air_density * si["density"]
    Om = props.omega
    cbar = props.chord
    c = cbar * R
    x_hp = (1.0 - fl.chord_fraction - PITCH_AXIS) * c
    eta, eta_rate, eta_acc = (
        v[:, k : k + 1] for v in (motion.eta, motion.eta_rate, motion.eta_acc)
    )
    # inertial and centrifugal moments over the whole flap span (d/dt = Omega d/dpsi)
    r, wq = span_quadrature(st.modes.stations, fl.inner, fl.outer)
    mo = motion.section(r)
    th_acc = Om**2 * mo["theta_acc"]
    inertial = mass.inertia * (Om**2 * eta_acc + th_acc) + mass.static_moment * (
        x_hp * th_acc - R * Om**2 * mo["w_acc"]
    )
    centrifugal = Om**2 * (mass.inertia + x_hp * mass.static_moment) * (mo["theta"] + eta)
    inertial_total = (inertial @ wq) * R
    centrifugal_total = (centrifugal @ wq) * R
    # aerodynamic hinge moment over the flap span clipped at B
    aero_total = np.zeros(motion.n_samples, dtype=np.result_type(motion.eta, motion.modal))
    ra, wa = span_quadrature(st.modes.stations, fl.inner, min(fl.outer, props.tip_loss))
    if motion.aerodynamic and ra.size:
        ma = motion.section(ra)
        uT = ma["u_T"]
        b_u = 0.5 * cbar / uT  # semichord / speed, in psi time: (b / V) Omega
        ch = aero.coefficients(
            alpha=ma["theta"],
            eta=eta,
            alpha_rate=ma["theta_rate"] * b_u,
            eta_rate=eta_rate * b_u,
            plunge_rate=ma["u_P"] / uT,
            alpha_acc=ma["theta_acc"] * b_u**2,
            eta_acc=eta_acc * b_u**2,
            plunge_acc=ma["w_acc"] * b_u / uT,
        )[2]
        q = 0.5 * rho * (uT * Om * R) ** 2
        aero_total = ((q * c**2 * ch) @ wa) * R
    return {
        "total": inertial_total + centrifugal_total - aero_total,
        "aerodynamic": -aero_total,
        "inertial": inertial_total,
        "centrifugal": centrifugal_total,
    }


def servoflap_loads(
    response: BladeResponse,
    flap: int = 0,
    *,
    aero: FlapSectionAero | None = None,
    mass: FlapMass | None = None,
) -> ServoflapLoads:
    """Hinge moment (aerodynamic + inertial + centrifugal), power and g load of a servoflap
    in a steady harmonic response: N/rev transfer functions per the response's input.

    Parameters
    ----------
    response : BladeResponse
        The blade's harmonic motion.
    flap : int, optional
        Index of the flap in ``response.flaps`` (0-based).
    aero : FlapSectionAero, optional
        Section aerodynamics (default from the flap's chord fraction).
    mass : FlapMass, optional
        Flap mass properties; default :func:`default_flap_mass`.

    Returns
    -------
    ServoflapLoads
    """
    k = _flap_index(response.flaps, flap)
    props = response.structure.props
    fl = response.flaps[k]
    mass = default_flap_mass(props, fl) if mass is None else mass
    h = servoflap_hinge_moment(response.motion(), k, aero=aero, mass=mass)
    Om = props.omega
    R = props.radius * _si(props)["length"]
    eta = response.eta[:, k]
    mid = 0.5 * (fl.inner + fl.outer)
    return ServoflapLoads(
        omega=response.omega,
        hinge_moment=h["total"],
        aerodynamic=h["aerodynamic"],
        inertial=h["inertial"],
        centrifugal=h["centrifugal"],
        eta=eta,
        flap_rate=1j * response.omega * Om * eta,
        power=harmonic_power(h["total"], eta, response.omega * Om),
        centrifugal_g_mid=Om**2 * mid * R / G0,
        centrifugal_g_outer=Om**2 * fl.outer * R / G0,
        mass=mass,
    )


# -- pitch link --------------------------------------------------------------------------------
@dataclass(frozen=True)
class PitchLinkLoads:
    """Root pitch moment the pitch link applies on the blade, and its power, SI.

    Parameters
    ----------
    omega : numpy.ndarray, shape (F,)
        Frequencies (per rev).
    moment : numpy.ndarray, complex, shape (F,)
        Pitch-link torque on the blade [N m], nose up, by force summation including the
        propeller moment: what the link and the swashplate actuator must hold.
    force_summation : numpy.ndarray, complex, shape (F,)
        The same without the propeller moment (the model's own torques) [N m].
    propeller : numpy.ndarray, complex, shape (F,)
        The propeller-moment share, Omega^2 int I_theta theta dr [N m].
    modal : numpy.ndarray, complex, shape (F,)
        Modal internal moment (mode displacement) [N m]; converges to ``force_summation``
        as modes are added.
    theta_r : numpy.ndarray, complex, shape (F,)
        Root pitch [rad].
    power : PowerStats
        Pitch actuator power ``moment`` x theta_r_dot [W].
    """

    omega: np.ndarray
    moment: np.ndarray
    force_summation: np.ndarray
    propeller: np.ndarray
    modal: np.ndarray
    theta_r: np.ndarray
    power: PowerStats


def _aero_torque(motion: BladeMotion, r: np.ndarray) -> np.ndarray:
    """The model's aerodynamic pitching moment per span at stations r (nondimensional, I_b
    Omega^2 / R units): servoflap p-bar moments (Eq. 2.50's first term) and the quasi-steady
    pitch damping -gamma cbar^2/16 u_T theta_dot, clipped at B as the model's integrals are."""
    st = motion.structure
    props = st.props
    out = np.zeros((motion.n_samples, r.size), dtype=np.result_type(motion.eta, motion.modal))
    if not motion.aerodynamic:
        return out
    lock, cbar, B = st.lock, props.chord, props.tip_loss
    sec = motion.section(r)
    uT = sec["u_T"]
    on_span = (r >= props.root_cutout) & (r <= B)
    out += np.where(on_span, -lock * cbar**2 / 16.0 * uT * sec["theta_rate"], 0.0)
    for k, fl in enumerate(motion.flaps):
        on_flap = (r >= fl.inner) & (r <= min(fl.outer, B))
        moment = 0.5 * lock * fl.moment * cbar * uT**2
        out += np.where(on_flap, moment * motion.eta[:, k : k + 1], 0.0)
    return out


def _quadrature_with_breaks(motion: BladeMotion) -> tuple[np.ndarray, np.ndarray]:
    """Gauss points on [e, 1] with the aerodynamic and flap edges as extra breaks (the torque
    distributions jump there), exact for the element polynomials in between."""
    st = motion.structure
    props = st.props
    nodes = st.modes.stations
    breaks = [props.root_cutout, props.tip_loss]
    for fl in motion.flaps:
        breaks += [fl.inner, min(fl.outer, props.tip_loss)]
    pts = np.sort(np.concatenate([nodes, [b for b in breaks if nodes[0] < b < nodes[-1]]]))
    pts = pts[np.concatenate(([True], np.diff(pts) > 1e-14))]
    return span_quadrature(pts, pts[0], pts[-1])


def pitch_link_moment(motion: BladeMotion) -> dict[str, np.ndarray]:
    """The pitch link's torque on the blade at each sample, SI (module docstring).

    Parameters
    ----------
    motion : BladeMotion
        The blade's motion.

    Returns
    -------
    dict of str to numpy.ndarray, shape (K,)
        ``total`` (force summation with the propeller moment: what the link holds),
        ``force_summation`` (the model's own torques), ``propeller`` and ``modal`` (the modal
        internal moment, mode displacement) [N m].
    """
    st = motion.structure
    props = st.props
    blade = st.blade
    scale = props.blade_inertia * _si(props)["inertia"] * props.omega**2  # I_b Omega^2 [N m]
    r, wq = _quadrature_with_breaks(motion)
    m = np.interp(r, blade.r, blade.mass)
    x = np.interp(r, blade.r, blade.xcg)
    i_theta = np.interp(r, blade.r, blade.inertia) + m * x**2
    sec = motion.section(r)
    inertia = (i_theta * sec["theta_acc"] - m * x * sec["w_acc"]) @ wq
    force_sum = inertia - _aero_torque(motion, r) @ wq
    propeller = (i_theta * sec["theta"]) @ wq  # minus the propeller moment -Omega^2 I theta
    # modal internal moment: the finite-element reaction at the root
    fe = st.modes.fe
    shapes = st.modes.shapes
    if fe.root_clamped:
        K0, _ = assemble(fe.mesh)
        q0 = st.modes.q0[None, :]
        u = motion.modal @ shapes.T + motion.theta_r[:, None] * q0
        u_acc = motion.modal_acc @ shapes.T + motion.theta_r_acc[:, None] * q0
        # consistent root-node share of the applied torque: int m_aero L_theta1 on element 1
        n0, n1 = fe.mesh.nodes[0], fe.mesh.nodes[1]
        r1, w1 = span_quadrature(np.array([n0, n1]), n0, n1)
        f0 = (_aero_torque(motion, r1) * (1.0 - (r1 - n0) / (n1 - n0))) @ w1
        modal = u @ K0[0] + u_acc @ fe.M_full[0] - f0
    else:
        d3 = blade.delta3
        el = motion.modal @ shapes.T
        # the root node's theta and w' (DOFs 0 and 2): the pitch-link stretch
        stretch = math.cos(d3) * el[:, 0] + math.sin(d3) * el[:, 2]
        modal = -blade.k_theta * math.cos(d3) * stretch
    return {
        "total": (force_sum + propeller) * scale,
        "force_summation": force_sum * scale,
        "propeller": propeller * scale,
        "modal": modal * scale,
    }


def pitch_link_loads(response: BladeResponse) -> PitchLinkLoads:
    """Pitch-link torque by force summation and by the modal internal moment, and its power,
    in a steady harmonic response: N/rev transfer functions per the response's input.

    Parameters
    ----------
    response : BladeResponse
        The blade's harmonic motion.

    Returns
    -------
    PitchLinkLoads
    """
    t = pitch_link_moment(response.motion())
    props = response.structure.props
    return PitchLinkLoads(
        omega=response.omega,
        moment=t["total"],
        force_summation=t["force_summation"],
        propeller=t["propeller"],
        modal=t["modal"],
        theta_r=response.theta_r,
        power=harmonic_power(t["total"], response.theta_r, response.omega * props.omega),
    )


def power_stats(power) -> PowerStats:
    """Mean, mean absolute and peak of a sampled power history (uniform over whole periods).

    Parameters
    ----------
    power : array_like, shape (..., T)
        Power samples [W], e.g. ``servoflap_hinge_moment(...)["total"] * eta_rate * Omega``.

    Returns
    -------
    PowerStats
    """
    p = np.asarray(power, float)
    return PowerStats(
        mean=p.mean(axis=-1), mean_abs=np.abs(p).mean(axis=-1), peak=np.abs(p).max(axis=-1)
    )


# -- authority: loads for 0.1 g ----------------------------------------------------------------
def actuator_authority(
    model: RotorModel,
    *,
    flap: int = 0,
    harmonic: int | None = None,
    aero: FlapSectionAero | None = None,
    mass: FlapMass | None = None,
) -> dict[str, float]:
    """Actuator loads and power for 0.1 g of N/rev vibratory thrust, per blade, SI.

    0.1 g is Delta C_T/sigma = 0.1 x the nominal C_T/sigma (0.01 for C_T/sigma = 0.1;
    model-targets.md); the input amplitude that gives it is that over |C_T/sigma per degree| at
    N/rev collective
    (the model's frequency response), and loads scale with it (power with its square).

    Parameters
    ----------
    model : RotorModel
        A hover model (see :func:`blade_response`).
    flap : int, optional
        Index of the servoflap (0-based).
    harmonic : int, optional
        The harmonic (per rev); default the blade count N.
    aero : FlapSectionAero, optional
        Section aerodynamics of the flap (default from its chord fraction).
    mass : FlapMass, optional
        Flap mass properties (default :func:`default_flap_mass`).

    Returns
    -------
    dict of str to float
        ``servoflap_deg_for_0p1g``, ``servoflap_hinge_moment_for_0p1g_Nm`` (amplitude of the
        N/rev harmonic), ``servoflap_power_for_0p1g_W`` (mean absolute power),
        ``servoflap_mean_power_for_0p1g_W``, ``servoflap_peak_power_for_0p1g_W``,
        ``servoflap_centrifugal_g`` (mid-span), ``servoflap_centrifugal_g_outer``,
        ``root_pitch_deg_for_0p1g``, ``root_pitch_moment_for_0p1g_Nm``,
        ``root_pitch_power_for_0p1g_W`` (mean absolute), ``root_pitch_mean_power_for_0p1g_W``.
    """
    props = model.structure.props
    n = props.blades if harmonic is None else harmonic
    if not isinstance(n, int) or n < 1:
        raise RotorInputError(f"harmonic = {n!r} must be a positive integer (per rev)")
    names = model.angle_input_names
    flap_inputs = [x for x in names if x.endswith("_0") and x != "theta_0"]
    if not 0 <= flap < len(flap_inputs):
        raise RotorInputError(f"flap = {flap!r} must be an index 0..{len(flap_inputs) - 1}")
    G = model.frequency_response([float(n)])[0, 3]  # C_T/sigma per degree
    ct_sigma = props.ct_sigma if model.flight.ct_sigma is None else model.flight.ct_sigma
    target = 0.1 * ct_sigma
    out: dict[str, float] = {}
    for tag, inp in (("servoflap", flap_inputs[flap]), ("root_pitch", "theta_0")):
        gain = abs(G[names.index(inp)])
        if gain == 0.0:
            raise ModelError(f"{inp} does not move C_T at {n}/rev: no amplitude gives 0.1 g")
        deg = target / gain
        resp = blade_response(model, inp, [float(n)], amplitude_deg=deg)
        out[f"{tag}_deg_for_0p1g"] = float(deg)
        if tag == "servoflap":
            sl = servoflap_loads(resp, flap, aero=aero, mass=mass)
            out["servoflap_hinge_moment_for_0p1g_Nm"] = float(abs(sl.hinge_moment[0]))
            out["servoflap_power_for_0p1g_W"] = float(sl.power.mean_abs[0])
            out["servoflap_mean_power_for_0p1g_W"] = float(sl.power.mean[0])
            out["servoflap_peak_power_for_0p1g_W"] = float(sl.power.peak[0])
            out["servoflap_centrifugal_g"] = sl.centrifugal_g_mid
            out["servoflap_centrifugal_g_outer"] = sl.centrifugal_g_outer
        else:
            pl = pitch_link_loads(resp)
            out["root_pitch_moment_for_0p1g_Nm"] = float(abs(pl.moment[0]))
            out["root_pitch_power_for_0p1g_W"] = float(pl.power.mean_abs[0])
            out["root_pitch_mean_power_for_0p1g_W"] = float(pl.power.mean[0])
    return out
