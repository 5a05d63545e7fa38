"""Values kept per object while it lives: one memo for every per-plant cache of the toolbox.

:class:`ObjectMemo` keeps ``compute()`` per (object, key), by identity with a weak reference
(the memo keeps no object alive, and an entry goes when its object does), the least recently
used dropped first beyond its size.  Its users: the actuator blocks of the intersample maps
(:mod:`hhc.core.intersample`), the plant matrices and load maps of the actuator loads
(:mod:`hhc.core.loads`) and :class:`AzimuthMemo`.

A periodic plant's matrices at the K sample azimuths are asked for by its discretization, by
the actuator loads of every run on it and by the plants cut out of it; :class:`AzimuthMemo`
keeps the last few evaluations of a method per (object, azimuths), with read-only arrays
(what it returns is shared by every caller).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import weakref
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["AzimuthMemo", "ObjectMemo", "is_sample_grid"]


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


class ObjectMemo:
    """The values of ``compute()`` for the most recent ``size`` (object, key) pairs.

    Parameters
    ----------
    size : int or None
        Entries kept (the least recently used dropped first); None: every entry whose object
        lives.
    """

    def __init__(self, size: int | None = 8) -> None:
        self.size = None if size is None else int(size)
        self._items: dict[tuple, tuple] = {}

    def get(self, obj: Any, key: Any, compute: Callable[[], Any]) -> Any:
        """``compute()``, or the value kept for ``obj`` and ``key``.

        Parameters
        ----------
        obj : object
            The owner (an object that is not weakly referable is not kept).
        key : hashable
            What the value depends on besides ``obj``.
        compute : callable
            Computes the value.

        Returns
        -------
        object
        """
        k = (id(obj), key)
        hit = self._items.pop(k, None)
        if hit is not None and hit[0]() is obj:
            self._items[k] = hit  # the most recently used last
            return hit[1]
        value = compute()
        try:
            ref = weakref.ref(obj, functools.partial(self._forget, k))
        except TypeError:  # not weakly referable: not kept
            return value
        while self.size is not None and self._items and len(self._items) >= self.size:
            self._items.pop(next(iter(self._items)))
        self._items[k] = (ref, value)
        return value

    def _forget(self, k: tuple, ref: weakref.ref) -> None:
        """Drop the entry of a dead object (not a newer one that reuses its id)."""
        hit = self._items.get(k)
        if hit is not None and hit[0] is ref:
            del self._items[k]


class AzimuthMemo(ObjectMemo):
    """The values of ``compute(obj, psi)`` for the most recent ``size`` (object, azimuths),
    their arrays read-only.

    Parameters
    ----------
    size : int
        Entries kept (the least recently used dropped first).
    """

    def get(self, obj: Any, psi: np.ndarray, compute: Callable[[], Any]) -> Any:  # type: ignore[override]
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

        def read_only() -> Any:
            value = compute()
            for f in dataclasses.fields(value):
                _read_only(getattr(value, f.name))
            return value

        return super().get(obj, (psi.shape, psi.tobytes()), read_only)


def _read_only(x: Any) -> None:
    if isinstance(x, np.ndarray):
        x.flags.writeable = False
    elif isinstance(x, tuple):
        for y in x:
            _read_only(y)
