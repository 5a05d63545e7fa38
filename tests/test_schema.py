"""The scenario schema is the one configuration surface: it validates files, generates the
format reference, sets the CLI defaults, and scenarios round-trip through TOML exactly."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from hhc import defaults
from hhc.cli import build_parser
from hhc.controllers.registry import CONTROLLERS
from hhc.errors import ScenarioError
from hhc.models import calibration_config as cc
from hhc.models import properties
from hhc.models.calibration_config import calibration_format_markdown
from hhc.models.properties import rotor_format_markdown
from hhc.studies import schema
from hhc.studies.scenario import default_study, load_scenario, scenario_from_dict

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.toml"))


def test_reference_is_current():
    """docs/scenario-format.md is generated from the schema (``make schema-doc``)."""
    text = (ROOT / "docs" / "scenario-format.md").read_text()
    assert text == schema.reference_markdown(), "run `make schema-doc`"


@pytest.mark.parametrize(
    "name, generate",
    [
        ("rotor-format.md", rotor_format_markdown),
        ("calibration-format.md", calibration_format_markdown),
    ],
    ids=["rotor", "calibration"],
)
def test_file_format_references_are_current(name, generate):
    """docs/rotor-format.md and docs/calibration-format.md are generated from the declarations
    in hhc.models.properties and hhc.models.calibration_config (``make schema-doc``)."""
    assert (ROOT / "docs" / name).read_text() == generate(), "run `make schema-doc`"


def test_file_format_references_list_every_key():
    rotor = rotor_format_markdown()
    for opt in (*properties.TOP_OPTIONS, *properties.ROTOR_OPTIONS, *properties.TABLE_OPTIONS,
                *properties.SERVOFLAP_OPTIONS):  # fmt: skip
        assert f"`{opt.key}`" in rotor
    for _, _, what, _ in properties.PLAUSIBILITY.values():
        assert what in rotor
    cal = calibration_format_markdown()
    kinds = [*cc.PARAMETER_KINDS.values(), *cc.TARGET_KINDS.values()]
    for opt in (
        *cc.CALIBRATION_OPTIONS, *cc.PARAMETER_OPTIONS, *cc.TARGET_OPTIONS, *cc.HOLD_OPTIONS,
        *cc.PREDICTION_OPTIONS, *(o for spec in kinds for o in spec["options"]),
    ):  # fmt: skip
        assert f"`{opt.key}`" in cal
    for kind in (*cc.PARAMETER_KINDS, *cc.TARGET_KINDS):
        assert f"### kind = `{kind}`" in cal


def test_reference_lists_every_key():
    text = schema.reference_markdown()
    for opts, subs, _, _ in schema.SECTIONS.values():
        for opt in [*opts, *(o for sub in subs.values() for o in sub)]:
            assert f"`{opt.key}`" in text
    for entry in CONTROLLERS.values():
        assert f"### `{entry.name}`" in text
        for opt in entry.options:
            assert f"`{opt.key}`" in text


def test_schema_defaults_are_the_toolbox_defaults():
    sc = scenario_from_dict({"rotor": {"name": "ch47-model"}, "simulation": {"revolutions": 1}})
    assert sc.steps_per_rev == defaults.STEPS_PER_REV
    assert sc.servoflap.limit_deg == defaults.SERVOFLAP_LIMIT_DEG
    assert sc.swashplate.limit_deg == defaults.SWASHPLATE_LIMIT_DEG
    assert sc.servoflap.bandwidth_per_rev == defaults.SERVOFLAP_BANDWIDTH_PER_REV
    study = default_study()
    assert study.flight.mu == defaults.STUDY_MU
    assert study.revolutions == defaults.STUDY_REVOLUTIONS
    assert study.hub.amplitude == defaults.HUB_DISTURBANCE_G


def test_cli_defaults_come_from_the_defaults():
    """The CLI sets no default of its own for scenario keys: unset options leave the base
    scenario's values, and the help quotes hhc.defaults."""
    parser = build_parser()
    args = parser.parse_args(["compare"])
    for attr in ("mu", "revolutions", "servoflap_limit", "root_pitch_limit", "alpha", "rotor"):
        assert getattr(args, attr) is None
    sub = next(a for a in parser._actions if a.dest == "command")
    helps = {a.dest: a.help for a in sub.choices["compare"]._actions}
    assert f"default {defaults.STUDY_MU}" in helps["mu"]
    assert f"default {defaults.SERVOFLAP_LIMIT_DEG:g}" in helps["servoflap_limit"]


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_examples_round_trip_through_toml(path, tmp_path):
    sc = load_scenario(path)
    for complete in (True, False):
        out = tmp_path / f"{path.stem}-{complete}.toml"
        out.write_text(sc.to_toml(complete=complete))
        back = load_scenario(out)
        for field in (
            "rotor",
            "revolutions",
            "title",
            "flaps",
            "inflow",
            "flight",
            "actuators",
            "swashplate",
            "servoflap",
            "hub",
            "airload",
            "noise",
            "controller",
            "steps_per_rev",
            "seed",
        ):
            assert getattr(back, field) == getattr(sc, field), (field, complete)
        tomllib.loads(out.read_text())


def test_with_values_validates_and_drops_foreign_options():
    sc = default_study().with_values({"controller.name": "hhc", "controller.alpha": 0.5})
    assert sc.controller.option("alpha") == 0.5
    lqg = sc.with_values({"controller.name": "lqg"})
    assert lqg.controller.name == "lqg" and "alpha" not in lqg.controller.as_dict
    alloc = sc.with_values({"controller.name": "allocation"})
    assert alloc.controller.option("alpha") == 0.5  # declared by both: kept
    with pytest.raises(ScenarioError, match=r"\[flight\] mu: mu = 2 is outside"):
        sc.with_values({"flight.mu": 2})
    with pytest.raises(ScenarioError, match=r"unknown key 'alpah' in \[controller\]"):
        sc.with_values({"controller.alpah": 1})
    assert sc.with_values({"flight.mu": None}).flight.mu == 0.0  # removed: the default
