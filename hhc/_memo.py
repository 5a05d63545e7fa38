"""Results of a method kept per object and argument array, while the object lives.

A periodic plant's matrices at the K sample azimuths are asked for by its discretization, by
the actuator loads of every run on it and by the plants cut out of it; :class:`AzimuthMemo`
keeps the last few evaluations of a method per (object, azimuths), by identity with a weak
reference (the memo keeps no object alive) and with read-only arrays (what it returns is
shared by every caller).
"""

from __future__ import annotations

import dataclasses
import math
import weakref
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["AzimuthMemo", "is_sample_grid"]


def is_sample_grid(psi: np.ndarray) -> bool:
    """Whether ``psi`` is the sample azimuths ``2 pi j / K``, j = 0..K-1, of K = ``psi.size``
    steps per revolution, to the bit (what a discretization and the loads of its runs ask
    for).

    Parameters
    ----------
    psi : numpy.ndarray
        Azimuths [rad].

    Returns
    -------
    bool
    """
    K = psi.size
    return psi.ndim == 1 and K > 1 and np.array_equal(psi, 2 * math.pi / K * np.arange(K))


class AzimuthMemo:
    """The values of ``compute(obj, psi)`` for the most recent ``size`` (object, azimuths).

    Parameters
    ----------
    size : int
        Entries kept (the least recently used dropped first).
    """

    def __init__(self, size: int = 8) -> None:
        self.size = int(size)
        self._items: dict[tuple, tuple] = {}

    def get(self, obj: Any, psi: np.ndarray, compute: Callable[[], Any]) -> Any:
        """``compute()``, or the value kept for ``obj`` at the azimuths ``psi``.

        Parameters
        ----------
        obj : object
            The owner (weakly referable).
        psi : numpy.ndarray
            The azimuths, float64 (compared by value).
        compute : callable
            Computes the value: a dataclass of arrays (and other fields), made read-only.

        Returns
        -------
        object
        """
        key = (id(obj), psi.shape, psi.tobytes())
        hit = self._items.pop(key, None)
        if hit is not None and hit[0]() is obj:
            self._items[key] = hit  # the most recently used last
            return hit[1]
        value = compute()
        for f in dataclasses.fields(value):
            _read_only(getattr(value, f.name))
        while len(self._items) >= self.size:
            self._items.pop(next(iter(self._items)))
        self._items[key] = (weakref.ref(obj), value)
        return value


def _read_only(x: Any) -> None:
    if isinstance(x, np.ndarray):
        x.flags.writeable = False
    elif isinstance(x, tuple):
        for y in x:
            _read_only(y)
