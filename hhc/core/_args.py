"""Argument checks of the harmonic and blade-frame functions (private to :mod:`hhc.core`).

Every invalid argument raises :class:`hhc.errors.InputError` (a ``ValueError``) naming it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from hhc._validation import FloatArray, check_int
from hhc.errors import InputError

__all__: list[str] = []

TWO_PI = 2.0 * np.pi


def n_blades_arg(n_blades: object) -> int:
    # MBC with x_0, x_c, x_s only is invertible for N >= 3
    return check_int("n_blades", n_blades, 3)


def harmonic_arg(n_harmonic: object, steps_per_rev: int) -> int:
    """Validate ``0 <= n_harmonic < steps_per_rev / 2``."""
    n = check_int("n_harmonic", n_harmonic, 0)
    if 2 * n >= steps_per_rev:
        raise InputError(
            f"steps_per_rev={steps_per_rev} is too small for n_harmonic={n}: need "
            f"0 <= n_harmonic < steps_per_rev/2, i.e. steps_per_rev >= {2 * n + 1}"
        )
    return n


def real_array(name: str, value: ArrayLike) -> FloatArray:
    """Convert to a finite float64 array or raise :class:`InputError`."""
    if np.iscomplexobj(value):
        raise InputError(f"{name} must be real-valued, got a complex array")
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a real numeric array: {exc}") from None
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite (no NaN or inf)")
    return arr


def vector_arg(name: str, value: ArrayLike, length: int, layout: str) -> FloatArray:
    """Finite array whose last axis has ``length`` entries (leading axes are batch axes)."""
    arr = real_array(name, value)
    if arr.ndim == 0 or arr.shape[-1] != length:
        raise InputError(
            f"{name} must have shape (..., {length}) ordered {layout}, got shape {arr.shape}"
        )
    return arr


def u6_arg(u6: ArrayLike) -> FloatArray:
    return vector_arg("u6", u6, 6, "[x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns]")


def u6_trim_args(u6: ArrayLike, trim: ArrayLike) -> tuple[FloatArray, FloatArray, tuple[int, ...]]:
    """``u6`` (..., 6) and ``trim`` (..., 3) of one actuator and their broadcast batch shape."""
    u, t = u6_arg(u6), vector_arg("trim", trim, 3, "(x0, xc, xs)")
    try:
        return u, t, np.broadcast_shapes(u.shape[:-1], t.shape[:-1])
    except ValueError:
        raise InputError(
            f"batch axes of u6 {u.shape} and trim {t.shape} do not broadcast"
        ) from None


def interleave(c: FloatArray, s: FloatArray) -> FloatArray:
    """Stack ``(..., n)`` cos and sin arrays to ``(..., 2n)`` ordered ``[c1, s1, c2, s2, ...]``."""
    both = np.stack([c, s], axis=-1)
    return both.reshape(both.shape[:-2] + (2 * both.shape[-2],))
