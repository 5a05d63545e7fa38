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
    """MBC of (X^2 + 2 mu sin psi X^1 + mu^2 sin^2 psi X^0) acting on a blade quantity."""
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
    """MBC of (mu cos psi X^1 + 1/2 mu^2 sin 2psi X^0) acting on a blade quantity (w' terms)."""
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
    stiffness part."""
    X1, X0 = _as2d(X[1]), _as2d(X[0])
    stiff = _blocks({(0, 1): -0.5 * mu * X0, (1, 2): X1, (2, 1): -X1}, X1.shape)
    damp = _blocks(
        {(0, 0): X1, (0, 2): 0.5 * mu * X0, (1, 1): X1, (2, 0): mu * X0, (2, 2): X1}, X1.shape
    )
    return stiff, damp


# -- A.3: Delta and Psi -----------------------------------------------------------------------
def delta_matrices(M_LL: np.ndarray, K_LL: np.ndarray):
    """(Delta_a_ddot, Delta_a_dot, Delta_a) of App. A.3."""
    dd = _blocks({(0, 0): M_LL, (1, 1): M_LL, (2, 2): M_LL}, M_LL.shape)
    d = _blocks({(1, 2): 2 * M_LL, (2, 1): -2 * M_LL}, M_LL.shape)
    a = _blocks({(0, 0): K_LL, (1, 1): K_LL - M_LL, (2, 2): K_LL - M_LL}, M_LL.shape)
    return dd, d, a


def psi_matrices(M_L0: np.ndarray, K_L0: np.ndarray | None = None):
    """(Psi_theta_ddot, Psi_theta_dot, Psi_theta) of App. A.3 (K_L0 = 0, Sec. 2.3)."""
    m = _as2d(M_L0)
    k = np.zeros_like(m) if K_L0 is None else _as2d(K_L0)
    dd = _blocks({(0, 0): m, (1, 1): m, (2, 2): m}, m.shape)
    d = _blocks({(1, 2): 2 * m, (2, 1): -2 * m}, m.shape)
    a = _blocks({(0, 0): k, (1, 1): k - m, (2, 2): k - m}, m.shape)
    return dd, d, a


# -- A.4: L and M -----------------------------------------------------------------------------
def lift_matrices(ai: AeroIntegrals, mu: float) -> dict[str, np.ndarray]:
    """L_a, L_a_dot, L_theta_r, L_lambda of App. A.4 (modal lift forces)."""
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
    """M_a, M_a_dot, M_theta_r, M_theta_r_dot of App. A.4 (quasi-steady pitch damping)."""
    m_stiff, m_damp = rate_pattern(ai.M, mu)
    n_stiff, n_damp = rate_pattern(ai.N, mu)
    return {"M_a": m_stiff, "M_a_dot": m_damp, "M_theta_r": n_stiff, "M_theta_r_dot": n_damp}


def flap_force_matrices(fi: FlapIntegrals, mu: float) -> tuple[np.ndarray, np.ndarray]:
    """(L_eta, M_eta) of App. A.4 for one servoflap."""
    return pitch_pattern(fi.E, mu), pitch_pattern(fi.L, mu)


# -- A.5: Gamma (aerodynamic hub loads) --------------------------------------------------------
def hub_pitch_pattern(X, mu: float, e: float) -> np.ndarray:
    """Hub loads [C_T, C_M, C_L] of (1/2N)(X^2 + 2 mu sin X^1 + mu^2 sin^2 X^0) per blade."""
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
    """Gamma_a, Gamma_a_dot, Gamma_theta_r, Gamma_lambda of App. A.5."""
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
    """Gamma_eta of App. A.5 for one servoflap."""
    return hub_pitch_pattern(fi.K, mu, e)


# -- A.6: Phi (inertial hub loads) -------------------------------------------------------------
def phi_matrices(si: StructuralIntegrals, e: float) -> dict[str, np.ndarray]:
    """Phi_a, Phi_a_dot, Phi_a_ddot, Phi_theta_r, Phi_theta_r_dot, Phi_theta_r_ddot (App. A.6)."""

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
