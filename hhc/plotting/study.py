"""Plots of :func:`hhc.compare` and :func:`hhc.sweep` results.

Every function takes a result and returns a :class:`~hhc.plotting.handle.PlotHandle`; figures are
built on :class:`matplotlib.figure.Figure` (no pyplot), so they work headless.  Save them with
``handle.figure.savefig(path)`` or all at once with :func:`write_plots`.  Controllers keep one
colour and line style in every figure (:mod:`hhc.plotting.style`); legends sit right of the
panels, outside the data.
"""

from __future__ import annotations

import gc
import math
import re
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from matplotlib.artist import Artist
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import ScalarFormatter

from hhc._collector import older_objects_frozen
from hhc._validation import check_int
from hhc.errors import InputError, ScenarioError
from hhc.plotting._layout import (
    ENVELOPE_ABOVE_REVS,
    RELATIVE_FLOOR,
    check_scale,
    decade_limits,
    draw_bars,
    floor_note,
    grid_figure,
    legend_outside,
    legend_width,
    log_axis,
    log_bar_keys,
    log_floor,
    panel_title,
    relative_floor,
    revolution_samples,
    revolution_window,
    set_bar_scale,
    staggered_markers,
    ticks_in_view,
)
from hhc.plotting._png import save_png
from hhc.plotting.handle import PlotHandle
from hhc.plotting.loads import power_plot
from hhc.plotting.style import BASELINE_STYLE, actuator_style, controller_style

__all__ = [
    "RESIDUAL_FLOOR_PERCENT",
    "axis_label",
    "deflection_plot",
    "harmonics_plot",
    "sweep_plot",
    "vibration_plot",
    "write_plots",
]

#: plain-text symbols: mathtext ($\theta$) is parsed at every draw
_GROUP_LABEL = {"swashplate": "root pitch θ", "servoflap": "flap η"}


def _runs_by_actuator(result) -> dict[str, list]:
    out: dict[str, list] = {}
    for r in result.runs:
        out.setdefault(r.actuators, []).append(r)
    return out


def _controller_legend(names: list[str], *, baseline: bool = True, markers: bool = False):
    handles = [Line2D([], [], **controller_style(n).line(marker=markers)) for n in names]
    labels = [controller_style(n).label for n in names]
    if baseline:
        handles.insert(0, Line2D([], [], **BASELINE_STYLE.line()))
        labels.insert(0, BASELINE_STYLE.label)
    return handles, labels


def vibration_plot(result, *, log: bool = True) -> PlotHandle:
    """N/rev vibration index per revolution [g] of every run, one axes per actuator set, with
    the open-loop baseline (dashed).

    On the (default) log axis the values are clipped at :data:`RELATIVE_FLOOR` (1e-6) of the
    largest open-loop level, the bottom of the axis: a residual below it is cancelled, and
    the round-off floor would add ten decades of empty axis.  Each controller's line carries
    its marker at positions shifted against the others', so lines that coincide (``hhc``,
    ``hhc-clipped`` and ``allocation`` while no limit binds) all stay visible.

    Parameters
    ----------
    result : ComparisonResult
        A comparison (:func:`hhc.compare`).
    log : bool, optional
        Logarithmic vibration axis, clipped at the floor.

    Returns
    -------
    PlotHandle
        One Axes per actuator set; ``lines`` labelled ``'<actuator>/<controller>'``; artists
        ``titles`` (of the panels), ``reference_lines`` (the baselines) and ``floor`` (the
        bottom of the log axis [g], or None on a linear one).
    """
    groups = _runs_by_actuator(result)
    names = list(result.controllers)
    handles, labels = _controller_legend(names, markers=True)
    fig, grid = grid_figure(
        1, len(groups), panel=(3.6, 2.9), legend=legend_width(labels), sharey=True
    )
    axes = grid[0]
    floor = relative_floor([r.simulation.baseline for r in result.runs]) if log else None
    lines, refs, titles = [], [], []
    for ax, (act, runs) in zip(axes, groups.items(), strict=True):
        sim0 = runs[0].simulation
        revs = np.arange(sim0.revolutions)
        (b,) = ax.plot(revs, sim0.baseline, label=f"{act}/open loop", **BASELINE_STYLE.line())
        refs.append(b)
        for r in runs:
            v = r.simulation.vibration
            k = names.index(r.controller) if r.controller in names else 0
            (ln,) = ax.plot(
                revs,
                np.maximum(v, floor) if floor is not None else v,
                label=f"{act}/{r.controller}",
                **controller_style(r.controller).line(marker=True)
                | staggered_markers(k, len(names), revs.size),
            )
            lines.append(ln)
        ax.set_xlabel("revolution")
        ax.set_xlim(0, revs[-1])
        panel_title(ax, act, fontsize=10)
        titles.append(act)
        ax.grid(True, linewidth=0.3, alpha=0.6)
    ylabel = "N/rev vibration index [g]"
    if floor is not None:
        log_axis(axes[0])
        top = max(float(np.max(r.simulation.baseline)) for r in result.runs)
        low = min(float(np.min(ln.get_ydata())) for ln in lines)  # the floor, if cancelled
        bottom = floor if low <= floor else 10.0 ** math.floor(math.log10(low))
        axes[0].set_ylim(bottom, 10.0 ** math.ceil(math.log10(top) + 0.05))
        ylabel += "\n" + floor_note()
    axes[0].set_ylabel(ylabel)
    leg = legend_outside(fig, handles, labels, anchor=axes[0], title="controller")
    artists = {"titles": tuple(titles), "reference_lines": tuple(refs), "floor": floor}
    ticks_in_view(fig)
    return PlotHandle(fig, axes, lines, leg, artists)


def deflection_plot(
    result,
    *,
    blade: int = 0,
    revolutions: tuple[float, float] | None = None,
    envelope: bool | None = None,
) -> PlotHandle:
    """Blade ``blade`` (0 = blade 1) actuator deflection [deg] against revolutions for every
    run, one axes per actuator set and actuator group, with the +-limit lines.

    The whole run is shown by default.  At 3/rev a long window is a solid band, so a window
    of more than :data:`ENVELOPE_ABOVE_REVS` revolutions is drawn as the per-revolution
    envelope (the largest and smallest deflection of each revolution: the transient, the
    steady amplitude and the margin to the limit); a zoom into a few revolutions shows the
    samples themselves.

    Parameters
    ----------
    result : ComparisonResult
        A comparison (:func:`hhc.compare`).
    blade : int, optional
        Blade index q, 0 .. N-1 (0 = blade 1, at psi_q = psi).
    revolutions : (float, float) or None, optional
        Zoom: ``(first, last)`` revolutions to show (e.g. ``(0, 8)`` for the loop
        transient); ``None`` (default) shows the whole run.
    envelope : bool or None, optional
        Draw the per-revolution envelope (True) or every sample (False); ``None`` (default)
        chooses by the window's length.

    Returns
    -------
    PlotHandle
        One Axes per actuator set and group; one line per run and panel, labelled
        ``'<actuator>/<controller>/<group>'`` (an envelope is one line: the maxima, a gap, the
        minima); artists ``titles`` and ``reference_lines`` (the +-limit lines).

    Raises
    ------
    InputError
        If ``blade`` is out of range or ``revolutions`` is not an increasing pair.
    """
    panels = []
    for act, runs in _runs_by_actuator(result).items():
        for g in runs[0].limit_deg:
            panels.append((act, g, runs))
    total = max(r.simulation.revolutions for r in result.runs)
    first, last = revolution_window(revolutions, total)
    names = list(result.controllers)
    handles, labels = _controller_legend(names, baseline=False, markers=True)
    handles.append(Line2D([], [], color="k", linestyle=":", linewidth=1.0))
    labels.append("blade limit")
    ncol = min(len(panels), 2)
    nrow = int(np.ceil(len(panels) / ncol))
    fig, grid = grid_figure(
        nrow,
        ncol,
        panel=(4.6, 2.3),
        legend=legend_width(labels),
        sharex=True,
        wspace=0.75,
        hspace=0.45,
    )
    axes = list(grid.ravel())
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    lines, refs, titles = [], [], []
    env = False
    for ax, (act, g, runs) in zip(axes, panels, strict=False):
        sim0 = runs[0].simulation
        blade = check_int("blade", blade, 0, error=InputError)
        if blade >= sim0.plant.n_blades:
            raise InputError(f"blade = {blade} must be in 0..{sim0.plant.n_blades - 1}")
        revs = sim0.revs
        env = (last - first > ENVELOPE_ABOVE_REVS) if envelope is None else bool(envelope)
        for r in runs:
            d = r.simulation.blade_deflection[g][blade]
            steps = r.simulation.steps_per_rev
            xs, ys = revolution_samples(revs, d, steps, first, last, env)
            k = names.index(r.controller) if r.controller in names else 0
            # markers shifted per controller: lines that coincide stay visible
            style = controller_style(r.controller).line(marker=True)
            style |= staggered_markers(k, len(names), xs.size // 2 if env else xs.size)
            style["linewidth"] = min(style["linewidth"], 1.2)
            if env:  # the same marks on the maxima and the minima
                offset, step = style["markevery"]
                n = xs.size // 2
                style["markevery"] = [
                    i for i in range(xs.size) if i != n and (i % (n + 1)) % step == offset % step
                ]
            (ln,) = ax.plot(xs, ys, label=f"{act}/{r.controller}/{g}", **style)
            lines.append(ln)
        lim = runs[0].limit_deg[g]
        for sgn in (1, -1):
            refs.append(
                ax.axhline(sgn * lim, color="k", linestyle=":", linewidth=1.0, label=f"_limit {g}")
            )
        ax.set_ylim(-1.15 * lim, 1.15 * lim)
        # no offset text above the axes (a tiny limit would get one): the title's place is fixed
        ax.ticklabel_format(axis="y", style="plain", useOffset=False)
        ax.set_xlim(first, min(last, float(sim0.revolutions)))
        title = f"{act}: {_GROUP_LABEL.get(g, g)}, blade {blade + 1} (limit ±{lim:g} deg)"
        panel_title(ax, title, fontsize=9)
        titles.append(title)
        ax.set_ylabel("max, min per rev [deg]" if env else "deflection [deg]")
        ax.grid(True, linewidth=0.3, alpha=0.6)
    for ax in grid[-1]:
        ax.set_xlabel("revolution")
    if len(panels) % ncol:  # the last row is short: label the panel above the empty slot
        axes[len(panels) - ncol].xaxis.set_tick_params(labelbottom=True)
        axes[len(panels) - ncol].set_xlabel("revolution")
    leg = legend_outside(fig, handles, labels, anchor=axes[0], title="controller")
    artists = {"titles": tuple(titles), "reference_lines": tuple(refs)}
    ticks_in_view(fig)
    return PlotHandle(fig, axes[: len(panels)], lines, leg, artists)


def harmonics_plot(result, *, scale: str = "log") -> PlotHandle:
    """N/rev hub-load harmonics [g] of the open loop (baseline) and of each controller's last
    revolution, grouped bars per harmonic, one axes per actuator set.

    Parameters
    ----------
    result : ComparisonResult
        A comparison (:func:`hhc.compare`).
    scale : {'log', 'symlog', 'linear'}, optional
        ``'log'`` (default): bar heights are magnitudes on a log axis down to a decade below
        the smallest residual, negative components hatched, so a residual of 1e-9 g stays
        visible next to a 0.05 g baseline; ``'symlog'``: signed values, linear below that
        floor; ``'linear'``: signed values.

    Returns
    -------
    PlotHandle
        One Axes per actuator set; artists ``bars`` (one bar container per series, panel by
        panel, labelled ``'<actuator>/baseline'`` and ``'<actuator>/<controller>'``: the
        handle's ``labels``), ``titles`` and ``scale``.

    Raises
    ------
    InputError
        For an unknown ``scale``.
    """
    scale = check_scale(scale)
    groups = _runs_by_actuator(result)
    names = list(result.controllers)
    base_color = "0.6"
    keys, key_labels = log_bar_keys() if scale == "log" else ([], [])
    handles: list[Artist] = [Patch(color=base_color, label="baseline")]
    handles += [Patch(color=controller_style(n).color) for n in names] + keys
    labels = ["open loop (baseline)"] + [controller_style(n).label for n in names] + key_labels
    everything = np.concatenate(
        [
            np.concatenate(
                [runs[0].simulation.baseline_harmonics[-1]]
                + [r.simulation.harmonics[-1] for r in runs]
            )
            for runs in groups.values()
        ]
    )
    floor = log_floor(everything)
    top = float(np.max(np.abs(everything))) or 1.0
    fig, grid = grid_figure(
        1, len(groups), panel=(3.8, 2.9), legend=legend_width(labels), sharey=True, bottom=0.75
    )
    axes = grid[0]
    bars, titles = [], []
    for ax, (act, runs) in zip(axes, groups.items(), strict=True):
        sim0 = runs[0].simulation
        hnames = list(sim0.harmonic_names)
        x = np.arange(len(hnames))
        series = [("baseline", sim0.baseline_harmonics[-1], base_color)]
        series += [
            (r.controller, r.simulation.harmonics[-1], controller_style(r.controller).color)
            for r in runs
        ]
        width = 0.84 / len(series)
        for k, (name, vals, color) in enumerate(series):
            label = f"{act}/{name}"
            bc, _ = draw_bars(
                ax,
                x + (k - (len(series) - 1) / 2) * width,
                vals,
                width,
                color=color,
                label=label,
                scale=scale,
                floor=floor,
            )
            bars.append(bc)
        ax.set_xticks(x, hnames, rotation=30, ha="right", rotation_mode="anchor", fontsize=8)
        panel_title(ax, act, fontsize=10)
        titles.append(act)
        ax.grid(True, axis="y", linewidth=0.3, alpha=0.6)
    set_bar_scale(axes[0], scale, floor, top)
    axes[0].set_ylabel(
        "|N/rev harmonic| [g], last revolution" if scale == "log" else "N/rev harmonic [g]"
    )
    leg = legend_outside(fig, handles, labels, anchor=axes[0], title="series")
    artists = {"bars": tuple(bars), "titles": tuple(titles), "scale": scale}
    ticks_in_view(fig)
    return PlotHandle(fig, axes, (), leg, artists)


def write_plots(result, outdir, *, dpi: int = 110) -> dict[str, Path]:
    """Write ``compare_vibration.png``, ``compare_deflection.png``, ``compare_harmonics.png``
    and (when its runs have actuator loads) ``compare_power.png``
    (:func:`hhc.plotting.loads.power_plot`) of a comparison to ``outdir`` (created).

    Parameters
    ----------
    result : ComparisonResult
        A comparison (:func:`hhc.compare`).
    outdir : str or pathlib.Path
        Output folder (created with its parents).
    dpi : int, optional
        Resolution in dots per inch.

    Returns
    -------
    dict of str to pathlib.Path
        ``'vibration'``, ``'deflection'``, ``'harmonics'`` (, ``'power'``) -> file written.
    """
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    figures: list[tuple[str, Callable[..., PlotHandle]]] = [
        ("vibration", vibration_plot),
        ("deflection", deflection_plot),
        ("harmonics", harmonics_plot),
    ]
    if any("actuator_power_W" in r.summary for r in result.runs):
        figures.append(("power", power_plot))
    with older_objects_frozen(), _one_pass_per_figure() as figure_done:
        for name, fn in figures:
            h = fn(result)
            path = out / f"compare_{name}.png"
            save_png(h.figure, path, dpi=dpi, level=PNG_COMPRESS_LEVEL)
            paths[name] = path
            del h
            figure_done()
    return paths


@contextmanager
def _one_pass_per_figure() -> Iterator[Callable[[], None]]:
    """The collector paused while a figure is built and drawn, and one pass over the young
    objects after it (the callable yielded), which frees the figure just saved.

    Building and drawing one of the demo's figures makes ~3 x 10^4 container objects; with the
    collector on, they start several collections of the middle and oldest generations, each
    walking every object made since the block began (:func:`older_objects_frozen` keeps the
    older ones out): a tenth to a fifth of the CPU time of :func:`write_plots`.  One young pass
    per figure walks each object once and keeps at most one figure in memory.  Nothing is
    changed when the caller has disabled the collector.
    """
    if not gc.isenabled():
        yield lambda: None
        return

    def young_pass() -> None:
        gc.collect(0)

    gc.disable()
    try:
        yield young_pass
    finally:
        gc.enable()


#: zlib level of the PNG files :func:`write_plots` writes (:func:`hhc.plotting._png.save_png`,
#: no row filter): 3 encodes one of the demo's figures in ~9 ms against ~30 ms for Pillow's
#: (``savefig``'s) at the same level, in files 3 % smaller; 6 takes twice as long
PNG_COMPRESS_LEVEL = 3


#: readable axis labels of sweep columns and parameters (units in brackets)
AXIS_LABELS = {
    "mu": r"advance ratio $\mu$",
    "flight.mu": r"advance ratio $\mu$",
    "flap_span": "servoflap span r/R",
    "rotor.flaps": "servoflap span r/R",
    "alpha": r"HHC relaxation $\alpha$",
    "controller.alpha": r"HHC relaxation $\alpha$",
    "vibration_reduction_percent": "vibration reduction [%]",
    "baseline_vibration_g": "open-loop vibration index [g]",
    "final_vibration_g": "final vibration index [g]",
    "converged_rev": "revolutions to converge",
    "limit_violations": "revolutions over a limit",
    "predicted_spectral_radius": r"predicted loop radius $\rho$ per update",
    "capacity_g": "disturbance capacity [g]",
    "alpha_d_deg": "disk angle [deg]",
    "ct_sigma": r"blade loading $C_T/\sigma$",
}
_GROUP_WORDS = {"swashplate": "root pitch", "servoflap": "servoflap"}


def axis_label(column: str) -> str:
    """Readable label of a sweep column or parameter.

    ``peak_servoflap_deg`` -> ``'peak servoflap deflection [deg]'``, other names with their
    unit suffix (``_deg``, ``_g``, ``_percent``) turned into a bracketed unit.

    Parameters
    ----------
    column : str
        Row column or scenario key.

    Returns
    -------
    str
    """
    if column in AXIS_LABELS:
        return AXIS_LABELS[column]
    m = re.fullmatch(r"(steady_peak|peak|limit)_(\w+?)_deg", column)
    if m:
        kind = {"steady_peak": "steady peak", "peak": "peak", "limit": "limit of"}[m.group(1)]
        what = _GROUP_WORDS.get(m.group(2), m.group(2))
        return f"{kind} {what} deflection [deg]"
    name = column.rsplit(".", 1)[-1]
    for suffix, unit in (("_deg", "deg"), ("_percent", "%"), ("_g", "g")):
        if name.endswith(suffix):
            return f"{name[: -len(suffix)].replace('_', ' ')} [{unit}]"
    return name.replace("_", " ")


def _series_style(others: list[str], key: tuple, index: int) -> dict:
    if len(others) == 1 and others[0] in ("controller", "controller.name"):
        return controller_style(str(key[0])).line(marker=True)
    if len(others) == 1 and others[0] in ("actuators", "actuator", "actuators.use"):
        return actuator_style(str(key[0])).line(marker=True)
    return {"color": f"C{index % 10}", "marker": "os^Dv<>Ph*"[index % 10], "markersize": 4}


#: the bottom of a residual (100 - reduction) axis [% of the open loop]: 1e-6 of it
RESIDUAL_FLOOR_PERCENT = 100.0 * RELATIVE_FLOOR


def _residual_percent(row: dict, y: str) -> float:
    """100 - reduction [%], from the vibration columns when the row has them (the reduction
    itself rounds a residual below ~1e-13 % to zero)."""
    if row.get(y) is None:
        return np.nan
    base, final = row.get("baseline_vibration_g"), row.get("final_vibration_g")
    if y == "vibration_reduction_percent" and base and final is not None:
        value = 100.0 * float(final) / float(base)
    else:
        value = 100.0 - float(row[y])
    return max(value, RESIDUAL_FLOOR_PERCENT)  # a cancelled vibration: at the floor


def sweep_plot(result, x: str | None = None, y: str = "vibration_reduction_percent") -> PlotHandle:
    """``y`` against the swept parameter ``x`` (default: the first grid parameter), one line
    per combination of the other swept parameters; categorical x (e.g. flap spans) is placed
    at equal spacing.

    Axis labels are readable names with units (:func:`axis_label`).  A positive ``y``
    spanning more than two decades is drawn on a log axis; reductions that all exceed 99 %
    (or whose residuals span more than two decades) are drawn as the residual 100 - y [% of
    the open loop] on a log axis, where 99.9 % and 99.9999 % differ (a linear axis shows both
    as 100), clipped at
    :data:`RESIDUAL_FLOOR_PERCENT` (1e-6 of the open loop: a residual below it is cancelled).
    Linear axes never use an offset.

    Parameters
    ----------
    result : SweepResult
        A sweep (:func:`hhc.sweep`).
    x : str, optional
        Row column on the horizontal axis (default: the first grid parameter).
    y : str, optional
        Row column on the vertical axis (``None`` values are not drawn).

    Returns
    -------
    PlotHandle
        One Axes; one line per combination of the other swept parameters; artists ``x`` and
        ``y`` (the columns drawn) and ``transform`` (``'value'``, or ``'residual'``: 100 - y).

    Raises
    ------
    ScenarioError
        If the sweep has no rows or no such column.
    """
    rows = result.rows
    grid_names = list(result.grid)
    if x is None:
        x = grid_names[0]
    if not rows:
        raise ScenarioError("the sweep has no rows to plot")
    for name in (x, y):
        if name not in rows[0]:
            raise ScenarioError(f"no column {name!r} in the sweep; columns: {', '.join(rows[0])}")
    others = [g for g in grid_names if g != x]
    xs_all = list(dict.fromkeys(r[x] for r in rows))
    numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in xs_all)
    pos = {v: (float(v) if numeric else i) for i, v in enumerate(xs_all)}
    ys = np.array([np.nan if r[y] is None else float(r[y]) for r in rows])
    finite = ys[np.isfinite(ys)]
    transform = "value"
    if y.endswith("reduction_percent") and finite.size:
        residual = np.maximum(100.0 - finite, RESIDUAL_FLOOR_PERCENT)
        if finite.min() > 99.0 or residual.max() > 100.0 * residual.min():
            transform = "residual"
    series: dict[tuple, list] = {}
    for r in rows:
        series.setdefault(tuple(r[o] for o in others), []).append(r)
    labels = [
        ", ".join(f"{o} = {v}" for o, v in zip(others, key, strict=True)) or axis_label(y)
        for key in series
    ]
    show_legend = len(series) > 1 or bool(others)
    fig, grid = grid_figure(
        1,
        1,
        panel=(4.6, 3.0),
        legend=legend_width(labels) if show_legend else 0.0,
        left=0.95,
        top=0.25,
    )
    ax = grid[0, 0]
    lines = []
    for i, (key, rs) in enumerate(series.items()):
        rs = sorted(rs, key=lambda r: pos[r[x]])
        if transform == "residual":
            yv = np.array([_residual_percent(r, y) for r in rs])
        else:
            yv = np.array([np.nan if r[y] is None else float(r[y]) for r in rs])
        style = _series_style(others, key, i)
        # earlier series get larger markers: where series coincide (e.g. at the floor) each
        # shows as a ring around the next
        style["markersize"] = 4.0 + 2.0 * (len(series) - 1 - i)
        (ln,) = ax.plot([pos[r[x]] for r in rs], yv, label=labels[i], **style)
        lines.append(ln)
    if not numeric:
        ax.set_xticks(list(pos.values()), [str(v) for v in pos])
    ax.set_xlabel(axis_label(x))
    drawn = np.concatenate([ln.get_ydata() for ln in lines]).astype(float)
    drawn = drawn[np.isfinite(drawn)]
    if transform == "residual":
        decade_limits(ax, np.concatenate([drawn, [RESIDUAL_FLOOR_PERCENT]]))
        ax.set_ylim(bottom=RESIDUAL_FLOOR_PERCENT)
        log_axis(ax)
        ax.set_ylabel("final / open-loop vibration [%]\n(100 - reduction; " + floor_note() + ")")
    elif drawn.size and drawn.min() > 0 and drawn.max() > 100 * drawn.min():
        log_axis(ax)
        decade_limits(ax, drawn)
        ax.set_ylabel(axis_label(y))
    else:
        fmt = ScalarFormatter(useOffset=False)
        ax.yaxis.set_major_formatter(fmt)
        ax.set_ylabel(axis_label(y))
    if numeric:
        ax.xaxis.set_major_formatter(ScalarFormatter(useOffset=False))
    ax.grid(True, linewidth=0.3, alpha=0.6)
    leg = legend_outside(fig, lines, labels, anchor=ax) if show_legend else None
    return PlotHandle(fig, (ax,), lines, leg, {"x": x, "y": y, "transform": transform})
