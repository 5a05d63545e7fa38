"""The periodic rotor as the simulated truth: ``[plant] model`` / ``design_model``.

Closed loops run, by default in forward flight, on the blade-by-blade periodic rotor
(:mod:`hhc.core.periodic`) while the controllers are designed on the LTI (MBC) model, so a study
no longer tests a controller against its own design model. Checked here:

* ``auto`` resolves to the periodic rotor for mu > 0 and to the LTI model in hover, where the
  two are the same system (identical blades, no advance ratio: the multi-blade transformation
  is exact), so an explicit ``periodic`` run in hover reproduces the LTI run to round-off;
* ``[plant]`` is read, written and validated like every section; the LQG refuses a periodic
  design model (it is an LTI design);
* ``design_model = "periodic"`` hands the controllers the periodic plant's T-matrix;
* runs on the periodic plant report the steady blade outputs (tip twist, tip pitch, tip lift
  coefficient of every blade), plotted by ``run --plot``;
* ``lti-error`` reports the periodic rotor's Floquet multipliers, whose least-damped exponent
  in hover is the LTI model's least-damped eigenvalue (same system, two computations).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hhc.cli import main
from hhc.core.discrete import PeriodicDiscretePlant, discretize
from hhc.core.periodic import PeriodicPlant
from hhc.core.plant import make_plant
from hhc.errors import ScenarioError
from hhc.models import rotor_structure
from hhc.studies.comparison import compare
from hhc.studies.run import run_scenario
from hhc.studies.scenario import (
    build,
    default_study,
    design_of,
    plant_of,
    scenario_from_dict,
)

REVS = 12


def _study(**values):
    return default_study().with_values({"simulation.revolutions": REVS} | values)


def test_auto_is_periodic_in_forward_flight_and_lti_in_hover():
    fwd = _study()
    assert fwd.flight.mu > 0 and fwd.plant_model == "auto"
    assert fwd.simulated_model == "periodic"
    assert isinstance(plant_of(fwd)[1], PeriodicDiscretePlant)
    # the design model stays the LTI plant unless asked
    assert not isinstance(design_of(fwd)[1], PeriodicDiscretePlant)
    hover = _study(**{"flight.mu": 0.0})
    assert hover.simulated_model == "lti"
    assert not isinstance(plant_of(hover)[1], PeriodicDiscretePlant)
    assert _study(**{"plant.model": "lti"}).simulated_model == "lti"


def test_periodic_run_in_hover_equals_the_lti_run():
    """In hover the periodic rotor and the MBC model are one system: same vibration history."""
    base = {"flight.mu": 0.0, "controller.name": "hhc"}
    lti = run_scenario(_study(**base, **{"plant.model": "lti"}))
    per = run_scenario(_study(**base, **{"plant.model": "periodic"}))
    assert per.summary["plant"] == "periodic" and lti.summary["plant"] == "lti"
    a, b = lti.simulation.vibration, per.simulation.vibration
    # round-off of two discretizations of the same system (matrix exponentials of different
    # sizes, 1e-12 relative); 1e-9 of the open-loop level leaves a wide margin
    assert np.max(np.abs(a - b)) < 1e-9 * np.max(np.abs(a))


def test_plant_section_round_trips_and_is_validated():
    s = _study(**{"plant.model": "periodic", "plant.design_model": "periodic"})
    d = s.to_dict()
    assert d["plant"] == {"model": "periodic", "design_model": "periodic"}
    back = scenario_from_dict(d, source="rt.toml")
    required = {k: v for k, v in default_study().to_dict().items() if k != "plant"}
    assert (back.plant_model, back.design_model) == ("periodic", "periodic")
    # defaults are not written unless asked
    assert "plant" not in default_study().to_dict()
    assert default_study().to_dict(complete=True)["plant"] == {
        "model": "auto",
        "design_model": "lti",
    }
    with pytest.raises(ScenarioError, match=r"plant.*model.*allowed"):
        scenario_from_dict(required | {"plant": {"model": "floquet"}}, source="bad.toml")
    with pytest.raises(ScenarioError, match=r"design_model"):
        scenario_from_dict(required | {"plant": {"design_model": "auto"}}, source="bad.toml")
    with pytest.raises(ScenarioError, match=r"unknown key .typo. in \[plant\]"):
        scenario_from_dict(required | {"plant": {"typo": 1}}, source="bad.toml")


def test_lqg_refuses_a_periodic_design_model():
    with pytest.raises(ScenarioError, match=r"design_model.*LQG"):
        _study(**{"controller.name": "lqg", "plant.design_model": "periodic"})


def test_periodic_design_model_gives_the_controller_the_periodic_t_matrix():
    s = _study(**{"controller.name": "hhc", "plant.design_model": "periodic"})
    built = build(s)
    ref = discretize(
        PeriodicPlant.of(
            make_plant(
                rotor_structure(s.rotor),
                s.flight,
                actuators=s.actuators,
                swashplate=s.swashplate,
                servoflap=s.servoflap,
                inflow=s.inflow,
            )
        ),
        s.steps_per_rev,
    ).tmatrix()
    np.testing.assert_allclose(built.controller.T_hat, ref, rtol=1e-10, atol=1e-14)
    lti_t = design_of(_study(**{"controller.name": "hhc"}))[1].tmatrix()
    # the LTI and periodic T differ in forward flight (by a few per cent at mu = 0.2)
    assert np.linalg.norm(ref - lti_t) > 1e-3 * np.linalg.norm(ref)


@pytest.fixture(scope="module")
def periodic_run():
    # 48 steps per revolution: a whole number per blade spacing (3 blades), for the symmetry
    return run_scenario(_study(**{"controller.name": "hhc", "simulation.steps_per_rev": 48}))


def test_periodic_run_reports_blade_outputs(periodic_run):
    s = periodic_run.summary
    assert s["plant"] == "periodic" and s["design_model"] == "lti"
    bo = s["blade_outputs"]
    n_blades = len(bo["twist_tip_deg"])
    assert n_blades == plant_of(_study())[0].n_blades
    psi = np.asarray(bo["psi_deg"])
    twist = np.asarray(bo["twist_tip_deg"])
    assert twist.shape == (n_blades, psi.size) and np.all(np.isfinite(twist))
    # identical blades, one revolution apart in phase: blade k at psi is blade 0 at
    # psi + 2 pi k / N (the periodic rotor's blade symmetry)
    step = psi.size // n_blades
    for k in range(1, n_blades):
        np.testing.assert_allclose(
            twist[k], np.roll(twist[0], -k * step), rtol=1e-8, atol=1e-10 * np.abs(twist).max()
        )
    json.dumps(s, default=float)  # machine-readable as it stands


def test_blade_output_plot(periodic_run):
    import matplotlib

    matplotlib.use("Agg")
    from hhc.plotting.simulation import blade_output_plot

    h = blade_output_plot(periodic_run)
    n_blades = len(periodic_run.summary["blade_outputs"]["twist_tip_deg"])
    assert len(h.twist_lines) == n_blades and len(h.lift_lines) == n_blades
    lti = run_scenario(_study(**{"controller.name": "none", "plant.model": "lti"}))
    with pytest.raises(TypeError, match="periodic"):
        blade_output_plot(lti)


def test_run_cli_plant_options_and_plot(tmp_path, capsys):
    path = default_study().save(tmp_path / "study.toml")
    code = main(
        [
            "run",
            str(path),
            "--revolutions",
            str(REVS),
            "--plant",
            "periodic",
            "--json",
            "--plot",
            str(tmp_path),
        ]
    )
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["plant"] == "periodic"
    assert (tmp_path / "run_blade_outputs.png").stat().st_size > 0


def test_compare_runs_on_the_periodic_plant_by_default():
    res = compare(
        _study(**{"simulation.revolutions": 20}),
        actuators=("servoflap",),
        controllers=("hhc-clipped",),
        capacity=False,
    )
    d = res.summary
    assert d["plant"] == "periodic" and d["design_model"] == "lti"
    (row,) = d["runs"]
    # designed on the LTI model, run on the rotor: still converges (loop radius < 1) and
    # reduces the default disturbance
    assert row["predicted_spectral_radius"] < 1
    assert row["vibration_reduction_percent"] > 50


def test_lti_error_reports_floquet_multipliers(capsys):
    assert main(["lti-error", "--rotor", "ch47-model", "--mu", "0", "0.3", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["cases"]
    for r in rows:
        fl = r["floquet"]
        # a damped rotor: every multiplier inside the unit circle, and the spectral radius is
        # exp(2 pi s_max) over one revolution
        assert fl["spectral_radius"] < 1
        assert math.isclose(
            fl["spectral_radius"],
            math.exp(2 * math.pi * fl["least_damped_exponent_per_rev"]),
            rel_tol=1e-9,
        )
    hover = rows[0]
    assert hover["mu"] == 0
    # hover: the periodic rotor is the LTI system, its least-damped exponent the LTI eigenvalue
    assert math.isclose(
        hover["floquet"]["least_damped_exponent_per_rev"],
        hover["lti_least_damped_eigenvalue_per_rev"],
        rel_tol=1e-7,
        abs_tol=1e-9,
    )
