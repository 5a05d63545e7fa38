"""``[controller] design = "robust"``: the run chooses a design the certificate proves over a
model set (issue 18, item 2).

The chosen design is checked independently of the choice: its guaranteed radius is recomputed
with :func:`hhc.analysis.uncertainty.guaranteed_radius`, random per-element models of the set are
drawn and their exact loop radius computed (every one must converge, and none may exceed the
guarantee), and the controller the run built must have the certified design's gain on its own
model (the relative weight made absolute there).  The hostile cases: a bad value, a controller
it does not apply to, a conflicting option and a bad set.
"""

from __future__ import annotations

import numpy as np
import pytest

from hhc.analysis.loop import loop_spectral_radius, steady_tmatrix
from hhc.analysis.robustness import model_gains
from hhc.analysis.uncertainty import PerElementUncertainty, guaranteed_radius, sampled_radii
from hhc.controllers.tmatrix import HHCDesign
from hhc.errors import ScenarioError
from hhc.studies.run import robust_choice, run_scenario, summary_text, weighted_residual
from hhc.studies.scenario import ControllerSpec, plant_of, scenario_from_dict

SET20 = PerElementUncertainty(20.0, (0.9, 1.1))  # the default set of design = "robust"


def _scenario(controller: dict, *, rotor="ch47-model", mu=0.0, use="swashplate", revs=12):
    return scenario_from_dict(
        {
            "rotor": {"name": rotor},
            "flight": {"mu": mu},
            "plant": {"model": "lti"},
            "actuators": {"use": use},
            "disturbance": {"hub": {"amplitude_g": [0.05, 0.02, 0.02]}},
            "controller": controller,
            "simulation": {"revolutions": revs},
        },
        "robust.toml",
    )


# -- the key's hostile cases ------------------------------------------------------------------
@pytest.mark.parametrize(
    ("controller", "match"),
    [
        ({"name": "hhc", "design": "best"}, r"\[controller\] design.*'fixed', 'robust'"),
        ({"name": "hhc", "design": 1}, r"\[controller\] design"),
        ({"name": "hhc-rls", "design": "robust"}, "applies to the fixed-gain.*identifies its"),
        ({"name": "hhc-kalman", "design": "robust"}, "applies to the fixed-gain"),
        ({"name": "lqg", "design": "robust"}, "applies to the fixed-gain.*not to 'lqg'"),
        ({"name": "none", "design": "robust"}, "applies to the fixed-gain"),
        ({"name": "hhc", "design": "robust", "alpha": 0.3}, "alpha = 0.3 conflicts"),
        ({"name": "hhc", "design": "robust", "wu": 1e-4}, "wu = 0.0001 conflicts"),
        ({"name": "allocation", "design": "robust", "settle_revs": 1}, "settle_revs = 1"),
        (
            {"name": "hhc", "design": "robust", "uncertainty": {"kind": "per-element"}},
            r"uncertainty.*needs phase_deg and/or gain",
        ),
        (
            {"name": "hhc", "design": "robust", "uncertainty": {"kind": "norm", "delta": 1.5}},
            "delta",
        ),
    ],
    ids=[
        "bad-value",
        "not-a-string",
        "rls",
        "kalman",
        "lqg",
        "none",
        "alpha-given",
        "wu-given",
        "settle-given",
        "set-without-bounds",
        "set-delta-out-of-range",
    ],
)
def test_hostile_design_keys(controller, match):
    with pytest.raises(ScenarioError, match=match) as info:
        _scenario(controller)
    assert "robust.toml" in str(info.value) or "uncertainty" in str(info.value)


def test_spec_and_variations_keep_the_rule():
    """A ControllerSpec refuses the same; switching the controller to an identified one drops
    the design (it has only 'fixed'); the key round-trips through the TOML tables."""
    with pytest.raises(ScenarioError, match="applies to the fixed-gain"):
        ControllerSpec("hhc-rls", design="robust")
    with pytest.raises(ScenarioError, match="design"):
        ControllerSpec("hhc", design="Robust")
    sc = _scenario({"name": "hhc-clipped", "design": "robust"})
    assert sc.to_dict()["controller"]["design"] == "robust"
    assert scenario_from_dict(sc.to_dict(), "again.toml").controller == sc.controller
    assert sc.with_values({"controller.name": "hhc-rls"}).controller.design == "fixed"
    assert sc.with_values({"controller.name": "allocation"}).controller.design == "robust"
    assert "design" not in _scenario({"name": "hhc"}).to_dict()["controller"]


# -- a case where the default is not certified but a grid design is --------------------------
def test_robust_run_where_the_default_is_not_certified():
    """Model CH-47 hover, swashplate, default set +-20 deg x 0.9-1.1: the alpha 0.5 default is
    not certified (a model of the set diverges, radius 1.31: bench_uncertainty.py --design);
    the run chooses a slower certified design, whose guaranteed radius (recomputed) is below 1
    and above every sampled model's exact radius."""
    sc = _scenario({"name": "hhc", "design": "robust"}, revs=20)
    res = run_scenario(sc)
    s = res.summary
    rd = s["robust_design"]
    assert s["design"] == "robust" and rd["certified"] and not rd["uncertainty_declared"]
    assert rd["uncertainty"] == {"kind": "per-element", "phase_deg": 20.0, "gain": [0.9, 1.1]}
    assert rd["alpha"] < 0.5 and rd["wu_relative"] == 0.0  # full cancellation kept
    assert "design = 'robust' chose alpha" in s["robust_design_note"]
    assert f"design     {s['robust_design_note']}" in summary_text(s)  # hhc run prints it
    _, dp = plant_of(sc)
    T = steady_tmatrix(dp)
    chosen = HHCDesign(
        alpha=rd["alpha"], wu=rd["wu_relative"], settle_revs=rd["settle_revs"]
    ).for_model(T)
    default = HHCDesign().for_model(T)
    assert guaranteed_radius(dp, default, SET20).radius >= 1.0  # not certified
    g = guaranteed_radius(dp, chosen, SET20).radius
    assert g < 1.0 and rd["guaranteed_radius"] < 1.0
    # each is a circle the certificate passed (the run's bisected down from the unit circle,
    # this one up from the nominal radius): every model's exact radius lies below both
    r = sampled_radii(dp, chosen, SET20.sample(T, 150, seed=3))
    assert r.max() < min(g, rd["guaranteed_radius"])
    ctl = res.controller_object
    assert ctl.design.alpha == rd["alpha"]
    assert s["predicted_spectral_radius"] == pytest.approx(loop_spectral_radius(dp, ctl))
    # nominal 0.722/rev: 0.722^18 < 3e-3 of the disturbance is left by the last revolutions
    assert s["vibration_reduction_percent"] > 99.0
    # a run (or hhc margins, hhc compare) with design = "fixed" names the option instead
    hint = robust_choice(dp).note(chosen=False)
    assert hint.startswith("[controller] design = 'robust' would choose alpha")
    assert "hhc-rls, hhc-kalman" in hint


def test_robust_weight_is_the_certified_gain_on_the_controllers_model():
    """Model CH-47 mu = 0.3, swashplate: no integral-action gain holds over the set (a singular
    rotor of it), so the choice carries a control weight; the registry's absolute wu is the
    relative one times trace(T_hat' T_hat) / 2m of the controller's model, so the built gain
    is the certified design's on that model, and the weighted optimum's residual is stated."""
    sc = _scenario({"name": "hhc", "design": "robust"}, mu=0.3, revs=6)
    res = run_scenario(sc)
    rd = res.summary["robust_design"]
    assert rd["certified"] and rd["wu_relative"] > 0.0
    ctl = res.controller_object
    T_hat = ctl.T_hat
    kappa = np.trace(T_hat.T @ T_hat) / T_hat.shape[1]
    assert rd["wu"] == pytest.approx(rd["wu_relative"] * kappa, rel=1e-12)
    rel = HHCDesign(alpha=rd["alpha"], wu=rd["wu_relative"], settle_revs=rd["settle_revs"])
    K_rel, Ku_rel = model_gains(rel, T_hat[None])
    K_abs, Ku_abs = model_gains(ctl.design, T_hat[None])
    np.testing.assert_allclose(K_abs, K_rel, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(Ku_abs, Ku_rel, rtol=1e-10, atol=1e-14)
    # the residual of the weighted optimum, against the fixed point of the simulation's
    # quasi-static update u = -(T' T + Wu)^-1 T' z0, computed here from the definition
    T = steady_tmatrix(plant_of(sc)[1])
    z0 = np.linalg.svd(T)[0][:, -1]  # the weakest output direction of T
    Wu = rd["wu_relative"] * np.trace(T.T @ T) / T.shape[1] * np.eye(T.shape[1])
    z = z0 - T @ np.linalg.solve(T.T @ T + Wu, T.T @ z0)
    assert rd["residual_fraction"] == pytest.approx(np.linalg.norm(z), rel=1e-9)
    assert weighted_residual(rel, T) == pytest.approx(rd["residual_fraction"], rel=1e-12)
    assert "weighted optimum, which leaves up to" in res.summary["robust_design_note"]


# -- nothing certified -------------------------------------------------------------------------
def test_nothing_certified_names_the_identified_controllers():
    """H-34 mu = 0.3, servoflap, +-40 deg x 0.9-1.1: none of the grid is certified, and a
    singular rotor of the set proves that no integral-action gain can be; model CH-47 hover,
    swashplate, +-45 deg: none certified and no such proof, so the note claims the grid alone.
    Both keep the defaults and name hhc-rls / hhc-kalman."""
    _, dp = plant_of(_scenario({"name": "hhc"}, rotor="h34", mu=0.3, use="servoflap"))
    choice = robust_choice(dp, PerElementUncertainty(40.0, (0.9, 1.1)))
    assert not choice.certified and choice.singular is not None
    assert choice.fields()["no_integral_gain_proven"] and choice.fields()["alpha"] is None
    note = choice.note()
    assert "none of the designs of the grid" in note and "proof by a singular rotor" in note
    assert "keeps the defaults" in note and "hhc-rls, hhc-kalman" in note
    assert robust_choice(dp, PerElementUncertainty(40.0, (0.9, 1.1))) is choice  # kept

    _, dp = plant_of(_scenario({"name": "hhc"}))
    choice = robust_choice(dp, PerElementUncertainty(45.0, (0.9, 1.1)))
    assert not choice.certified and choice.singular is None
    note = choice.note()
    assert "none of the designs of the grid" in note and "proof" not in note
    assert "sufficient, not necessary" in note and "hhc-rls, hhc-kalman" in note


def test_the_key_reference_states_the_grid_and_the_default_set():
    """The scenario-format text of ``design`` quotes the grid and set the run uses."""
    from hhc.analysis.uncertainty import ROBUST_ALPHAS, ROBUST_SET, ROBUST_SETTLE_REVS, ROBUST_WUS
    from hhc.studies import schema

    doc = {o.key: o.doc for o in schema.CONTROLLER_OPTIONS}["design"]
    for name, grid in (
        ("alpha", ROBUST_ALPHAS),
        ("wu", ROBUST_WUS),
        ("settle_revs", ROBUST_SETTLE_REVS),
    ):
        assert f"{name} {min(grid):g}-{max(grid):g}" in doc, name
    lo, hi = ROBUST_SET["gain"]
    assert (
        f"{ROBUST_SET['kind']} phase +-{ROBUST_SET['phase_deg']:g} deg x gain {lo:g}-{hi:g}" in doc
    )
