"""What the reduction costs the actuators: vibration reduction against actuator power.

:func:`power_plot` puts every run of a comparison (:func:`hhc.compare`) at its vibration
reduction and its actuator power per blade at the achieved reduction (the summary's
``actuator_power_W``, :meth:`hhc.core.results.SimulationResult.actuator_loads`), one marker
shape per actuator set and one colour per controller (:mod:`hhc.plotting.style`).
"""

from __future__ import annotations

import numpy as np
from matplotlib.artist import Artist
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from hhc.errors import InputError
from hhc.plotting._layout import (
    RELATIVE_FLOOR,
    decade_limits,
    floor_note,
    grid_figure,
    legend_outside,
    legend_width,
    log_axis,
    panel_title,
    ticks_in_view,
)
from hhc.plotting.handle import PlotHandle
from hhc.plotting.style import actuator_style, controller_style

__all__ = ["power_plot"]

#: the power statistics of a run's summary a figure can show
STATISTICS = {
    "mean_abs": ("actuator_power_W", "mean absolute"),
    "peak": ("peak_actuator_power_W", "peak"),
}


def _residual(summary: dict) -> float:
    """Final / open-loop vibration [%] (100 - reduction, from the vibration indices: the
    reduction itself rounds a residual below ~1e-13 % to 100)."""
    base, final = summary["baseline_vibration_g"], summary["final_vibration_g"]
    if base and final is not None:
        return max(100.0 * float(final) / float(base), 1e-15)
    return max(100.0 - float(summary["vibration_reduction_percent"]), 1e-15)


def power_plot(result, *, statistic: str = "mean_abs") -> PlotHandle:
    """Vibration reduction against actuator power per blade, one marker per run.

    The power of a run is the sum over its actuator set's groups (swashplate and servoflap
    for ``both``) of the power per blade over the last 10 % of the run, on a log axis (a
    servoflap needs a small fraction of a swashplate's power).  When the residual vibrations
    span more than two decades the reduction is drawn as the residual, final / open-loop
    vibration [%] = 100 - reduction, on a log axis (where 99.9 % and 99.9999 % differ), clipped
    at 1e-6 of the open loop (:data:`hhc.plotting.study.RESIDUAL_FLOOR_PERCENT`) as the sweep
    plot is; otherwise as the reduction [%] itself.  Each controller's markers are a size
    smaller than the previous one's, so runs that coincide show as nested markers.

    Parameters
    ----------
    result : ComparisonResult
        A comparison (:func:`hhc.compare`) whose runs have actuator loads.
    statistic : {'mean_abs', 'peak'}, optional
        The summary's mean absolute power (``actuator_power_W``, default: what an actuator
        that cannot recover energy supplies) or its peak (``peak_actuator_power_W``).

    Returns
    -------
    PlotHandle
        One Axes; one line (a marker) per run, labelled ``'<actuator>/<controller>'``;
        artists ``power_W`` (label -> power drawn [W]), ``transform`` (``'residual'`` or
        ``'value'``) and ``statistic``.

    Raises
    ------
    InputError
        If ``statistic`` is unknown or no run has actuator loads (a result saved before they
        existed, or quasi-static inflow).
    """
    if statistic not in STATISTICS:
        raise InputError(f"statistic = {statistic!r}; allowed: {', '.join(STATISTICS)}")
    key, words = STATISTICS[statistic]
    runs = [r for r in result.runs if key in r.summary]
    if not runs:
        raise InputError(
            "no run of this comparison has actuator loads (a comparison saved before they "
            "were reported, or quasi-static inflow); run it again"
        )
    power = {f"{r.actuators}/{r.controller}": float(sum(r.summary[key].values())) for r in runs}
    residuals = np.array([_residual(r.summary) for r in runs])
    transform = "residual" if residuals.max() > 100.0 * residuals.min() else "value"
    controllers = list(dict.fromkeys(r.controller for r in runs))
    actuators = list(dict.fromkeys(r.actuators for r in runs))
    handles: list[Artist] = [Patch(color=controller_style(c).color) for c in controllers]
    labels = [controller_style(c).label for c in controllers]
    handles += [
        Line2D([], [], color="0.35", marker=actuator_style(a).marker, linestyle="none")
        for a in actuators
    ]
    labels += [actuator_style(a).label for a in actuators]
    fig, grid = grid_figure(1, 1, panel=(4.8, 3.2), legend=legend_width(labels), left=1.0)
    ax = grid[0, 0]
    lines = []
    for r in runs:
        label = f"{r.actuators}/{r.controller}"
        if transform == "residual":  # a cancelled vibration sits at the floor, not round-off
            y = max(_residual(r.summary), 100.0 * RELATIVE_FLOOR)
        else:
            y = r.vibration_reduction_percent
        # the controllers' markers shrink in turn: runs that coincide show as nested markers
        size = 10.0 - 6.0 * controllers.index(r.controller) / max(len(controllers), 2)
        (ln,) = ax.plot(
            [power[label]],
            [y],
            linestyle="none",
            marker=actuator_style(r.actuators).marker,
            markersize=size,
            markerfacecolor=controller_style(r.controller).color,
            markeredgecolor="0.15",
            markeredgewidth=0.6,
            label=label,
            clip_on=False,  # markers at the floor sit on the axis, whole
        )
        lines.append(ln)
    log_axis(ax, "x")
    xs = np.array([p for p in power.values() if p > 0])
    if xs.size:  # whole decades around the powers
        ax.set_xlim(10.0 ** np.floor(np.log10(xs.min())), 10.0 ** np.ceil(np.log10(xs.max())))
    ax.set_xlabel(f"actuator power per blade, {words} [W]")
    if transform == "residual":
        drawn = np.array([ln.get_ydata()[0] for ln in lines], dtype=float)
        floor = 100.0 * RELATIVE_FLOOR
        log_axis(ax)
        decade_limits(ax, np.concatenate([drawn, [floor]]))
        ax.set_ylim(bottom=floor)  # as the sweep plot: a cancelled vibration on the axis
        ax.set_ylabel("final / open-loop vibration [%]\n(100 - reduction; " + floor_note() + ")")
    else:
        ax.set_ylabel("vibration reduction [%]")
    panel_title(ax, "reduction against actuator power (last 10 % of the run)", fontsize=9)
    ax.grid(True, which="both", linewidth=0.3, alpha=0.6)
    leg = legend_outside(fig, handles, labels, anchor=ax, title="controller / actuators")
    artists = {"power_W": power, "transform": transform, "statistic": statistic}
    ticks_in_view(fig)
    return PlotHandle(fig, (ax,), lines, leg, artists)
