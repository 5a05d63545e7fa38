"""Signal, unit and harmonic conventions shared by every layer (``docs/conventions.md``).

* Time is nondimensional, psi = Omega t [rad]; frequencies are per rev (omega / Omega).
* Angles are degrees at the user interface and radians inside: :data:`DEG` converts.
* Multi-blade coordinates x_q = x_0 + x_c cos psi_q + x_s sin psi_q carry the suffixes
  :data:`MBC` = ``("0", "c", "s")``; hub loads are :data:`HUB_OUTPUTS` = ``("CT", "CM", "CL")``.
* N/rev harmonic vectors interleave (cos, sin) per signal, ``[CT_3c, CT_3s, CM_3c, ...]``
  (:func:`harmonic_vector_names`); a complex response g = g_r + j g_i at N/rev is the real
  T-matrix block ``[[g_r, g_i], [-g_i, g_r]]`` (:func:`tmatrix_from_response`), so that
  z = z0 + T u in steady state.

This module depends on numpy only, so the rotor model (``hhc.models``) can use it too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from hhc._validation import check_int
from hhc.errors import InputError

__all__ = [
    "DEG",
    "HUB_OUTPUTS",
    "MBC",
    "harmonic_vector_names",
    "tmatrix_from_response",
]

#: radians per degree
DEG = math.pi / 180.0
#: suffixes of the collective, cosine and sine multi-blade coordinates
MBC = ("0", "c", "s")
#: hub-load outputs (thesis Eqs. 2.69-2.73): thrust, pitch moment, roll moment
HUB_OUTPUTS = ("CT", "CM", "CL")


def harmonic_vector_names(signals: Sequence[str], n_harmonic: int) -> list[str]:
    """Names of an interleaved harmonic vector, e.g. ``['CT_3c', 'CT_3s', 'CM_3c', ...]``.

    Parameters
    ----------
    signals : sequence of str
        Signal names in vector order (e.g. ``['CT', 'CM', 'CL']`` or ``['theta_0', 'eta_c']``).
    n_harmonic : int
        Harmonic ``N >= 1`` (per rev).

    Returns
    -------
    list of str
        ``[f'{s}_{N}c', f'{s}_{N}s']`` for each signal ``s``.

    Raises
    ------
    InputError
        If ``signals`` is a bare string or contains non-strings, or ``n_harmonic < 1``.
    """
    check_int("n_harmonic", n_harmonic, 1)
    if isinstance(signals, str) or not all(isinstance(s, str) for s in signals):
        raise InputError(
            f"signals must be a sequence of str names (not a single string), got {signals!r}"
        )
    return [f"{s}_{int(n_harmonic)}{part}" for s in signals for part in ("c", "s")]


def tmatrix_from_response(G) -> np.ndarray:
    """Real T-matrix of the N/rev harmonic map from a complex frequency response.

    Each entry ``g = G_ij(j N) = g_r + j g_i`` becomes the block ``[[g_r, g_i], [-g_i, g_r]]``,
    so that harmonic vectors ``z = [y_Nc, y_Ns, ...]``, ``u = [x_Nc, x_Ns, ...]`` satisfy
    ``z = T u`` in steady state (input ``x_Nc cos N psi + x_Ns sin N psi``).

    Parameters
    ----------
    G : array_like, shape (..., p, m)
        Complex frequency response (output units per input unit) at N/rev; leading axes are
        batch axes.

    Returns
    -------
    numpy.ndarray, shape (..., 2p, 2m)
        Real T-matrix.

    Raises
    ------
    InputError
        If ``G`` has fewer than 2 dimensions or non-finite entries.
    """
    try:
        g = np.asarray(G, dtype=np.complex128)
    except (TypeError, ValueError) as exc:
        raise InputError(f"G must be a numeric (complex) array: {exc}") from None
    if g.ndim < 2:
        raise InputError(f"G must have shape (..., p, m) with ndim >= 2, got shape {g.shape}")
    if not np.all(np.isfinite(g)):
        raise InputError("G must be finite (no NaN or inf)")
    *batch, p, m = g.shape
    t = np.empty((*batch, p, 2, m, 2))
    t[..., :, 0, :, 0] = g.real
    t[..., :, 0, :, 1] = g.imag
    t[..., :, 1, :, 0] = -g.imag
    t[..., :, 1, :, 1] = g.real
    return t.reshape(*batch, 2 * p, 2 * m)
