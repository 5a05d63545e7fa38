"""Argument checks shared by every layer: arrays, numbers, integers and quadratic weights.

Each check returns the validated value or raises an :class:`hhc.errors.InputError` (or the
subclass given as ``error``) whose message names the argument and what is allowed, in the
style of python-control's ``_check_shape``: "Incompatible dimensions of T; expected (6, 6),
got (6, 5)".  A boolean is never accepted as a number.
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from numpy.typing import NDArray

from hhc.errors import InputError

__all__ = [
    "check_array",
    "check_int",
    "check_real",
    "check_weight",
    "is_number",
]

#: a float64 array: what the checks return, the type of the toolbox's arrays
FloatArray = NDArray[np.float64]
#: relative tolerance of the symmetry test of a weight matrix
_SYM_RTOL = 1e-10
#: relative tolerance of the (semi)definiteness test of a weight matrix
_EIG_RTOL = 1e-12


def is_number(value) -> bool:
    """True for a real number that is not a bool (``True`` is not 1 here).

    Parameters
    ----------
    value : object
        Any value.

    Returns
    -------
    bool
        True for a :class:`numbers.Real` that is neither a ``bool`` nor a ``numpy.bool_``.
    """
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def check_array(
    value,
    name: str,
    shape: tuple[int | None, ...] | None = None,
    *,
    error: type[InputError] = InputError,
    finite: bool = True,
    dtype=float,
) -> np.ndarray:
    """Return ``value`` as an array, checking its shape and that it holds no NaN or inf.

    Parameters
    ----------
    value : array_like
        The argument.
    name : str
        Its name in messages.
    shape : tuple of int or None, optional
        Expected shape; ``None`` entries match any length.
    error : type, optional
        Exception class raised (an :class:`InputError` subclass).
    finite : bool, optional
        Require finite entries.
    dtype : numpy dtype, optional
        Target dtype (``float`` or ``complex``).

    Returns
    -------
    numpy.ndarray
    """
    if isinstance(value, bool | np.bool_):
        raise error(f"{name} must be numeric; got {value!r}")
    try:
        arr = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError, OverflowError) as exc:
        raise error(f"{name} must be numeric; got {value!r}") from exc
    if shape is not None:
        ok = arr.ndim == len(shape) and all(
            want is None or want == got for want, got in zip(shape, arr.shape, strict=False)
        )
        if not ok:
            want = "(" + ", ".join("any" if s is None else str(s) for s in shape) + ")"
            raise error(f"Incompatible dimensions of {name}; expected {want}, got {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        raise error(f"{name} contains NaN or infinite values")
    return arr


def check_int(
    name: str, value, minimum: int | None = None, *, error: type[InputError] = InputError
) -> int:
    """``value`` as an ``int`` (an integral number, not a bool), at least ``minimum``.

    Parameters
    ----------
    name : str
        Argument name in messages.
    value : object
        The argument.
    minimum : int, optional
        Smallest allowed value.
    error : type, optional
        Exception class raised.

    Returns
    -------
    int
    """
    rng = "an integer" if minimum is None else f"an integer >= {minimum}"
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
        raise error(f"{name} must be {rng}; got {value!r}")
    if minimum is not None and int(value) < minimum:
        raise error(f"{name} must be {rng}; got {value}")
    return int(value)


def check_real(
    name: str,
    value,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    error: type[InputError] = InputError,
) -> float:
    """``value`` as a finite ``float`` (not a bool) inside the optional range.

    Parameters
    ----------
    name : str
        Argument name in messages.
    value : object
        The argument.
    lo, hi : float, optional
        Bounds of the allowed range.
    lo_open, hi_open : bool, optional
        Exclude the bound itself.
    error : type, optional
        Exception class raised.

    Returns
    -------
    float
    """
    if not is_number(value) or not math.isfinite(float(value)):
        raise error(f"{name} must be a finite real number; got {value!r}")
    v = float(value)
    below = lo is not None and (v <= lo if lo_open else v < lo)
    above = hi is not None and (v >= hi if hi_open else v > hi)
    if below or above:
        left = "" if lo is None else f"{'(' if lo_open else '['}{lo:g}"
        right = "" if hi is None else f"{hi:g}{')' if hi_open else ']'}"
        if lo is not None and hi is not None:
            rng = f"{left}, {right}"
        elif lo is not None:
            rng = f"{'>' if lo_open else '>='} {lo:g}"
        else:
            rng = f"{'<' if hi_open else '<='} {hi:g}"
        raise error(f"{name} = {value!r} is outside the allowed range {rng}")
    return v


def check_weight(
    name: str,
    value,
    n: int | None = None,
    *,
    definite: bool,
    error: type[InputError] = InputError,
) -> np.ndarray:
    """A quadratic weight: scalar (times identity), 1-D diagonal or symmetric matrix.

    Parameters
    ----------
    name : str
        Weight name in messages (``Wz``, ``Wu``, ``Q``, ...).
    value : float or array_like
        The weight.
    n : int, optional
        Required size; with ``None`` a scalar stays a read-only 0-d array (the size is fixed
        later) and a diagonal or matrix keeps its own size.
    definite : bool
        Require positive definite (else positive semidefinite).
    error : type, optional
        Exception class raised.

    Returns
    -------
    numpy.ndarray
        Read-only: 0-d for a scalar with ``n=None``, else a symmetric (n, n) matrix.
    """
    kind = "positive definite" if definite else "positive semidefinite"
    if np.iscomplexobj(value):
        raise error(f"{name} must be real symmetric {kind}; got a complex value")
    if isinstance(value, bool | np.bool_):
        raise error(f"{name} must be a real number or array, not a boolean; got {value!r}")
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise error(
            f"{name} must be a real scalar, 1-D diagonal or square symmetric {kind} matrix; "
            f"got {value!r}"
        ) from exc
    if arr.ndim > 2:
        raise error(f"{name} must be a scalar, 1-D diagonal or 2-D matrix; got ndim {arr.ndim}")
    if arr.size == 0:
        raise error(f"{name} must not be empty")
    if not np.all(np.isfinite(arr)):
        raise error(f"{name} must be finite symmetric {kind}; got NaN or inf")
    if arr.ndim == 0:
        v = float(arr)
        if (definite and v <= 0.0) or (not definite and v < 0.0):
            raise error(f"{name} must be symmetric {kind}; smallest eigenvalue {v:.6g}")
        if n is None:
            arr.setflags(write=False)
            return arr
        mat = v * np.eye(n)
    elif arr.ndim == 1:
        if n is not None and arr.shape != (n,):
            raise error(f"{name} as a 1-D diagonal must have length {n}; got length {arr.size}")
        mat = np.diag(arr)
    else:
        if arr.shape[0] != arr.shape[1]:
            raise error(f"{name} must be a square matrix; got shape {arr.shape}")
        if n is not None and arr.shape != (n, n):
            raise error(f"{name} must have shape ({n}, {n}); got shape {arr.shape}")
        scale = max(float(np.max(np.abs(arr))), np.finfo(float).tiny)
        asym = float(np.max(np.abs(arr - arr.T)))
        if asym > _SYM_RTOL * scale:
            raise error(f"{name} must be symmetric {kind}; max |{name} - {name}'| = {asym:.3g}")
        mat = 0.5 * (arr + arr.T)
    eig = np.linalg.eigvalsh(mat)
    lam_min = float(eig[0])
    tol = _EIG_RTOL * float(np.max(np.abs(eig)))
    ok = (lam_min > tol and lam_min > 0.0) if definite else lam_min >= -tol
    if not ok:
        raise error(f"{name} must be symmetric {kind}; smallest eigenvalue {lam_min:.6g}")
    mat.setflags(write=False)
    return mat
