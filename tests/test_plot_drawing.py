"""The cheaper drawing of the demo's figures draws what matplotlib's own way draws (issue 20
item 4): the in-view locator (:class:`hhc.plotting._layout.InViewLocator`) keeps exactly the
ticks the axis draws (the reference: matplotlib's own drawn ticks of the same axes, linear and
log), the PNG writer writes the pixels ``savefig`` writes (the reference: Pillow's decoding of
matplotlib's file), and ``write_plots`` pauses the collector only while it draws.
"""

from __future__ import annotations

import gc

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import LogLocator

from hhc.plotting._layout import InViewLocator, ticks_in_view

#: (x scale, x limits, y scale, y limits): ends on and off a tick, log decades and between
CASES = [
    ("linear", (0.0, 60.0), "linear", (-3.45, 3.45)),
    ("linear", (0.3, 7.9), "log", (1e-7, 0.3)),
    ("log", (2e-3, 40.0), "log", (1e-6, 1.0)),
]


def _axes(xscale, xlim, yscale, ylim):
    fig = Figure(figsize=(4, 3))
    ax = fig.subplots()
    ax.plot([1, 2], [1e-3, 1e-2])
    ax.set_xscale(xscale)
    ax.set_yscale(yscale)
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    if yscale == "log":
        ax.yaxis.set_major_locator(LogLocator(base=10.0, numticks=8))
    return fig, ax


def _drawn_ticks(axis) -> np.ndarray:
    """The locations of the ticks matplotlib drew on ``axis`` (after a draw)."""
    return np.array([t.get_loc() for t in axis._update_ticks() if t in axis.majorTicks])


@pytest.mark.parametrize("case", CASES, ids=["linear", "log-y", "log-log"])
def test_in_view_locator_keeps_exactly_the_ticks_drawn(case):
    fig, ax = _axes(*case)
    FigureCanvasAgg(fig).draw()
    drawn = {k: _drawn_ticks(getattr(ax, k + "axis")) for k in "xy"}
    labels = {k: [t.get_text() for t in getattr(ax, f"get_{k}ticklabels")()] for k in "xy"}
    outside = {k: getattr(ax, k + "axis").get_majorticklocs().size - drawn[k].size for k in "xy"}
    fig2, ax2 = _axes(*case)
    ticks_in_view(fig2)
    FigureCanvasAgg(fig2).draw()
    for k in "xy":
        axis = getattr(ax2, k + "axis")
        assert isinstance(axis.get_major_locator(), InViewLocator)
        np.testing.assert_allclose(axis.get_majorticklocs(), drawn[k], rtol=1e-12)
        shown = dict(zip(getattr(ax, k + "axis").get_majorticklocs(), labels[k], strict=True))
        assert [t.get_text() for t in getattr(ax2, f"get_{k}ticklabels")()] == [
            shown[v] for v in axis.get_majorticklocs()
        ]
    assert sum(outside.values()) > 0  # the case has ticks outside the view to drop


def test_write_plots_pauses_the_collector_only_while_it_draws(monkeypatch, tmp_path):
    """The figures are drawn with the collector paused, one young pass after each figure
    (it frees the figure just saved), and the collector is given back as it was."""
    from hhc.plotting import study

    seen = []

    def figure(result):
        seen.append(gc.isenabled())
        fig = Figure(figsize=(1, 1))
        return study.PlotHandle(fig, tuple(fig.subplots(1, 1, squeeze=False).ravel()), (), None, {})

    monkeypatch.setattr(study, "vibration_plot", figure)
    monkeypatch.setattr(study, "deflection_plot", figure)
    monkeypatch.setattr(study, "harmonics_plot", figure)

    class Result:
        runs = ()

    passes = []
    monkeypatch.setattr(gc, "collect", lambda generation=2: passes.append(generation) or 0)
    assert gc.isenabled()
    paths = study.write_plots(Result(), tmp_path)
    assert sorted(paths) == ["deflection", "harmonics", "vibration"]
    assert seen == [False, False, False] and passes == [0, 0, 0]
    assert gc.isenabled() and gc.get_freeze_count() == 0
    gc.disable()
    try:
        seen.clear()
        passes.clear()
        study.write_plots(Result(), tmp_path)
        assert seen == [False] * 3 and passes == [] and not gc.isenabled()
    finally:
        gc.enable()


@pytest.mark.parametrize("transparent", [False, True], ids=["opaque", "transparent"])
def test_png_has_the_pixels_savefig_writes(tmp_path, transparent):
    """:func:`save_png` (no row filter, one draw) decodes, with Pillow's PNG decoder, to the
    pixels matplotlib's own ``savefig`` writes for the same figure: RGB for an opaque figure,
    RGBA with its alpha for a transparent one; the resolution is stored."""
    from PIL import Image

    from hhc.plotting._png import save_png

    fig, ax = _axes("linear", (0.0, 60.0), "log", (1e-6, 1.0))
    ax.plot([0, 30, 60], [1e-5, 0.3, 1e-3], "o-", label="a line")
    ax.set_title("title")
    ax.legend()
    if transparent:
        fig.patch.set_alpha(0.0)
        ax.patch.set_alpha(0.3)
    fig.savefig(tmp_path / "ref.png", dpi=90)
    save_png(fig, tmp_path / "new.png", dpi=90)
    assert fig.dpi == Figure().dpi  # restored
    ref, new = Image.open(tmp_path / "ref.png"), Image.open(tmp_path / "new.png")
    assert new.mode == ("RGBA" if transparent else "RGB") and new.size == ref.size
    np.testing.assert_array_equal(np.asarray(new), np.asarray(ref.convert(new.mode)))
    assert new.info["dpi"] == pytest.approx((90, 90), abs=0.01)
    assert new.text["Software"].startswith("Matplotlib")
