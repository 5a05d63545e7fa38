"""The aerodynamic options on the command line and in scenarios (issue 22, item 4).

``--aero`` and ``--inflow-forcing`` reach every command that builds the rotor model
(``authority``, ``bode``, ``run``, ``compare``, ``sweep``, ``margins``): each command's result
with ``--aero unsteady`` is the one computed from the unsteady model through the library (or,
for the closed-loop commands, differs from the quasi-steady run where the model enters);
``authority --aero unsteady`` prints the quasi-steady authority beside it; a scenario can
design its controller on one aerodynamic model and run it on the other.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hhc.analysis.aero_effect import authority_change
from hhc.analysis.thrust import bode_data, thrust_authority
from hhc.cli import main
from hhc.errors import ScenarioError
from hhc.models import rotor_structure
from hhc.studies.scenario import default_study, design_of, load_scenario, plant_of

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
HOVER = str(EXAMPLES / "hover_servoflap_hhc.toml")


def _json(capsys, argv) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_authority(capsys):
    """The authority with --aero unsteady is the unsteady model's, and the quasi-steady one is
    reported beside it with the ratio and the phase change."""
    argv = ["authority", "--rotor", "ch47-model", "--mu", "0.2", "--json"]
    out = _json(capsys, [*argv, "--aero", "unsteady"])
    st = rotor_structure("ch47-model")
    ref = thrust_authority(st.with_aerodynamics(model="unsteady"), 0.2)
    assert out["servoflap_per_deg"] == pytest.approx(ref.servoflap_per_deg, rel=1e-12)
    assert out["aerodynamics"]["model"] == "unsteady"
    (change,) = out["aero_change"]
    qs = thrust_authority(st, 0.2)
    assert change["servoflap_per_deg_reference"] == pytest.approx(qs.servoflap_per_deg, rel=1e-12)
    expected = np.degrees(np.angle(ref.servoflap / qs.servoflap))
    assert change["servoflap_phase_change_deg"] == pytest.approx(expected, abs=1e-9)
    plain = _json(capsys, argv)
    assert "aerodynamics" not in plain and "aero_change" not in plain
    assert plain["servoflap_per_deg"] == pytest.approx(qs.servoflap_per_deg, rel=1e-12)


def test_authority_table_4_1(capsys):
    """Table 4.1's cases (mu 0, 0.2, 0.4 x three flap spans) with the comparison table."""
    spans = [["--flap-span", a, b] for a, b in (("0.4", "0.6"), ("0.6", "0.8"), ("0.8", "1.0"))]
    argv = ["authority", "--rotor", "ch47-model", "--mu", "0", "0.2", "0.4", "--sweep"]
    assert main([*argv, *sum(spans, []), "--aero", "unsteady"]) == 0
    text = capsys.readouterr().out
    assert "unsteady (jones), hub-reactions against quasi-steady, hub-reactions" in text
    rows = [ln for ln in text.splitlines() if " -> " in ln and "deg) |" in ln]
    assert len(rows) == 9
    changes = authority_change(
        rotor_structure("ch47-model").with_aerodynamics(model="unsteady"),
        [0.0, 0.2, 0.4],
        [(0.4, 0.6), (0.6, 0.8), (0.8, 1.0)],
    )
    for row, c in zip(rows, changes, strict=True):
        assert f"({c.servoflap_ratio:5.3f}, {c.servoflap_phase_change_deg:+6.1f} deg)" in row


def test_authority_inflow_forcing(capsys):
    argv = ["authority", "--rotor", "h34", "--mu", "0.3", "--json"]
    out = _json(capsys, [*argv, "--inflow-forcing", "disk-moments"])
    st = rotor_structure("h34").with_aerodynamics(inflow_forcing="disk-moments")
    assert out["servoflap_per_deg"] == pytest.approx(
        thrust_authority(st, 0.3).servoflap_per_deg, rel=1e-12
    )
    assert "aero_change" not in out  # the comparison is for --aero unsteady


def test_bode(capsys):
    out = _json(
        capsys,
        ["bode", "--rotor", "ch47-model", "--input", "servoflap", "--aero", "unsteady", "--json"],
    )
    st = rotor_structure("ch47-model").with_aerodynamics(model="unsteady")
    ref = bode_data(st, input="servoflap")
    assert out["aerodynamics"] == {"model": "unsteady"}
    mag = np.asarray(out["cases"][0]["magnitude_per_deg"])
    np.testing.assert_allclose(mag, np.abs(ref.response[0]), rtol=1e-12)
    qs = bode_data(rotor_structure("ch47-model"), input="servoflap")
    assert np.abs(mag / np.abs(qs.response[0]) - 1).max() > 0.05


def _closed_loop_numbers(out) -> list[float]:
    """Every final vibration and peak deflection of a run, comparison or sweep (JSON)."""
    found = []

    def walk(x):
        if isinstance(x, dict):
            for k, v in x.items():
                if k in ("final_vibration_g", "peak_deflection_deg") or k.endswith("radius"):
                    found.append(v)
                else:
                    walk(v)
        elif isinstance(x, list):
            for v in x:
                walk(v)

    walk(out)
    return found


@pytest.mark.parametrize(
    "argv",
    [
        ["run", HOVER, "--revolutions", "6", "--json"],
        [
            "compare",
            "--revolutions",
            "10",
            "--controllers",
            "hhc",
            "--actuators",
            "servoflap",
            "--json",
        ],
        ["margins", "--actuators", "servoflap", "--json"],
    ],
    ids=["run", "compare", "margins"],
)
def test_closed_loop_commands(capsys, argv):
    """run, compare and margins with --aero unsteady differ from the quasi-steady run (the
    plant and the design model both change)."""
    qs = _closed_loop_numbers(_json(capsys, argv))
    us = _closed_loop_numbers(_json(capsys, [*argv, "--aero", "unsteady"]))
    assert qs and len(us) == len(qs)
    assert json.dumps(us) != json.dumps(qs)


def test_sweep(capsys, tmp_path):
    argv = ["sweep", "--param", "mu", "0.1", "--controller", "hhc", "--revolutions", "6"]
    argv += ["--workers", "1", "--json"]
    a, b = tmp_path / "qs.json", tmp_path / "us.json"
    assert main([*argv, str(a)]) == 0
    assert main([*argv, str(b), "--aero", "unsteady"]) == 0
    capsys.readouterr()
    qs, us = json.loads(a.read_text()), json.loads(b.read_text())
    assert json.dumps(_closed_loop_numbers(qs)) != json.dumps(_closed_loop_numbers(us))


def test_bad_value_names_the_allowed_ones(capsys):
    assert main(["authority", "--rotor", "h34", "--mu", "0", "--aero", "viscous"]) == 2
    err = capsys.readouterr().err
    assert "model" in err and "'quasi-steady', 'unsteady'" in err
    assert main(["run", HOVER, "--inflow-forcing", "hub", "--revolutions", "2"]) == 2
    err = capsys.readouterr().err
    assert "[aerodynamics] inflow_forcing" in err and "'disk-moments'" in err


def test_help_names_the_choices(capsys):
    for cmd in ("authority", "bode", "run", "compare", "sweep", "margins"):
        assert main([cmd, "--help"]) == 0
        text = " ".join(capsys.readouterr().out.split())
        assert "--aero quasi-steady|unsteady" in text, cmd
        assert "--inflow-forcing hub-reactions|disk-moments" in text, cmd


# -- scenarios -----------------------------------------------------------------------------------
def test_scenario_design_on_the_other_aerodynamic_model():
    """[aerodynamics] model = 'unsteady', design_model = 'quasi-steady': the plant simulated is
    the unsteady periodic rotor in forward flight (auto picks it as for the quasi-steady
    model), the controllers' T-matrix the quasi-steady model's."""
    base = default_study()
    us = base.with_values({"aerodynamics.model": "unsteady"})
    mixed = us.with_values({"aerodynamics.design_model": "quasi-steady"})
    assert us.simulated_model == "periodic" and base.simulated_model == "periodic"
    plant_us, _ = plant_of(mixed)
    assert plant_us.model.aerodynamics.unsteady
    assert plant_us.rotor.n_lag > 0  # the periodic rotor with its lag states
    T_mixed = design_of(mixed)[1].tmatrix()
    T_qs = design_of(base.with_values({"plant.model": "lti"}))[1].tmatrix()
    T_us = design_of(us)[1].tmatrix()
    np.testing.assert_allclose(T_mixed, T_qs, rtol=1e-12, atol=1e-15)
    assert np.linalg.norm(T_us - T_qs) > 1e-3 * np.linalg.norm(T_qs)


def test_scenario_file_round_trip(tmp_path):
    mixed = default_study().with_values(
        {"aerodynamics.model": "unsteady", "aerodynamics.design_model": "quasi-steady"}
    )
    path = mixed.save(tmp_path / "s.toml")
    assert "[aerodynamics]" in path.read_text()
    again = load_scenario(path)
    assert again.aerodynamics == mixed.aerodynamics and again.design_aero == "quasi-steady"
    assert "[aerodynamics]" not in default_study().to_toml(complete=False)


def test_scenario_errors():
    base = default_study()
    with pytest.raises(ScenarioError, match=r"\[aerodynamics\] model.*'unsteady'"):
        base.with_values({"aerodynamics.model": "viscous"})
    with pytest.raises(ScenarioError, match=r"\[aerodynamics\] design_model"):
        base.with_values({"aerodynamics.design_model": "lti"})
    with pytest.raises(ScenarioError, match=r"unknown key 'colour'.*aerodynamics"):
        base.with_values({"aerodynamics.colour": 1})
    # the periodic plant takes the unsteady model; a quasi-static inflow cannot close it
    periodic = base.with_values(
        {
            "aerodynamics.model": "unsteady",
            "plant.model": "periodic",
            "rotor.inflow": "quasi-static",
        }
    )
    with pytest.raises(ScenarioError, match="inflow 'dynamic' or 'off'"):
        plant_of(periodic)
