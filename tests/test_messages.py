"""Messages a new user meets first: close-match suggestions for misspelled keys, rotors,
controllers and commands; a wrong type is a ``TypeError``; a missing file is a
``FileNotFoundError``; each is also the toolbox's own error (issue 21, item 6)."""

from __future__ import annotations

import pickle

import pytest

import hhc
from hhc.cli import main
from hhc.errors import (
    HHCError,
    InputError,
    InputTypeError,
    MissingFileError,
    RotorInputError,
    ScenarioError,
)
from hhc.models import FlightCondition, load_rotor
from hhc.models.calibration_config import load_calibration
from hhc.studies.load import load_result
from hhc.studies.scenario import default_study, load_scenario


def test_misspelled_scenario_key_suggests_the_key():
    match = r"unknown key 'alfa' in \[controller\] \(did you mean 'alpha'\?\)"
    with pytest.raises(ScenarioError, match=match):
        default_study().with_values({"controller.alfa": 0.3})


def test_misspelled_file_key_suggests_the_key(tmp_path):
    path = tmp_path / "s.toml"
    text = default_study().to_toml().replace("\nmu = ", "\nmuu = ", 1)
    assert "\nmuu = " in text
    path.write_text(text)
    match = r"unknown key 'muu' in \[flight\] \(did you mean 'mu'\?\)"
    with pytest.raises(ScenarioError, match=match):
        load_scenario(path)


def test_misspelled_rotor_suggests_the_builtin():
    match = r"unknown rotor 'ch47-modle' \(did you mean 'ch47-model'( or 'ch47-model-complete')?\?"
    with pytest.raises(RotorInputError, match=match):
        load_rotor("ch47-modle")


def test_misspelled_controller_suggests_the_registered_one():
    with pytest.raises(ScenarioError, match=r"unknown controller 'lqr' \(did you mean 'lqg'\?\)"):
        default_study().with_values({"controller.name": "lqr"})


def test_no_suggestion_when_nothing_is_close():
    with pytest.raises(ScenarioError) as info:
        default_study().with_values({"controller.name": "zzzz"})
    assert "did you mean" not in str(info.value)


@pytest.mark.parametrize(
    ("argv", "usage", "match"),
    [
        (["rn", "x.toml"], "usage: hhc [", "invalid choice: 'rn'"),
        (["init", "scenaro", "x.toml"], "usage: hhc init", "(did you mean 'scenario'?)"),
        (["init", "scenario", "x.toml", "--example", "open_loop"], "usage: hhc init",
         "unrecognized arguments: --example open_loop"),
        (["init", "scenario", "x.toml", "--form", "open_loop"], "usage: hhc init",
         "unrecognized arguments: --form open_loop (did you mean '--from' or '--force'?)"),
    ],
    ids=["command", "choice", "unknown-option", "close-option"],
)  # fmt: skip
def test_command_line_mistakes_name_the_command_and_the_close_match(capsys, argv, usage, match):
    """A misspelled command or choice gets "did you mean"; an unknown option is reported in
    the usage of the command it was given to, not the top-level usage."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(usage) and match in err
    if argv[0] == "rn":
        assert "(did you mean 'run'?)" in err


def test_wrong_type_is_a_type_error():
    """``FlightCondition(mu="0.2")`` is a type error (also the rotor input error it was);
    an out-of-range number stays a plain value error."""
    with pytest.raises(TypeError, match=r"mu: '0.2' is not a number"):
        FlightCondition(mu="0.2")
    with pytest.raises(RotorInputError, match=r"mu: '0.2' is not a number"):
        FlightCondition(mu="0.2")
    with pytest.raises(RotorInputError) as info:
        FlightCondition(mu=2.0)
    assert not isinstance(info.value, TypeError)
    with pytest.raises(InputTypeError, match="revolutions"):
        default_study().with_values({"simulation.revolutions": "2"})


def test_missing_files_are_file_not_found_errors(tmp_path):
    missing = tmp_path / "nope"
    cases = [
        (lambda: load_scenario(missing.with_suffix(".toml")), ScenarioError, "no such scenario"),
        (lambda: load_rotor(str(missing.with_suffix(".toml"))), RotorInputError, "no such file"),
        (lambda: load_calibration(missing.with_suffix(".toml")), RotorInputError, "no such file"),
        (lambda: load_result(missing.with_suffix(".npz")), InputError, "no such file"),
    ]
    for call, family, match in cases:
        with pytest.raises(FileNotFoundError, match=match) as info:
            call()
        assert isinstance(info.value, family) and isinstance(info.value, MissingFileError)
        assert isinstance(info.value, HHCError) and isinstance(info.value, ValueError)
        back = pickle.loads(pickle.dumps(info.value))  # crosses process and dask boundaries
        assert type(back) is type(info.value) and str(back) == str(info.value)


def test_the_new_classes_are_exported():
    for name in ("InputTypeError", "MissingFileError", "RotorInputTypeError", "ScenarioTypeError"):
        assert getattr(hhc, name) is getattr(hhc.errors, name) and name in hhc.__all__
