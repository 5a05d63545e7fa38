"""What each actuator must deliver: servoflap hinge moment and power, pitch-link moment and
power, the centrifugal load on a blade-mounted actuator (issue 19; thesis Ch. 1, Sec. 3.3.2).

The rotor model (thesis Ch. 2) answers how far the hub load moves per degree of input; this
module answers what that degree costs the actuator.  Everything here post-processes one
blade's motion, :class:`~hhc.models.blade_motion.BladeMotion` (modal amplitudes, root pitch,
flap angles and inflow with their rates and accelerations): a simulated time history
(:func:`servoflap_hinge_moment`, :func:`pitch_link_moment`) or a steady harmonic response from
the model or in vacuo (:func:`servoflap_loads`, :func:`pitch_link_loads`: N/rev transfer
functions; :func:`actuator_authority`: the loads for 0.1 g).  Results are per blade, in SI
units (N m, W, g) whatever the rotor file's units: the ft-slug-s rotors are converted with
:data:`SI_SCALE`.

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
---------------------------------------------------------------------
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
             - int m_cf dr

I_theta = I_cg + m x_cg^2 (about the pitch axis), m_aero the model's aerodynamic moments (the
servoflap's p-bar moment, Eq. 2.50, and the quasi-steady pitch damping), m_prop = -Omega^2
I_theta theta the propeller moment (a thin section: its chordwise second moment is its polar
one) and m_cf = Omega^2 m r x_cg w' the moment of the radial centrifugal force at the cg of a
flapped section (the centrifugal half of the cg-offset coupling).  With the thesis's torsion
terms (``[rotor] torsion_terms = "thesis"``) the model's dynamics leave both out (Sec. 2.3:
K_00 is taken as zero); they are added here as loads on the computed motion, which is what a
pitch link must hold against even in vacuo.  With ``torsion_terms = "complete"`` both are in
the dynamics and in ``force_summation`` (:mod:`hhc.models.fem`).  The **modal internal
moment** (mode displacement) is the finite-element reaction at the root, K_row(root) u +
M_row(root) u_ddot - f_root on the modal displacement u (a rigid link), or the pitch-link
spring torque (a finite link).  It satisfies no equilibrium by itself and converges to the
force summation (the model's own torques) as modes are added (:attr:`PitchLinkLoads.modal`).

Why the mode displacement converges slowly, and the mode-acceleration form
(:attr:`PitchLinkLoads.mode_acceleration`): the root torque of a truncated modal displacement
is GJ theta' at the root, the twist gradient of the modes kept; the distributed torques
(inertial I_theta theta_ddot - m x_cg w_ddot and aerodynamic) also load the discarded torsion
modes quasi-statically, and that static share is what the truncation loses.  Measured at
N/rev (CH-47 model 3/rev, H-34 4/rev), error of the mode displacement against the force
summation::

    rotor        input     9 modes   20 modes   40 modes   in vacuo, root pitch, 9 modes
    ch47-model   theta_0    8.2 %     1.6 %      0.11 %     4.0 %
    ch47-model   eta_0     13.0 %     2.2 %      0.08 %       -
    h34          theta_0    6.4 %     1.3 %      0.15 %     6.4 %
    h34          eta_0      0.95 %    0.12 %     0.00 %       -

It persists in vacuo (no aerodynamic torque) and with the servoflap input (no root pitch
motion), so it is neither the aerodynamic load distribution nor the rigid pitch mode (whose
contribution theta_r q0 the modal displacement includes); the propeller moment is in neither
form.  It is the missing static correction.  The mode-acceleration form adds it exactly:
the displacement u = K^-1 (f - M u_ddot) of the modal accelerations held statically has the
root reaction q0' (M u_ddot + K u - f) (q0 the rigid pitch mode; K q0 = 0 with the thesis's
torsion terms, the propeller and centrifugal stiffness otherwise), the blade's inertial
torque from the finite element's own mass matrix less the applied torques.  It equals the
force summation (tables interpolated on the same elements) to round-off at any number of
modes; the two differ only if the section tables and the finite-element mass disagree.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from hhc._validation import is_number
from hhc.errors import ModelError, RotorInputError

from .blade_motion import BladeMotion, BladeResponse, blade_harmonics, blade_response
from .fem import assemble
from .flap_aero import FlapSectionAero, flap_section_aero
from .integrals import span_quadrature
from .properties import RotorProperties, Servoflap
from .statespace import RotorModel
from .unsteady import DEFICIENCIES, SectionAirfoil, section_model

__all__ = [
    "G0",
    "SI_SCALE",
    "FlapMass",
    "HingeMomentMap",
    "PitchLinkLoads",
    "PowerStats",
    "ServoflapLoads",
    "actuator_authority",
    "default_flap_mass",
    "flap_properties",
    "harmonic_power",
    "harmonic_time_history",
    "hinge_moment_map",
    "pitch_link_history",
    "pitch_link_loads",
    "pitch_link_moment",
    "power_stats",
    "servoflap_hinge_moment",
    "servoflap_history",
    "servoflap_loads",
    "servoflap_own_hinge_coefficients",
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


def flap_properties(props: RotorProperties, flap: Servoflap) -> tuple[FlapSectionAero, FlapMass]:
    """A flap's section aerodynamics and mass (SI) as the rotor file gives them: thin-airfoil
    flap theory of its chord fraction and effectiveness about the quarter-chord pitch axis
    (:func:`~hhc.models.flap_aero.flap_section_aero`), with the file's ``lift``, ``moment``
    and ``hinge_moment`` where stated; its ``mass_per_span``, ``static_moment``, ``inertia``
    where stated, else the uniform-plate assumption of :func:`default_flap_mass`.  The default
    of every load function here.

    Parameters
    ----------
    props : RotorProperties
        The rotor (lift slope, units).
    flap : Servoflap
        The flap (its chord fraction and stated values).

    Returns
    -------
    (FlapSectionAero, FlapMass)
    """
    a = props.lift_slope
    aero = flap_section_aero(
        flap.chord_fraction, pitch_axis=PITCH_AXIS, effectiveness=flap.effectiveness
    ).with_overrides(
        lift_eta=None if flap.lift is None else flap.lift * a,
        moment_eta=None if flap.moment is None else flap.moment * a,
        hinge_eta=None if flap.hinge_moment is None else flap.hinge_moment * a,
    )
    s = SI_SCALE[props.units]
    m, sm, i = props.flap_mass(flap)
    mass = FlapMass(
        mass=m * s["mass"] / s["length"],
        static_moment=sm * s["mass"],
        inertia=i * s["mass"] * s["length"],
    )
    return aero, mass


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
    omega=None,
) -> dict[str, np.ndarray]:
    """The moment the servoflap actuator applies on its flap at each sample, SI.

    H = inertial + centrifugal - H_aero (module docstring), integrated over the flap span; a
    time history for a real motion, complex amplitudes for a harmonic one.

    With ``[aerodynamics] model = "unsteady"`` (and the lift deficiency on) and a harmonic
    motion (``omega`` given), H_aero is Theodorsen's flap hinge moment, circulatory with the
    rotor's finite-state C(k) and non-circulatory (:func:`_deficiency_hinge_moment`: the
    quasi-steady one is Theodorsen's with C = 1); otherwise the quasi-steady one (a time
    history of an unsteady rotor included: its lift-deficiency states are not in the blade's
    motion).

    Parameters
    ----------
    motion : BladeMotion
        The blade's motion.
    flap : int, optional
        Index of the flap in ``motion.flaps`` (0-based).
    aero : FlapSectionAero, optional
        Section aerodynamics; default the rotor file's (:func:`flap_properties`: thin-airfoil
        theory of the flap's chord fraction about the quarter-chord pitch axis unless the file
        states values).
    mass : FlapMass, optional
        Flap mass properties; default the rotor file's (:func:`flap_properties`).
    omega : float or array_like, shape (K,), optional
        Frequency of each sample's harmonic motion [per rev] (a harmonic motion's complex
        amplitudes); needed for the unsteady hinge moment, ignored by the quasi-steady one.

    Returns
    -------
    dict of str to numpy.ndarray, shape (K,)
        ``total``, ``aerodynamic`` (-H_aero), ``inertial``, ``centrifugal`` [N m].
    """
    k = _flap_index(motion.flaps, flap)
    st = motion.structure
    props = st.props
    fl = motion.flaps[k]
    file_aero, file_mass = flap_properties(props, fl)
    aero = file_aero if aero is None else aero
    mass = file_mass if mass is None else mass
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
        if props.aerodynamics.unsteady and props.aerodynamics.lift_deficiency:
            if omega is not None:  # Theodorsen's circulatory part with C(k), not C = 1
                dh = _deficiency_hinge_moment(props, fl, ma, (eta, eta_rate, eta_acc), omega)
                aero_total = aero_total + ((rho * (Om * R) ** 2 * R**2 * dh) @ wa) * R
    return {
        "total": inertial_total + centrifugal_total - aero_total,
        "aerodynamic": -aero_total,
        "inertial": inertial_total,
        "centrifugal": centrifugal_total,
    }


def _deficiency_hinge_moment(props, fl, ma: Mapping, flap_motion, omega) -> np.ndarray:
    """The lift deficiency's share of Theodorsen's flap hinge moment per unit span at the
    stations of ``ma``, per rho (Omega R)^2 R^2, shape (K, P).

    The quasi-steady hinge moment here is Theodorsen's with C = 1 (thin airfoil, the
    apparent mass and rate terms included: tests/test_unsteady_hinge.py checks it to
    round-off), so the unsteady one adds the circulatory term with C(k) - 1:
    :func:`hhc.models.unsteady.section_model` ``"unsteady"`` less ``"apparent-mass"`` of the
    thin-airfoil section (quarter-chord pitch axis, the flap's chord fraction) at each
    station, speed u_T and semichord cbar / 2 (radius units, psi time), at each sample's
    frequency, with the rotor's finite-state deficiency.  The section inputs are
    Theodorsen's: plunge h = -w (down), its rate the downwash -u_P (blade motion and inflow,
    as the quasi-steady angle of attack theta - u_P / u_T), its acceleration -w_ddot; pitch
    the total pitch theta at the station; the flap eta times its effectiveness (as the
    quasi-steady flap terms), with their rates and accelerations (d/dpsi).
    """
    airfoil = SectionAirfoil(
        pitch_axis=2.0 * PITCH_AXIS - 1.0, flap_chord_fraction=fl.chord_fraction
    )
    eff = float(fl.effectiveness)
    shape = ma["u_T"].shape
    eta, eta_rate, eta_acc = (eff * np.broadcast_to(v, shape) for v in flap_motion)
    x = np.stack(
        [
            -ma["w"],
            -ma["u_P"],
            -ma["w_acc"],
            ma["theta"],
            ma["theta_rate"],
            ma["theta_acc"],
            eta,
            eta_rate,
            eta_acc,
        ],
        axis=-1,
    )  # (K, P, 9) in the order of hhc.models.unsteady.SECTION_INPUTS
    K, P = shape
    w = np.broadcast_to(np.asarray(omega, float), (K,))
    b = 0.5 * props.chord
    deficiency = DEFICIENCIES[props.aerodynamics.deficiency]
    out = np.zeros((K, P), complex)
    for j in range(P):
        speeds = np.unique(ma["u_T"][:, j])
        if speeds.size != 1:
            raise ModelError("the unsteady hinge moment needs a hover motion (u_T steady)")
        G = [
            section_model(
                airfoil, model=kind, deficiency=deficiency, speed=float(speeds[0]), semichord=b
            ).transfer(w)[:, 2, :]
            for kind in ("unsteady", "apparent-mass")
        ]  # (K, 9) each: H per unit of each input
        out[:, j] = np.einsum("kn,kn->k", G[0] - G[1], x[:, j, :])
    return out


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
        Section aerodynamics (default the rotor file's, :func:`flap_properties`).
    mass : FlapMass, optional
        Flap mass properties (default the rotor file's, :func:`flap_properties`).

    Returns
    -------
    ServoflapLoads
    """
    k = _flap_index(response.flaps, flap)
    props = response.structure.props
    fl = response.flaps[k]
    mass = flap_properties(props, fl)[1] if mass is None else mass
    h = servoflap_hinge_moment(response.motion(), k, aero=aero, mass=mass, omega=response.omega)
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


# -- hinge moment as a linear map of the N/rev inputs -----------------------------------------
@dataclass(frozen=True)
class HingeMomentMap:
    """A servoflap's hinge moment at the N/rev steady state as a linear map of the inputs (hover).

    Blade q (at psi_q = psi + 2 pi q / N_b, psi the fixed-frame reference azimuth) carries::

        H_q(psi) = Re( sum_f C[q, f] @ u e^{i nu_f psi} ) + Re( sum_g C0[q, g] @ t e^{i nu0_g psi} )

    with ``u = [x1_Nc, x1_Ns, x2_Nc, ...]`` the N/rev harmonics of the MBC inputs (interleaved,
    the toolbox's command vector) and ``t`` their steady (trim) values, all in degrees.  It is
    the moment :func:`servoflap_hinge_moment` gives for the blade's motion (aerodynamic,
    inertial and centrifugal; the blade's flap and torsion response at the flap included),
    per degree of each harmonic of each input.

    Parameters
    ----------
    inputs : tuple of str
        The MBC inputs (angle inputs of the model, e.g. ``("eta_0", "eta_c", "eta_s")``).
    harmonic : int
        N of the N/rev inputs.
    frequencies : numpy.ndarray, shape (F,)
        Blade-frame frequencies nu_f of the N/rev inputs (N - 1, N, N + 1) [per rev].
    coefficients : numpy.ndarray, complex, shape (n_blades, F, 2 m)
        C [N m per deg] (column 2 i: input i's cosine harmonic, 2 i + 1: its sine).
    trim_frequencies : numpy.ndarray, shape (F0,)
        Frequencies of the trim's blade-frame response (0 and 1/rev) [per rev].
    trim_coefficients : numpy.ndarray, complex, shape (n_blades, F0, m)
        C0 [N m per deg of each input's trim].
    """

    inputs: tuple[str, ...]
    harmonic: int
    frequencies: np.ndarray
    coefficients: np.ndarray
    trim_frequencies: np.ndarray
    trim_coefficients: np.ndarray

    def history(self, u, psi, trim=None) -> np.ndarray:
        """The hinge moment of every blade at the reference azimuths ``psi`` [N m].

        Parameters
        ----------
        u : array_like, shape (2 m,)
            N/rev harmonics of the inputs, interleaved (deg).
        psi : array_like, shape (T,)
            Fixed-frame reference azimuths [rad].
        trim : array_like, shape (m,), optional
            Steady values of the inputs (deg); default zero.

        Returns
        -------
        numpy.ndarray, shape (n_blades, T)
        """
        ps = np.asarray(psi, float)
        c = self.coefficients @ np.asarray(u, float)  # (n_blades, F)
        out = np.real(c @ np.exp(1j * np.outer(self.frequencies, ps)))
        if trim is not None:
            c0 = self.trim_coefficients @ np.asarray(trim, float)
            out = out + np.real(c0 @ np.exp(1j * np.outer(self.trim_frequencies, ps)))
        return out


def hinge_moment_map(
    model: RotorModel,
    inputs=None,
    *,
    flap: int = 0,
    harmonic: int | None = None,
    aero: FlapSectionAero | None = None,
    mass: FlapMass | None = None,
) -> HingeMomentMap:
    """The servoflap hinge moment per degree of each N/rev harmonic of each input, every blade.

    Each input's harmonic reaches blade q as three blade-frame harmonics
    (:func:`~hhc.models.blade_motion.blade_harmonics`); the hinge moment of each is
    :func:`servoflap_hinge_moment` of that motion, and the sine harmonic's is -i times the
    cosine's (x_s sin N psi = Re(-i x_s e^{i N psi})).  The trim part is the same at 0/rev.

    Parameters
    ----------
    model : RotorModel
        A hover model with dynamic inflow or none (see :func:`blade_response`).
    inputs : sequence of str, optional
        MBC inputs, the columns' order (default every angle input of the model).
    flap : int, optional
        Index of the servoflap (0-based).
    harmonic : int, optional
        N (per rev); default the blade count.
    aero : FlapSectionAero, optional
        Section aerodynamics of the flap (default from its chord fraction).
    mass : FlapMass, optional
        Flap mass properties (default :func:`default_flap_mass`).

    Returns
    -------
    HingeMomentMap

    Raises
    ------
    RotorInputError
        Forward flight, quasi-static inflow, an unknown input, a bad flap index or harmonic.
    """
    props = model.structure.props
    nb = props.blades
    n = nb if harmonic is None else harmonic
    if not isinstance(n, int) or isinstance(n, bool) or n < 2:
        raise RotorInputError(f"harmonic = {n!r} must be an integer >= 2 (per rev)")
    names = tuple(model.angle_input_names if inputs is None else inputs)
    for name in names:
        if name not in model.angle_input_names:
            raise RotorInputError(
                f"input {name!r}: the hinge-moment map takes angle inputs, one of "
                f"{', '.join(model.angle_input_names)}"
            )
    _flap_index(_flaps_of_model(model), flap)
    freqs = np.array([n - 1.0, float(n), n + 1.0])
    freqs0 = np.array([0.0, 1.0])
    m = len(names)
    C = np.zeros((nb, freqs.size, 2 * m), complex)
    C0 = np.zeros((nb, freqs0.size, m), complex)
    for q in range(nb):
        for i, name in enumerate(names):
            for w, table, cols in (
                (float(n), C, (2 * i, 2 * i + 1)),
                (0.0, C0, (i,)),
            ):
                grid = freqs if table is C else freqs0
                for comp in blade_harmonics(model, name, w, blade=q):
                    h = servoflap_hinge_moment(
                        comp.motion(), flap, aero=aero, mass=mass, omega=float(comp.omega[0])
                    )
                    f = int(np.flatnonzero(np.isclose(grid, comp.omega[0]))[0])
                    table[q, f, cols[0]] += h["total"][0]
                    if len(cols) == 2:  # the sine harmonic: the input times -i
                        table[q, f, cols[1]] += -1j * h["total"][0]
    return HingeMomentMap(
        inputs=names,
        harmonic=n,
        frequencies=freqs,
        coefficients=C,
        trim_frequencies=freqs0,
        trim_coefficients=C0,
    )


def servoflap_own_hinge_coefficients(
    model: RotorModel,
    flap: int = 0,
    *,
    aero: FlapSectionAero | None = None,
    mass: FlapMass | None = None,
    motion: str = "eta",
) -> np.ndarray:
    """The hinge moment's terms in the flap's own motion alone: ``H = k0 eta + k1 eta' + k2
    eta'' + (the blade's motion at the flap)``, ' = d/dpsi (or in the root pitch theta_r).

    :func:`servoflap_hinge_moment` is linear in the flap angle, its rate and acceleration and
    in the blade's motion; this evaluates it on three unit flap motions with the blade at rest
    (no modal motion, root pitch or inflow).  k0 holds the centrifugal and the aerodynamic
    deflection terms, k1 the aerodynamic rate terms, k2 the flap inertia and apparent mass.
    With ``motion="theta_r"`` the three unit motions are the root pitch's (the rigid pitch
    of the whole blade, the flap at rest): its terms in the flap's hinge moment.

    Parameters
    ----------
    model : RotorModel
        The rotor model.
    flap : int, optional
        Index of the servoflap (0-based).
    aero : FlapSectionAero, optional
        Section aerodynamics (default the rotor file's, :func:`flap_properties`).
    mass : FlapMass, optional
        Flap mass properties (default the rotor file's, :func:`flap_properties`).
    motion : str, optional
        ``"eta"`` (the flap's, default) or ``"theta_r"`` (the root pitch's).

    Returns
    -------
    numpy.ndarray, shape (3,)
        ``(k0, k1, k2)`` [N m per rad, per rad/rad of azimuth, per rad/rad^2 of azimuth].

    Raises
    ------
    RotorInputError
        A bad flap index or ``motion``.
    """
    flaps = _flaps_of_model(model)
    k = _flap_index(flaps, flap)
    st = model.structure
    nm = st.n_modes
    nf = len(flaps)
    template = blade_harmonics(model, flaps[k], 0.0, blade=0)[0].motion()
    if motion not in ("eta", "theta_r"):
        raise RotorInputError(f"motion = {motion!r}; allowed: 'eta', 'theta_r'")
    zeros3 = np.zeros(3)
    unit = np.zeros((3, 3, nf))  # (which, sample, flap)
    for j in range(3):
        unit[j, j, k] = 1.0
    flap_unit = motion == "eta"
    pitch = np.eye(3) if not flap_unit else np.zeros((3, 3))
    blade = BladeMotion(
        structure=st,
        flaps=template.flaps,
        modal=np.zeros((3, nm)),
        modal_rate=np.zeros((3, nm)),
        modal_acc=np.zeros((3, nm)),
        theta_r=pitch[0],
        theta_r_rate=pitch[1],
        theta_r_acc=pitch[2],
        eta=unit[0] * flap_unit,
        eta_rate=unit[1] * flap_unit,
        eta_acc=unit[2] * flap_unit,
        inflow=zeros3,
        inflow_r=zeros3,
        aerodynamic=template.aerodynamic,
    )
    return np.asarray(
        np.real(servoflap_hinge_moment(blade, k, aero=aero, mass=mass)["total"]), float
    )


def _flaps_of_model(model: RotorModel):
    return [x for x in model.angle_input_names if x.endswith("_0") and x != "theta_0"]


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
        propeller moment and the centrifugal cg-offset moment: what the link and the
        swashplate actuator must hold.
    force_summation : numpy.ndarray, complex, shape (F,)
        The model's own torques [N m]: without the propeller and centrifugal moments with
        the thesis's torsion terms, with them (= ``moment``) with ``torsion_terms =
        "complete"``.
    propeller : numpy.ndarray, complex, shape (F,)
        The propeller-moment share, Omega^2 int I_theta theta dr [N m].
    centrifugal : numpy.ndarray, complex, shape (F,)
        The centrifugal cg-offset share, -Omega^2 int m r x_cg w' dr [N m].
    modal : numpy.ndarray, complex, shape (F,)
        Modal internal moment (mode displacement) [N m]; converges to ``force_summation``
        as modes are added (slowly: module docstring).
    theta_r : numpy.ndarray, complex, shape (F,)
        Root pitch [rad].
    power : PowerStats
        Pitch actuator power ``moment`` x theta_r_dot [W].
    mode_acceleration : numpy.ndarray, complex, shape (F,)
        Modal internal moment by mode acceleration (the static correction included) [N m]:
        q0' (M u_ddot + K u - f) from the finite element's matrices; equals
        ``force_summation`` at any number of modes.
    """

    omega: np.ndarray
    moment: np.ndarray
    force_summation: np.ndarray
    propeller: np.ndarray
    modal: np.ndarray
    theta_r: np.ndarray
    power: PowerStats
    mode_acceleration: np.ndarray
    centrifugal: np.ndarray | None = None


def _aero_torque(motion: BladeMotion, r: np.ndarray, sec=None) -> np.ndarray:
    """The model's aerodynamic pitching moment per span at stations r (nondimensional, I_b
    Omega^2 / R units): servoflap p-bar moments (Eq. 2.50's first term) and the quasi-steady
    pitch damping -gamma cbar^2/16 u_T theta_dot, clipped at B as the model's integrals are
    (``sec``: the motion's section at r, if the caller has it)."""
    st = motion.structure
    props = st.props
    out = np.zeros((motion.n_samples, r.size), dtype=np.result_type(motion.eta, motion.modal))
    if not motion.aerodynamic:
        return out
    lock, cbar, B = st.lock, props.chord, props.tip_loss
    sec = motion.section(r) if sec is None else sec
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


def pitch_link_moment(motion: BladeMotion, *, total_only: bool = False) -> dict[str, np.ndarray]:
    """The pitch link's torque on the blade at each sample, SI (module docstring).

    Parameters
    ----------
    motion : BladeMotion
        The blade's motion.
    total_only : bool, optional
        Return ``total`` alone (the same numbers), skipping the modal internal moment and the
        mode acceleration (cross-checks; a load history needs the total only).

    Returns
    -------
    dict of str to numpy.ndarray, shape (K,)
        ``total`` (force summation with the propeller and centrifugal cg-offset moments:
        what the link holds), ``force_summation`` (the model's own torques), ``propeller``,
        ``centrifugal``, ``modal`` (the modal
        internal moment, mode displacement) and ``mode_acceleration`` (the modal internal
        moment with the static correction) [N m].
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
    applied = _aero_torque(motion, r, sec) @ wq
    propeller = (i_theta * sec["theta"]) @ wq  # minus the propeller moment -Omega^2 I theta
    # minus the moment of the radial centrifugal force m Omega^2 r at the cg of a flapped
    # section (the centrifugal half of the cg-offset coupling, hhc.models.fem)
    centrifugal = -(m * x * r * sec["slope"]) @ wq
    complete = st.modes.K_L0 is not None  # torsion_terms = "complete": both are in the model
    force_sum = inertia - applied
    if complete:
        force_sum = force_sum + propeller + centrifugal
    total = (force_sum if complete else force_sum + propeller + centrifugal) * scale
    if total_only:
        return {"total": total}
    # modal internal moment: the finite-element reaction at the root
    fe = st.modes.fe
    shapes = st.modes.shapes
    # mode acceleration: root reaction of the static displacement K^-1 (f - M u_ddot), which
    # is q0' (M u_ddot - f) (K q0 = 0; q0' f = the applied torque, its theta rows sum to 1)
    q0 = st.modes.q0
    u_acc_full = motion.modal_acc @ shapes.T + motion.theta_r_acc[:, None] * q0[None, :]
    mode_acc = u_acc_full @ (fe.M_full @ q0) - applied
    if complete:  # K q0 != 0: the propeller and centrifugal stiffness of a rigid pitch rotation
        u_full = motion.modal @ shapes.T + motion.theta_r[:, None] * q0[None, :]
        mode_acc = mode_acc + u_full @ (fe.K_full @ q0)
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
        "total": total,
        "force_summation": force_sum * scale,
        "propeller": propeller * scale,
        "centrifugal": centrifugal * scale,
        "modal": modal * scale,
        "mode_acceleration": mode_acc * scale,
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
        mode_acceleration=t["mode_acceleration"],
        centrifugal=t["centrifugal"],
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


# -- time histories of several harmonics -------------------------------------------------------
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
        Section aerodynamics (default the rotor file's, :func:`flap_properties`).
    mass : FlapMass, optional
        Flap mass properties (default the rotor file's, :func:`flap_properties`).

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
        Section aerodynamics (default the rotor file's, :func:`flap_properties`).
    mass : FlapMass, optional
        Flap mass properties (default the rotor file's, :func:`flap_properties`).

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
