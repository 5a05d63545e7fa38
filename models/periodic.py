"""The linear time-periodic (LTP) rotor behind the thesis's LTI model, and the LTI error.

The thesis (Sec. 2.2, App. B) turns the rotating-frame blade equations into constant-coefficient
multi-blade-coordinate (MBC) equations by keeping only collective and first-cyclic coordinates
and *dropping* the N/rev periodic coefficients (Eq. B.19).  Here nothing is dropped: every blade
q = 0..N-1, at azimuth psi_q = psi + 2 pi q / N (docs/conventions.md), carries its own modal
amplitudes a_q(psi), the coefficients keep their full azimuthal variation, and the fixed-frame
Pitt-Peters inflow is driven by the hub loads summed over the individual blades.  The steady
periodic response to an N/rev fixed-frame input is found by harmonic balance (Hill's method), and
its N/rev output harmonics give the periodic system's T-matrix, to be compared with the LTI
T-matrix of :meth:`RotorModel.frequency_response`.

Per-blade equations (time psi = Omega t, ()' = d/dpsi; u_T = r + mu sin psi_q)
------------------------------------------------------------------------------
Eq. 2.20 with K_L0 = 0, in the rotating frame of blade q::

    M_LL a_q'' + K_LL a_q = Q_L(psi_q) - M_L0 theta_q''

with the modal forces of Eqs. 2.44-2.53 (App. A.1 integrals, superscript = power of r)::

    Q_L = [A^2 + 2 mu s A^1 + mu^2 s^2 A^0] a_q                       (2.45, elastic twist)
        + [mu c B^1 + 1/2 mu^2 sin(2 psi_q) B^0] a_q                  (2.47, mu w' cos psi)
        + [C^1 + mu s C^0] a_q'  +  [M^1 + mu s M^0] a_q'             (2.48, 2.52)
        + [S^2 + 2 mu s S^1 + mu^2 s^2 S^0] theta_q                   (2.44, root pitch)
        + [N^1 + mu s N^0] theta_q'                                   (2.53, pitch damping)
        + sum_f [E_f^2 + ...  +  L_f^2 + ...] eta_fq                  (2.49, 2.51, servoflaps)
        - [D^1 + mu s D^0] lambda_0
        - [D^2 + mu s D^1] (lambda_c c + lambda_s s)                  (2.46, inflow)

where s = sin psi_q, c = cos psi_q.  Each bracket is the r-expansion of u_T^n times an azimuthal
factor: u_T^2 for the lift of a pitch angle, u_T for a u_P term (u_P = lambda + mu w' cos psi +
w', Eq. 2.27) and for the quasi-steady pitch damping (:func:`_ut_coefficient`).

Blade root shear (Eqs. 2.59-2.68, units rho A (Omega R)^2)::

    S_q = 1/(2N) { [F^2 + 2 mu s F^1 + mu^2 s^2 F^0] theta_q                    (2.61)
                 + [G^2 + ...] a_q + [mu c H^1 + 1/2 mu^2 sin 2psi_q H^0] a_q   (2.62, 2.64)
                 + [J^1 + mu s J^0] a_q'                                         (2.65)
                 + sum_f [K_f^2 + ...] eta_fq                                    (2.66)
                 - [F^1 + mu s F^0] lambda_0 - [F^2 + mu s F^1](lambda_c c + lambda_s s) } (2.63)
        + 1/N { m*_theta_r theta_q'' + m*_a a_q'' }                              (2.67, 2.68)

the braces being the aerodynamic part S_q,aero.  Hub loads (Eqs. 2.69-2.73)::

    C_T = sum_q S_q,   C_M = -e sum_q S_q cos psi_q,   C_L = +e sum_q S_q sin psi_q,

and the fixed-frame inflow (Eq. 2.57 / C.2), driven by the same sums of S_q,aero only::

    M_lambda lambda' + L_lambda^-1 lambda = [C_T, C_M, C_L]_aero.

With ``[aerodynamics] inflow_forcing = "disk-moments"`` (issue 22) the moment rows of the
forcing are the disk's aerodynamic moments, -sum_q int r dF_z cos psi_q and
sum_q int r dF_z sin psi_q: the same brackets with the integrals shifted by one power of r
(:func:`hhc.models.inflow_forcing.disk_moment_integrals`) and 1 in place of e.

With the unsteady section model (``model = "unsteady"``, docs/unsteady-aerodynamics.md) every
blade carries the LTI model's terms in its own frame (:func:`_unsteady_terms`): the apparent
mass on M_LL, M_L0, m*_a, m*_theta_r, the pitch-rate and flap-rate lift and moments (rate
patterns u_T (...)'), the flap acceleration, and with the lift deficiency its lag states,
per pole i and aerodynamic station r_p, x_iqp' = (2 b_i / cbar) r_p (Q_q(r_p) - x_iqp),
whose lift (gamma/2) u_T (A_0 Q + sum A_i x_i), u_T = r_p + mu sin psi_q, replaces the
quasi-steady lift in the blade's modal forces, its root shear and the inflow forcing.  The
state is then x = [a_0 .. a_{N-1}, lambda, x_0 .. x_{N-1}] (:meth:`PeriodicRotor.lag_slice`,
pole-major per blade).  Only the circulatory loads force the inflow; the non-circulatory ones
are in the hub loads only.

Inputs: fixed-frame theta_0, theta_c, theta_s (root pitch) and eta_0, eta_c, eta_s per
servoflap, mapped to each blade by theta_q = theta_0 + theta_c cos psi_q + theta_s sin psi_q
(likewise eta_fq).  For a harmonic input the blade angle, rate and acceleration are exact trig
polynomials, so the root-pitch acceleration needs no double integrator.

Harmonic balance
----------------
Every coefficient above is a trig polynomial in psi of degree <= 3.  With x = [a_0 .. a_{N-1},
lambda] expanded as x(psi) = sum_{|k| <= K} X_k e^{i k psi}, the system
sum_d P_d(psi) x^(d) = sum_d Q_d(psi) w^(d) (w = blade input angles) becomes the banded linear
system sum_{d,j} P_d[j] (i (k-j))^d X_{k-j} = RHS_k (Galerkin truncation at |k| <= K), solved by
sparse LU.  The blade response falls off fast with harmonic order (every step costs a factor
~mu and the blade impedance grows like k^2), so a modest K suffices; :func:`periodic_tmatrix`
by default raises K until two successive T-matrices agree to ``tol``.

Restricting the same harmonic-balance system to the MBC ansatz (blade harmonics h-1, h, h+1,
inflow harmonic h, complex input e^{i h psi} only) reproduces the thesis's constant-coefficient
MBC model exactly: that is precisely the procedure of App. B (substitute x_0 + x_c cos + x_s sin,
apply the summation operators, drop the periodic terms), so the test suite checks every A.3-A.6
matrix, including its mu^2 entries, through an independent route, and computes the same
periodic T-matrix by time integration of the blade-by-blade equations as a check on the
harmonic-balance machinery itself (both in the tests' reference solvers).  The comparison with
the LTI model is :mod:`hhc.analysis.lti_error`.

T-matrix conventions (docs/conventions.md): rows [CT_hc, CT_hs, CM_hc, CM_hs, CL_hc, CL_hs],
columns [x1_hc, x1_hs, x2_hc, x2_hs, ...] for inputs theta_0, theta_c, theta_s, eta_0, eta_c,
eta_s (eta{k}_... for several flaps); coefficient units per degree.  The LTI T-matrix has
blocks [[g_r, g_i], [-g_i, g_r]]; the periodic one need not: chains of the N/rev periodic
couplings reach 2N/rev and map the input at +h onto -h, so a periodic 2x2 block is a direct
part plus an "image" part, y = g u + g_img conj(u) with phasors u = u_c - i u_s,
y = y_c - i y_s (:func:`hhc.analysis.lti_error.split_block`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from math import comb

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from hhc._memo import ObjectMemo
from hhc._validation import check_int
from hhc.conventions import DEG
from hhc.errors import ModelError, RotorInputError

from .inflow import pitt_peters_matrices, trim_inflow
from .inflow_forcing import disk_moment_integrals
from .statespace import INFLOW_OPTIONS, flight_condition, rotor_structure
from .unsteady import DEFICIENCIES, FiniteStateDeficiency
from .unsteady_rotor import flap_unsteady_integrals, noncirculatory_terms, station_modes

__all__ = [
    "HarmonicSolution",
    "PeriodicRotor",
    "PolyMatrix",
    "default_harmonic",
    "flap_properties",
    "harmonic_balance",
    "periodic_rotor",
    "periodic_tmatrix",
    "tp_eval",
]

# ---------------------------------------------------------------------------------------------
# trig polynomials: {harmonic j: coefficient} meaning f(psi) = sum_j f_j exp(i j psi)
# ---------------------------------------------------------------------------------------------
TrigPoly = dict

ONE: TrigPoly = {0: 1.0 + 0j}


def _tp_mul(p: TrigPoly, q: TrigPoly) -> TrigPoly:
    out: TrigPoly = {}
    for i, a in p.items():
        for j, b in q.items():
            out[i + j] = out.get(i + j, 0.0) + a * b
    return out


def _tp_scale(p: TrigPoly, c) -> TrigPoly:
    return {j: c * v for j, v in p.items()}


def _cos(phi: float) -> TrigPoly:
    """cos(psi + phi)."""
    return {1: 0.5 * np.exp(1j * phi), -1: 0.5 * np.exp(-1j * phi)}


def _sin(phi: float) -> TrigPoly:
    """sin(psi + phi)."""
    return {1: np.exp(1j * phi) / 2j, -1: -np.exp(-1j * phi) / 2j}


def _tp_pow(p: TrigPoly, n: int) -> TrigPoly:
    out = ONE
    for _ in range(n):
        out = _tp_mul(out, p)
    return out


def tp_eval(p: TrigPoly, psi) -> np.ndarray:
    """Value of a (scalar or matrix-valued) trig polynomial at ``psi`` (real part).

    Parameters
    ----------
    p : dict of int to complex or array_like
        Trig polynomial ``{j: f_j}`` meaning f(psi) = sum_j f_j exp(i j psi); the
        coefficients may be scalars or equally shaped arrays.
    psi : float or array_like
        Azimuth(s) psi = Omega t (rad).

    Returns
    -------
    numpy.ndarray
        Re f(psi), shape ``psi.shape + coefficient shape``.
    """
    psi = np.asarray(psi, dtype=float)
    out = 0.0
    for j, c in p.items():
        out = out + np.multiply.outer(np.exp(1j * j * psi), np.asarray(c))
    return np.real(out)


def _ut_coefficient(X, n: int, mu: float, phi: float, *, shift: int = 0, factor=ONE) -> TrigPoly:
    """The coefficient of int r^shift u_T^n (...) factor(psi_q) dr for blade azimuth psi_q =
    psi + phi, u_T = r + mu sin psi_q, in terms of the App. A.1 integrals X^k:

        sum_{k=0}^{n} binom(n, k) X^{k + shift} (mu sin psi_q)^{n - k} factor(psi_q).

    n = 2, shift = 0 gives the pitch pattern X^2 + 2 mu sin X^1 + mu^2 sin^2 X^0 of Eqs. 2.44,
    2.45, 2.49, 2.51, 2.61, 2.62, 2.66; n = 1 the rate pattern X^1 + mu sin X^0 of Eqs. 2.48,
    2.52, 2.53, 2.65; factor = mu cos psi_q the slope pattern of Eqs. 2.47, 2.64; shift = 1 with
    factor cos/sin psi_q the inflow gradient terms of Eqs. 2.46, 2.63.  ``X`` is indexed by k
    first; its blocks may be matrices (m, n), columns or scalars.
    """
    musin = _tp_scale(_sin(phi), mu)
    out: TrigPoly = {}
    for k in range(n + 1):
        blk = np.asarray(X[k + shift], dtype=complex) * comb(n, k)
        for j, c in _tp_mul(_tp_pow(musin, n - k), factor).items():
            out[j] = out.get(j, 0.0) + c * blk
    return out


def _col(x) -> np.ndarray:
    """(3, n) integral -> (3, n, 1) column blocks (a modal force per unit scalar input)."""
    x = np.asarray(x, dtype=float)
    return x.reshape(3, -1, 1)


def _row(x) -> np.ndarray:
    """(3, n) or (3,) integral -> (3, 1, n) row blocks (a scalar load per unit modal motion)."""
    x = np.asarray(x, dtype=float)
    return x.reshape(3, 1, -1)


# ---------------------------------------------------------------------------------------------
# the blade-by-blade periodic system
# ---------------------------------------------------------------------------------------------
class PolyMatrix:
    """A matrix-valued trig polynomial, assembled block by block: {j: (rows, cols) complex}.

    Parameters
    ----------
    rows, cols : int
        Matrix shape.

    Attributes
    ----------
    shape : tuple of int
        ``(rows, cols)``.
    terms : dict of int to numpy.ndarray
        Complex coefficient matrix of each harmonic j: M(psi) = Re sum_j terms[j] e^{i j psi}.
    """

    def __init__(self, rows: int, cols: int):
        self.shape = (rows, cols)
        self.terms: dict[int, np.ndarray] = {}

    def add(self, rows, cols, poly: TrigPoly, scale=1.0) -> None:
        """self[rows, cols] += scale * poly(psi).

        Parameters
        ----------
        rows, cols : slice or int
            Block of the matrix.
        poly : dict of int to complex or array_like
            Trig polynomial of the block.
        scale : complex, optional
            Factor.
        """
        for j, c in poly.items():
            if j not in self.terms:
                self.terms[j] = np.zeros(self.shape, dtype=complex)
            self.terms[j][rows, cols] += scale * np.asarray(c)

    def add_weighted(self, rows, other: PolyMatrix, src_rows, weight: TrigPoly, scale=1.0):
        """self[rows, :] += scale * weight(psi) * other[src_rows, :].

        Parameters
        ----------
        rows : slice or int
            Rows of this matrix.
        other : PolyMatrix
            Source matrix (same number of columns).
        src_rows : slice or int
            Its rows.
        weight : dict of int to complex
            Scalar trig polynomial multiplying them.
        scale : complex, optional
            Factor.
        """
        for j, c in other.terms.items():
            for jw, w in weight.items():
                self.add(rows, slice(None), {j + jw: c[src_rows]}, scale * w)

    def evaluate(self, psi, d: int = 0, *, cols: slice | None = None) -> np.ndarray:
        """The d-th psi-derivative of the matrix at the azimuths ``psi``.

        Parameters
        ----------
        psi : array_like, shape (T,)
            Azimuths [rad].
        d : int, optional
            Derivative order.
        cols : slice, optional
            Only these columns (default all).

        Returns
        -------
        numpy.ndarray, shape (T, rows, cols)
        """
        psi = np.atleast_1d(np.asarray(psi, dtype=float))
        js = np.array(sorted(self.terms), dtype=int)
        cs = slice(None) if cols is None else cols
        shape = (self.shape[0], len(range(self.shape[1])[cs]))
        if js.size == 0:
            return np.zeros((psi.size, *shape))
        coef = np.array([self.terms[j][:, cs] for j in js])
        phase = np.exp(1j * np.outer(psi, js)) * (1j * js[None, :]) ** d
        out = phase @ coef.reshape(js.size, -1)
        return out.real.reshape(psi.size, *shape)

    def __call__(self, psi: float) -> np.ndarray:
        return self.evaluate(psi)[0]


@dataclass
class PeriodicRotor:
    """The per-blade LTP rotor: sum_d P[d](psi) x^(d) = sum_d Q[d](psi) w^(d),
    y = sum_d O[d](psi) x^(d) + sum_d V[d](psi) w^(d), w = Mw(psi) u.

    x = [a_0 (n_m), ..., a_{N-1} (n_m), lambda_0, lambda_c, lambda_s] (modal amplitudes of each
    blade in its own frame, fixed-frame inflow); w = [theta_q (N), eta_1q (N), ...] blade angles
    [rad]; u = fixed-frame inputs [theta_0, theta_c, theta_s, eta_0, eta_c, eta_s, ...] [rad];
    y = [C_T, C_M, C_L] (total hub loads).  ``P, Q, O, V`` are lists over the derivative order
    d = 0, 1, 2 of :class:`PolyMatrix` (matrix-valued trig polynomials in psi = Omega t,
    ()^(d) = d^d/dpsi^d).

    Parameters
    ----------
    n_blades : int
        Number of blades N.
    n_modes : int
        Blade modes per blade n_m.
    n_flaps : int
        Number of servoflaps.
    mu : float
        Advance ratio.
    P : list of PolyMatrix
        State coefficients P[d], each (n_x, n_x).
    Q : list of PolyMatrix
        Blade-angle input coefficients Q[d], each (n_x, n_w).
    O : list of PolyMatrix
        Hub-load output coefficients of the state O[d], each (3, n_x).
    V : list of PolyMatrix
        Hub-load output coefficients of the blade angles V[d], each (3, n_w).
    Mw : PolyMatrix
        Map (n_w, n_u) from the fixed-frame inputs to the blade angles,
        theta_q = theta_0 + theta_c cos psi_q + theta_s sin psi_q (likewise eta).
    input_names : tuple of str
        Fixed-frame input names ``theta_0, theta_c, theta_s, eta_0, ...``.
    inflow_model : str
        ``"dynamic"``, ``"quasi-static"`` or ``"off"``.
    n_lag : int, optional
        Aerodynamic lag states per blade (``[aerodynamics] model = "unsteady"`` with the lift
        deficiency: poles x stations, pole-major; default none).  The state is then
        x = [a_0 .. a_{N-1}, lambda, x_0 .. x_{N-1}] (:meth:`lag_slice`).
    """

    n_blades: int
    n_modes: int
    n_flaps: int
    mu: float
    P: list
    Q: list
    O: list
    V: list
    Mw: PolyMatrix
    input_names: tuple[str, ...]
    inflow_model: str
    n_lag: int = 0

    @property
    def n_x(self) -> int:
        return self.n_blades * (self.n_modes + self.n_lag) + 3

    def lag_slice(self, q: int) -> slice:
        """Slice of blade ``q``'s aerodynamic lag states in the state x (empty without them).

        Parameters
        ----------
        q : int
            Blade index 0..N-1.

        Returns
        -------
        slice
        """
        start = self.n_blades * self.n_modes + 3 + q * self.n_lag
        return slice(start, start + self.n_lag)

    @property
    def n_w(self) -> int:
        return self.n_blades * (1 + self.n_flaps)

    @property
    def n_u(self) -> int:
        return 3 * (1 + self.n_flaps)

    def blade_slice(self, q: int) -> slice:
        """Slice of blade ``q``'s modal amplitudes in the state x.

        Parameters
        ----------
        q : int
            Blade index 0..N-1 (blade q at psi_q = psi + 2 pi q / N).

        Returns
        -------
        slice
        """
        return slice(q * self.n_modes, (q + 1) * self.n_modes)

    @property
    def inflow_slice(self) -> slice:
        n = self.n_blades * self.n_modes
        return slice(n, n + 3)


#: RotorProperties.with_servoflaps per rotor and flap spans (periodic_rotor and ltp_rotor of
#: one plant ask for the same spans)
_FLAP_PROPS = ObjectMemo(32)


def _hub_loads(
    shear: PolyMatrix, N: int, arm: float, moments: PolyMatrix | None = None
) -> PolyMatrix:
    """Hub loads of per-blade rows, Eqs. 2.69-2.73: C_T = sum S_q, C_M = -arm sum M_q cos psi_q,
    C_L = arm sum M_q sin psi_q (``moments`` default ``shear``; arm e for the hub reactions)."""
    moments = shear if moments is None else moments
    out = PolyMatrix(3, shear.shape[1])
    for q in range(N):
        phi = 2 * math.pi * q / N
        out.add_weighted(slice(0, 1), shear, slice(q, q + 1), ONE)
        out.add_weighted(slice(1, 2), moments, slice(q, q + 1), _cos(phi), -arm)
        out.add_weighted(slice(2, 3), moments, slice(q, q + 1), _sin(phi), arm)
    return out


def flap_properties(props, flaps):
    """``props.with_servoflaps(flaps)``, validated once per rotor and spans.

    Parameters
    ----------
    props : RotorProperties
        The rotor.
    flaps : sequence of (float, float)
        Servoflap spans r/R.

    Returns
    -------
    RotorProperties
    """
    spans = tuple(tuple(map(float, f)) for f in flaps)
    return _FLAP_PROPS.get(props, spans, lambda: props.with_servoflaps(list(spans)))


def periodic_rotor(
    rotor, flight=None, *, flaps=None, inflow: str = "dynamic", deficiency=None
) -> PeriodicRotor:
    """Assemble the blade-by-blade periodic equations of a rotor at a flight condition.

    The equations of the module docstring (Eqs. 2.20, 2.44-2.53, 2.57, 2.59-2.73).

    Parameters
    ----------
    rotor : str, RotorProperties or RotorStructure
        Rotor name or file path, properties, or a precomputed structure.
    flight : FlightCondition or float, optional
        Flight condition, or an advance ratio mu (default hover).
    flaps : list of (float, float), optional
        Servoflap spans r/R overriding the rotor file's, as in :func:`build_model`.
    inflow : str, optional
        ``"dynamic"``, ``"quasi-static"`` or ``"off"``, as in :func:`build_model`.
    deficiency : FiniteStateDeficiency, optional
        The finite-state lift deficiency of the unsteady model's lag states (default the
        rotor's ``[aerodynamics] deficiency``), as in
        :func:`~hhc.models.unsteady_rotor.with_lift_deficiency`.

    Returns
    -------
    PeriodicRotor

    Raises
    ------
    RotorInputError
        If an argument is invalid or the rotor has no servoflap.
    """
    st = rotor_structure(rotor)
    flight = flight_condition(flight)
    if inflow not in INFLOW_OPTIONS:
        raise RotorInputError(f"inflow = {inflow!r}; allowed: {', '.join(INFLOW_OPTIONS)}")
    aero = st.aerodynamics
    if aero.unsteady and inflow == "quasi-static":
        raise RotorInputError(
            "[aerodynamics] model = 'unsteady' needs inflow 'dynamic' or 'off' (the lag states "
            "cannot be closed with a quasi-static inflow); got inflow = 'quasi-static'"
        )
    props = st.props
    model_flaps = st.model_flaps(flaps)
    flap_int = [fi for _, fi in model_flaps]
    fprops = props if flaps is None else flap_properties(props, [s for s, _ in model_flaps])
    if not aero.unsteady and aero.inflow_forcing != "disk-moments":
        # the blade, inflow and pitch part does not depend on the flaps: assembled once per
        # rotor, flight condition and inflow model, the flaps' columns added per span
        rotor_part = _ROTOR_PART.get(
            st, (flight, inflow), lambda: _assemble(st, flight, [], props, inflow, deficiency)
        )
        return _with_flaps(rotor_part, st, flight, flap_int, inflow)
    return _assemble(st, flight, flap_int, fprops, inflow, deficiency)


#: the flap-independent part of periodic_rotor per rotor structure and (flight, inflow)
_ROTOR_PART = ObjectMemo(16)


def _assemble(st, flight, flap_int, fprops, inflow, deficiency) -> PeriodicRotor:
    """The periodic equations of :func:`periodic_rotor` with the flaps of ``flap_int``
    (App. A.1 integrals; none: the blade, inflow and pitch part only) on ``fprops``."""
    aero = st.aerodynamics
    props = st.props
    nf = len(flap_int)
    ct_sigma = props.ct_sigma if flight.ct_sigma is None else flight.ct_sigma
    state = trim_inflow(flight, props.solidity * ct_sigma)
    mu, e, N = float(flight.mu), props.hinge_offset, props.blades
    nm = st.n_modes
    ai, si, modes = st.aero, st.structural, st.modes
    lag = _lag_layout(st, fprops, deficiency)
    n_lag = 0 if lag is None else lag[0].n_states * lag[1].size  # lag states per blade
    nx, nw, nu = N * nm + 3 + N * n_lag, N * (1 + nf), 3 * (1 + nf)
    il = slice(N * nm, N * nm + 3)

    P = [PolyMatrix(nx, nx) for _ in range(3)]
    Q = [PolyMatrix(nx, nw) for _ in range(3)]
    Sx = [PolyMatrix(N, nx) for _ in range(3)]  # aerodynamic root shear S_q,aero (row q)
    Sw = [PolyMatrix(N, nw) for _ in range(3)]
    disk = aero.inflow_forcing == "disk-moments"
    # with the disk-moment forcing: the blade's int r dF_z, the root-shear brackets on the
    # integrals with one more power of r (inflow_forcing module)
    Dx = [PolyMatrix(N, nx) for _ in range(3)] if disk else Sx
    Dw = [PolyMatrix(N, nw) for _ in range(3)] if disk else Sw
    if disk:
        d_ai, d_flaps = disk_moment_integrals(
            modes,
            ai,
            [(f.span, f.lift) for f in fprops.servoflaps],
            root_cutout=props.root_cutout,
            tip_loss=props.tip_loss,
            sigma_a=st.sigma_a,
        )
    shear_sets = [(Sx, Sw, ai, flap_int)] + ([(Dx, Dw, d_ai, d_flaps)] if disk else [])
    Ix = [PolyMatrix(N, nx) for _ in range(3)]  # inertial root shear
    Iw = [PolyMatrix(N, nw) for _ in range(3)]
    Mw = PolyMatrix(nw, nu)
    D_col, S_col, N_col = _col(ai.D), _col(ai.S), _col(ai.N)
    half_n = 1.0 / (2 * N)

    for q in range(N):
        phi = 2 * math.pi * q / N
        aq = slice(q * nm, (q + 1) * nm)
        th = slice(q, q + 1)
        cq, sq = _cos(phi), _sin(phi)
        mucos = _tp_scale(cq, mu)
        ut = functools.partial(_ut_coefficient, mu=mu, phi=phi)

        # Eq. 2.20 (K_L0 = 0), motion-dependent forces on the left:
        #   M_LL a'' + K_LL a - Q_L(a, a', lambda) = Q_L(theta, theta', eta) - M_L0 theta''
        P[2].add(aq, aq, {0: modes.M_LL})
        P[0].add(aq, aq, {0: modes.K_LL})
        P[0].add(aq, aq, ut(ai.A, 2), -1.0)  # Eq. 2.45
        P[0].add(aq, aq, ut(ai.B, 1, factor=mucos), -1.0)  # Eq. 2.47
        P[1].add(aq, aq, ut(ai.C, 1), -1.0)  # Eq. 2.48
        P[1].add(aq, aq, ut(ai.M, 1), -1.0)  # Eq. 2.52
        # Eq. 2.46: L_lambda = -[D^1 + mu s D^0] l0 - [D^2 + mu s D^1](lc c + ls s), on the LHS
        P[0].add(aq, slice(il.start, il.start + 1), ut(D_col, 1))
        P[0].add(aq, slice(il.start + 1, il.start + 2), ut(D_col, 1, shift=1, factor=cq))
        P[0].add(aq, slice(il.start + 2, il.start + 3), ut(D_col, 1, shift=1, factor=sq))
        Q[0].add(aq, th, ut(S_col, 2))  # Eq. 2.44
        Q[1].add(aq, th, ut(N_col, 1))  # Eq. 2.53
        Q[2].add(aq, th, {0: -modes.M_L0.reshape(nm, 1)})  # Eq. 2.20, -M_L0 theta''
        if modes.K_L0 is not None:  # torsion_terms = "complete": -K_L0 theta
            Q[0].add(aq, th, {0: -modes.K_L0.reshape(nm, 1)})
        for f, fi in enumerate(flap_int):
            eq = slice(N * (f + 1) + q, N * (f + 1) + q + 1)
            Q[0].add(aq, eq, ut(_col(fi.E), 2))  # Eq. 2.49
            Q[0].add(aq, eq, ut(_col(fi.L), 2))  # Eq. 2.51

        # root shear of blade q, Eqs. 2.61-2.68 (and the disk moment's r-weighted shear)
        r = slice(q, q + 1)
        for SX, SW, xi, fis in shear_sets:
            Fr, Gr, Hr, Jr = _row(xi.F), _row(xi.G), _row(xi.H), _row(xi.J)
            SW[0].add(r, th, ut(Fr, 2), half_n)  # Eq. 2.61
            SX[0].add(r, aq, ut(Gr, 2), half_n)  # Eq. 2.62
            SX[0].add(r, slice(il.start, il.start + 1), ut(Fr, 1), -half_n)  # Eq. 2.63
            SX[0].add(r, slice(il.start + 1, il.start + 2), ut(Fr, 1, shift=1, factor=cq), -half_n)
            SX[0].add(r, slice(il.start + 2, il.start + 3), ut(Fr, 1, shift=1, factor=sq), -half_n)
            SX[0].add(r, aq, ut(Hr, 1, factor=mucos), half_n)  # Eq. 2.64
            SX[1].add(r, aq, ut(Jr, 1), half_n)  # Eq. 2.65
            for f, fi in enumerate(fis):
                eq = slice(N * (f + 1) + q, N * (f + 1) + q + 1)
                SW[0].add(r, eq, ut(_row(fi.K), 2), half_n)  # Eq. 2.66
        Iw[2].add(r, th, {0: np.array([[si.m_theta_r]])}, 1.0 / N)  # Eq. 2.67
        Ix[2].add(r, aq, {0: si.m_a.reshape(1, nm)}, 1.0 / N)  # Eq. 2.68

        # blade angles from the fixed-frame inputs: theta_q = theta_0 + theta_c c + theta_s s
        for f in range(1 + nf):
            wq = slice(N * f + q, N * f + q + 1)
            Mw.add(wq, slice(3 * f, 3 * f + 1), ONE)
            Mw.add(wq, slice(3 * f + 1, 3 * f + 2), cq)
            Mw.add(wq, slice(3 * f + 2, 3 * f + 3), sq)

    if aero.unsteady:  # docs/unsteady-aerodynamics.md
        sets = (P, Q, Sx, Sw, Dx, Dw, Ix, Iw, disk)
        _unsteady_terms(st, fprops, mu, N, nm, il, lag, sets)

    def hub(shear: PolyMatrix, moments: PolyMatrix | None = None, arm: float = e) -> PolyMatrix:
        return _hub_loads(shear, N, arm, moments)

    # the inflow forcing: [C_T, C_M, C_L]_aero of the hub reactions, or the disk moments
    arm = 1.0 if disk else e
    Ox_aero = [hub(s, m, arm) for s, m in zip(Sx, Dx, strict=True)]
    Ow_aero = [hub(s, m, arm) for s, m in zip(Sw, Dw, strict=True)]
    O = [hub(s) for s in Sx]
    V = [hub(s) for s in Sw]
    for d in range(3):
        for j, c in hub(Ix[d]).terms.items():
            O[d].add(slice(None), slice(None), {j: c})
        for j, c in hub(Iw[d]).terms.items():
            V[d].add(slice(None), slice(None), {j: c})

    # Eq. 2.57 / C.2: M lambda' + L^-1 lambda - y_aero(x) = y_aero(w)
    M_in, L_in = pitt_peters_matrices(state)
    if inflow == "off":
        P[0].add(il, il, {0: np.eye(3)})
    else:
        if inflow == "dynamic":
            P[1].add(il, il, {0: M_in})
        P[0].add(il, il, {0: np.linalg.inv(L_in)})
        for d in range(3):
            for j, c in Ox_aero[d].terms.items():
                P[d].add(il, slice(None), {j: c}, -1.0)
            for j, c in Ow_aero[d].terms.items():
                Q[d].add(il, slice(None), {j: c})

    names = ["theta_0", "theta_c", "theta_s"]
    for k in range(nf):
        tag = "eta" if nf == 1 else f"eta{k + 1}"
        names += [f"{tag}_0", f"{tag}_c", f"{tag}_s"]
    return PeriodicRotor(
        n_blades=N,
        n_modes=nm,
        n_flaps=nf,
        mu=mu,
        P=P,
        Q=Q,
        O=O,
        V=V,
        Mw=Mw,
        input_names=tuple(names),
        inflow_model=inflow,
        n_lag=n_lag,
    )


def _with_flaps(base: PeriodicRotor, st, flight, flap_int, inflow: str) -> PeriodicRotor:
    """The quasi-steady periodic rotor with the flaps of ``flap_int``: ``base`` (the same rotor,
    flight condition and inflow model without flaps, :func:`_assemble`) and the flaps' own
    columns of Q, V and Mw (their rows and columns in Mw), assembled with the same terms in the
    same order as :func:`_assemble` (every matrix element gets the same sums: equal to the
    bit).  Only the flap blade angles' columns depend on the flaps (Eqs. 2.49, 2.51, 2.66 and
    the inflow forcing of their root shear)."""
    props = st.props
    nf = len(flap_int)
    mu, e, N = float(flight.mu), props.hinge_offset, props.blades
    nm = st.n_modes
    nx, nwf = N * nm + 3, N * nf
    il = slice(N * nm, N * nm + 3)
    Qf = [PolyMatrix(nx, nwf) for _ in range(3)]
    Swf = [PolyMatrix(N, nwf) for _ in range(3)]
    Mwf = PolyMatrix(nwf, 3 * nf)
    half_n = 1.0 / (2 * N)
    for q in range(N):
        phi = 2 * math.pi * q / N
        aq = slice(q * nm, (q + 1) * nm)
        cq, sq = _cos(phi), _sin(phi)
        ut = functools.partial(_ut_coefficient, mu=mu, phi=phi)
        for f, fi in enumerate(flap_int):
            eq = slice(N * f + q, N * f + q + 1)
            Qf[0].add(aq, eq, ut(_col(fi.E), 2))  # Eq. 2.49
            Qf[0].add(aq, eq, ut(_col(fi.L), 2))  # Eq. 2.51
        r = slice(q, q + 1)
        for f, fi in enumerate(flap_int):
            eq = slice(N * f + q, N * f + q + 1)
            Swf[0].add(r, eq, ut(_row(fi.K), 2), half_n)  # Eq. 2.66
        for f in range(nf):
            wq = slice(N * f + q, N * f + q + 1)
            Mwf.add(wq, slice(3 * f, 3 * f + 1), ONE)
            Mwf.add(wq, slice(3 * f + 1, 3 * f + 2), cq)
            Mwf.add(wq, slice(3 * f + 2, 3 * f + 3), sq)

    # the inflow forcing of the flaps' columns is the same hub load (the hub-reaction arm e)
    Vf = [_hub_loads(s, N, e) for s in Swf]
    if inflow != "off":
        for d in range(3):
            for j, c in Vf[d].terms.items():
                Qf[d].add(il, slice(None), {j: c}, 1.0)

    def copy(m: PolyMatrix) -> PolyMatrix:
        out = PolyMatrix(*m.shape)
        out.terms = {j: c.copy() for j, c in m.terms.items()}
        return out

    def hstack(a: PolyMatrix, b: PolyMatrix) -> PolyMatrix:
        out = PolyMatrix(a.shape[0], a.shape[1] + b.shape[1])
        for j in {**a.terms, **b.terms}:
            t = np.zeros(out.shape, dtype=complex)
            if j in a.terms:
                t[:, : a.shape[1]] = a.terms[j]
            if j in b.terms:
                t[:, a.shape[1] :] = b.terms[j]
            out.terms[j] = t
        return out

    Mw = PolyMatrix(N * (1 + nf), 3 * (1 + nf))
    for j in {**base.Mw.terms, **Mwf.terms}:
        t = np.zeros(Mw.shape, dtype=complex)
        if j in base.Mw.terms:
            t[:N, :3] = base.Mw.terms[j]
        if j in Mwf.terms:
            t[N:, 3:] = Mwf.terms[j]
        Mw.terms[j] = t
    names = list(base.input_names)
    for k in range(nf):
        tag = "eta" if nf == 1 else f"eta{k + 1}"
        names += [f"{tag}_0", f"{tag}_c", f"{tag}_s"]
    return PeriodicRotor(
        n_blades=N,
        n_modes=nm,
        n_flaps=nf,
        mu=base.mu,
        P=[copy(m) for m in base.P],
        Q=[hstack(a, b) for a, b in zip(base.Q, Qf, strict=True)],
        O=[copy(m) for m in base.O],
        V=[hstack(a, b) for a, b in zip(base.V, Vf, strict=True)],
        Mw=Mw,
        input_names=tuple(names),
        inflow_model=base.inflow_model,
        n_lag=base.n_lag,
    )


# ---------------------------------------------------------------------------------------------
# the unsteady section aerodynamics, blade by blade (issue 22; docs/unsteady-aerodynamics.md)
# ---------------------------------------------------------------------------------------------
def _tp_matmul(p: TrigPoly, q: TrigPoly) -> TrigPoly:
    """Product of two matrix-valued trig polynomials (coefficients multiplied with @)."""
    out: TrigPoly = {}
    for i, a in p.items():
        for j, b in q.items():
            out[i + j] = out.get(i + j, 0.0) + np.asarray(a) @ np.asarray(b)
    return out


def _tp_add(*polys: TrigPoly) -> TrigPoly:
    out: TrigPoly = {}
    for p in polys:
        for j, c in p.items():
            out[j] = out.get(j, 0.0) + np.asarray(c, dtype=complex)
    return out


def _lag_layout(st, fprops, deficiency=None):
    """(deficiency, r, w, W, S, T) of the lift deficiency's lag states (the stations of
    :func:`hhc.models.unsteady_rotor.station_modes`, as in the LTI model), or None."""
    aero = st.aerodynamics
    if not (aero.unsteady and aero.lift_deficiency):
        return None
    if deficiency is None:
        deficiency = DEFICIENCIES[aero.deficiency]
    elif not isinstance(deficiency, FiniteStateDeficiency):
        raise RotorInputError(
            f"deficiency must be a FiniteStateDeficiency; got {type(deficiency).__name__}"
        )
    edges = [x for f in fprops.servoflaps for x in f.span]
    return (deficiency, *station_modes(st, edges, 4))


def _unsteady_terms(st, fprops, mu: float, N: int, nm: int, il: slice, lag, sets) -> None:
    """Add the unsteady section's terms of every blade to the periodic system in place.

    The same terms as the LTI model's (:func:`hhc.models.statespace.build_model` and
    :func:`hhc.models.unsteady_rotor.with_lift_deficiency`), with nothing dropped: the apparent
    mass (M_LL, M_L0, m_a, m_theta_r of :func:`~hhc.models.unsteady_rotor.noncirculatory_terms`),
    the pitch-rate lift, the servoflaps' rate and acceleration terms
    (:func:`~hhc.models.unsteady_rotor.flap_unsteady_terms`' integrals) and, with the lift
    deficiency, per blade q, pole i and aerodynamic station r_p a lag state

        x_iqp' = (2 b_i / cbar) r_p (Q_q(r_p) - x_iqp),
        Q_q = u_T (theta_q + theta_e) - lambda_0 - r (lambda_c cos psi_q + lambda_s sin psi_q)
              - mu w' cos psi_q - w' + (cbar/2) theta_tot' + u_T nbar eta_q + q_f eta_q'

    (u_T = r_p + mu sin psi_q; the pole uses the station's mean speed r_p as the LTI model's
    does, see its module docstring), whose lift (gamma/2) u_T [A_0 Q + sum_i A_i x_i] replaces
    the quasi-steady (gamma/2) u_T Q in the blade's modal forces, its root shear and the inflow
    forcing (the circulatory loads only; the non-circulatory ones load the hub, not the wake).

    ``sets`` holds the PolyMatrix lists of :func:`periodic_rotor` (P, Q, Sx, Sw, Dx, Dw, Ix,
    Iw, disk); ``lag`` is :func:`_lag_layout`'s (None: no lag states).
    """
    P, Q, Sx, Sw, Dx, Dw, Ix, Iw, disk = sets
    p = st.props
    nc = noncirculatory_terms(st)
    half_n = 1.0 / (2 * N)
    nb = N * nm
    flap_terms = [flap_unsteady_integrals(st, f) for f in fprops.servoflaps]
    deficiency = None
    if lag is not None:
        deficiency, r, w, W, S, T = lag
        Pn = r.size
        n_lag = deficiency.n_states * Pn
    for q in range(N):
        phi = 2 * math.pi * q / N
        aq = slice(q * nm, (q + 1) * nm)
        th = slice(q, q + 1)
        rq = slice(q, q + 1)
        cq, sq = _cos(phi), _sin(phi)
        ut = functools.partial(_ut_coefficient, mu=mu, phi=phi)
        # apparent mass: an added mid-chord section mass and its polar inertia
        P[2].add(aq, aq, {0: nc.M_LL})
        Q[2].add(aq, th, {0: -nc.M_L0.reshape(nm, 1)})
        Ix[2].add(rq, aq, {0: nc.m_a.reshape(1, nm)}, 1.0 / N)
        Iw[2].add(rq, th, {0: np.array([[nc.m_theta_r]])}, 1.0 / N)
        # pitch-rate lift u_T theta_dot (elastic twist, root pitch): the rate pattern
        P[1].add(aq, aq, ut(nc.X_a, 1), -1.0)
        Q[1].add(aq, th, ut(_col(nc.X_r), 1))
        # its root shear: circulatory (hub reactions and inflow), non-circulatory (hub only)
        for J, SX, SW in ((nc.J_circ, Sx, Sw), (nc.J_nc, Ix, Iw)):
            SX[1].add(rq, aq, ut(_row(J[:, :nm]), 1), half_n)
            SW[1].add(rq, th, ut(_row(J[:, nm:]), 1), half_n)
        if disk:  # the disk moment's r-weighted circulatory shear: int r^(k+1)
            Jd = np.stack([nc.J_circ[1], nc.J_circ[2], np.zeros_like(nc.J_circ[0])])
            Dx[1].add(rq, aq, ut(_row(Jd[:, :nm]), 1), half_n)
            Dw[1].add(rq, th, ut(_row(Jd[:, nm:]), 1), half_n)
        # the servoflaps: rate lift and moment (u_T eta'), acceleration (eta'')
        for f, (X1, X2, span, cw1_c, cw1_nc, cw2) in enumerate(flap_terms):
            eq = slice(N * (f + 1) + q, N * (f + 1) + q + 1)
            Q[1].add(aq, eq, ut(_col(X1), 1))
            Q[2].add(aq, eq, {0: X2.reshape(nm, 1)})
            Sw[1].add(rq, eq, ut(_row(st.sigma_a * cw1_c * span), 1), half_n)
            Iw[1].add(rq, eq, ut(_row(st.sigma_a * cw1_nc * span), 1), half_n)
            Iw[2].add(rq, eq, {0: np.array([[0.5 * st.sigma_a * cw2 * span[0]]])}, 1.0 / N)
            if disk:
                sd = st.sigma_a * cw1_c * np.array([span[1], span[2], 0.0])
                Dw[1].add(rq, eq, ut(_row(sd), 1), half_n)
        if deficiency is None:
            continue
        # the lag states: Q_q at the stations as trig polynomials of (P, .) blocks
        ones = np.ones((Pn, 1))
        musin = _tp_scale(sq, mu)
        UT = _tp_add({0: np.diag(r)}, {j: c * np.eye(Pn) for j, c in musin.items()})
        kr = nc.pitch_rate
        Qs = {  # (state or input columns, derivative order) -> trig poly of (P, width)
            ("a", 0): _tp_add(_tp_matmul(UT, {0: T}), {j: -mu * c * S for j, c in cq.items()}),
            ("a", 1): {0: -W + kr * T},
            ("l0", 0): {0: -ones},
            ("lc", 0): {j: -c * r[:, None] for j, c in cq.items()},
            ("ls", 0): {j: -c * r[:, None] for j, c in sq.items()},
            ("th", 0): _tp_matmul(UT, {0: ones}),
            ("th", 1): {0: kr * ones},
        }
        cols = {
            "a": aq,
            "l0": slice(il.start, il.start + 1),
            "lc": slice(il.start + 1, il.start + 2),
            "ls": slice(il.start + 2, il.start + 3),
        }
        wcols = {"th": th}
        for f, (fl, ft) in enumerate(zip(fprops.servoflaps, flap_terms, strict=True)):
            inside = ((r > fl.span[0]) & (r < min(fl.span[1], p.tip_loss))).astype(float)
            key = f"eta{f}"
            wcols[key] = slice(N * (f + 1) + q, N * (f + 1) + q + 1)
            Qs[(key, 0)] = _tp_matmul(UT, {0: fl.lift * inside[:, None]})
            Qs[(key, 1)] = {0: ft[3] * inside[:, None]}
        # station sums: modal force (gamma/2) sum_p w_p phi^w_m u_T v_p, root shear
        # 1/(2N) sigma a sum_p w_p u_T v_p (and r_p-weighted for the disk moments)
        lift_op = _tp_matmul({0: 0.5 * st.lock * (W * w[:, None]).T}, UT)  # (nm, P)
        shear_op = _tp_matmul({0: half_n * st.sigma_a * w[None, :]}, UT)  # (1, P)
        disk_op = _tp_matmul({0: half_n * st.sigma_a * (w * r)[None, :]}, UT)
        a_sum = 1.0 - deficiency.A0
        base = nb + 3 + q * n_lag
        for (name, d), poly in Qs.items():
            state = name in cols
            tgt = cols[name] if state else wcols[name]
            # the deficit -A_sum (gamma/2) u_T Q: on the left for the states (P), on the
            # right for the inputs (Q); in the circulatory shear and the inflow forcing
            force, shear = _tp_matmul(lift_op, poly), _tp_matmul(shear_op, poly)
            if state:
                P[d].add(aq, tgt, force, a_sum)
                Sx[d].add(rq, tgt, shear, -a_sum)
                if disk:
                    Dx[d].add(rq, tgt, _tp_matmul(disk_op, poly), -a_sum)
            else:
                Q[d].add(aq, tgt, force, -a_sum)
                Sw[d].add(rq, tgt, shear, -a_sum)
                if disk:
                    Dw[d].add(rq, tgt, _tp_matmul(disk_op, poly), -a_sum)
            # the lag rows: x' + beta r x = beta r Q
            for i, bi in enumerate(deficiency.b):
                beta = 2.0 * bi / p.chord
                rows = slice(base + i * Pn, base + (i + 1) * Pn)
                drive = _tp_matmul({0: beta * np.diag(r)}, poly)
                if state:
                    P[d].add(rows, tgt, drive, -1.0)
                else:
                    Q[d].add(rows, tgt, drive)
        for i, (Ai, bi) in enumerate(zip(deficiency.A, deficiency.b, strict=True)):
            beta = 2.0 * bi / p.chord
            rows = slice(base + i * Pn, base + (i + 1) * Pn)
            P[1].add(rows, rows, {0: np.eye(Pn)})
            P[0].add(rows, rows, {0: beta * np.diag(r)})
            # the lag states' lift + A_i (gamma/2) u_T x_i
            P[0].add(aq, rows, lift_op, -Ai)
            Sx[0].add(rq, rows, shear_op, Ai)
            if disk:
                Dx[0].add(rq, rows, disk_op, Ai)


# ---------------------------------------------------------------------------------------------
# harmonic balance (Hill's method)
# ---------------------------------------------------------------------------------------------
def _hb_operator(polys, ks: np.ndarray) -> sp.csr_matrix:
    """Sparse harmonic-space operator of sum_d polys[d](psi) x^(d): block (k, k - j) is
    polys[d][j] (i (k - j))^d, harmonics ``ks`` (consecutive), blocks ordered harmonic-major."""
    nh = ks.size
    total = None
    for d, poly in enumerate(polys):
        if poly is None:
            continue
        dk = (1j * ks) ** d
        for j, c in poly.terms.items():
            if not np.any(c) or abs(j) >= nh:
                continue
            vals = dk[max(0, -j) : nh - max(0, j)]
            shift = sp.diags(vals, -j, shape=(nh, nh), format="csr")
            term = sp.kron(shift, sp.csr_matrix(c), format="csr")
            total = term if total is None else total + term
    if total is None:
        raise ModelError("harmonic balance: every coefficient of the operator is zero")
    return total


@dataclass(frozen=True)
class HarmonicSolution:
    """Steady periodic response by harmonic balance.

    Parameters
    ----------
    ks : numpy.ndarray of int, shape (n_harmonics_total,)
        Harmonics k = -K..K.
    X : numpy.ndarray, complex, shape (n_harmonics_total, n_x, n_rhs)
        Complex coefficients of exp(i k psi) of the state, one column per right-hand side.
    Y : numpy.ndarray, complex, shape (n_harmonics_total, 3, n_rhs)
        Complex coefficients of exp(i k psi) of [C_T, C_M, C_L].
    """

    ks: np.ndarray
    X: np.ndarray
    Y: np.ndarray

    def coefficient(self, k: int) -> np.ndarray:
        """Complex coefficient of exp(i k psi) of the hub loads.

        Parameters
        ----------
        k : int
            Harmonic, one of :attr:`ks`.

        Returns
        -------
        numpy.ndarray, complex, shape (3, n_rhs)
            [C_T, C_M, C_L] coefficients (y = sum_k Y_k exp(i k psi)).
        """
        return self.Y[int(np.nonzero(self.ks == k)[0][0])]


def harmonic_balance(system: PeriodicRotor, U: np.ndarray, n_harmonics: int, *, mask=None):
    """Solve the periodic system for fixed-frame inputs given by their harmonic coefficients.

    Galerkin truncation at |k| <= K, solved by sparse LU.

    Parameters
    ----------
    system : PeriodicRotor
        The blade-by-blade periodic rotor.
    U : numpy.ndarray, complex, shape (2K+1, n_u, n_rhs)
        Coefficients of exp(i k psi), k = -K..K, of the fixed-frame inputs (rad), one column
        per right-hand side.
    n_harmonics : int
        Truncation K.
    mask : array_like of bool, shape (2K+1, n_x), optional
        Restricts unknowns *and* equations to a subset (a Galerkin sub-space).

    Returns
    -------
    HarmonicSolution
    """
    K = int(n_harmonics)
    ks = np.arange(-K, K + 1)
    nh, nx, nu = ks.size, system.n_x, system.n_u
    H = _hb_operator(system.P, ks).tocsc()
    Gin = _hb_operator(system.Q, ks) @ _hb_operator([system.Mw], ks)
    Ux = U.reshape(nh * nu, -1)
    rhs = Gin @ Ux
    if mask is None:
        X = spla.splu(H).solve(np.asarray(rhs))
    else:
        keep = np.asarray(mask, dtype=bool).reshape(-1)
        X = np.zeros((nh * nx, Ux.shape[1]), dtype=complex)
        X[keep] = spla.splu(H[keep][:, keep].tocsc()).solve(np.asarray(rhs[keep]))
    Y = (
        _hb_operator(system.O, ks) @ X
        + (_hb_operator(system.V, ks) @ _hb_operator([system.Mw], ks)) @ Ux
    )
    return HarmonicSolution(ks, X.reshape(nh, nx, -1), np.asarray(Y).reshape(nh, 3, -1))


def _real_inputs(n_u: int, h: int, K: int) -> np.ndarray:
    """Harmonic coefficients of the 2 n_u real unit inputs cos(h psi), sin(h psi) per input."""
    U = np.zeros((2 * K + 1, n_u, 2 * n_u), dtype=complex)
    for i in range(n_u):
        U[K + h, i, 2 * i] += 0.5
        U[K - h, i, 2 * i] += 0.5
        U[K + h, i, 2 * i + 1] += 0.5 / 1j
        U[K - h, i, 2 * i + 1] -= 0.5 / 1j
    return U


def _tmatrix_from_solution(sol: HarmonicSolution, h: int) -> np.ndarray:
    """Rows [y_hc, y_hs] per output from y = 2 Re(Y_h e^{i h psi})."""
    Yh = sol.coefficient(h)  # (3, 2 n_u)
    T = np.empty((6, Yh.shape[1]))
    T[0::2] = 2 * Yh.real
    T[1::2] = -2 * Yh.imag
    return T


def default_harmonic(system: PeriodicRotor, harmonic) -> int:
    """The fixed-frame harmonic h (per rev) to evaluate: ``harmonic``, or the blade count N.

    Parameters
    ----------
    system : PeriodicRotor
        The periodic rotor.
    harmonic : int or None
        A positive integer, or ``None`` for N/rev.

    Returns
    -------
    int

    Raises
    ------
    RotorInputError
        If ``harmonic`` is not a positive integer.
    """
    if harmonic is None:
        return system.n_blades
    return check_int("harmonic (per rev)", harmonic, 1, error=RotorInputError)


def periodic_tmatrix(
    rotor_or_structure,
    flight=None,
    *,
    harmonic: int | None = None,
    flaps=None,
    n_harmonics: int | None = None,
    inflow: str = "dynamic",
    tol: float = 1e-11,
    return_info: bool = False,
):
    """T-matrix (6, 6 (1 + n_flaps)) of the linear time-periodic rotor at the fixed-frame
    ``harmonic`` (default N/rev), coefficient units per degree of input.

    Rows [CT_hc, CT_hs, CM_hc, CM_hs, CL_hc, CL_hs]; columns [theta_0_hc, theta_0_hs, theta_c_hc,
    ..., eta_s_hs] (docs/conventions.md).

    Parameters
    ----------
    rotor_or_structure : str, RotorProperties, RotorStructure or PeriodicRotor
        The rotor, or a prebuilt :class:`PeriodicRotor` (``flight``, ``flaps`` and ``inflow``
        are then those it was built with).
    flight : FlightCondition or float, optional
        Flight condition or advance ratio mu (default hover).
    harmonic : int, optional
        Fixed-frame harmonic h (per rev), >= 1; default the blade count N.
    flaps : list of (float, float), optional
        Servoflap spans r/R overriding the rotor file's.
    n_harmonics : int, optional
        K, fixing the harmonic-balance truncation |k| <= K (>= harmonic + 3); by default K
        starts at harmonic + 12 and grows by 8 until two successive T-matrices agree to
        ``tol``.
    inflow : str, optional
        ``"dynamic"``, ``"quasi-static"`` or ``"off"``.
    tol : float, optional
        Relative (Frobenius) convergence tolerance of the automatic truncation.
    return_info : bool, optional
        Also return ``{'n_harmonics', 'convergence'}`` (last relative change, NaN for a
        fixed K).

    Returns
    -------
    T : numpy.ndarray, shape (6, 6 (1 + n_flaps))
        Hub-load coefficients per degree of input.
    info : dict
        Only with ``return_info=True``.

    Raises
    ------
    RotorInputError
        If an argument is invalid or the truncation does not converge.
    """
    system = (
        rotor_or_structure
        if isinstance(rotor_or_structure, PeriodicRotor)
        else periodic_rotor(rotor_or_structure, flight, flaps=flaps, inflow=inflow)
    )
    h = default_harmonic(system, harmonic)

    def solve(K):
        if K < h + 3:
            raise RotorInputError(f"n_harmonics = {K} must be at least harmonic + 3 = {h + 3}")
        sol = harmonic_balance(system, _real_inputs(system.n_u, h, K), K)
        return _tmatrix_from_solution(sol, h) * DEG

    if n_harmonics is not None:
        T, K, change = solve(int(n_harmonics)), int(n_harmonics), float("nan")
    else:
        # measured when the default was chosen: K = N + 7 already reproduces the converged T
        # to ~1e-11 at mu = 0.4 for both built-in rotors
        K = h + 12
        T = solve(K)
        for _ in range(12):
            K += 8
            T_new = solve(K)
            change = float(np.linalg.norm(T_new - T) / np.linalg.norm(T_new))
            T = T_new
            if change < tol:
                break
        else:  # pragma: no cover - the truncation converges geometrically
            raise RotorInputError(f"harmonic balance did not converge (last change {change:.2e})")
    if return_info:
        return T, {"n_harmonics": K, "convergence": change}
    return T
