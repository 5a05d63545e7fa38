"""Plots of hhc results: each function takes a result object and returns a handle.

Figures are built on :class:`matplotlib.figure.Figure` directly (no pyplot global state), so
they work headless; save them with ``handle.figure.savefig(path)``.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MultipleLocator

from hhc.analysis.thrust import G_FRACTION, INPUTS, AuthorityMap, BodeData
from hhc.plotting._layout import (
    MIN_FONTSIZE,
    decade_limits,
    grid_figure,
    legend_outside,
    legend_width,
    log_axis,
)
from hhc.plotting.handle import PlotHandle

__all__ = [
    "authority_map_plot",
    "bode_plot",
    "mode_shape_plot",
]

_SYMBOL = {"root-pitch": r"\theta_0", "servoflap": r"\eta_0"}


def bode_plot(data: BodeData, *, title: str | None = None) -> PlotHandle:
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
    PlotHandle
        ``axes``: magnitude, phase; ``lines``: the magnitude of each case, labelled with the
        case label; artists ``phase_lines`` (same order and labels) and ``nrev_lines`` (the
        dotted N/rev markers on both panels).
    """
    fig, grid = grid_figure(
        2, 1, panel=(5.4, 2.5), legend=legend_width(data.labels), sharex=True, hspace=0.3
    )
    ax_mag, ax_ph = grid[:, 0]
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
    log_axis(ax_mag)  # decade ticks only: labelled minor ticks crowd a short range
    decade_limits(ax_mag, np.asarray(mag, dtype=float).ravel())
    ax_mag.set_ylabel(rf"$|(C_T/\sigma)/{sym}|$ [1/deg]")
    ax_ph.set_ylabel("phase [deg]")
    ax_ph.set_xlabel(r"$\omega/\Omega$")
    span = float(np.nanmax(ph) - np.nanmin(ph)) if ph.size else 0.0
    ax_ph.yaxis.set_major_locator(MultipleLocator(90.0 if span <= 540 else 180.0))
    for ax in (ax_mag, ax_ph):
        ax.grid(True, which="both", linewidth=0.3, alpha=0.6)
    ax_mag.text(
        n,
        1.0,
        f" {n}/rev",
        transform=ax_mag.get_xaxis_transform(),
        va="top",
        fontsize=MIN_FONTSIZE,
        color="0.3",
    )
    ax_mag.set_xlim(w[0], w[-1])
    leg = legend_outside(fig, mag_lines, list(data.labels), anchor=ax_mag)
    ax_mag.set_title(
        title or f"{data.rotor_name}: $C_T/\\sigma$ per degree of {INPUTS[data.input][1]} ${sym}$",
        fontsize=10,
    )
    artists = {"phase_lines": tuple(ph_lines), "nrev_lines": marks}
    return PlotHandle(fig, (ax_mag, ax_ph), mag_lines, leg, artists)


#: a mode's coupled motion is drawn when it exceeds this fraction of its dominant motion
#: (both normalized as the model does); below, the panel would be a flat zero line
COUPLED_MIN = 1e-3


def mode_shape_plot(modes, rotor_name: str = "", *, points: int = 201) -> PlotHandle:
    """Rotating in-vacuo mode shapes vs r/R: flap modes and torsion modes on panels of their own.

    Each mode is drawn on the panel of its kind (flap deflection w/R for the rigid and
    elastic flap modes, elastic twist theta for the torsion modes), normalized as the model
    does (dominant motion +1 at its peak), its nodes marked.  Below, in the same colour, the
    motion of the other kind the mode carries through the cg offset (twist of a flap mode,
    flap of a torsion mode) in the same normalization, for the modes where it is not
    negligible; a blade without flap-torsion coupling gets no second row.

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
    PlotHandle
        ``axes``: flap modes (w/R), torsion modes (theta) and, when a mode's motion of the
        other kind is not negligible, their twist and flap deflection; ``lines``: one per mode,
        its dominant motion, labelled ``'1: 1.035/rev rigid-flap'``, on the panel of its kind;
        artists ``coupled_lines`` (the coupled motion of the modes where it exceeds
        :data:`COUPLED_MIN` of the dominant one) and ``node_markers`` (one per mode with nodes).
    """
    r = np.linspace(modes.stations[0], modes.stations[-1], points)
    w, _, theta = modes.evaluate(r)
    families = {
        "flap": [k for k in range(modes.n_modes) if modes.kinds[k] != "torsion"],
        "torsion": [k for k in range(modes.n_modes) if modes.kinds[k] == "torsion"],
    }
    dominant = {"flap": w, "torsion": theta}
    coupled = {"flap": theta, "torsion": w}
    shown = {
        fam: [
            k
            for k in ks
            if np.max(np.abs(coupled[fam][:, k]))
            > COUPLED_MIN * np.max(np.abs(dominant[fam][:, k]))
        ]
        for fam, ks in families.items()
    }
    rows = 2 if any(shown.values()) else 1
    labels = [
        f"{k + 1}: {modes.frequencies[k]:.3f}/rev {modes.kinds[k]}" for k in range(modes.n_modes)
    ]
    fig, grid = grid_figure(
        rows,
        2,
        panel=(3.6, 2.4),
        legend=legend_width(labels),
        sharex=True,
        wspace=1.05,
        hspace=0.45,
        top=0.6,
        left=1.0,
    )
    ylabels = {
        ("flap", 0): "flap deflection w/R",
        ("torsion", 0): r"twist $\theta$ [rad]",
        ("flap", 1): "their twist $\\theta$ [rad]\nper unit peak w/R",
        ("torsion", 1): "their flap deflection w/R\nper rad of peak twist",
    }
    titles = {"flap": "flap modes", "torsion": "torsion modes"}
    lines: list = [None] * modes.n_modes
    coupled_lines, markers = [], []
    for col, fam in enumerate(("flap", "torsion")):
        ax = grid[0, col]
        for k in families[fam]:
            (ln,) = ax.plot(r, dominant[fam][:, k], color=f"C{k % 10}", label=labels[k])
            lines[k] = ln
            nodes = np.asarray(modes.nodes_r[k], dtype=float)
            if nodes.size:
                (m,) = ax.plot(
                    nodes,
                    np.zeros_like(nodes),
                    linestyle="none",
                    marker="o",
                    markersize=4,
                    markerfacecolor="none",
                    color=ln.get_color(),
                    label=f"_nodes {k + 1}",
                )
                markers.append(m)
        ax.set_title(titles[fam] + ("" if families[fam] else " (none)"), fontsize=10)
        if rows == 2:
            ax2 = grid[1, col]
            for k in shown[fam]:
                (c,) = ax2.plot(
                    r,
                    coupled[fam][:, k],
                    color=f"C{k % 10}",
                    linewidth=1.0,
                    label=f"_{labels[k]} coupled",
                )
                coupled_lines.append(c)
            if not shown[fam]:
                ax2.text(0.5, 0.5, "negligible", transform=ax2.transAxes, ha="center", color="0.4")
            ax2.set_ylabel(ylabels[(fam, 1)])
        ax.set_ylabel(ylabels[(fam, 0)])
    for ax in grid.ravel():
        ax.axhline(0.0, color="0.5", linewidth=0.6)
        ax.grid(True, linewidth=0.3, alpha=0.6)
    for ax in grid[-1]:
        ax.set_xlabel("r/R")
    ordered = [ln for ln in lines if ln is not None]
    leg = legend_outside(
        fig,
        ordered,
        [ln.get_label() for ln in ordered],
        anchor=grid[0, 0],
        title="mode (o = nodes)",
    )
    name = f"{rotor_name}: " if rotor_name else ""
    fig.suptitle(
        f"{name}rotating in-vacuo blade modes, each normalized to a peak of 1",
        fontsize=10,
        x=grid[0, 0].get_position().x0,
        ha="left",
    )
    artists = {"coupled_lines": tuple(coupled_lines), "node_markers": tuple(markers)}
    return PlotHandle(fig, tuple(grid.ravel()), ordered, leg, artists)


def _edges(v: np.ndarray) -> np.ndarray:
    """Cell edges around centres ``v`` (equal halves between neighbours)."""
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5]) if v[0] else np.array([-0.05, 0.05])
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def authority_map_plot(amap: AuthorityMap, *, title: str | None = None) -> PlotHandle:
    """Servoflap authority over flap centre x mu, and root pitch beside it (thesis Sec. 3.3).

    Top row: (C_T/sigma) per degree of collective input at N/rev; bottom row: the degrees
    needed for 0.1 g of vibratory thrust.  Left, the servoflap map over the flap centre
    (fixed flap length) and the advance ratio, with contour lines, the best centre at each
    mu (white) and the first elastic flap mode's node (dashed); right, the root-pitch strip
    at the same advance ratios on the same colour scale, so the two actuators compare
    cell by cell.

    Parameters
    ----------
    amap : AuthorityMap
        From :func:`hhc.analysis.thrust.authority_map`.
    title : str, optional
        Figure title (default: the rotor, the flap length and the harmonic).

    Returns
    -------
    PlotHandle
        ``axes``: servoflap per degree, root pitch per degree, servoflap degrees for 0.1 g,
        root pitch degrees for 0.1 g (the maps over flap centre x mu and the root-pitch strips
        beside); ``lines``: the best flap centre at each mu, then the first elastic flap mode's
        node (one per map each); artists ``meshes`` (in ``axes`` order), ``colorbars`` (one
        per row), ``best_lines`` and ``node_lines`` (empty without a node).
    """
    if not isinstance(amap, AuthorityMap):
        raise TypeError(f"amap must be an AuthorityMap; got {type(amap).__name__}")
    c, mu = amap.flap_centres, amap.mus
    flap_deg, root_deg = amap.deg_for()
    rows = (
        (amap.servoflap_per_deg, amap.root_pitch_per_deg, r"$(C_T/\sigma)$ per deg", "viridis"),
        (flap_deg, root_deg, f"deg for {G_FRACTION:g} g", "magma_r"),
    )
    w_map, w_strip, gap, cbar_w = 4.6, 0.55, 0.25, 0.15
    left, right, top, bottom, hgap, h = 0.85, 1.1, 0.55, 0.75, 0.75, 2.5
    width = left + w_map + gap + w_strip + 0.15 + cbar_w + right
    height = bottom + 2 * h + hgap + top
    fig = Figure(figsize=(width, height))
    axes, meshes, cbars, best, nodes = [], [], [], [], []
    xe, ye = _edges(c), _edges(mu)
    for i, (flap, root, label, cmap) in enumerate(rows):
        y0 = (bottom + (1 - i) * (h + hgap)) / height
        ax = fig.add_axes((left / width, y0, w_map / width, h / height))
        ax_r = fig.add_axes(((left + w_map + gap) / width, y0, w_strip / width, h / height))
        cax = fig.add_axes(
            ((left + w_map + gap + w_strip + 0.15) / width, y0, cbar_w / width, h / height)
        )
        finite = np.concatenate([flap[np.isfinite(flap)], root[np.isfinite(root)]])
        if i == 1:  # degrees: the largest cells (a zero of the flap response) saturate
            vmax = float(min(np.percentile(finite, 95), 4 * np.min(finite)))
        else:
            vmax = float(finite.max())
        vmin = float(finite.min())
        m = ax.pcolormesh(xe, ye, flap, cmap=cmap, vmin=vmin, vmax=vmax, shading="flat")
        mr = ax_r.pcolormesh(
            [0, 1], ye, root[:, None], cmap=cmap, vmin=vmin, vmax=vmax, shading="flat"
        )
        ink = "w" if i == 0 else "k"  # readable on the dark (top) and light (bottom) ends
        if i == 1 and c.size > 1 and mu.size > 1:
            levels = [v for v in (3, 3.5, 4, 5, 6, 8, 10) if vmin < v < vmax]
            cs = ax.contour(c, mu, flap, levels=levels, colors="0.25", linewidths=0.6)
            ax.clabel(cs, fontsize=MIN_FONTSIZE, fmt="%g")
        (b,) = ax.plot(
            amap.best_centres,
            mu,
            color=ink,
            marker="o",
            markersize=3,
            linewidth=1.2,
            label="best centre",
        )
        best.append(b)
        ax.text(amap.best_centres[0], ye[0], " best", color=ink, fontsize=MIN_FONTSIZE, va="bottom")
        if amap.node_r is not None and c[0] <= amap.node_r <= c[-1]:
            nodes.append(
                ax.axvline(amap.node_r, color=ink, linestyle="--", linewidth=1.0, label="node")
            )
            ax.text(
                amap.node_r,
                ye[-1],
                f" node {amap.node_r:.2f}",
                color=ink,
                fontsize=MIN_FONTSIZE,
                va="top",
                ha="left",
            )
        ax.set_ylabel(r"advance ratio $\mu$")
        unit = "\n[1e-3/deg]" if i == 0 else "\n[deg]"
        ax_r.set_xticks([0.5], ["root\npitch" + unit], fontsize=MIN_FONTSIZE)
        ax_r.set_yticks([])
        for k, v in enumerate(root):
            text = f"{v * 1e3:.2f}" if i == 0 else f"{v:.2f}"
            ax_r.text(0.5, mu[k], text, ha="center", va="center", fontsize=MIN_FONTSIZE, color="k")
        cb = fig.colorbar(m, cax=cax, label=label)
        if i == 1 and np.nanmax(flap) > vmax:
            cb.ax.set_title(f"max\n{np.nanmax(flap):.0f}", fontsize=MIN_FONTSIZE)
        axes += [ax, ax_r]
        meshes += [m, mr]
        cbars.append(cb)
    axes[0].tick_params(labelbottom=False)
    axes[2].set_xlabel(f"servoflap centre r/R (flap {amap.flap_length:g} R long)")
    h_label = f"{amap.harmonic:g}/rev"
    fig.suptitle(
        title
        or f"{amap.rotor.get('name', '')}: thrust authority at {h_label}, servoflap map and "
        "root pitch",
        fontsize=10,
        x=left / width,
        ha="left",
    )
    artists = {
        "meshes": tuple(meshes),
        "colorbars": tuple(cbars),
        "best_lines": tuple(best),
        "node_lines": tuple(nodes),
    }
    return PlotHandle(fig, axes[:4], (*best, *nodes), None, artists)
