"""Collective response of a hovering rotor with a span-varying lift deficiency (a test oracle).

Nothing here imports ``hhc``.  In hover the collective MBC coordinate is the same motion on
every blade, so at frequency omega each section sees the reduced frequency
k(r) = omega c / (2 r) (psi time, lengths per R) and its circulatory lift is C(k(r)) times the
quasi-steady one.  The thesis's collective equations (Eqs. 2.21, 2.54, 2.69; App. A with
mu = 0, inflow off) are then solved directly in the frequency domain with every lift integral
weighted by C(k(r)) -- no lag states, no MBC, no state space::

    [-w^2 M_LL + K_LL - A2 - i w (C1 + M1)] a = (S2 + i w N1 + w^2 M_L0) theta_0 + (E2 + L2) eta_0
    C_T = 1/2 G2 a + 1/2 J1 i w a + 1/2 F2 theta_0 + 1/2 K2 eta_0 - w^2 (m_a a + m_theta_r theta_0)

with A2 = gamma/2 int r^2 C phi^theta_n phi^w_m, C1 = -gamma/2 int r C phi^w_n phi^w_m,
S2 = gamma/2 int r^2 C phi^w_m, E2 = gamma/2 nbar int_flap r^2 C phi^w_m, G2 = sigma a int r^2 C
phi^theta, J1 = -sigma a int r C phi^w, F2 = sigma a int r^2 C, K2 = sigma a nbar int_flap r^2 C;
the pitch damping (M1, N1) and flap moment (L2) are non-circulatory and passed in unchanged.
"""

from __future__ import annotations

import numpy as np

__all__ = ["hover_collective_response"]


def hover_collective_response(
    w: float, deficiency, *, r, weights, W, T, in_flap, nbar, lock, sigma_a, chord,
    M_LL, K_LL, M_L0, M1, N1, L2, m_a, m_theta_r,
):  # fmt: skip
    """C_T per radian of collective root pitch theta_0 and of collective flap eta_0.

    Parameters
    ----------
    w : float
        Frequency omega / Omega (> 0 or 0).
    deficiency : callable
        C(k) for an array of reduced frequencies (k = 0 must give 1).
    r, weights : numpy.ndarray, shape (P,)
        Quadrature points r/R over [r_c, B] and weights (exact for the quasi-steady integrands).
    W, T : numpy.ndarray, shape (P, n)
        Flap and torsion mode shapes at r.
    in_flap : numpy.ndarray of bool, shape (P,)
        Points inside the flap span.
    nbar, lock, sigma_a, chord : float
        Flap lift effectiveness, Lock number, sigma a, c / R.
    M_LL, K_LL : (n, n); M_L0, M1 (n, n), N1 (n,), L2 (n,), m_a (n,); m_theta_r float
        Structural and non-circulatory terms as in the thesis (M1 = M^1_mn, N1 = N^1_m,
        L2 = L^2_m of App. A.1).

    Returns
    -------
    (complex, complex)
        C_T / theta_0 and C_T / eta_0 (per rad).
    """
    k = w * chord / (2 * r)
    Ck = np.asarray(deficiency(k), dtype=complex)
    g2 = 0.5 * lock
    cw = weights * Ck
    A2 = g2 * (W * (cw * r**2)[:, None]).T @ T
    C1 = -g2 * (W * (cw * r)[:, None]).T @ W
    S2 = g2 * (cw * r**2) @ W
    E2 = g2 * nbar * (cw * r**2 * in_flap) @ W
    G2 = sigma_a * (cw * r**2) @ T
    J1 = -sigma_a * (cw * r) @ W
    F2 = sigma_a * np.sum(cw * r**2)
    K2 = sigma_a * nbar * np.sum(cw * r**2 * in_flap)
    s = 1j * w
    Z = s * s * M_LL + K_LL - A2 - s * (C1 + M1)
    a_th = np.linalg.solve(Z, S2 + s * N1 - s * s * M_L0)
    a_eta = np.linalg.solve(Z, E2 + L2)
    ct_a = 0.5 * G2 + 0.5 * J1 * s + s * s * m_a
    ct_th = ct_a @ a_th + 0.5 * F2 + s * s * m_theta_r
    ct_eta = ct_a @ a_eta + 0.5 * K2
    return complex(ct_th), complex(ct_eta)
