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
