"""Figure layout with fixed margins in inches, and legends outside the axes.

A figure is sized from its panels: ``left + ncols x width + gaps + right (+ the legend
column)``.  The subplot positions are set once from those inches, so drawing a figure costs
one layout-free render (constrained layout doubles the cost of a multi-panel figure with log
axes, and ``hhc demo`` draws its figures on every run).  Legends go into a column of their own
right of the panels, or into a band below them, so they never cover data.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.legend import Legend

__all__ = ["grid_figure", "legend_outside", "legend_width"]

#: legend font size [pt] and the width of one character at that size [in] (DejaVu Sans,
#: measured on digits and lower case; generous so labels never overflow the column)
LEGEND_FONTSIZE = 8
_CHAR_IN = 0.068
_HANDLE_IN = 0.55


def legend_width(labels, *, title: str | None = None) -> float:
    """Width [in] of a one-column legend holding ``labels`` (and its title).

    Parameters
    ----------
    labels : iterable of str
        The legend entries.
    title : str, optional
        Legend title.

    Returns
    -------
    float
    """
    longest = max([len(str(s)) for s in labels] + [len(title or ""), 4])
    return _HANDLE_IN + _CHAR_IN * longest + 0.15


def grid_figure(
    nrows: int,
    ncols: int,
    *,
    panel: tuple[float, float] = (4.0, 2.8),
    left: float = 0.85,
    right: float = 0.2,
    top: float = 0.45,
    bottom: float = 0.6,
    wspace: float = 0.35,
    hspace: float = 0.5,
    legend: float = 0.0,
    legend_below: float = 0.0,
    sharex: bool | str = False,
    sharey: bool | str = False,
) -> tuple[Figure, np.ndarray]:
    """A figure of ``nrows x ncols`` panels of ``panel`` inches with the given margins [in].

    Parameters
    ----------
    nrows, ncols : int
        Panel grid.
    panel : (float, float)
        Width and height of one panel [in].
    left, right, top, bottom : float
        Margins [in] (ticks and labels; ``top`` holds the panel titles).
    wspace, hspace : float
        Gaps between panels [in].
    legend : float
        Width [in] of a legend column right of the panels (0: none).
    legend_below : float
        Height [in] of a legend band below the panels (0: none).
    sharex, sharey : bool or str
        Passed to :meth:`Figure.subplots`.

    Returns
    -------
    (Figure, numpy.ndarray of Axes, shape (nrows, ncols))
    """
    w, h = panel
    width = left + ncols * w + (ncols - 1) * wspace + right + legend
    height = bottom + legend_below + nrows * h + (nrows - 1) * hspace + top
    fig = Figure(figsize=(width, height))
    axes = fig.subplots(
        nrows,
        ncols,
        squeeze=False,
        sharex=sharex,
        sharey=sharey,
        gridspec_kw={
            "left": left / width,
            "right": 1.0 - (right + legend) / width,
            "bottom": (bottom + legend_below) / height,
            "top": 1.0 - top / height,
            "wspace": wspace / w,
            "hspace": hspace / h,
        },
    )
    return fig, axes


def legend_outside(
    fig: Figure,
    handles,
    labels,
    *,
    anchor: Axes | None = None,
    below: bool = False,
    title: str | None = None,
    ncol: int = 1,
) -> Legend:
    """A figure legend right of the panels (top-aligned with ``anchor``) or below them.

    Parameters
    ----------
    fig : Figure
        The figure (made with :func:`grid_figure` and room for the legend).
    handles, labels : sequence
        Legend entries.
    anchor : Axes, optional
        The axes whose top (right legend) or left edge (legend below) the legend aligns with;
        default the figure's first axes.
    below : bool
        Put the legend in the band below the panels (centred) instead of at the right.
    title : str, optional
        Legend title.
    ncol : int
        Columns (legend below).

    Returns
    -------
    matplotlib.legend.Legend
    """
    ax = anchor if anchor is not None else fig.axes[0]
    pos = ax.get_position()
    common = {
        "fontsize": LEGEND_FONTSIZE,
        "title": title,
        "title_fontsize": LEGEND_FONTSIZE,
        "frameon": False,
        "borderaxespad": 0.0,
        "handlelength": 2.6,
    }
    if below:
        right = max(a.get_position().x1 for a in fig.axes if a.get_visible())
        return fig.legend(
            handles,
            labels,
            loc="lower center",
            bbox_to_anchor=((pos.x0 + right) / 2, 0.012),
            ncol=ncol,
            **common,
        )
    right = max(a.get_position().x1 for a in fig.axes if a.get_visible())
    x = right + 0.12 / fig.get_figwidth()
    return fig.legend(
        handles, labels, loc="upper left", bbox_to_anchor=(x, pos.y1), ncol=1, **common
    )
