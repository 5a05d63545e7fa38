"""Hostile input files (issue 11): only regular, readable UTF-8 files are read; rotor data of the
wrong kind, non-finite or too extreme to compute with is refused; a physically implausible rotor
is refused naming the bound unless ``allow_implausible = true``.

Every case ends in a :class:`~hhc.errors.RotorInputError` / :class:`~hhc.errors.ScenarioError`
whose message names the file and the field, never in another exception.
"""

from __future__ import annotations

import copy
import os
import re
import tomllib
from importlib import resources

import pytest

from hhc.errors import RotorInputError, ScenarioError
from hhc.models import load_rotor, rotor_from_dict
from hhc.models.properties import PLAUSIBILITY
from hhc.studies.scenario import load_scenario

CH47_TEXT = resources.files("hhc.models").joinpath("data", "ch47-model.toml").read_text()
CH47 = tomllib.loads(CH47_TEXT)
SCENARIO_TEXT = """
[rotor]
name = "ch47-model"
[simulation]
revolutions = 2
"""


def ch47(**rotor_changes) -> dict:
    data = copy.deepcopy(CH47)
    data["rotor"].update(rotor_changes)
    return data


# -- files ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "content, pattern",
    [
        (b"\xff\xfe\x00\x81binary", r"is not UTF-8 text \(byte 0"),
        (CH47_TEXT.replace("CH-47", "CH-47 \xe9").encode("latin-1"), "is not UTF-8 text"),
    ],
    ids=["binary", "latin-1"],
)
def test_non_utf8_files_are_a_clean_error(tmp_path, content, pattern):
    rotor, scenario = tmp_path / "r.toml", tmp_path / "s.toml"
    rotor.write_bytes(content)
    scenario.write_bytes(content)
    with pytest.raises(RotorInputError, match=f"r.toml: {pattern}"):
        load_rotor(rotor)
    with pytest.raises(ScenarioError, match=f"s.toml: {pattern}"):
        load_scenario(scenario)


def test_utf8_bom_is_tolerated(tmp_path):
    """Editors on Windows save UTF-8 with a byte-order mark; TOML itself does not allow one."""
    rotor, scenario = tmp_path / "r.toml", tmp_path / "s.toml"
    rotor.write_bytes(b"\xef\xbb\xbf" + CH47_TEXT.encode())
    scenario.write_bytes(b"\xef\xbb\xbf" + SCENARIO_TEXT.encode())
    assert load_rotor(rotor).summary() == load_rotor("ch47-model").summary()
    assert load_scenario(scenario).revolutions == 2


def test_fifo_is_refused_without_reading(tmp_path):
    """A FIFO would block the reader forever (nobody writes to it): refused from its stat."""
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    with pytest.raises(ScenarioError, match=r"fifo.toml: is a FIFO, not a regular file"):
        load_scenario(fifo)
    with pytest.raises(RotorInputError, match=r"is a FIFO, not a regular file"):
        load_rotor(fifo)


def test_device_and_directory_are_refused(tmp_path):
    with pytest.raises(ScenarioError, match=r"/dev/zero: is a device or special file"):
        load_scenario("/dev/zero")
    with pytest.raises(RotorInputError, match=r"is a directory, not a rotor file"):
        load_rotor(tmp_path)
    scenario = tmp_path / "s.toml"
    scenario.write_text(SCENARIO_TEXT.replace('"ch47-model"', '"sub"'))
    (tmp_path / "sub").mkdir()
    with pytest.raises(ScenarioError, match=r"\[rotor\] name: rotor 'sub': .* is not a regular"):
        load_scenario(scenario)


def test_oversized_file_is_refused(tmp_path, monkeypatch):
    from hhc import _files

    monkeypatch.setattr(_files, "MAX_INPUT_BYTES", 1000)
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * 2000 + "\n")
    with pytest.raises(ScenarioError, match=r"too large for a scenario file \(at most"):
        load_scenario(big)


def test_deeply_nested_toml_is_a_clean_error(tmp_path):
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 50_000 + "]" * 50_000 + "\n")
    with pytest.raises(ScenarioError, match="nested too deep"):
        load_scenario(deep)


# -- kinds -----------------------------------------------------------------------------------
def _set(path, value):
    def mutate(d):
        node = d
        for p in path[:-1]:
            node = node[p]
        node[path[-1]] = value

    return mutate


@pytest.mark.parametrize(
    "mutate, pattern",
    [
        (_set(("rotor",), 5), r"\[rotor\] must be a table \(section\), got 5"),
        (_set(("tables",), 5), r"\[tables\] must be a table \(section\), got 5"),
        (_set(("servoflap",), [1, 2]), r"\[\[servoflap\]\] #1 must be a table \(section\), got 1"),
        (_set(("servoflap",), {"inner": 0.6}), r"servoflap = .* must be an array of tables"),
        (
            _set(("units",), ["ft-slug-s"]),
            r"\[top level\] units: units = \['ft-slug-s'\] is not allowed;.*'ft-slug-s', 'm-kg-s'",
        ),
        (
            _set(("description",), 3),
            r"\[top level\] description: description = 3 is not allowed; allowed: a string",
        ),
        (_set(("rotor", "name"), 5), r"\[rotor\] name: name = 5 is not allowed; allowed: a string"),
        (_set(("rotor", "radius"), True), r"\[rotor\] radius: true is not a number; allowed: > 0"),
        (
            _set(("rotor", "chord"), True),
            r"\[rotor\] chord: true is not a number; allowed: \(0, 0\.5\]",
        ),
        (
            _set(("rotor", "delta3_deg"), True),
            r"\[rotor\] delta3_deg: true is not a number; allowed: \[-60, 60\]",
        ),
        (
            _set(("rotor", "pitch_link_stiffness"), True),
            r"\[rotor\] pitch_link_stiffness: pitch_link_stiffness = true.*\(thesis Sec\. 2\.3\)",
        ),
        (_set(("rotor", "allow_implausible"), 1), r"allow_implausible = 1 must be true or false"),
        (
            _set(("tables", "EI"), [[0.042, True], [1.0, 300.0]]),
            r"\[tables\] EI: rows must be \[r/R, value\] number pairs .*true\], \[1\.0, 300\.0\]\]",
        ),
        (_set(("tables", "EI"), [[0.042, 10**400], [1.0, 300.0]]), r"too large for a float"),
        (
            _set(("servoflap", 0, "lift"), True),
            r"\[\[servoflap\]\] #1 lift: true is not a number; allowed: any finite number",
        ),
        (_set(("rotor", "radius"), 1e300), r"too extreme to compute with"),
    ],
    ids=[
        "rotor-5",
        "tables-5",
        "servoflap-list-of-numbers",
        "servoflap-table",
        "units-list",
        "description-number",
        "name-number",
        "radius-bool",
        "chord-bool",
        "delta3-bool",
        "stiffness-bool",
        "allow-not-bool",
        "table-bool",
        "table-huge-int",
        "flap-lift-bool",
        "radius-overflow",
    ],
)
def test_wrong_kinds_and_extremes_are_clean_errors(mutate, pattern):
    """The wrong kind of TOML value (a number where a table is expected, a boolean where a number
    is) and magnitudes that overflow are refused with the key named; ``allow_implausible`` does
    not lift these."""
    for allow in (False, True):
        data = copy.deepcopy(CH47)
        data["rotor"]["allow_implausible"] = allow
        mutate(data)
        with pytest.raises(RotorInputError, match="^f.toml: .*" + pattern):
            rotor_from_dict(data, "f.toml")


# -- plausibility ----------------------------------------------------------------------------
def _scale_table(name, factor):
    def mutate(d):
        d["tables"][name] = [[r, v * factor] for r, v in d["tables"][name]]

    return mutate


@pytest.mark.parametrize(
    "mutate, bound",
    [
        (_set(("rotor", "blades"), 100), "blade count N = 100 outside [2, 8]"),
        (_set(("rotor", "blades"), 9), "blade count N = 9 outside [2, 8]"),
        # 8 blades of c/R 0.12: sigma = 0.306
        (lambda d: d["rotor"].update(blades=8, chord=0.12), "solidity sigma .* = 0.3056"),
        (_set(("rotor", "chord"), 0.3), "chord c/R = 0.3 outside"),
        # the model CH-47's chord is 0.0889 x 5.052 ft = 0.449 ft; 100 ft of cg offset
        (_set(("tables", "cg_offset"), [[0.042, 100.0], [1.0, 100.0]]), "cg offset .* = 222.7"),
        (
            # a blade 1e6 times heavier (and stiffer, so only the Lock number changes)
            lambda d: [_scale_table(t, 1e6)(d) for t in ("mass", "torsional_inertia", "EI", "GJ")],
            "Lock number .* = 1.01e-05 outside",
        ),
        (_scale_table("torsional_inertia", 100.0), "section radius of gyration .* = 1.918 outside"),
        (_set(("rotor", "rotor_speed_rpm"), 13000.0), "tip speed .* = 2096 outside"),
        (_set(("rotor", "air_density"), 0.02), "density .* = 10.31 outside"),
        (_set(("rotor", "lift_slope"), 50.0), "lift slope .* = 50 outside"),
        (_scale_table("EI", 1e9), "flap stiffness .* outside [1e-05, 1e+06]"),
        (_scale_table("GJ", 1e-5), "torsional stiffness .* outside"),
        (_set(("servoflap", 0, "moment"), 0.3), "servoflap moment .* = 0.3 outside"),
    ],
    ids=[
        "blades-100",
        "blades-9",
        "solidity",
        "chord",
        "cg-100ft",
        "mass-1e6",
        "inertia",
        "tip-speed",
        "density",
        "lift-slope",
        "EI",
        "GJ",
        "flap-moment",
    ],
)
def test_implausible_rotor_refused_unless_allowed(mutate, bound):
    """Each bound from one change to the model CH-47 (its values: solidity 0.085, Lock number
    10.1, cg within 0.05 c, radius of gyration 0.19 c, tip speed 210 m/s); the message names the
    bound and the way past it, and ``allow_implausible = true`` accepts the same rotor."""
    data = copy.deepcopy(CH47)
    mutate(data)
    pattern = ".*".join(re.escape(part) for part in bound.split(".*"))
    with pytest.raises(RotorInputError, match="physically implausible rotor: " + pattern) as info:
        rotor_from_dict(data, "f.toml")
    assert "allow_implausible = true" in str(info.value)
    data["rotor"]["allow_implausible"] = True
    props = rotor_from_dict(data, "f.toml")
    assert props.allow_implausible and props.implausibilities()


def test_builtin_rotors_are_plausible():
    for name in ("ch47-model", "h34"):
        assert load_rotor(name).implausibilities() == []


def test_every_bound_documents_its_source():
    for key, (lo, hi, what, why) in PLAUSIBILITY.items():
        assert lo < hi and what and len(why) > 10, key


def test_flap_outboard_of_tip_loss_has_no_authority():
    """Loads outboard of B are dropped by the model: a flap there would do nothing (and a
    comparison on it failed with an obscure Hessian message); refused even when implausible
    rotors are allowed.  A flap mostly outboard of B is implausible."""
    data = copy.deepcopy(CH47)  # B = 0.9786
    data["servoflap"][0].update(inner=0.985, outer=1.0)
    for allow in (False, True):
        data["rotor"]["allow_implausible"] = allow
        with pytest.raises(RotorInputError, match=r"outboard of the tip-loss station B = 0.97"):
            rotor_from_dict(data, "f.toml")
    data["servoflap"][0].update(inner=0.96, outer=1.0)  # 47 % inboard of B
    data["rotor"]["allow_implausible"] = False
    with pytest.raises(RotorInputError, match=r"only 46% of it lies inboard of the tip-loss"):
        rotor_from_dict(data, "f.toml")
    data["servoflap"][0]["lift"] = 0.0
    data["servoflap"][0].update(inner=0.6, outer=0.8)
    with pytest.raises(RotorInputError, match=r"lift = 0 gives the flap no authority"):
        rotor_from_dict(data, "f.toml")


def test_flap_span_from_the_command_line_is_checked_against_b():
    props = load_rotor("ch47-model")
    with pytest.raises(RotorInputError, match="no authority"):
        props.with_servoflaps([(0.985, 1.0)])
