"""Momentum-theory inflow gains and blade-element hub and disk loads (a test oracle).

Nothing here imports ``hhc``.  Thesis axes (App. C): x aft, y starboard, z up; psi = 0 aft;
C_M positive nose up (lift over the front of the disk, psi = 180 deg), C_L positive when the
advancing side (psi = 90 deg) lifts; inflow lambda = lambda_0 + r (lambda_c cos psi +
lambda_s sin psi), positive down.

1. **Local (annulus-sector) momentum theory in hover** (Johnson, *Helicopter Theory*, Sec.
   2.4.2 and 3.1): an element dA of the disk carrying thrust dT has dT = 2 rho v^2 dA, so a
   small inflow perturbation dv needs d(dT) = 4 rho v_0 dv dA, i.e. dC_T = 4 lambda_i
   d(lambda) dA / A with dA / A = r dr dpsi / pi.  Integrating the linear inflow over the disk
   gives the load per inflow component; its inverse is the gain matrix, which Pitt and Peters
   (1981) show their model reproduces in axial flight (thesis App. C, last paragraph).
2. **Blade-element hub reactions and disk moments** of given blade lift distributions:
   C_T = sum_q int l_q dr, hub reaction C_M = -e sum_q int l_q dr cos psi_q (thesis
   Eqs. 2.70-2.73), disk moment C_M = -sum_q int r l_q dr cos psi_q (Pitt and Peters).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["blade_element_loads", "local_momentum_gains"]


def local_momentum_gains(lambda_i: float, n_r: int = 64, n_psi: int = 64) -> np.ndarray:
    """Hover inflow gains d[lambda_0, lambda_c, lambda_s] / d[C_T, C_M, C_L] of local momentum
    theory (item 1), by Gauss-Legendre quadrature in r and the trapezoidal rule in psi
    (exact for these trigonometric polynomials)."""
    x, wr = np.polynomial.legendre.leggauss(n_r)
    r, wr = 0.5 * (x + 1), 0.5 * wr
    psi = 2 * math.pi * np.arange(n_psi) / n_psi
    wp = np.full(n_psi, 2 * math.pi / n_psi)
    R, P = np.meshgrid(r, psi, indexing="ij")
    dA = (wr[:, None] * wp[None, :]) * R / math.pi  # dA / A
    shapes = [np.ones_like(R), R * np.cos(P), R * np.sin(P)]  # lambda per component
    weights = [np.ones_like(R), -R * np.cos(P), R * np.sin(P)]  # C_T, C_M, C_L of dC_T
    loads = np.array(
        [[np.sum(4 * lambda_i * s * g * dA) for s in shapes] for g in weights]
    )  # [C_T, C_M, C_L] per unit [lambda_0, lambda_c, lambda_s]
    return np.linalg.inv(loads)


def blade_element_loads(r, w, lift, psi, e: float):
    """Hub-reaction and disk-moment loads of blade lift distributions (item 2).

    Parameters
    ----------
    r, w : numpy.ndarray, shape (P,)
        Span stations r/R and quadrature weights.
    lift : numpy.ndarray, shape (N, P)
        Nondimensional lift per unit span of each blade (sum_q int lift_q dr = C_T).
    psi : numpy.ndarray, shape (N,)
        Blade azimuths [rad].
    e : float
        Hinge offset e/R.

    Returns
    -------
    hub, disk : numpy.ndarray, shape (3,)
        [C_T, C_M, C_L] with the moments from e x root shear and from the disk loading.
    """
    shear = lift @ w
    moment = lift @ (w * r)
    ct = shear.sum()
    hub = np.array([ct, -e * np.sum(shear * np.cos(psi)), e * np.sum(shear * np.sin(psi))])
    disk = np.array([ct, -np.sum(moment * np.cos(psi)), np.sum(moment * np.sin(psi))])
    return hub, disk
