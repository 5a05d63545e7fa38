"""The one handle every figure function returns, as python-control's ``ControlPlot``.

A :class:`PlotHandle` holds the matplotlib figure, its axes in panel order, the data lines
(labelled), the legend, and a name-keyed mapping of the figure's other parts (reference
lines, bar containers, colour meshes and bars, and what was drawn, such as the plotted
values or the axis scale).  Those parts read as attributes too: ``handle.bars`` is
``handle.artists["bars"]``; each figure function's docstring lists its names.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from matplotlib.lines import Line2D

__all__ = ["PlotHandle"]


@dataclass(frozen=True)
class PlotHandle:
    """A figure and its parts (what every function of :mod:`hhc.plotting` returns).

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        The figure (``handle.figure.savefig(path)`` writes it).
    axes : sequence of Axes
        The panels, in panel order (kept as a tuple).
    lines : sequence of Line2D, optional
        The data lines, labelled (:attr:`labels`; kept as a tuple).
    legend : matplotlib.legend.Legend, optional
        The figure's (first) legend; a figure with one legend per panel row keeps the others
        in ``figure.legends``.
    artists : mapping of str to object, optional
        The figure's other named parts, also readable as attributes.

    Raises
    ------
    TypeError
        If ``figure`` is not a matplotlib figure or an entry of ``axes`` not an Axes.
    """

    figure: Figure
    axes: Sequence[Axes]
    lines: Sequence[Line2D] = ()
    legend: Legend | None = None
    artists: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.figure, Figure):
            raise TypeError(f"figure must be a matplotlib Figure; got {type(self.figure)!r}")
        axes = tuple(self.axes)
        if not all(isinstance(ax, Axes) for ax in axes):
            raise TypeError("axes must be matplotlib Axes")
        object.__setattr__(self, "axes", axes)
        object.__setattr__(self, "lines", tuple(self.lines))
        object.__setattr__(self, "artists", MappingProxyType(dict(self.artists)))

    @property
    def labels(self) -> tuple[str, ...]:
        """Labels of :attr:`lines` (of a bar figure: of its ``bars`` containers)."""
        labelled = self.lines or self.artists.get("bars", ())
        return tuple(str(a.get_label()) for a in labelled)

    def __getattr__(self, name: str) -> Any:
        # only reached for names that are not fields: the named artists
        artists = self.__dict__.get("artists", {})
        if name in artists:
            return artists[name]
        raise AttributeError(
            f"this plot handle has no {name!r}; it has figure, axes, lines, legend, labels"
            + "".join(f", {k}" for k in artists)
        )
