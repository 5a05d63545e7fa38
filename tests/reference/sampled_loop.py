"""Reference for the sampled-controller loop of hhc.core.simulation: the plain per-step
recursion, every signal formed at every step as the equations read.

Plant (per step j): ``y = C_j x + D_j v + e``, ``x+ = Phi_j x + Gamma_j v + G_air_j a``;
controller (on y in g units): ``v = Ck xi + Dk y / g``, ``xi+ = Ak xi + Bk y / g``; the
algebraic loop through D_j and Dk is solved at every step with ``numpy.linalg.solve``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["sampled_loop"]


def sampled_loop(dp, Ak, Bk, Ck, Dk, x0, air, hub, noise, gref):
    """Outputs Y, actuator positions P and commands V, each (R, K, .), of the closed loop.

    Parameters
    ----------
    dp : hhc.core.discrete.DiscretePlant
        The discretized plant (LTI or periodic).
    Ak, Bk, Ck, Dk : numpy.ndarray
        The discrete controller.
    x0 : numpy.ndarray
        Initial plant state.
    air : numpy.ndarray, shape (R, 6)
        Airload coefficients per revolution.
    hub, noise : numpy.ndarray, shape (R, K, 3)
        Hub-load and noise samples added to the outputs.
    gref : numpy.ndarray, shape (3,)
        The 1 g reference of the outputs.

    Returns
    -------
    tuple of numpy.ndarray
    """
    Phi, Gam, C, D = dp.step_matrices()
    R, K, p = hub.shape
    m = Gam.shape[-1]
    x, xi = np.array(x0, dtype=float), np.zeros(Ak.shape[0])
    Y, P, V = np.empty((R, K, p)), np.empty((R, K, m)), np.empty((R, K, m))
    for r in range(R):
        for j in range(K):
            e = dp.D_air[j] @ air[r] + hub[r, j] + noise[r, j]
            # y = C x + D (Ck xi + Dk y / g) + e  ->  (I - D Dk / g) y = C x + D Ck xi + e
            lhs = np.eye(p) - D[j] @ (Dk / gref[None, :])
            y = np.linalg.solve(lhs, C[j] @ x + D[j] @ (Ck @ xi) + e)
            v = Ck @ xi + Dk @ (y / gref)
            Y[r, j], P[r, j], V[r, j] = y, dp.plant.C_pos @ x, v
            x = Phi[j] @ x + Gam[j] @ v + dp.G_air[j] @ air[r]
            xi = Ak @ xi + Bk @ (y / gref)
    return Y, P, V
