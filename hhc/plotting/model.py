"""Plots of hhc results: each function takes a result object and returns a handle.

Figures are built on :class:`matplotlib.figure.Figure` directly (no pyplot global state), so
they work headless; save them with ``handle.figure.savefig(path)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import MultipleLocator

from hhc.analysis.thrust import INPUTS, BodeData

__all__ = ["BodePlotHandle", "ModeShapePlotHandle", "bode_plot", "mode_shape_plot"]

_SYMBOL = {"root-pitch": r"\theta_0", "servoflap": r"\eta_0"}


@dataclass(frozen=True)
class BodePlotHandle:
    """Handle of :func:`bode_plot`.

    Attributes
    ----------
    figure : the matplotlib Figure
    axes : (magnitude axes, phase axes)
    lines : magnitude lines, one per case, labelled with the case label
    phase_lines : phase lines, one per case (same order and labels)
    nrev_lines : the dotted N/rev markers (magnitude, phase)
    """

    figure: Figure
    axes: tuple[Axes, Axes]
    lines: tuple[Line2D, ...]
    phase_lines: tuple[Line2D, ...]
    nrev_lines: tuple[Line2D, ...]

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(line.get_label() for line in self.lines)


def bode_plot(data: BodeData, *, title: str | None = None) -> BodePlotHandle:
    """Thesis-style Bode plot of (C_T/sigma) per degree of a collective input.

    Magnitude on a log scale (top) and phase in degrees (bottom) against omega/Omega on a log
    axis; the cases of ``data`` overlaid with a legend; a dotted vertical line at N/rev.

    Parameters
    ----------
    data : BodeData
        Frequency responses (:func:`hhc.analysis.thrust.bode_data`).
    title : str, optional
        Figure title (default: the rotor and the input).

    Returns
    -------
    BodePlotHandle
    """
    fig = Figure(figsize=(7.0, 6.0), layout="constrained")
    ax_mag, ax_ph = fig.subplots(2, 1, sharex=True)
    w = data.omega_per_rev
    mag, ph = data.magnitude, data.phase_deg
    mag_lines, ph_lines = [], []
    for i, label in enumerate(data.labels):
        (lm,) = ax_mag.loglog(w, mag[i], label=label)
        (lp,) = ax_ph.semilogx(w, ph[i], label=label, color=lm.get_color())
        mag_lines.append(lm)
        ph_lines.append(lp)
    n = data.blades
    marks = tuple(
        ax.axvline(n, color="0.4", linestyle=":", linewidth=1.0, label=f"_{n}/rev")
        for ax in (ax_mag, ax_ph)
    )
    sym = _SYMBOL[data.input]
    ax_mag.set_ylabel(rf"$|(C_T/\sigma)/{sym}|$ [1/deg]")
    ax_ph.set_ylabel("phase [deg]")
    ax_ph.set_xlabel(r"$\omega/\Omega$")
    ax_ph.yaxis.set_major_locator(MultipleLocator(90.0))
    for ax in (ax_mag, ax_ph):
        ax.grid(True, which="both", linewidth=0.3, alpha=0.6)
    ax_mag.text(
        n,
        1.0,
        f" {n}/rev",
        transform=ax_mag.get_xaxis_transform(),
        va="top",
        fontsize="small",
        color="0.3",
    )
    ax_mag.legend(loc="best", fontsize="small")
    ax_mag.set_title(
        title or f"{data.rotor_name}: $C_T/\\sigma$ per degree of {INPUTS[data.input][1]} ${sym}$"
    )
    return BodePlotHandle(fig, (ax_mag, ax_ph), tuple(mag_lines), tuple(ph_lines), marks)


@dataclass(frozen=True)
class ModeShapePlotHandle:
    """Handle of :func:`mode_shape_plot`.

    Attributes
    ----------
    figure : the matplotlib Figure
    axes : (flap deflection axes, twist axes)
    flap_lines, twist_lines : one line per mode, labelled ``'1: 1.035/rev rigid-flap'``
    node_markers : one marker line per mode that has nodes (on the axes of its dominant motion)
    """

    figure: Figure
    axes: tuple[Axes, Axes]
    flap_lines: tuple[Line2D, ...]
    twist_lines: tuple[Line2D, ...]
    node_markers: tuple[Line2D, ...]

    @property
    def lines(self) -> tuple[Line2D, ...]:
        """The flap-deflection lines (one per mode; the legend entries)."""
        return self.flap_lines

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(line.get_label() for line in self.flap_lines)


def mode_shape_plot(modes, rotor_name: str = "", *, points: int = 201) -> ModeShapePlotHandle:
    """Flap deflection w/R and elastic twist theta of each rotating in-vacuo mode vs r/R.

    Modes are normalized as the model does (dominant motion peaks at +1); node positions are
    marked on the dominant motion's axes.

    Parameters
    ----------
    modes : hhc.models.BladeModes
        The blade modes.
    rotor_name : str, optional
        Rotor name for the title.
    points : int, optional
        Number of equispaced stations r/R from the hinge to the tip.

    Returns
    -------
    ModeShapePlotHandle
    """
    r = np.linspace(modes.stations[0], modes.stations[-1], points)
    w, _, theta = modes.evaluate(r)
    fig = Figure(figsize=(7.0, 6.5), layout="constrained")
    ax_w, ax_t = fig.subplots(2, 1, sharex=True)
    flap_lines, twist_lines, markers = [], [], []
    for k in range(modes.n_modes):
        kind = modes.kinds[k]
        label = f"{k + 1}: {modes.frequencies[k]:.3f}/rev {kind}"
        (lw,) = ax_w.plot(r, w[:, k], label=label)
        (lt,) = ax_t.plot(r, theta[:, k], label=label, color=lw.get_color())
        flap_lines.append(lw)
        twist_lines.append(lt)
        nodes = np.asarray(modes.nodes_r[k], dtype=float)
        if nodes.size:
            ax = ax_t if kind == "torsion" else ax_w
            (m,) = ax.plot(
                nodes,
                np.zeros_like(nodes),
                linestyle="none",
                marker="o",
                markerfacecolor="none",
                color=lw.get_color(),
                label=f"_nodes {k + 1}",
            )
            markers.append(m)
    for ax in (ax_w, ax_t):
        ax.axhline(0.0, color="0.5", linewidth=0.6)
        ax.grid(True, linewidth=0.3, alpha=0.6)
    ax_w.set_ylabel("flap deflection w/R (normalized)")
    ax_t.set_ylabel(r"twist $\theta$ [rad] (normalized)")
    ax_t.set_xlabel("r/R")
    ax_w.legend(loc="upper left", fontsize="x-small", ncol=2)
    name = f"{rotor_name}: " if rotor_name else ""
    ax_w.set_title(f"{name}rotating in-vacuo blade modes (o = nodes)")
    return ModeShapePlotHandle(
        fig, (ax_w, ax_t), tuple(flap_lines), tuple(twist_lines), tuple(markers)
    )
