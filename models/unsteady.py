"""Unsteady section aerodynamics of an airfoil with a trailing-edge flap (issue 22, part 1).

Theodorsen's thin-airfoil theory (Theodorsen 1935, NACA Report 496) for pitch, plunge and a
trailing-edge flap, with the lift deficiency C(k) replaced by a finite-state approximation
realized in reduced time, so that the section becomes a linear state-space system.  This module
is the section model only: how its states enter the rotor's modal equations (the rotor
integrals of thesis App. A and the MBC state space of Sec. 2.7) is described in
``docs/unsteady-aerodynamics.md``.

Conventions (Theodorsen's, used throughout this module)
--------------------------------------------------------
Semichord b, speed U, density rho; chord coordinate x / b in [-1, 1] from the leading edge,
reduced frequency k = omega b / U, reduced time s = U t / b.

* ``h`` plunge, positive DOWN (the thesis's w is positive up: h = -w);
* ``alpha`` pitch, positive nose up, about the pitch axis at x / b = ``a`` (a = -1/2 is the
  quarter chord, the thesis's pitch axis, Sec. 2.1);
* ``eta`` flap deflection, positive trailing edge down, about the hinge at x / b = ``c``
  (c = 1 - 2 E for a flap of chord fraction E);
* outputs: lift ``L`` (positive up), moment ``M`` about the pitch axis (positive nose up) and
  flap hinge moment ``H`` (positive trailing edge down), per unit span.

Section loads (Theodorsen's Eqs., written with his T-functions of the hinge position)::

    L = pi rho b^2 [h'' + U alpha' - b a alpha'' - (U/pi) T4 eta' - (b/pi) T1 eta'']
        + a_l rho U b C Q
    M = -rho b^2 [pi (1/2 - a) U b alpha' + pi b^2 (1/8 + a^2) alpha'' - 2 a_l pbar U^2 eta
                  + (T1 - T8 - (c - a) T4 + T11/2) U b eta' - (T7 + (c - a) T1) b^2 eta''
                  - pi a b h''] + a_l rho U b^2 (a + 1/2) C Q
    H = -rho b^2 [(-2 T9 - T1 + T4 (a - 1/2)) U b alpha' + 2 T13 b^2 alpha''
                  + (T5 - T4 T10) U^2 eta / pi - T4 T11 U b eta' / (2 pi) - T3 b^2 eta'' / pi
                  - T1 b h''] - (a_l / 2 pi) rho U b^2 T12 C Q
    Q = U alpha + h' + b (1/2 - a) alpha' + U nbar eta + (b / 2 pi) T11 eta'

Q is the downwash at the three-quarter chord (the circulatory "effective angle of attack"
times U).  With the thin-airfoil coefficients ``a_l = 2 pi``, ``nbar = T10 / pi`` and
``pbar = -(T4 + T10) / (4 pi)`` these are exactly Theodorsen's.  A real section keeps its own
steady coefficients (the rotor file's lift slope ``a``, ``nbar = c_l_eta / a`` and
``pbar = c_m_eta / a`` about the quarter chord, thesis Eqs. 2.29-2.33): they replace the
circulatory lift slope, the flap's circulatory effectiveness and the flap's steady moment, so
that the steady (k = 0) loads equal the quasi-steady thesis model exactly; the
non-circulatory (apparent-mass) terms stay those of potential flow, and the steady hinge
moment is thin-airfoil theory's (the thesis has no hinge moment).

Lift deficiency
---------------
A finite-state approximation ``C(p) = A_0 + sum_i A_i b_i / (p + b_i)`` (p the Laplace variable
of reduced time, sum A = 1 so that C(0) = 1) is realized by one state per pole::

    dx_i/dt = (U / b) b_i (Q - x_i),     C Q = A_0 Q + sum_i A_i x_i

R. T. Jones' two-state form (NACA Report 681, 1940; Leishman, *Principles of Helicopter
Aerodynamics*, Sec. 8.6) is :data:`JONES`: A_0 = 0.5, (A, b) = (0.165, 0.0455), (0.335, 0.3),
whose indicial response is his Wagner-function approximation
1 - 0.165 exp(-0.0455 s) - 0.335 exp(-0.3 s).  Over 0 <= k <= 2 it is within
:attr:`FiniteStateDeficiency.max_error` (0.0146, at k = 0.41; 1.3 deg in phase) of
Theodorsen's C(k) (tests/test_unsteady.py checks it against the Hankel-function C(k) of
tests/reference/theodorsen.py).  :data:`FIT4`, a four-state minimax fit over the same range,
is within 0.0015 (0.13 deg) for twice the states.

Models (:data:`SECTION_MODELS`)
-------------------------------
* ``"unsteady"``: the loads above with the finite-state C;
* ``"apparent-mass"``: the loads above with C = 1 (the deficiency off, apparent mass kept);
* ``"quasi-steady"``: the thesis's Sec. 2.4 section loads: lift from the instantaneous angle
  of attack alpha + h'/U and the flap (no pitch-rate lift, no apparent mass), the quarter-chord
  flap moment and the quarter-chord pitch damping -(a_l / 16) rho U c^3 alpha' (Eq. 2.50's
  c^2/16 term), transferred to the pitch axis; the hinge moment its steady part.

All three have the same steady (k = 0) loads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hhc._validation import check_real
from hhc.errors import RotorInputError

__all__ = [
    "DEFICIENCIES",
    "FIT4",
    "JONES",
    "SECTION_INPUTS",
    "SECTION_MODELS",
    "SECTION_OUTPUTS",
    "FiniteStateDeficiency",
    "SectionAirfoil",
    "SectionModel",
    "TFunctions",
    "reduced_frequency",
    "section_model",
    "theodorsen_functions",
]

#: section-model options: finite-state deficiency, deficiency off (C = 1), thesis quasi-steady
SECTION_MODELS = ("unsteady", "apparent-mass", "quasi-steady")
#: inputs of :class:`SectionModel`: plunge (down), pitch (nose up), flap (TE down) and rates
SECTION_INPUTS = (
    "h",
    "h_dot",
    "h_ddot",
    "alpha",
    "alpha_dot",
    "alpha_ddot",
    "eta",
    "eta_dot",
    "eta_ddot",
)
#: outputs: lift (up), moment about the pitch axis (nose up), flap hinge moment (TE down)
SECTION_OUTPUTS = ("L", "M", "H")


@dataclass(frozen=True)
class TFunctions:
    """Theodorsen's T-functions T1 ... T14 of the hinge c and pitch axis a (NACA Rep. 496).

    Parameters
    ----------
    c, a : float
        Hinge and pitch axis, x / b from midchord (semichords).
    T1, T2, T3, T4, T5, T7, T8, T9, T10, T11, T12, T13, T14 : float
        The functions (T6 = T2 is not stored).
    """

    c: float
    a: float
    T1: float
    T2: float
    T3: float
    T4: float
    T5: float
    T7: float
    T8: float
    T9: float
    T10: float
    T11: float
    T12: float
    T13: float
    T14: float


def theodorsen_functions(c: float, a: float = -0.5) -> TFunctions:
    """Theodorsen's T-functions for a hinge at x / b = c and a pitch axis at x / b = a.

    Parameters
    ----------
    c : float
        Flap hinge, x / b from midchord, in (-1, 1) (c = 1 - 2 E for a flap of chord
        fraction E).
    a : float, optional
        Pitch axis, x / b from midchord, in [-1, 1] (default the quarter chord, -1/2).

    Returns
    -------
    TFunctions

    Raises
    ------
    RotorInputError
        If c or a is outside its range.
    """
    c = check_real(
        "flap hinge c (x/b from midchord)",
        c,
        lo=-1,
        hi=1,
        lo_open=True,
        hi_open=True,
        error=RotorInputError,
    )
    a = check_real("pitch axis a (x/b from midchord)", a, lo=-1, hi=1, error=RotorInputError)
    s = math.sqrt(1.0 - c * c)
    ac = math.acos(c)
    T1 = -s * (2 + c * c) / 3 + c * ac
    T2 = c * (1 - c * c) - s * (1 + c * c) * ac + c * ac * ac
    T3 = (
        -(0.125 + c * c) * ac * ac
        + 0.25 * c * s * ac * (7 + 2 * c * c)
        - 0.125 * (1 - c * c) * (5 * c * c + 4)
    )
    T4 = -ac + c * s
    T5 = -(1 - c * c) - ac * ac + 2 * c * s * ac
    T7 = -(0.125 + c * c) * ac + 0.125 * c * s * (7 + 2 * c * c)
    T8 = -s * (2 * c * c + 1) / 3 + c * ac
    T9 = 0.5 * (s**3 / 3 + a * T4)
    T10 = s + ac
    T11 = ac * (1 - 2 * c) + s * (2 - c)
    T12 = s * (2 + c) - ac * (2 * c + 1)
    T13 = -0.5 * (T7 + (c - a) * T1)
    T14 = 1.0 / 16.0 + 0.5 * a * c
    return TFunctions(c, a, T1, T2, T3, T4, T5, T7, T8, T9, T10, T11, T12, T13, T14)


@dataclass(frozen=True)
class FiniteStateDeficiency:
    """A finite-state lift deficiency C(p) = A_0 + sum_i A_i b_i / (p + b_i) in reduced time.

    Parameters
    ----------
    A : tuple of float
        Residues A_1 ... A_n (> 0).
    b : tuple of float
        Poles b_1 ... b_n (> 0, per semichord travelled).
    name : str
        A label.

    Notes
    -----
    A_0 = 1 - sum A, so that C(0) = 1 (the steady lift) by construction; C(inf) = A_0.
    """

    A: tuple[float, ...]
    b: tuple[float, ...]
    name: str = "finite-state"

    def __post_init__(self) -> None:
        if len(self.A) != len(self.b) or not self.A:
            raise RotorInputError(
                f"lift deficiency {self.name}: A and b need the same (nonzero) length; got "
                f"{len(self.A)} and {len(self.b)}"
            )
        for label, vals in (("A", self.A), ("b", self.b)):
            for v in vals:
                check_real(
                    f"lift deficiency {self.name} {label}",
                    v,
                    lo=0,
                    lo_open=True,
                    error=RotorInputError,
                )

    @property
    def n_states(self) -> int:
        return len(self.A)

    @property
    def A0(self) -> float:
        """The direct term 1 - sum A (C at infinite frequency)."""
        return 1.0 - math.fsum(self.A)

    def __call__(self, k) -> np.ndarray:
        """C(i k) at reduced frequencies k (array_like, >= 0); complex array."""
        p = 1j * np.asarray(k, dtype=float)
        out = np.full(p.shape, self.A0, dtype=complex)
        for Ai, bi in zip(self.A, self.b, strict=True):
            out = out + Ai * bi / (p + bi)
        return out

    def indicial(self, s) -> np.ndarray:
        """Indicial (Wagner) response to a unit step of Q at s = 0: 1 - sum A_i exp(-b_i s).

        Parameters
        ----------
        s : array_like
            Reduced time U t / b (semichords travelled); 0 for s < 0.

        Returns
        -------
        numpy.ndarray
        """
        s = np.asarray(s, dtype=float)
        out = np.ones(s.shape)
        for Ai, bi in zip(self.A, self.b, strict=True):
            out = out - Ai * np.exp(-bi * s)
        return np.where(s >= 0, out, 0.0)

    def realization(self, rate: float = 1.0) -> tuple[np.ndarray, ...]:
        """(A, B, C, D) of the state-space C: input Q, output C Q, time t = s b / U.

        Parameters
        ----------
        rate : float, optional
            U / b, converting reduced time to the time unit wanted (1: reduced time).

        Returns
        -------
        A : (n, n), B : (n, 1), C : (1, n), D : (1, 1) numpy.ndarray
        """
        bb = np.asarray(self.b, dtype=float) * rate
        return (
            -np.diag(bb),
            bb[:, None],
            np.asarray(self.A, dtype=float)[None, :],
            np.array([[self.A0]]),
        )

    @property
    def max_error(self) -> float:
        """max |C_fs(ik) - C(k)| over 0 <= k <= 2 (computed once by the test suite; see the
        module docstring for Jones' form)."""
        return _MAX_ERROR.get(self.name, math.nan)


#: R. T. Jones' two-state approximation (NACA Report 681, 1940)
JONES = FiniteStateDeficiency(A=(0.165, 0.335), b=(0.0455, 0.3), name="jones")
#: a four-state fit: minimax |C_fit - C| over 0 <= k <= 2 with C(0) = 1 and C(inf) = 1/2
#: imposed and positive residues (a monotonic indicial response); ten times Jones' accuracy
#: (0.0015 against 0.0146, phase error 0.13 deg) for twice the states
FIT4 = FiniteStateDeficiency(
    A=(0.0179, 0.101159, 0.26711, 0.113831),
    b=(0.006054, 0.046113, 0.179252, 0.601724),
    name="fit4",
)
#: the finite-state lift deficiencies by name
DEFICIENCIES = {d.name: d for d in (JONES, FIT4)}
# max |C_fs(ik) - C(k)| on 0 <= k <= 2 (step 1e-3) against the Hankel-function C(k), checked
# by tests/test_unsteady.py::test_deficiency_error_over_k_range
_MAX_ERROR = {"jones": 0.0146, "fit4": 0.0015}


@dataclass(frozen=True)
class SectionAirfoil:
    """Geometry and steady coefficients of a flapped section.

    Parameters
    ----------
    pitch_axis : float
        Pitch axis a, x / b from midchord in [-1, 1] (-0.5: quarter chord).
    flap_chord_fraction : float
        Flap chord / chord E in (0, 1); the hinge is at c = 1 - 2 E.
    lift_slope : float
        Circulatory lift-curve slope a_l [1/rad] (2 pi: thin airfoil).
    flap_lift : float or None
        nbar = c_l_eta / a_l; ``None``: thin-airfoil T10 / pi.
    flap_moment : float or None
        pbar = c_m_eta / a_l about the quarter chord; ``None``: thin-airfoil
        -(T4 + T10) / (4 pi).
    """

    pitch_axis: float = -0.5
    flap_chord_fraction: float = 0.2
    lift_slope: float = 2.0 * math.pi
    flap_lift: float | None = None
    flap_moment: float | None = None

    def __post_init__(self) -> None:
        check_real(
            "section pitch_axis (x/b from midchord)",
            self.pitch_axis,
            lo=-1,
            hi=1,
            error=RotorInputError,
        )
        check_real(
            "section flap_chord_fraction",
            self.flap_chord_fraction,
            lo=0,
            hi=1,
            lo_open=True,
            hi_open=True,
            error=RotorInputError,
        )
        check_real(
            "section lift_slope [1/rad]",
            self.lift_slope,
            lo=0,
            hi=4 * math.pi,
            lo_open=True,
            error=RotorInputError,
        )
        for name in ("flap_lift", "flap_moment"):
            v = getattr(self, name)
            if v is not None:
                check_real(f"section {name}", v, lo=-2, hi=2, error=RotorInputError)

    @property
    def hinge(self) -> float:
        """Hinge position c = 1 - 2 E (x / b from midchord)."""
        return 1.0 - 2.0 * self.flap_chord_fraction

    @property
    def t(self) -> TFunctions:
        return theodorsen_functions(self.hinge, self.pitch_axis)

    @property
    def nbar(self) -> float:
        """Flap lift effectiveness c_l_eta / a_l used (file value or thin airfoil)."""
        return self.t.T10 / math.pi if self.flap_lift is None else float(self.flap_lift)

    @property
    def pbar(self) -> float:
        """Flap quarter-chord moment effectiveness c_m_eta / a_l used."""
        if self.flap_moment is None:
            return -(self.t.T4 + self.t.T10) / (2.0 * self.lift_slope)
        return float(self.flap_moment)


@dataclass(frozen=True)
class SectionModel:
    """A linear state-space section: x' = A x + B u, y = C x + D u (time t, units of the call).

    Parameters
    ----------
    airfoil : SectionAirfoil
        The section.
    model : str
        One of :data:`SECTION_MODELS`.
    speed, semichord, density : float
        U, b, rho (any consistent units; 1, 1, 1 gives reduced time and loads per rho U^2 b).
    A, B, C, D : numpy.ndarray
        State-space matrices; inputs :data:`SECTION_INPUTS`, outputs :data:`SECTION_OUTPUTS`;
        states the lag states of the deficiency (none without it).
    """

    airfoil: SectionAirfoil
    model: str
    speed: float
    semichord: float
    density: float
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    @property
    def n_states(self) -> int:
        return int(self.A.shape[0])

    def transfer(self, omega) -> np.ndarray:
        """Loads per unit input, C (i omega I - A)^-1 B + D.

        Parameters
        ----------
        omega : array_like, shape (F,)
            Frequencies [rad per time unit of the model] (with U = b = 1: reduced frequency k).

        Returns
        -------
        numpy.ndarray, complex, shape (F, 3, 9)
            Outputs :data:`SECTION_OUTPUTS` per unit of each of :data:`SECTION_INPUTS`.
        """
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        n = self.n_states
        out = np.empty((w.size, 3, 9), dtype=complex)
        for i, wi in enumerate(w):
            G = self.D.astype(complex)
            if n:
                G = G + self.C @ np.linalg.solve(1j * wi * np.eye(n) - self.A, self.B)
            out[i] = G
        return out

    def motion_response(self, omega) -> np.ndarray:
        """Loads per unit harmonic amplitude of [h, alpha, eta], shape (F, 3, 3) (complex).

        Each motion q e^{i omega t} feeds its three inputs [q, i omega q, -omega^2 q].

        Parameters
        ----------
        omega : array_like, shape (F,)
            Frequencies [rad per time unit of the model] (with U = b = 1: reduced frequency k).

        Returns
        -------
        numpy.ndarray, complex, shape (F, 3, 3)
            [L, M, H] (rows) per unit amplitude of h, alpha, eta (columns).
        """
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        G = self.transfer(w)
        s = 1j * w[:, None]
        lift = np.stack([np.ones_like(s), s, s * s], axis=-1)  # (F, 1, 3)
        return np.stack(
            [(G[:, :, 3 * j : 3 * j + 3] * lift).sum(axis=-1) for j in range(3)], axis=-1
        )

    def steady(self) -> np.ndarray:
        """Steady loads per unit [h, alpha, eta] (omega = 0), shape (3, 3), real."""
        return self.motion_response([0.0])[0].real


def section_model(
    airfoil: SectionAirfoil | None = None,
    *,
    model: str = "unsteady",
    deficiency: FiniteStateDeficiency = JONES,
    speed: float = 1.0,
    semichord: float = 1.0,
    density: float = 1.0,
) -> SectionModel:
    """The state-space section model (module docstring) of a flapped airfoil.

    Parameters
    ----------
    airfoil : SectionAirfoil, optional
        The section (default: thin airfoil, quarter-chord pitch axis, 20 % flap).
    model : str, optional
        ``"unsteady"``, ``"apparent-mass"`` or ``"quasi-steady"`` (:data:`SECTION_MODELS`).
    deficiency : FiniteStateDeficiency, optional
        Finite-state C used by ``"unsteady"`` (default R. T. Jones').
    speed, semichord, density : float, optional
        U, b, rho (> 0).

    Returns
    -------
    SectionModel

    Raises
    ------
    RotorInputError
        If an option is unknown or a number is out of range.
    """
    af = SectionAirfoil() if airfoil is None else airfoil
    if not isinstance(af, SectionAirfoil):
        raise RotorInputError(f"airfoil must be a SectionAirfoil; got {type(af).__name__}")
    if model not in SECTION_MODELS:
        raise RotorInputError(f"section model = {model!r}; allowed: {', '.join(SECTION_MODELS)}")
    if not isinstance(deficiency, FiniteStateDeficiency):
        raise RotorInputError("deficiency must be a FiniteStateDeficiency (e.g. JONES)")
    U = check_real("section speed U", speed, lo=0, lo_open=True, error=RotorInputError)
    b = check_real("section semichord b", semichord, lo=0, lo_open=True, error=RotorInputError)
    rho = check_real("section density rho", density, lo=0, lo_open=True, error=RotorInputError)
    t, a, c = af.t, af.pitch_axis, af.hinge
    al, nbar, pbar = af.lift_slope, af.nbar, af.pbar
    pi = math.pi
    # input order: h, h', h'', alpha, alpha', alpha'', eta, eta', eta''
    # three-quarter-chord downwash Q (circulatory input)
    Qrow = np.array([0, 1, 0, U, b * (0.5 - a), 0, U * nbar, b * t.T11 / (2 * pi), 0])
    # circulatory load per unit C Q: lift, moment about the axis, hinge moment
    Kc = np.array(
        [
            al * rho * U * b,
            al * rho * U * b * b * (a + 0.5),
            -al / (2 * pi) * rho * U * b * b * t.T12,
        ]
    )
    # steady non-circulatory moment and hinge moment of the flap
    m_eta = 2 * al * pbar * rho * U * U * b * b
    h_eta = -rho * b * b * U * U * (t.T5 - t.T4 * t.T10) / pi
    if model == "quasi-steady":
        Qqs = np.array([0, 1, 0, U, 0, 0, U * nbar, 0, 0])  # thesis: alpha - u_P/u_T
        N = np.zeros((3, 9))
        N[1, 4] = -al / 2 * rho * U * b**3  # -(a_l/16) rho U c^3 about the quarter chord
        N[1, 6] = m_eta
        N[2, 6] = h_eta
        # the quarter-chord moment moved to the pitch axis: + (a + 1/2) b L
        D = N + np.outer(Kc, Qqs)
        return SectionModel(
            af, model, U, b, rho, np.zeros((0, 0)), np.zeros((0, 9)), np.zeros((3, 0)), D
        )
    rb2 = rho * b * b
    N = np.zeros((3, 9))
    # lift: pi rho b^2 [h'' + U alpha' - b a alpha'' - (U/pi) T4 eta' - (b/pi) T1 eta'']
    N[0, [2, 4, 5, 7, 8]] = pi * rb2 * np.array([1, U, -b * a, -U / pi * t.T4, -b / pi * t.T1])
    # moment about the pitch axis
    N[1, 4] = -rb2 * pi * (0.5 - a) * U * b
    N[1, 5] = -rb2 * pi * b * b * (0.125 + a * a)
    N[1, 6] = m_eta
    N[1, 7] = -rb2 * (t.T1 - t.T8 - (c - a) * t.T4 + 0.5 * t.T11) * U * b
    N[1, 8] = rb2 * (t.T7 + (c - a) * t.T1) * b * b
    N[1, 2] = rb2 * pi * a * b
    # hinge moment
    N[2, 4] = -rb2 * (-2 * t.T9 - t.T1 + t.T4 * (a - 0.5)) * U * b
    N[2, 5] = -rb2 * 2 * t.T13 * b * b
    N[2, 6] = h_eta
    N[2, 7] = rb2 * t.T4 * t.T11 * U * b / (2 * pi)
    N[2, 8] = rb2 * t.T3 * b * b / pi
    N[2, 2] = rb2 * t.T1 * b
    if model == "apparent-mass":
        D = N + np.outer(Kc, Qrow)
        return SectionModel(
            af, model, U, b, rho, np.zeros((0, 0)), np.zeros((0, 9)), np.zeros((3, 0)), D
        )
    Ad, Bd, Cd, Dd = deficiency.realization(U / b)
    A = Ad
    B = Bd @ Qrow[None, :]
    C = Kc[:, None] @ Cd
    D = N + Dd[0, 0] * np.outer(Kc, Qrow)
    return SectionModel(af, model, U, b, rho, A, B, C, D)


def reduced_frequency(harmonic: float, chord: float, r: float, mu: float = 0.0) -> float:
    """Reduced frequency k = omega b / U of a blade section in hover (mu = 0) or at psi = 0.

    k = n c_bar / (2 (r + mu sin psi)) at psi = 0, i.e. n c_bar / (2 r): ``harmonic`` n is
    omega / Omega, ``chord`` c_bar = c / R, ``r`` the station r / R.

    Parameters
    ----------
    harmonic : float
        omega / Omega (> 0), e.g. 3 for 3/rev.
    chord : float
        c / R (> 0).
    r : float
        Station r / R (> 0).
    mu : float, optional
        Advance ratio (the tangential speed is r + mu sin psi; at psi = 0 it is r).

    Returns
    -------
    float
    """
    n = check_real("harmonic omega/Omega", harmonic, lo=0, lo_open=True, error=RotorInputError)
    cb = check_real("chord c/R", chord, lo=0, lo_open=True, error=RotorInputError)
    rr = check_real("station r/R", r, lo=0, lo_open=True, error=RotorInputError)
    check_real("advance ratio mu", mu, lo=0, error=RotorInputError)
    return n * cb / (2.0 * rr)
