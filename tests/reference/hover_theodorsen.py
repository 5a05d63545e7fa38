"""Collective response of a hovering rotor with Theodorsen's blade loads (a test oracle).

Nothing here imports ``hhc``.  In hover the collective MBC coordinate is the same motion on
every blade, so at frequency omega (psi time, s = i omega) every section r sees U = r, the
semichord b = cbar / 2 and the reduced frequency k = omega cbar / (2 r).  Theodorsen's thin-
airfoil loads for a section pitching about its quarter chord (a = -1/2), written per
(gamma / 2) in the thesis's normalization (lift per rho a c (Omega R)^2 / 2, lengths per R)::

    lift    l = C(k) r Q + (pi cbar / 2 a) (-w'' + r alpha' + cbar/4 alpha'')
    moment  m = -(cbar^2 / 8) r alpha' + (pi cbar / 2 a) (cbar/4 w'' - 3 cbar^2 / 32 alpha'')
    Q = r alpha - w' + cbar/2 alpha' + r nbar eta          (three-quarter-chord downwash)

(the moment's first term is the thesis's quarter-chord pitch damping, Eq. 2.50, which is
Theodorsen's pi rho U b^3 alpha' with a = 2 pi; w the flap deflection, positive up, alpha the
pitch, root plus elastic; inflow off; the flap's steady quarter-chord moment pbar cbar r^2 eta
as the thesis).  Inside the flap span Theodorsen's flap terms (hinge at c, T-functions of
NACA Report 496 passed in) add

    Q += (cbar / 4 pi) T11 eta'
    l += (pi cbar / 2a) (-(r / pi) T4 eta' - (cbar / 2 pi) T1 eta'')
    m += -(cbar^2 / 4a) (T1 - T8 - (c + 1/2) T4 + T11/2) r eta'
         + (cbar^3 / 8a) (T7 + (c + 1/2) T1) eta''

The modal equations (Eq. 2.20)

    (s^2 M_LL + K_LL) a + s^2 M_L0 theta_0 = gamma/2 int (phi^w_m l + phi^theta_m m) dr

are solved directly in the frequency domain, and C_T = sigma a / 2 int l dr + s^2 (m_a a +
m_theta_r theta_0) (Eqs. 2.59-2.69, the inertial part App. A.2): no MBC, no state space, no
lag states, no pattern matrices.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["hover_theodorsen_response"]


def hover_theodorsen_response(
    w: float, deficiency, *, r, weights, W, T, in_flap, nbar, pbar, lock, sigma_a, chord,
    lift_slope, M_LL, K_LL, M_L0, m_a, m_theta_r, apparent_mass=True, flap_t=None,
):  # fmt: skip
    """C_T per radian of collective root pitch theta_0 and of collective flap eta_0.

    Parameters
    ----------
    w : float
        Frequency omega / Omega (>= 0).
    deficiency : callable
        C(k) for an array of reduced frequencies (C(0) = 1; ``np.ones_like``: none).
    r, weights : numpy.ndarray, shape (P,)
        Quadrature points r/R over [r_c, B] and weights.
    W, T : numpy.ndarray, shape (P, n)
        Flap and torsion mode shapes at r.
    in_flap : numpy.ndarray of bool, shape (P,)
        Points inside the flap span.
    nbar, pbar, lock, sigma_a, chord, lift_slope : float
        Flap lift and moment effectiveness, Lock number, sigma a, c / R, lift slope a.
    M_LL, K_LL : (n, n); M_L0, m_a : (n,); m_theta_r : float
        The blade's structural matrices and hub-load integrals (in vacuo).
    apparent_mass : bool
        Include the non-circulatory terms and the three-quarter-chord pitch rate (False: the
        thesis's quasi-steady section with C(k) on its lift).
    flap_t : dict, optional
        Theodorsen's ``T1, T4, T7, T8, T11`` and the hinge ``c`` of the flap: include the flap's
        rate and acceleration terms (with ``apparent_mass``).

    Returns
    -------
    (complex, complex)
        C_T / theta_0 and C_T / eta_0 (per rad).
    """
    s = 1j * w
    cb = chord
    Ck = np.asarray(deficiency(w * cb / (2 * r)), dtype=complex)
    knc = math.pi * cb / (2 * lift_slope) if apparent_mass else 0.0
    rate = 0.5 * cb if apparent_mass else 0.0
    n = W.shape[1]
    # loads per unit of [a (n), theta_0, eta_0] at each station: (P, n + 2)
    wdef = np.hstack([W, np.zeros((r.size, 2))])  # flap deflection
    alpha = np.hstack([T, np.ones((r.size, 1)), np.zeros((r.size, 1))])
    eta = np.zeros((r.size, n + 2))
    eta[:, -1] = 1.0
    Q = r[:, None] * alpha - s * wdef + rate * s * alpha + (r * nbar * in_flap)[:, None] * eta
    fq = fl = fm = 0.0
    if flap_t is not None and apparent_mass:
        t, ch = flap_t, flap_t["c"]
        fq = cb / (4 * math.pi) * t["T11"] * s
        fl = knc * (-(r / math.pi) * t["T4"] * s - cb / (2 * math.pi) * t["T1"] * s**2)
        k1 = t["T1"] - t["T8"] - (ch + 0.5) * t["T4"] + 0.5 * t["T11"]
        k2 = t["T7"] + (ch + 0.5) * t["T1"]
        fm = -(cb**2) / (4 * lift_slope) * k1 * r * s + cb**3 / (8 * lift_slope) * k2 * s**2
    flap = in_flap.astype(float)
    Q = Q + (fq * flap)[:, None] * eta
    lift = Ck[:, None] * r[:, None] * Q + knc * (
        -(s**2) * wdef + s * r[:, None] * alpha + cb / 4 * s**2 * alpha
    )
    lift = lift + (fl * flap)[:, None] * eta
    moment = (
        -(cb**2) / 8 * s * r[:, None] * alpha
        + (pbar * cb * r**2 * in_flap)[:, None] * eta
        + knc * (cb / 4 * s**2 * wdef - 3 * cb**2 / 32 * s**2 * alpha)
        + (fm * flap)[:, None] * eta
    )
    g2 = 0.5 * lock
    F = g2 * ((W * weights[:, None]).T @ lift + (T * weights[:, None]).T @ moment)  # (n, n+2)
    Z = s * s * M_LL + K_LL - F[:, :n]
    rhs_th = F[:, n] - s * s * M_L0
    a_th = np.linalg.solve(Z, rhs_th)
    a_eta = np.linalg.solve(Z, F[:, n + 1])
    ct = 0.5 * sigma_a * (weights @ lift)  # C_T per unit [a, theta_0, eta_0]
    ct_a = ct[:n] + s * s * m_a
    ct_th = ct_a @ a_th + ct[n] + s * s * m_theta_r
    ct_eta = ct_a @ a_eta + ct[n + 1]
    return complex(ct_th), complex(ct_eta)
