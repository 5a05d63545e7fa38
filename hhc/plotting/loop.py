"""Plots of the loop analysis: the exact loop radius over the model-error plane, a run's
convergence against that radius, and an identified controller's T error.

Each function takes data (:class:`~hhc.analysis.robustness.RadiusMap`,
:class:`~hhc.analysis.convergence.ConvergenceHistory`,
:class:`~hhc.analysis.identify.IdentificationHistory`) and returns a handle; figures are
:class:`matplotlib.figure.Figure` objects (no pyplot state), saved with
``handle.figure.savefig``.
"""

from __future__ import annotations

import numpy as np
from matplotlib.artist import Artist
from matplotlib.colors import TwoSlopeNorm
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from hhc._validation import check_real
from hhc.analysis.convergence import ConvergenceHistory
from hhc.analysis.identify import IdentificationHistory
from hhc.analysis.robustness import ModelUncertainty, RadiusMap
from hhc.plotting._layout import (
    decade_limits,
    grid_figure,
    legend_outside,
    legend_width,
    log_axis,
    staggered_markers,
)
from hhc.plotting.handle import PlotHandle
from hhc.plotting.style import BASELINE_STYLE, controller_style

__all__ = [
    "RADIUS_CMAP",
    "convergence_plot",
    "identification_plot",
    "radius_map_plot",
]


#: the diverging colour map of loop radii, centred on the critical radius 1 (blue: converges)
RADIUS_CMAP = "RdBu_r"


def radius_map_plot(
    rmap: RadiusMap,
    *,
    per_revolution: bool = False,
    uncertainty: ModelUncertainty | None = None,
    vmax: float = 1.5,
    title: str | None = None,
) -> PlotHandle:
    """Colour map of the exact loop radius over phase error x gain error of the model.

    Parameters
    ----------
    rmap : RadiusMap
        From :func:`hhc.analysis.robustness.radius_map`.
    per_revolution : bool
        Show ``radius ** (1 / period)`` (contraction per revolution) instead of per update.
    uncertainty : ModelUncertainty, optional
        Declared model-error set, drawn as a rectangle.
    vmax : float
        Upper end of the colour scale (> 1); larger radii saturate.  The map is diverging
        (:data:`RADIUS_CMAP`) and centred on radius 1, the stability boundary, whatever
        ``vmax`` is; the legend sits below the axes, outside the data.
    title : str, optional
        Axes title.

    Returns
    -------
    PlotHandle
        One Axes (phase error on x, gain error on y); ``lines``: the marker at the exact
        model (phase 0, gain 1); artists ``mesh`` (the colour map of the radius), ``boundary``
        (the contour at radius 1, the stability boundary; empty if none on the grid),
        ``colorbar``, ``nominal`` (the marker) and ``uncertainty_box`` (the declared
        model-error set, or None).

    Raises
    ------
    TypeError
        If ``rmap`` is not a RadiusMap.
    InputError
        If ``vmax`` is not a number > 1.
    """
    if not isinstance(rmap, RadiusMap):
        raise TypeError(f"rmap must be a RadiusMap; got {type(rmap).__name__}")
    vmax = check_real("vmax", vmax, lo=1.0, lo_open=True)
    data = rmap.per_revolution if per_revolution else rmap.radius
    fig, grid = grid_figure(
        1, 1, panel=(5.2, 3.4), right=0.35, top=0.4, bottom=0.6, legend_below=0.45
    )
    ax = grid[0, 0]
    # a diverging map centred on the critical radius 1: blue converges, red diverges, white
    # is the boundary, whatever vmax is
    norm = TwoSlopeNorm(vmin=0.0, vcenter=1.0, vmax=vmax)
    mesh = ax.pcolormesh(
        rmap.phase_deg, rmap.gain, data.T, shading="nearest", norm=norm, cmap=RADIUS_CMAP
    )
    label = "radius per revolution" if per_revolution else f"radius per update ({rmap.period} rev)"
    cbar = fig.colorbar(mesh, ax=ax, label=label, extend="max" if np.nanmax(data) > vmax else None)
    cbar.ax.axhline(1.0, color="k", linewidth=1.2)
    levels = [1.0] if np.nanmin(data) < 1.0 < np.nanmax(data) else []
    boundary = ax.contour(
        rmap.phase_deg, rmap.gain, data.T, levels=levels or [np.nanmax(data) + 1.0], colors="k"
    )
    handles: list[Artist] = []
    if levels:
        handles.append(Line2D([], [], color="k", label="stability boundary (radius 1)"))
    (nominal,) = ax.plot(
        [0.0], [1.0], "P", color="w", markeredgecolor="k", markersize=9, label="exact model"
    )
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
            edgecolor="k",
            linestyle="--",
            linewidth=1.5,
            label=f"declared set (+-{ph:g} deg, x{g1:g}-{g2:g})",
        )
        ax.add_patch(box)
        handles.append(box)
    ax.set_xlabel("model phase error [deg]")
    ax.set_ylabel("model gain error [x]")
    if title:
        ax.set_title(title, fontsize=10)
    leg = legend_outside(
        fig, handles, [str(h.get_label()) for h in handles], anchor=ax, below=True, ncol=2
    )
    artists = {
        "mesh": mesh,
        "boundary": boundary,
        "colorbar": cbar,
        "nominal": nominal,
        "uncertainty_box": box,
    }
    return PlotHandle(fig, (ax,), (nominal,), leg, artists)


def _as_list(data, cls) -> list:
    items = [data] if isinstance(data, cls) else list(data)
    if not items or not all(isinstance(d, cls) for d in items):
        raise TypeError(f"expected a {cls.__name__} or a sequence of them")
    return items


def _rate(x: float | None) -> str:
    return "-" if x is None else f"{x:.3f}"


def convergence_plot(history, *, title: str | None = None) -> PlotHandle:
    """Measured convergence against the predicted loop radius, one or several runs.

    Top: the distance of each revolution's N/rev harmonics from their final value [g] on a
    log axis, with the prediction rho^(n / P) from the first update (thin, same colour,
    dotted); the legend gives the predicted and observed rate per update.  Bottom: the
    command change of each update [deg] against the update number, the same prediction
    rho^k.  Controllers keep their colours (:mod:`hhc.plotting.style`).

    Parameters
    ----------
    history : ConvergenceHistory or sequence of them
        From :func:`hhc.analysis.convergence.convergence_history`.
    title : str, optional
        Figure title.

    Returns
    -------
    PlotHandle
        ``axes``: error per revolution, command increment per update; ``lines``: the measured
        ||z_n - z_final|| of each run (labelled with the predicted and observed rate); artists
        ``error_lines`` (the same), ``predicted_lines`` (the envelope rho^(n / P) of each run
        with a predicted radius) and ``increment_lines`` (||u_k - u_(k-1)|| of each run with
        updates).
    """
    items = _as_list(history, ConvergenceHistory)
    labels = [
        f"{h.controller or 'run'}: ρ {_rate(h.radius)} predicted, {_rate(h.observed_rate)} seen"
        for h in items
    ]
    fig, grid = grid_figure(
        2,
        1,
        panel=(5.4, 2.4),
        legend=legend_width(labels + ["predicted ρ^k (dotted)"]),
        hspace=0.6,
        left=0.95,
    )
    ax_e, ax_u = grid[:, 0]
    err, pred, inc = [], [], []
    handles = []
    for j, (h, label) in enumerate(zip(items, labels, strict=True)):
        st = controller_style(h.controller)
        # markers shifted per run: runs that converge alike (hhc-clipped and allocation
        # while no limit binds) stay visible
        marks = staggered_markers(j, len(items), len(h.revolutions))
        (le,) = ax_e.plot(
            h.revolutions,
            np.maximum(h.error, 1e-15),
            label=label,
            **st.line(marker=True) | marks,
        )
        err.append(le)
        handles.append(le)
        if h.radius is not None:
            (lp,) = ax_e.plot(
                h.revolutions,
                h.predicted,
                color=st.color,
                linestyle=":",
                linewidth=1.2,
                label=f"_{h.controller} predicted",
            )
            pred.append(lp)
        if h.increments.size:
            k = np.arange(1, h.increments.size + 1)
            (li,) = ax_u.plot(
                k,
                np.maximum(h.increments, 1e-15),
                label=f"_{h.controller}",
                **st.line(marker=True) | staggered_markers(j, len(items), k.size, per_line=15),
            )
            inc.append(li)
            if h.radius is not None:
                ax_u.plot(
                    k,
                    h.increments[0] * h.radius ** (k - 1.0),
                    color=st.color,
                    linestyle=":",
                    linewidth=1.2,
                    label=f"_{h.controller} predicted",
                )
    values = np.concatenate([ln.get_ydata() for ln in err])
    log_axis(ax_e)
    floor = max(float(np.nanmin(values)), 1e-15)
    decade_limits(ax_e, np.array([floor, float(np.nanmax(values))]))
    ax_e.set_xlabel("revolution")
    ax_e.set_ylabel("|z - z_final| [g]")
    ax_e.set_xlim(0, max(int(h.revolutions[-1]) for h in items))
    if inc:
        log_axis(ax_u)
        vals = np.concatenate([ln.get_ydata() for ln in inc])
        decade_limits(ax_u, vals[vals > 1e-15] if np.any(vals > 1e-15) else vals)
    else:
        ax_u.text(
            0.5,
            0.5,
            "no updates (sampled controller)",
            transform=ax_u.transAxes,
            ha="center",
            color="0.4",
        )
    ax_u.set_xlabel("update k")
    ax_u.set_ylabel("|u_k - u_(k-1)| [deg]")
    for ax in (ax_e, ax_u):
        ax.grid(True, linewidth=0.3, alpha=0.6)
    handles.append(Line2D([], [], color="0.3", linestyle=":", linewidth=1.2))
    leg = legend_outside(fig, handles, labels + ["predicted ρ^k (dotted)"], anchor=ax_e)
    ax_e.set_title(
        title or "convergence against the predicted loop radius (per update)", fontsize=10
    )
    artists = {"error_lines": tuple(err), "predicted_lines": tuple(pred)}
    return PlotHandle(fig, (ax_e, ax_u), err, leg, artists | {"increment_lines": tuple(inc)})


def identification_plot(history, *, title: str | None = None) -> PlotHandle:
    """An identified controller's T error against revolution, with the vibration below.

    Parameters
    ----------
    history : IdentificationHistory or sequence of them
        From :func:`hhc.analysis.identify.identification_history`.
    title : str, optional
        Figure title.

    Returns
    -------
    PlotHandle
        ``axes``: T error per update, vibration index per revolution; ``lines``: the
        ||T_hat - T|| / ||T|| of each run; artists ``error_lines`` (the same) and
        ``vibration_lines`` (the vibration of each run, and the first run's baseline last).
    """
    items = _as_list(history, IdentificationHistory)
    labels = [h.controller or "run" for h in items] + ["open loop (baseline)"]
    fig, grid = grid_figure(
        2, 1, panel=(5.4, 2.3), legend=legend_width(labels), sharex=True, hspace=0.3, left=0.95
    )
    ax_t, ax_v = grid[:, 0]
    err, vib = [], []
    for h in items:
        st = controller_style(h.controller)
        (le,) = ax_t.plot(
            h.revolutions, h.relative_error, label=h.controller or "run", **st.line(marker=True)
        )
        le.set_markersize(2.5)
        err.append(le)
        if h.vibration.size:
            (lv,) = ax_v.plot(
                np.arange(h.vibration.size) + 1.0,
                h.vibration,
                label=f"_{h.controller}",
                **st.line(),
            )
            vib.append(lv)
    if items[0].baseline.size:
        (lb,) = ax_v.plot(
            np.arange(items[0].baseline.size) + 1.0,
            items[0].baseline,
            label="open loop (baseline)",
            **BASELINE_STYLE.line(),
        )
        vib.append(lb)
    log_axis(ax_t)
    decade_limits(ax_t, np.concatenate([ln.get_ydata() for ln in err]))
    ax_t.set_ylabel("|T_hat - T| / |T|")
    if vib:
        log_axis(ax_v)
        decade_limits(ax_v, np.concatenate([ln.get_ydata() for ln in vib]))
    ax_v.set_ylabel("vibration index [g]")
    ax_v.set_xlabel("revolution")
    for ax in (ax_t, ax_v):
        ax.grid(True, linewidth=0.3, alpha=0.6)
    handles = err + ([vib[-1]] if items[0].baseline.size else [])
    leg = legend_outside(fig, handles, labels[: len(handles)], anchor=ax_t, title="controller")
    ax_t.set_title(title or "identification: T estimate against the true T", fontsize=10)
    artists = {"error_lines": tuple(err), "vibration_lines": tuple(vib)}
    return PlotHandle(fig, (ax_t, ax_v), err, leg, artists)
