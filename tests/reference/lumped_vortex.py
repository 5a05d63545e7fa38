"""Independent discrete-vortex (lumped-vortex) thin-airfoil solver for a flapped section.

A test oracle for :mod:`hhc.models.flap_aero`, written from the flow-tangency condition with a
method unrelated to Theodorsen's conformal-mapping functions.  Nothing here imports ``hhc``.

The camber line (chord 1, leading edge at x = 0) is cut into panels: ``n_main`` uniform
panels ahead of the hinge x_h and ``n_flap`` behind it (cosine-spaced within each part), so that
the hinge is a panel edge.
Each panel carries a point vortex at its quarter point and a collocation point at its
three-quarter point (the lumped-vortex element, Katz & Plotkin, *Low-Speed Aerodynamics*,
Sec. 11.1; it satisfies the Kutta condition implicitly).  Flow tangency at the collocation
points x_i, in a free stream V = 1::

    sum_j Gamma_j / (2 pi (x_i - xi_j)) = alpha - dz/dx(x_i)

with the flap deflected trailing edge down by eta: dz/dx = -eta aft of the hinge.  Loads
(Kutta-Joukowski on each vortex, rho = V = c = 1, so c_l = 2 sum Gamma):

* lift c_l = 2 sum_j Gamma_j (up positive);
* moment about x_p, nose up positive: c_m = 2 sum_j Gamma_j (x_p - xi_j);
* hinge moment on the flap, trailing edge down positive:
  c_h = -2 sum_{flap} Gamma_j (xi_j - x_h).
"""

from __future__ import annotations

import numpy as np

__all__ = ["lumped_vortex_flap", "lumped_vortex_rotation_lift"]


def _panels(x0: float, x1: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    # cosine spacing: panels cluster at both ends of each part, where the loading is singular
    # (the leading edge's inverse square root, the hinge's logarithm)
    edges = x0 + (x1 - x0) * 0.5 * (1.0 - np.cos(np.linspace(0.0, np.pi, n + 1)))
    h = np.diff(edges)
    return edges[:-1] + 0.25 * h, edges[:-1] + 0.75 * h


def _geometry(chord_fraction: float, panels: int):
    xh = 1.0 - chord_fraction
    n_flap = max(1, int(round(panels * chord_fraction)))
    n_main = max(1, panels - n_flap)
    v1, c1 = _panels(0.0, xh, n_main)
    v2, c2 = _panels(xh, 1.0, n_flap)
    xi = np.concatenate([v1, v2])
    xc = np.concatenate([c1, c2])
    on_flap = np.concatenate([np.zeros(n_main, bool), np.ones(n_flap, bool)])
    A = 1.0 / (2.0 * np.pi * (xc[:, None] - xi[None, :]))
    return xh, xi, xc, on_flap, A


def lumped_vortex_rotation_lift(chord_fraction: float, pitch_axis: float, panels: int = 200):
    """Circulatory (Kutta-Joukowski) lift of the plate pitching and of the flap rotating.

    A section rotating nose up at rate q about x_p moves the point x down at q (x - x_p): the
    air meets it at the extra angle q (x - x_p) / V.  The flap rotating trailing edge down at
    eta_dot about the hinge adds eta_dot (x - x_h) / V aft of the hinge.  Solving flow
    tangency with those angles gives the quasi-steady circulation (the Kutta condition holds
    at every instant) and its lift, per reduced rate q b / V (b = c/2, so q / V = 2 x the
    reduced rate with c = 1).

    Parameters
    ----------
    chord_fraction : float
        Flap chord / chord E.
    pitch_axis : float
        Rotation axis of the pitching plate x_p / c.
    panels : int
        Total number of panels.

    Returns
    -------
    (float, float)
        c_l per alpha_dot b/V and per eta_dot b/V.
    """
    xh, xi, xc, on_flap, A = _geometry(chord_fraction, panels)
    rhs = np.column_stack([2.0 * (xc - pitch_axis), 2.0 * (xc - xh) * on_flap])
    gamma = np.linalg.solve(A, rhs)
    lift = 2.0 * gamma.sum(axis=0)
    return float(lift[0]), float(lift[1])


def lumped_vortex_flap(chord_fraction: float, pitch_axis: float, panels: int = 200) -> dict:
    """Steady lift, moment and hinge-moment derivatives of a flat plate with a plain flap.

    Parameters
    ----------
    chord_fraction : float
        Flap chord / chord E (hinge at x_h = 1 - E).
    pitch_axis : float
        Moment reference x_p / c.
    panels : int
        Total number of panels (split in proportion to the two parts, at least 1 each).

    Returns
    -------
    dict
        ``{"lift": (per alpha, per eta), "moment": (...), "hinge": (...)}`` per radian.
    """
    xh, xi, xc, on_flap, A = _geometry(chord_fraction, panels)
    rhs = np.column_stack([np.ones(xc.size), on_flap.astype(float)])  # alpha = 1; eta = 1
    gamma = np.linalg.solve(A, rhs)
    lift = 2.0 * gamma.sum(axis=0)
    moment = 2.0 * ((pitch_axis - xi)[:, None] * gamma).sum(axis=0)
    hinge = -2.0 * (((xi - xh) * on_flap)[:, None] * gamma).sum(axis=0)
    return {"lift": tuple(lift), "moment": tuple(moment), "hinge": tuple(hinge)}
