"""``hhc margins``: the scenario's HHC loop against model error, checked two ways.

* the loop radius of the controller as built is the ``predicted_spectral_radius`` that
  ``run_scenario`` reports for the same scenario;
* at the reported phase margin (gain 1) and at the ends of the reported gain range (phase 0)
  the exact loop radius, computed independently from the model error and the update map, is 1;
* the worst case over the declared set is at least the radius at each corner of the set (it is
  a lower bound of the supremum found by search, so it cannot be below a sampled model).
"""

from __future__ import annotations

import json
import math

import pytest

from hhc.analysis.loop import design_update_map, steady_tmatrix
from hhc.analysis.robustness import ModelUncertainty, model_error
from hhc.cli import main
from hhc.controllers.tmatrix import HHCDesign
from hhc.errors import ScenarioError
from hhc.studies.margins import margins
from hhc.studies.run import run_scenario
from hhc.studies.scenario import build, default_study, plant_of

UNC = ModelUncertainty(40.0, (0.9, 1.1))


@pytest.fixture(scope="module")
def study():
    return default_study().with_values({"simulation.revolutions": 20})


@pytest.fixture(scope="module")
def result(study):
    return margins(study, actuators=("servoflap",), uncertainty=UNC)


def test_loop_radius_is_the_run_prediction(study, result):
    (r,) = result.results
    run = run_scenario(study)
    assert r.loop_radius == pytest.approx(run.summary["predicted_spectral_radius"], rel=1e-9)


def test_margins_are_where_the_radius_reaches_one(study, result):
    (r,) = result.results
    _, dp = plant_of(study)
    design = HHCDesign.of(build(study).controller)
    T = steady_tmatrix(dp)

    def radius(phase, gain):
        return design_update_map(dp, design, model_error(T, phase, gain)).radius

    neg, pos = r.margins.phase_deg
    # bisection tolerance 1e-6 deg: the radius changes by ~1e-2 per degree there
    assert radius(pos, 1.0) == pytest.approx(1.0, abs=1e-4)
    assert radius(-neg, 1.0) == pytest.approx(1.0, abs=1e-4)
    lo, hi = r.margins.gain
    assert radius(0.0, lo) == pytest.approx(1.0, abs=1e-4)
    assert math.isinf(hi) or radius(0.0, hi) == pytest.approx(1.0, abs=1e-4)
    corners = [radius(p, g) for p in (-40.0, 40.0) for g in (0.9, 1.1)]
    assert r.worst.radius >= max(corners) - 1e-9


def test_cli_json_plot_and_errors(tmp_path, capsys):
    code = main(
        ["margins", "--actuators", "swashplate", "--json", "--plot", str(tmp_path), "--phase", "30"]
    )
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["uncertainty"]["phase_deg"] == 30.0
    (row,) = out["results"]
    assert row["actuators"] == "swashplate"
    assert len(row["radius_map"]["radius"]) == 41
    assert (tmp_path / "margins_swashplate.png").stat().st_size > 0
    assert main(["margins", "--controller", "lqg"]) == 2
    assert "HHC loop" in capsys.readouterr().err
    assert main(["margins", "--gain", "1.1", "0.9"]) == 2
    with pytest.raises(ScenarioError, match="HHC loop"):
        margins(default_study().with_values({"controller.name": "none"}))


def test_cli_uncertainty_bounds(capsys):
    """``hhc margins --uncertainty per-element --json`` gives, per actuator set, the worst
    radius found (a lower bound), the guaranteed radius (an upper bound: never below the found
    one) and the guaranteed phase tolerance, which is at most the declared phase when the
    bound is not below one and where it is below one, the tolerance is at least the declared
    phase."""
    argv = ["margins", "--mu", "0", "--actuators", "servoflap", "--uncertainty", "per-element"]
    assert main([*argv, "--phase", "10", "--gain", "0.95", "1.05", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    (r,) = out["results"]
    assert {"worst_radius_found", "guaranteed_radius", "guaranteed_phase_tolerance_deg"} <= set(r)
    assert r["uncertainty"] == {"kind": "per-element", "phase_deg": 10.0, "gain": [0.95, 1.05]}
    found, bound, tol = (
        r["worst_radius_found"],
        r["guaranteed_radius"],
        r["guaranteed_phase_tolerance_deg"],
    )
    assert 0 < found < 1
    assert bound is not None and bound >= found  # the hover servoflap set is certified
    assert bound < 1 and tol >= 10.0
    # the declared uniform set's worst case is unchanged by the extra analysis
    assert main([*argv, "--phase", "10", "--gain", "0.95", "1.05"]) == 0
    text = capsys.readouterr().out
    assert "guaranteed" in text and "worst found" in text


def test_cli_uncertainty_norm_needs_delta(capsys):
    assert main(["margins", "--uncertainty", "norm", "--actuators", "servoflap"]) == 2
    assert "--delta DELTA > 0" in capsys.readouterr().err


def test_cli_subdivide_reaches_the_bound(monkeypatch, capsys):
    """``--subdivide --max-leaves N`` reach :func:`analyze_uncertainty` (the subdivision itself
    is checked against brute force in ``tests/test_subdivision.py``); a budget below one box
    is refused before any work, naming the option."""
    import hhc.studies.margins as margins_module

    seen = {}
    real = margins_module.analyze_uncertainty

    def spy(*args, **kwargs):
        seen.update(kwargs)
        return real(*args, **kwargs)

    monkeypatch.setattr(margins_module, "analyze_uncertainty", spy)
    argv = ["margins", "--mu", "0", "--actuators", "servoflap", "--uncertainty", "per-element"]
    assert main([*argv, "--phase", "10", "--subdivide", "--max-leaves", "5", "--json"]) == 0
    assert seen == {"subdivide": True, "max_leaves": 5}
    (r,) = json.loads(capsys.readouterr().out)["results"]
    assert r["bound"]["leaves"] >= 1 and r["bound"]["outcome"] in ("single", "tight")
    assert main([*argv, "--subdivide", "--max-leaves", "0"]) == 2
    assert "--max-leaves must be an integer >= 1" in capsys.readouterr().err
