"""Plots of :func:`hhc.compare` and :func:`hhc.sweep` results.

Every function takes a result and returns a frozen handle (figure, axes, lines); figures are
built on :class:`matplotlib.figure.Figure` (no pyplot), so they work headless.  Save them with
``handle.figure.savefig(path)`` or all at once with :func:`write_plots`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.container import BarContainer
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

__all__ = [
    "BarPlotHandle",
    "CompareAxesHandle",
    "SweepPlotHandle",
    "deflection_plot",
    "harmonics_plot",
    "sweep_plot",
    "vibration_plot",
    "write_plots",
]

_COLORS = {"hhc": "C0", "hhc-clipped": "C0", "hhc-rls": "C1", "allocation": "C2", "lqg": "C3"}
#: dashed allocation lines: they coincide with the clipped HHC's while no limit is reached
_STYLES = {"hhc": "-", "hhc-clipped": "-", "hhc-rls": "-.", "allocation": "--", "lqg": "-"}
_GROUP_LABEL = {"swashplate": "root pitch", "servoflap": "servoflap"}


@dataclass(frozen=True)
class CompareAxesHandle:
    """Handle of :func:`vibration_plot` and :func:`deflection_plot`.

    Attributes
    ----------
    figure : the matplotlib Figure
    axes : one Axes per panel (actuator set, or actuator set x group), in panel order
    titles : the panel titles (same order)
    lines : data lines, labelled ``'<actuator>/<controller>'`` (deflection: plus ``/<group>``)
    reference_lines : baselines (vibration) or +-limit lines (deflection)
    """

    figure: Figure
    axes: tuple[Axes, ...]
    titles: tuple[str, ...]
    lines: tuple[Line2D, ...]
    reference_lines: tuple[Line2D, ...]

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(line.get_label() for line in self.lines)


@dataclass(frozen=True)
class BarPlotHandle:
    """Handle of :func:`harmonics_plot`: one Axes per actuator set, one bar container per
    series (``'<actuator>/baseline'`` and ``'<actuator>/<controller>'``).

    Attributes
    ----------
    figure : the matplotlib Figure
    axes : one Axes per actuator set
    titles : the panel titles (same order)
    bars : one bar container per series, panel by panel
    labels : the series labels, in the order of ``bars``
    """

    figure: Figure
    axes: tuple[Axes, ...]
    titles: tuple[str, ...]
    bars: tuple[BarContainer, ...]
    labels: tuple[str, ...]


@dataclass(frozen=True)
class SweepPlotHandle:
    """Handle of :func:`sweep_plot`: one line per group of the other swept parameters.

    Attributes
    ----------
    figure : the matplotlib Figure
    axes : the one Axes
    lines : one line per combination of the other swept parameters
    x : the column on the horizontal axis
    y : the column on the vertical axis
    """

    figure: Figure
    axes: Axes
    lines: tuple[Line2D, ...]
    x: str
    y: str

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(line.get_label() for line in self.lines)


def _runs_by_actuator(result):
    out: dict[str, list] = {}
    for r in result.runs:
        out.setdefault(r.actuators, []).append(r)
    return out


def vibration_plot(result, *, log: bool = True) -> CompareAxesHandle:
    """N/rev vibration index per revolution [g] of every run, one axes per actuator set, with
    the open-loop baseline (dashed).

    Parameters
    ----------
    result : ComparisonResult
        A comparison (:func:`hhc.compare`).
    log : bool, optional
        Logarithmic vibration axis (values floored at 1e-12).

    Returns
    -------
    CompareAxesHandle
    """
    groups = _runs_by_actuator(result)
    fig = Figure(figsize=(4.2 * len(groups), 3.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(groups), sharey=True, squeeze=False)[0])
    lines, refs, titles = [], [], []
    for ax, (act, runs) in zip(axes, groups.items(), strict=True):
        sim0 = runs[0].simulation
        revs = np.arange(sim0.revolutions)
        (b,) = ax.plot(revs, sim0.baseline, "k--", linewidth=1.0, label=f"{act}/open loop")
        refs.append(b)
        for r in runs:
            sim = r.simulation
            (ln,) = ax.plot(
                revs,
                np.maximum(sim.vibration, 1e-12) if log else sim.vibration,
                color=_COLORS.get(r.controller),
                linestyle=_STYLES.get(r.controller, "-"),
                label=f"{act}/{r.controller}",
            )
            lines.append(ln)
        if log:
            ax.set_yscale("log")
        ax.set_xlabel("revolution")
        title = f"{act}"
        ax.set_title(title)
        titles.append(title)
        ax.grid(True, which="both", linewidth=0.3, alpha=0.6)
        ax.legend(
            [b, *[ln for ln in lines if ln.get_label().startswith(act + "/")]],
            ["open loop", *[r.controller for r in runs]],
            fontsize=8,
        )
    axes[0].set_ylabel("N/rev vibration index [g]")
    return CompareAxesHandle(fig, tuple(axes), tuple(titles), tuple(lines), tuple(refs))


def deflection_plot(
    result, *, blade: int = 0, revolutions: tuple[float, float] | None = (0.0, 8.0)
) -> CompareAxesHandle:
    """Blade ``blade`` (0 = blade 1) actuator deflection [deg] against revolutions for every
    run, one axes per actuator set and actuator group, with the +-limit lines.

    Parameters
    ----------
    result : ComparisonResult
        A comparison (:func:`hhc.compare`).
    blade : int, optional
        Blade index q, 0 .. N-1 (0 = blade 1, at psi_q = psi).
    revolutions : (float, float) or None, optional
        ``(first, last)`` revolutions to show; the default, the first 8, shows the loop
        transient (where a limit is most at risk) at a readable scale; ``None``: all.

    Returns
    -------
    CompareAxesHandle

    Raises
    ------
    InputError
        If ``blade`` is out of range.
    """
    panels = []
    for act, runs in _runs_by_actuator(result).items():
        for g in runs[0].limit_deg:
            panels.append((act, g, runs))
    ncol = min(len(panels), 2)
    nrow = int(np.ceil(len(panels) / ncol))
    fig = Figure(figsize=(5.6 * ncol, 3.0 * nrow), layout="constrained")
    grid = fig.subplots(nrow, ncol, squeeze=False, sharex=True)
    axes = list(grid.ravel())
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    lines, refs, titles = [], [], []
    for ax, (act, g, runs) in zip(axes, panels, strict=False):
        sim0 = runs[0].simulation
        if not 0 <= blade < sim0.plant.n_blades:
            from hhc.errors import InputError

            raise InputError(f"blade = {blade} must be in 0..{sim0.plant.n_blades - 1}")
        revs = sim0.revs
        sel = slice(None)
        if revolutions is not None:
            lo, hi = revolutions
            sel = (revs >= lo) & (revs <= hi)
        panel_lines = []
        for r in runs:
            d = r.simulation.blade_deflection[g][blade]
            (ln,) = ax.plot(
                revs[sel],
                d[sel],
                color=_COLORS.get(r.controller),
                linestyle=_STYLES.get(r.controller, "-"),
                linewidth=0.9,
                label=f"{act}/{r.controller}/{g}",
            )
            panel_lines.append(ln)
        lines += panel_lines
        lim = runs[0].limit_deg[g]
        for sgn in (1, -1):
            refs.append(
                ax.axhline(sgn * lim, color="k", linestyle=":", linewidth=1.0, label=f"_limit {g}")
            )
        title = f"{act}: {_GROUP_LABEL.get(g, g)} (blade {blade + 1}), limit +-{lim:g} deg"
        ax.set_title(title, fontsize=9)
        titles.append(title)
        ax.set_ylabel("deflection [deg]")
        ax.grid(True, linewidth=0.3, alpha=0.6)
        ax.legend(panel_lines, [r.controller for r in runs], fontsize=8, loc="upper right")
    for ax in grid[-1]:
        ax.set_xlabel("revolution")
    return CompareAxesHandle(
        fig, tuple(axes[: len(panels)]), tuple(titles), tuple(lines), tuple(refs)
    )


def harmonics_plot(result) -> BarPlotHandle:
    """N/rev hub-load harmonics [g] of the open loop (baseline) and of each controller's last
    revolution, grouped bars per harmonic, one axes per actuator set.

    Parameters
    ----------
    result : ComparisonResult
        A comparison (:func:`hhc.compare`).

    Returns
    -------
    BarPlotHandle
    """
    groups = _runs_by_actuator(result)
    fig = Figure(figsize=(4.6 * len(groups), 3.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(groups), sharey=True, squeeze=False)[0])
    bars, labels, titles = [], [], []
    for ax, (act, runs) in zip(axes, groups.items(), strict=True):
        sim0 = runs[0].simulation
        names = list(sim0.harmonic_names)
        x = np.arange(len(names))
        series = [("baseline", sim0.baseline_harmonics[-1], "0.6")]
        series += [
            (r.controller, r.simulation.harmonics[-1], _COLORS.get(r.controller)) for r in runs
        ]
        width = 0.8 / len(series)
        panel_bars = []
        for k, (name, vals, color) in enumerate(series):
            label = f"{act}/{name}"
            bc = ax.bar(
                x + (k - (len(series) - 1) / 2) * width, vals, width, color=color, label=label
            )
            panel_bars.append(bc)
            labels.append(label)
        bars += panel_bars
        ax.set_xticks(x, names, rotation=45, fontsize=8)
        ax.axhline(0.0, color="k", linewidth=0.6)
        title = f"{act}"
        ax.set_title(title)
        titles.append(title)
        ax.grid(True, axis="y", linewidth=0.3, alpha=0.6)
        ax.legend(panel_bars, [s[0] for s in series], fontsize=8)
    axes[0].set_ylabel("N/rev harmonic [g]")
    return BarPlotHandle(fig, tuple(axes), tuple(titles), tuple(bars), tuple(labels))


#: the figures of a parallel :func:`write_plots`, read by its forked workers (not pickled:
#: a comparison holds its controllers, whose solver objects do not pickle)
_JOBS: list = []


def _write_job(i: int) -> None:
    fn, result, path, dpi = _JOBS[i]
    fn(result).figure.savefig(path, dpi=dpi)


def write_plots(result, outdir, *, dpi: int = 120, workers: int = 1) -> dict[str, Path]:
    """Write ``compare_vibration.png``, ``compare_deflection.png`` and ``compare_harmonics.png``
    of a comparison to ``outdir`` (created).

    Parameters
    ----------
    result : ComparisonResult
        A comparison (:func:`hhc.compare`).
    outdir : str or pathlib.Path
        Output folder (created with its parents).
    dpi : int, optional
        Resolution in dots per inch.
    workers : int, optional
        Processes that draw the figures at the same time (on Linux: forked from this one, so
        the figures are the same as drawn here; elsewhere, and with 1, they are drawn one after
        the other here).

    Returns
    -------
    dict of str to pathlib.Path
        ``'vibration'``, ``'deflection'``, ``'harmonics'`` -> file written.
    """
    import multiprocessing
    import sys

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    plots = (  # the slowest to draw first: parallel workers then finish together
        ("deflection", deflection_plot),
        ("vibration", vibration_plot),
        ("harmonics", harmonics_plot),
    )
    paths = {name: out / f"compare_{name}.png" for name, _ in plots}
    jobs = [(fn, result, paths[name], dpi) for name, fn in plots]
    n = min(int(workers), len(jobs))
    if n > 1 and sys.platform.startswith("linux"):  # fork is safe there with Agg
        from concurrent.futures import ProcessPoolExecutor

        _JOBS[:] = jobs
        try:
            ctx = multiprocessing.get_context("fork")
            with ProcessPoolExecutor(max_workers=n, mp_context=ctx) as pool:
                list(pool.map(_write_job, range(len(jobs))))
        finally:
            _JOBS.clear()
    else:
        for fn, res, path, d in jobs:
            fn(res).figure.savefig(path, dpi=d)
    return paths


def sweep_plot(
    result, x: str | None = None, y: str = "vibration_reduction_percent"
) -> SweepPlotHandle:
    """``y`` against the swept parameter ``x`` (default: the first grid parameter), one line
    per combination of the other swept parameters; categorical x (e.g. flap spans) is placed
    at equal spacing.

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
    SweepPlotHandle

    Raises
    ------
    ScenarioError
        If the sweep has no rows or no such column.
    """
    from hhc.errors import ScenarioError as SweepError

    rows = result.rows
    grid_names = list(result.grid)
    if x is None:
        x = grid_names[0]
    if not rows:
        raise SweepError("the sweep has no rows to plot")
    for name in (x, y):
        if name not in rows[0]:
            raise SweepError(f"no column {name!r} in the sweep; columns: {', '.join(rows[0])}")
    others = [g for g in grid_names if g != x]
    xs_all = list(dict.fromkeys(r[x] for r in rows))
    numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in xs_all)
    pos = {v: (float(v) if numeric else i) for i, v in enumerate(xs_all)}
    fig = Figure(figsize=(6.0, 4.0), layout="constrained")
    ax = fig.subplots()
    series: dict[tuple, list] = {}
    for r in rows:
        series.setdefault(tuple(r[o] for o in others), []).append(r)
    lines = []
    for key, rs in series.items():
        rs = sorted(rs, key=lambda r: pos[r[x]])
        label = ", ".join(f"{o} = {v}" for o, v in zip(others, key, strict=True)) or y
        yv = [np.nan if r[y] is None else float(r[y]) for r in rs]
        (ln,) = ax.plot([pos[r[x]] for r in rs], yv, marker="o", label=label)
        lines.append(ln)
    if not numeric:
        ax.set_xticks(list(pos.values()), [str(v) for v in pos])
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.grid(True, linewidth=0.3, alpha=0.6)
    if len(lines) > 1 or others:
        ax.legend(fontsize=8)
    return SweepPlotHandle(fig, ax, tuple(lines), x, y)
