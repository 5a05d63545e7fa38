"""hhc.plotting: figures of the toolbox's results.

Every function takes a result object and returns one handle type,
:class:`~hhc.plotting.handle.PlotHandle` (python-control's ``ControlPlot``): the matplotlib
figure, its axes, the data lines, the legend and the figure's other named parts.  Figures are
built on :class:`matplotlib.figure.Figure` without pyplot, so they work headless.
:mod:`.model` (Bode plots, mode shapes, authority maps), :mod:`.simulation` (time histories,
harmonic bars of one run), :mod:`.study` (comparisons and sweeps) and :mod:`.loop` (loop radius,
convergence, identification).  Nothing else in the toolbox imports matplotlib.
"""

from __future__ import annotations

from hhc._lazy import lazy_exports

_EXPORTS = {"PlotHandle": "hhc.plotting.handle"}

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
