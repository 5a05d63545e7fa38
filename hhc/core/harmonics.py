"""N/rev harmonic analysis of sampled signals and the sampling bound of trigonometric polynomials.

Conventions (``docs/conventions.md``): nondimensional time ``psi = Omega t`` (rad), one
revolution is ``2 pi``; a fixed-frame signal's N/rev harmonic is
``y(psi) ~ y_Nc cos(N psi) + y_Ns sin(N psi)``; harmonic vectors interleave ``(cos, sin)`` per
signal, ``[s1_c, s1_s, s2_c, s2_s, ...]`` (names: :func:`hhc.conventions.harmonic_vector_names`;
the T-matrix block of a complex response: :func:`hhc.conventions.tmatrix_from_response`).
Units are whatever the caller uses; nothing here rescales.

Decisions
---------
* The harmonic analyser is a DFT projection over exactly one revolution: it is exact (to
  round-off) for any harmonic ``m`` with ``m != n_harmonic`` and ``m < steps_per_rev / 2``;
  harmonics ``m = k steps_per_rev +- n_harmonic`` alias onto the estimate.
* All invalid arguments raise :class:`hhc.errors.InputError`, a :class:`ValueError`.
"""

from __future__ import annotations

import math
from numbers import Integral

import numpy as np
from numpy.typing import ArrayLike

from hhc._validation import check_int, check_real
from hhc.core._args import (
    TWO_PI,
    FloatArray,
    harmonic_arg,
    interleave,
    real_array,
)
from hhc.errors import InputError

__all__ = [
    "analyzer_matrix",
    "harmonic_analyzer",
    "per_revolution_harmonics",
    "sampling_error_factor",
    "sliding_harmonics",
]


# --------------------------------------------------------------------------------------------
# harmonic analysis
# --------------------------------------------------------------------------------------------


def _projection_weights(n: int, steps: int, psi0: float) -> tuple[FloatArray, FloatArray]:
    """DFT projection weights so that ``y @ wc``, ``y @ ws`` give the cos/sin coefficients."""
    psi = psi0 + TWO_PI * np.arange(steps) / steps
    if n == 0:
        return np.full(steps, 1.0 / steps), np.zeros(steps)
    return (2.0 / steps) * np.cos(n * psi), (2.0 / steps) * np.sin(n * psi)


def harmonic_analyzer(
    samples: ArrayLike,
    n_harmonic: int,
    steps_per_rev: int,
    axis: int = -1,
    *,
    psi0: float = 0.0,
) -> tuple[FloatArray, FloatArray]:
    """N/rev cosine and sine coefficients of a signal sampled over exactly one revolution.

    Sample ``k`` is taken at azimuth ``psi_k = psi0 + 2 pi k / steps_per_rev`` (rad), and

    ``y_Nc = (2/K) sum_k y_k cos(N psi_k)``, ``y_Ns = (2/K) sum_k y_k sin(N psi_k)``

    with ``K = steps_per_rev`` (for ``N = 0``: ``y_0c`` is the mean and ``y_0s = 0``).  This DFT
    projection is exact to round-off for ``y = mean + sum_m (c_m cos m psi + s_m sin m psi)``
    with all ``m < K/2``; it is not a least-squares fit.

    Parameters
    ----------
    samples : array_like
        Real samples, ``samples.shape[axis] == steps_per_rev``; other axes are batch axes.
        Units are preserved.
    n_harmonic : int
        Harmonic ``N`` (per rev), ``0 <= N < steps_per_rev / 2``.
    steps_per_rev : int
        Samples per revolution ``K >= 1``.
    axis : int, optional
        Axis holding the azimuth samples.
    psi0 : float, optional
        Azimuth of the first sample (rad, fixed-frame reference azimuth).

    Returns
    -------
    cos, sin : ndarray
        Coefficients ``y_Nc``, ``y_Ns`` (units of ``samples``), shape of ``samples`` with
        ``axis`` removed.

    Raises
    ------
    InputError
        If ``steps_per_rev`` is too small for ``n_harmonic``, ``axis`` is out of range, the
        sample count along ``axis`` is not ``steps_per_rev``, or samples are not finite.
    """
    steps = check_int("steps_per_rev", steps_per_rev, 1)
    n = harmonic_arg(n_harmonic, steps)
    phase0 = check_real("psi0", psi0)
    y = real_array("samples", samples)
    if y.ndim == 0:
        raise InputError("samples must have at least one dimension, got a scalar")
    if isinstance(axis, bool) or not isinstance(axis, Integral) or not -y.ndim <= axis < y.ndim:
        raise InputError(
            f"axis must be an integer in [{-y.ndim}, {y.ndim - 1}] for samples of "
            f"shape {y.shape}, got {axis!r}"
        )
    if y.shape[axis] != steps:
        raise InputError(
            f"samples must hold exactly one revolution, steps_per_rev={steps} samples along "
            f"axis {axis}; got {y.shape[axis]} (shape {y.shape})"
        )
    wc, ws = _projection_weights(n, steps, phase0)
    y = np.moveaxis(y, axis, -1)
    return y @ wc, y @ ws


def analyzer_matrix(n_signals: int, n_harmonic: int, steps_per_rev: int) -> FloatArray:
    """The N/rev harmonic analyser of :func:`harmonic_analyzer` as one matrix.

    ``z = A @ y.ravel()`` for one revolution of samples ``y`` of shape
    ``(steps_per_rev, n_signals)`` (sample ``k`` at ``psi_k = 2 pi k / K``) gives the interleaved
    harmonic vector ``[s1_Nc, s1_Ns, s2_Nc, ...]``.

    Parameters
    ----------
    n_signals : int
        Number of signals (columns of a sample row), >= 1.
    n_harmonic : int
        Harmonic ``N`` (per rev), ``1 <= N < steps_per_rev / 2``.
    steps_per_rev : int
        Samples per revolution ``K``.

    Returns
    -------
    numpy.ndarray, shape (2 n_signals, K n_signals)
    """
    steps = check_int("steps_per_rev", steps_per_rev, 1)
    n = harmonic_arg(n_harmonic, steps)
    ns = check_int("n_signals", n_signals, 1)
    wc, ws = _projection_weights(n, steps, 0.0)
    a = np.zeros((2 * ns, steps, ns))
    idx = np.arange(ns)
    a[2 * idx, :, idx] = wc
    a[2 * idx + 1, :, idx] = ws
    return a.reshape(2 * ns, steps * ns)


def _two_d_record(y: ArrayLike, steps: int) -> FloatArray:
    arr = real_array("y", y)
    if arr.ndim != 2:
        raise InputError(
            f"y must be 2-D with shape (n_samples, n_signals), got shape {arr.shape} "
            f"(use y[:, None] for a single signal)"
        )
    if arr.shape[0] < steps:
        raise InputError(
            f"y must hold at least one revolution (steps_per_rev={steps} rows), "
            f"got {arr.shape[0]} rows"
        )
    return arr


def per_revolution_harmonics(
    y: ArrayLike, n_harmonic: int, steps_per_rev: int, *, psi0: float = 0.0
) -> FloatArray:
    """N/rev harmonics of each complete revolution of a multi-signal record.

    Parameters
    ----------
    y : array_like, shape (n_revs * steps_per_rev, n_signals)
        Uniformly sampled record; row ``k`` is at azimuth ``psi0 + 2 pi k / steps_per_rev``.
    n_harmonic : int
        Harmonic ``N``, ``0 <= N < steps_per_rev / 2``.
    steps_per_rev : int
        Samples per revolution.
    psi0 : float, optional
        Azimuth of row 0 (rad).

    Returns
    -------
    ndarray, shape (n_revs, 2 * n_signals)
        Row ``r`` is the harmonic vector of revolution ``r`` (rows ``r K .. r K + K - 1``),
        interleaved ``[s1_c, s1_s, s2_c, s2_s, ...]``, units of ``y``.

    Raises
    ------
    InputError
        If ``y`` is not 2-D, its length is not a positive multiple of ``steps_per_rev``, it is
        not finite, or ``steps_per_rev`` is too small for ``n_harmonic``.
    """
    steps = check_int("steps_per_rev", steps_per_rev, 1)
    n = harmonic_arg(n_harmonic, steps)
    phase0 = check_real("psi0", psi0)
    arr = _two_d_record(y, steps)
    n_rows, n_signals = arr.shape
    if n_rows % steps:
        raise InputError(
            f"y must hold whole revolutions: its length {n_rows} is not a multiple of "
            f"steps_per_rev={steps}"
        )
    wc, ws = _projection_weights(n, steps, phase0)
    revs = arr.reshape(n_rows // steps, steps, n_signals)
    c = np.einsum("rks,k->rs", revs, wc)
    s = np.einsum("rks,k->rs", revs, ws)
    return interleave(c, s)


def _window_sums(w: FloatArray, steps: int) -> FloatArray:
    """Sums of every ``steps``-row window of ``w`` (n, m) -> (n - steps + 1, m).

    Uses cumulative sums restarted every block of ``steps`` rows, so round-off does not grow
    with the record length: window ``i = r K + j`` is ``suffix(block r, j) + prefix(block r+1, j)``.
    """
    n_rows, n_cols = w.shape
    n_blocks = -(-n_rows // steps) + 1
    padded = np.zeros((n_blocks * steps, n_cols))
    padded[:n_rows] = w
    blocks = padded.reshape(n_blocks, steps, n_cols)
    prefix = np.zeros((n_blocks, steps + 1, n_cols))
    np.cumsum(blocks, axis=1, out=prefix[:, 1:])
    totals = prefix[:, steps]
    sums = (totals[:-1, None, :] - prefix[:-1, :steps]) + prefix[1:, :steps]
    return sums.reshape(-1, n_cols)[: n_rows - steps + 1]


def sliding_harmonics(
    y: ArrayLike, n_harmonic: int, steps_per_rev: int, *, psi0: float = 0.0
) -> FloatArray:
    """One-revolution sliding-window N/rev harmonic estimate at every sample.

    Row ``i`` uses samples ``i .. i + K - 1`` (``K = steps_per_rev``), i.e. the revolution that
    ends at sample ``i + K - 1``; the first row is available once the first revolution is
    complete.  Azimuths are absolute, ``psi_k = psi0 + 2 pi k / K``, so a stationary signal gives
    a constant estimate and row ``r K`` equals row ``r`` of :func:`per_revolution_harmonics`.
    Computed with block-restarted cumulative sums (no per-sample loop).

    Parameters
    ----------
    y : array_like, shape (n_samples, n_signals)
        Uniformly sampled record with ``n_samples >= steps_per_rev``.
    n_harmonic : int
        Harmonic ``N``, ``0 <= N < steps_per_rev / 2``.
    steps_per_rev : int
        Samples per revolution.
    psi0 : float, optional
        Azimuth of row 0 (rad).

    Returns
    -------
    ndarray, shape (n_samples - steps_per_rev + 1, 2 * n_signals)
        Interleaved ``[s1_c, s1_s, ...]`` estimates, units of ``y``.

    Raises
    ------
    InputError
        If ``y`` is not 2-D, shorter than one revolution or not finite, or ``steps_per_rev`` is
        too small for ``n_harmonic``.
    """
    steps = check_int("steps_per_rev", steps_per_rev, 1)
    n = harmonic_arg(n_harmonic, steps)
    phase0 = check_real("psi0", psi0)
    arr = _two_d_record(y, steps)
    n_rows, n_signals = arr.shape
    psi = phase0 + TWO_PI * np.arange(n_rows) / steps
    if n == 0:
        wc, ws = np.full(n_rows, 1.0 / steps), np.zeros(n_rows)
    else:
        wc, ws = (2.0 / steps) * np.cos(n * psi), (2.0 / steps) * np.sin(n * psi)
    sums = _window_sums(np.concatenate([arr * wc[:, None], arr * ws[:, None]], axis=1), steps)
    return interleave(sums[:, :n_signals], sums[:, n_signals:])


# --------------------------------------------------------------------------------------------
# peaks of trigonometric polynomials
# --------------------------------------------------------------------------------------------


def sampling_error_factor(degree: int, n_samples: int) -> float:
    """Worst-case ratio of the true peak to the sampled peak of a trigonometric polynomial.

    For any real trigonometric polynomial ``p`` of degree ``D`` and any ``K`` equispaced samples
    ``psi_k = psi0 + 2 pi k / K`` (arbitrary offset ``psi0``) with ``K > 2 D``::

        max_psi |p(psi)| <= max_k |p(psi_k)| / cos(D pi / K)

    Proof: the Bernstein-Szego inequality ``p'^2 + D^2 p^2 <= D^2 ||p||^2`` (Szego 1928; see
    Borwein & Erdelyi, *Polynomials and Polynomial Inequalities*, Sec. 5.1) shows that
    ``theta = arccos(p / ||p||)`` satisfies ``|theta'| <= D``.  With ``p(psi*) = ||p||`` (replace
    ``p`` by ``-p`` if needed) and the nearest sample at most ``pi / K`` away,
    ``p(psi_k) >= ||p|| cos(D pi / K)``.  The bound is attained for ``D = 1`` and even ``K``
    (``cos(psi - pi/K)``) and is sharper than the first-order Bernstein bound
    ``1 / (1 - D pi / K)`` (valid for ``K > D pi``); to leading order it is
    ``1 + (D pi / K)^2 / 2``.

    Use it to tighten sampled limits: enforcing ``|p(psi_k)| <= L / factor`` at the ``K`` samples
    guarantees ``|p(psi)| <= L`` for every ``psi``.

    Parameters
    ----------
    degree : int
        Polynomial degree ``D >= 0`` (``N + 1`` for a blade deflection from N/rev inputs).
    n_samples : int
        Number of equispaced samples per revolution, ``K > 2 D``.

    Returns
    -------
    float
        ``1 / cos(D pi / K) >= 1`` (dimensionless).

    Raises
    ------
    InputError
        If ``degree < 0`` or ``n_samples <= 2 * degree``.
    """
    d = check_int("degree", degree, 0)
    k = check_int("n_samples", n_samples, 1)
    if k <= 2 * d:
        raise InputError(
            f"n_samples must exceed 2*degree = {2 * d} for the bound to exist, got {k}"
        )
    return 1.0 / math.cos(math.pi * d / k)
