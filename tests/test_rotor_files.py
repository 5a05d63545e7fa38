"""Validation of rotor files (``hhc.models.properties``) and flight conditions
(``hhc.models.inflow.FlightCondition``): every rule raises RotorInputError with a message that
names the file and the field.

Bad files are made from a valid dict (tomllib of the built-in model CH-47 text), changed in one
place, written to tmp_path by the small TOML writer below, and loaded through ``load_rotor``
exactly as a user's file would be.  The writer is checked to round-trip the built-in file first,
so every failure below is caused by the one change.
"""

from __future__ import annotations

import copy
import json
import math
import re
import tomllib
from importlib import resources

import numpy as np
import pytest

from hhc.models import (
    BUILTIN_ROTORS,
    FlightCondition,
    RotorInputError,
    build_model,
    load_rotor,
    rotor_file_text,
    rotor_from_dict,
)


# -- a minimal TOML writer for the rotor-file schema -------------------------------------------
def _key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def _val(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_val(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_val(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def dumps(data: dict) -> str:
    def is_table_array(v):
        return isinstance(v, list) and v and all(isinstance(x, dict) for x in v)

    out = [
        f"{_key(k)} = {_val(v)}"
        for k, v in data.items()
        if not isinstance(v, dict) and not is_table_array(v)
    ]
    for k, v in data.items():
        if isinstance(v, dict):
            out.append(f"\n[{_key(k)}]")
            out += [f"{_key(a)} = {_val(b)}" for a, b in v.items()]
    for k, v in data.items():
        if is_table_array(v):
            for item in v:
                out.append(f"\n[[{_key(k)}]]")
                out += [f"{_key(a)} = {_val(b)}" for a, b in item.items()]
    return "\n".join(out) + "\n"


def builtin_dict() -> dict:
    text = resources.files("hhc.models").joinpath("data", "ch47-model.toml").read_text()
    return tomllib.loads(text)


@pytest.fixture
def write(tmp_path):
    def _write(data: dict, name: str = "rotor.toml"):
        path = tmp_path / name
        path.write_text(dumps(data))
        return path

    return _write


def test_writer_round_trips_the_builtin(write):
    """The writer reproduces the built-in file: same parsed dict and the same rotor."""
    data = builtin_dict()
    path = write(data)
    assert tomllib.loads(path.read_text()) == data
    a, b = load_rotor(path), load_rotor("ch47-model")
    assert a.summary() == b.summary()
    assert a.source == str(path)


# -- the rules -------------------------------------------------------------------------------------
def _set(path, value):
    def f(d):
        *head, last = path
        for k in head:
            d = d[k]
        d[last] = value

    return f


def _del(path):
    def f(d):
        *head, last = path
        for k in head:
            d = d[k]
        del d[last]

    return f


def _table_value(name, row, col, value):
    def f(d):
        d["tables"][name][row][col] = value

    return f


def _swap_rows(name, i, j):
    def f(d):
        t = d["tables"][name]
        t[i], t[j] = t[j], t[i]

    return f


def _add_flap(inner, outer):
    def f(d):
        extra = dict(d["servoflap"][0], inner=inner, outer=outer)
        d["servoflap"].append(extra)

    return f


NAN, INF = float("nan"), float("inf")
CASES = [
    # stations
    (
        "stations-not-increasing",
        _swap_rows("mass", 1, 2),
        r"\[tables\] mass: stations must be strictly increasing; r/R = 0\.2 follows 0\.25",
    ),
    (
        "station-repeated",
        _table_value("EI", 2, 0, 0.25),
        r"\[tables\] EI: stations must be strictly increasing; r/R = 0\.25 follows 0\.25",
    ),
    (
        "station-inboard-of-hinge",
        _table_value("EI", 0, 0, 0.0),
        r"\[tables\] EI: stations must run from the hinge r/R = 0\.042 to.*1\]\); got 0\.0 to 1\.0",
    ),
    (
        "station-beyond-tip",
        _table_value("GJ", -1, 0, 1.05),
        r"\[tables\] GJ: stations must run from the hinge r/R = 0\.042 to.*got 0\.042 to 1\.05",
    ),
    (
        "station-short-of-tip",
        _table_value("cg_offset", -1, 0, 0.95),
        r"\[tables\] cg_offset: stations must run from the hinge r/R =.*got 0\.042 to 0\.95",
    ),
    (
        "single-row",
        _set(("tables", "GJ"), [[0.042, 569.67]]),
        r"\[tables\] GJ: needs at least two \[r/R, value\] rows",
    ),
    (
        "rows-not-pairs",
        _set(("tables", "GJ"), [[0.042, 569.67, 1.0], [1.0, 569.67, 1.0]]),
        r"\[tables\] GJ: rows must be \[r/R, value\] pairs; got .*\[1\.0, 569\.67, 1\.0\]\]",
    ),
    (
        "row-not-numeric",
        _set(("tables", "GJ"), [["hinge", 569.67], [1.0, 569.67]]),
        r"\[tables\] GJ: rows must be \[r/R, value\] number pairs \(true,.*\[1\.0, 569\.67\]\]",
    ),
    # positive properties
    (
        "negative-mass",
        _table_value("mass", 2, 1, -0.01),
        r"\[tables\] mass: value -0\.01 at r/R = 0\.25 must be positive",
    ),
    (
        "zero-mass",
        _table_value("mass", 0, 1, 0.0),
        r"\[tables\] mass: value 0\.0 at r/R = 0\.042 must be positive",
    ),
    (
        "zero-EI",
        _table_value("EI", 3, 1, 0.0),
        r"\[tables\] EI: value 0\.0 at r/R = 0\.75 must be positive",
    ),
    (
        "negative-GJ",
        _table_value("GJ", 1, 1, -5.0),
        r"\[tables\] GJ: value -5\.0 at r/R = 1\.0 must be positive",
    ),
    (
        "zero-inertia",
        _table_value("torsional_inertia", 4, 1, 0.0),
        r"\[tables\] torsional_inertia: value 0\.0 at r/R = 0\.75 must be positive",
    ),
    (
        "nan-table",
        _table_value("mass", 1, 1, NAN),
        r"\[tables\] mass: contains NaN or infinite values",
    ),
    ("inf-table", _table_value("EI", 1, 1, INF), r"\[tables\] EI: contains NaN or infinite values"),
    (
        "nan-station",
        _table_value("GJ", 0, 0, NAN),
        r"\[tables\] GJ: contains NaN or infinite values",
    ),
    (
        "nan-scalar",
        _set(("rotor", "radius"), NAN),
        r"\[rotor\] radius: nan is not a number; allowed: > 0",
    ),
    (
        "nan-ratio",
        _set(("rotor", "hinge_offset"), NAN),
        r"\[rotor\] hinge_offset: nan is not a number; allowed: \[0, 0\.3\]",
    ),
    # unknown keys and missing parts
    (
        "unknown-top-key",
        _set(("colour",), "green"),
        r"unknown key 'colour' in \[top level\]; allowed keys: units,.*tables, servoflap",
    ),
    (
        "unknown-rotor-key",
        _set(("rotor", "rpm"), 1300.0),
        r"unknown key 'rpm' in \[rotor\]; allowed keys: name, blades,.*allow_implausible",
    ),
    (
        "unknown-table",
        _set(("tables", "EA"), [[0.042, 1.0], [1.0, 1.0]]),
        r"unknown key 'EA' in \[tables\]; allowed keys: mass,.*EI, GJ, cg_offset",
    ),
    (
        "unknown-flap-key",
        _set(("servoflap", 0, "span"), 0.2),
        r"unknown key 'span' in \[\[servoflap\]\] #1; allowed keys: inner,.*chord_fraction",
    ),
    ("missing-units", _del(("units",)), r"\[top level\] missing required key 'units'"),
    ("missing-rotor", _del(("rotor",)), r"missing required section \[rotor\]"),
    ("missing-tables", _del(("tables",)), r"missing required section \[tables\]"),
    ("missing-rotor-key", _del(("rotor", "radius")), r"\[rotor\] missing required key 'radius'"),
    ("missing-table", _del(("tables", "GJ")), r"\[tables\] missing required key 'GJ'"),
    (
        "missing-flap-key",
        _del(("servoflap", 0, "inner")),
        r"\[\[servoflap\]\] #1 missing required key 'inner'",
    ),
    (
        "unknown-units",
        _set(("units",), "furlong-firkin-fortnight"),
        r"\[top level\] units: units = 'furlong-firkin-fortnight' is not.*'ft-slug-s', 'm-kg-s'",
    ),
    # servoflaps
    (
        "flap-inboard-of-cutout",
        _set(("servoflap", 0, "inner"), 0.1),
        r"\[\[servoflap\]\]: servoflap span 0\.1-0\.8 lies outside the.*move it inside",
    ),
    (
        "flap-beyond-tip",
        _set(("servoflap", 0, "outer"), 1.1),
        r"\[\[servoflap\]\]: servoflap span 0\.6-1\.1 lies outside the.*move it inside",
    ),
    (
        "flaps-overlap",
        _add_flap(0.7, 0.9),
        r"\[\[servoflap\]\]: servoflaps 0\.6-0\.8 and 0\.7-0\.9 overlap; flaps.*must not overlap",
    ),
    (
        "flap-inner-above-outer",
        _set(("servoflap", 0, "inner"), 0.9),
        r"\[\[servoflap\]\] #1: servoflap span 0\.9-0\.8: outer edge must lie.*of the inner edge",
    ),
    (
        "flap-zero-length",
        _set(("servoflap", 0, "inner"), 0.8),
        r"\[\[servoflap\]\] #1: servoflap span 0\.8-0\.8: outer edge must lie.*of the inner edge",
    ),
    (
        "flap-chord-fraction",
        _set(("servoflap", 0, "chord_fraction"), 1.2),
        r"\[\[servoflap\]\] #1 chord_fraction: chord_fraction = 1\.2 is.*allowed range \(0, 1\)",
    ),
    (
        "flap-effectiveness-0",
        _set(("servoflap", 0, "effectiveness"), 0.0),
        r"\[\[servoflap\]\] #1 effectiveness: effectiveness = 0\.0 is.*allowed range \(0, 1\.5\]",
    ),
    (
        "flap-effectiveness-2",
        _set(("servoflap", 0, "effectiveness"), 2.0),
        r"\[\[servoflap\]\] #1 effectiveness: effectiveness = 2\.0 is.*allowed range \(0, 1\.5\]",
    ),
    (
        "flap-hinge-moment-nan",
        _set(("servoflap", 0, "hinge_moment"), NAN),
        r"\[\[servoflap\]\] #1 hinge_moment: nan is not a number; allowed: any finite number",
    ),
    (
        "flap-mass-negative",
        _set(("servoflap", 0, "mass_per_span"), -0.01),
        r"\[\[servoflap\]\] #1 mass_per_span: mass_per_span = -0\.01 is.*allowed range >= 0",
    ),
    (
        "flap-inertia-negative",
        _set(("servoflap", 0, "inertia"), -1e-4),
        r"\[\[servoflap\]\] #1 inertia: inertia = -0\.0001 is.*allowed range >= 0",
    ),
    (
        "flap-inertia-below-bound",
        _set(("servoflap", 0, "inertia"), 1e-12),
        r"\[\[servoflap\]\] inertia: servoflap 0\.6-0\.8: inertia = 1e-12 is below "
        r"static_moment\^2 / mass_per_span",
    ),
    (
        "flap-massless-static-moment",
        lambda d: d["servoflap"][0].update(mass_per_span=0.0, static_moment=0.01),
        r"\[\[servoflap\]\] mass_per_span: servoflap 0\.6-0\.8: mass_per_span = 0 with "
        r"static_moment",
    ),
    (
        "flap-nan",
        _set(("servoflap", 0, "lift"), NAN),
        r"\[\[servoflap\]\] #1 lift: nan is not a number; allowed: any finite number",
    ),
    # rotor scalars
    (
        "blades-2",
        _set(("rotor", "blades"), 2),
        r"\[rotor\] blades: blades = 2 is outside the allowed range: integer >= 3",
    ),
    (
        "blades-float",
        _set(("rotor", "blades"), 3.5),
        r"\[rotor\] blades: 3\.5 is not an integer; allowed: integer >= 3",
    ),
    (
        "blades-bool",
        _set(("rotor", "blades"), True),
        r"\[rotor\] blades: true is not an integer; allowed: integer >= 3",
    ),
    (
        "radius-negative",
        _set(("rotor", "radius"), -5.0),
        r"\[rotor\] radius: radius = -5\.0 is outside the allowed range > 0",
    ),
    (
        "rpm-zero",
        _set(("rotor", "rotor_speed_rpm"), 0.0),
        r"\[rotor\] rotor_speed_rpm: rotor_speed_rpm = 0\.0 is outside the allowed range > 0",
    ),
    (
        "ct-sigma-zero",
        _set(("rotor", "ct_sigma"), 0.0),
        r"\[rotor\] ct_sigma: ct_sigma = 0\.0 is outside the allowed range > 0",
    ),
    (
        "chord-zero",
        _set(("rotor", "chord"), 0.0),
        r"\[rotor\] chord: chord = 0\.0 is outside the allowed range \(0, 0\.5\]",
    ),
    (
        "hinge-too-far",
        _set(("rotor", "hinge_offset"), 0.35),
        r"\[rotor\] hinge_offset: hinge_offset = 0\.35 is outside the.*range \[0, 0\.3\]",
    ),
    (
        "cutout-inboard-of-hinge",
        _set(("rotor", "root_cutout"), 0.03),
        r"\[rotor\] root_cutout: root_cutout = 0\.03 lies inboard of the.*>= the hinge offset",
    ),
    (
        "tip-loss-range",
        _set(("rotor", "tip_loss"), 0.4),
        r"\[rotor\] tip_loss: tip_loss = 0\.4 is outside the allowed range \(0\.5, 1\]",
    ),
    (
        "tip-loss-inboard-of-cutout",
        lambda d: (_set(("rotor", "root_cutout"), 0.85)(d), _set(("rotor", "tip_loss"), 0.8)(d)),
        r"\[rotor\] tip_loss: tip_loss = 0\.8 must lie outboard of root_cutout = 0\.85",
    ),
    (
        "pitch-link-zero",
        _set(("rotor", "pitch_link_stiffness"), 0),
        r"\[rotor\] pitch_link_stiffness: pitch_link_stiffness = 0 must.*\(thesis Sec\. 2\.3\)",
    ),
    (
        "pitch-link-negative",
        _set(("rotor", "pitch_link_stiffness"), -10.0),
        r"\[rotor\] pitch_link_stiffness: pitch_link_stiffness = -10\.0.*\(thesis Sec\. 2\.3\)",
    ),
    (
        "pitch-link-word",
        _set(("rotor", "pitch_link_stiffness"), "soft"),
        r"\[rotor\] pitch_link_stiffness: pitch_link_stiffness = 'soft':.*\(torque per radian\)",
    ),
    (
        "delta3-range",
        lambda d: (
            _set(("rotor", "pitch_link_stiffness"), 100.0)(d),
            _set(("rotor", "delta3_deg"), 75.0)(d),
        ),
        r"\[rotor\] delta3_deg: delta3_deg = 75\.0 is outside the allowed range \[-60, 60\]",
    ),
    (
        "delta3-rigid-link",
        _set(("rotor", "delta3_deg"), 10.0),
        r"\[rotor\] delta3_deg: delta3_deg != 0 needs a finite.*pitch-link spring\)",
    ),
]


@pytest.mark.parametrize("mutate,pattern", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_invalid_rotor_file(write, mutate, pattern):
    """Each rule, from one change to a valid file; the message starts with the file path and
    names the field (regex match on both)."""
    data = copy.deepcopy(builtin_dict())
    mutate(data)
    path = write(data)
    with pytest.raises(RotorInputError, match=re.escape(str(path)) + ": " + pattern):
        load_rotor(path)


def test_every_case_id_unique_and_base_file_valid(write):
    """Guard for the table above: ids are unique and the unmodified dict loads."""
    ids = [c[0] for c in CASES]
    assert len(ids) == len(set(ids))
    load_rotor(write(builtin_dict()))


def test_finite_pitch_link_with_delta3_is_valid(write):
    """Positive control for the pitch-link rules: a finite stiffness with delta3 = 20 deg loads."""
    data = builtin_dict()
    data["rotor"]["pitch_link_stiffness"] = 100.0
    data["rotor"]["delta3_deg"] = 20.0
    p = load_rotor(write(data))
    assert p.pitch_link_stiffness == 100.0 and p.delta3_deg == 20.0


def test_malformed_toml(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text('units = "ft-slug-s"\n[rotor\nblades = 3\n')
    with pytest.raises(RotorInputError, match=re.escape(str(path)) + r": not valid TOML"):
        load_rotor(path)


def test_unknown_builtin_or_missing_file(tmp_path):
    with pytest.raises(RotorInputError, match=r"unknown rotor 'ch48': not a built-in \(h34, ch47"):
        load_rotor("ch48")
    missing = tmp_path / "nope.toml"
    with pytest.raises(RotorInputError, match=r"unknown rotor .*nope\.toml.*no such file"):
        load_rotor(missing)


def test_dict_source_is_named():
    """rotor_from_dict names the given source (e.g. a caller's label) in its messages."""
    data = builtin_dict()
    data["rotor"]["blades"] = 1
    with pytest.raises(
        RotorInputError, match=r"^my-label: \[rotor\] blades: blades = 1 is outside"
    ):
        rotor_from_dict(data, "my-label")


def test_flap_spans_given_to_build_model_are_validated():
    """build_model(flaps=...) goes through the same servoflap rules."""
    with pytest.raises(RotorInputError, match=r"servoflaps 0\.6-0\.75 and 0\.7-0\.8 overlap"):
        build_model("ch47-model", flaps=[(0.6, 0.75), (0.7, 0.8)], n_modes=3, n_elements=10)
    with pytest.raises(RotorInputError, match=r"servoflap span 0\.1-0\.3 lies outside"):
        build_model("ch47-model", flaps=[(0.1, 0.3)], n_modes=3, n_elements=10)
    with pytest.raises(RotorInputError, match=r"servoflap span 0\.7-0\.6: outer edge"):
        build_model("ch47-model", flaps=[(0.7, 0.6)], n_modes=3, n_elements=10)


@pytest.mark.parametrize(
    "kwargs,pattern",
    [
        ({"inflow": "static"}, r"inflow = 'static'; allowed: dynamic, quasi-static, off"),
        ({"n_elements": 1}, r"n_elements must be an integer >= 2; got 1"),
        ({"n_modes": 0}, r"n_modes must be an integer >= 1; got 0"),
        ({"n_modes": 500, "n_elements": 10}, r"n_modes = 500 exceeds"),
    ],
    ids=["inflow", "n_elements", "n_modes", "n_modes-too-many"],
)
def test_model_options_validated(kwargs, pattern):
    with pytest.raises(RotorInputError, match=pattern):
        build_model("ch47-model", **kwargs)


# -- flight conditions ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs,pattern",
    [
        ({"mu": -0.1}, r"\[flight\] mu: mu = -0\.1 is outside the allowed range \[0, 1\]"),
        ({"mu": 1.5}, r"\[flight\] mu: mu = 1\.5 is outside the allowed range \[0, 1\]"),
        ({"mu": NAN}, r"\[flight\] mu: nan is not a number; allowed: \[0, 1\]"),
        (
            {"mu": 0.2, "alpha_d_deg": 91.0},
            r"\[flight\] alpha_d_deg: alpha_d_deg = 91\.0 is outside.* \[-20, 90\]",
        ),
        (
            {"mu": 0.2, "alpha_d_deg": -25.0},
            r"\[flight\] alpha_d_deg: alpha_d_deg = -25\.0 is outside",
        ),
        ({"mu": 0.2, "alpha_d_deg": NAN}, r"\[flight\] alpha_d_deg: nan is not a number"),
        ({"mu": 0.2, "alpha_d_deg": 90.0}, r"alpha_d_deg = 90 \(axial flight\) needs mu = 0"),
        (
            {"ct_sigma": 0.0},
            r"\[flight\] ct_sigma: ct_sigma = 0\.0 is outside the allowed range \(0, 0\.2\]",
        ),
        ({"ct_sigma": 0.5}, r"\[flight\] ct_sigma: ct_sigma = 0\.5 is outside"),
        (
            {"climb_ratio": -0.1},
            r"\[flight\] climb_ratio: climb_ratio = -0\.1 is outside the allowed range >= 0",
        ),
        ({"mu": 0.2, "climb_ratio": 0.05}, r"climb_ratio > 0 applies to axial flight"),
    ],
    ids=[
        "mu<0",
        "mu>1",
        "mu-nan",
        "alpha>90",
        "alpha<-20",
        "alpha-nan",
        "axial-with-mu",
        "ct_sigma=0",
        "ct_sigma>0.2",
        "climb<0",
        "climb-forward",
    ],
)
def test_invalid_flight_condition(kwargs, pattern):
    """FlightCondition rules; messages name the field and the allowed range."""
    with pytest.raises(RotorInputError, match=pattern):
        FlightCondition(**kwargs)


def test_valid_flight_conditions():
    """Boundary values that are allowed: hover defaults to axial, forward flight to edgewise."""
    assert FlightCondition().alpha_deg == 90.0 and FlightCondition().axial
    assert FlightCondition(mu=0.3).alpha_deg == 0.0
    assert FlightCondition(mu=1.0, alpha_d_deg=-20.0).mu == 1.0
    assert FlightCondition(climb_ratio=0.1).axial
    assert FlightCondition(ct_sigma=0.2).ct_sigma == 0.2  # the rotor files' bound too


def test_frequency_and_signal_names_validated():
    m = build_model("ch47-model", n_modes=3, n_elements=10)
    with pytest.raises(RotorInputError, match=r"omega_per_rev must be >= 0"):
        m.frequency_response([-1.0])
    with pytest.raises(RotorInputError, match=r"omega_per_rev contains NaN"):
        m.frequency_response([float("nan")])
    with pytest.raises(RotorInputError, match=r"unknown input 'theta_x'; available: theta_0"):
        m.transfer("CT", "theta_x", [1.0])
    with pytest.raises(RotorInputError, match=r"unknown output 'CQ'; available: CT, CM, CL"):
        m.transfer("CQ", "theta_0", [1.0])
    with pytest.raises(RotorInputError, match=r"flap = 2 outside 1\.\.1"):
        m.G_eta([1.0], flap=2)


@pytest.mark.parametrize("name", list(BUILTIN_ROTORS), ids=list(BUILTIN_ROTORS))
def test_rotor_file_text_round_trips_the_builtin_rotors(name):
    """The writer and the reader share the declarations: a built-in rotor written by
    rotor_file_text reads back to the same rotor.  The shipped files carry at most 7
    significant digits, which the writer reproduces, so the numbers are identical (not merely
    within the writer's 5e-8 rounding)."""
    p = load_rotor(name)
    q = rotor_from_dict(tomllib.loads(rotor_file_text(p, header="a\n\nb")), "written.toml")
    assert q.summary() == p.summary()
    for field in ("air_density", "delta3_deg", "allow_implausible", "units", "description"):
        assert getattr(q, field) == getattr(p, field)
    for t in p.tables:
        assert np.array_equal(q.tables[t].stations, p.tables[t].stations)
        assert np.array_equal(q.tables[t].values, p.tables[t].values)
    assert q.servoflaps == p.servoflaps
