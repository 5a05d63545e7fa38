"""Servoflap section aerodynamics from the flap geometry: quasi-steady thin-airfoil flap theory.

The rotor model takes a servoflap's section loads as two numbers (thesis Eqs. 2.29-2.33),
n-bar = c_l_eta / a and p-bar = c_m_eta / a, which the thesis took from XFOIL.  This module
derives them, and the hinge moment the flap actuator must hold, from the flap's geometry with
Theodorsen's flap functions T1..T14 (Theodorsen, "General theory of aerodynamic instability
and the mechanism of flutter", NACA Report 496, 1935) with the lift-deficiency function
C(k) = 1 (quasi-steady).  The steady terms are Glauert's thin-airfoil flap results.

Geometry (fractions of the blade chord c, measured aft from the leading edge)
-----------------------------------------------------------------------------
* plain flap of chord fraction E, hinged at its leading edge x_h = 1 - E (sealed gap);
* blade pitch axis at x_p (the rotor files put it at the quarter chord, x_p = 0.25).

Theodorsen's semichord coordinates: ``a = 2 x_p - 1`` (pitch axis), ``c = 2 x_h - 1``
(hinge).

Sign conventions (stated once, used everywhere)
-----------------------------------------------
* angle of attack alpha: nose up positive;
* flap angle eta: trailing edge down positive (Theodorsen's beta; the sense of a nose-up
  pitch, so alpha and eta add on the flap);
* plunge w: upward positive (Theodorsen's h is downward: h = -w);
* lift: upward positive; pitching moment: nose up positive, about the pitch axis x_p;
* hinge moment: the aerodynamic moment on the flap about its hinge, positive in the eta sense
  (trailing edge down).  A deflected flap is pushed back: the hinge moment per eta is negative.

Normalization
-------------
Per unit span, at air density rho and speed V::

    lift     L = 1/2 rho V^2 c   c_l
    moment   M = 1/2 rho V^2 c^2 c_m      (about the pitch axis)
    hinge    H = 1/2 rho V^2 c^2 c_h      (the *blade* chord c, not the flap chord)

Rates are reduced with the semichord b = c/2: alpha_dot* = alpha_dot b / V,
eta_dot* = eta_dot b / V, w_dot* = w_dot / V; accelerations alpha_ddot* = alpha_ddot (b/V)^2,
eta_ddot* likewise, w_ddot* = w_ddot b / V^2.  Each coefficient is the sum of a stiffness part
(per alpha, eta), a damping part (per the reduced rates) and an apparent-mass part (per the
reduced accelerations): the quasi-steady Theodorsen loads with C(k) = 1.

Lift-slope convention
---------------------
Thin-airfoil theory has c_l_alpha = 2 pi.  The coefficients here are the thin-airfoil values
times the flap ``effectiveness`` (gap and viscous losses, default 1) on every flap-angle term
(an effective flap angle effectiveness * eta); they
are *not* rescaled by a / 2 pi.  The rotor model's n-bar and p-bar divide them by the blade's
lift slope a::

    n-bar = effectiveness * c_l_eta / a,   p-bar = effectiveness * c_m_eta / a

which reproduces the thesis's values: a 20 % chord flap with a = 7.64 gives n-bar = 0.452
(thesis 0.461) and p-bar = -0.0838 (thesis -0.084, about the quarter chord).  Rescaling by
a / 2 pi instead would give n-bar = c_l_eta / (2 pi) = 0.550, farther from the thesis's
viscous XFOIL value; the effectiveness factor is the knob for such losses.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from hhc._validation import is_number
from hhc.errors import RotorInputError

__all__ = [
    "FLAP_LOADS",
    "FlapSectionAero",
    "flap_section_aero",
    "servoflap_coefficients",
    "theodorsen_functions",
]

#: rows of the coefficient arrays of :class:`FlapSectionAero`
FLAP_LOADS = ("lift", "moment", "hinge")


def _check(name: str, value, lo: float, hi: float, *, closed: bool = False) -> float:
    if not is_number(value) or not math.isfinite(value):
        raise RotorInputError(f"servoflap {name} must be a finite number; got {value!r}")
    ok = lo <= value <= hi if closed else lo < value < hi
    if not ok:
        brackets = "[]" if closed else "()"
        raise RotorInputError(
            f"servoflap {name} = {value!r} must lie in {brackets[0]}{lo}, {hi}{brackets[1]}"
        )
    return float(value)


def theodorsen_functions(c: float, a: float) -> dict[str, float]:
    """Theodorsen's flap functions T1..T14 (NACA Report 496, 1935, Table I).

    Parameters
    ----------
    c : float
        Hinge position in semichords aft of mid-chord, in [-1, 1] (``2 x_h - 1``).
    a : float
        Pitch-axis position in semichords aft of mid-chord, in [-1, 1] (``2 x_p - 1``).

    Returns
    -------
    dict of str to float
        ``{"T1": ..., ..., "T14": ...}`` (T6 = T2 is included for completeness).
    """
    s = math.sqrt(max(0.0, 1.0 - c * c))
    ac = math.acos(c)
    T1 = -s * (2.0 + c * c) / 3.0 + c * ac
    T2 = c * s * s - s * (1.0 + c * c) * ac + c * ac * ac
    T3 = -(0.125 + c * c) * ac * ac + 0.25 * c * s * ac * (7.0 + 2.0 * c * c)
    T3 -= 0.125 * s * s * (5.0 * c * c + 4.0)
    T4 = -ac + c * s
    T5 = -s * s - ac * ac + 2.0 * c * s * ac
    T7 = -(0.125 + c * c) * ac + 0.125 * c * s * (7.0 + 2.0 * c * c)
    T8 = -s * (2.0 * c * c + 1.0) / 3.0 + c * ac
    T9 = 0.5 * (s**3 / 3.0 + a * T4)
    T10 = s + ac
    T11 = ac * (1.0 - 2.0 * c) + s * (2.0 - c)
    T12 = s * (2.0 + c) - ac * (2.0 * c + 1.0)
    T13 = 0.5 * (-T7 - (c - a) * T1)
    T14 = 0.0625 + 0.5 * a * c
    return {
        "T1": T1, "T2": T2, "T3": T3, "T4": T4, "T5": T5, "T6": T2, "T7": T7,
        "T8": T8, "T9": T9, "T10": T10, "T11": T11, "T12": T12, "T13": T13, "T14": T14,
    }  # fmt: skip


@dataclass(frozen=True)
class FlapSectionAero:
    """Quasi-steady section loads of a blade section with a plain trailing-edge flap.

    Rows of every array are :data:`FLAP_LOADS` (c_l, c_m about the pitch axis, c_h about the
    hinge; normalization and signs in the module docstring).

    Parameters
    ----------
    chord_fraction : float
        Flap chord / blade chord E (hinge at x_h = 1 - E).
    pitch_axis : float
        Pitch-axis position x_p / c aft of the leading edge.
    effectiveness : float
        Factor on every flap-angle (eta) term, an effective flap angle eff * eta: gap and
        viscous losses (1 = ideal thin airfoil).
    stiffness : numpy.ndarray, shape (3, 2)
        Per [alpha, eta] (rad).
    damping : numpy.ndarray, shape (3, 3)
        Per the reduced rates [alpha_dot*, eta_dot*, w_dot*].
    inertia : numpy.ndarray, shape (3, 3)
        Per the reduced accelerations [alpha_ddot*, eta_ddot*, w_ddot*] (apparent mass).
    """

    chord_fraction: float
    pitch_axis: float
    effectiveness: float
    stiffness: np.ndarray
    damping: np.ndarray
    inertia: np.ndarray

    @property
    def hinge(self) -> float:
        """Hinge position x_h / c = 1 - chord_fraction (the flap's leading edge)."""
        return 1.0 - self.chord_fraction

    @property
    def lift_eta(self) -> float:
        """c_l per radian of flap (trailing edge down)."""
        return float(self.stiffness[0, 1])

    @property
    def moment_eta(self) -> float:
        """c_m about the pitch axis per radian of flap."""
        return float(self.stiffness[1, 1])

    @property
    def hinge_eta(self) -> float:
        """c_h per radian of flap (negative: the air pushes the flap back)."""
        return float(self.stiffness[2, 1])

    @property
    def lift_alpha(self) -> float:
        """c_l per radian of angle of attack (2 pi)."""
        return float(self.stiffness[0, 0])

    @property
    def moment_alpha(self) -> float:
        """c_m about the pitch axis per radian of angle of attack."""
        return float(self.stiffness[1, 0])

    @property
    def hinge_alpha(self) -> float:
        """c_h per radian of angle of attack."""
        return float(self.stiffness[2, 0])

    def n_bar(self, lift_slope: float) -> float:
        """The rotor model's n-bar = c_l_eta / a (module docstring: lift-slope convention).

        Parameters
        ----------
        lift_slope : float
            The blade's section lift slope a (1/rad), > 0.

        Returns
        -------
        float
        """
        a = _check("lift_slope", lift_slope, 0.0, math.inf)
        return self.lift_eta / a

    def p_bar(self, lift_slope: float) -> float:
        """The rotor model's p-bar = c_m_eta / a about the pitch axis.

        Parameters
        ----------
        lift_slope : float
            The blade's section lift slope a (1/rad), > 0.

        Returns
        -------
        float
        """
        a = _check("lift_slope", lift_slope, 0.0, math.inf)
        return self.moment_eta / a

    def with_overrides(
        self,
        *,
        lift_eta: float | None = None,
        moment_eta: float | None = None,
        hinge_eta: float | None = None,
    ) -> FlapSectionAero:
        """A copy with explicit steady flap coefficients (a rotor file's ``lift``, ``moment``,
        ``hinge_moment`` values) in place of the thin-airfoil ones; the rate and apparent-mass
        terms stay thin-airfoil.

        Parameters
        ----------
        lift_eta : float, optional
            c_l per radian of flap (n-bar times the lift slope a).
        moment_eta : float, optional
            c_m about the pitch axis per radian of flap (p-bar times a).
        hinge_eta : float, optional
            c_h per radian of flap (blade-chord based, module docstring).

        Returns
        -------
        FlapSectionAero
        """
        k = self.stiffness.copy()
        for row, (name, value) in enumerate(
            (("lift_eta", lift_eta), ("moment_eta", moment_eta), ("hinge_eta", hinge_eta))
        ):
            if value is not None:
                if not is_number(value) or not math.isfinite(value):
                    raise RotorInputError(
                        f"servoflap {name} must be a finite number; got {value!r}"
                    )
                k[row, 1] = float(value)
        return dataclasses.replace(self, stiffness=k)

    def coefficients(
        self,
        *,
        alpha=0.0,
        eta=0.0,
        alpha_rate=0.0,
        eta_rate=0.0,
        plunge_rate=0.0,
        alpha_acc=0.0,
        eta_acc=0.0,
        plunge_acc=0.0,
    ) -> np.ndarray:
        """c_l, c_m, c_h of a motion (reduced rates and accelerations, module docstring).

        Parameters
        ----------
        alpha, eta : float or complex or numpy.ndarray
            Angle of attack and flap angle (rad).
        alpha_rate, eta_rate, plunge_rate : float or complex or numpy.ndarray
            Reduced rates alpha_dot b/V, eta_dot b/V, w_dot/V.
        alpha_acc, eta_acc, plunge_acc : float or complex or numpy.ndarray
            Reduced accelerations alpha_ddot (b/V)^2, eta_ddot (b/V)^2, w_ddot b/V^2.

        Returns
        -------
        numpy.ndarray, shape (3, ...)
            [c_l, c_m, c_h] (broadcast over the inputs).
        """
        x = np.broadcast_arrays(
            *(np.asarray(v) for v in (alpha, eta, alpha_rate, eta_rate, plunge_rate,
                                      alpha_acc, eta_acc, plunge_acc))
        )  # fmt: skip
        mats = (self.stiffness, self.damping, self.inertia)
        out = 0.0
        k = 0
        for mat in mats:
            for j in range(mat.shape[1]):
                out = out + np.multiply.outer(mat[:, j], x[k])
                k += 1
        return np.asarray(out)


def flap_section_aero(
    chord_fraction: float, *, pitch_axis: float = 0.25, effectiveness: float = 1.0
) -> FlapSectionAero:
    """Quasi-steady thin-airfoil loads of a section with a plain flap (Theodorsen, C(k) = 1).

    Parameters
    ----------
    chord_fraction : float
        Flap chord / blade chord E, in (0, 1]; the hinge is the flap's leading edge,
        x_h = 1 - E (E = 1 is the whole plate pitching about its leading edge).
    pitch_axis : float, optional
        Pitch-axis position x_p / c aft of the leading edge, in [0, 1 - E] (the rotor files
        put it at the quarter chord).
    effectiveness : float, optional
        Factor on every flap term (gap and viscous losses), in (0, 1.5]; 1 = thin airfoil.

    Returns
    -------
    FlapSectionAero
        Stiffness, damping and apparent-mass coefficients of lift, moment and hinge moment.

    Raises
    ------
    RotorInputError
        If an argument is not a finite number in its range.

    Examples
    --------
    >>> f = flap_section_aero(0.2)
    >>> round(f.n_bar(7.64), 3), round(f.p_bar(7.64), 4)
    (0.452, -0.0838)
    """
    # (0, 1]: E = 1, a whole-chord flap, is the plate pitching about its leading edge
    E = _check("chord_fraction", chord_fraction, 0.0, 1.0, closed=True)
    if E == 0.0:
        raise RotorInputError("servoflap chord_fraction = 0.0 must lie in (0, 1]")
    xp = _check("pitch_axis", pitch_axis, 0.0, 1.0 - E, closed=True)
    eff = _check("effectiveness", effectiveness, 0.0, 1.5)
    a = 2.0 * xp - 1.0
    c = 2.0 * (1.0 - E) - 1.0
    T = theodorsen_functions(c, a)
    pi = math.pi
    ca = c - a
    # Theodorsen's P (down), M_alpha, M_beta with C(k) = 1, rewritten as coefficients of the
    # module docstring: c_l = -P / (rho V^2 b), c_m = M_alpha / (2 rho V^2 b^2),
    # c_h = M_beta / (2 rho V^2 b^2); the circulatory part Q / V = alpha + h_dot* +
    # (1/2 - a) alpha_dot* + T10/pi beta + T11/(2 pi) beta_dot*, h = -w.
    q_alpha, q_eta = 1.0, T["T10"] / pi
    q_alpha_rate, q_eta_rate, q_plunge_rate = 0.5 - a, T["T11"] / (2.0 * pi), -1.0
    # lift
    lift_k = [2 * pi * q_alpha, 2 * pi * q_eta]
    lift_d = [pi + 2 * pi * q_alpha_rate, -T["T4"] + 2 * pi * q_eta_rate, 2 * pi * q_plunge_rate]
    lift_i = [-pi * a, -T["T1"], -pi]
    # moment about the pitch axis
    cq = pi * (a + 0.5)
    mom_k = [cq * q_alpha, -0.5 * (T["T4"] + T["T10"]) + cq * q_eta]
    mom_d = [
        -0.5 * pi * (0.5 - a) + cq * q_alpha_rate,
        -0.5 * (T["T1"] - T["T8"] - ca * T["T4"] + 0.5 * T["T11"]) + cq * q_eta_rate,
        cq * q_plunge_rate,
    ]
    mom_i = [-0.5 * pi * (0.125 + a * a), 0.5 * (T["T7"] + ca * T["T1"]), -0.5 * pi * a]
    # hinge moment about the hinge, on the flap
    ch = -0.5 * T["T12"]
    hin_k = [ch * q_alpha, -0.5 * (T["T5"] - T["T4"] * T["T10"]) / pi + ch * q_eta]
    hin_d = [
        -0.5 * (-2.0 * T["T9"] - T["T1"] + T["T4"] * (a - 0.5)) + ch * q_alpha_rate,
        0.5 * T["T4"] * T["T11"] / (2.0 * pi) + ch * q_eta_rate,
        ch * q_plunge_rate,
    ]
    hin_i = [-T["T13"], 0.5 * T["T3"] / pi, -0.5 * T["T1"]]
    stiffness = np.array([lift_k, mom_k, hin_k])
    damping = np.array([lift_d, mom_d, hin_d])
    inertia = np.array([lift_i, mom_i, hin_i])
    # the effectiveness acts as an effective flap angle eff * eta: it scales the eta column
    for mat in (stiffness, damping, inertia):
        mat[:, 1] *= eff
    return FlapSectionAero(
        chord_fraction=E,
        pitch_axis=xp,
        effectiveness=eff,
        stiffness=stiffness,
        damping=damping,
        inertia=inertia,
    )


def servoflap_coefficients(
    chord_fraction: float,
    lift_slope: float,
    *,
    effectiveness: float = 1.0,
    pitch_axis: float = 0.25,
) -> tuple[float, float]:
    """The rotor model's (n-bar, p-bar) of a plain flap from its geometry.

    What a rotor file's ``[[servoflap]]`` gives when it states ``chord_fraction`` (and
    optionally ``effectiveness``) but not ``lift`` / ``moment``.

    Parameters
    ----------
    chord_fraction : float
        Flap chord / blade chord, in (0, 1].
    lift_slope : float
        The blade's section lift slope a (1/rad), > 0.
    effectiveness : float, optional
        Flap effectiveness (gap and viscous losses), in (0, 1.5].
    pitch_axis : float, optional
        Pitch axis x_p / c (the rotor files: the quarter chord).

    Returns
    -------
    (float, float)
        n-bar = effectiveness c_l_eta / a and p-bar = effectiveness c_m_eta / a.
    """
    aero = flap_section_aero(chord_fraction, pitch_axis=pitch_axis, effectiveness=effectiveness)
    return aero.n_bar(lift_slope), aero.p_bar(lift_slope)
