"""Closed-form reference for a second-order servo driven by held commands (a test oracle).

Each fixed-frame MBC channel of an actuator is ``y'' = w^2 (u - y) - 2 zeta w y'`` (psi time,
w per rev), the command ``u`` held constant over each of the K steps of a revolution.  Over a
step from ``(y0, r0)`` the underdamped oscillator's textbook solution is, with
``a = zeta w``, ``w_d = w sqrt(1 - zeta^2)`` and ``e = y0 - u``::

    y(tau) = u + exp(-a tau) (e cos w_d tau + (r0 + a e) / w_d sin w_d tau)
    y'(tau) = exp(-a tau) (r0 cos w_d tau - (w^2 e + a r0) / w_d sin w_d tau)

Nothing here imports ``hhc``: it checks the matrix-exponential maps and the bounds built on them.
The blade deflection is ``delta_q = x_0 + x_c cos psi_q + x_s sin psi_q`` of the three channels
(``psi_q = psi + 2 pi q / N_b``).
"""

from __future__ import annotations

import math

import numpy as np


def step_response(y0, r0, u, tau, w: float, zeta: float):
    """Position and rate after ``tau`` [rad] from ``(y0, r0)`` under the held command ``u``
    (arrays broadcast; ``zeta < 1``)."""
    a, wd = zeta * w, w * math.sqrt(1.0 - zeta**2)
    e = y0 - u
    ex, c, s = np.exp(-a * tau), np.cos(wd * tau), np.sin(wd * tau)
    y = u + ex * (e * c + (r0 + a * e) / wd * s)
    r = ex * (r0 * c - (w**2 * e + a * r0) / wd * s)
    return y, r


def held_response(commands, K: int, w: float, zeta: float, points: int, y0=None, r0=None):
    """Positions, rates and accelerations at ``points`` instants of every step.

    Parameters
    ----------
    commands : array_like, shape (S, m)
        The held command of each of S steps (any unit).
    K : int
        Steps per revolution (step ``h = 2 pi / K``).
    w, zeta : float
        Servo natural frequency [per rev] and damping ratio (< 1).
    points : int
        Instants ``tau_i = i h / points`` per step.
    y0, r0 : array_like, shape (m,), optional
        Initial position and rate (default rest).

    Returns
    -------
    Y, Yd, Ydd : numpy.ndarray, shape (S, points, m)
    """
    u = np.asarray(commands, dtype=float)
    S, m = u.shape
    h = 2 * math.pi / K
    tau = h * np.arange(points) / points
    y = np.zeros(m) if y0 is None else np.asarray(y0, dtype=float).copy()
    r = np.zeros(m) if r0 is None else np.asarray(r0, dtype=float).copy()
    Y, Yd = np.empty((S, points, m)), np.empty((S, points, m))
    for j in range(S):
        Y[j], Yd[j] = step_response(y[None], r[None], u[j][None], tau[:, None], w, zeta)
        y, r = step_response(y, r, u[j], h, w, zeta)
    Ydd = w**2 * (u[:, None, :] - Y) - 2 * zeta * w * Yd
    return Y, Yd, Ydd


def blade_deflection(Y, Yd, Ydd, K: int, n_blades: int, trim=(0.0, 0.0, 0.0)):
    """Blade deflections (n_blades, S, points) at the instants of :func:`held_response` (three
    channels x_0, x_c, x_s, time from psi = 0), and the largest |second derivative|."""
    S, points, _ = Y.shape
    h = 2 * math.pi / K
    psi = (np.arange(S)[:, None] + np.arange(points)[None, :] / points) * h
    x0, xc, xs = (Y[..., i] + trim[i] for i in range(3))
    d, d2 = [], []
    for q in range(n_blades):
        p = psi + 2 * math.pi * q / n_blades
        c, s = np.cos(p), np.sin(p)
        d.append(x0 + xc * c + xs * s)
        d2.append(
            Ydd[..., 0]
            + (Ydd[..., 1] - xc) * c
            + (Ydd[..., 2] - xs) * s
            - 2 * Yd[..., 1] * s
            + 2 * Yd[..., 2] * c
        )
    return np.array(d), float(np.max(np.abs(d2)))
