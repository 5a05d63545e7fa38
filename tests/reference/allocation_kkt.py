"""KKT check of an allocation increment, written from the blade-frame physics: an independent
verification of :class:`hhc.controllers.allocation.FlapLimitedAllocator`'s answers (neither
its cvxpy statement nor its compiled data are used).

Every limit of the allocation is a convex function of the increment ``du`` of the form

    g(du) = a' du + sum_k c_k |M_k du + m_k| - bound <= 0,     c_k >= 0,

(a sampled deflection row, ``a`` the blade deflection at one azimuth, with the hold ripple's
amplitude terms; or the cone form's sum of the blade (N-1), N, (N+1)/rev amplitudes ``|C_k
S_g v|``), and the cost is ``J = |Wz^1/2 (z + T du)|^2 + (u + du)' Wu (u + du) + du' Wdu du``.
``du`` is optimal iff it is feasible and ``grad J + sum_i mu_i d_i = 0`` for some ``mu_i >= 0``
on the binding limits and subgradients ``d_i``: ``a + sum_k c_k M_k' w_k / |w_k|`` where the
amplitude ``w_k = M_k du + m_k`` is nonzero, plus ``c_k M_k' y_k`` with ``|y_k| <= 1`` where it
is zero (the apex).  The multipliers are found by nonnegative least squares (no apex) or
least squares over ``(mu, mu y)`` (then checked), and the residual is reported.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import nnls

from hhc.core.bladeframe import (
    blade_deflection_matrix,
    blade_trim_deflection,
    rotating_frame_matrix,
)
from hhc.core.harmonics import sampling_error_factor

#: a limit within this (relative to max(1, bound)) of binding, an amplitude below this, counts
ACTIVE = 1e-9


def limits(alloc, u):
    """The allocation's limits as ``(a, [(c_k, M_k, m_k)], bound)`` over du, from the
    allocator's public settings (groups, constraint form, N_b, N, n_azimuth, tighten)."""
    n = alloc.n_inputs
    amp = np.asarray(rotating_frame_matrix(), dtype=float)
    maps = [amp[0:2], amp[2:4], amp[4:6]]
    out = []
    for g in alloc.groups:
        S = np.zeros((6, n))
        S[np.arange(6), list(g.indices)] = 1.0
        if alloc.constraint == "sampled":
            psi = 2.0 * np.pi * np.arange(alloc.n_azimuth) / alloc.n_azimuth
            c_f = (
                sampling_error_factor(alloc.n_harmonic + 1, alloc.n_azimuth)
                if alloc.tighten
                else 1.0
            )
            trim = blade_trim_deflection(*g.trim_deg, psi)
            rip = [(g.ripple / c_f, cm @ S, cm @ S @ u) for cm in maps] if g.ripple > 0 else []
            for q in range(alloc.n_blades):
                rows = np.asarray(
                    blade_deflection_matrix(alloc.n_blades, alloc.n_harmonic, psi, blade=q)
                )
                for r, tr in zip(rows @ S, trim, strict=True):
                    for sign in (1.0, -1.0):
                        out.append((sign * r, rip, g.limit_deg / c_f - sign * (r @ u + tr)))
                    if g.rate_limit_deg is not None:
                        for sign in (1.0, -1.0):
                            out.append((sign * r, [], g.rate_limit_deg / c_f))
        else:
            bound = (g.limit_deg - g.trim_peak_deg) / (1.0 + g.ripple)
            out.append((np.zeros(n), [(1.0, cm @ S, cm @ S @ u) for cm in maps], bound))
            if g.rate_limit_deg is not None:
                out.append(
                    (np.zeros(n), [(1.0, cm @ S, np.zeros(2)) for cm in maps], g.rate_limit_deg)
                )
    return out


def kkt_residuals(alloc, du, z, u, T) -> dict:
    """Residuals of the KKT conditions at ``du``: ``primal`` (largest limit violation),
    ``stationarity`` (relative to |grad J|), ``dual`` (largest ``|y_k| - 1`` excess or
    negative multiplier, relative to the largest multiplier); all <= ~1e-10 for an exact
    optimum."""
    du, z, u, T = (np.asarray(x, dtype=float) for x in (du, z, u, T))
    grad = 2.0 * (T.T @ alloc.Wz @ (z + T @ du) + alloc.Wu @ (u + du) + alloc.Wdu @ du)
    cols, apex_cols, primal = [], [], 0.0
    for a, terms, bound in limits(alloc, u):
        ws = [Mk @ du + mk for _, Mk, mk in terms]
        g = a @ du + sum(
            c * float(np.linalg.norm(w)) for (c, _, _), w in zip(terms, ws, strict=True)
        )
        primal = max(primal, g - bound)
        if g < bound - ACTIVE * max(1.0, abs(bound)):
            continue
        d = a.copy()
        apex = []
        for (c, Mk, _), w in zip(terms, ws, strict=True):
            nw = float(np.linalg.norm(w))
            if nw > ACTIVE:
                d = d + c * (Mk.T @ w) / nw
            elif c > 0:
                apex.append(c * Mk.T)
        cols.append(d)
        apex_cols.append(apex)
    scale = max(1.0, float(np.linalg.norm(grad)))
    if not cols:
        return {"primal": primal, "stationarity": float(np.linalg.norm(grad)) / scale, "dual": 0.0}
    D = np.column_stack(cols)
    if not any(apex_cols):
        mu, res = nnls(D, -grad)
        return {"primal": primal, "stationarity": res / scale, "dual": 0.0}
    blocks = [D] + [blk for apex in apex_cols for blk in apex]
    sol, *_ = np.linalg.lstsq(np.column_stack(blocks), -grad, rcond=None)
    res = float(np.linalg.norm(np.column_stack(blocks) @ sol + grad))
    mu = sol[: D.shape[1]]
    eta = sol[D.shape[1] :].reshape(-1, 2)
    owner = np.concatenate([[i] * len(apex) for i, apex in enumerate(apex_cols)]).astype(int)
    mu_scale = max(1.0, float(np.abs(mu).max()))
    dual = max(
        float(-mu.min()),
        float(np.max(np.linalg.norm(eta, axis=1) - mu[owner], initial=-math.inf)),
    )
    return {"primal": primal, "stationarity": res / scale, "dual": dual / mu_scale}
