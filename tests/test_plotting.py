"""The plotting layer: one style per controller, layout helpers, and the new figures (the
authority map, identification and convergence), checked through their handles."""

from __future__ import annotations

import pytest

from hhc.controllers.registry import CONTROLLERS
from hhc.plotting.style import BASELINE_STYLE, CONTROLLER_STYLES, controller_style


@pytest.mark.parametrize("name", list(CONTROLLERS), ids=str)
def test_every_registered_controller_has_its_own_style(name):
    style = controller_style(name)
    assert style is CONTROLLER_STYLES[name]
    others = [controller_style(n) for n in CONTROLLERS if n != name]
    assert all(style.color != o.color for o in others)
    assert style.color != BASELINE_STYLE.color


def test_unregistered_controller_style_is_stable_and_distinct():
    a, b = controller_style("my-controller"), controller_style("my-controller")
    assert a == b and a.label == "my-controller"
    assert a.color not in {s.color for s in CONTROLLER_STYLES.values()}


def test_grid_figure_margins_in_inches():
    from hhc.plotting._layout import grid_figure, legend_width

    fig, axes = grid_figure(2, 3, panel=(2.0, 1.5), left=1.0, right=0.5, legend=1.0)
    assert axes.shape == (2, 3)
    w, h = fig.get_size_inches()
    assert w == pytest.approx(1.0 + 3 * 2.0 + 2 * 0.35 + 0.5 + 1.0)
    assert axes[0, 0].get_position().x0 * w == pytest.approx(1.0)
    assert (1 - axes[0, 2].get_position().x1) * w == pytest.approx(1.5)
    assert legend_width(["a much longer label"]) > legend_width(["short"])


# -- authority map ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def ch47():
    from hhc.models import rotor_structure

    return rotor_structure("ch47-model")


def test_authority_map_matches_single_cases(ch47):
    """Every cell is the single-case thrust authority of that flap span and mu; degrees for
    0.1 g are 0.1 x the nominal C_T/sigma over the magnitude (the project's g scaling)."""
    import numpy as np

    from hhc.analysis.thrust import authority_map, authority_map_table, thrust_authority

    amap = authority_map(ch47, mus=(0.0, 0.3), flap_centres=(0.5, 0.7), flap_length=0.2)
    assert amap.servoflap.shape == (2, 2) and amap.flap_spans == [(0.4, 0.6), (0.6, 0.8)]
    for i, mu in enumerate(amap.mus):
        for j, span in enumerate(amap.flap_spans):
            ref = thrust_authority(ch47, mu, flap_span=span)
            assert amap.servoflap[i, j] == pytest.approx(ref.servoflap, rel=1e-12)
            assert amap.root_pitch[i] == pytest.approx(ref.root_pitch, rel=1e-12)
            flap_deg, root_deg = amap.deg_for()
            assert flap_deg[i, j] == pytest.approx(ref.servoflap_deg_for_0p1g, rel=1e-12)
            assert root_deg[i] == pytest.approx(ref.root_pitch_deg_for_0p1g, rel=1e-12)
    # the thesis: the 0.6-0.8 R flap is much more effective than the 0.4-0.6 R one in hover
    assert amap.best_centres[0] == 0.7
    np.testing.assert_array_equal(amap.best_centres, np.array([0.7, 0.7]))
    assert 0.7 < amap.node_r < 0.78
    assert "best centre" in authority_map_table(amap)
    d = amap.as_dict()
    assert d["harmonic"] == 3 and len(d["servoflap_per_deg"]) == 2


def test_authority_map_default_grid_and_errors(ch47):
    from hhc.analysis.thrust import authority_map
    from hhc.errors import RotorInputError

    amap = authority_map(ch47, mus=(0.0,))
    c = amap.flap_centres
    assert c[0] == pytest.approx(ch47.props.root_cutout + 0.1) and c[-1] == pytest.approx(0.9)
    with pytest.raises(RotorInputError, match="flap_length"):
        authority_map(ch47, mus=(0.0,), flap_length=0.0)
    with pytest.raises(RotorInputError, match="flap centre"):
        authority_map(ch47, mus=(0.0,), flap_centres=[])


def test_authority_map_plot_handle(ch47):
    from hhc.analysis.thrust import authority_map
    from hhc.plotting.model import authority_map_plot

    amap = authority_map(ch47, mus=(0.0, 0.2, 0.4), flap_centres=(0.4, 0.55, 0.7, 0.85))
    h = authority_map_plot(amap)
    assert len(h.axes) == 4 and len(h.meshes) == 4 and len(h.colorbars) == 2
    assert h.meshes[0].get_array().size == 12 and h.meshes[1].get_array().size == 3
    assert len(h.best_lines) == 2 and len(h.node_lines) == 2
    assert list(h.best_lines[0].get_xdata()) == list(amap.best_centres)
    assert h.axes[2].get_xlabel().startswith("servoflap centre")
    with pytest.raises(TypeError, match="AuthorityMap"):
        authority_map_plot({"a": 1})


# -- convergence and identification -----------------------------------------------------------
def _run(controller: str, revolutions: int = 24, extra: dict | None = None):
    from hhc.studies.run import run_scenario
    from hhc.studies.scenario import default_study

    values = {
        "controller.name": controller,
        "actuators.use": "servoflap",
        "plant.model": "lti",
        "simulation.revolutions": revolutions,
    } | (extra or {})
    return run_scenario(default_study().with_values(values))


@pytest.fixture(scope="module")
def hhc_run():
    return _run("hhc")


def test_convergence_follows_the_predicted_radius(hhc_run):
    """On the exact model the measured contraction per update is the predicted loop radius
    (within 10 %: the fit sees the transient of the first updates)."""
    from hhc.analysis.convergence import convergence_history
    from hhc.plotting.loop import convergence_plot

    h = convergence_history(hhc_run)
    assert h.radius == pytest.approx(hhc_run.predicted_spectral_radius)
    assert h.period == 1.0 and h.update_revolutions.size == h.increments.size > 10
    assert h.observed_rate == pytest.approx(h.radius, rel=0.1)
    assert h.predicted[h.anchor] == pytest.approx(h.error[h.anchor])
    p = convergence_plot(h)
    assert len(p.error_lines) == len(p.predicted_lines) == len(p.increment_lines) == 1
    assert p.error_lines[0].get_color() == "tab:blue"  # the hhc colour
    assert p.axes[0].get_yscale() == "log"


def test_convergence_of_a_sampled_controller_uses_its_closed_loop_radius():
    from hhc.analysis.convergence import convergence_history

    run = _run("lqg", 20)
    h = convergence_history(run)
    rho = run.summary["closed_loop_spectral_radius"] ** run.simulation.steps_per_rev
    assert h.radius == pytest.approx(rho) and h.increments.size == 0
    assert h.observed_rate == pytest.approx(rho, rel=0.1)


def test_identification_history(hhc_run):
    """A fixed-gain HHC designed on the simulated plant holds the true T (error at round-off);
    an RLS-identified one starts off and ends closer."""
    from hhc.analysis.identify import identification_history
    from hhc.errors import InputError
    from hhc.plotting.loop import identification_plot

    fixed = identification_history(hhc_run)
    assert not fixed.identified and fixed.final_error < 1e-10
    rls = identification_history(_run("hhc-rls", 30, {"controller.initial_T": "identity-scaled"}))
    assert rls.identified and rls.final_error < rls.relative_error[0]
    h = identification_plot([rls, fixed])
    assert h.labels == ("hhc-rls", "hhc") and len(h.vibration_lines) == 3  # + baseline
    with pytest.raises(InputError, match="T_true must have shape"):
        identification_history(hhc_run, T_true=[[1.0]])
    with pytest.raises(InputError, match="no T-matrix controller history"):
        identification_history(object())


# -- the one plot handle ------------------------------------------------------------------------
PLOT_MODULES = ("model", "simulation", "study", "loop")


def _figure_functions() -> list:
    import importlib
    import inspect

    out = []
    for m in PLOT_MODULES:
        mod = importlib.import_module(f"hhc.plotting.{m}")
        out += [
            getattr(mod, n)
            for n in mod.__all__
            if n.endswith("_plot") and inspect.isfunction(getattr(mod, n))
        ]
    return out


@pytest.mark.parametrize("fn", _figure_functions(), ids=lambda f: f.__name__)
def test_every_figure_function_returns_the_one_handle(fn):
    """python-control returns one ``ControlPlot`` from every plot function; so does hhc."""
    import typing

    from hhc.plotting.handle import PlotHandle

    assert typing.get_type_hints(fn)["return"] is PlotHandle


def test_plotting_declares_no_other_handle_class():
    import importlib
    import inspect

    from matplotlib.ticker import Locator

    classes = set()
    for m in (*PLOT_MODULES, "_layout", "style", "handle"):
        mod = importlib.import_module(f"hhc.plotting.{m}")
        classes |= {
            name
            for name, obj in vars(mod).items()
            if inspect.isclass(obj)
            and obj.__module__ == mod.__name__
            and not issubclass(obj, Locator)  # a tick helper, not a handle
        }
    assert classes == {"PlotHandle", "LineStyle"}
    assert len(_figure_functions()) == 13  # the functions the parametrized test above checks


def test_plot_handle_holds_lines_axes_figure_legend_and_named_artists(hhc_run):
    import dataclasses

    from matplotlib.figure import Figure

    from hhc.plotting import PlotHandle
    from hhc.plotting.simulation import time_history_plot

    h = time_history_plot(hhc_run)
    assert isinstance(h, PlotHandle) and isinstance(h.figure, Figure)
    assert isinstance(h.axes, tuple) and all(ax.figure is h.figure for ax in h.axes)
    assert all(line.axes in h.axes for line in h.lines)  # every data line is on a panel
    assert h.legend is h.figure.legends[0]
    assert h.labels == tuple(line.get_label() for line in h.lines)
    # the named artists read as attributes and partition the data lines as before
    assert h.vibration_lines + h.load_lines + h.deflection_lines == h.lines
    assert h.artists["limit_lines"] is h.limit_lines and len(h.limit_lines) == 2
    with pytest.raises(AttributeError, match="no 'bars'; it has figure, axes, lines"):
        _ = h.bars
    with pytest.raises(dataclasses.FrozenInstanceError):
        h.lines = ()  # type: ignore[misc]
    with pytest.raises(TypeError):
        h.artists["envelope"] = True  # type: ignore[index]
    with pytest.raises(TypeError, match="figure must be a matplotlib Figure"):
        PlotHandle(None, ())  # type: ignore[arg-type]
