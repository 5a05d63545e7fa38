"""Plots of simulation results: each function takes a result and returns a handle.

Both functions accept a :class:`hhc.studies.run.RunResult` or a
:class:`hhc.core.simulation.SimulationResult`.  Figures are :class:`matplotlib.figure.Figure`
objects built without pyplot (headless, no global state); save them with
``handle.figure.savefig(path)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.container import BarContainer
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

__all__ = [
    "BladeOutputHandle",
    "HarmonicBarHandle",
    "TimeHistoryHandle",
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


@dataclass(frozen=True)
class TimeHistoryHandle:
    """Handle of :func:`time_history_plot`.

    Attributes
    ----------
    figure : the matplotlib Figure
    axes : (vibration axes, hub-load axes, one deflection axes per actuator group)
    vibration_lines : (closed-loop vibration index, open-loop baseline) per revolution
    load_lines : CT, CM, CL in g units vs revolutions
    deflection_lines : blade-1 (q = 0) deflection of each actuator group [deg]
    limit_lines : (+limit, -limit) for each actuator group, in group order
    """

    figure: Figure
    axes: tuple[Axes, ...]
    vibration_lines: tuple[Line2D, Line2D]
    load_lines: tuple[Line2D, Line2D, Line2D]
    deflection_lines: tuple[Line2D, ...]
    limit_lines: tuple[Line2D, ...]

    @property
    def lines(self) -> tuple[Line2D, ...]:
        """All data lines (vibration, loads, deflections; not the limit lines)."""
        return self.vibration_lines + self.load_lines + self.deflection_lines

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(line.get_label() for line in self.lines)


def time_history_plot(result, *, title: str | None = None) -> TimeHistoryHandle:
    """Vibration index, hub loads and actuator deflection against revolutions.

    Top: the vibration index per revolution [g] with the open-loop baseline (log scale when it
    spans more than a decade).  Middle: the measured CT, CM, CL in g units (divided by the
    plant's 1 g reference, so N/rev vibration and noise read in g).  Below: for each actuator
    group the blade-frame deflection of blade 1 (q = 0, trim included) [deg] with the +-limit.

    Parameters
    ----------
    result : RunResult or SimulationResult
        A run (:func:`hhc.studies.run.run_scenario`) or a simulation
        (:func:`hhc.core.simulation.simulate`).
    title : str, optional
        Figure title (default: the scenario's label, or ``'simulation'``).

    Returns
    -------
    TimeHistoryHandle

    Raises
    ------
    TypeError
        If ``result`` is neither a run nor a simulation result.
    """
    sim = _simulation(result)
    pl = sim.plant
    groups = list(sim.blade_deflection)
    fig = Figure(figsize=(8.0, 3.0 + 2.0 * (1 + len(groups))), layout="constrained")
    axes = fig.subplots(2 + len(groups), 1, sharex=True, squeeze=False)[:, 0]
    ax_v, ax_y = axes[0], axes[1]

    revs_int = np.arange(sim.revolutions) + 1.0  # a revolution's index is plotted at its end
    (lv,) = ax_v.plot(revs_int, sim.vibration, marker=".", label="closed loop")
    (lb,) = ax_v.plot(revs_int, sim.baseline, linestyle="--", color="0.4", label="baseline")
    positive = np.concatenate([sim.vibration, sim.baseline])
    positive = positive[positive > 0]
    if positive.size and positive.max() > 10 * positive.min():
        ax_v.set_yscale("log")
    ax_v.set_ylabel("vibration index [g]")
    ax_v.legend(loc="best", fontsize="small")

    t = sim.revs
    y = sim.outputs / pl.g_reference[None, :]
    load_lines = tuple(
        ax_y.plot(t, y[:, i], linewidth=0.8, label=name)[0]
        for i, name in enumerate(pl.output_names)
    )
    ax_y.set_ylabel("hub loads [g]")
    ax_y.legend(loc="upper right", fontsize="small", ncol=3)

    defl, limits = [], []
    for ax, g in zip(axes[2:], groups, strict=True):
        (ld,) = ax.plot(t, sim.blade_deflection[g][0], linewidth=0.8, label=f"{g}, blade 1")
        lim = sim.limits[g]
        hi = ax.axhline(lim, color="tab:red", linestyle=":", label=f"+{lim:g} deg limit")
        lo = ax.axhline(-lim, color="tab:red", linestyle=":", label=f"-{lim:g} deg limit")
        ax.set_ylabel(f"{g} [deg]")
        ax.legend(loc="upper right", fontsize="small")
        defl.append(ld)
        limits += [hi, lo]
    axes[-1].set_xlabel("revolutions")
    for ax in axes:
        ax.grid(True, linewidth=0.3, alpha=0.6)
    ax_v.set_title(title or _title(result, "simulation"))
    return TimeHistoryHandle(fig, tuple(axes), (lv, lb), load_lines, tuple(defl), tuple(limits))


@dataclass(frozen=True)
class HarmonicBarHandle:
    """Handle of :func:`harmonic_bar_plot`.

    Attributes
    ----------
    figure : the matplotlib Figure
    axes : the one Axes
    bars : (baseline bars, final bars), one bar per harmonic
    names : harmonic names in bar order (``CT_3c, CT_3s, CM_3c, ...``)
    baseline, final : the plotted values [g]
    """

    figure: Figure
    axes: Axes
    bars: tuple[BarContainer, BarContainer]
    names: tuple[str, ...]
    baseline: np.ndarray
    final: np.ndarray


def harmonic_bar_plot(
    result, *, window: int | None = None, title: str | None = None
) -> HarmonicBarHandle:
    """Baseline vs final N/rev hub-load harmonics (g units) as grouped bars.

    Both are means over the last ``window`` revolutions (default: 10 % of the run, as
    :meth:`SimulationResult.final_vibration`); the baseline is the open-loop steady state for
    the disturbance of the same revolutions.

    Parameters
    ----------
    result : RunResult or SimulationResult
        A run or a simulation.
    window : int, optional
        Revolutions averaged (clipped to 1..R; default 10 % of the run, at least one).
    title : str, optional
        Figure title (default: the scenario's label, or ``'simulation'``, and the window).

    Returns
    -------
    HarmonicBarHandle

    Raises
    ------
    TypeError
        If ``result`` is neither a run nor a simulation result.
    """
    sim = _simulation(result)
    R = sim.revolutions
    w = max(1, R // 10) if window is None else max(1, min(R, int(window)))
    base = np.mean(sim.baseline_harmonics[-w:], axis=0)
    final = np.mean(sim.harmonics[-w:], axis=0)
    names = tuple(sim.harmonic_names) or tuple(f"z{i}" for i in range(base.size))
    x = np.arange(base.size)
    width = 0.4
    fig = Figure(figsize=(7.0, 4.0), layout="constrained")
    ax = fig.subplots()
    b0 = ax.bar(x - width / 2, base, width, label="baseline (open loop)", color="0.6")
    b1 = ax.bar(x + width / 2, final, width, label="final (closed loop)", color="tab:blue")
    ax.axhline(0.0, color="0.3", linewidth=0.6)
    ax.set_xticks(x, names)
    ax.set_ylabel("N/rev harmonic [g]")
    ax.legend(loc="best", fontsize="small")
    ax.grid(True, axis="y", linewidth=0.3, alpha=0.6)
    ax.set_title(title or f"{_title(result, 'simulation')}: last {w} rev")
    return HarmonicBarHandle(fig, ax, (b0, b1), names, base, final)


@dataclass(frozen=True)
class BladeOutputHandle:
    """Handle of :func:`blade_output_plot`.

    Attributes
    ----------
    figure : matplotlib.figure.Figure
        The figure.
    axes : tuple of Axes
        (tip twist, tip section lift coefficient).
    twist_lines, lift_lines : tuple of Line2D
        One line per blade.
    """

    figure: Figure
    axes: tuple[Axes, Axes]
    twist_lines: tuple[Line2D, ...]
    lift_lines: tuple[Line2D, ...]

    @property
    def labels(self) -> tuple[str, ...]:
        """Blade labels of the twist lines."""
        return tuple(line.get_label() for line in self.twist_lines)


def blade_output_plot(outputs, *, title: str | None = None) -> BladeOutputHandle:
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
    BladeOutputHandle
    """
    if hasattr(outputs, "summary") and isinstance(outputs.summary, dict):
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
    fig = Figure(figsize=(7.0, 5.2), layout="constrained")
    ax_t, ax_l = fig.subplots(2, 1, sharex=True)
    tw, lf = [], []
    for q in range(twist.shape[0]):
        (a,) = ax_t.plot(psi_deg, twist[q], label=f"blade {q + 1}")
        (b,) = ax_l.plot(psi_deg, lift[q], label=f"blade {q + 1}")
        tw.append(a)
        lf.append(b)
    ax_t.set_ylabel("elastic twist at the tip [deg]")
    ax_l.set_ylabel(f"section c_l at r/R = {station:g}")
    ax_l.set_xlabel("azimuth psi [deg] (blade 1)")
    for ax in (ax_t, ax_l):
        ax.grid(True, linewidth=0.3, alpha=0.6)
    ax_t.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.suptitle(title or "blade-frame response (periodic rotor, steady state)", fontsize=10)
    return BladeOutputHandle(fig, (ax_t, ax_l), tuple(tw), tuple(lf))
