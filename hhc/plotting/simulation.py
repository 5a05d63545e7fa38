"""Plots of simulation results: each function takes a result and returns a handle.

Both functions accept a :class:`hhc.studies.run.RunResult` or a
:class:`hhc.core.results.SimulationResult`.  Figures are :class:`matplotlib.figure.Figure`
objects built without pyplot (headless, no global state); save them with
``handle.figure.savefig(path)``.
"""

from __future__ import annotations

import numpy as np
from matplotlib.ticker import MultipleLocator

from hhc.plotting._layout import (
    ENVELOPE_ABOVE_REVS,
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
    relative_floor,
    revolution_samples,
    revolution_window,
    set_bar_scale,
)
from hhc.plotting.handle import PlotHandle
from hhc.plotting.style import BASELINE_STYLE, controller_style

__all__ = [
    "blade_output_plot",
    "harmonic_bar_plot",
    "time_history_plot",
]


def _simulation(result):
    sim = getattr(result, "simulation", result)
    for attr in ("vibration", "baseline", "outputs", "blade_deflection", "harmonics"):
        if not hasattr(sim, attr):
            raise TypeError(
                f"expected a RunResult or SimulationResult, got {type(result).__name__} "
                f"(no attribute {attr!r})"
            )
    return sim


def _title(result, default: str) -> str:
    sc = getattr(result, "scenario", None)
    return sc.label if sc is not None else default


def _controller_name(result) -> str | None:
    sc = getattr(result, "scenario", None)
    return None if sc is None else sc.controller.name


_LOAD_COLORS = ("tab:blue", "tab:orange", "tab:green")
#: and dash patterns: CM and CL often share an envelope (the rotor's symmetry)
_LOAD_STYLES = ("-", (0, (4, 1.5)), (0, (1, 1)))


def _mean_text(mean: float, scale: float) -> str:
    """A signed mean, 0 at round-off of the load's size."""
    return "0" if abs(mean) <= 1e-9 * scale else f"{mean:+.2g}"


def _steady_part(y: np.ndarray, steps: int) -> np.ndarray:
    """Each sample's revolution mean (the 0/rev part: trim and the steady loads), (n, p);
    samples past the last whole revolution take the last revolution's mean."""
    n = y.shape[0] // steps
    if n == 0:
        return np.broadcast_to(y.mean(axis=0), y.shape)
    means = y[: n * steps].reshape(n, steps, -1).mean(axis=1)
    rows = np.minimum(np.arange(y.shape[0]) // steps, n - 1)
    return means[rows]


def time_history_plot(
    result,
    *,
    title: str | None = None,
    revolutions: tuple[float, float] | None = None,
    envelope: bool | None = None,
) -> PlotHandle:
    """Vibration index, hub loads and actuator deflection against revolutions.

    Top: the vibration index per revolution [g] with the open-loop baseline (log scale when it
    spans more than a decade, clipped at :data:`~hhc.plotting._layout.RELATIVE_FLOOR` = 1e-6
    of the open-loop level), in the controller's colour (:mod:`hhc.plotting.style`).
    Middle: the measured CT, CM, CL in g units (divided by the plant's 1 g reference, so N/rev
    vibration and noise read in g) less each revolution's mean, the steady part (trim and
    steady loads, given in the legend for the last revolution), so what is drawn is the
    vibration.  Below: for each actuator group the blade-frame
    deflection of blade 1 (q = 0, trim included) [deg] with the +-limit.  The whole run is
    shown unless ``revolutions`` zooms in; over more than :data:`ENVELOPE_ABOVE_REVS`
    revolutions the loads and deflections (N/rev oscillations: a solid band at that scale)
    are drawn as their per-revolution maximum and minimum.

    Parameters
    ----------
    result : RunResult or SimulationResult
        A run (:func:`hhc.studies.run.run_scenario`) or a simulation
        (:func:`hhc.core.simulation.simulate`).
    title : str, optional
        Figure title (default: the scenario's label, or ``'simulation'``).
    revolutions : (float, float), optional
        Zoom: the ``(first, last)`` revolutions shown (default: the whole run).
    envelope : bool, optional
        Per-revolution envelopes (True) or every sample (False); default by the window length.

    Returns
    -------
    PlotHandle
        ``axes``: vibration, hub loads, one deflection axes per actuator group; ``lines``: the
        closed-loop vibration and baseline, CT, CM, CL [g], each group's blade-1 deflection;
        artists ``vibration_lines`` (closed loop, baseline), ``load_lines`` (CT, CM, CL),
        ``deflection_lines`` (per group), ``limit_lines`` (+limit, -limit per group),
        ``envelope`` (whether loads and deflections are per-revolution envelopes), ``floor``
        (the bottom of the log vibration axis [g], or None on a linear one) and ``steady``
        (the hub loads' mean over the last revolution [g], removed from the loads drawn).

    Raises
    ------
    TypeError
        If ``result`` is neither a run nor a simulation result.
    InputError
        If ``revolutions`` is not an increasing pair.
    """
    sim = _simulation(result)
    pl = sim.plant
    groups = list(sim.blade_deflection)
    first, last = revolution_window(revolutions, sim.revolutions)
    env = (last - first > ENVELOPE_ABOVE_REVS) if envelope is None else bool(envelope)
    K = sim.steps_per_rev
    name = _controller_name(result)
    style = controller_style(name) if name else controller_style("hhc")
    t = sim.revs
    y = sim.outputs / pl.g_reference[None, :]
    steady = _steady_part(y, K)  # each revolution's mean (0/rev): trim, not vibration
    load_labels = [
        f"{out} (mean {_mean_text(steady[-1, i], np.abs(y[:, i]).max())} g)"
        for i, out in enumerate(pl.output_names)
    ]
    label = f"closed loop ({name})" if name else "closed loop"
    fig, grid = grid_figure(
        2 + len(groups),
        1,
        panel=(6.4, 1.75),
        legend=max(1.75, legend_width([label, *load_labels])),
        sharex=True,
        hspace=0.3,
        top=0.35,
        left=1.0,
    )
    axes = grid[:, 0]
    ax_v, ax_y = axes[0], axes[1]

    revs_int = np.arange(sim.revolutions) + 1.0  # a revolution's index is plotted at its end
    floor = relative_floor(sim.baseline)
    positive = np.concatenate([sim.vibration, sim.baseline])
    positive = positive[positive > 0]
    log = bool(positive.size and positive.max() > 10 * positive.min())
    vib = np.maximum(sim.vibration, floor) if log else sim.vibration
    (lv,) = ax_v.plot(revs_int, vib, label=label, **style.line())
    (lb,) = ax_v.plot(revs_int, sim.baseline, label="baseline", **BASELINE_STYLE.line())
    if log:
        log_axis(ax_v)
        clipped = np.maximum(positive, floor)
        decade_limits(ax_v, clipped)
        if clipped.min() <= floor:  # a cancelled vibration: the axis ends at the floor
            ax_v.set_ylim(bottom=floor)
    ax_v.set_ylabel("vibration\nindex [g]")
    entries = [label, "open loop (baseline)"]
    if log:
        entries[0] += "\n" + floor_note()
    leg = legend_outside(fig, [lv, lb], entries, anchor=ax_v)

    load_lines = []
    for i, out in enumerate(pl.output_names):
        xs, ys = revolution_samples(t, y[:, i] - steady[:, i], K, first, last, env)
        color, dash = _LOAD_COLORS[i % 3], _LOAD_STYLES[i % 3]
        load_lines.append(ax_y.plot(xs, ys, linewidth=1.0, color=color, ls=dash, label=out)[0])
    ax_y.set_ylabel("hub loads [g]\n" + ("max, min per rev" if env else "vibratory part"))
    legend_outside(fig, load_lines, load_labels, anchor=ax_y, title="per-rev mean removed")

    defl, limits = [], []
    for ax, g in zip(axes[2:], groups, strict=True):
        xs, ys = revolution_samples(t, sim.blade_deflection[g][0], K, first, last, env)
        (ld,) = ax.plot(xs, ys, linewidth=0.9, color=style.color, label=f"{g}, blade 1")
        lim = sim.limits[g]
        hi = ax.axhline(lim, color="k", linestyle=":", linewidth=1.0, label=f"+{lim:g} deg limit")
        lo = ax.axhline(-lim, color="k", linestyle=":", linewidth=1.0, label=f"-{lim:g} deg limit")
        ax.set_ylim(-1.15 * lim, 1.15 * lim)
        ax.set_ylabel(f"{g} [deg]" + ("\nmax, min per rev" if env else ""))
        legend_outside(fig, [ld, hi], [f"{g}, blade 1", f"limit $\\pm${lim:g} deg"], anchor=ax)
        defl.append(ld)
        limits += [hi, lo]
    axes[-1].set_xlabel("revolutions")
    axes[-1].set_xlim(first, last)
    for ax in axes:
        ax.grid(True, linewidth=0.3, alpha=0.6)
    ax_v.set_title(title or _title(result, "simulation"), fontsize=10, loc="left")
    return PlotHandle(
        fig,
        tuple(axes),
        (lv, lb, *load_lines, *defl),
        leg,
        {
            "vibration_lines": (lv, lb),
            "load_lines": tuple(load_lines),
            "deflection_lines": tuple(defl),
            "limit_lines": tuple(limits),
            "envelope": env,
            "floor": floor if log else None,
            "steady": steady[-1].copy(),
        },
    )


def harmonic_bar_plot(
    result, *, window: int | None = None, title: str | None = None, scale: str = "log"
) -> PlotHandle:
    """Baseline vs final N/rev hub-load harmonics (g units) as grouped bars.

    Both are means over the last ``window`` revolutions (default: 10 % of the run, as
    :meth:`SimulationResult.final_vibration`); the baseline is the open-loop steady state for
    the disturbance of the same revolutions.  On the default log axis the bars are
    magnitudes, negative components hatched, and a component below the axis is marked at
    its bottom.

    Parameters
    ----------
    result : RunResult or SimulationResult
        A run or a simulation.
    window : int, optional
        Revolutions averaged (clipped to 1..R; default 10 % of the run, at least one).
    title : str, optional
        Figure title (default: the scenario's label, or ``'simulation'``, and the window).
    scale : {'log', 'symlog', 'linear'}, optional
        Vertical axis (see :func:`hhc.plotting.study.harmonics_plot`).

    Returns
    -------
    PlotHandle
        One Axes; artists ``bars`` (baseline and final bar containers, one bar per harmonic),
        ``names`` (the harmonics in bar order, ``CT_3c, CT_3s, CM_3c, ...``), ``baseline`` and
        ``final`` (the plotted values [g], signed) and ``scale``.

    Raises
    ------
    TypeError
        If ``result`` is neither a run nor a simulation result.
    InputError
        For an unknown ``scale``.
    """
    scale = check_scale(scale)
    sim = _simulation(result)
    R = sim.revolutions
    w = max(1, R // 10) if window is None else max(1, min(R, int(window)))
    base = np.mean(sim.baseline_harmonics[-w:], axis=0)
    final = np.mean(sim.harmonics[-w:], axis=0)
    names = tuple(sim.harmonic_names) or tuple(f"z{i}" for i in range(base.size))
    x = np.arange(base.size)
    width = 0.4
    name = _controller_name(result)
    color = controller_style(name).color if name else controller_style("hhc").color
    both = np.concatenate([base, final])
    floor = log_floor(both)
    fig, grid = grid_figure(1, 1, panel=(5.4, 3.0), legend=1.9, top=0.55)
    ax = grid[0, 0]
    b0, _ = draw_bars(
        ax, x - width / 2, base, width, color="0.6", label="baseline", scale=scale, floor=floor
    )
    b1, _ = draw_bars(
        ax, x + width / 2, final, width, color=color, label="final", scale=scale, floor=floor
    )
    set_bar_scale(ax, scale, floor, float(np.max(np.abs(both))) or 1.0)
    ax.set_xticks(x, names)
    ax.set_ylabel("|N/rev harmonic| [g]" if scale == "log" else "N/rev harmonic [g]")
    keys, key_labels = log_bar_keys() if scale == "log" else ([], [])
    handles = [b0, b1, *keys]
    labels = ["baseline (open loop)", f"final ({name})" if name else "final (closed loop)"]
    labels += key_labels
    leg = legend_outside(fig, handles, labels, anchor=ax)
    ax.grid(True, axis="y", linewidth=0.3, alpha=0.6)
    head = title or _title(result, "simulation")
    ax.set_title(f"{head}\nmean of the last {w} revolutions", fontsize=9, loc="left")
    artists = {"bars": (b0, b1), "names": names, "baseline": base, "final": final}
    return PlotHandle(fig, (ax,), (), leg, artists | {"scale": scale})


def blade_output_plot(outputs, *, title: str | None = None) -> PlotHandle:
    """Elastic tip twist and tip section lift coefficient of every blade against azimuth.

    The quantities the thesis compares with a comprehensive code (its Figures 3-11 and 3-12),
    here from the periodic rotor's steady response to an N/rev command.

    Parameters
    ----------
    outputs : hhc.models.ltp.BladeOutputs, dict or RunResult
        The blade outputs, their ``as_dict()`` form, or a run on the periodic plant (its
        summary's ``blade_outputs``).
    title : str, optional
        Figure title.

    Returns
    -------
    PlotHandle
        ``axes``: tip twist, tip section lift coefficient; ``lines``: the twist of each blade
        (labelled ``blade 1``, ...); artists ``twist_lines`` and ``lift_lines``.
    """
    if hasattr(outputs, "scenario") and isinstance(getattr(outputs, "summary", None), dict):
        if "blade_outputs" not in outputs.summary:
            raise TypeError("the run has no blade outputs (they come from the periodic plant)")
        outputs = outputs.summary["blade_outputs"]
    if isinstance(outputs, dict):
        psi_deg = np.asarray(outputs["psi_deg"], dtype=float)
        twist = np.asarray(outputs["twist_tip_deg"], dtype=float)
        lift = np.asarray(outputs["lift_coefficient"], dtype=float)
        station = float(outputs["station_r"])
    elif hasattr(outputs, "twist_tip_deg"):
        psi_deg = np.degrees(outputs.psi)
        twist, lift = outputs.twist_tip_deg, outputs.lift_coefficient
        station = float(outputs.station)
    else:
        raise TypeError(f"expected BladeOutputs, a dict or a RunResult; got {type(outputs)!r}")
    fig, grid = grid_figure(2, 1, panel=(5.6, 2.1), legend=1.0, sharex=True, top=0.5)
    ax_t, ax_l = grid[:, 0]
    tw, lf = [], []
    for q in range(twist.shape[0]):
        (a,) = ax_t.plot(psi_deg, twist[q], label=f"blade {q + 1}", color=f"C{q % 10}")
        (b,) = ax_l.plot(psi_deg, lift[q], label=f"blade {q + 1}", color=f"C{q % 10}")
        tw.append(a)
        lf.append(b)
    ax_t.set_ylabel("elastic tip twist [deg]")
    ax_l.set_ylabel(f"section $c_l$ at r/R = {station:g}")
    ax_l.set_xlabel(r"azimuth $\psi$ of blade 1 [deg]")
    ax_l.set_xlim(0.0, 360.0)
    ax_l.xaxis.set_major_locator(MultipleLocator(90.0))
    for ax in (ax_t, ax_l):
        ax.grid(True, linewidth=0.3, alpha=0.6)
    leg = legend_outside(fig, tw, [ln.get_label() for ln in tw], anchor=ax_t)
    fig.suptitle(
        title or "blade-frame response (periodic rotor, steady state)",
        fontsize=10,
        x=grid[0, 0].get_position().x0,
        ha="left",
    )
    artists = {"twist_lines": tuple(tw), "lift_lines": tuple(lf)}
    return PlotHandle(fig, (ax_t, ax_l), tw, leg, artists)
