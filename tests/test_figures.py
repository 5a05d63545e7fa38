"""Every figure read at its saved size, and the issue-21 figure fixes (item 4).

* every text of every figure function is at least :data:`MIN_FONTSIZE` and lies inside the
  saved canvas (the calibration Bode's magnitude label was cut at the left edge, the gallery
  authority map printed its root-pitch values at 6 pt);
* vibration on a log axis stops at 1e-6 of the open-loop level (clipped there, the floor
  stated on the axis) instead of the round-off floor 12 decades down;
* coinciding lines stay distinguishable: the markers of two controllers whose lines are the
  same (hhc-clipped and allocation while no limit binds) sit at different revolutions;
* the margins map is diverging and centred on radius 1, its legend outside the axes;
* the time history's hub loads are drawn without their steady (per-revolution mean) part;
* the demo's figures are drawn without mathtext (log ticks ``10⁻³`` in plain text, the
  value of their tick) and with their panel titles clear of the panel's other text;
  ``write_plots`` gives the garbage collector back as it found it (issue 20 item 4).

Plot tests check the handle and the rendered layout, not pixels (docs/conventions).
"""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import TwoSlopeNorm
from matplotlib.text import Text

from hhc.plotting._layout import MIN_FONTSIZE, RELATIVE_FLOOR, floor_note, log_floor

SAVE_DPI = 100  # savefig's default (the gallery and hhc plot save at 100-120)


@pytest.fixture(scope="module")
def comparison():
    """Two controllers on the servoflap at mu = 0.2 (the limit does not bind: their loops
    coincide), and the open-loop baseline."""
    from hhc.studies.comparison import compare
    from hhc.studies.scenario import default_study

    study = default_study().with_values({"simulation.revolutions": 24})
    return compare(
        study, actuators=("servoflap",), controllers=("hhc-clipped", "allocation"), capacity=False
    )


@pytest.fixture(scope="module")
def run():
    from hhc.studies.run import run_scenario
    from hhc.studies.scenario import default_study

    return run_scenario(default_study().with_values({"simulation.revolutions": 16}))


@pytest.fixture(scope="module")
def sweep_result():
    from hhc.studies.scenario import default_study
    from hhc.studies.sweeps import sweep

    base = default_study().with_values(
        {"controller.name": "hhc", "actuators.use": "servoflap", "simulation.revolutions": 12}
    )
    return sweep(base, {"mu": [0.0, 0.2], "flap_span": ["0.6-0.8", "0.8-1.0"]}, progress=False)


def _figures(comparison, run, sweep_result):
    from hhc.analysis.convergence import convergence_history
    from hhc.analysis.robustness import ModelUncertainty, radius_map
    from hhc.analysis.thrust import authority_map, bode_data
    from hhc.controllers.tmatrix import HHCDesign
    from hhc.models import rotor_structure
    from hhc.plotting.loads import power_plot
    from hhc.plotting.loop import convergence_plot, radius_map_plot
    from hhc.plotting.model import authority_map_plot, bode_plot, mode_shape_plot
    from hhc.plotting.simulation import harmonic_bar_plot, time_history_plot
    from hhc.plotting.study import deflection_plot, harmonics_plot, sweep_plot, vibration_plot
    from hhc.studies.scenario import plant_of

    st = rotor_structure("ch47-model")
    _, dp = plant_of(run.scenario)
    rmap = radius_map(dp, HHCDesign(alpha=0.5), phase_deg=np.linspace(-90, 90, 7), gain=[0.6, 1.4])
    amap = authority_map(st, mus=(0.0, 0.4), flap_centres=(0.4, 0.6, 0.8))
    yield "vibration", vibration_plot(comparison)
    yield "deflection", deflection_plot(comparison)
    yield "harmonics", harmonics_plot(comparison)
    yield "power", power_plot(comparison)
    yield "time_history", time_history_plot(run)
    yield "run_harmonics", harmonic_bar_plot(run)
    yield "sweep", sweep_plot(sweep_result, x="mu")
    yield "sweep_flap", sweep_plot(sweep_result, x="mu", y="peak_servoflap_deg")
    unc = ModelUncertainty(40.0, (0.9, 1.1))
    yield "margins", radius_map_plot(rmap, uncertainty=unc, title="servoflap")
    bode = bode_data(st, input="servoflap", flap_spans=[(0.4, 0.6), (0.6, 0.8), (0.8, 1.0)])
    yield "bode", bode_plot(bode)
    yield "authority", authority_map_plot(amap)
    yield "modes", mode_shape_plot(st.modes, st.props.name)
    yield "convergence", convergence_plot(convergence_history(run))


def _texts(fig):
    for artist in fig.findobj(Text):
        if artist.get_visible() and artist.get_text().strip():
            yield artist


def test_every_text_is_readable_and_inside_the_saved_figure(comparison, run, sweep_result):
    """At the saved size, no text is smaller than MIN_FONTSIZE or cut by the canvas edge."""
    for name, h in _figures(comparison, run, sweep_result):
        fig = h.figure
        fig.set_dpi(SAVE_DPI)
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        renderer = canvas.get_renderer()
        width, height = fig.bbox.width, fig.bbox.height
        ticks = {
            id(t)
            for ax in fig.axes
            for axis in (ax.xaxis, ax.yaxis)
            for t in axis.get_ticklabels(which="both")
        }
        for t in _texts(fig):
            where = f"{name}: {t.get_text()!r}"
            assert t.get_fontsize() >= MIN_FONTSIZE - 1e-9, where
            if id(t) in ticks:  # only the ticks inside the view are drawn: checked below
                continue
            box = t.get_window_extent(renderer)
            assert box.x0 >= -1 and box.y0 >= -1, where
            assert box.x1 <= width + 1 and box.y1 <= height + 1, where
        # everything drawn (tick labels included) inside the canvas [in]
        tight = fig.get_tightbbox(renderer)
        w_in, h_in = fig.get_size_inches()
        assert tight.x0 >= -0.01 and tight.y0 >= -0.01, (name, tight)
        assert tight.x1 <= w_in + 0.01 and tight.y1 <= h_in + 0.01, (name, tight)


def test_vibration_is_clipped_at_a_floor_relative_to_the_open_loop(comparison, run):
    """The log axis ends at 1e-6 x the largest baseline, every line is clipped there (not at
    the round-off floor), and the axis says so."""
    from hhc.plotting.simulation import time_history_plot
    from hhc.plotting.study import vibration_plot

    h = vibration_plot(comparison)
    top = max(float(np.max(r.simulation.baseline)) for r in comparison.runs)
    assert h.floor == pytest.approx(RELATIVE_FLOOR * top, rel=1e-12)
    assert h.axes[0].get_ylim()[0] == pytest.approx(h.floor, rel=1e-12)
    for ln, r in zip(h.lines, comparison.runs, strict=True):
        np.testing.assert_array_equal(ln.get_ydata(), np.maximum(r.simulation.vibration, h.floor))
    assert min(float(np.min(r.simulation.vibration)) for r in comparison.runs) < h.floor
    assert floor_note() in h.axes[0].get_ylabel()
    th = time_history_plot(run)  # 16 revolutions: not yet at the floor
    assert th.floor == pytest.approx(RELATIVE_FLOOR * float(np.max(run.simulation.baseline)))
    low = float(np.min(run.simulation.vibration))
    assert low > th.floor
    # the axis ends at the decade below the smallest value, never below the floor
    bottom = th.axes[0].get_ylim()[0]
    assert bottom >= th.floor and bottom == pytest.approx(10.0 ** np.floor(np.log10(low)))
    long = time_history_plot(comparison.runs[0])  # 24 revolutions: cancelled
    assert long.axes[0].get_ylim()[0] == pytest.approx(long.floor, rel=1e-12)
    assert float(np.min(long.vibration_lines[0].get_ydata())) == pytest.approx(long.floor)
    # bars: the axis reaches down to the smallest value above 1e-6 of the largest (a whole
    # decade); a residual of 1e-9 g next to a 0.05 g baseline is "below the axis", not a
    # reason to draw seven more decades
    assert log_floor(np.array([0.05, 3e-7])) == pytest.approx(1e-7)
    assert log_floor(np.array([0.05, 0.02, 1e-9])) == pytest.approx(1e-2)
    assert log_floor(np.array([0.05, 1e-16])) == pytest.approx(1e-2)


def test_sweep_residual_floor(sweep_result):
    """Reductions above 99 % are the residual on a log axis that ends at 1e-4 % (1e-6 of
    the open loop), not at the 1e-15 % of round-off."""
    from hhc.plotting.study import RESIDUAL_FLOOR_PERCENT, sweep_plot

    assert RESIDUAL_FLOOR_PERCENT == pytest.approx(100 * RELATIVE_FLOOR)
    h = sweep_plot(sweep_result, x="mu")
    assert h.transform == "residual"
    ys = np.concatenate([ln.get_ydata() for ln in h.lines])
    assert ys.min() >= RESIDUAL_FLOOR_PERCENT
    assert h.axes[0].get_ylim()[0] == pytest.approx(RESIDUAL_FLOOR_PERCENT)


def _marked_x(line) -> set:
    x = np.asarray(line.get_xdata(), dtype=float)
    every = line.get_markevery()
    if isinstance(every, tuple):
        offset, step = every
        idx = np.arange(offset, x.size, step)
    else:
        idx = np.asarray(every)
    return {float(v) for v in x[idx] if np.isfinite(v)}


def test_coinciding_controllers_stay_distinguishable(comparison):
    """hhc-clipped and allocation draw the same vibration and deflection here (the limit
    does not bind); each line carries its own markers, at revolutions the other's do not."""
    from hhc.plotting.study import deflection_plot, vibration_plot

    runs = {r.controller: r for r in comparison.runs}
    a, b = runs["hhc-clipped"].simulation, runs["allocation"].simulation
    np.testing.assert_allclose(a.vibration[:8], b.vibration[:8], rtol=1e-6)  # they coincide
    for h in (vibration_plot(comparison), deflection_plot(comparison)):
        by = {ln.get_label().split("/")[1]: ln for ln in h.lines}
        la, lb = by["hhc-clipped"], by["allocation"]
        assert la.get_marker() not in ("", "None", None) and lb.get_marker() != la.get_marker()
        ma, mb = _marked_x(la), _marked_x(lb)
        assert ma and mb and not ma & mb
    # the legend shows the markers too
    leg = vibration_plot(comparison).legend
    markers = [ln.get_marker() for ln in leg.get_lines()]
    assert sum(m not in ("", "None", None) for m in markers) >= 2


def test_margins_map_is_diverging_about_radius_one_with_the_legend_outside(run):
    from hhc.analysis.robustness import ModelUncertainty, radius_map
    from hhc.controllers.tmatrix import HHCDesign
    from hhc.plotting.loop import RADIUS_CMAP, radius_map_plot
    from hhc.studies.scenario import plant_of

    _, dp = plant_of(run.scenario)
    rmap = radius_map(dp, HHCDesign(alpha=1.0), phase_deg=np.linspace(-90, 90, 9), gain=[0.6, 1.4])
    for vmax in (1.5, 3.0):
        h = radius_map_plot(rmap, uncertainty=ModelUncertainty(40.0, (0.9, 1.1)), vmax=vmax)
        norm = h.mesh.norm
        assert isinstance(norm, TwoSlopeNorm) and norm.vcenter == 1.0 and norm.vmax == vmax
        assert h.mesh.get_cmap().name == RADIUS_CMAP
        assert norm(1.0) == pytest.approx(0.5)  # radius 1 is the map's centre colour
        canvas = FigureCanvasAgg(h.figure)
        canvas.draw()
        r = canvas.get_renderer()
        assert h.axes[0].get_legend() is None
        assert not h.legend.get_window_extent(r).overlaps(h.axes[0].get_window_extent(r))


def test_time_history_loads_without_their_steady_part(run):
    """Drawn every sample, each hub load has zero mean over every revolution; the removed
    steady part is the last revolution's mean of the g-unit loads (given in the legend)."""
    from hhc.plotting.simulation import time_history_plot

    sim = run.simulation
    K = sim.steps_per_rev
    y = sim.outputs / sim.plant.g_reference[None, :]
    h = time_history_plot(run, envelope=False)
    assert not h.envelope
    steady = y[-K:].mean(axis=0)
    np.testing.assert_allclose(h.steady, steady, rtol=1e-12, atol=1e-15)
    assert np.abs(steady).max() > 1e-3  # the case has a steady part to remove
    n = sim.revolutions * K
    for i, ln in enumerate(h.load_lines):
        drawn = np.asarray(ln.get_ydata())[:n].reshape(sim.revolutions, K)
        scale = np.abs(y[:, i]).max()
        assert np.abs(drawn.mean(axis=1)).max() <= 1e-12 * scale
        np.testing.assert_allclose(
            drawn,
            (y[:n, i] - np.repeat(y[:n, i].reshape(-1, K).mean(axis=1), K)).reshape(-1, K),
            rtol=0,
            atol=1e-15 * scale,
        )
    labels = [t.get_text() for t in h.figure.legends[1].get_texts()]
    assert labels[1].startswith("CM (mean ") and labels[1].endswith(" g)")


_SUPERSCRIPT_DIGITS = dict(zip("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789", strict=True))


def _decade_value(label: str) -> float:
    """The value of a plain-text power of ten, ``'10⁻³'`` -> 1e-3 (read independently of the
    formatter: the superscript characters mapped back one by one)."""
    assert label.startswith("10") and len(label) > 2, label
    return 10.0 ** int("".join(_SUPERSCRIPT_DIGITS[c] for c in label[2:]))


def test_demo_figures_draw_without_mathtext_and_titles_clear_of_the_ticks(comparison):
    """No text of the demo's figures is mathtext (parsed at every draw); a log axis labels
    each tick with its own value as a plain-text power of ten; a panel title, placed at a
    fixed height, does not overlap any tick label or offset text of its panel."""
    from matplotlib.ticker import LogLocator

    from hhc.plotting.loads import power_plot
    from hhc.plotting.study import deflection_plot, harmonics_plot, vibration_plot

    checked_logs = 0
    for fn in (vibration_plot, deflection_plot, harmonics_plot, power_plot):
        fig = fn(comparison).figure
        fig.set_dpi(SAVE_DPI)
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        renderer = canvas.get_renderer()
        for t in _texts(fig):
            assert "$" not in t.get_text(), (fn.__name__, t.get_text())
        for ax in fig.axes:
            for axis in (ax.xaxis, ax.yaxis):
                locator = axis.get_major_locator()  # InViewLocator: the ticks inside the view
                if not isinstance(getattr(locator, "locator", locator), LogLocator):
                    continue
                lo, hi = sorted(axis.get_view_interval())
                shown = [
                    (tick.get_loc(), tick.label1.get_text())
                    for tick in axis.get_major_ticks()
                    if lo * (1 - 1e-9) <= tick.get_loc() <= hi * (1 + 1e-9)
                ]
                assert len(shown) >= 2, fn.__name__
                for loc, label in shown:
                    if label:  # the inner panels of a shared axis have none
                        assert _decade_value(label) == pytest.approx(loc, rel=1e-12)
                        checked_logs += 1
            if not ax.get_title():
                continue
            title = ax.title.get_window_extent(renderer)
            others = [ax.yaxis.offsetText, ax.xaxis.offsetText]
            others += ax.xaxis.get_ticklabels() + ax.yaxis.get_ticklabels()
            for t in others:
                if t.get_visible() and t.get_text().strip():
                    assert not title.overlaps(t.get_window_extent(renderer)), (
                        fn.__name__,
                        ax.get_title(),
                        t.get_text(),
                    )
    assert checked_logs > 10


def test_write_plots_gives_the_collector_back_as_it_found_it(comparison, tmp_path):
    """write_plots (and a JSON save) freezes the older objects only while it draws: afterwards
    nothing is left
    frozen and the collector runs; objects a caller froze stay frozen, and a collector the
    caller disabled stays disabled."""
    import gc

    from hhc.plotting.study import write_plots

    assert gc.isenabled() and gc.get_freeze_count() == 0
    paths = write_plots(comparison, tmp_path / "a")
    assert sorted(paths) == ["deflection", "harmonics", "power", "vibration"]
    assert all(p.stat().st_size > 0 for p in paths.values())
    assert gc.isenabled() and gc.get_freeze_count() == 0
    comparison.save(tmp_path / "c.json")  # writing JSON freezes them too
    assert gc.isenabled() and gc.get_freeze_count() == 0
    gc.freeze()  # a caller's own (a forking server)
    try:
        frozen = gc.get_freeze_count()
        write_plots(comparison, tmp_path / "b")
        # still frozen (unfreezing would leave none; a few frozen objects die meanwhile)
        assert gc.get_freeze_count() > frozen // 2 and gc.isenabled()
    finally:
        gc.unfreeze()
    gc.disable()
    try:
        write_plots(comparison, tmp_path / "c")
        assert not gc.isenabled() and gc.get_freeze_count() == 0
    finally:
        gc.enable()
