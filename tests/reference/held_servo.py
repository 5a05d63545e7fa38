"""Closed-form steady response of a second-order servo to a held N/rev phasor (test reference).

The servo ``y'' + 2 zeta w y' + w^2 y = w^2 u`` with ``u = e^{jN t_j}`` held on each step
``[t_j, t_j + h)``, h = 2 pi / K.  On a step ``y = u_j + c1 e^{l1 tau} + c2 e^{l2 tau}``
(l1, l2 the servo's poles); the steady response is quasi-periodic, ``y(t + h) = e^{jNh} y(t)``,
so continuity of y and y' across a step gives two linear equations for c1, c2.  Independent
of hhc.core.intersample (no matrix exponential, no discretization).
"""

from __future__ import annotations

import cmath
import math

import numpy as np

__all__ = ["held_servo_ripples"]


def held_servo_ripples(w: float, zeta: float, N: int, K: int, points: int):
    """``(sup |rho - 1|, sup |alpha - 1|)`` over ``points + 1`` instants of a step (both ends).

    rho, alpha: the rate and acceleration at ``t_j + tau`` over their steady N/rev values of
    the position at the samples, ``jN g0 e^{jN tau}`` and ``-N^2 g0 e^{jN tau}``.
    """
    h = 2 * math.pi / K
    s = cmath.sqrt(zeta**2 - 1.0 + 0j)
    l1, l2 = w * (-zeta + s), w * (-zeta - s)
    z = cmath.exp(1j * N * h)
    e1, e2 = cmath.exp(l1 * h), cmath.exp(l2 * h)
    # y_0(h) = z y_0(0), y_0'(h) = z y_0'(0) with u_0 = 1
    M = np.array([[e1 - z, e2 - z], [l1 * (e1 - z), l2 * (e2 - z)]])
    c1, c2 = np.linalg.solve(M, np.array([z - 1.0, 0.0]))
    g0 = 1.0 + c1 + c2
    tau = h * np.arange(points + 1) / points
    E1, E2 = np.exp(l1 * tau), np.exp(l2 * tau)
    rate = l1 * c1 * E1 + l2 * c2 * E2
    acc = l1**2 * c1 * E1 + l2**2 * c2 * E2
    ph = np.exp(-1j * N * tau)
    rho = rate * ph / (1j * N * g0)
    alpha = acc * ph / (-(N**2) * g0)
    return float(np.abs(rho - 1).max()), float(np.abs(alpha - 1).max())
