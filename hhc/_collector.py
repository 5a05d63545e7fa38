"""The garbage collector while the toolbox builds many short-lived objects at once.

Drawing the figures of a comparison or writing it to JSON creates ~10^5-10^6 container
objects (artists, nested lists), enough to start several full collections, and each of those
walks every object of the process: the comparison's runs and every imported library.  That
was about a fifth of drawing ``hhc demo``'s figures and a quarter of writing its
``demo.json``.  :func:`older_objects_frozen` leaves the objects that exist when it is entered
out of those passes (:func:`gc.freeze`) and gives them back when it is left
(:func:`gc.unfreeze`); the new objects' garbage is still collected.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["older_objects_frozen"]


@contextmanager
def older_objects_frozen() -> Iterator[None]:
    """Keep the objects that exist now out of the collector's passes until the block ends.

    Nothing is done when the caller has frozen objects of its own (a forking server, or an
    outer block of this kind: the outer one unfreezes) or has disabled the collector.

    Yields
    ------
    None
    """
    if not gc.isenabled() or gc.get_freeze_count():
        yield
        return
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()
