"""Packaging as a user meets it: the version in one place, ``hhc --version`` and ``python -m hhc``,
the typed marker, and ``hhc init``, whose templates are generated from the built-in files and
the option schema so that they cannot drift from what the toolbox reads."""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys
import tomllib
from importlib import resources
from pathlib import Path

import pytest

import hhc
from hhc.cli import main
from hhc.controllers.registry import CONTROLLERS
from hhc.models import BUILTIN_ROTORS, load_rotor
from hhc.models.calibration_config import load_calibration
from hhc.studies import schema
from hhc.studies.scenario import default_study, load_scenario
from hhc.studies.templates import example_names, scenario_template

ROOT = Path(__file__).resolve().parents[1]


def test_version_is_the_distributions():
    assert hhc.__version__ == importlib.metadata.version("hhc")


def test_version_flag_and_python_dash_m(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"hhc {hhc.__version__}"
    proc = subprocess.run(
        [sys.executable, "-m", "hhc", "--version"], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"hhc {hhc.__version__}"


def test_typed_marker_is_package_data():
    assert resources.files("hhc").joinpath("py.typed").is_file()


def test_scenario_template_reads_back_to_the_default_study(tmp_path):
    """The template is a scenario file: it reads back to the default study (title and
    description aside) and names every key of the schema and of its controller."""
    path = tmp_path / "s.toml"
    assert main(["init", "scenario", str(path)]) == 0
    sc = load_scenario(path)
    expect = default_study().to_dict(complete=True)
    got = sc.to_dict(complete=True)
    for d in (expect, got):
        d.pop("title", None), d.pop("description", None)
    assert got == expect
    text = path.read_text()
    keys = [o.key for o in schema.TOP_OPTIONS]
    for opts, subs, _, _ in schema.SECTIONS.values():
        keys += [o.key for o in opts] + [o.key for so in subs.values() for o in so]
    keys += [o.key for o in CONTROLLERS[sc.controller.name].options]
    for key in keys:
        assert f"# {key}: " in text, key
    assert all(len(line) <= 100 for line in text.splitlines())


def test_commented_out_tables_become_valid_when_uncommented():
    """The airload and noise tables are written commented out; uncommented they are valid."""
    lines = []
    for line in scenario_template().splitlines():
        if line.startswith("# [disturbance.airload]") or line.startswith("# [noise]"):
            line = line[2:]
        elif line.startswith(("# amplitude_deg =", "# std_g =")):
            line = line[2:]
        lines.append(line)
    data = tomllib.loads("\n".join(lines))
    assert "airload" in data["disturbance"] and "noise" in data
    from hhc.studies.scenario import scenario_from_dict

    sc = scenario_from_dict(data, "uncommented")
    assert sc.airload is not None and sc.noise is not None


@pytest.mark.parametrize("rotor", sorted(BUILTIN_ROTORS), ids=str)
def test_rotor_template_is_the_builtin_rotor(tmp_path, rotor):
    path = tmp_path / "r.toml"
    assert main(["init", "rotor", str(path), "--from", rotor]) == 0
    assert load_rotor(path).summary() == load_rotor(rotor).summary()


def test_calibration_template_is_the_builtin_config(tmp_path):
    path = tmp_path / "c.toml"
    assert main(["init", "calibration", str(path)]) == 0
    shipped = load_calibration(ROOT / "models" / "data" / "ch47-model.calibration.toml")
    assert load_calibration(path).name == shipped.name


def test_example_scenarios_are_shipped(tmp_path, capsys):
    """``--list`` names the repository's examples and ``--from`` writes each one unchanged."""
    names = sorted(p.stem for p in (ROOT / "examples").glob("*.toml"))
    assert example_names() == names
    assert main(["init", "scenario", "--list"]) == 0
    assert capsys.readouterr().out.split() == names
    for name in names:
        path = tmp_path / f"{name}.toml"
        assert main(["init", "scenario", str(path), "--from", name]) == 0
        assert path.read_text() == (ROOT / "examples" / f"{name}.toml").read_text()
    # an example of a user controller comes with its module, and runs where it was written
    written = tmp_path / "user_controller.py"
    assert written.read_text() == (ROOT / "examples" / "user_controller.py").read_text()
    assert load_scenario(tmp_path / "user_controller.toml").controller.name.endswith(
        ":LeakyHarmonicIntegrator"
    )


def test_init_refuses_to_overwrite_and_unknown_names(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text("keep")
    assert main(["init", "scenario", str(path)]) == 2
    assert "exists; give --force" in capsys.readouterr().err
    assert path.read_text() == "keep"
    assert main(["init", "scenario", str(path), "--force"]) == 0
    capsys.readouterr()
    assert main(["init", "rotor", str(tmp_path / "r.toml"), "--from", "uh60"]) == 2
    assert "rotor 'uh60' is not built in; choose from h34, ch47-model" in capsys.readouterr().err
    assert main(["init", "scenario", str(tmp_path / "x.toml"), "--from", "nope"]) == 2
    assert "no example scenario 'nope'" in capsys.readouterr().err
