"""Reading any saved result back: a simulation, a run, a comparison or a sweep.

Every result class saves through :mod:`hhc._archive` (one format, ``.npz`` or ``.json``, with a
header naming the result's kind), so :func:`load_result` reads the header and hands the content
to that class's ``from_dict``.
"""

from __future__ import annotations

from pathlib import Path

from hhc._archive import read_result, rebuild
from hhc.core.results import SimulationResult

from .comparison import ComparisonResult
from .run import RunResult
from .sweeps import SweepResult

__all__ = ["RESULT_CLASSES", "load_result"]

#: the result classes, by the kind their files name
RESULT_CLASSES = {
    c.__name__: c for c in (SimulationResult, RunResult, ComparisonResult, SweepResult)
}


def load_result(path: str | Path):
    """Read any saved result: a simulation, a run, a comparison or a sweep.

    Parameters
    ----------
    path : str or pathlib.Path
        A file written by a result's ``save`` (``.npz`` or ``.json``), ``hhc run --save`` or
        ``hhc sweep --json``.

    Returns
    -------
    SimulationResult, RunResult, ComparisonResult or SweepResult

    Raises
    ------
    InputError
        If the file is missing, unreadable, not a saved result, or damaged: an entry missing,
        of the wrong type or of a shape that disagrees with the others (the message names the
        file and the entry; :func:`hhc._archive.check_loaded`).  Non-finite numbers in its
        histories are kept, with a warning.
    """
    kind, tree = read_result(Path(path), tuple(RESULT_CLASSES))
    return rebuild(RESULT_CLASSES[kind], tree, path)
