"""Peak of a trigonometric polynomial by sampling and safeguarded Newton refinement: an
independent check of :class:`hhc.core.bladeframe.BladePeak` (the package's one steady-peak
evaluator), by a different algorithm (threshold candidates from
:func:`hhc.core.harmonics.sampling_error_factor`, monotone trust-region Newton steps).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hhc.core.harmonics import sampling_error_factor
from hhc.errors import InputError

FloatArray = NDArray[np.float64]
TWO_PI = 2.0 * math.pi
#: Newton iterations (quadratic convergence from <= pi/K away)
_NEWTON_ITERATIONS = 12


def _default_samples(degree: int) -> int:
    return max(32, 8 * degree)


def _trig_eval(
    a: FloatArray, b: FloatArray, orders: FloatArray, psi: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``p, p', p''`` of ``sum_k a_k cos k psi + b_k sin k psi``; a, b (C, D+1), psi (C,)."""
    kp = psi[:, None] * orders
    ck, sk = np.cos(kp), np.sin(kp)
    even = ck * a + sk * b
    f1 = np.sum(orders * (ck * b - sk * a), axis=-1)
    return even.sum(axis=-1), f1, -np.sum(orders * orders * even, axis=-1)


def _trig_peak(a: FloatArray, b: FloatArray, n_samples: int) -> FloatArray:
    """Peak ``|p|`` for flattened coefficient arrays ``a, b`` of shape (B, D+1)."""
    degree = a.shape[-1] - 1
    orders = np.arange(degree + 1, dtype=np.float64)
    spacing = TWO_PI / n_samples
    grid = np.outer(spacing * np.arange(n_samples), orders)
    sampled = np.abs(a @ np.cos(grid).T + b @ np.sin(grid).T)  # (B, K)
    peak = sampled.max(axis=-1)
    # The true peak is within pi/K of a sample whose |p| >= peak * cos(D pi / K) (see
    # sampling_error_factor); refine only from those candidate samples.
    threshold = peak * math.cos(math.pi * degree / n_samples) * (1.0 - 1e-12)
    rows, cols = np.nonzero(sampled >= threshold[:, None])
    a, b = a[rows], b[rows]
    psi = spacing * cols.astype(np.float64)
    f, f1, f2 = _trig_eval(a, b, orders, psi)
    # Maximise g = sgn * p: Newton steps where g'' < 0, otherwise a trust-region ascent step;
    # only increases are accepted, so the result is a value of |p| and >= the sampled peak.
    sgn = np.where(f >= 0.0, 1.0, -1.0)
    g, g1, g2 = sgn * f, sgn * f1, sgn * f2
    trust = np.full_like(psi, spacing)
    for _ in range(_NEWTON_ITERATIONS):
        concave = g2 < 0.0
        step = np.where(concave, -g1 / np.where(concave, g2, -1.0), np.sign(g1) * trust)
        cand = psi + np.clip(step, -trust, trust)
        fc, f1c, f2c = _trig_eval(a, b, orders, cand)
        gc = sgn * fc
        accept = gc >= g
        psi = np.where(accept, cand, psi)
        g = np.where(accept, gc, g)
        g1 = np.where(accept, sgn * f1c, g1)
        g2 = np.where(accept, sgn * f2c, g2)
        trust = np.where(accept, trust, 0.5 * trust)
    np.maximum.at(peak, rows, g)
    return peak


def trig_poly_peak(
    cos_coeffs: ArrayLike, sin_coeffs: ArrayLike, n_samples: int | None = None
) -> FloatArray:
    """Peak ``max_psi |p(psi)|`` of ``p = sum_{k=0}^{D} a_k cos(k psi) + b_k sin(k psi)``.

    Samples ``K`` equispaced points, then refines with safeguarded Newton steps on ``p' = 0``
    from every sample with ``|p(psi_k)| >= cos(D pi / K) max_k |p(psi_k)|`` (by the bound of
    :func:`sampling_error_factor` the global peak lies within ``pi/K`` of one of them).  The
    refinement is monotone: the result is a value of ``|p|`` and at least the sampled peak.
    With the default ``K = max(32, 8 D)`` the start is within ``pi/K`` of the peak, well inside
    Newton's basin, and the result is accurate to ~1e-12 relative.

    Parameters
    ----------
    cos_coeffs, sin_coeffs : array_like, shape (..., D + 1)
        ``a_k`` and ``b_k`` for ``k = 0..D`` (``b_0`` is ignored); broadcastable batch axes.
    n_samples : int, optional
        Initial samples per revolution ``K > 2 D`` (default ``max(32, 8 D)``).

    Returns
    -------
    ndarray
        Peak ``|p|`` with the broadcast batch shape, units of the coefficients.

    Raises
    ------
    InputError
        If the coefficient arrays are scalars, have different last-axis lengths, do not
        broadcast, are not finite, or ``n_samples <= 2 D``.
    """
    a = np.asarray(cos_coeffs, dtype=float)
    b = np.asarray(sin_coeffs, dtype=float)
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise InputError("cos_coeffs and sin_coeffs must be finite")
    if a.ndim == 0 or b.ndim == 0 or a.shape[-1] != b.shape[-1]:
        raise InputError(
            f"cos_coeffs and sin_coeffs must have shape (..., D+1) with equal last axes, "
            f"got {a.shape} and {b.shape}"
        )
    try:
        a, b = np.broadcast_arrays(a, b)
    except ValueError:
        raise InputError(
            f"cos_coeffs {a.shape} and sin_coeffs {b.shape} do not broadcast"
        ) from None
    degree = a.shape[-1] - 1
    k = _default_samples(degree) if n_samples is None else n_samples
    sampling_error_factor(degree, k)  # validates n_samples > 2 D
    batch = a.shape[:-1]
    if math.prod(batch) == 0:
        return np.zeros(batch)
    flat_a = a.reshape(-1, degree + 1)
    flat_b = b.reshape(-1, degree + 1).copy()
    flat_b[:, 0] = 0.0
    return _trig_peak(flat_a, flat_b, int(k)).reshape(batch)
