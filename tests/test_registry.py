"""The controller registry: one conformance suite for every registered controller (as cvxpy runs
every solver through the same reference problems), and one name = one controller everywhere.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hhc import defaults
from hhc.controllers.base import HarmonicController, SampledController
from hhc.controllers.registry import CONTROLLERS, BuildContext, build_controller, entry
from hhc.errors import ScenarioError
from hhc.studies.comparison import compare
from hhc.studies.run import run_scenario
from hhc.studies.scenario import default_study, load_scenario, plant_of

#: the example user controllers (examples/*.py), run through the same suite by name
USER = ("user_controller:LeakyHarmonicIntegrator", "pycontrol_design:ResonantController")
for _name in USER:  # import them from the examples folder, as a scenario file there would
    entry(_name, base_dir=Path(__file__).resolve().parents[1] / "examples")
NAMES = sorted(CONTROLLERS) + list(USER)
#: the minimum options a controller needs (everything else from its declared defaults)
REQUIRED = {"open-loop": {"u_deg": [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]}}


def _scenario(name: str, *, scale: float = 1.0, revolutions: int = 12):
    """The default study (model CH-47, mu = 0.2, servoflap) with controller ``name`` and its
    defaults; the LQG needs as many inputs as outputs, which every actuator set has."""
    amp = [scale * a for a in defaults.HUB_DISTURBANCE_G]
    values = {
        "controller.name": name,
        "simulation.revolutions": revolutions,
        "disturbance.hub.amplitude_g": amp,
    }
    values |= {f"controller.{k}": v for k, v in REQUIRED.get(name, {}).items()}
    return default_study().with_values(values)


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_builds_from_defaults_and_runs(name):
    """Every entry builds from its declared defaults, runs a short closed loop on the model
    CH-47, is an instance of the interface of its kind and reports events as records."""
    entry_ = entry(name)
    sc = _scenario(name)
    res = run_scenario(sc)
    ctl = res.controller_object
    if name == "none":
        assert ctl is None
    else:
        assert isinstance(ctl, HarmonicController | SampledController)
        assert isinstance(ctl.events, list)
        for ev in ctl.events:
            assert {"rev", "kind", "detail"} <= set(ev)
    s = res.summary
    assert s["controller"] == name and s["revolutions"] == 12
    assert (s["predicted_spectral_radius"] is not None) == entry_.hhc_family
    if entry_.hhc_family:  # the final model's exact loop radius; the initial one when kept
        from hhc.analysis.loop import loop_spectral_radius

        direct = loop_spectral_radius(plant_of(sc)[1], ctl)
        assert s["predicted_spectral_radius"] == direct
        if ctl.identifier is None:
            assert s["initial_spectral_radius"] == direct
    assert np.isfinite(s["final_vibration_g"])
    if name not in ("none", "open-loop"):
        assert s["vibration_reduction_percent"] > 50.0, name


@pytest.mark.parametrize("name", [n for n in NAMES if entry(n).respects_limits], ids=str)
def test_respects_the_limits_it_claims(name):
    """A controller that claims to respect the actuator limits keeps every blade within them
    on a disturbance beyond the servoflap's capacity (2x the default, ~1.2x its capacity):
    no revolution over the limit, and the steady command at most at the limit."""
    res = run_scenario(_scenario(name, scale=2.0, revolutions=40))
    s = res.summary
    assert s["limit_violations"] == {"servoflap": 0}
    assert s["steady_peak_deg"]["servoflap"] <= defaults.SERVOFLAP_LIMIT_DEG * (1 + 1e-9)


def test_every_option_is_documented_with_an_allowed_range():
    for e in map(entry, NAMES):
        assert e.description
        for opt in e.options:
            assert opt.doc, (e.name, opt.key)
            assert opt.allowed_text(), (e.name, opt.key)


def test_unknown_option_and_name_are_refused():
    plant, dp = plant_of(default_study())
    ctx = BuildContext(plant, dp, dp.tmatrix(), 0, "test")
    with pytest.raises(ScenarioError, match=r"unknown key 'alpah' in \[controller\]"):
        build_controller("hhc", {"alpah": 0.5}, ctx)
    with pytest.raises(ScenarioError, match="unknown controller 'pid'"):
        build_controller("pid", {}, ctx)


def test_one_name_is_one_controller(tmp_path):
    """What ``compare`` runs under a name is what a scenario file with that name runs: the
    saved scenarios reproduce every compare run exactly through ``hhc run``'s path."""
    base = default_study().with_values({"simulation.revolutions": 12})
    res = compare(base, actuators=("servoflap",), capacity=False)
    paths = res.save_scenarios(tmp_path)
    assert len(paths) == len(res.runs)
    for run, path in zip(res.runs, paths, strict=True):
        again = run_scenario(load_scenario(path))
        assert again.scenario.controller == run.scenario.controller
        np.testing.assert_array_equal(again.simulation.harmonics, run.simulation.harmonics)
        np.testing.assert_array_equal(again.simulation.u_history, run.simulation.u_history)


def test_automatic_control_weight_is_scale_free():
    """The automatic ``wu`` of a wide T (swashplate and servoflap: 12 inputs, 6 outputs) is
    relative to ``Wz``: the cost ``c z'Wz z + u'(c Wu) u`` is ``c`` times the cost with ``Wz``,
    so scaling ``wz`` by ``c`` leaves the HHC gains unchanged.  (The registry's former rule,
    ``1e-4 x mean eig(T'T)`` whatever ``wz``, weakened the control weight ``c`` times; no stored
    result used a ``wz`` other than 1, where both rules agree.)"""
    from hhc.controllers.tmatrix import optimal_gain

    plant, dp = plant_of(default_study().with_values({"actuators.use": "both"}))
    ctx = BuildContext(plant, dp, dp.tmatrix(), 0, "test")
    gains = []
    for wz in (1.0, 100.0):
        ctl = build_controller("hhc", {"wz": wz}, ctx)
        assert ctl.weights.Wu > 0  # the wide T needs the weight
        gains.append(optimal_gain(ctl.T_hat, ctl.weights)[0])
    np.testing.assert_allclose(gains[1], gains[0], rtol=1e-9, atol=1e-12 * np.abs(gains[0]).max())


def test_each_hhc_default_has_one_value():
    """The registry's HHC options, a bare TMatrixController, the design object and the robust
    design's defaults are the one set in hhc.defaults.HHC_DESIGN (alpha 0.5: the robust
    design)."""
    from hhc.analysis.loop_design import ROBUST_DEFAULTS
    from hhc.controllers.tmatrix import HHCDesign, TMatrixController

    ctl = TMatrixController(np.eye(6))
    design = HHCDesign()
    for key in ("alpha", "settle_revs", "update_every", "average"):
        want = defaults.HHC_DESIGN[key]
        assert entry("hhc").option(key).default == want
        assert getattr(ctl, key) == getattr(design, key) == getattr(ROBUST_DEFAULTS, key) == want
    assert defaults.HHC_DESIGN["alpha"] == 0.5


def test_context_position_map_kept_once_per_context():
    """A build context's position map is the discrete plant's, computed once and handed out
    as a copy (a builder writing into its copy changes no other's); another context computes
    its own."""
    sc = default_study()
    plant, dp = plant_of(sc)
    ctx = BuildContext(plant, dp, dp.tmatrix(), 0, "test")
    first = ctx.position_map()
    assert np.array_equal(first, dp.position_map())
    first[:] = 0.0
    assert np.array_equal(ctx.position_map(), dp.position_map())
    other = BuildContext(plant, dp, dp.tmatrix(), 0, "other")  # kept per context, not shared
    assert "_position_map" not in other.__dict__
    assert np.array_equal(other.position_map(), dp.position_map())
