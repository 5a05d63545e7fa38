"""Issue 21, the surfaces tested before (rotor files and scenarios): a rotor radius of 1e-300
(the blade inertia underflows to 0 and the Lock number divided by it), a disturbance step
scale or noise of 1e300 (``LinAlgError`` in the identified HHC, misleading "the closed loop
diverges" in the others), ``flight.ct_sigma`` allowed up to 0.3 in scenarios but 0.2 in rotor
files, and ``hhc init scenario x --example open_loop`` printing the top-level usage."""

from __future__ import annotations

from pathlib import Path

import pytest

from hhc.cli import main
from hhc.errors import RotorInputError, ScenarioError
from hhc.models.inflow import FlightCondition
from hhc.studies.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
HOVER = (ROOT / "examples" / "hover_servoflap_hhc.toml").read_text()


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert "Traceback" not in err
    return code, lines[-1] if lines else ""


def test_a_radius_of_1e300_is_refused_naming_the_inertia(capsys, tmp_path):
    assert run(capsys, "init", "rotor", tmp_path / "r.toml")[0] == 0
    text = (tmp_path / "r.toml").read_text()
    line = next(x for x in text.splitlines() if x.startswith("radius = "))
    (tmp_path / "r.toml").write_text(text.replace(line, "radius = 1e-300"))
    code, err = run(capsys, "modes", "--rotor", tmp_path / "r.toml")
    assert code == 2
    assert "the blade inertia I_b (mass table x radius^3) is 0: the values are too extreme" in err
    from hhc.models.properties import load_rotor

    with pytest.raises(RotorInputError, match="blade inertia I_b"):
        load_rotor(str(tmp_path / "r.toml"))


CONTROLLERS = ["hhc", "hhc-clipped", "hhc-rls", "hhc-kalman", "allocation", "lqg"]


def _scenario(tmp_path, controller, extra):
    head, tail = HOVER.split("[controller]")
    body = f'[controller]\nname = "{controller}"\n[simulation]\nrevolutions = 6\n'
    path = tmp_path / "s.toml"
    phase = "phase_deg = [0.0, 60.0, -30.0]"
    path.write_text(head.replace(phase, f"{phase}\n{extra}") + body)
    return path


STEP = r"step_scale = 1e\+300 is outside the allowed range \[0, 100\]"
NOISE = r"std_g = 1e\+300 is outside the allowed range \[0, 10\]"


@pytest.mark.parametrize(
    "extra, message",
    [
        ("step_rev = 2\nstep_scale = 1e300", STEP),
        ("[noise]\nstd_g = 1e300", NOISE),
        ("[noise]\nstd_g = [0.0, 1e300, 0.0]", r"std_g .*1e\+300.* outside the allowed range"),
    ],
    ids=["step-scale", "noise", "noise-one"],
)
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_disturbances_of_1e300_are_refused_before_the_run(
    capsys, tmp_path, controller, extra, message
):
    import re

    path = _scenario(tmp_path, controller, extra)
    code, err = run(capsys, "run", path)
    assert code == 2 and re.search(message, err), err
    with pytest.raises(ScenarioError, match=message):
        load_scenario(path)


def test_the_largest_allowed_disturbance_runs_the_identified_hhc(capsys, tmp_path):
    """10 g hub loads, a step to 100 x and 10 g of noise: finite, so identification and the
    run stay in floating point (the bounds keep the numbers finite, not small)."""
    path = _scenario(tmp_path, "hhc-rls", "step_rev = 2\nstep_scale = 100\n[noise]\nstd_g = 10")
    path.write_text(path.read_text().replace("[0.04, 0.03, 0.03]", "[10.0, 10.0, 10.0]"))
    code, err = run(capsys, "run", path)
    assert code == 0, err


def test_ct_sigma_bounds_agree_between_scenarios_and_rotor_files(capsys, tmp_path):
    from hhc.models.properties import PLAUSIBILITY

    hi = PLAUSIBILITY["ct_sigma"][1]
    assert hi == 0.2
    assert FlightCondition(ct_sigma=hi).ct_sigma == hi
    with pytest.raises(
        RotorInputError, match=r"ct_sigma = 0\.25 is outside the allowed range \(0, 0\.2\]"
    ):
        FlightCondition(ct_sigma=0.25)
    path = tmp_path / "s.toml"
    path.write_text(HOVER.replace("mu = 0.0 ", "ct_sigma = 0.25\nmu = 0.0 "))
    code, err = run(capsys, "run", path)
    assert code == 2 and "[flight] ct_sigma: ct_sigma = 0.25 is outside" in err


def test_init_with_an_unknown_option_prints_the_init_usage(capsys, tmp_path):
    code = main(["init", "scenario", str(tmp_path / "x.toml"), "--example", "open_loop"])
    _, err = capsys.readouterr()
    assert code == 2
    lines = err.strip().splitlines()
    assert lines[0].startswith("usage: hhc init ")  # not the top-level 'usage: hhc [-h] ...'
    assert lines[-1] == "hhc: error: unrecognized arguments: --example open_loop"
    assert not (tmp_path / "x.toml").exists()
