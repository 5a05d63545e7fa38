"""Constant-coefficient multi-blade-coordinate matrices, thesis Appendix A.3-A.6.

Blade quantities are expanded as x_q = x_0 + x_c cos psi_q + x_s sin psi_q (App. B); every
MBC vector is ordered [collective block, cosine block, sine block], each block holding all
n_m modes.  The matrices come from substituting this expansion into the rotating-frame
equations (u_T = r + mu sin psi) and applying the summation operators, dropping the periodic
N/rev coefficients (App. B, Eq. B.19).  The constant parts do not depend on N for N >= 3; N
enters only through the sums of the hub loads, which the thesis has already folded into the
1/(2N) factors of Eqs. 2.61-2.68.

Each entry was re-derived (see ``tests/test_mbc.py``, which recomputes every matrix by
azimuthal averaging of the periodic rotating-frame coefficients) and agrees with App. A.4-A.6
as printed.
"""

from __future__ import annotations

import numpy as np

from .integrals import AeroIntegrals, FlapIntegrals, StructuralIntegrals

__all__ = [
    "delta_matrices",
    "flap_force_matrices",
    "gamma_eta",
    "gamma_matrices",
    "hub_pitch_pattern",
    "lift_matrices",
    "moment_matrices",
    "phi_matrices",
    "pitch_pattern",
    "psi_matrices",
    "rate_pattern",
    "slope_pattern",
]


def _as2d(x) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.ndim == 0:
        return x.reshape(1, 1)
    if x.ndim == 1:
        return x[:, None]
    return x


def _blocks(entries: dict[tuple[int, int], np.ndarray], shape: tuple[int, int]) -> np.ndarray:
    """A 3x3 block matrix from {(i, j): block}, blocks of ``shape``, zero elsewhere."""
    r, c = shape
    out = np.zeros((3 * r, 3 * c))
    for (i, j), blk in entries.items():
        out[i * r : (i + 1) * r, j * c : (j + 1) * c] += np.broadcast_to(blk, shape)
    return out


# -- rotating-frame force patterns (A.4) ------------------------------------------------------
def pitch_pattern(X, mu: float) -> np.ndarray:
    """MBC of (X^2 + 2 mu sin psi X^1 + mu^2 sin^2 psi X^0) acting on a blade quantity.

    The u_T^2 pattern of a pitch-angle lift (u_T = r + mu sin psi), in the fixed frame.

    Parameters
    ----------
    X : sequence of array_like
        Integral indexed by the power of r, ``X[k]`` for k = 0, 1, 2 (an App. A.1 array such
        as ``AeroIntegrals.A``): each ``X[k]`` is (n_m, n_m), (n_m,) or a scalar.
    mu : float
        Advance ratio.

    Returns
    -------
    numpy.ndarray, shape (3 r, 3 c)
        Constant MBC matrix, blocks [collective, cosine, sine] x [collective, cosine, sine]
        of the shape (r, c) of ``X[2]``.
    """
    X2, X1, X0 = (_as2d(X[k]) for k in (2, 1, 0))
    return _blocks(
        {
            (0, 0): X2 + 0.5 * mu**2 * X0,
            (0, 2): mu * X1,
            (1, 1): X2 + 0.25 * mu**2 * X0,
            (2, 0): 2 * mu * X1,
            (2, 2): X2 + 0.75 * mu**2 * X0,
        },
        X2.shape,
    )


def slope_pattern(X, mu: float) -> np.ndarray:
    """MBC of (mu cos psi X^1 + 1/2 mu^2 sin 2psi X^0) acting on a blade quantity (w' terms).

    Parameters
    ----------
    X : sequence of array_like
        Integral indexed by the power of r, ``X[k]`` for k = 0, 1, 2 (an App. A.1 array such
        as ``AeroIntegrals.A``): each ``X[k]`` is (n_m, n_m), (n_m,) or a scalar.
    mu : float
        Advance ratio.

    Returns
    -------
    numpy.ndarray, shape (3 r, 3 c)
        Constant MBC matrix (blocks of the shape of ``X[1]``).
    """
    X1, X0 = _as2d(X[1]), _as2d(X[0])
    return _blocks(
        {
            (0, 1): 0.5 * mu * X1,
            (1, 0): mu * X1,
            (1, 2): 0.25 * mu**2 * X0,
            (2, 1): 0.25 * mu**2 * X0,
        },
        X1.shape,
    )


def rate_pattern(X, mu: float) -> tuple[np.ndarray, np.ndarray]:
    """MBC of (X^1 + mu sin psi X^0) acting on a blade *rate*: (stiffness part, damping part).

    The rate of x_q = x_0 + x_c cos + x_s sin carries -x_c sin + x_s cos, which gives the
    stiffness part.

    Parameters
    ----------
    X : sequence of array_like
        Integral indexed by the power of r, ``X[k]`` for k = 0, 1, 2 (an App. A.1 array such
        as ``AeroIntegrals.A``): each ``X[k]`` is (n_m, n_m), (n_m,) or a scalar.
    mu : float
        Advance ratio.

    Returns
    -------
    stiff, damp : numpy.ndarray, shape (3 r, 3 c)
        The parts multiplying the MBC coordinates and their rates (blocks of the shape of
        ``X[1]``).
    """
    X1, X0 = _as2d(X[1]), _as2d(X[0])
    stiff = _blocks({(0, 1): -0.5 * mu * X0, (1, 2): X1, (2, 1): -X1}, X1.shape)
    damp = _blocks(
        {(0, 0): X1, (0, 2): 0.5 * mu * X0, (1, 1): X1, (2, 0): mu * X0, (2, 2): X1}, X1.shape
    )
    return stiff, damp


# -- A.3: Delta and Psi -----------------------------------------------------------------------
def delta_matrices(M_LL: np.ndarray, K_LL: np.ndarray):
    """(Delta_a_ddot, Delta_a_dot, Delta_a) of App. A.3.

    The blade structural terms M_LL a'' + K_LL a in MBC (psi time).

    Parameters
    ----------
    M_LL : numpy.ndarray, shape (n_m, n_m)
        Modal mass matrix.
    K_LL : numpy.ndarray, shape (n_m, n_m)
        Modal stiffness matrix (per rev^2 times M_LL).

    Returns
    -------
    Delta_a_ddot, Delta_a_dot, Delta_a : numpy.ndarray, shape (3 n_m, 3 n_m)
        Multiplying the MBC mode accelerations, rates and amplitudes.
    """
    dd = _blocks({(0, 0): M_LL, (1, 1): M_LL, (2, 2): M_LL}, M_LL.shape)
    d = _blocks({(1, 2): 2 * M_LL, (2, 1): -2 * M_LL}, M_LL.shape)
    a = _blocks({(0, 0): K_LL, (1, 1): K_LL - M_LL, (2, 2): K_LL - M_LL}, M_LL.shape)
    return dd, d, a


def psi_matrices(M_L0: np.ndarray, K_L0: np.ndarray | None = None):
    """(Psi_theta_ddot, Psi_theta_dot, Psi_theta) of App. A.3 (K_L0 = 0, Sec. 2.3).

    The inertial (and stiffness) coupling of the modes with the rigid-pitch mode q0 in MBC.

    Parameters
    ----------
    M_L0 : array_like, shape (n_m,)
        Inertial coupling of the modes with q0 (Eq. 2.20).
    K_L0 : array_like, shape (n_m,), optional
        Stiffness coupling with q0; ``None`` means zero (as in the model, Sec. 2.3).

    Returns
    -------
    Psi_theta_ddot, Psi_theta_dot, Psi_theta : numpy.ndarray, shape (3 n_m, 3)
        Multiplying the MBC root-pitch acceleration, rate and angle (rad).
    """
    m = _as2d(M_L0)
    k = np.zeros_like(m) if K_L0 is None else _as2d(K_L0)
    dd = _blocks({(0, 0): m, (1, 1): m, (2, 2): m}, m.shape)
    d = _blocks({(1, 2): 2 * m, (2, 1): -2 * m}, m.shape)
    a = _blocks({(0, 0): k, (1, 1): k - m, (2, 2): k - m}, m.shape)
    return dd, d, a


# -- A.4: L and M -----------------------------------------------------------------------------
def lift_matrices(ai: AeroIntegrals, mu: float) -> dict[str, np.ndarray]:
    """L_a, L_a_dot, L_theta_r, L_lambda of App. A.4 (modal lift forces).

    Parameters
    ----------
    ai : AeroIntegrals
        App. A.1 aerodynamic integrals.
    mu : float
        Advance ratio.

    Returns
    -------
    dict of str to numpy.ndarray
        ``"L_a"``, ``"L_a_dot"`` (3 n_m, 3 n_m), ``"L_theta_r"`` (3 n_m, 3) and
        ``"L_lambda"`` (3 n_m, 3): generalized lift forces per MBC mode amplitude, rate, root
        pitch (rad) and inflow [lambda_0, lambda_c, lambda_s].
    """
    c_stiff, c_damp = rate_pattern(ai.C, mu)
    D0, D1, D2 = (_as2d(ai.D[k]) for k in range(3))
    L_lambda = np.zeros((3 * D0.shape[0], 3))
    n = D0.shape[0]
    L_lambda[:n, 0:1] = -D1
    L_lambda[:n, 2:3] = -0.5 * mu * D1
    L_lambda[n : 2 * n, 1:2] = -D2
    L_lambda[2 * n :, 0:1] = -mu * D0
    L_lambda[2 * n :, 2:3] = -D2
    return {
        "L_a": pitch_pattern(ai.A, mu) + slope_pattern(ai.B, mu) + c_stiff,
        "L_a_dot": c_damp,
        "L_theta_r": pitch_pattern(ai.S, mu),
        "L_lambda": L_lambda,
    }


def moment_matrices(ai: AeroIntegrals, mu: float) -> dict[str, np.ndarray]:
    """M_a, M_a_dot, M_theta_r, M_theta_r_dot of App. A.4 (quasi-steady pitch damping).

    Parameters
    ----------
    ai : AeroIntegrals
        App. A.1 aerodynamic integrals.
    mu : float
        Advance ratio.

    Returns
    -------
    dict of str to numpy.ndarray
        ``"M_a"``, ``"M_a_dot"`` (3 n_m, 3 n_m), ``"M_theta_r"`` and ``"M_theta_r_dot"``
        (3 n_m, 3).
    """
    m_stiff, m_damp = rate_pattern(ai.M, mu)
    n_stiff, n_damp = rate_pattern(ai.N, mu)
    return {"M_a": m_stiff, "M_a_dot": m_damp, "M_theta_r": n_stiff, "M_theta_r_dot": n_damp}


def flap_force_matrices(fi: FlapIntegrals, mu: float) -> tuple[np.ndarray, np.ndarray]:
    """(L_eta, M_eta) of App. A.4 for one servoflap.

    Parameters
    ----------
    fi : FlapIntegrals
        The servoflap's App. A.1 integrals.
    mu : float
        Advance ratio.

    Returns
    -------
    L_eta, M_eta : numpy.ndarray, shape (3 n_m, 3)
        Generalized forces per MBC servoflap angle [eta_0, eta_c, eta_s] (rad), from the flap
        lift and the flap moment.
    """
    return pitch_pattern(fi.E, mu), pitch_pattern(fi.L, mu)


# -- A.5: Gamma (aerodynamic hub loads) --------------------------------------------------------
def hub_pitch_pattern(X, mu: float, e: float) -> np.ndarray:
    """Hub loads [C_T, C_M, C_L] of (1/2N)(X^2 + 2 mu sin X^1 + mu^2 sin^2 X^0) per blade.

    Parameters
    ----------
    X : sequence of array_like
        Integral indexed by the power of r, ``X[k]`` for k = 0, 1, 2, each (n,) or a scalar
        (e.g. ``AeroIntegrals.G`` per mode, ``AeroIntegrals.F``).
    mu : float
        Advance ratio.
    e : float
        Hinge offset e/R (moment arm of the hub moments).

    Returns
    -------
    numpy.ndarray, shape (3, 3 n)
        Rows [C_T, C_M, C_L], columns the MBC blocks [collective, cosine, sine].
    """
    X2, X1, X0 = (np.atleast_1d(np.asarray(X[k], dtype=float))[None, :] for k in (2, 1, 0))
    return _blocks(
        {
            (0, 0): 0.5 * X2 + 0.25 * mu**2 * X0,
            (0, 2): 0.5 * mu * X1,
            (1, 1): -e / 4 * X2 - e / 16 * mu**2 * X0,
            (2, 0): e / 2 * mu * X1,
            (2, 2): e / 4 * X2 + 3 * e / 16 * mu**2 * X0,
        },
        X2.shape,
    )


def gamma_matrices(ai: AeroIntegrals, mu: float, e: float) -> dict[str, np.ndarray]:
    """Gamma_a, Gamma_a_dot, Gamma_theta_r, Gamma_lambda of App. A.5.

    Aerodynamic hub loads [C_T, C_M, C_L].

    Parameters
    ----------
    ai : AeroIntegrals
        App. A.1 aerodynamic integrals.
    mu : float
        Advance ratio.
    e : float
        Hinge offset e/R.

    Returns
    -------
    dict of str to numpy.ndarray
        ``"Gamma_a"``, ``"Gamma_a_dot"`` (3, 3 n_m), ``"Gamma_theta_r"`` (3, 3, per rad of
        root pitch) and ``"Gamma_lambda"`` (3, 3, per inflow component).
    """
    H0, H1 = (ai.H[k][None, :] for k in (0, 1))
    J0, J1 = (ai.J[k][None, :] for k in (0, 1))
    F0, F1, F2 = ai.F
    shape = H0.shape
    slope = _blocks(
        {
            (0, 1): 0.25 * mu * H1,
            (1, 0): -e / 4 * mu * H1,
            (1, 2): -e / 16 * mu**2 * H0,
            (2, 1): e / 16 * mu**2 * H0,
        },
        shape,
    )
    rate_stiff = _blocks({(0, 1): -0.25 * mu * J0, (1, 2): -e / 4 * J1, (2, 1): -e / 4 * J1}, shape)
    rate_damp = _blocks(
        {
            (0, 0): 0.5 * J1,
            (0, 2): 0.25 * mu * J0,
            (1, 1): -e / 4 * J1,
            (2, 0): e / 4 * mu * J0,
            (2, 2): e / 4 * J1,
        },
        shape,
    )
    G_lambda = np.array(
        [
            [-0.5 * F1, 0.0, -0.25 * mu * F1],
            [0.0, e / 4 * F2, 0.0],
            [-e / 4 * mu * F0, 0.0, -e / 4 * F2],
        ]
    )
    return {
        "Gamma_a": hub_pitch_pattern(ai.G, mu, e) + slope + rate_stiff,
        "Gamma_a_dot": rate_damp,
        "Gamma_theta_r": hub_pitch_pattern(ai.F, mu, e),
        "Gamma_lambda": G_lambda,
    }


def gamma_eta(fi: FlapIntegrals, mu: float, e: float) -> np.ndarray:
    """Gamma_eta of App. A.5 for one servoflap.

    Parameters
    ----------
    fi : FlapIntegrals
        The servoflap's App. A.1 integrals.
    mu : float
        Advance ratio.
    e : float
        Hinge offset e/R.

    Returns
    -------
    numpy.ndarray, shape (3, 3)
        Aerodynamic hub loads [C_T, C_M, C_L] per MBC servoflap angle (rad).
    """
    return hub_pitch_pattern(fi.K, mu, e)


# -- A.6: Phi (inertial hub loads) -------------------------------------------------------------
def phi_matrices(si: StructuralIntegrals, e: float) -> dict[str, np.ndarray]:
    """Phi_a, Phi_a_dot, Phi_a_ddot, Phi_theta_r, Phi_theta_r_dot, Phi_theta_r_ddot (App. A.6).

    Inertial hub loads [C_T, C_M, C_L].

    Parameters
    ----------
    si : StructuralIntegrals
        App. A.2 structural integrals.
    e : float
        Hinge offset e/R.

    Returns
    -------
    dict of str to numpy.ndarray
        The six matrices by name; ``Phi_a*`` are (3, 3 n_m), ``Phi_theta_r*`` (3, 3).
    """

    def trio(m):
        m = np.atleast_1d(np.asarray(m, dtype=float))[None, :]
        shape = m.shape
        a = _blocks({(1, 1): e / 2 * m, (2, 2): -e / 2 * m}, shape)
        d = _blocks({(1, 2): -e * m, (2, 1): -e * m}, shape)
        dd = _blocks({(0, 0): m, (1, 1): -e / 2 * m, (2, 2): e / 2 * m}, shape)
        return a, d, dd

    pa, pd, pdd = trio(si.m_a)
    ta, td, tdd = trio(si.m_theta_r)
    return {
        "Phi_a": pa,
        "Phi_a_dot": pd,
        "Phi_a_ddot": pdd,
        "Phi_theta_r": ta,
        "Phi_theta_r_dot": td,
        "Phi_theta_r_ddot": tdd,
    }
