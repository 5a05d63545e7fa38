"""The memory budget: sizes are estimated before anything large is allocated.

A run (revolutions x steps per revolution x signals), a discretization (steps x states^2 for the
periodic plant), a finite-element mesh (degrees of freedom^2), an allocator (azimuth samples x
blades x groups) or a sweep (cases) that would need more than the budget is refused with a
:class:`~hhc.errors.ResourceLimitError` naming the size, the budget and how to raise it, instead
of a ``MemoryError`` deep inside numpy or the process being killed.

The budget is :data:`hhc.defaults.MEMORY_BUDGET_BYTES` (2 GiB, about a tenth of a typical
workstation and well inside the 2-core CI machine), raised or lowered with the environment
variable ``HHC_MEMORY_BUDGET`` (bytes, or a number with a unit: ``8GiB``, ``500MB``, ``1.5G``),
capped at the machine's physical memory (a larger budget would let a computation through to a
raw ``MemoryError``).
The estimates count the arrays the code allocates (8-byte floats) with a small factor for the
temporaries; they are not exact, they keep the order of magnitude honest.
"""

from __future__ import annotations

import math
import os
import re

from hhc import defaults
from hhc.errors import InputError, ResourceLimitError

__all__ = [
    "MEMORY_BUDGET_ENV",
    "check_memory",
    "format_bytes",
    "memory_budget",
    "physical_memory",
]

#: the environment variable that sets the budget
MEMORY_BUDGET_ENV = "HHC_MEMORY_BUDGET"
_UNITS = {
    "": 1,
    "b": 1,
    "k": 1e3,
    "kb": 1e3,
    "kib": 2**10,
    "m": 1e6,
    "mb": 1e6,
    "mib": 2**20,
    "g": 1e9,
    "gb": 1e9,
    "gib": 2**30,
    "t": 1e12,
    "tb": 1e12,
    "tib": 2**40,
}


def memory_budget() -> int:
    """The memory budget in bytes (``HHC_MEMORY_BUDGET``, else the default).

    Returns
    -------
    int

    Raises
    ------
    InputError
        If ``HHC_MEMORY_BUDGET`` is set but is not a positive size.
    """
    raw = os.environ.get(MEMORY_BUDGET_ENV, "").strip()
    if not raw:
        return defaults.MEMORY_BUDGET_BYTES
    m = re.fullmatch(r"([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([A-Za-z]*)", raw)
    unit = m.group(2).lower() if m else None
    if m is None or unit not in _UNITS or not float(m.group(1)) > 0:
        raise InputError(
            f"{MEMORY_BUDGET_ENV}={raw!r} is not a memory size; give bytes or a number with a "
            "unit, e.g. 8GiB, 500MB"
        )
    value = float(m.group(1)) * _UNITS[unit]
    physical = physical_memory()
    if physical is not None:  # a budget beyond the machine would end in a raw MemoryError
        value = min(value, physical)
    return int(min(value, 2**62))


def physical_memory() -> int | None:
    """This machine's physical memory [bytes] (``None`` where the system does not say).

    Returns
    -------
    int or None
    """
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, OSError, ValueError):
        return None
    return pages * size if pages > 0 and size > 0 else None


def format_bytes(n: float) -> str:
    """``n`` bytes in words (``1.5 GiB``, ``12 MiB``, ``7.3e+12 TiB`` for absurd sizes).

    Parameters
    ----------
    n : float
        A size in bytes.

    Returns
    -------
    str
    """
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            v = n / size
            return f"{v:.3g} {unit}" if v < 1e4 else f"{v:.2e} {unit}"
    return f"{int(n)} bytes"


def check_memory(nbytes: float, what: str, hint: str) -> None:
    """Refuse a computation that would need more than the memory budget.

    Parameters
    ----------
    nbytes : float
        Estimated size in bytes (may be astronomically large; it is never allocated).
    what : str
        What would need it, with its sizes (``"a run of 1000000000 revolutions x 64 steps"``).
    hint : str
        How to make it smaller (``"run fewer revolutions"``).

    Raises
    ------
    ResourceLimitError
        If ``nbytes`` exceeds :func:`memory_budget`.
    """
    budget = memory_budget()
    if not math.isfinite(nbytes) or nbytes > budget:
        raw = os.environ.get(MEMORY_BUDGET_ENV, "").strip()
        physical = physical_memory()
        if raw and physical is not None and budget >= physical:
            raise ResourceLimitError(
                f"{what} would need about {format_bytes(nbytes)} of memory, more than this "
                f"machine has ({format_bytes(physical)}: {MEMORY_BUDGET_ENV}={raw} is capped "
                f"at it); {hint}"
            )
        raise ResourceLimitError(
            f"{what} would need about {format_bytes(nbytes)} of memory, more than the budget "
            f"of {format_bytes(budget)}; {hint}, or raise the budget with the environment "
            f"variable {MEMORY_BUDGET_ENV} (e.g. {MEMORY_BUDGET_ENV}=8GiB)"
        )
