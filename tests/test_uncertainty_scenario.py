"""Uncertainty sets in a scenario (issue 18, item 1): ``[controller.uncertainty]`` and the
drawn model error ``[controller] model_error*``; and the one uniform worst-case search (item 2).

References
----------
* The drawn model is checked against its definition element by element: each complex
  element of the controller's model over the design T is ``g e^{j phi}`` with ``|phi|`` within
  the phase bound and ``g`` within the gain interval (the ratio of the complex elements of the
  block layout of :mod:`hhc.conventions`), and it is the set's own seeded sample
  (:meth:`~hhc.analysis.uncertainty.PerElementUncertainty.sample`) with that seed.
* The run's guaranteed radius is an upper bound: never below the exact radius of random models
  of the declared set on the simulated plant (:func:`~hhc.analysis.uncertainty.sampled_radii`).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hhc.analysis.loop import steady_tmatrix
from hhc.analysis.robustness import ModelUncertainty, model_error, worst_case_radius
from hhc.analysis.uncertainty import (
    PerElementUncertainty,
    UniformUncertainty,
    analyze_uncertainty,
    sampled_radii,
    uncertainty_set,
    worst_case,
)
from hhc.cli import main
from hhc.controllers.tmatrix import HHCDesign
from hhc.core.discrete import discretize
from hhc.core.plant import make_plant
from hhc.errors import InputError, ScenarioError
from hhc.models import FlightCondition
from hhc.studies.run import run_scenario, summary_text
from hhc.studies.scenario import build, default_study, load_scenario

TEMPLATE = """
[rotor]
name = "{rotor}"
[flight]
mu = {mu}
[plant]
model = "lti"
[actuators]
use = "{act}"
[disturbance.hub]
amplitude_g = [0.05, 0.02, 0.02]
[controller]
name = "hhc"
{controller}
[simulation]
revolutions = {revs}
seed = 7
"""


def _scenario(tmp_path, controller="", rotor="ch47-model", mu=0.0, act="servoflap", revs=8):
    path = tmp_path / "s.toml"
    path.write_text(TEMPLATE.format(rotor=rotor, mu=mu, act=act, controller=controller, revs=revs))
    return load_scenario(path)


def _elements(T):
    return T[..., 0::2, 0::2] + 1j * T[..., 0::2, 1::2]


# ----------------------------------------------------------------------------------------------
# the drawn model
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["per-element", "uniform"])
def test_drawn_model_is_a_member_and_the_sets_seeded_sample(tmp_path, kind):
    s = _scenario(
        tmp_path,
        f'model_error = "{kind}"\nmodel_error_phase_deg = 20.0\nmodel_error_gain = [0.9, 1.1]\n'
        "model_error_seed = 3",
    )
    b = build(s)
    T = b.discrete.tmatrix()
    T_hat = b.controller.T_hat
    nonzero = np.abs(_elements(T)) > 1e-9 * np.abs(_elements(T)).max()  # hover: some are 0
    ratio = _elements(T_hat)[nonzero] / _elements(T)[nonzero]
    assert np.all(np.abs(np.angle(ratio, deg=True)) <= 20.0 + 1e-9)
    assert np.all((np.abs(ratio) >= 0.9 - 1e-12) & (np.abs(ratio) <= 1.1 + 1e-12))
    if kind == "per-element":
        assert np.ptp(np.angle(ratio)) > 0.01  # each element its own error
        uset = PerElementUncertainty(20.0, (0.9, 1.1))
    else:
        assert np.ptp(np.angle(ratio)) < 1e-12 and np.ptp(np.abs(ratio)) < 1e-12
        uset = UniformUncertainty(20.0, (0.9, 1.1))
    assert np.allclose(T_hat, uset.sample(T, 1, seed=3)[0], rtol=0, atol=1e-15)


def test_drawn_model_seed_defaults_to_the_simulation_seed_and_keeps_the_uniform_keys(tmp_path):
    """No model_error_seed: [simulation] seed (7); model_phase_deg / model_gain rotate and
    scale T first, the per-element draw multiplies that."""
    s = _scenario(
        tmp_path,
        'model_error = "per-element"\nmodel_error_phase_deg = 30.0\nmodel_error_gain = [1.0, 1.2]\n'
        "model_phase_deg = 10.0\nmodel_gain = 1.05",
    )
    b = build(s)
    T = b.discrete.tmatrix()
    base = model_error(T, 10.0, 1.05)
    expected = PerElementUncertainty(30.0, (1.0, 1.2)).sample(base, 1, seed=7)[0]
    assert np.allclose(b.controller.T_hat, expected, rtol=0, atol=1e-15)
    other = build(s.with_values({"controller.model_error_seed": 8})).controller.T_hat
    assert not np.allclose(other, expected)


def test_drawn_model_changes_the_predicted_radius_as_its_exact_loop_says(tmp_path):
    """The run's predicted radius is the exact radius of the loop with the drawn model."""
    s = _scenario(
        tmp_path,
        'model_error = "per-element"\nmodel_error_phase_deg = 30.0\nmodel_error_gain = [0.9, 1.1]',
    )
    res = run_scenario(s)
    b = build(s)
    design = HHCDesign.of(b.controller)
    exact = sampled_radii(b.discrete, design, b.controller.T_hat[None])[0]
    assert res.summary["predicted_spectral_radius"] == pytest.approx(exact, rel=1e-9)
    nominal = sampled_radii(b.discrete, design, steady_tmatrix(b.discrete)[None])[0]
    assert abs(exact - nominal) > 1e-3


# ----------------------------------------------------------------------------------------------
# [controller.uncertainty] in a run
# ----------------------------------------------------------------------------------------------
def test_run_reports_the_declared_sets_bounds(tmp_path):
    s = _scenario(
        tmp_path,
        '[controller.uncertainty]\nkind = "per-element"\nphase_deg = 10.0\ngain = [0.95, 1.05]',
    )
    res = run_scenario(s)
    d = res.summary
    json.dumps(d)
    assert d["uncertainty"] == {"kind": "per-element", "phase_deg": 10.0, "gain": [0.95, 1.05]}
    dp = build(s).discrete
    T = steady_tmatrix(dp)
    design = HHCDesign.of(build(s).controller)
    sampled = sampled_radii(dp, design, PerElementUncertainty(10.0, (0.95, 1.05)).sample(T, 40))
    assert sampled.max() <= d["worst_radius_found"] * (1 + 1e-12) / 0.95  # search >= 95 %
    assert sampled.max() <= d["guaranteed_radius"]
    assert d["worst_radius_found"] <= d["guaranteed_radius"] < 1.0
    # proven at +-10 deg, so the tolerance (bisection step 0.25 deg) reaches 10 deg
    assert d["guaranteed_phase_tolerance_deg"] >= 10.0 - 0.25
    assert d["uncertainty_notes"] == []
    # nothing diverges: no singular rotor, no family search reported
    assert d["fixed_gain"] is None or not d["fixed_gain"]["no_integral_gain_proven"]
    text = summary_text(d)
    assert "model set  per-element: worst radius found" in text and "guaranteed" in text


def test_run_without_the_table_has_no_bound_fields(tmp_path):
    d = run_scenario(_scenario(tmp_path)).summary
    assert "worst_radius_found" not in d and "guaranteed_radius" not in d


def test_divergent_set_names_the_identified_controllers():
    """Model CH-47 at mu 0.3, swashplate, per-element +-20 deg x 0.9-1.1: the search finds a
    diverging model (the issue's table: cond T 3.3, the elementwise error reaches 0.39 of each
    element), and the note names the remedy."""
    dp = discretize(make_plant("ch47-model", FlightCondition(0.3), actuators="swashplate"), 64)
    T = steady_tmatrix(dp)
    rep = analyze_uncertainty(
        dp, HHCDesign().for_model(T), PerElementUncertainty(20.0, (0.9, 1.1)), n_samples=60
    )
    assert rep.worst.radius >= 1.0
    assert sampled_radii(dp, HHCDesign().for_model(T), rep.worst.model[None])[0] >= 1.0
    assert any("hhc-rls" in n and "hhc-kalman" in n for n in rep.notes)


def test_unproven_set_says_why():
    """Model CH-47 at mu 0.3, servoflap, per-element +-20 deg x 0.9-1.1: every model found
    converges, but the discs around each element's set hold a singular model, so no radius is
    certified; the notes say that, and name the remedy."""
    dp = discretize(make_plant("ch47-model", FlightCondition(0.3), actuators="servoflap"), 64)
    T = steady_tmatrix(dp)
    rep = analyze_uncertainty(
        dp,
        HHCDesign().for_model(T),
        PerElementUncertainty(20.0, (0.9, 1.1)),
        n_samples=60,
        phase_tolerance=False,
    )
    assert rep.worst.radius < 1.0
    assert not math.isfinite(rep.bound.radius)
    text = " ".join(rep.notes)
    assert "not guaranteed" in text and "hhc-rls" in text and "no finite bound" in text
    assert "singular" in text


def test_margins_uses_the_scenarios_declared_set(tmp_path, capsys):
    path = tmp_path / "m.toml"
    path.write_text(
        TEMPLATE.format(
            rotor="h34",
            mu=0.0,
            act="swashplate",
            revs=4,
            controller='[controller.uncertainty]\nkind = "uniform"\nphase_deg = 30.0\n'
            "gain = [0.9, 1.1]",
        )
    )
    assert main(["margins", str(path), "--json"]) == 0
    r = json.loads(capsys.readouterr().out)["results"][0]
    assert r["uncertainty"] == {"kind": "uniform", "phase_deg": 30.0, "gain": [0.9, 1.1]}
    assert r["worst_radius_found"] <= r["guaranteed_radius"]


def test_scenario_round_trip_keeps_the_keys(tmp_path):
    s = _scenario(
        tmp_path,
        'model_error = "per-element"\nmodel_error_phase_deg = 20.0\nmodel_error_gain = [0.9, 1.1]\n'
        '[controller.uncertainty]\nkind = "per-element"\n'
        "phase_deg = [[10.0, 20.0, 20.0], [20.0, 5.0, 20.0], [20.0, 20.0, 0.0]]\n"
        "gain = [0.9, 1.1]",
    )
    path = tmp_path / "again.toml"
    path.write_text(s.to_toml())
    again = load_scenario(path)
    assert again.controller == s.controller
    uset = uncertainty_set(again.controller.as_dict["uncertainty"], np.zeros((6, 6)))
    assert isinstance(uset, PerElementUncertainty)
    assert uset.phase_deg[2, 2] == 0.0 and uset.phase_deg[0, 0] == 10.0


# ----------------------------------------------------------------------------------------------
# hostile values of every key
# ----------------------------------------------------------------------------------------------
BAD_AT_LOAD = [
    ('model_error = "random"', r"\[controller\] model_error.*'per-element'"),
    ("model_error = 1", r"model_error"),
    ("model_error_phase_deg = 200.0", r"model_error_phase_deg = 200.*\[0, 180\)"),
    ("model_error_phase_deg = -1.0", r"model_error_phase_deg = -1"),
    ('model_error_phase_deg = "20"', r"model_error_phase_deg"),
    ("model_error_gain = [1.1, 0.9]", r"model_error_gain.*g1 <= g2"),
    ("model_error_gain = [0.9]", r"model_error_gain.*list of 2 numbers"),
    ("model_error_gain = [0.0, 1.1]", r"model_error_gain.*outside the allowed range"),
    ("model_error_gain = 1.1", r"model_error_gain"),
    ("model_error_seed = -1", r"model_error_seed = -1 is outside"),
    ("model_error_seed = 1.5", r"model_error_seed.*not an integer"),
    ("uncertainty = 3", r"\[controller\] uncertainty.*must be a table"),
    ("[controller.uncertainty]\nphase_deg = 10.0", r"missing required key 'kind'"),
    ('[controller.uncertainty]\nkind = "box"', r"kind = 'box' is not allowed.*'per-element'"),
    ('[controller.uncertainty]\nkind = "uniform"\nphase = 10.0', r"unknown key 'phase'"),
    ('[controller.uncertainty]\nkind = "uniform"', r"kind = 'uniform' needs phase_deg"),
    ('[controller.uncertainty]\nkind = "per-element"\nphase_deg = 180.0', r"\[0, 180\)"),
    ('[controller.uncertainty]\nkind = "per-element"\nphase_deg = -5.0', r"phase_deg = -5"),
    (
        '[controller.uncertainty]\nkind = "per-element"\nphase_deg = [[1.0, 2.0], [3.0]]',
        r"phase_deg = .* must be a number or \(per-element\) one per element",
    ),
    ('[controller.uncertainty]\nkind = "per-element"\nphase_deg = true', r"phase_deg = true"),
    ('[controller.uncertainty]\nkind = "per-element"\ngain = [1.1, 0.9]', r"0 < g1 <= g2"),
    ('[controller.uncertainty]\nkind = "per-element"\ngain = [0.9]', r"must be a pair"),
    ('[controller.uncertainty]\nkind = "per-element"\ngain = [-1.0, 1.0]', r"0 < g1 <= g2"),
    (
        '[controller.uncertainty]\nkind = "per-element"\nphase_deg = 10.0\ndelta = 0.1',
        r"delta does not apply to kind = 'per-element'",
    ),
    (
        '[controller.uncertainty]\nkind = "uniform"\nphase_deg = [[1.0]]',
        r"phase_deg per element does not apply to kind = 'uniform'",
    ),
    ('[controller.uncertainty]\nkind = "norm"', r"kind = 'norm' needs delta"),
    ('[controller.uncertainty]\nkind = "norm"\ndelta = 1.5', r"delta = 1.5 is outside.*\(0, 1\)"),
    (
        '[controller.uncertainty]\nkind = "norm"\ndelta = 0.2\nphase_deg = 10.0',
        r"phase_deg does not apply to kind = 'norm'",
    ),
]


@pytest.mark.parametrize(("snippet", "pattern"), BAD_AT_LOAD, ids=[b[0] for b in BAD_AT_LOAD])
def test_bad_values_are_refused_naming_the_key(tmp_path, snippet, pattern):
    with pytest.raises(ScenarioError, match=r"s\.toml: .*" + pattern):
        _scenario(tmp_path, snippet)


BAD_AT_BUILD = [
    ("model_error_phase_deg = 20.0", r"model_error_phase_deg has no effect with model_error"),
    ("model_error_seed = 4", r"model_error_seed has no effect"),
    ('model_error = "per-element"', r"model_error = 'per-element' draws nothing"),
]


@pytest.mark.parametrize(("snippet", "pattern"), BAD_AT_BUILD, ids=[b[0] for b in BAD_AT_BUILD])
def test_inconsistent_model_error_keys_are_refused_at_build(tmp_path, snippet, pattern):
    s = _scenario(tmp_path, snippet)
    with pytest.raises(ScenarioError, match=r"s\.toml: \[controller\] name = 'hhc': " + pattern):
        build(s)


def test_per_element_bounds_of_the_wrong_shape_are_refused_before_the_run(tmp_path):
    s = _scenario(
        tmp_path,
        '[controller.uncertainty]\nkind = "per-element"\nphase_deg = [[10.0, 20.0], [5.0, 5.0]]',
    )
    with pytest.raises(ScenarioError, match=r"s\.toml: \[controller.uncertainty\] phase_deg per "):
        run_scenario(s)
    with pytest.raises(InputError, match="gain per element must be 3 rows of 3 pairs"):
        uncertainty_set({"kind": "per-element", "gain": [[[0.9, 1.1]]]}, np.zeros((6, 6)))


# ----------------------------------------------------------------------------------------------
# item 2: one uniform worst-case search
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("rotor", "act"), [("h34", "swashplate"), ("ch47-model", "both")])
def test_uniform_set_worst_case_is_the_box_search(rotor, act):
    """``worst_case`` on a UniformUncertainty and ``worst_case_radius`` on the same box are one
    search: the same model and radius (to round-off), and that radius is the model's exact
    one."""
    dp = discretize(make_plant(rotor, FlightCondition(0.1), actuators=act), 64)
    T = steady_tmatrix(dp)
    design = HHCDesign().for_model(T)
    a = worst_case(dp, design, UniformUncertainty(40.0, (0.9, 1.1)))
    b = worst_case_radius(dp, design, ModelUncertainty(40.0, (0.9, 1.1)))
    assert a.radius == pytest.approx(b.radius, rel=1e-12)
    assert a.params == pytest.approx([b.phase_deg, b.gain], rel=1e-12)
    assert np.allclose(a.model, model_error(T, b.phase_deg, b.gain), rtol=0, atol=1e-15)
    assert a.radius == pytest.approx(sampled_radii(dp, design, a.model[None])[0], rel=1e-12)
    grid = UniformUncertainty(40.0, (0.9, 1.1)).sample(T, 100, seed=1)
    assert sampled_radii(dp, design, grid).max() <= a.radius * (1 + 1e-9) / 0.95


def test_compare_says_when_no_fixed_gain_holds():
    """hhc compare on a base declaring a divergent set (model CH-47, mu 0.3, swashplate,
    per-element +-20 deg x 0.9-1.1) notes it per run, naming the identified controllers."""
    from hhc.studies.comparison import compare
    from hhc.studies.scenario import default_study

    base = default_study().with_values(
        {
            "flight.mu": 0.3,
            "plant.model": "lti",
            "simulation.revolutions": 30,
            "controller.uncertainty": {
                "kind": "per-element",
                "phase_deg": 20.0,
                "gain": [0.9, 1.1],
            },
        }
    )
    lines: list[str] = []
    res = compare(
        base, actuators=("swashplate",), controllers=("hhc",), capacity=False, progress=lines.append
    )
    assert res.runs[0].summary["worst_radius_found"] >= 1.0
    # a singular member of the set proves that no integral-action gain holds (h18c wording)
    assert any(
        line.startswith("swashplate / hhc: no fixed gain with integral action") for line in lines
    )
    assert any(
        line.startswith("swashplate / hhc: with this design a model of the set diverges")
        for line in lines
    )
    assert any(line.startswith("swashplate / hhc: ") and "hhc-kalman" in line for line in lines)
    # a design of the robust grid is certified there (with a weight): the note names the option
    assert any(
        line.startswith("swashplate / hhc: [controller] design = 'robust' would choose")
        for line in lines
    )


def test_run_summary_carries_the_fixed_gain_proof(tmp_path):
    """H-34 at mu 0.3 on the servoflap, per-element +-20 deg x 0.9-1.1: the set holds a rotor
    with a singular T-matrix (``tests/test_fixed_gain.py`` checks it), and the run's summary
    carries that proof beside its note, the singular rotor inside the set to round-off."""
    s = default_study().with_values(
        {
            "rotor.name": "h34",
            "flight.mu": 0.3,
            "actuators.use": "servoflap",
            "simulation.revolutions": 4,
            "controller.uncertainty": {
                "kind": "per-element",
                "phase_deg": 20.0,
                "gain": [0.9, 1.1],
            },
        }
    )
    d = run_scenario(s).summary
    json.dumps(d)
    fg = d["fixed_gain"]
    assert fg["no_integral_gain_proven"] is True
    assert fg["singular_member"]["sigma_ratio"] < 1e-11 and fg["singular_member"]["margin"] > 0
    assert any("singular" in n for n in d["uncertainty_notes"])
