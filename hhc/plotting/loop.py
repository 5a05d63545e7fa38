"""Plot of the loop analysis: the exact loop radius over the model-error plane.

The function takes a :class:`~hhc.analysis.loop.RadiusMap` and returns a handle; the figure is
a :class:`matplotlib.figure.Figure` (no pyplot state), saved with ``handle.figure.savefig``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import QuadMesh
from matplotlib.colorbar import Colorbar
from matplotlib.contour import QuadContourSet
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from hhc.analysis.loop import ModelUncertainty, RadiusMap

__all__ = ["RadiusMapPlotHandle", "radius_map_plot"]


@dataclass(frozen=True)
class RadiusMapPlotHandle:
    """Handle of :func:`radius_map_plot`.

    Attributes
    ----------
    figure : the matplotlib Figure
    axes : the map's axes (phase error on x, gain error on y)
    mesh : the colour map of the radius
    boundary : the contour at radius 1 (the stability boundary; empty if none on the grid)
    colorbar : the colour bar
    nominal : the marker at the exact model (phase 0, gain 1)
    uncertainty_box : the declared model-error set, if given
    """

    figure: Figure
    axes: Axes
    mesh: QuadMesh
    boundary: QuadContourSet
    colorbar: Colorbar
    nominal: Line2D
    uncertainty_box: Rectangle | None


def radius_map_plot(
    rmap: RadiusMap,
    *,
    per_revolution: bool = False,
    uncertainty: ModelUncertainty | None = None,
    vmax: float = 1.5,
    title: str | None = None,
) -> RadiusMapPlotHandle:
    """Colour map of the exact loop radius over phase error x gain error of the model.

    Parameters
    ----------
    rmap : RadiusMap
        From :func:`hhc.analysis.loop.radius_map`.
    per_revolution : bool
        Show ``radius ** (1 / period)`` (contraction per revolution) instead of per update.
    uncertainty : ModelUncertainty, optional
        Declared model-error set, drawn as a rectangle.
    vmax : float
        Upper end of the colour scale (> 1); larger radii saturate.
    title : str, optional
        Axes title.

    Returns
    -------
    RadiusMapPlotHandle
    """
    if not isinstance(rmap, RadiusMap):
        raise TypeError(f"rmap must be a RadiusMap; got {type(rmap).__name__}")
    if not vmax > 1.0:
        raise ValueError(f"vmax must be > 1; got {vmax!r}")
    data = rmap.per_revolution if per_revolution else rmap.radius
    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.subplots()
    mesh = ax.pcolormesh(
        rmap.phase_deg, rmap.gain, data.T, shading="nearest", vmin=0.0, vmax=vmax, cmap="viridis"
    )
    label = "radius per revolution" if per_revolution else f"radius per update ({rmap.period} rev)"
    cbar = fig.colorbar(mesh, ax=ax, label=label)
    levels = [1.0] if np.nanmin(data) < 1.0 < np.nanmax(data) else []
    boundary = ax.contour(
        rmap.phase_deg, rmap.gain, data.T, levels=levels or [np.nanmax(data) + 1.0], colors="k"
    )
    handles = []
    if levels:
        handles.append(Line2D([], [], color="k", label="stability boundary (radius 1)"))
    (nominal,) = ax.plot([0.0], [1.0], "w+", markersize=10, mew=2, label="exact model")
    handles.append(nominal)
    box = None
    if uncertainty is not None:
        g1, g2 = uncertainty.gain
        ph = uncertainty.phase_deg
        box = Rectangle(
            (-ph, g1),
            2 * ph,
            g2 - g1,
            fill=False,
            edgecolor="r",
            linewidth=1.5,
            label=f"declared set (+-{ph:g} deg, x{g1:g}-{g2:g})",
        )
        ax.add_patch(box)
        handles.append(box)
    ax.set_xlabel("model phase error [deg]")
    ax.set_ylabel("model gain error [x]")
    if title:
        ax.set_title(title)
    ax.legend(handles=handles, loc="lower right", fontsize="small")
    return RadiusMapPlotHandle(fig, ax, mesh, boundary, cbar, nominal, box)
