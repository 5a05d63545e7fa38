"""hhc.plotting: figures of the toolbox's results.

Every function takes a result object and returns a frozen handle holding the matplotlib figure,
its axes and lines (python-control's ``bode_plot`` style); figures are built on
:class:`matplotlib.figure.Figure` without pyplot, so they work headless.  :mod:`.model` (Bode
plots, mode shapes), :mod:`.simulation` (time histories, harmonic bars of one run) and
:mod:`.study` (comparisons and sweeps).  Nothing else in the toolbox imports matplotlib.
"""

__all__: list[str] = []
