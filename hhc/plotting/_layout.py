"""Figure layout with fixed margins in inches, and legends outside the axes.

A figure is sized from its panels: ``left + ncols x width + gaps + right (+ the legend
column)``.  The subplot positions are set once from those inches, so drawing a figure costs
one layout-free render (constrained layout doubles the cost of a multi-panel figure with log
axes, and ``hhc demo`` draws its figures on every run).  Legends go into a column of their own
right of the panels, or into a band below them, so they never cover data.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import FixedLocator, FuncFormatter, Locator, LogLocator, NullLocator

from hhc.errors import InputError

__all__ = [
    "ENVELOPE_ABOVE_REVS",
    "LOG_FLOOR_G",
    "MIN_FONTSIZE",
    "RELATIVE_FLOOR",
    "check_scale",
    "decade_label",
    "decade_limits",
    "draw_bars",
    "grid_figure",
    "ticks_in_view",
    "legend_outside",
    "legend_width",
    "log_axis",
    "log_bar_keys",
    "floor_note",
    "log_floor",
    "panel_title",
    "relative_floor",
    "revolution_samples",
    "revolution_window",
    "set_bar_scale",
    "staggered_markers",
]

#: smallest value drawn on a logarithmic vibration or harmonic axis [g] (when there is no
#: open-loop level to measure from)
LOG_FLOOR_G = 1e-12

#: vibration and hub-load harmonics on a log axis are drawn down to this fraction of the
#: open-loop (baseline) level and clipped there: below it a residual is "cancelled", and the
#: round-off floor (~1e-16 g) would take ten more decades of axis for nothing
RELATIVE_FLOOR = 1e-6

#: the smallest font size [pt] of any text of a figure: 11 px at the 100 dpi of savefig's
#: default, readable at the saved size (tests/test_figures.py checks every figure)
MIN_FONTSIZE = 8.0

#: legend font size [pt] and the width of one character at that size [in] (DejaVu Sans,
#: measured on digits and lower case; generous so labels never overflow the column)
LEGEND_FONTSIZE = 8  # = MIN_FONTSIZE
_CHAR_IN = 0.06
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
    sharex: bool | Literal["none", "all", "row", "col"] = False,
    sharey: bool | Literal["none", "all", "row", "col"] = False,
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


#: the exponent of a power of ten in superscript characters (DejaVu Sans has them all)
_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def decade_label(x: float, pos: int | None = None) -> str:
    """The tick label of a log axis as a power of ten in plain text, ``10⁻³``
    (:func:`log_axis` formats its ticks with it).

    Matplotlib's default (``LogFormatterSciNotation``) writes the same label as mathtext,
    ``$\\mathdefault{10^{-3}}$``, which the renderer parses (pyparsing) for every label of
    every figure: about a seventh of the time drawing ``hhc demo``'s figures took.

    Parameters
    ----------
    x : float
        The tick's value.
    pos : int, optional
        The tick's index (matplotlib's formatter signature; unused).

    Returns
    -------
    str
        ``'10'`` and the exponent in superscript characters for a whole decade, ``%g`` for
        another positive value, ``''`` for a non-positive or non-finite one.
    """
    if not (x > 0 and math.isfinite(x)):
        return ""
    exponent = math.log10(x)
    n = round(exponent)
    if abs(exponent - n) > 1e-9:
        return f"{x:g}"
    return "10" + str(n).translate(_SUPERSCRIPT)


def log_axis(ax: Axes, axis: str = "y") -> None:
    """Log scale with decade ticks only (readable over 12 decades, cheap to draw), labelled
    ``10⁻³`` (:func:`decade_label`).

    Parameters
    ----------
    ax : Axes
        The axes.
    axis : {'y', 'x'}
        Which axis.
    """
    getattr(ax, f"set_{axis}scale")("log")
    target = ax.yaxis if axis == "y" else ax.xaxis
    target.set_major_locator(LogLocator(base=10.0, numticks=8))
    target.set_major_formatter(FuncFormatter(decade_label))
    target.set_minor_locator(NullLocator())


def panel_title(ax: Axes, text: str, **kwargs) -> None:
    """The title of a panel, at matplotlib's default place just above the axes.

    Set at a fixed height (``y=1``): left to place it itself, matplotlib measures every tick
    label of the panel's y axis at each draw to keep the title clear of ticks or an offset
    text above the axes, which these panels do not have (about 5 % of the time drawing
    ``hhc demo``'s figures took).  A panel given this title must not have them either.

    Parameters
    ----------
    ax : Axes
        The panel.
    text : str
        The title.
    **kwargs
        Passed to :meth:`~matplotlib.axes.Axes.set_title` (``fontsize``, ``loc``, ...).
    """
    ax.set_title(text, y=1.0, **kwargs)


def decade_limits(ax: Axes, values: np.ndarray) -> None:
    """y limits at whole decades around ``values`` (at least two labelled ticks).

    Parameters
    ----------
    ax : Axes
        A log-scaled axes.
    values : numpy.ndarray
        The values drawn (non-positive and non-finite ones ignored).
    """
    v = values[np.isfinite(values) & (values > 0)]
    if v.size:
        lo, hi = math.floor(math.log10(v.min())), math.ceil(math.log10(v.max()))
        ax.set_ylim(10.0**lo, 10.0 ** max(hi, lo + 1))


def log_floor(values: np.ndarray) -> float:
    """A decade below the smallest non-negligible magnitude, and at least
    :data:`RELATIVE_FLOOR` x the largest (the open-loop level, in a figure with the baseline).

    Parameters
    ----------
    values : numpy.ndarray
        Values to be drawn on a log axis.

    Returns
    -------
    float
        The bottom of the axis (a whole decade).
    """
    a = np.abs(values[np.isfinite(values)])
    top = float(a.max()) if a.size else 1.0
    least = max(LOG_FLOOR_G, RELATIVE_FLOOR * top)
    keep = a[a > least]
    low = float(keep.min()) if keep.size else top
    if not low > 0:
        return LOG_FLOOR_G
    return 10.0 ** max(math.floor(math.log10(low)), math.ceil(math.log10(least)))


def relative_floor(baseline) -> float:
    """The bottom of a log vibration axis: :data:`RELATIVE_FLOOR` x the largest open-loop
    value (:data:`LOG_FLOOR_G` without a positive one).

    Parameters
    ----------
    baseline : array_like
        The open-loop (baseline) values [g].

    Returns
    -------
    float
    """
    b = np.asarray(baseline, dtype=float).ravel()
    b = b[np.isfinite(b) & (b > 0)]
    return RELATIVE_FLOOR * float(b.max()) if b.size else LOG_FLOOR_G


def floor_note(floor_fraction: float = RELATIVE_FLOOR) -> str:
    """The note of a clipped log axis: ``'floor: 1e-6 x open loop'``.

    Parameters
    ----------
    floor_fraction : float, optional
        The floor as a fraction of the open-loop level.

    Returns
    -------
    str
    """
    return f"floor: {floor_fraction:.0e} x open loop".replace("e-0", "e-")


def staggered_markers(index: int, count: int, points: int, *, per_line: int = 10) -> dict:
    """``Axes.plot`` keywords that put ``per_line`` markers on the ``index``-th of ``count``
    lines, shifted against the other lines' so that coinciding lines all stay visible.

    Parameters
    ----------
    index, count : int
        The line and the number of lines sharing the axes.
    points : int
        Points of the line.
    per_line : int
        Markers per line.

    Returns
    -------
    dict
        ``markevery`` (offset, step) and ``markersize``.
    """
    step = max(points // max(per_line, 1), 1)
    offset = (index * step) // max(count, 1)
    return {"markevery": (offset, step), "markersize": 4.5}


def draw_bars(ax: Axes, x, vals, width, *, color, label, scale: str, floor: float):
    """Bars of ``vals``; on a log axis magnitudes with negative components hatched and a
    marker at the floor for the values below it (a residual at round-off stays visible).

    Parameters
    ----------
    ax : Axes
        The axes.
    x : array_like
        Bar positions.
    vals : array_like
        Signed values.
    width : float
        Bar width.
    color : str
        Bar colour.
    label : str
        Label of the bar container.
    scale : {'log', 'symlog', 'linear'}
        Axis scale the bars are drawn for.
    floor : float
        Bottom of a log axis.

    Returns
    -------
    (BarContainer, Line2D or None)
        The bars and the below-the-floor markers.
    """
    vals = np.asarray(vals, dtype=float)
    if scale != "log":
        return ax.bar(x, vals, width, color=color, label=label), None
    mag = np.abs(vals)
    bc = ax.bar(x, mag, width, color=color, label=label, edgecolor="white", linewidth=0.3)
    for patch, v in zip(bc, vals, strict=True):
        if v < 0:
            patch.set_hatch("////")
            patch.set_edgecolor("0.15")
    low = mag < floor
    marks = None
    if np.any(low):
        (marks,) = ax.plot(
            np.asarray(x)[low],
            np.full(int(low.sum()), floor * 1.8),
            linestyle="none",
            marker="v",
            markersize=5,
            color=color,
            markeredgecolor="0.15",
            markeredgewidth=0.4,
            label=f"_{label} below floor",
        )
    return bc, marks


def log_bar_keys() -> tuple[list[Artist], list[str]]:
    """Legend keys of bars drawn by :func:`draw_bars` on a log axis: the hatch of a negative
    component and the marker of a value below the axis.

    Returns
    -------
    (list of Artist, list of str)
        The handles and their labels.
    """
    hatch = Patch(facecolor="white", edgecolor="0.15", hatch="////")
    below = Line2D([], [], linestyle="none", marker="v", color="0.6", markeredgecolor="0.15")
    return [hatch, below], ["negative component", "below the axis (~0)"]


def set_bar_scale(ax: Axes, scale: str, floor: float, top: float) -> None:
    """Scale and limits of a bar axes (a zero line on signed axes).

    Parameters
    ----------
    ax : Axes
        The axes.
    scale : {'log', 'symlog', 'linear'}
        Axis scale.
    floor : float
        Bottom of a log axis, linear threshold of a symlog one.
    top : float
        Largest magnitude drawn.
    """
    if scale == "log":
        log_axis(ax)
        ax.set_ylim(floor, 2.0 * top)
    elif scale == "symlog":
        ax.set_yscale("symlog", linthresh=floor, linscale=0.5)
        ax.axhline(0.0, color="k", linewidth=0.6)
    else:
        ax.axhline(0.0, color="k", linewidth=0.6)


def check_scale(scale: str) -> str:
    """The scale name, checked.

    Parameters
    ----------
    scale : str
        ``'log'``, ``'symlog'`` or ``'linear'``.

    Returns
    -------
    str

    Raises
    ------
    InputError
        For another name.
    """
    if scale not in ("log", "symlog", "linear"):
        raise InputError(f"scale = {scale!r}; allowed: 'log', 'symlog', 'linear'")
    return scale


def revolution_window(revolutions, total: int) -> tuple[float, float]:
    """The ``(first, last)`` revolutions shown, checked (``None``: the whole run), ``last``
    clipped to the run's ``total`` revolutions.

    Parameters
    ----------
    revolutions : (float, float) or None
        The zoom asked for.
    total : int
        Revolutions of the run.

    Returns
    -------
    (float, float)

    Raises
    ------
    InputError
        If ``revolutions`` is not an increasing pair.
    """
    if revolutions is None:
        return 0.0, float(total)
    try:
        lo, hi = (float(v) for v in revolutions)
    except (TypeError, ValueError):
        raise InputError(
            f"revolutions = {revolutions!r} must be a pair (first, last) or None"
        ) from None
    if not hi > lo:
        raise InputError(f"revolutions = {revolutions!r}: last must exceed first")
    return lo, min(hi, float(total))


def revolution_samples(t, y, steps: int, first: float, last: float, envelope: bool):
    """The samples of ``y`` in [first, last], or its per-revolution max and min as one line
    (maxima, a gap, minima) at each revolution's middle.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times [rev].
    y : numpy.ndarray
        Samples.
    steps : int
        Samples per revolution.
    first, last : float
        The window [rev].
    envelope : bool
        Per-revolution envelope instead of the samples.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        x [rev] and y of the line.
    """
    if not envelope:
        sel = (t >= first) & (t <= last)
        return t[sel], y[sel]
    n = y.size // steps
    mid = t[: n * steps].reshape(n, steps).mean(axis=1)
    per = y[: n * steps].reshape(n, steps)
    keep = (mid >= first) & (mid <= last)
    gap = np.array([np.nan])
    xs = np.concatenate([mid[keep], gap, mid[keep]])
    return xs, np.concatenate([per.max(axis=1)[keep], gap, per.min(axis=1)[keep]])


class InViewLocator(Locator):
    """The ticks of ``locator`` that lie inside the view, and no others.

    Matplotlib's locators return a tick or a decade beyond each end of the view, and the axis
    builds a tick (two lines, a grid line and two labels, about 0.6 ms) for each before it
    drops the ones outside: a sixth of the ticks of ``hhc demo``'s figures were built and never
    drawn.  The ticks drawn are the same.

    Parameters
    ----------
    locator : matplotlib.ticker.Locator
        The locator whose ticks are kept.
    """

    def __init__(self, locator: Locator):
        self.locator = locator

    def set_axis(self, axis) -> None:  # noqa: D102 (matplotlib's)
        super().set_axis(axis)
        self.locator.set_axis(axis)

    def __call__(self):
        locs = np.asarray(self.locator(), dtype=float)
        if self.axis is None or not locs.size:
            return locs
        return locs[in_view(self.axis, locs)]

    def tick_values(self, vmin, vmax):  # noqa: D102 (matplotlib's)
        return self.locator.tick_values(vmin, vmax)

    def view_limits(self, vmin, vmax):  # noqa: D102 (matplotlib's)
        return self.locator.view_limits(vmin, vmax)

    def nonsingular(self, v0, v1):  # noqa: D102 (matplotlib's)
        return self.locator.nonsingular(v0, v1)


def in_view(axis, locs: np.ndarray) -> np.ndarray:
    """Which of ``locs`` [data] lie inside ``axis``'s view, with matplotlib's tolerance for the
    ticks it draws (1e-10 of the view, on the axis's scale).

    Parameters
    ----------
    axis : matplotlib.axis.Axis
        The axis.
    locs : numpy.ndarray
        Positions [data].

    Returns
    -------
    numpy.ndarray of bool
    """
    scale = axis.get_transform()
    lo, hi = sorted(scale.transform(np.asarray(axis.get_view_interval(), dtype=float)))
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.asarray(scale.transform(locs), dtype=float)
    tol = 1e-10 * max(hi - lo, abs(hi), abs(lo), 1e-300)
    return np.isfinite(t) & (t >= lo - tol) & (t <= hi + tol)


def ticks_in_view(fig: Figure) -> None:
    """Give every axis of ``fig`` its major locator's ticks inside the view only
    (:class:`InViewLocator`: the same ticks drawn, none built for nothing).  Fixed ticks
    (``set_xticks``) are left as they are: their labels go by position.

    Parameters
    ----------
    fig : Figure
        A finished figure.
    """
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            locator = axis.get_major_locator()
            if not isinstance(locator, NullLocator | FixedLocator | InViewLocator):
                axis.set_major_locator(InViewLocator(locator))


#: a time window longer than this [rev] is drawn as per-revolution envelopes (by default)
ENVELOPE_ABOVE_REVS = 12.0
