"""Independent references for unsteady thin-airfoil aerodynamics (a test oracle).

Nothing here imports ``hhc``.  Three pieces, each computed by a route different from the
model's (:mod:`hhc.models.unsteady`, which uses Theodorsen's closed-form T-functions and a
finite-state lift deficiency):

1. **Theodorsen's function** from Hankel functions of the second kind (time factor
   exp(i omega t), Theodorsen 1935, NACA Report 496)::

       C(k) = H1(k) / (H1(k) + i H0(k)),      H_n = H_n^(2)

2. **Wagner's function** (indicial lift of a step in angle of attack) as the inverse transform
   of C(k) (Bisplinghoff, Ashley & Halfman, *Aeroelasticity*, 1955, Sec. 5-6)::

       phi(s) = 1/2 + (2/pi) int_0^inf (F(k) - 1/2) / k  sin(k s) dk      (s > 0)
              = 1   + (2/pi) int_0^inf  G(k) / k         cos(k s) dk

   with F = Re C, G = Im C; both forms are evaluated (they must agree).

3. **Section loads of a thin airfoil with a trailing-edge flap in harmonic motion**, from the
   chordwise downwash by Glauert's series, the non-circulatory potential and the wake's Kutta
   correction, all evaluated numerically (no T-function appears)::

       loads(k) = Glauert[V] + i k AppMass[V] - (1 - C(k)) Q[V] Kutta

   Units: semichord b = 1, speed U = 1, density rho = 1, so k = omega and time is reduced time
   s = U t / b.  Chord coordinate X = x / b in [-1, 1] (leading edge -1), X = -cos(theta).
   V(X) = -w_a(X) is the downward velocity of the surface relative to the air (positive for
   positive angle of attack), for plunge h (positive DOWN, Theodorsen), pitch alpha (nose up)
   about X = a and flap beta (trailing edge down) about the hinge X = c::

       V = h' + alpha + alpha' (X - a) + [beta + beta' (X - c)] H(X - c)

   * Glauert (steady thin-airfoil theory for the instantaneous V, Kutta condition at the
     trailing edge): gamma = 2 [A0 cot(theta/2) + sum A_n sin(n theta)], A0 = (1/pi) int V,
     A_n = -(2/pi) int V cos(n theta); pressure jump (lower minus upper) rho U gamma.
   * Apparent mass: the non-circulatory (zero circulation) potential jump of the plate with
     normal velocity V is dphi = 2 b sum (c_n / n) sin(n theta), V sin(theta) = sum c_n
     sin(n theta); its pressure rho d(dphi)/dt.  (Uniform V: dphi = 2 b V sqrt(1 - X^2), the
     plate's apparent mass pi rho b^2.)
   * Wake: the shed wake multiplies the circulatory (Kutta) part of the loading, the flat-plate
     loading 2 rho U Q cot(theta/2) driven by the three-quarter-chord downwash
     Q = (1/pi) int V (1 - cos theta) d theta, by C(k): the loading with C = 1 is the
     quasi-steady Glauert loading plus apparent mass.

Loads (per unit span): lift L (up) = int dp dx, moment about the pitch axis (nose up)
M = -int dp (x - a b) dx, flap hinge moment (trailing edge down) H = -int_hinge dp (x - c b) dx.
The three-piece form reproduces the textbook pitch/plunge results of Theodorsen exactly (the
series then stops at n = 2) and the steady flap loads of thin-airfoil theory; for the flap the
series converge like 1/N^2 (the hinge makes V discontinuous).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import integrate, special

__all__ = [
    "flap_section_loads",
    "jones_wagner",
    "pitch_plunge_loads",
    "theodorsen_c",
    "wagner",
]


def theodorsen_c(k):
    """Theodorsen's lift deficiency C(k) = H1^(2)(k) / (H1^(2)(k) + i H0^(2)(k)); C(0) = 1."""
    k = np.atleast_1d(np.asarray(k, dtype=float))
    out = np.ones(k.shape, dtype=complex)
    pos = k > 0
    h1 = special.hankel2(1, k[pos])
    h0 = special.hankel2(0, k[pos])
    out[pos] = h1 / (h1 + 1j * h0)
    return out


def wagner(s: float, form: str = "sin") -> float:
    """Wagner's function phi(s) by the inverse transform of C(k) (module docstring, item 2).

    ``form="sin"`` uses the real part F(k), ``"cos"`` the imaginary part G(k); s > 0 in
    semichords travelled.
    """
    if s <= 0:
        return 0.5

    def c_of(k):
        return theodorsen_c(k)[0]

    # [0, 1]: integrands finite (sin(k s)/k -> s; G(k)/k -> -pi/2 with a k log k term) and
    # evaluated directly; [1, inf): Fourier-weighted quadrature (QAWF)
    if form == "sin":
        head, _ = integrate.quad(
            lambda k: (c_of(k).real - 0.5) * s * np.sinc(k * s / math.pi), 0.0, 1.0, limit=400
        )
        tail, _ = integrate.quad(
            lambda k: (c_of(k).real - 0.5) / k, 1.0, np.inf, weight="sin", wvar=s, limlst=200
        )
        return 0.5 + 2.0 / math.pi * (head + tail)
    head, _ = integrate.quad(
        lambda k: c_of(k).imag / k * math.cos(k * s) if k > 0 else -math.pi / 2,
        0.0,
        1.0,
        limit=400,
    )
    tail, _ = integrate.quad(
        lambda k: c_of(k).imag / k, 1.0, np.inf, weight="cos", wvar=s, limlst=200
    )
    return 1.0 + 2.0 / math.pi * (head + tail)


def jones_wagner(s):
    """R. T. Jones' approximation 1 - 0.165 exp(-0.0455 s) - 0.335 exp(-0.3 s) (NACA Report 681,
    1940), as quoted e.g. by Leishman, *Principles of Helicopter Aerodynamics*, Sec. 8.6."""
    s = np.asarray(s, dtype=float)
    return 1.0 - 0.165 * np.exp(-0.0455 * s) - 0.335 * np.exp(-0.3 * s)


def pitch_plunge_loads(k: float, a: float, C=None):
    """Theodorsen's textbook lift and moment of a pitching and plunging flat plate.

    Columns: unit amplitude of h (semichords, positive down) and of alpha (rad) about X = a.
    Rows: L / (rho U^2 b), M / (rho U^2 b^2) (Bisplinghoff, Ashley & Halfman, Eq. 5-310)::

        L = pi (h'' + alpha' - a alpha'') + 2 pi C Q,   Q = h' + alpha + (1/2 - a) alpha'
        M = pi (a h'' - (1/2 - a) alpha' - (1/8 + a^2) alpha'') + 2 pi (a + 1/2) C Q
    """
    C = theodorsen_c(k)[0] if C is None else C
    s = 1j * k
    # Q and the non-circulatory terms per unit h and per unit alpha
    Q = np.array([s, 1 + (0.5 - a) * s])
    L = np.array([math.pi * s**2, math.pi * (s - a * s**2)]) + 2 * math.pi * C * Q
    M = (
        np.array([math.pi * a * s**2, -math.pi * ((0.5 - a) * s + (0.125 + a * a) * s**2)])
        + 2 * math.pi * (a + 0.5) * C * Q
    )
    return np.vstack([L, M])


def _gauss(lo: float, hi: float, n: int):
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (hi - lo) * x + 0.5 * (hi + lo), 0.5 * (hi - lo) * w


def flap_section_loads(k: float, a: float, c: float, *, n_terms: int = 800, C=None):
    """Loads of a flapped thin airfoil in harmonic motion by the three-piece form (docstring).

    Parameters
    ----------
    k : float
        Reduced frequency omega b / U (>= 0).
    a : float
        Pitch axis X = a (semichords aft of midchord; -1/2 is the quarter chord).
    c : float
        Flap hinge X = c (a 20 % chord flap has c = 0.6).
    n_terms : int
        Terms of the Glauert and apparent-mass series (truncation error ~ 1/n_terms^2).
    C : complex, optional
        Lift deficiency to use instead of Theodorsen's C(k) (1 gives the deficiency-free loads).

    Returns
    -------
    numpy.ndarray, complex, shape (3, 3)
        Rows L / (rho U^2 b), M / (rho U^2 b^2), H / (rho U^2 b^2); columns unit amplitude of
        h (semichords, down), alpha (rad), beta (rad).
    """
    C = theodorsen_c(k)[0] if C is None else C
    s = 1j * k
    tc = math.acos(-c)
    nq = 2 * n_terms
    t1, w1 = _gauss(0.0, tc, nq)
    t2, w2 = _gauss(tc, math.pi, nq)
    th = np.concatenate([t1, t2])
    w = np.concatenate([w1, w2])
    X = -np.cos(th)
    aft = X > c
    # downwash V = V0 + s V1 per unit h, alpha, beta: real columns [V0 (3), V1 (3)]
    V = np.zeros((th.size, 6))
    V[:, 1] = 1.0
    V[:, 2] = np.where(aft, 1.0, 0.0)
    V[:, 3] = 1.0
    V[:, 4] = X - a
    V[:, 5] = np.where(aft, X - c, 0.0)
    # load weights g(X) for lift, moment about a, hinge moment: loads = int dp g dX
    g = np.stack([np.ones_like(X), -(X - a), -np.where(aft, X - c, 0.0)])  # (3, P)
    n = np.arange(1, n_terms + 1)
    cos_n = np.cos(np.outer(n, th))  # (N, P)
    sin_n = np.sin(np.outer(n, th))
    sin_t = np.sin(th)
    # Glauert coefficients (velocity units, U = 1)
    A0 = (w @ V) / math.pi  # (6,)
    An = -(2.0 / math.pi) * (cos_n * w) @ V  # (N, 6)
    # int gamma g sin(theta) dtheta with gamma = 2 [A0 cot(theta/2) + sum An sin n theta]
    kutta = 2.0 * (g * (1 + np.cos(th))) @ w  # (3,) loads of the cot(theta/2) loading, A0 = 1
    modes = 2.0 * (g * sin_t * w) @ sin_n.T  # (3, N) loads of 2 sin(n theta)
    glauert = np.outer(kutta, A0) + modes @ An  # (3 loads, 6)
    # apparent mass: dphi = 2 sum (c_n / n) sin n theta, c_n = (2/pi) int V sin sin_n
    cn = (2.0 / math.pi) * (sin_n * (w * sin_t)) @ V  # (N, 6)
    dphi = (modes / 2.0) @ (2.0 * cn / n[:, None])  # (3, 6)
    # three-quarter-chord downwash and the deficiency on the Kutta loading
    Q = (w * (1 - np.cos(th))) @ V / math.pi  # (6,)
    total = glauert + 0j
    total[:, 3:] *= s
    total[:, :3] += s * dphi[:, :3]
    total[:, 3:] += s * s * dphi[:, 3:]
    q = Q[:3] + s * Q[3:]
    return total[:, :3] + total[:, 3:] - (1 - C) * np.outer(kutta, q)
