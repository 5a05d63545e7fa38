"""``hhc authority``: what the 0.1 g inputs cost the actuators (issue 19).

Beside the degrees for 0.1 g, the authority gives per blade the servoflap hinge moment and
power, the centrifugal acceleration at the flap and the pitch-link moment and power.  The loads
are those of :func:`hhc.models.actuator_loads.actuator_authority` (tested against the power
balance and the force summation in tests/test_actuator_loads.py) with the rotor file's flap
values; here: that the authority passes them through unchanged, that the file's flap mass and
hinge-moment keys reach them, that forward flight says why they are absent (null + a note), and
the centrifugal load against its closed form Omega^2 r / g0.
"""

from __future__ import annotations

import copy
import json
import math
import tomllib
from importlib import resources

import pytest

from hhc.analysis.thrust import ACTUATOR_KEYS, authority_table, thrust_authority
from hhc.cli import main
from hhc.models import FlightCondition, build_model, rotor_from_dict, rotor_structure
from hhc.models.actuator_loads import FlapMass, actuator_authority
from hhc.models.flap_aero import flap_section_aero

#: rotor speed [rpm], radius [ft] of the built-in files (models/data/*.toml), standard gravity
ROTORS = {"ch47-model": (1300.0, 5.052), "h34": (222.0, 28.0)}
FT, G0 = 0.3048, 9.80665


@pytest.fixture(scope="module")
def structures():
    return {name: rotor_structure(name) for name in ROTORS}


@pytest.mark.parametrize("name", list(ROTORS))
def test_hover_loads_are_actuator_authority(structures, name):
    """In hover at N/rev the authority reports actuator_authority's values for the file's
    flap (the built-in files state no mass or hinge moment: the defaults), to round-off."""
    st = structures[name]
    res = thrust_authority(st, 0.0)
    ref = actuator_authority(build_model(st, FlightCondition(mu=0.0)))
    assert res.actuator_note == ""
    d = res.as_dict()
    for key in ACTUATOR_KEYS:
        assert d[key] == pytest.approx(ref[key], rel=1e-12), key
    assert d["servoflap_centrifugal_g"] == pytest.approx(ref["servoflap_centrifugal_g"], rel=1e-12)
    assert d["servoflap_hinge_moment_for_0p1g_Nm"] > 0 and d["root_pitch_moment_for_0p1g_Nm"] > 0
    # mean absolute power bounds the mean power, and the peak bounds the mean absolute one
    for tag in ("servoflap", "root_pitch"):
        assert abs(d[f"{tag}_mean_power_for_0p1g_W"]) <= d[f"{tag}_power_for_0p1g_W"] * (1 + 1e-12)
    assert d["servoflap_power_for_0p1g_W"] <= d["servoflap_peak_power_for_0p1g_W"]


@pytest.mark.parametrize("name", list(ROTORS))
def test_centrifugal_load_closed_form(structures, name):
    """Omega^2 r at the flap's mid-span in g, in hover and forward flight alike."""
    rpm, radius_ft = ROTORS[name]
    om = rpm * 2 * math.pi / 60
    for mu in (0.0, 0.3):
        res = thrust_authority(structures[name], mu, flap_span=(0.6, 0.8))
        assert res.centrifugal_g == pytest.approx(om**2 * 0.7 * radius_ft * FT / G0, rel=1e-12)


def test_forward_flight_gives_null_and_a_note(structures):
    res = thrust_authority(structures["ch47-model"], 0.2)
    d = res.as_dict()
    assert all(d[k] is None for k in ACTUATOR_KEYS)
    assert "hover" in d["actuator_note"] and "mu = 0.2" in d["actuator_note"]
    text = authority_table([res])
    assert "n/a: actuator loads need a hover model" in text
    json.dumps(d, allow_nan=False)  # strict JSON: no NaN stands in for a missing load


def test_fractional_harmonic_gives_null_and_a_note(structures):
    d = thrust_authority(structures["ch47-model"], 0.0, harmonic=2.5).as_dict()
    assert all(d[k] is None for k in ACTUATOR_KEYS)
    assert "whole harmonic" in d["actuator_note"]


def _ch47_data() -> dict:
    text = resources.files("hhc.models").joinpath("data", "ch47-model.toml").read_text()
    return tomllib.loads(text)


def test_file_flap_mass_and_hinge_moment_reach_the_loads():
    """A massless flap (mass keys 0) with an explicit hinge moment: the authority's hinge
    moment is actuator_authority's with FlapMass(0, 0, 0) and the overridden aerodynamics;
    and it differs from the default flap's (the keys are not ignored)."""
    data = copy.deepcopy(_ch47_data())
    data["servoflap"][0].update(
        mass_per_span=0.0, static_moment=0.0, inertia=0.0, hinge_moment=-0.02
    )
    props = rotor_from_dict(data, "massless.toml")
    st = rotor_structure(props)
    res = thrust_authority(st, 0.0).as_dict()
    f = props.servoflaps[0]
    aero = flap_section_aero(f.chord_fraction).with_overrides(
        lift_eta=f.lift * props.lift_slope,
        moment_eta=f.moment * props.lift_slope,
        hinge_eta=-0.02 * props.lift_slope,
    )
    ref = actuator_authority(
        build_model(st, FlightCondition(mu=0.0)), aero=aero, mass=FlapMass(0.0, 0.0, 0.0)
    )
    key = "servoflap_hinge_moment_for_0p1g_Nm"
    assert res[key] == pytest.approx(ref[key], rel=1e-12)
    default = thrust_authority(rotor_structure("ch47-model"), 0.0).as_dict()
    assert abs(res[key] - default[key]) > 1e-3 * default[key]
    # the pitch link does not see the flap's own mass model
    assert res["root_pitch_moment_for_0p1g_Nm"] == pytest.approx(
        default["root_pitch_moment_for_0p1g_Nm"], rel=1e-9
    )


def test_cli_json_and_table(capsys):
    assert main(["authority", "--rotor", "h34", "--mu", "0", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    for key in (
        "servoflap_hinge_moment_for_0p1g_Nm",
        "servoflap_power_for_0p1g_W",
        "servoflap_centrifugal_g",
        "root_pitch_moment_for_0p1g_Nm",
        "root_pitch_power_for_0p1g_W",
    ):
        assert isinstance(d[key], float) and d[key] > 0, key
    assert d["actuator_note"] is None
    assert main(["authority", "--rotor", "h34", "--sweep", "--mu", "0", "0.3"]) == 0
    text = capsys.readouterr().out
    assert "hinge M" in text and "pitch P" in text
    assert "n/a: actuator loads need a hover model" in text and "mu = 0.3" in text


def test_map_gives_hover_loads_per_flap_centre(structures):
    """``authority --map``: per flap centre, the hover loads of the single-span authority."""
    from hhc.analysis.thrust import authority_map, authority_map_table

    st = structures["ch47-model"]
    centres = [0.5, 0.7, 0.9]
    amap = authority_map(st, mus=[0.2, 0.0], flap_centres=centres)
    d = amap.as_dict()
    for j, c in enumerate(centres):
        one = thrust_authority(st, 0.0, flap_span=(c - 0.1, c + 0.1)).as_dict()
        for key in (*ACTUATOR_KEYS, "servoflap_centrifugal_g"):
            assert d[key][j] == pytest.approx(one[key], rel=1e-12), (key, c)
    # an outboard flap carries more centrifugal load
    assert d["servoflap_centrifugal_g"] == sorted(d["servoflap_centrifugal_g"])
    assert d["actuator_note"] is None
    assert "hinge M" in authority_map_table(amap)
    # forward flight only: no loads, and the table and JSON say why
    fwd = authority_map(st, mus=[0.2], flap_centres=centres)
    fd = fwd.as_dict()
    assert all(fd[k] is None for k in ACTUATOR_KEYS)
    assert len(fd["servoflap_centrifugal_g"]) == 3
    assert "hover only" in fd["actuator_note"] and "hover only" in authority_map_table(fwd)
