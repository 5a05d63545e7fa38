"""The periodic rotor in first-order state-space form, its Floquet multipliers and blade outputs.

:mod:`hhc.models.periodic` writes the blade-by-blade linear time-periodic (LTP) rotor in the
second-order form sum_d P_d(psi) x^(d) = sum_d Q_d(psi) w^(d) and solves it by harmonic
balance.  Closed-loop simulation needs the first-order form instead (this module)::

    z' = A(psi) z + B0(psi) u + B1(psi) u' + B2(psi) u'' + B_alpha(psi) alpha
    y  = C(psi) z + D0(psi) u + D1(psi) u' + D2(psi) u'' + D_alpha(psi) alpha

State z = [a_0 .. a_{N-1}, a_0' .. a_{N-1}', lambda, g_0 .. g_{N-1}]: modal amplitudes of
every blade in its own frame (n_m each, blade q at psi_q = psi + 2 pi q / N), their psi-rates,
the fixed-frame inflow lambda_0, lambda_c, lambda_s (dynamic inflow only; quasi-static inflow
is eliminated algebraically, ``inflow = "off"`` sets it to zero) and, with ``[aerodynamics]
model = "unsteady"`` and the lift deficiency, every blade's aerodynamic lag states g_q
(:attr:`LTPRotor.n_lag` each, first order, :mod:`hhc.models.periodic`).  Inputs: the fixed-
frame blade-angle inputs u = [theta_0, theta_c, theta_s, eta_0, eta_c, eta_s, ...] [rad] as
angle, rate and acceleration (so that second-order actuators drive them exactly, as in
:mod:`hhc.core.plant`), and the airload disturbance alpha = [alpha_0, alpha_c, alpha_s] [rad],
a uniform angle-of-attack perturbation over the aerodynamic span that loads each blade like a
rigid pitch angle without its inertia and pitch damping (the same input as the LTI model's
``B_alpha``). Outputs y = [C_T, C_M, C_L] (total hub loads, thesis Eqs. 2.69-2.73).

Derivation from the second-order form, with w = Mw(psi) u the blade angles::

    w' = Mw' u + Mw u',   w'' = Mw'' u + 2 Mw' u' + Mw u''
    blade rows:   M_LL a'' = -P1_aa a' - P0_aa a - P0_al lambda + sum_d Q_d,a w^(d)   (2.20)
    inflow rows:  M_lambda lambda' = -P1_la a' - P0_la a - P0_ll lambda + Q_0,l w    (2.57)
    output:       y = O0 x + O1 x' + O2 x'' + sum_d V_d w^(d)  (a'' substituted)      (2.58)

(subscripts: a blade rows/columns, l inflow).  The quasi-static inflow solves the inflow rows
with M_lambda = 0 for lambda at every azimuth.

Floquet analysis (:func:`floquet_multipliers`): the period map Phi(2 pi, 0) of z' = A(psi) z.
The fixed-frame system has period 2 pi / N: shifting psi by 2 pi / N moves every blade to the
azimuth of the next one, A(psi + 2 pi / N) = Pi A(psi) Pi^T with the blade permutation Pi, so
Phi(2 pi, 0) = (Pi^T Phi(2 pi / N, 0))^N and only 1/N of a revolution is integrated.  The
multipliers are the eigenvalues of Phi(2 pi, 0); the exponents s = log(rho) / (2 pi) [per rev]
(real part unique, imaginary part modulo 1/rev).  In hover they are exp(2 pi s) of the LTI
eigenvalues s plus, for N > 3, the multipliers of the reactionless (differential) blade modes
that the MBC model drops.

Transition maps (:func:`transition_maps`): the maps of x' = A(psi) x + E(psi) v over the steps
of an azimuth grid to a stated tolerance, v constant over each step (columns of E may carry any
known azimuthal dependence, so a sinusoidal disturbance is integrated exactly).  Sixth-order
Magnus sub-steps advance the augmented system [[A, E], [0, 0]]; since a step's map is a smooth
periodic function of its start azimuth, it is computed at a few equispaced start azimuths only
(1/N of them with the blade symmetry) and interpolated elsewhere by its Fourier series.  A
Fourier-tail test and a Richardson estimate check both approximations (see the function).

Blade-frame outputs (:func:`blade_outputs`): the elastic twist at the tip, theta_e(1) =
sum_m phi_m^theta(1) a_q,m, and the section lift coefficient at a station r,
c_l = a (theta_q + theta_e(r) + alpha_q - u_P / u_T) + a nbar eta_q (Eqs. 2.29, 2.35-2.36,
u_T = r + mu sin psi_q, u_P = lambda_0 + r (lambda_c cos psi_q + lambda_s sin psi_q)
+ mu w'(r) cos psi_q + w'_psi(r)), of every blade against azimuth, as perturbations about trim:
the quantities of the thesis's Figures 3-11 and 3-12.  :func:`blade_response` evaluates them
for the periodic steady state under a given N/rev input, from the harmonic-balance states.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from hhc._memo import AzimuthMemo, is_sample_grid
from hhc._validation import check_int, check_real
from hhc.conventions import DEG
from hhc.errors import ModelError, RotorInputError

from .inflow import FlightCondition
from .periodic import (
    PeriodicRotor,
    default_harmonic,
    flap_properties,
    harmonic_balance,
    periodic_rotor,
)
from .statespace import RotorStructure, flight_condition, rotor_structure
from .unsteady import DEFICIENCIES

__all__ = [
    "BladeOutputs",
    "FloquetResult",
    "LTPMatrices",
    "LTPRotor",
    "SharedBlock",
    "TransitionMaps",
    "blade_outputs",
    "blade_response",
    "floquet_multipliers",
    "ltp_rotor",
    "period_map",
    "transition_maps",
]


@dataclass(frozen=True)
class LTPMatrices:
    """The first-order periodic rotor evaluated at azimuths (time psi; rates per rad).

    Outputs are [C_T, C_M, C_L] (coefficients).  The inflow [lambda_0, lambda_c, lambda_s] is
    ``L_z z + sum_d L_u[d] u^(d) + L_alpha alpha`` (the inflow states themselves for dynamic
    inflow, the algebraic solution otherwise).

    Attributes
    ----------
    psi : numpy.ndarray, shape (T,)
        Azimuths [rad].
    A : numpy.ndarray, shape (T, n_z, n_z)
        State matrix.
    B : tuple of numpy.ndarray
        (B0, B1, B2), each (T, n_z, n_u), for the input angles, rates and accelerations
        [rad, rad/rad, rad/rad^2].
    B_alpha : numpy.ndarray, shape (T, n_z, 3)
        Airload (uniform angle of attack) input [rad].
    C : numpy.ndarray, shape (T, 3, n_z)
        Output matrix.
    D : tuple of numpy.ndarray
        (D0, D1, D2), each (T, 3, n_u).
    D_alpha : numpy.ndarray, shape (T, 3, 3)
        Airload feedthrough.
    L_z : numpy.ndarray, shape (T, 3, n_z)
        Inflow from the state.
    L_u : tuple of numpy.ndarray
        Inflow from the input angles, rates and accelerations, each (T, 3, n_u).
    L_alpha : numpy.ndarray, shape (T, 3, 3)
        Inflow from the airload.
    """

    psi: np.ndarray
    A: np.ndarray
    B: tuple[np.ndarray, np.ndarray, np.ndarray]
    B_alpha: np.ndarray
    C: np.ndarray
    D: tuple[np.ndarray, np.ndarray, np.ndarray]
    D_alpha: np.ndarray
    L_z: np.ndarray
    L_u: tuple[np.ndarray, np.ndarray, np.ndarray]
    L_alpha: np.ndarray


@dataclass(frozen=True)
class LTPRotor:
    """The blade-by-blade periodic rotor in first-order form (module docstring).

    Build it with :func:`ltp_rotor`.

    Attributes
    ----------
    system : hhc.models.periodic.PeriodicRotor
        The second-order periodic rotor it is derived from.
    structure : hhc.models.RotorStructure
        The rotor (modes and integrals).
    flight : hhc.models.FlightCondition
        The flight condition.
    flaps : tuple of (float, float)
        Servoflap spans r/R.
    flap_lift : tuple of float
        Each flap's lift effectiveness n-bar.
    M_inv : numpy.ndarray, shape (N n_m, N n_m)
        Inverse blade mass matrix (block diagonal M_LL^-1).
    M_lambda_inv : numpy.ndarray, shape (3 + N n_lag, 3 + N n_lag), or None
        Inverse of the first-order states' rate coefficient (dynamic inflow only): the
        apparent inflow mass and, with aerodynamic lag states, the identity beside it.
    """

    system: PeriodicRotor
    structure: RotorStructure
    flight: FlightCondition
    flaps: tuple[tuple[float, float], ...]
    flap_lift: tuple[float, ...]
    M_inv: np.ndarray  # (N n_m, N n_m) inverse blade mass matrix (block diagonal M_LL^-1)
    M_lambda_inv: np.ndarray | None  # inverse rate coefficient of [lambda, lag], dynamic only

    # -- sizes and names -------------------------------------------------------------------
    @property
    def n_blades(self) -> int:
        return self.system.n_blades

    @property
    def n_modes(self) -> int:
        return self.system.n_modes

    @property
    def n_flaps(self) -> int:
        return self.system.n_flaps

    @property
    def mu(self) -> float:
        return self.system.mu

    @property
    def inflow_model(self) -> str:
        return self.system.inflow_model

    @property
    def has_inflow_states(self) -> bool:
        return self.M_lambda_inv is not None

    @property
    def n_lag(self) -> int:
        """Aerodynamic lag states per blade (unsteady aerodynamics; 0 otherwise)."""
        return self.system.n_lag

    @property
    def n_states(self) -> int:
        inflow = 3 if self.has_inflow_states else 0
        return 2 * self.n_blades * self.n_modes + inflow + self.n_blades * self.n_lag

    @property
    def n_inputs(self) -> int:
        return self.system.n_u

    @property
    def input_names(self) -> tuple[str, ...]:
        return self.system.input_names

    @property
    def state_names(self) -> tuple[str, ...]:
        N, nm = self.n_blades, self.n_modes
        names = [f"a{k + 1}_b{q}" for q in range(N) for k in range(nm)]
        names += [f"a{k + 1}_b{q}_dot" for q in range(N) for k in range(nm)]
        if self.has_inflow_states:
            names += ["lambda_0", "lambda_c", "lambda_s"]
        nl = self.n_lag
        if nl:  # pole-major per blade, as the LTI model's x{pole}_{station}
            n_st = nl // DEFICIENCIES[self.structure.aerodynamics.deficiency].n_states
            names += [f"x{k // n_st + 1}_{k % n_st + 1}_b{q}" for q in range(N) for k in range(nl)]
        return tuple(names)

    def blade_permutation(self) -> np.ndarray:
        """The blade symmetry of the state.

        Returns
        -------
        numpy.ndarray of int, shape (n_z,)
            ``perm`` with (Pi z)[i] = z[perm[i]] and A(psi + 2 pi / N) = Pi A(psi) Pi^T,
            B(psi + 2 pi / N) = Pi B(psi), C(psi + 2 pi / N) = C(psi) Pi^T: after a shift by
            one blade spacing, slot q holds blade q + 1; the inflow states stay.
        """
        N, nm = self.n_blades, self.n_modes
        nb = N * nm
        blade = np.arange(nb).reshape(N, nm)
        # after a shift by 2 pi / N, blade q stands where blade q + 1 stood: slot q of the
        # shifted system holds blade q + 1
        src = np.roll(blade, -1, axis=0).ravel()
        n_fixed = 3 if self.has_inflow_states else 0
        lag = 2 * nb + n_fixed + np.roll(np.arange(N * self.n_lag).reshape(N, -1), -1, axis=0)
        return np.concatenate([src, nb + src, np.arange(2 * nb, 2 * nb + n_fixed), lag.ravel()])

    # -- the matrices ------------------------------------------------------------------------
    def matrices(self, psi) -> LTPMatrices:
        """The first-order matrices at given azimuths.

        Parameters
        ----------
        psi : float or 1-D array
            Fixed-frame azimuths [rad].

        Returns
        -------
        LTPMatrices
        """
        psi = np.atleast_1d(np.asarray(psi, dtype=float))
        if psi.ndim != 1 or not np.all(np.isfinite(psi)):
            raise RotorInputError("psi must be a finite scalar or 1-D array of azimuths [rad]")
        if is_sample_grid(psi):  # kept: the discretization and the loads of its runs ask
            psi = psi.copy()
            return _SAMPLES.get(self, psi, lambda: self._matrices(psi))
        return self._matrices(psi)

    def input_columns(self, psi, cols) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Some columns of the input matrices (B0, B1, B2) of :meth:`matrices` at azimuths:
        a few inputs' forcing alone (a servoflap's), without the state matrix.

        Parameters
        ----------
        psi : 1-D array
            Fixed-frame azimuths [rad].
        cols : sequence of int
            Input columns (indices into :attr:`input_names`).

        Returns
        -------
        tuple of numpy.ndarray
            (B0, B1, B2)[..., cols], each (T, n_z, len(cols)).
        """
        psi = np.atleast_1d(np.asarray(psi, dtype=float))
        cols = np.asarray(cols, dtype=int)
        s = self.system
        T, k = psi.size, cols.size
        nb = self.n_blades * self.n_modes
        nx = s.n_x
        ia, ig = slice(0, nb), slice(nb + 3, nx)
        ng = nx - nb - 3
        Q = [s.Q[d].evaluate(psi) for d in range(3)]
        Mw = [s.Mw.evaluate(psi, d)[:, :, cols] for d in range(3)]
        F = _chain(Q, Mw)  # the forcing of these inputs' angles, rates and accelerations
        Ma = self.M_inv
        B = []
        if self.M_lambda_inv is not None:  # as _matrices: every first-order state after a'
            Ml = self.M_lambda_inv
            for d in range(3):
                b = np.zeros((T, 2 * nb + 3 + ng, k))
                b[:, nb : 2 * nb] = Ma @ F[d][:, ia]
                b[:, 2 * nb :] = Ml @ F[d][:, nb:nx]
                B.append(b)
        else:  # algebraic inflow: only the inflow columns of P0 enter the input maps
            il = slice(nb, nb + 3)
            P0l = s.P[0].evaluate(psi, cols=il)
            Pll, Pal, Pgl = P0l[:, il], P0l[:, ia], P0l[:, ig]
            for d in range(3):
                lam_u = np.linalg.solve(Pll, F[d][:, il])
                b = np.zeros((T, 2 * nb + ng, k))
                b[:, nb : 2 * nb] = Ma @ (F[d][:, ia] - Pal @ lam_u)
                if ng:
                    b[:, 2 * nb :] = F[d][:, ig] - Pgl @ lam_u
                B.append(b)
        return B[0], B[1], B[2]

    def _matrices(self, psi: np.ndarray) -> LTPMatrices:
        s = self.system
        T = psi.size
        N, nm = self.n_blades, self.n_modes
        nb = N * nm
        nu = s.n_u
        nx = s.n_x
        il = slice(nb, nb + 3)  # inflow rows/columns of the second-order form
        ig = slice(nb + 3, nx)  # the aerodynamic lag states (unsteady aerodynamics)
        ng = nx - nb - 3
        P0, P1 = s.P[0].evaluate(psi), s.P[1].evaluate(psi)
        Q = [s.Q[d].evaluate(psi) for d in range(3)]
        O = [s.O[d].evaluate(psi) for d in range(3)]
        V = [s.V[d].evaluate(psi) for d in range(3)]
        Mw = [s.Mw.evaluate(psi, d) for d in range(3)]
        _check_structure(P1, O, nb)
        # forcing in terms of u, u', u'': F0 = Q0 Mw + Q1 Mw' + Q2 Mw'', F1 = Q1 Mw + 2 Q2 Mw',
        # F2 = Q2 Mw; the same for the output feedthrough with V
        F = _chain(Q, Mw)
        G = _chain(V, Mw)
        # airload: the d = 0 part of the root-pitch columns (lift, no inertia, no damping)
        th_rows = slice(0, N)
        Fa = Q[0][:, :, th_rows] @ Mw[0][:, th_rows, 0:3]
        Ga = V[0][:, :, th_rows] @ Mw[0][:, th_rows, 0:3]

        ia = slice(0, nb)
        # blade accelerations a'' = Ka z + Ku_d u^(d) + Kal alpha (before the inflow is set)
        Ma = self.M_inv
        if self.M_lambda_inv is not None:  # dynamic inflow: inflow states (and lag states)
            il = slice(nb, nx)  # every first-order state: inflow, then lag states
            nz = 2 * nb + 3 + ng
            A = np.zeros((T, nz, nz))
            A[:, :nb, nb : 2 * nb] = np.eye(nb)
            A[:, nb : 2 * nb, :nb] = -Ma @ P0[:, ia, ia]
            A[:, nb : 2 * nb, nb : 2 * nb] = -Ma @ P1[:, ia, ia]
            A[:, nb : 2 * nb, 2 * nb :] = -Ma @ P0[:, ia, il]
            Ml = self.M_lambda_inv
            assert Ml is not None  # set whenever the inflow has states (ltp_rotor)
            A[:, 2 * nb :, :nb] = -Ml @ P0[:, il, ia]
            A[:, 2 * nb :, nb : 2 * nb] = -Ml @ P1[:, il, ia]
            A[:, 2 * nb :, 2 * nb :] = -Ml @ P0[:, il, il]
            B = []
            for d in range(3):
                b = np.zeros((T, nz, nu))
                b[:, nb : 2 * nb] = Ma @ F[d][:, ia]
                b[:, 2 * nb :] = Ml @ F[d][:, il]
                B.append(b)
            Bal = np.zeros((T, nz, 3))
            Bal[:, nb : 2 * nb] = Ma @ Fa[:, ia]
            Bal[:, 2 * nb :] = Ml @ Fa[:, il]
            # output: x = [a, lambda], x' = [a', lambda'], x'' = [a'', .]
            C = np.zeros((T, 3, nz))
            C[:, :, :nb] = O[0][:, :, ia]
            C[:, :, nb : 2 * nb] = O[1][:, :, ia]
            C[:, :, 2 * nb :] = O[0][:, :, il]
            C += O[2][:, :, ia] @ A[:, nb : 2 * nb]
            D = tuple(G[d] + O[2][:, :, ia] @ B[d][:, nb : 2 * nb] for d in range(3))
            Dal = Ga + O[2][:, :, ia] @ Bal[:, nb : 2 * nb]
            Lz = np.zeros((T, 3, nz))
            Lz[:, :, 2 * nb : 2 * nb + 3] = np.eye(3)
            Lu = tuple(np.zeros((T, 3, nu)) for _ in range(3))
            Lal = np.zeros((T, 3, 3))
        else:
            # algebraic inflow: P0_ll lambda = F_l(u) + Fa_l alpha - P0_la a - P1_la a'
            # (- P0_lg g: the lag states g, first-order, follow the blade states)
            nz = 2 * nb + ng
            Pll = P0[:, il, il]
            lam_a = -np.linalg.solve(Pll, P0[:, il, ia])
            lam_ad = -np.linalg.solve(Pll, P1[:, il, ia])
            lam_g = -np.linalg.solve(Pll, P0[:, il, ig])
            lam_u = [np.linalg.solve(Pll, F[d][:, il]) for d in range(3)]
            lam_al = np.linalg.solve(Pll, Fa[:, il])
            Pal = P0[:, ia, il]
            A = np.zeros((T, nz, nz))
            A[:, :nb, nb : 2 * nb] = np.eye(nb)
            A[:, nb : 2 * nb, :nb] = -Ma @ (P0[:, ia, ia] + Pal @ lam_a)
            A[:, nb : 2 * nb, nb : 2 * nb] = -Ma @ (P1[:, ia, ia] + Pal @ lam_ad)
            B = []
            for d in range(3):
                b = np.zeros((T, nz, nu))
                b[:, nb : 2 * nb] = Ma @ (F[d][:, ia] - Pal @ lam_u[d])
                B.append(b)
            Bal = np.zeros((T, nz, 3))
            Bal[:, nb : 2 * nb] = Ma @ (Fa[:, ia] - Pal @ lam_al)
            Ol = O[0][:, :, il]
            C = np.zeros((T, 3, nz))
            C[:, :, :nb] = O[0][:, :, ia] + Ol @ lam_a
            C[:, :, nb : 2 * nb] = O[1][:, :, ia] + Ol @ lam_ad
            if ng:
                # P1_gg = I: g' = -P0_ga a - P1_ga a' - P0_gl lambda - P0_gg g + F_g
                Pgl = P0[:, ig, il]
                A[:, nb : 2 * nb, 2 * nb :] = -Ma @ (P0[:, ia, ig] + Pal @ lam_g)
                A[:, 2 * nb :, :nb] = -(P0[:, ig, ia] + Pgl @ lam_a)
                A[:, 2 * nb :, nb : 2 * nb] = -(P1[:, ig, ia] + Pgl @ lam_ad)
                A[:, 2 * nb :, 2 * nb :] = -(P0[:, ig, ig] + Pgl @ lam_g)
                for d in range(3):
                    B[d][:, 2 * nb :] = F[d][:, ig] - Pgl @ lam_u[d]
                Bal[:, 2 * nb :] = Fa[:, ig] - Pgl @ lam_al
                C[:, :, 2 * nb :] = O[0][:, :, ig] + Ol @ lam_g
            C += O[2][:, :, ia] @ A[:, nb : 2 * nb]
            D = tuple(
                G[d] + Ol @ lam_u[d] + O[2][:, :, ia] @ B[d][:, nb : 2 * nb] for d in range(3)
            )
            Dal = Ga + Ol @ lam_al + O[2][:, :, ia] @ Bal[:, nb : 2 * nb]
            Lz = np.concatenate([lam_a, lam_ad, lam_g], axis=2)
            Lu, Lal = tuple(lam_u), lam_al
        return LTPMatrices(
            psi, A, (B[0], B[1], B[2]), Bal, C, D, Dal, Lz, (Lu[0], Lu[1], Lu[2]), Lal
        )


#: LTPRotor.matrices at the sample azimuths of a step count, per rotor (read-only)
_SAMPLES = AzimuthMemo(6)


def _chain(X: list[np.ndarray], Mw: list[np.ndarray]) -> list[np.ndarray]:
    """Coefficients of u, u', u'' in sum_d X_d w^(d) with w = Mw u (Leibniz rule)."""
    return [
        X[0] @ Mw[0] + X[1] @ Mw[1] + X[2] @ Mw[2],
        X[1] @ Mw[0] + 2.0 * X[2] @ Mw[1],
        X[2] @ Mw[0],
    ]


def _check_structure(P1: np.ndarray, O: list[np.ndarray], nb: int) -> None:
    """The first-order form assumes what Eqs. 2.20, 2.57 and 2.59-2.68 give: no inflow rate in
    the blade rows and no inflow rate or acceleration in the hub loads."""
    scale = max(np.abs(P1).max(), 1.0)
    if np.abs(P1[:, :nb, nb:]).max() > 1e-14 * scale:
        raise ModelError("blade equations depend on the inflow rate; first-order form invalid")
    if np.abs(O[1][:, :, nb:]).max() > 0 or np.abs(O[2][:, :, nb:]).max() > 0:
        raise ModelError("hub loads depend on inflow derivatives; first-order form invalid")


def ltp_rotor(
    rotor, flight=None, *, flaps=None, inflow: str = "dynamic", system: PeriodicRotor | None = None
) -> LTPRotor:
    """The first-order periodic rotor.

    Parameters
    ----------
    rotor : str, RotorProperties or RotorStructure
        Rotor (a name of a built-in rotor, its properties, or a precomputed structure, which
        holds the blade modes and is best reused across flight conditions).
    flight : FlightCondition or float, optional
        Flight condition or advance ratio mu (default hover).
    flaps : list of (inner, outer) r/R spans, optional
        Servoflap spans overriding the rotor file's, as in :func:`~hhc.models.build_model`.
    inflow : {"dynamic", "quasi-static", "off"}
        Inflow model (Pitt-Peters dynamic inflow, its quasi-static limit, or none).
    system : PeriodicRotor, optional
        A prebuilt second-order system of the same rotor, flight, flaps and inflow.

    Returns
    -------
    LTPRotor
    """
    st = rotor_structure(rotor)
    fl = flight_condition(flight)
    sysm = periodic_rotor(st, fl, flaps=flaps, inflow=inflow) if system is None else system
    props = st.props
    if flaps is None:
        fdefs = [(f.span, f.lift) for f in props.servoflaps]
    else:
        fp = flap_properties(props, flaps)
        fdefs = [(f.span, f.lift) for f in fp.servoflaps]
    nb = sysm.n_blades * sysm.n_modes
    M = sysm.P[2].terms[0][:nb, :nb].real
    M_inv = np.linalg.inv(M)
    M_lambda_inv = None
    if sysm.inflow_model == "dynamic":
        M_lambda_inv = np.linalg.inv(sysm.P[1].terms[0][nb:, nb:].real)
    return LTPRotor(
        system=sysm,
        structure=st,
        flight=fl,
        flaps=tuple((float(s[0]), float(s[1])) for s, _ in fdefs),
        flap_lift=tuple(float(lift) for _, lift in fdefs),
        M_inv=M_inv,
        M_lambda_inv=M_lambda_inv,
    )


# ---------------------------------------------------------------------------------------------
# transition maps of x' = A(psi) x + E(psi) v over the steps of an azimuth grid
# ---------------------------------------------------------------------------------------------
_GAUSS3 = 0.5 + np.array([-1.0, 0.0, 1.0]) * math.sqrt(15.0) / 10.0
_THETA = 0.16  # first sub-step guess: |lambda|_max h_sub <= _THETA (sixth-order Magnus)
_RICHARDSON = 2.0**7 - 2.0  # one 6th-order step of 2 h vs two of h: difference = 126 err(h)


@dataclass(frozen=True)
class TransitionMaps:
    """Exact-to-``tol`` step maps of x' = A(psi) x + E(psi) v, v constant over each step.

    x(psi_{j+1}) = Phi[j] x(psi_j) + Gamma[j] v_j with psi_j = 2 pi j / K.

    Attributes
    ----------
    Phi : numpy.ndarray, shape (K, n, n)
        State transition of each step.
    Gamma : numpy.ndarray, shape (K, n, q)
        Held-input map of each step.
    substeps : int
        Sixth-order Magnus sub-steps per step.
    n_samples : int
        Start azimuths at which the sub-step map was computed (its Fourier series in the start
        azimuth interpolates the rest).
    error_estimate : float
        Richardson estimate of the largest relative per-step error.
    fourier_tail : float
        Relative size of the highest harmonics kept of the sub-step and step maps (both must
        be below the requested tolerance).
    shared_steps : tuple of (str, tuple), optional
        With a :class:`SharedBlock`: ``("seed", key)`` if these maps seeded its kept step block
        ``key``, ``("hit", key)`` if they took it (their shared block is the seeding system's
        to round-off); None otherwise.
    """

    Phi: np.ndarray
    Gamma: np.ndarray
    substeps: int
    n_samples: int
    error_estimate: float
    fourier_tail: float
    shared_steps: tuple[str, tuple] | None = None


class SharedBlock:
    """The leading block of x' = A(psi) x + E(psi) v that several systems share, so that its
    part of every sub-step map is computed once (a sweep's periodic plants over flap spans).

    The states ``states`` (S) and the input columns ``inputs`` (indices into v) must span an
    upper block: A[F, S] = 0 and E[F, inputs] = 0 for the other states F, and A[S, S] and
    E[S, inputs] must be the same in every system that uses the block (for a rotor with
    actuators: the rotor, the swashplate servo and the airload, which do not depend on the
    servoflap; the flap actuators' states and commands are the rest).  The sub-step maps of
    the shared columns are then those of the S-system alone (computed at the first use and
    kept, per sub-step and sample count), and only the remaining columns are integrated per
    system (:func:`transition_maps` with ``shared=``): the same sixth-order Magnus step, the
    exponential's remaining columns from its block-triangular structure.  The same holds
    for the step maps composed from the sub-step maps: their S-S block and its Fourier
    series over the steps are the S-system's too, kept from the seeding system per step
    count, sample count and sub-step count, and a system that matches composes and expands
    only its remaining columns (:attr:`step_hits` counts them).  A system whose block the
    caller knows to be computed from the seeding system's coefficients passes
    ``rest_generator`` to :func:`transition_maps`: its generator is then evaluated in the
    remaining columns only (:attr:`rest_hits`), and its first sub-step count comes from the
    block's kept spectral radius and its other states' (the eigenvalues of a block triangular
    matrix); :func:`hhc.core.discrete.discretize` also keeps the block's columns of the lifted
    maps (:attr:`lifted_hits`).  A system whose
    shared block differs from the seeding one's (relative 1e-13) is integrated in full, and so
    is a system that takes a sub-step the seeding system did not (after :attr:`seeding` is
    cleared), so a system's maps depend only on its own and the seeding system's.

    Parameters
    ----------
    states, inputs : sequence of int
        S (state indices) and the shared input columns (indices into v).
    """

    #: relative difference of a system's shared block that falls back to the full integration
    MATCH_RTOL = 1e-13

    def __init__(self, states, inputs) -> None:
        self.states = np.asarray(states, dtype=int)
        self.inputs = np.asarray(inputs, dtype=int)
        self._memo: dict = {}
        self._columns: dict = {}
        #: while True, a system that reaches a sub-step not yet kept is integrated in full and
        #: seeds it; afterwards such a system is integrated in full and seeds nothing (so the
        #: kept block is the seeding system's whatever the order of the others)
        self.seeding = True
        self.hits = 0
        self.misses = 0
        #: systems whose step maps took the kept block's composition and series
        self.step_hits = 0
        #: sub-step sample sets whose block columns were the kept ones, the system's
        #: generator evaluated in its other columns only (``rest_generator``)
        self.rest_hits = 0
        #: plants whose lifted maps took the kept block's columns
        #: (:func:`hhc.core.discrete.discretize`)
        self.lifted_hits = 0

    def columns(self, n: int, nq: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The shared generator columns, the other columns and the other states.

        Parameters
        ----------
        n : int
            States of the system.
        nq : int
            Generator columns, n + q.

        Returns
        -------
        shared, rest, other_states : numpy.ndarray of int
        """
        got = self._columns.get((n, nq))
        if got is None:  # kept: asked for by every sub-step, composition and series
            cS = np.concatenate([self.states, n + self.inputs])
            rest = np.setdiff1d(np.arange(nq), cS)
            got = (cS, rest, np.setdiff1d(np.arange(n), self.states))
            for a in got:
                a.flags.writeable = False
            self._columns[(n, nq)] = got
        return got

    def _shared(self, key, GS: np.ndarray, hs: float, full: np.ndarray | None):
        """The S-system's Magnus terms and the shared columns of the sub-step maps for
        sub-step hs at the nodes of ``key``: kept from the first system, whose own full maps
        ``full`` give the shared columns (so the first system's maps are exactly its unshared
        ones); None if ``GS`` is not the block kept, or nothing is kept and ``full`` is None."""
        memo = self._memo.get(key)
        if memo is None:
            nS = self.states.size
            A1, A2, A3 = (hs * GS[:, i] for i in range(3))
            a1 = A2
            a2 = (math.sqrt(15.0) / 3.0) * (A3 - A1)
            a3 = (10.0 / 3.0) * (A3 - 2.0 * A2 + A1)
            C1 = _commutator(a1, a2, nS)
            C2 = -_commutator(a1, 2.0 * a3 + C1, nS) / 60.0
            Om = a1 + a3 / 12.0 + _commutator(-20.0 * a1 - a3 + C1, a2 + C2, nS) / 240.0
            fS = _augmented_expm(Om, nS) if full is None else full
            memo = (GS, C1[..., :nS], C2[..., :nS], Om[..., :nS], fS)
            self._memo[key] = memo
            self.misses += 1
            return memo
        scale = max(float(np.abs(memo[0]).max()), 1e-300)
        if memo[0].shape != GS.shape or np.abs(memo[0] - GS).max() > self.MATCH_RTOL * scale:
            return None
        self.hits += 1
        return memo

    def _keep_steps(self, key, coef_f, fSS, coef_F, h, K, n, perm, Nsym) -> None:
        """Keep the seeding system's shared block of the step maps for ``key`` (steps per
        revolution, samples, sub-steps): the S-S block of the sub-step maps at the
        intermediate sub-step starts, the norms of the shared block's Fourier coefficients
        (for the tail of a system's whole set) and the shared block's series at the K steps
        (:func:`_split_steps`); nothing if the permutation moves a remaining column."""
        nq = coef_F.shape[-1]
        cS, cF, sF = self.columns(n, nq)
        if perm is not None and Nsym > 1 and not np.array_equal(np.asarray(perm)[sF], sF):
            return
        blockS = coef_F[:, self.states[:, None], cS[None, :]]
        P = (coef_F.shape[0] - 1) // 2
        top = max(1, P // 4)
        self._memo[key] = {
            "nq": nq,
            "fSS": fSS,
            "tail_top": float(np.linalg.norm(blockS[-2 * top :])),
            "tail_mean": float(np.linalg.norm(blockS[0])),
            "series": _series(blockS, h * np.arange(K), P, blockS.shape[1:]),
        }

    def squarings(self, key, X: np.ndarray, sq: int) -> list[np.ndarray]:
        """expm(X / 2^k) for k = sq .. 1 (the left factors of the squarings of
        :func:`_split_magnus6_maps`), from a Taylor series at 2^-sq and squaring; kept.

        Parameters
        ----------
        key : tuple
            The sub-step's key (sample count, sub-step, node set).
        X : numpy.ndarray, shape (S, nS, nS)
            The S-system's Magnus exponents (balanced).
        sq : int
            Number of squarings.

        Returns
        -------
        list of numpy.ndarray
        """
        lk = (key, "levels", sq, hash(X.tobytes()))
        got = self._memo.get(lk)
        if got is None:
            c = 0.5**sq
            J, term = 1, 0.5
            while term > 1e-18:
                J += 1
                term *= 0.5 / J
            nS = X.shape[-1]
            I = np.eye(nS)
            E = np.broadcast_to(I, X.shape).copy()
            for j in range(J, 0, -1):
                E = I + (X * c) @ E / j
            got = []
            for _ in range(sq):
                got.append(E)
                E = E @ E
            self._memo[lk] = got
        return got


def _as_index(idx: np.ndarray):
    """A slice for a contiguous ascending index array (a view instead of a copy)."""
    if idx.size and np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
        return slice(int(idx[0]), int(idx[0]) + idx.size)
    return idx


def _split_memo(G, hs, n, shared, key, rows, cS):
    """The kept block of ``key`` for the generator ``G`` (compared with the kept one); for the
    seeding system its own full maps (seeding the block); None if nothing matches."""
    GS = G[:, :, rows][..., cS]
    if key not in shared._memo:
        if not shared.seeding:
            return None  # a sub-step the seeding system did not take: integrate in full
        # the seeding system: its own full maps, and the shared block kept from them
        full = _magnus6_maps(G, hs, n)
        shared._shared(key, GS, hs, full[:, rows][:, :, cS])
        return full
    return shared._shared(key, GS, hs, None)


def _split_magnus6_maps(
    G: np.ndarray, hs: float, n: int, shared: SharedBlock, key, trusted: bool = False
):
    """:func:`_magnus6_maps` of the generator top rows ``G`` (S, 3, n, n + q) with the shared
    block's columns from ``shared`` and the rest integrated here; None if the block does not
    match or the remaining columns' exponential would need scaling (then integrate in full).

    The Magnus terms are linear combinations and commutators [X, Y] = X_A Y - Y_A X, so a
    column block of Omega needs only the state part of the terms and that block; with the
    states ordered [S, F], Omega = [[X, Y], [0, Z]] (X the S-system's, Y and Z the remaining
    columns' rows S and F) and expm(Omega) = [[e^X, W], [0, e^Z]], whose remaining columns
    [W; e^Z] follow from the Taylor series in Horner form,
    R <- I + Omega R / j (j = J .. 1): W <- (X W + Y R_Z) / j, R_Z <- I + Z R_Z / j, with J
    terms for a relative truncation error below 1e-18 (|X|_1, |Z|_1 <= 1)."""
    S, _, _, nq = G.shape
    sS = shared.states
    cS, cF, sF = shared.columns(n, nq)
    rows = _as_index(sS)
    if trusted:  # G's block columns are the kept ones (_substep_series): nothing to compare
        shared.hits += 1
        memo = shared._memo[key]
    else:
        memo = _split_memo(G, hs, n, shared, key, rows, cS)
        if memo is None or isinstance(memo, np.ndarray):
            return memo  # no kept block (integrate in full), or the seeding system's maps
    _, C1S, C2S, XS, fS = memo
    nS, nF, nsF = sS.size, cF.size, sF.size
    A1, A2, A3 = (hs * G[:, i] for i in range(3))
    a1 = A2
    a2 = (math.sqrt(15.0) / 3.0) * (A3 - A1)
    a3 = (10.0 / 3.0) * (A3 - 2.0 * A2 + A1)

    def state_part(shared_cols, rest_cols):
        out = np.zeros((S, n, n))
        if isinstance(rows, slice):
            out[:, rows, rows] = shared_cols
        else:
            out[:, sS[:, None], sS[None, :]] = shared_cols
        out[:, :, sF] = rest_cols[:, :, :nsF]  # cF lists the F states first
        return out

    def comm(XA, XF, YA, YF):
        return XA @ YF - YA @ XF

    a1A, a2A, a3A = a1[..., :n], a2[..., :n], a3[..., :n]
    a1F, a2F, a3F = a1[..., cF], a2[..., cF], a3[..., cF]
    C1F = comm(a1A, a1F, a2A, a2F)
    C1A = state_part(C1S, C1F)
    C2F = -comm(a1A, a1F, 2.0 * a3A + C1A, 2.0 * a3F + C1F) / 60.0
    C2A = state_part(C2S, C2F)
    XfA, XfF = -20.0 * a1A - a3A + C1A, -20.0 * a1F - a3F + C1F
    YfA, YfF = a2A + C2A, a2F + C2F
    OmF = a1F + a3F / 12.0 + comm(XfA, XfF, YfA, YfF) / 240.0  # (S, n, nF)
    Y = OmF[:, sS]
    Z = np.zeros((S, nF, nF))
    Z[:, :nsF] = OmF[:, sF]
    # Omega = [[X, Y], [0, Z]]: balanced by a diagonal similarity of powers of 2 (exact), its
    # remaining columns e^Omega [0; I] by the Taylor series in Horner form; scaling and
    # squaring (with the S-system's exponentials at the squaring levels, kept) only if the
    # balanced norm exceeds 1/2
    N = nS + nF
    Om = np.zeros((S, N, N))
    Om[:, :nS, :nS] = XS
    Om[:, :nS, nS:] = Y
    Om[:, nS:, nS:] = Z
    _, (d, _) = scipy.linalg.matrix_balance(np.abs(Om).sum(axis=0), permute=False, separate=True)
    Omb = Om * (d[None, :] / d[:, None])[None]
    theta = float(np.abs(Omb).sum(axis=1).max())
    sq = max(0, math.ceil(math.log2(max(theta, 1e-300) / 0.5)))
    if sq > 20:
        return None
    c = 0.5**sq
    J, term = 1, theta * c
    while term > 1e-18:
        J += 1
        term *= theta * c / J
    Omb *= c
    V = np.zeros((S, N, nF))
    V[:, nS:] = np.eye(nF)
    for j in range(J, 0, -1):
        V = Omb @ V / j
        V[:, nS:] += np.eye(nF)
    if sq:
        dS = d[:nS]
        W, RZ = V[:, :nS], V[:, nS:]
        for E in shared.squarings(key, XS * (dS[None, :] / dS[:, None])[None], sq):
            W = E @ W + W @ RZ  # [[E, W], [0, R]]^2 = [[E^2, E W + W R], [0, R^2]]
            RZ = RZ @ RZ
        V = np.concatenate([W, RZ], axis=1)
    V *= (d[:, None] / d[None, nS:])[None]
    W, RZ = V[:, :nS], V[:, nS:]
    f = np.zeros((S, n, nq))
    rF = _as_index(sF)
    if isinstance(rows, slice) and isinstance(rF, slice):  # views, not scattered copies
        f[:, rows, cS] = fS
        f[:, rows, cF] = W
        f[:, rF, cF] = RZ[:, :nsF]
    else:
        f[:, sS[:, None], cS[None, :]] = fS
        f[:, sS[:, None], cF[None, :]] = W
        f[:, sF[:, None], cF[None, :]] = RZ[:, :nsF]
    return f


def _commutator(X: np.ndarray, Y: np.ndarray, n: int) -> np.ndarray:
    """Top block rows of [X, Y] for augmented generators [[X_A, X_E], [0, 0]] given by their
    top rows (..., n, n + q): [X, Y]_top = X_A Y_top - Y_A X_top."""
    return X[..., :n] @ Y - Y[..., :n] @ X


def _magnus6_maps(M: np.ndarray, hs: float, n: int) -> np.ndarray:
    """Sub-step maps (S, n, n + q) (top rows of the augmented exponential) from the generator
    top rows ``M`` (S, 3, n, n + q) at the three Gauss-Legendre nodes of each sub-step.

    Sixth-order Magnus integrator with three Gauss-Legendre nodes (Blanes, Casas and Ros,
    BIT 40, 2000; Blanes, Casas, Oteo and Ros, Phys. Rep. 470, 2009): with A_i = hs M(t0 + c_i hs),
    a1 = A_2, a2 = sqrt(15)/3 (A_3 - A_1), a3 = 10/3 (A_3 - 2 A_2 + A_1), C1 = [a1, a2],
    C2 = -[a1, 2 a3 + C1] / 60, Omega = a1 + a3/12 + [-20 a1 - a3 + C1, a2 + C2] / 240."""
    A1, A2, A3 = (hs * M[:, i] for i in range(3))
    a1 = A2
    a2 = (math.sqrt(15.0) / 3.0) * (A3 - A1)
    a3 = (10.0 / 3.0) * (A3 - 2.0 * A2 + A1)
    C1 = _commutator(a1, a2, n)
    C2 = -_commutator(a1, 2.0 * a3 + C1, n) / 60.0
    Om = a1 + a3 / 12.0 + _commutator(-20.0 * a1 - a3 + C1, a2 + C2, n) / 240.0
    return _augmented_expm(Om, n)


def _augmented_expm(Om: np.ndarray, n: int) -> np.ndarray:
    """Top rows of expm([[Om_A, Om_E], [0, 0]]) for a batch (S, n, n + q).  The input columns
    are scaled to the 1-norm of Om_A first (a similarity transform, undone afterwards), which
    keeps large input gains from forcing needless squarings."""
    S, _, nq = Om.shape
    q = nq - n
    na = np.abs(Om[:, :, :n]).sum(axis=1).max(axis=1)  # (S,) 1-norm of Om_A
    ne = np.abs(Om[:, :, n:]).sum(axis=1)  # (S, q) column 1-norms of Om_E
    d = np.maximum(ne / np.maximum(na, 1e-300)[:, None], 1.0)
    full = np.zeros((S, nq, nq))
    full[:, :n, :n] = Om[:, :, :n]
    full[:, :n, n:] = Om[:, :, n:] / d[:, None, :]
    E = scipy.linalg.expm(full)[:, :n]
    if q:
        E[:, :, n:] *= d[:, None, :]
    return E


def _permute_map(F: np.ndarray, perm: np.ndarray, k: int, n: int) -> np.ndarray:
    """Pi^k F Pi^-k on the state columns and Pi^k on the rows of maps F (..., n, n + q), with
    (Pi z)[i] = z[perm[i]] (the input columns are only permuted by row)."""
    idx = np.arange(n)
    for _ in range(k):
        idx = idx[perm]
    cols = np.concatenate([idx, np.arange(n, F.shape[-1])])
    return F[..., idx, :][..., cols]


def _fourier_coefficients(samples: np.ndarray) -> np.ndarray:
    """Real trig coefficients [c_0, a_1, b_1, ..., a_P, b_P] (2P + 1, ...) of equispaced
    samples (M, ...) over one period, f(t) = c_0 + sum_p a_p cos(p t) + b_p sin(p t), with
    P = (M - 1) // 2 (an even M's Nyquist term is dropped): the DFT as one matrix product."""
    M = samples.shape[0]
    P = (M - 1) // 2
    W = _trig_basis(2.0 * math.pi * np.arange(M) / M, P).T * (2.0 / M)
    W[0] *= 0.5
    return (W @ samples.reshape(M, -1)).reshape(2 * P + 1, *samples.shape[1:])


def _trig_basis(t: np.ndarray, P: int) -> np.ndarray:
    """(T, 2P + 1) basis [1, cos t, sin t, ..., cos Pt, sin Pt]."""
    p = np.arange(1, P + 1)
    out = np.empty((t.size, 2 * P + 1))
    out[:, 0] = 1.0
    out[:, 1::2] = np.cos(np.outer(t, p))
    out[:, 2::2] = np.sin(np.outer(t, p))
    return out


def transition_maps(
    generator,
    n_states: int,
    steps_per_rev: int,
    *,
    permutation: np.ndarray | None = None,
    symmetry: int = 1,
    tol: float = 1e-10,
    substeps: int | None = None,
    n_samples: int | None = None,
    spectral_radius: float | None = None,
    shared: SharedBlock | None = None,
    rest_generator=None,
) -> TransitionMaps:
    """Step maps of the periodic system x' = A(psi) x + E(psi) v over K = ``steps_per_rev``
    steps of h = 2 pi / K per revolution, v held constant over each step.

    Parameters
    ----------
    generator : callable
        ``generator(psi)`` with ``psi`` (T,) [rad] returns (T, n, n + q): [A(psi) | E(psi)],
        2 pi-periodic and smooth in psi.  The columns of E may carry any known azimuthal
        dependence (e.g. ``B(psi) cos(N psi)`` for a sinusoidal disturbance of unit
        amplitude), so sinusoids are integrated exactly, not held.
    n_states : int
        n.
    steps_per_rev : int
        K >= 1.
    permutation, symmetry : optional
        A state permutation Pi (index array, (Pi z)[i] = z[perm[i]]) and the order N with
        A(psi + 2 pi / N) = Pi A(psi) Pi^T, E(psi + 2 pi / N) = Pi E(psi) (the blade
        symmetry of a rotor): only 1/N of the samples below is then integrated.
    tol : float
        Relative accuracy of every step map (Frobenius, [Phi_j] and [Gamma_j] separately).
    substeps, n_samples : int, optional
        Override the sub-step count per step and the number of Fourier samples (the
        accuracy checks then only report, they do not refine).
    spectral_radius : float, optional
        max |eig A| [per rev] if known (sets the default sub-step).
    shared : SharedBlock, optional
        A leading block this system shares with others: its part of the sub-step maps is
        computed once and kept in ``shared`` (the results equal the full integration's to
        round-off, the accuracy checks and refinements are the same).
    rest_generator : callable, optional
        With ``shared``, for a system whose shared block the caller knows to be the seeding
        system's (the same coefficients): ``rest_generator(psi)`` returns the generator's
        other columns alone (``shared.columns``' rest, (T, n, n_rest)), and a sub-step the
        block keeps evaluates only these, the block's columns being the kept ones.

    Returns
    -------
    TransitionMaps

    Notes
    -----
    Each step is split into ``substeps`` sub-steps of h_s (first guess h_s |lambda|_max =
    0.16), each advanced by a sixth-order Magnus integrator (one exponential of the augmented
    generator [[A, E], [0, 0]], which holds the sub-step's transition and input maps).  The
    sub-step map f(t) = Phi(t + h_s, t) and the step map F(t) = Phi(t + h, t) are smooth
    2 pi-periodic functions of their start azimuth t whose Fourier series converge
    geometrically (A and E have harmonics of a few per rev, and every further harmonic costs
    a factor of order |dA| h), so both are needed only at ``n_samples`` equispaced start
    azimuths: f is integrated there and interpolated at the intermediate sub-step starts, F
    is the product of its sub-step maps there, and the K step maps follow from the Fourier
    series of F.  Both approximations are checked: the highest harmonics kept must be below
    ``tol`` relative to the mean (else the samples are doubled), and a Richardson estimate
    (one Magnus step of 2 h_s against two of h_s at every sample) must put the per-step error
    below ``tol`` (else the sub-steps are doubled).
    """
    K = check_int("steps_per_rev", steps_per_rev, 1, error=RotorInputError)
    check_real("tol", tol, lo=0.0, hi=1.0, lo_open=True, hi_open=True, error=RotorInputError)
    n = int(n_states)
    Nsym = int(symmetry) if permutation is not None else 1
    h = 2.0 * math.pi / K
    if substeps is not None:
        m = substeps
    elif spectral_radius is not None:
        m = max(1, math.ceil(h * spectral_radius / _THETA))
    else:
        m = _first_substeps(generator, n, h, shared, rest_generator)
    M = Nsym * math.ceil((n_samples if n_samples is not None else 27) / Nsym)
    split = None
    for _ in range(10):
        coef_f, f, tail_f, est, role = _substep_series(
            generator, n, h / m, M, permutation, Nsym, shared, rest_generator
        )
        est *= m
        if tail_f > 0.1 * tol and n_samples is None:
            M *= 2
            continue
        if est > tol and substeps is None:
            # sixth order: the per-step error falls like m^-6
            m = max(m + 1, math.ceil(m * (est / (0.5 * tol)) ** (1.0 / 6.0)))
            continue
        # the step map F at the sample start azimuths, from the sub-step series
        hs = h / m
        t0 = 2.0 * math.pi * np.arange(M // Nsym) / M
        P = (coef_f.shape[0] - 1) // 2
        ckey = ("steps", K, M, m, Nsym)
        split = None
        if role == "hit" and shared is not None:
            split = shared._memo.get(ckey)
        if split is not None:
            # the shared block of F and of its series are the seeding system's: compose and
            # expand only the remaining columns
            coef_F, tail_F = _split_steps(
                coef_f, f, t0, hs, m, P, n, shared, split, permutation, Nsym
            )
        else:
            F = f
            seed = shared if role == "seed" else None
            fSS = []
            for i in range(1, m):
                fi = _series(coef_f, t0 + i * hs, P, f.shape[1:])
                F = _compose(fi, F, n)
                if seed is not None:
                    fSS.append(_block(fi, seed.states))
            coef_F, tail_F = _symmetric_fourier(F, permutation, Nsym, n)
            if seed is not None:
                seed._keep_steps(ckey, coef_f, fSS, coef_F, h, K, n, permutation, Nsym)
        if tail_F > 0.1 * tol and n_samples is None:
            M *= 2
            continue
        break
    else:
        raise ModelError(
            f"transition maps did not reach tol = {tol:g} (error estimate {est:.2e}, Fourier "
            f"tail {max(tail_f, tail_F):.2e} with {m} sub-steps and {M} samples); raise tol"
        )
    steps = None
    if split is not None:
        assert shared is not None
        F = _split_series(coef_F, h, K, n, shared, split)
        shared.step_hits += 1
        steps = ("hit", ckey)
    else:
        P = (coef_F.shape[0] - 1) // 2
        F = _series(coef_F, h * np.arange(K), P, coef_F.shape[1:])
        if role == "seed" and shared is not None and ckey in shared._memo:
            steps = ("seed", ckey)
    tail = float(max(tail_f, tail_F))
    return TransitionMaps(F[:, :, :n], F[:, :, n:], m, M, float(est), tail, steps)


def _block(f, states):
    """The S-S block f[:, S, S] of maps (T, n, n + q)."""
    return f[:, states[:, None], states[None, :]]


def _split_steps(coef_f, f, t0, hs, m, P, n, shared, split, perm, Nsym):
    """The step maps' Fourier coefficients of the remaining columns cF (the shared block's are
    ``split``'s) and the relative tail of the whole coefficient set, from the sub-step series.

    With the states ordered [S, F] the maps are block upper triangular, so a composition
    F_i = f_i F_{i-1} keeps F[S, cS] (the S-system's, kept) and gives the remaining columns
    F_i[:, cF] = f_i[:, states] F_{i-1}[:, cF] + f_i[:, cF inputs]: with f_i[S, S] kept,
    only the series of f_i[:, cF] is evaluated here."""
    sS = shared.states
    _, cF, sF = shared.columns(n, coef_f.shape[-1])
    nsF = sF.size
    fSS = split["fSS"]
    cols = coef_f[..., cF]  # (2P + 1, n, ncF)
    Fc = f[..., cF]  # (Mc, n, ncF)
    for i in range(1, m):
        fi = _series(cols, t0 + i * hs, P, cols.shape[1:])  # f_i[:, cF]
        top = fSS[i - 1] @ Fc[:, sS] + fi[:, sS, :nsF] @ Fc[:, sF]
        low = fi[:, sF, :nsF] @ Fc[:, sF]
        if cF.size > nsF:  # the remaining inputs' own columns
            top[:, :, nsF:] += fi[:, sS, nsF:]
            low[:, :, nsF:] += fi[:, sF, nsF:]
        Fc = np.empty_like(Fc)
        Fc[:, sS], Fc[:, sF] = top, low
    coef = _fourier_coefficients(_extend_rows(Fc, perm, Nsym, n))
    top_n = max(1, ((coef.shape[0] - 1) // 2) // 4)
    num = math.hypot(split["tail_top"], float(np.linalg.norm(coef[-2 * top_n :])))
    den = math.hypot(split["tail_mean"], float(np.linalg.norm(coef[0])))
    return coef, num / den


def _split_series(coef_c, h, K, n, shared, split):
    """The K step maps (K, n, n + q): the shared block's kept series and the remaining
    columns' series from their coefficients ``coef_c`` (the rest is exactly zero)."""
    nq = split["nq"]
    cS, cF, _ = shared.columns(n, nq)
    sS = shared.states
    P = (coef_c.shape[0] - 1) // 2
    F = np.zeros((K, n, nq))
    F[:, sS[:, None], cS[None, :]] = split["series"]
    F[:, :, cF] = _series(coef_c, h * np.arange(K), P, coef_c.shape[1:])
    return F


def _extend_rows(f, perm, Nsym, n):
    """The samples of the first 1/Nsym of the period extended by the blade symmetry for
    maps whose columns the permutation leaves in place (the remaining columns: actuator
    states and inputs), so only their rows are permuted (:func:`_symmetric_fourier`)."""
    if Nsym <= 1:
        return f
    out = [f]
    idx = np.arange(n)
    for _ in range(1, Nsym):
        idx = idx[perm]
        out.append(f[..., idx, :])
    return np.concatenate(out, axis=0)


def _mean_spectral_radius(generator, n: int) -> float:
    """max |eig| of the azimuthal mean of A (16 samples; A has harmonics of a few per rev)."""
    psi = 2.0 * math.pi * np.arange(16) / 16
    return float(np.abs(np.linalg.eigvals(generator(psi)[:, :, :n].mean(0))).max())


def _first_substeps(generator, n: int, h: float, shared, rest_generator) -> int:
    """The first sub-step count per step, h max|eig(mean A)| / 0.16 rounded up.

    The mean of A is block upper triangular with a shared block, so its eigenvalues are the
    block's and the other states': the seeding system keeps the block's radius, and a system
    with ``rest_generator`` takes it and adds its other states' (a 6 x 6 eigenproblem instead
    of the whole one), unless the count is within 1e-9 of a rounding step (then the whole
    mean decides, as without the block)."""
    key = ("radius", n)
    if shared is None or (rest_generator is None and not shared.seeding):
        return max(1, math.ceil(h * _mean_spectral_radius(generator, n) / _THETA))
    psi = 2.0 * math.pi * np.arange(16) / 16
    sF = shared.columns(n, n)[2]
    if rest_generator is not None and key in shared._memo:
        A_F = rest_generator(psi)[:, sF, : sF.size].mean(0)
        rho_F = np.abs(np.linalg.eigvals(A_F)).max(initial=0.0)
        x = h * max(shared._memo[key], float(rho_F)) / _THETA
        if math.ceil(x * (1.0 - 1e-9)) == math.ceil(x * (1.0 + 1e-9)):
            return max(1, math.ceil(x))
        return max(1, math.ceil(h * _mean_spectral_radius(generator, n) / _THETA))
    A = generator(psi)[:, :, :n].mean(0)
    rho = float(np.abs(np.linalg.eigvals(A)).max())
    if key not in shared._memo:  # the seeding system: the block's own radius, kept
        S = shared.states
        shared._memo[key] = float(np.abs(np.linalg.eigvals(A[np.ix_(S, S)])).max())
    return max(1, math.ceil(h * rho / _THETA))


def _series(coef: np.ndarray, t: np.ndarray, P: int, shape) -> np.ndarray:
    """Fourier series with coefficients ``coef`` (2P + 1, *shape) at the azimuths t."""
    return (_trig_basis(t, P) @ coef.reshape(2 * P + 1, -1)).reshape(t.size, *shape)


def _symmetric_fourier(f, perm, Nsym, n):
    """Fourier coefficients from the samples of the first 1/Nsym of the period, extended by
    the blade symmetry (sample i + k Mc is Pi^k f_i Pi^-k), and the relative size of the top
    quarter of the harmonics."""
    if Nsym > 1:
        f = np.concatenate([f] + [_permute_map(f, perm, k, n) for k in range(1, Nsym)], axis=0)
    coef = _fourier_coefficients(f)
    P = (coef.shape[0] - 1) // 2
    top = max(1, P // 4)
    tail = float(np.linalg.norm(coef[-2 * top :]) / np.linalg.norm(coef[0]))
    return coef, tail


def _compose(Fa, Fb, n):
    """The map of ``Fa`` after ``Fb`` (both (..., n, n + q) top rows of augmented maps)."""
    out = Fa[..., :n] @ Fb
    out[..., n:] += Fa[..., n:]
    return out


def _substep_series(generator, n, hs, M, perm, Nsym, shared=None, rest_generator=None):
    """Sub-step maps at the first M / Nsym of M equispaced start azimuths (sixth-order
    Magnus), the Fourier coefficients of the sub-step map, their relative tail, and the
    Richardson estimate of one sub-step's relative error (one Magnus step of 2 hs against two
    of hs, worst sample; Phi and the input block separately), and how ``shared`` served the
    maps: ``"seed"`` (this system's own full maps seeded the block), ``"hit"`` (the block's
    columns are the kept ones) or None (integrated in full, nothing kept)."""
    Mc = M // Nsym
    t0 = 2.0 * math.pi * np.arange(Mc) / M
    nodes = np.concatenate(
        [(t0[:, None] + hs * _GAUSS3[None, :]).ravel(), (t0[:, None] + 2 * hs * _GAUSS3).ravel()]
    )
    kept, trusted = None, False
    if shared is not None and rest_generator is not None:
        kept = [shared._memo.get((M, hs, i)) for i in (1, 2)]
    if kept is not None and all(k is not None for k in kept):
        # the block's columns are the kept ones (the caller checked the block is the seeding
        # system's): evaluate the other columns only
        Gr = rest_generator(nodes)
        GS1, GS2 = kept[0][0], kept[1][0]
        nq = GS1.shape[-1] + Gr.shape[-1]
        cS, cF, _ = shared.columns(n, nq)
        rows = _as_index(shared.states)
        G = np.zeros((2 * Mc, 3, n, nq))
        if isinstance(rows, slice):
            G[:Mc, :, rows, cS], G[Mc:, :, rows, cS] = GS1, GS2
        else:
            G[:Mc, :, rows[:, None], cS[None, :]] = GS1
            G[Mc:, :, rows[:, None], cS[None, :]] = GS2
        G[..., cF] = Gr.reshape(2 * Mc, 3, n, -1)
        shared.rest_hits += 1
        trusted = True
    else:
        G = generator(nodes)
        nq = G.shape[-1]
        G = G.reshape(2 * Mc, 3, n, nq)
    f = f2 = None
    role = None
    if shared is not None:
        seeded = (M, hs, 1) in shared._memo
        f = _split_magnus6_maps(G[:Mc], hs, n, shared, (M, hs, 1), trusted)
        f2 = (
            None
            if f is None
            else _split_magnus6_maps(G[Mc:], 2.0 * hs, n, shared, (M, hs, 2), trusted)
        )
        role = "hit" if seeded else "seed"
    if f is None or f2 is None:
        role = None
        f = _magnus6_maps(G[:Mc], hs, n)
        f2 = _magnus6_maps(G[Mc:], 2.0 * hs, n)
    coef, tail = _symmetric_fourier(f, perm, Nsym, n)
    P = (coef.shape[0] - 1) // 2
    two = _compose(_series(coef, t0 + hs, P, f.shape[1:]), f, n)
    diff = f2 - two
    est = float(
        (
            np.linalg.norm(diff[:, :, :n], axis=(1, 2)) / np.linalg.norm(two[:, :, :n], axis=(1, 2))
        ).max()
    )
    if nq > n:
        den = np.maximum(np.linalg.norm(two[:, :, n:], axis=(1, 2)), 1e-300)
        est = max(est, float((np.linalg.norm(diff[:, :, n:], axis=(1, 2)) / den).max()))
    return coef, f, tail, est / _RICHARDSON, role


# ---------------------------------------------------------------------------------------------
# Floquet analysis of the rotor
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FloquetResult:
    """Floquet multipliers of the periodic rotor over one revolution.

    Attributes
    ----------
    mu : float
        Advance ratio.
    multipliers : numpy.ndarray, shape (n_z,)
        Eigenvalues rho of the period map Phi(2 pi, 0), sorted by decreasing modulus.
    exponents : numpy.ndarray, shape (n_z,)
        s = log(rho) / (2 pi) [per rev]: the real part (decay rate) is unique, the imaginary
        part (frequency) only modulo 1/rev, here in (-1/2, 1/2].
    least_damped_exponent : float
        max Re s [per rev] (< 0: the periodic rotor is stable).
    spectral_radius : float
        max |rho|.
    period_map : numpy.ndarray, shape (n_z, n_z)
        Phi(2 pi, 0).
    substeps : int
        Integration sub-steps over 2 pi / N (:func:`period_map`).
    error_estimate : float
        Richardson estimate of the relative error of the map.
    """

    mu: float
    multipliers: np.ndarray
    exponents: np.ndarray
    least_damped_exponent: float
    spectral_radius: float
    period_map: np.ndarray
    substeps: int
    error_estimate: float

    def as_dict(self) -> dict:
        """JSON-friendly summary (multipliers as [re, im] pairs)."""
        return {
            "mu": self.mu,
            "spectral_radius": self.spectral_radius,
            "least_damped_exponent_per_rev": self.least_damped_exponent,
            "multipliers": [[float(z.real), float(z.imag)] for z in self.multipliers],
        }


def period_map(rotor: LTPRotor, *, tol: float = 1e-10) -> tuple[np.ndarray, dict]:
    """The period map Phi(2 pi, 0) of z' = A(psi) z (module docstring).

    Parameters
    ----------
    rotor : LTPRotor
    tol : float
        Relative accuracy of the map over 2 pi / N (Richardson estimate, Frobenius).

    Returns
    -------
    Phi : (n_z, n_z) numpy.ndarray
    info : dict
        ``substeps`` over 2 pi / N, ``error_estimate``, ``fourier_tail``.
    """
    n, N = rotor.n_states, rotor.n_blades
    perm = rotor.blade_permutation()

    def gen(psi):
        return rotor.matrices(psi).A

    Tb = 2.0 * math.pi / N
    m = max(1, math.ceil(Tb * _mean_spectral_radius(gen, n) / _THETA))
    M = N * math.ceil(27 / N)
    for _ in range(10):
        coef, f0, tail, est, _ = _substep_series(gen, n, Tb / m, M, perm, N)
        if tail > 0.1 * tol:
            M *= 2
        elif est * m > tol:
            m = max(m + 1, math.ceil(m * (est * m / (0.5 * tol)) ** (1.0 / 6.0)))
        else:
            break
    else:
        raise ModelError(f"period map did not reach tol = {tol:g}; raise tol")
    hs = Tb / m
    P = (coef.shape[0] - 1) // 2
    f = _series(coef, hs * np.arange(m), P, (n, n))
    Phi_b = np.eye(n)
    for i in range(m):
        Phi_b = f[i] @ Phi_b
    W = Phi_b[np.argsort(perm)]  # Pi^T Phi_b
    Phi = np.linalg.matrix_power(W, N)
    return Phi, {
        "substeps": m,
        "error_estimate": est * m,
        "fourier_tail": tail,
        "fixed_frame_map": W,
    }


def floquet_multipliers(
    rotor, flight=None, *, flaps=None, inflow: str = "dynamic", tol: float = 1e-10
) -> FloquetResult:
    """Floquet multipliers and exponents of the blade-by-blade periodic rotor.

    Parameters
    ----------
    rotor : str, RotorProperties, RotorStructure or LTPRotor
        The rotor (an :class:`LTPRotor` carries its flight condition, flaps and inflow).
    flight : FlightCondition or float, optional
        Flight condition or advance ratio (default hover).
    flaps, inflow :
        As in :func:`ltp_rotor`.
    tol : float
        Accuracy of the period map (:func:`period_map`).

    Returns
    -------
    FloquetResult
        Multipliers over one revolution (the N-th powers of the eigenvalues of the
        fixed-frame map over 2 pi / N, Pi^T Phi(2 pi / N, 0)).
    """
    R = (
        rotor
        if isinstance(rotor, LTPRotor)
        else ltp_rotor(rotor, flight, flaps=flaps, inflow=inflow)
    )
    Phi, info = period_map(R, tol=tol)
    rho = np.linalg.eigvals(info["fixed_frame_map"]) ** R.n_blades
    rho = rho[np.argsort(-np.abs(rho), kind="stable")]
    s = np.log(rho.astype(complex)) / (2.0 * math.pi)
    s = s.real + 1j * (((s.imag + 0.5) % 1.0) - 0.5)
    return FloquetResult(
        mu=R.mu,
        multipliers=rho,
        exponents=s,
        least_damped_exponent=float(s.real.max()),
        spectral_radius=float(np.abs(rho).max()),
        period_map=Phi,
        substeps=int(info["substeps"]),
        error_estimate=float(info["error_estimate"]),
    )


# ---------------------------------------------------------------------------------------------
# blade-frame outputs
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class BladeOutputs:
    """Blade-frame quantities of every blade against the fixed-frame azimuth (perturbations
    about trim; blade q is at psi_q = psi + 2 pi q / N).

    Attributes
    ----------
    psi : numpy.ndarray, shape (T,)
        Fixed-frame azimuth [rad].
    twist_tip_deg : numpy.ndarray, shape (N, T)
        Elastic twist at the tip theta_e(1) [deg].
    pitch_tip_deg : numpy.ndarray, shape (N, T)
        Root pitch plus elastic twist at the tip [deg].
    lift_coefficient : numpy.ndarray, shape (N, T)
        Section lift coefficient c_l at r/R = ``station``.
    station : float
        The span station r/R of ``lift_coefficient``.
    hub : numpy.ndarray, shape (T, 3), or None
        C_T, C_M, C_L (coefficients) of the same response.
    """

    psi: np.ndarray
    twist_tip_deg: np.ndarray
    pitch_tip_deg: np.ndarray
    lift_coefficient: np.ndarray
    station: float
    hub: np.ndarray | None = None

    def as_dict(self) -> dict:
        """JSON-friendly arrays (azimuth in degrees)."""
        out = {
            "psi_deg": np.degrees(self.psi).tolist(),
            "station_r": self.station,
            "twist_tip_deg": self.twist_tip_deg.tolist(),
            "pitch_tip_deg": self.pitch_tip_deg.tolist(),
            "lift_coefficient": self.lift_coefficient.tolist(),
        }
        if self.hub is not None:
            out["hub"] = {k: self.hub[:, i].tolist() for i, k in enumerate(("CT", "CM", "CL"))}
        return out


def blade_outputs(
    rotor: LTPRotor,
    psi,
    a,
    a_dot,
    lam,
    u,
    *,
    alpha=None,
    station: float = 1.0,
    hub=None,
) -> BladeOutputs:
    """Elastic tip twist and section lift coefficient of every blade from the states.

    Parameters
    ----------
    rotor : LTPRotor
    psi : (T,) array
        Fixed-frame azimuth [rad].
    a, a_dot : (T, N n_m) arrays
        Modal amplitudes of every blade and their psi-rates (blade-major, as in the state).
    lam : (T, 3) array or None
        Inflow perturbation [lambda_0, lambda_c, lambda_s] (None: zero).
    u : (T, n_u) array
        Fixed-frame blade-angle inputs [theta_0, theta_c, theta_s, eta_0, ...] [rad].
    alpha : (T, 3) array, optional
        Airload angle of attack [alpha_0, alpha_c, alpha_s] [rad].
    station : float
        Radial station r/R of the lift coefficient, in [root cutout, 1] (default the tip;
        the tip-loss model removes the load outboard of B, not the section's c_l = a alpha).
    hub : (T, 3) array, optional
        Hub loads to attach to the result.

    Returns
    -------
    BladeOutputs
    """
    props = rotor.structure.props
    r = float(station)
    if not (math.isfinite(r) and props.root_cutout <= r <= 1.0):
        raise RotorInputError(
            f"station = {station!r} must be in [root cutout {props.root_cutout}, 1] (r/R)"
        )
    psi = np.atleast_1d(np.asarray(psi, dtype=float))
    T, N, nm = psi.size, rotor.n_blades, rotor.n_modes
    a = np.asarray(a, dtype=float).reshape(T, N, nm)
    ad = np.asarray(a_dot, dtype=float).reshape(T, N, nm)
    lam = np.zeros((T, 3)) if lam is None else np.asarray(lam, dtype=float).reshape(T, 3)
    u = np.asarray(u, dtype=float).reshape(T, rotor.n_inputs)
    alpha = np.zeros((T, 3)) if alpha is None else np.asarray(alpha, dtype=float).reshape(T, 3)
    modes = rotor.structure.modes
    w_r, dw_r, th_r = (x[0] for x in modes.evaluate(np.array([r])))
    th_tip = modes.evaluate(np.array([1.0]))[2][0]
    phase = psi[:, None] + 2.0 * math.pi * np.arange(N)[None, :] / N  # (T, N) psi_q
    c, s = np.cos(phase), np.sin(phase)

    def blade_angle(x3):  # (T, 3) fixed-frame MBC -> (T, N) per blade
        return x3[:, 0:1] + x3[:, 1:2] * c + x3[:, 2:3] * s

    theta = blade_angle(u[:, 0:3])
    twist_tip = a @ th_tip
    twist_r = a @ th_r
    slope_r = a @ dw_r
    wdot_r = ad @ w_r
    mu = rotor.mu
    u_T = r + mu * s
    u_P = lam[:, 0:1] + r * (lam[:, 1:2] * c + lam[:, 2:3] * s) + mu * slope_r * c + wdot_r
    cl = props.lift_slope * (theta + twist_r + blade_angle(alpha) - u_P / u_T)
    for k, (span, nbar) in enumerate(zip(rotor.flaps, rotor.flap_lift, strict=True)):
        if span[0] <= r <= span[1]:
            eta = blade_angle(u[:, 3 + 3 * k : 6 + 3 * k])
            cl = cl + props.lift_slope * nbar * eta
    return BladeOutputs(
        psi=psi,
        twist_tip_deg=np.degrees(twist_tip).T,
        pitch_tip_deg=np.degrees(theta + twist_tip).T,
        lift_coefficient=cl.T,
        station=r,
        hub=None if hub is None else np.asarray(hub, dtype=float).reshape(T, 3),
    )


def blade_response(
    rotor: LTPRotor,
    u_harmonics,
    *,
    harmonic: int | None = None,
    n_points: int = 360,
    station: float = 1.0,
    n_harmonics: int | None = None,
) -> BladeOutputs:
    """Periodic steady-state blade outputs (:func:`blade_outputs`) and hub loads under a
    sinusoidal fixed-frame input, by harmonic balance of the periodic rotor.

    Parameters
    ----------
    rotor : LTPRotor
    u_harmonics : (2 n_u,) array
        Input harmonic vector [deg], interleaved [theta_0_hc, theta_0_hs, theta_c_hc, ...,
        eta_s_hs] over :attr:`LTPRotor.input_names`: x(psi) = x_hc cos(h psi) + x_hs sin(h psi)
        (the angles the blades see, i.e. after any actuator).
    harmonic : int, optional
        h [per rev] (default N).
    n_points : int
        Azimuth samples over one revolution.
    station : float
        r/R of the section lift coefficient.
    n_harmonics : int, optional
        Harmonic-balance truncation (default h + 24, converged far below round-off).

    Returns
    -------
    BladeOutputs
    """
    nu = rotor.n_inputs
    uh = np.asarray(u_harmonics, dtype=float).reshape(-1)
    if uh.shape != (2 * nu,) or not np.all(np.isfinite(uh)):
        raise RotorInputError(
            f"u_harmonics must be {2 * nu} finite numbers (cos, sin per input "
            f"{', '.join(rotor.input_names)}) [deg]; got shape {uh.shape}"
        )
    h = default_harmonic(rotor.system, harmonic)
    check_int("n_points", n_points, 4, error=RotorInputError)
    K = int(h) + 24 if n_harmonics is None else int(n_harmonics)
    U = np.zeros((2 * K + 1, nu, 1), dtype=complex)
    ph = (uh[0::2] - 1j * uh[1::2]) * DEG  # x = Re(ph e^{i h psi})
    U[K + h, :, 0] = 0.5 * ph
    U[K - h, :, 0] = 0.5 * ph.conj()
    sol = harmonic_balance(rotor.system, U, K)
    psi = 2.0 * math.pi * np.arange(n_points) / n_points
    E = np.exp(1j * np.outer(psi, sol.ks))  # (T, nk)
    X = sol.X[:, :, 0]
    x = (E @ X).real
    xd = (E @ (1j * sol.ks[:, None] * X)).real
    nb = rotor.n_blades * rotor.n_modes
    u = (E @ U[:, :, 0]).real
    y = (E @ sol.Y[:, :, 0]).real
    return blade_outputs(rotor, psi, x[:, :nb], xd[:, :nb], x[:, nb:], u, station=station, hub=y)
