"""N/rev harmonic analysis, MBC transforms and the blade-frame map of fixed-frame inputs.

All conventions follow ``docs/conventions.md``:

* Nondimensional time ``psi = Omega t`` (rad); one revolution is ``2 pi``.  Blade ``q = 0..N-1``
  sits at ``psi_q = psi + 2 pi q / N`` where ``psi`` is the fixed-frame reference azimuth.
* A fixed-frame signal's N/rev harmonic is ``y(psi) ~ y_Nc cos(N psi) + y_Ns sin(N psi)``.
  Harmonic vectors interleave ``(cos, sin)`` per signal: ``[s1_c, s1_s, s2_c, s2_s, ...]``.
* A complex frequency response ``g = g_r + j g_i`` at ``N/rev`` maps to the real block
  ``[[g_r, g_i], [-g_i, g_r]]`` so that ``z = z0 + T u``.
* Blade ``q`` deflection: ``delta_q(psi) = x_0(psi) + x_c(psi) cos psi_q + x_s(psi) sin psi_q``
  with each fixed-frame input ``x(psi) = x_trim + x_Nc cos(N psi) + x_Ns sin(N psi)``.

The six-vector of one actuator's N/rev inputs is always ordered
``u6 = [x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns]`` and a trim triple is ``(x0, xc, xs)``.
Units are whatever the caller uses (degrees for user-facing inputs); nothing here rescales.

Decisions
---------
* ``n_blades >= 3`` is required everywhere.  The MBC expansion keeps only ``(x_0, x_c, x_s)``;
  for ``N <= 2`` the summation operators of thesis Eq. B.1-B.3 are not a left inverse of the
  expansion (``sum_q cos 2 psi_q != 0``), so the round trip would silently be wrong.
* ``n_harmonic`` (the fixed-frame harmonic ``N``) is independent of ``n_blades``.  For
  ``n_harmonic % n_blades == 0`` (the usual b/rev HHC) every blade sees the same history in its
  own azimuth; otherwise blade ``q`` sees the blade-0 history with each ``(Nc, Ns)`` pair rotated
  by ``2 pi q N / n_blades``.  Functions taking a ``blade`` argument handle this, and
  :func:`peak_blade_deflection` maximises over all blades.
* The harmonic analyser is a DFT projection over exactly one revolution: it is exact (to
  round-off) for any harmonic ``m`` with ``m != n_harmonic`` and ``m < steps_per_rev / 2``;
  harmonics ``m = k steps_per_rev +- n_harmonic`` alias onto the estimate.
* All invalid arguments raise :class:`HarmonicsError`, a :class:`ValueError`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from numbers import Integral, Real

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "HarmonicsError",
    "blade_deflection_histories",
    "blade_deflection_matrix",
    "blade_trim_deflection",
    "blades_to_mbc",
    "harmonic_analyzer",
    "harmonic_vector_names",
    "mbc_to_blades",
    "peak_blade_deflection",
    "per_revolution_harmonics",
    "rotating_frame_components",
    "rotating_frame_matrix",
    "sampling_error_factor",
    "sliding_harmonics",
    "tmatrix_from_response",
    "trig_poly_peak",
]

FloatArray = NDArray[np.float64]

TWO_PI = 2.0 * np.pi

#: Newton iterations used by :func:`trig_poly_peak` (quadratic convergence from <= pi/K away).
_NEWTON_ITERATIONS = 12


class HarmonicsError(ValueError):
    """Invalid argument passed to a function of :mod:`hhc.harmonics`."""


# --------------------------------------------------------------------------------------------
# argument validation
# --------------------------------------------------------------------------------------------


def _int_arg(name: str, value: object, minimum: int) -> int:
    """Return ``value`` as ``int``, requiring an integer ``>= minimum``."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise HarmonicsError(f"{name} must be an integer >= {minimum}, got {value!r}")
    value = int(value)
    if value < minimum:
        raise HarmonicsError(f"{name} must be an integer >= {minimum}, got {value}")
    return value


def _n_blades_arg(n_blades: object) -> int:
    if isinstance(n_blades, bool) or not isinstance(n_blades, Integral) or int(n_blades) < 3:
        raise HarmonicsError(
            f"n_blades must be an integer >= 3 (MBC with x_0, x_c, x_s only is invertible "
            f"for N >= 3), got {n_blades!r}"
        )
    return int(n_blades)


def _harmonic_arg(n_harmonic: object, steps_per_rev: int) -> int:
    """Validate ``0 <= n_harmonic < steps_per_rev / 2``."""
    n = _int_arg("n_harmonic", n_harmonic, 0)
    if 2 * n >= steps_per_rev:
        raise HarmonicsError(
            f"steps_per_rev={steps_per_rev} is too small for n_harmonic={n}: need "
            f"0 <= n_harmonic < steps_per_rev/2, i.e. steps_per_rev >= {2 * n + 1}"
        )
    return n


def _real_array(name: str, value: ArrayLike) -> FloatArray:
    """Convert to a finite float64 array or raise :class:`HarmonicsError`."""
    if np.iscomplexobj(value):
        raise HarmonicsError(f"{name} must be real-valued, got a complex array")
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise HarmonicsError(f"{name} must be a real numeric array: {exc}") from None
    if not np.all(np.isfinite(arr)):
        raise HarmonicsError(f"{name} must be finite (no NaN or inf)")
    return arr


def _real_scalar(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise HarmonicsError(f"{name} must be a finite real number, got {value!r}")
    return float(value)


def _vector_arg(name: str, value: ArrayLike, length: int, layout: str) -> FloatArray:
    """Finite array whose last axis has ``length`` entries (leading axes are batch axes)."""
    arr = _real_array(name, value)
    if arr.ndim == 0 or arr.shape[-1] != length:
        raise HarmonicsError(
            f"{name} must have shape (..., {length}) ordered {layout}, got shape {arr.shape}"
        )
    return arr


def _u6_arg(u6: ArrayLike) -> FloatArray:
    return _vector_arg("u6", u6, 6, "[x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns]")


def _trim_arg(trim: ArrayLike) -> FloatArray:
    return _vector_arg("trim", trim, 3, "(x0, xc, xs)")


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
    HarmonicsError
        If ``steps_per_rev`` is too small for ``n_harmonic``, ``axis`` is out of range, the
        sample count along ``axis`` is not ``steps_per_rev``, or samples are not finite.
    """
    steps = _int_arg("steps_per_rev", steps_per_rev, 1)
    n = _harmonic_arg(n_harmonic, steps)
    phase0 = _real_scalar("psi0", psi0)
    y = _real_array("samples", samples)
    if y.ndim == 0:
        raise HarmonicsError("samples must have at least one dimension, got a scalar")
    if isinstance(axis, bool) or not isinstance(axis, Integral) or not -y.ndim <= axis < y.ndim:
        raise HarmonicsError(
            f"axis must be an integer in [{-y.ndim}, {y.ndim - 1}] for samples of "
            f"shape {y.shape}, got {axis!r}"
        )
    if y.shape[axis] != steps:
        raise HarmonicsError(
            f"samples must hold exactly one revolution, steps_per_rev={steps} samples along "
            f"axis {axis}; got {y.shape[axis]} (shape {y.shape})"
        )
    wc, ws = _projection_weights(n, steps, phase0)
    y = np.moveaxis(y, axis, -1)
    return y @ wc, y @ ws


def _two_d_record(y: ArrayLike, steps: int) -> FloatArray:
    arr = _real_array("y", y)
    if arr.ndim != 2:
        raise HarmonicsError(
            f"y must be 2-D with shape (n_samples, n_signals), got shape {arr.shape} "
            f"(use y[:, None] for a single signal)"
        )
    if arr.shape[0] < steps:
        raise HarmonicsError(
            f"y must hold at least one revolution (steps_per_rev={steps} rows), "
            f"got {arr.shape[0]} rows"
        )
    return arr


def _interleave(c: FloatArray, s: FloatArray) -> FloatArray:
    """Stack ``(..., n)`` cos and sin arrays to ``(..., 2n)`` ordered ``[c1, s1, c2, s2, ...]``."""
    both = np.stack([c, s], axis=-1)
    return both.reshape(both.shape[:-2] + (2 * both.shape[-2],))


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
    HarmonicsError
        If ``y`` is not 2-D, its length is not a positive multiple of ``steps_per_rev``, it is
        not finite, or ``steps_per_rev`` is too small for ``n_harmonic``.
    """
    steps = _int_arg("steps_per_rev", steps_per_rev, 1)
    n = _harmonic_arg(n_harmonic, steps)
    phase0 = _real_scalar("psi0", psi0)
    arr = _two_d_record(y, steps)
    n_rows, n_signals = arr.shape
    if n_rows % steps:
        raise HarmonicsError(
            f"y must hold whole revolutions: its length {n_rows} is not a multiple of "
            f"steps_per_rev={steps}"
        )
    wc, ws = _projection_weights(n, steps, phase0)
    revs = arr.reshape(n_rows // steps, steps, n_signals)
    c = np.einsum("rks,k->rs", revs, wc)
    s = np.einsum("rks,k->rs", revs, ws)
    return _interleave(c, s)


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
    HarmonicsError
        If ``y`` is not 2-D, shorter than one revolution or not finite, or ``steps_per_rev`` is
        too small for ``n_harmonic``.
    """
    steps = _int_arg("steps_per_rev", steps_per_rev, 1)
    n = _harmonic_arg(n_harmonic, steps)
    phase0 = _real_scalar("psi0", psi0)
    arr = _two_d_record(y, steps)
    n_rows, n_signals = arr.shape
    psi = phase0 + TWO_PI * np.arange(n_rows) / steps
    if n == 0:
        wc, ws = np.full(n_rows, 1.0 / steps), np.zeros(n_rows)
    else:
        wc, ws = (2.0 / steps) * np.cos(n * psi), (2.0 / steps) * np.sin(n * psi)
    sums = _window_sums(np.concatenate([arr * wc[:, None], arr * ws[:, None]], axis=1), steps)
    return _interleave(sums[:, :n_signals], sums[:, n_signals:])


def harmonic_vector_names(signals: Sequence[str], n_harmonic: int) -> list[str]:
    """Names of an interleaved harmonic vector, e.g. ``['CT_3c', 'CT_3s', 'CM_3c', ...]``.

    Parameters
    ----------
    signals : sequence of str
        Signal names in vector order (e.g. ``['CT', 'CM', 'CL']`` or ``['theta_0', 'eta_c']``).
    n_harmonic : int
        Harmonic ``N >= 1``.

    Returns
    -------
    list of str
        ``[f'{s}_{N}c', f'{s}_{N}s']`` for each signal ``s``.

    Raises
    ------
    HarmonicsError
        If ``signals`` is a bare string or contains non-strings, or ``n_harmonic < 1``.
    """
    n = _int_arg("n_harmonic", n_harmonic, 1)
    if isinstance(signals, str) or not all(isinstance(s, str) for s in signals):
        raise HarmonicsError(
            f"signals must be a sequence of str names (not a single string), got {signals!r}"
        )
    return [f"{s}_{n}{part}" for s in signals for part in ("c", "s")]


def tmatrix_from_response(G: ArrayLike) -> FloatArray:
    """Real T-matrix of the N/rev harmonic map from a complex frequency response.

    Each entry ``g = G_ij(j N) = g_r + j g_i`` becomes the block ``[[g_r, g_i], [-g_i, g_r]]``,
    so that harmonic vectors ``z = [y_Nc, y_Ns, ...]``, ``u = [x_Nc, x_Ns, ...]`` satisfy
    ``z = T u`` in steady state (input ``x_Nc cos N psi + x_Ns sin N psi``).

    Parameters
    ----------
    G : array_like, shape (..., p, m)
        Complex frequency response (output units per input unit) at ``N/rev``; leading axes
        are batch axes.

    Returns
    -------
    ndarray, shape (..., 2p, 2m)
        Real T-matrix.

    Raises
    ------
    HarmonicsError
        If ``G`` has fewer than 2 dimensions or non-finite entries.
    """
    try:
        g = np.asarray(G, dtype=np.complex128)
    except (TypeError, ValueError) as exc:
        raise HarmonicsError(f"G must be a numeric (complex) array: {exc}") from None
    if g.ndim < 2:
        raise HarmonicsError(f"G must have shape (..., p, m) with ndim >= 2, got shape {g.shape}")
    if not np.all(np.isfinite(g)):
        raise HarmonicsError("G must be finite (no NaN or inf)")
    *batch, p, m = g.shape
    t = np.empty((*batch, p, 2, m, 2))
    t[..., :, 0, :, 0] = g.real
    t[..., :, 0, :, 1] = g.imag
    t[..., :, 1, :, 0] = -g.imag
    t[..., :, 1, :, 1] = g.real
    return t.reshape(*batch, 2 * p, 2 * m)


# --------------------------------------------------------------------------------------------
# multiblade coordinates
# --------------------------------------------------------------------------------------------


def _blade_offsets(n_blades: int, ndim: int) -> FloatArray:
    """``2 pi q / N`` for ``q = 0..N-1``, shaped ``(N, 1, ..., 1)`` with ``ndim`` trailing ones."""
    return (TWO_PI * np.arange(n_blades) / n_blades).reshape((n_blades,) + (1,) * ndim)


def mbc_to_blades(
    x0: ArrayLike, xc: ArrayLike, xs: ArrayLike, psi: ArrayLike, n_blades: int
) -> FloatArray:
    """Blade-frame values from multiblade (fixed-frame) coordinates.

    ``x_q = x0 + xc cos psi_q + xs sin psi_q`` with ``psi_q = psi + 2 pi q / N``.

    Parameters
    ----------
    x0, xc, xs : array_like
        Collective, cosine and sine MBC coordinates (any units), mutually broadcastable with
        ``psi``.
    psi : array_like
        Fixed-frame reference azimuth (rad), i.e. the azimuth of blade 0.
    n_blades : int
        Number of blades ``N >= 3``.

    Returns
    -------
    ndarray, shape (n_blades, *broadcast_shape)
        ``x_q`` for each blade ``q``.

    Raises
    ------
    HarmonicsError
        If ``n_blades < 3``, the inputs do not broadcast, or any input is not finite.
    """
    nb = _n_blades_arg(n_blades)
    arrs = [_real_array(name, v) for name, v in (("x0", x0), ("xc", xc), ("xs", xs), ("psi", psi))]
    try:
        a0, ac, as_, ps = np.broadcast_arrays(*arrs)
    except ValueError:
        shapes = ", ".join(str(a.shape) for a in arrs)
        raise HarmonicsError(f"x0, xc, xs, psi must broadcast together, got {shapes}") from None
    psi_q = ps[None] + _blade_offsets(nb, ps.ndim)
    return a0[None] + ac[None] * np.cos(psi_q) + as_[None] * np.sin(psi_q)


def blades_to_mbc(
    xq: ArrayLike, psi: ArrayLike, n_blades: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Multiblade coordinates from blade values (thesis Eq. B.1-B.3).

    ``x0 = (1/N) sum_q x_q``, ``xc = (2/N) sum_q x_q cos psi_q``,
    ``xs = (2/N) sum_q x_q sin psi_q``.  For ``N >= 3`` this is the exact left inverse of
    :func:`mbc_to_blades` (reactionless/differential modes are dropped, thesis B.5).

    Parameters
    ----------
    xq : array_like, shape (n_blades, ...)
        Blade values, axis 0 indexed by blade ``q``.
    psi : array_like
        Fixed-frame reference azimuth (rad), broadcastable with ``xq.shape[1:]``.
    n_blades : int
        Number of blades ``N >= 3``.

    Returns
    -------
    x0, xc, xs : ndarray
        MBC coordinates, shape ``broadcast(xq.shape[1:], psi.shape)``, units of ``xq``.

    Raises
    ------
    HarmonicsError
        If ``n_blades < 3``, ``xq.shape[0] != n_blades``, shapes do not broadcast, or an input
        is not finite.
    """
    nb = _n_blades_arg(n_blades)
    x = _real_array("xq", xq)
    ps = _real_array("psi", psi)
    if x.ndim == 0 or x.shape[0] != nb:
        raise HarmonicsError(
            f"xq must have shape (n_blades={nb}, ...) with blades on axis 0, got shape {x.shape}"
        )
    try:
        base = np.broadcast_shapes(x.shape[1:], ps.shape)
    except ValueError:
        raise HarmonicsError(
            f"psi of shape {ps.shape} does not broadcast with xq.shape[1:] = {x.shape[1:]}"
        ) from None
    x = np.broadcast_to(x, (nb, *base))
    psi_q = np.broadcast_to(ps, base)[None] + _blade_offsets(nb, len(base))
    x0 = x.mean(axis=0)
    xc = (2.0 / nb) * np.sum(x * np.cos(psi_q), axis=0)
    xs = (2.0 / nb) * np.sum(x * np.sin(psi_q), axis=0)
    return x0, xc, xs


# --------------------------------------------------------------------------------------------
# blade-frame map of fixed-frame N/rev inputs
# --------------------------------------------------------------------------------------------


def _blade_arg(blade: object, n_blades: int) -> int:
    if isinstance(blade, bool) or not isinstance(blade, Integral) or not 0 <= blade < n_blades:
        raise HarmonicsError(f"blade must be an integer in [0, {n_blades - 1}], got {blade!r}")
    return int(blade)


def _blade_phase(n_blades: int, n_harmonic: int, blade: int) -> float:
    """Phase lag ``alpha_q = 2 pi q N / n_blades`` (mod 2 pi) of blade ``q``'s N/rev inputs."""
    return TWO_PI * ((blade * n_harmonic) % n_blades) / n_blades


def _rotate_pairs(u6: FloatArray, alpha: ArrayLike) -> FloatArray:
    """Rotate each ``(Nc, Ns)`` pair so that ``c' + j s' = (c + j s) exp(j alpha)``.

    Blade ``q`` in its own azimuth sees the blade-0 history of ``_rotate_pairs(u6, alpha_q)``.
    """
    alpha = np.asarray(alpha, dtype=np.float64)[..., None]
    c, s = u6[..., 0::2], u6[..., 1::2]
    ca, sa = np.cos(alpha), np.sin(alpha)
    return _interleave(c * ca - s * sa, c * sa + s * ca)


def blade_deflection_matrix(
    n_blades: int, n_harmonic: int, psi: ArrayLike, blade: int = 0
) -> FloatArray:
    """Linear map from one actuator's N/rev MBC inputs to a blade's deflection.

    ``delta_q(psi_q) = H(psi_q) @ u6 + blade_trim_deflection(trim, psi_q)`` with
    ``u6 = [x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns]``, evaluated at the blade's own azimuth
    ``psi_q``.  With ``theta = N psi_q - alpha_q`` (``alpha_q = 2 pi q N / n_blades``, which is
    ``N`` times the fixed-frame reference azimuth ``psi_q - 2 pi q / n_blades``):

    ``H = [cos th, sin th, cos th cos psi_q, sin th cos psi_q, cos th sin psi_q, sin th sin psi_q]``
    (``th = theta``).

    For ``n_harmonic % n_blades == 0`` ``alpha_q = 0``: every blade sees the same history.

    Parameters
    ----------
    n_blades : int
        Number of blades ``>= 3``.
    n_harmonic : int
        Fixed-frame input harmonic ``N >= 1`` (per rev).
    psi : array_like
        Blade azimuth ``psi_q`` (rad, blade frame), any shape.
    blade : int, optional
        Blade index ``q`` in ``[0, n_blades - 1]``; default blade 0 (``psi_0 = psi``).

    Returns
    -------
    ndarray, shape (*psi.shape, 6)
        ``H``, deflection (units of the inputs, degrees for flaps) per unit input.

    Raises
    ------
    HarmonicsError
        If ``n_blades < 3``, ``n_harmonic < 1``, ``blade`` is out of range or ``psi`` is not
        finite.
    """
    nb = _n_blades_arg(n_blades)
    n = _int_arg("n_harmonic", n_harmonic, 1)
    q = _blade_arg(blade, nb)
    phi = _real_array("psi", psi)
    theta = n * phi - _blade_phase(nb, n, q)
    cn, sn = np.cos(theta), np.sin(theta)
    c1, s1 = np.cos(phi), np.sin(phi)
    return np.stack([cn, sn, cn * c1, sn * c1, cn * s1, sn * s1], axis=-1)


def blade_trim_deflection(
    trim_0: ArrayLike, trim_c: ArrayLike, trim_s: ArrayLike, psi: ArrayLike
) -> FloatArray:
    """Steady (trim) part of a blade deflection, ``trim_0 + trim_c cos psi + trim_s sin psi``.

    Identical for every blade when ``psi`` is the blade's own azimuth ``psi_q``.

    Parameters
    ----------
    trim_0, trim_c, trim_s : array_like
        Trim MBC inputs (collective, cosine, sine), e.g. degrees; broadcastable with ``psi``.
    psi : array_like
        Blade azimuth (rad, blade frame).

    Returns
    -------
    ndarray
        Trim deflection, broadcast shape, units of the inputs.

    Raises
    ------
    HarmonicsError
        If inputs are not finite or do not broadcast.
    """
    arrs = [
        _real_array(name, v)
        for name, v in (("trim_0", trim_0), ("trim_c", trim_c), ("trim_s", trim_s), ("psi", psi))
    ]
    try:
        t0, tc, ts, phi = np.broadcast_arrays(*arrs)
    except ValueError:
        shapes = ", ".join(str(a.shape) for a in arrs)
        raise HarmonicsError(
            f"trim_0, trim_c, trim_s, psi must broadcast together, got {shapes}"
        ) from None
    return t0 + tc * np.cos(phi) + ts * np.sin(phi)


def blade_deflection_histories(
    u6: ArrayLike,
    n_blades: int,
    n_harmonic: int,
    psi: ArrayLike,
    trim: ArrayLike = (0.0, 0.0, 0.0),
) -> FloatArray:
    """Deflection of every blade at the fixed-frame reference azimuth ``psi``.

    Evaluates ``x(psi) = x_trim + x_Nc cos N psi + x_Ns sin N psi`` for ``x = x0, xc, xs`` and
    then ``delta_q = x0 + xc cos psi_q + xs sin psi_q`` with ``psi_q = psi + 2 pi q / n_blades``.
    Meant for checking and plotting; :func:`blade_deflection_matrix` is the blade-own-azimuth
    form.

    Parameters
    ----------
    u6 : array_like, shape (..., 6)
        ``[x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns]`` (e.g. degrees); leading batch axes.
    n_blades : int
        Number of blades ``>= 3``.
    n_harmonic : int
        Fixed-frame input harmonic ``N >= 1``.
    psi : array_like
        Fixed-frame reference azimuth (rad), any shape.
    trim : array_like, shape (..., 3), optional
        Trim ``(x0, xc, xs)``, batch axes broadcast with those of ``u6``.

    Returns
    -------
    ndarray, shape (*batch, n_blades, *psi.shape)
        ``delta_q(psi)``, units of the inputs.

    Raises
    ------
    HarmonicsError
        On wrong shapes (``u6`` last axis not 6, ``trim`` last axis not 3, batch axes not
        broadcastable), ``n_blades < 3``, ``n_harmonic < 1`` or non-finite input.
    """
    nb = _n_blades_arg(n_blades)
    n = _int_arg("n_harmonic", n_harmonic, 1)
    u = _u6_arg(u6)
    t = _trim_arg(trim)
    ps = _real_array("psi", psi)
    try:
        batch = np.broadcast_shapes(u.shape[:-1], t.shape[:-1])
    except ValueError:
        raise HarmonicsError(
            f"batch axes of u6 {u.shape} and trim {t.shape} do not broadcast"
        ) from None
    expand = (1,) * ps.ndim
    u = np.broadcast_to(u, (*batch, 6)).reshape(*batch, *expand, 6)
    t = np.broadcast_to(t, (*batch, 3)).reshape(*batch, *expand, 3)
    cn, sn = np.cos(n * ps), np.sin(n * ps)
    x0 = t[..., 0] + u[..., 0] * cn + u[..., 1] * sn
    xc = t[..., 1] + u[..., 2] * cn + u[..., 3] * sn
    xs = t[..., 2] + u[..., 4] * cn + u[..., 5] * sn
    out = mbc_to_blades(x0, xc, xs, ps, nb)
    return np.moveaxis(out, 0, len(batch))


def rotating_frame_matrix() -> FloatArray:
    """Real map from ``u6`` to the (N-1), N, (N+1)/rev cos/sin parts of the blade-0 deflection.

    ``[c_{N-1}, s_{N-1}, c_N, s_N, c_{N+1}, s_{N+1}] = R @ u6`` where blade 0's harmonic part is
    ``sum_k c_k cos(k psi) + s_k sin(k psi)`` in its own azimuth (rad).  Explicitly
    ``c_{N-1} = (xc_Nc + xs_Ns)/2``, ``s_{N-1} = (xc_Ns - xs_Nc)/2``, ``c_N = x0_Nc``,
    ``s_N = x0_Ns``, ``c_{N+1} = (xc_Nc - xs_Ns)/2``, ``s_{N+1} = (xc_Ns + xs_Nc)/2``
    (independent of ``N``; for ``N = 1`` the ``s_0`` row multiplies ``sin 0 = 0``).

    Returns
    -------
    ndarray, shape (6, 6)
        ``R`` (dimensionless).
    """
    h = 0.5
    return np.array(
        [
            [0, 0, h, 0, 0, h],
            [0, 0, 0, h, -h, 0],
            [1, 0, 0, 0, 0, 0],
            [0, 1, 0, 0, 0, 0],
            [0, 0, h, 0, 0, -h],
            [0, 0, 0, h, h, 0],
        ],
        dtype=np.float64,
    )


def rotating_frame_components(
    u6: ArrayLike, n_harmonic: int, *, n_blades: int | None = None, blade: int = 0
) -> dict[int, NDArray[np.complex128]]:
    """Complex amplitudes of the (N-1), N and (N+1)/rev parts of a blade's deflection.

    Component ``k`` of the blade history in its own azimuth is
    ``c_k cos(k psi) + s_k sin(k psi) = Re(A_k exp(j k psi))`` with ``A_k = c_k - j s_k``,
    so ``|A_k|`` is the amplitude and ``A_k = 2 X_k / K`` for the FFT ``X`` of ``K`` samples over
    one revolution (``A_0 = X_0 / K`` is real).  The trim part (0 and 1/rev) is not included.

    Parameters
    ----------
    u6 : array_like, shape (..., 6)
        ``[x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns]`` (e.g. degrees).
    n_harmonic : int
        Fixed-frame input harmonic ``N >= 1``.
    n_blades : int, optional
        Needed only for ``blade != 0`` (blade phase ``2 pi q N / n_blades``).
    blade : int, optional
        Blade index ``q``; default 0.

    Returns
    -------
    dict of int to ndarray
        ``{N-1: A_{N-1}, N: A_N, N+1: A_{N+1}}``, each complex of shape ``u6.shape[:-1]``,
        units of ``u6``.

    Raises
    ------
    HarmonicsError
        If ``u6`` has the wrong shape or is not finite, ``n_harmonic < 1``, or ``blade != 0``
        without a valid ``n_blades``.
    """
    n = _int_arg("n_harmonic", n_harmonic, 1)
    u = _u6_arg(u6)
    if blade != 0 or n_blades is not None:
        if n_blades is None:
            raise HarmonicsError(f"n_blades (>= 3) is required for blade={blade!r} != 0")
        nb = _n_blades_arg(n_blades)
        u = _rotate_pairs(u, _blade_phase(nb, n, _blade_arg(blade, nb)))
    cs = u @ rotating_frame_matrix().T
    out = {k: cs[..., 2 * i] - 1j * cs[..., 2 * i + 1] for i, k in enumerate((n - 1, n, n + 1))}
    if n == 1:
        out[0] = out[0].real + 0j
    return out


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
    HarmonicsError
        If ``degree < 0`` or ``n_samples <= 2 * degree``.
    """
    d = _int_arg("degree", degree, 0)
    k = _int_arg("n_samples", n_samples, 1)
    if k <= 2 * d:
        raise HarmonicsError(
            f"n_samples must exceed 2*degree = {2 * d} for the bound to exist, got {k}"
        )
    return 1.0 / math.cos(math.pi * d / k)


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
    HarmonicsError
        If the coefficient arrays are scalars, have different last-axis lengths, do not
        broadcast, are not finite, or ``n_samples <= 2 D``.
    """
    a = _real_array("cos_coeffs", cos_coeffs)
    b = _real_array("sin_coeffs", sin_coeffs)
    if a.ndim == 0 or b.ndim == 0 or a.shape[-1] != b.shape[-1]:
        raise HarmonicsError(
            f"cos_coeffs and sin_coeffs must have shape (..., D+1) with equal last axes, "
            f"got {a.shape} and {b.shape}"
        )
    try:
        a, b = np.broadcast_arrays(a, b)
    except ValueError:
        raise HarmonicsError(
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


def _blade_trig_coefficients(
    u: FloatArray, t: FloatArray, n_harmonic: int, alpha: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Trig coefficients (..., Q, N+2) of the deflections of blades with phase lags ``alpha``."""
    n = n_harmonic
    rotated = _rotate_pairs(u[..., None, :], alpha)
    cs = rotated @ rotating_frame_matrix().T
    shape = cs.shape[:-1] + (n + 2,)
    a = np.zeros(shape)
    b = np.zeros(shape)
    a[..., 0] += t[..., None, 0]
    a[..., 1] += t[..., None, 1]
    b[..., 1] += t[..., None, 2]
    for i, k in enumerate((n - 1, n, n + 1)):
        a[..., k] += cs[..., 2 * i]
        b[..., k] += cs[..., 2 * i + 1]
    b[..., 0] = 0.0
    return a, b


def peak_blade_deflection(
    u6: ArrayLike,
    n_blades: int,
    n_harmonic: int,
    trim: ArrayLike = (0.0, 0.0, 0.0),
    n_samples: int | None = None,
) -> FloatArray:
    """Peak ``|delta_q(psi)|`` over azimuth and over all blades.

    The deflection is a trigonometric polynomial of degree ``D = N + 1`` (orders 0 and 1 from
    trim; N-1, N, N+1 from ``u6``).  It is sampled at ``K`` points (default ``max(32, 8 D)``,
    for which :func:`sampling_error_factor` is at most ``1/cos(pi/8) ~ 1.082``) and then refined
    with safeguarded Newton steps (see :func:`trig_poly_peak`); accuracy ~1e-12 relative.
    When ``n_harmonic % n_blades != 0`` blades see phase-rotated histories and the maximum over
    the ``n_blades / gcd(N, n_blades)`` distinct ones is returned.

    Parameters
    ----------
    u6 : array_like, shape (..., 6)
        ``[x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns]`` of one actuator (e.g. degrees).
    n_blades : int
        Number of blades ``>= 3``.
    n_harmonic : int
        Fixed-frame input harmonic ``N >= 1``.
    trim : array_like, shape (..., 3), optional
        Trim ``(x0, xc, xs)`` of the same actuator; batch axes broadcast with ``u6``.
    n_samples : int, optional
        Initial samples per revolution, ``> 2 (N + 1)``.

    Returns
    -------
    ndarray
        Peak deflection (units of the inputs), batch shape ``broadcast(u6, trim)[:-1]``.

    Raises
    ------
    HarmonicsError
        On wrong shapes, ``n_blades < 3``, ``n_harmonic < 1``, non-finite input, or
        ``n_samples <= 2 (N + 1)``.
    """
    nb = _n_blades_arg(n_blades)
    n = _int_arg("n_harmonic", n_harmonic, 1)
    u = _u6_arg(u6)
    t = _trim_arg(trim)
    try:
        batch = np.broadcast_shapes(u.shape[:-1], t.shape[:-1])
    except ValueError:
        raise HarmonicsError(
            f"batch axes of u6 {u.shape} and trim {t.shape} do not broadcast"
        ) from None
    u = np.broadcast_to(u, (*batch, 6))
    t = np.broadcast_to(t, (*batch, 3))
    distinct = nb // math.gcd(n, nb)
    alpha = np.array([_blade_phase(nb, n, q) for q in range(distinct)])
    a, b = _blade_trig_coefficients(u, t, n, alpha)
    return trig_poly_peak(a, b, n_samples).max(axis=-1)
