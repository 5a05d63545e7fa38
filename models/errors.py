"""Exceptions and the one shape/finiteness checker every constructor uses."""

from __future__ import annotations

import numpy as np


class RotorInputError(ValueError):
    """A rotor description, flight condition or model option is invalid."""


class ModelError(RuntimeError):
    """The model could not be built (for example a singular mass matrix)."""


def check_array(
    value,
    name: str,
    shape: tuple[int | None, ...] | None = None,
    *,
    error: type[ValueError] = RotorInputError,
    finite: bool = True,
    dtype=float,
) -> np.ndarray:
    """Return ``value`` as an array, checking its shape and that it holds no NaN/inf.

    ``shape`` entries of ``None`` match any length.  The message names the array and the
    expected shape, e.g. "Incompatible dimensions of T; expected (6, 6), got (6, 5)".
    """
    try:
        arr = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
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
