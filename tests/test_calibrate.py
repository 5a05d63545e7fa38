"""Tests of the rotor calibration (hhc.models.calibrate).

Recovery: synthetic targets are computed here, directly from the model (rotor_structure,
build_model), for a "true" blade built by hand from a start blade; the calibration, started from
the start blade, must recover the true parameters, or flag what the targets cannot determine.
The null direction of the underdetermined case is physics: the nondimensional blade (thesis
App. D units) depends on the mass and EI tables only through m R^3 / I_b and EI / (I_b R
Omega^2), so scaling mass and EI by the same factor leaves every in-vacuo frequency unchanged
(exactly, with the cg on the pitch axis) while the Lock number rho a c R^4 / I_b falls by that
factor.

The shipped model CH-47 (models/data/ch47-model.toml) is checked against the thesis's hover
authority (../shared/reference/model-targets.md, thesis Sec. 3): root pitch 2.18e-3, servoflap
0.4-0.6 R 2.05e-3, 0.6-0.8 R 3.36e-3, 0.8-1.0 R 1.70e-3 (C_T/sigma) per degree at 3/rev, each
within x1.10 (issue 8's acceptance), and against the plausible property bounds its calibration
config documents.

Small models (5 modes, 16 elements) keep each fit well under a second.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import scipy.optimize

from hhc.cli import main
from hhc.models import (
    FlightCondition,
    ModelError,
    RotorInputError,
    build_model,
    load_rotor,
    rotor_from_dict,
    rotor_structure,
)
from hhc.models.calibrate import (
    CalibrationError,
    calibrate,
    calibration_from_dict,
    evaluate_targets,
    load_calibration,
    rotor_at,
)
from hhc.models.properties import SpanTable, nondimensional
from hhc.models.statespace import structure_from_modes

N_MODES, N_EL = 5, 16
CONFIG = Path(__file__).resolve().parents[1] / "models" / "data" / "ch47-model.calibration.toml"

#: A start blade (the earlier shipped model CH-47, fitted to the frequencies only), independent
#: of the shipped file so that these tests do not move with it.
START = {
    "units": "ft-slug-s",
    "rotor": {
        "name": "start",
        "blades": 3,
        "radius": 5.052,
        "rotor_speed_rpm": 1300.0,
        "air_density": 0.002377,
        "chord": 0.0889,
        "hinge_offset": 0.042,
        "root_cutout": 0.2,
        "tip_loss": 0.97,
        "lift_slope": 7.64,
        "ct_sigma": 0.1,
        "pitch_link_stiffness": "rigid",
        "delta3_deg": 0.0,
    },
    "tables": {
        "mass": [
            [0.042, 0.013929],
            [0.25, 0.022166],
            [0.5, 0.015965],
            [0.75, 0.009618],
            [0.95, 0.011435],
            [1.0, 0.011435],
        ],  # fmt: skip
        "torsional_inertia": [
            [0.042, 1.756e-4],
            [0.25, 2.7945e-4],
            [0.5, 2.0128e-4],
            [0.75, 1.2126e-4],
            [0.95, 1.4416e-4],
            [1.0, 1.4416e-4],
        ],  # fmt: skip
        "EI": [
            [0.042, 507.17],
            [0.25, 483.25],
            [0.5, 468.74],
            [0.75, 391.11],
            [0.95, 391.11],
            [1.0, 391.11],
        ],  # fmt: skip
        "GJ": [[0.042, 569.67], [1.0, 569.67]],
        "cg_offset": [[0.042, 0.0], [0.5, 0.0], [0.75, 0.0], [1.0, 0.0]],
    },
    "servoflap": [{"inner": 0.6, "outer": 0.8, "lift": 0.461, "moment": -0.084}],
}
START_PROPS = rotor_from_dict(copy.deepcopy(START), "start")
CHORD = START_PROPS.chord * START_PROPS.radius  # ft


def config(parameters, targets, *, predictions=(), hold=None, **opts) -> dict:
    cal = {"start": None, "n_modes": N_MODES, "n_elements": N_EL, "starts": 2, "screen": 8}
    cal.update(opts)
    cal.pop("start")
    data = {
        "calibration": cal,
        "start": copy.deepcopy(START),
        "parameter": list(parameters),
        "target": list(targets),
        "prediction": list(predictions),
    }
    if hold:
        data["hold"] = hold
    return data


def with_tables(props, **tables):
    t = dict(props.tables)
    for name, (r, v) in tables.items():
        t[name] = SpanTable(name, np.asarray(r, float), np.asarray(v, float))
    return dataclasses.replace(props, tables=t)


def structure(props):
    return rotor_structure(props, n_modes=N_MODES, n_elements=N_EL)


def mode_freq(st, label):
    return float(st.modes.frequencies[st.modes.labels.index(label)])


def hover_response(st, span, inp):
    """C_T/sigma per degree at 3/rev, hover, from the model directly."""
    m = build_model(st, FlightCondition(0.0), flaps=[span])
    g = m.frequency_response(np.array([3.0]))[0]
    return complex(g[3, m.angle_input_names.index(inp)])


def held_gj(props, label="torsion 1", freq=4.5):
    """The rotor with its GJ table scaled so that `label` sits at `freq` (brentq, independent of
    the calibration's secant iteration)."""
    gj = props.tables["GJ"]

    def f(s):
        p = with_tables(props, GJ=(gj.stations, gj.values * s))
        return mode_freq(structure(p), label) - freq

    s = scipy.optimize.brentq(f, 0.3, 3.0, xtol=1e-12)
    return with_tables(props, GJ=(gj.stations, gj.values * s)), s


# -- building blocks -------------------------------------------------------------------------------
def test_modes_reused_across_tip_loss_equal_a_fresh_structure():
    """The calibration reuses the blade modes when only the tip loss changes: the modes of the
    start blade (B = 0.97) with the integrals of B = 0.955 give the responses of a fresh
    rotor_structure at B = 0.955 (1e-12): the modes depend on the nondimensional blade only."""
    p = START_PROPS.replace(tip_loss=0.955)
    ref = structure(p)
    st = structure_from_modes(p, nondimensional(p), structure(START_PROPS).modes)
    for span in ((0.6, 0.8), (0.8, 1.0)):
        for mu in (0.0, 0.3):
            a = build_model(ref, FlightCondition(mu), flaps=[span]).frequency_response([0.5, 3.0])
            b = build_model(st, FlightCondition(mu), flaps=[span]).frequency_response([0.5, 3.0])
            assert np.abs(a - b).max() <= 1e-12 * np.abs(a).max()


def test_rotor_at_applies_each_parameter_kind():
    """Each parameter kind changes exactly its table values (file units), the tables staying
    linear between stations; checked against hand-built values."""
    e = START_PROPS.hinge_offset
    cfg = calibration_from_dict(
        config(
            [
                {
                    "name": "m_out",
                    "kind": "scale",
                    "table": "mass",
                    "span": [0.75, 1.0],
                    "bounds": [0.5, 2.0],
                },  # fmt: skip
                {
                    "name": "m_mid",
                    "kind": "scale",
                    "table": "mass",
                    "station": 0.5,
                    "bounds": [0.5, 2.0],
                },  # fmt: skip
                {
                    "name": "EI_knot",
                    "kind": "knot",
                    "table": "EI",
                    "station": 0.6,
                    "bounds": [100.0, 900.0],
                },  # fmt: skip
                {"name": "rg", "kind": "radius_of_gyration", "bounds": [0.15, 0.35]},
                {"name": "cg", "kind": "cg_offset", "span": [0.75, 1.0], "bounds": [-0.05, 0.05]},
                {"name": "B", "kind": "tip_loss", "bounds": [0.95, 0.99]},
                {
                    "name": "k",
                    "kind": "pitch_link_stiffness",
                    "start": 2000.0,
                    "bounds": [100.0, 1e5],
                },  # fmt: skip
            ],
            [{"kind": "lock_number", "value": 10.1, "tolerance": 0.01}],
        ),
        "test",
    )
    p = rotor_at(cfg, {"m_out": 1.5, "m_mid": 0.8, "EI_knot": 300.0, "rg": 0.2, "cg": -0.03,
                       "B": 0.96, "k": 5000.0})  # fmt: skip
    m0 = START_PROPS.tables["mass"]
    m = p.tables["mass"]
    np.testing.assert_allclose(m.stations, m0.stations)  # 0.75 and 1.0 already stations
    factor = np.where(m0.stations >= 0.75, 1.5, np.where(m0.stations == 0.5, 0.8, 1.0))
    np.testing.assert_allclose(m.values, m0.values * factor, rtol=1e-14)
    ei = p.tables["EI"]
    assert 0.6 in ei.stations and ei(0.6) == pytest.approx(300.0)
    others = ei.stations != 0.6
    np.testing.assert_allclose(ei.values[others], START_PROPS.tables["EI"](ei.stations[others]))
    i_cg = p.tables["torsional_inertia"]
    np.testing.assert_allclose(i_cg.values, m(i_cg.stations) * (0.2 * CHORD) ** 2, rtol=1e-12)
    cg = p.tables["cg_offset"]
    np.testing.assert_allclose(cg(np.array([0.75, 0.9, 1.0])), -0.03 * CHORD, rtol=1e-12)
    np.testing.assert_allclose(cg(np.array([e, 0.5])), 0.0, atol=1e-15)
    assert p.tip_loss == pytest.approx(0.96) and p.pitch_link_stiffness == pytest.approx(5000.0)
    with pytest.raises(RotorInputError, match=r"parameter rg = 0.4 outside its bounds"):
        rotor_at(cfg, {"rg": 0.4})


def test_targets_share_models_without_mixing_flaps():
    """Responses are packed into as few models as possible (one per flight condition and set of
    non-overlapping flap spans); each target still reads its own input and output: the rotor's
    own flap (no flap_span), adjacent and overlapping spans, root pitch, a cyclic input on the
    pitch moment, forward flight, all equal the directly computed responses to 1e-9."""
    st = structure(START_PROPS)

    def direct(mu, span, inp, out, w):
        m = build_model(st, FlightCondition(mu), flaps=[span])
        g = m.frequency_response([w], method="solve")[0]
        return complex(g[m.output_names.index(out), m.angle_input_names.index(inp)])

    cases = [
        (0.0, None, "eta_0", "CT_sigma", 3.0),
        (0.0, (0.8, 1.0), "eta_0", "CT_sigma", 3.0),
        (0.0, (0.7, 0.9), "eta_c", "CM", 2.0),
        (0.0, None, "theta_0", "CT", 3.0),
        (0.3, (0.4, 0.6), "eta_s", "CT_sigma", 3.0),
    ]
    targets = []
    for k, (mu, span, inp, out, w) in enumerate(cases):
        g = direct(mu, span or (0.6, 0.8), inp, out, w)
        t = {"kind": "response", "name": f"t{k}", "input": inp, "output": out, "frequency": w,
             "mu": mu, "magnitude": abs(g), "tolerance": 1e-9,
             "phase_deg": math.degrees(np.angle(g)), "phase_tolerance_deg": 1e-7}  # fmt: skip
        if span:
            t["flap_span"] = list(span)
        targets.append(t)
    cfg = calibration_from_dict(config([dict(RG)], targets), "pack")
    results = evaluate_targets(cfg, START_PROPS)
    assert [r.target.name for r in results if not r.met] == []


# -- recovery ---------------------------------------------------------------------------------
def test_recovers_inertia_cg_and_tip_loss_with_torsion_held():
    """True blade: radius of gyration 0.21 c, outboard cg 0.02 c forward of the pitch axis,
    B = 0.958, GJ rescaled (brentq) to hold torsion 1 at 4.5/rev.  Targets: hover 3/rev |G|
    and phase of root pitch and of the 0.6-0.8 R flap, |G| of the 0.8-1.0 R flap (tolerance
    1e-3, 0.1 deg).  Recovered to 1e-3 (rg, B relative) and 1e-3 c (cg); the report says every
    parameter is set by the data; the held torsion frequency is 4.5 to 1e-6."""
    truth = {"rg": 0.21, "cg_out": -0.02, "B": 0.958}
    m = START_PROPS.tables["mass"]
    cg_r = np.array([0.042, 0.5, 0.75, 1.0])
    true = with_tables(
        START_PROPS.replace(tip_loss=truth["B"]),
        torsional_inertia=(m.stations, m.values * (truth["rg"] * CHORD) ** 2),
        cg_offset=(cg_r, np.array([0.0, 0.0, truth["cg_out"], truth["cg_out"]]) * CHORD),
    )
    true, _ = held_gj(true)
    st = structure(true)
    g_root = hover_response(st, (0.6, 0.8), "theta_0")
    g_68 = hover_response(st, (0.6, 0.8), "eta_0")
    g_81 = hover_response(st, (0.8, 1.0), "eta_0")
    resp = {"kind": "response", "frequency": 3.0, "tolerance": 1e-3, "phase_tolerance_deg": 0.1}
    targets = [
        {
            **resp,
            "name": "root",
            "input": "theta_0",
            "magnitude": abs(g_root),
            "phase_deg": math.degrees(np.angle(g_root)),
        },  # fmt: skip
        {
            **resp,
            "name": "68",
            "input": "eta_0",
            "flap_span": [0.6, 0.8],
            "magnitude": abs(g_68),
            "phase_deg": math.degrees(np.angle(g_68)),
        },  # fmt: skip
        {
            "kind": "response",
            "name": "81",
            "input": "eta_0",
            "flap_span": [0.8, 1.0],
            "frequency": 3.0,
            "magnitude": abs(g_81),
            "tolerance": 1e-3,
        },  # fmt: skip
    ]
    params = [
        {"name": "rg", "kind": "radius_of_gyration", "bounds": [0.15, 0.35]},
        {"name": "cg_out", "kind": "cg_offset", "span": [0.75, 1.0], "bounds": [-0.05, 0.05]},
        {"name": "B", "kind": "tip_loss", "bounds": [0.95, 0.99]},
    ]
    hold = {"table": "GJ", "mode": "torsion 1", "frequency": 4.5}
    cfg = calibration_from_dict(config(params, targets, hold=hold, prior=0.01), "synthetic")
    res = calibrate(cfg)
    got = dict(zip([p.name for p in cfg.parameters], res.values, strict=True))
    assert got["rg"] == pytest.approx(truth["rg"], rel=1e-3)
    assert got["B"] == pytest.approx(truth["B"], rel=1e-3)
    assert got["cg_out"] == pytest.approx(truth["cg_out"], abs=1e-3)
    assert res.met and all(res.determined)
    assert res.undetermined_combinations == []
    assert mode_freq(structure(res.rotor), "torsion 1") == pytest.approx(4.5, rel=1e-6)
    assert res.evaluations["evaluations"] <= cfg.max_evaluations


@pytest.fixture(scope="module")
def scaled_blade():
    """Start blade with the cg on the pitch axis; the truth scales mass and EI by 1.3."""
    st0 = structure(START_PROPS)
    m, ei = START_PROPS.tables["mass"], START_PROPS.tables["EI"]
    true = with_tables(
        START_PROPS, mass=(m.stations, m.values * 1.3), EI=(ei.stations, ei.values * 1.3)
    )
    return st0, true


MASS_EI = [
    {"name": "mass", "kind": "scale", "table": "mass", "span": [0.042, 1.0], "bounds": [0.5, 2.0]},
    {"name": "EI", "kind": "scale", "table": "EI", "span": [0.042, 1.0], "bounds": [0.5, 2.0]},
]
HOVER_ROOT = {"name": "root pitch hover", "input": "theta_0", "frequency": 3.0}


def test_frequencies_alone_cannot_determine_mass_and_stiffness(scaled_blade):
    """Physics check first: mass and EI x1.3 leave the flap frequencies unchanged (1e-9) and
    divide the Lock number by 1.3.  Then the calibration to the true blade's flap 1 and 2
    frequencies meets them, but the report must flag the combination mass + EI (box
    coordinates, equal bounds: (1, 1)/sqrt 2) as undetermined (singular value < 1e-3 of the
    largest, both parameters set by the prior), and the ensemble (3 fits from random prior
    centres) spreads the hover root-pitch prediction (it depends on the Lock number) by more
    than 5 %."""
    st0, true = scaled_blade
    st_true = structure(true)
    for label in ("flap 1", "flap 2"):
        assert mode_freq(st_true, label) == pytest.approx(mode_freq(st0, label), rel=1e-9)
    assert true.lock_number == pytest.approx(START_PROPS.lock_number / 1.3, rel=1e-12)
    targets = [
        {"kind": "frequency", "mode": label, "value": mode_freq(st_true, label), "tolerance": 1e-3}
        for label in ("flap 1", "flap 2")
    ]
    cfg = calibration_from_dict(config(MASS_EI, targets, predictions=[HOVER_ROOT]), "null")
    res = calibrate(cfg, ensemble=3)
    assert res.met
    s = res.singular_values
    assert s[-1] < 1e-3 * s[0]
    null = res.combinations[-1]
    assert abs(null @ np.array([1.0, 1.0]) / math.sqrt(2)) > 0.99
    assert not any(res.determined)
    und = res.undetermined_combinations
    assert len(und) == 1 and set(und[0]["combination"]) == {"mass", "EI"}
    assert "UNDETERMINED" in res.text()
    members = res.ensemble["members"]
    assert len(members) >= 2
    spread = res.ensemble["spread"][0]
    assert spread["magnitude_max"] / spread["magnitude_min"] > 1.05


def test_lock_number_determines_mass_and_stiffness(scaled_blade):
    """Adding the true Lock number (1e-4) to the two frequencies fixes both scales: 1.3 to
    1e-3, every parameter set by the data, and the ensemble's hover prediction collapses to
    what the tolerances leave (members meet the frequencies within 0.8e-3 and the Lock number
    within 0.8e-4; spread below 1 %, against more than 5 % along the null direction above)."""
    _, true = scaled_blade
    st_true = structure(true)
    targets = [
        {"kind": "frequency", "mode": label, "value": mode_freq(st_true, label), "tolerance": 1e-3}
        for label in ("flap 1", "flap 2")
    ] + [{"kind": "lock_number", "value": true.lock_number, "tolerance": 1e-4}]
    cfg = calibration_from_dict(
        config(MASS_EI, targets, predictions=[HOVER_ROOT], prior=0.01), "lock"
    )
    res = calibrate(cfg, ensemble=2)
    np.testing.assert_allclose(res.values, [1.3, 1.3], rtol=1e-3)
    assert all(res.determined)
    spread = res.ensemble["spread"][0]
    assert spread["magnitude_max"] / spread["magnitude_min"] - 1 < 1e-2


def test_recovers_pitch_link_stiffness_from_torsion_frequency():
    """A finite pitch link (2000 ft lbf/rad) lowers the first torsion mode; its frequency alone
    (computed here for the true blade) returns the stiffness to 1e-3."""
    true = START_PROPS.replace(pitch_link_stiffness=2000.0)
    w = mode_freq(structure(true), "torsion 1")
    assert w < mode_freq(structure(START_PROPS), "torsion 1")
    params = [
        {"name": "k", "kind": "pitch_link_stiffness", "start": 8000.0, "bounds": [300.0, 3e4]}
    ]
    targets = [{"kind": "frequency", "mode": "torsion 1", "value": w, "tolerance": 1e-4}]
    res = calibrate(calibration_from_dict(config(params, targets, prior=0.0), "k"))
    assert res.values[0] == pytest.approx(2000.0, rel=1e-3)


# -- the rotor file ------------------------------------------------------------------------------
def test_write_rotor_round_trip(tmp_path):
    """The written file loads with load_rotor, meets the config's targets, and its header
    records the config, the date and the targets."""
    params = [{"name": "B", "kind": "tip_loss", "bounds": [0.95, 0.99]}]
    g = hover_response(structure(START_PROPS.replace(tip_loss=0.96)), (0.6, 0.8), "eta_0")
    targets = [{"kind": "response", "name": "flap", "input": "eta_0", "flap_span": [0.6, 0.8],
                "frequency": 3.0, "magnitude": abs(g), "tolerance": 0.01}]  # fmt: skip
    cfg = calibration_from_dict(config(params, targets), "cfg.toml")
    res = calibrate(cfg)
    path = res.write_rotor(tmp_path / "out.toml")
    text = path.read_text()
    assert "calibrated by hhc.models.calibrate on " + res.date in text
    assert "Config: cfg.toml" in text and "Targets met" in text and "flap: |G|" in text
    loaded = load_rotor(path)
    assert loaded.tip_loss == pytest.approx(res.values[0], rel=1e-6)
    assert all(t.met for t in evaluate_targets(cfg, loaded))
    json.dumps(res.as_dict(), allow_nan=False)


def test_unmet_fit_raises_and_writes_nothing(tmp_path):
    """A target the bounds cannot reach (flap 1 at 3.5/rev, EI at most x1.1) is a fit that does
    not converge: CalibrationError (a ModelError) naming the target and carrying the report;
    with strict=False the result says met = False and write_rotor refuses."""
    params = [{"name": "EI", "kind": "scale", "table": "EI", "span": [0.042, 1.0],
               "bounds": [0.9, 1.1]}]  # fmt: skip
    targets = [{"kind": "frequency", "mode": "flap 1", "value": 3.5, "tolerance": 0.01}]
    cfg = calibration_from_dict(config(params, targets, max_evaluations=60), "bad.toml")
    with pytest.raises(CalibrationError, match=r"bad.toml: the calibration did not converge.*"
                       r"'flap 1 frequency'") as info:  # fmt: skip
        calibrate(cfg)
    assert isinstance(info.value, ModelError) and info.value.result is not None
    res = calibrate(cfg, strict=False)
    assert not res.met and "NOT" in res.text()
    json.dumps(res.as_dict(), allow_nan=False)
    out = tmp_path / "never.toml"
    with pytest.raises(CalibrationError, match="refusing to write"):
        res.write_rotor(out)
    assert not out.exists()


# -- bad configs ------------------------------------------------------------------------------
RG = {"name": "rg", "kind": "radius_of_gyration", "bounds": [0.15, 0.35]}
LOCK = {"kind": "lock_number", "value": 10.1, "tolerance": 0.01}


def _bad(mutate):
    data = config([dict(RG)], [dict(LOCK)])
    mutate(data)
    return data


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (
            lambda d: d["parameter"][0].update(kind="twist"),
            r"\[\[parameter\]\] #1 \('rg'\) kind: kind = 'twist' is not.*'scale', 'tip_loss'",
        ),
        (
            lambda d: d["parameter"][0].update(bound=[0, 1]),
            r"unknown key 'bound' in \[\[parameter\]\] #1 \('rg'\) \(did you mean 'bounds'\?\);"
            r".*kind, bounds, start, span",
        ),
        (
            lambda d: d["parameter"][0].update(start=0.4),
            r"#1 \('rg'\) start: start = 0\.4 lies outside bounds \[0\.15, 0\.35\]",
        ),
        (lambda d: d["parameter"][0].update(bounds=[0.3, 0.2]), r"lower must be below upper"),
        (lambda d: d["parameter"].append(dict(RG)), r"duplicate parameter name\(s\) \['rg'\]"),
        (
            lambda d: d["parameter"].append(
                {
                    "name": "rg2",
                    "kind": "radius_of_gyration",
                    "span": [0.5, 1.0],
                    "bounds": [0.15, 0.35],
                }
            ),
            r"'rg2'.*changes table torsional_inertia at r/R 0.5-1, as 'rg' does",
        ),
        (
            lambda d: d["parameter"].append(
                {"name": "B", "kind": "tip_loss", "bounds": [0.1, 0.99]}
            ),
            r"B must lie in \(root cutout 0.2, 1\]",
        ),
        (
            lambda d: d["parameter"].append(
                {"name": "s", "kind": "scale", "table": "mass", "bounds": [0.5, 2]}
            ),
            r"a scale needs either span = \[a, b\] or station = r/R",
        ),
        (
            lambda d: d["parameter"].append(
                {
                    "name": "s",
                    "kind": "scale",
                    "table": "chord",
                    "span": [0.5, 1],
                    "bounds": [0.5, 2],
                }
            ),
            r"cfg\.toml: \[\[parameter\]\] #2 \('s'\) table: table = 'chord' is.*'GJ', 'cg_offset'",
        ),
        (
            lambda d: d["parameter"].append(
                {"name": "k", "kind": "pitch_link_stiffness", "bounds": [1.0, 2.0]}
            ),
            r"rigid pitch link; give start = a finite stiffness",
        ),
        (
            lambda d: d["target"][0].update(kind="mass"),
            r"cfg\.toml: \[\[target\]\] #1 kind: kind = 'mass' is not allowed;.*'node', 'response'",
        ),
        (
            lambda d: d["target"][0].pop("tolerance"),
            r"cfg\.toml: \[\[target\]\] #1 missing required key 'tolerance'",
        ),
        (
            lambda d: d["target"].append(
                {"kind": "frequency", "mode": "bending 1", "value": 2.0, "tolerance": 0.1}
            ),
            r"mode = 'bending 1': give a mode label 'rigid flap', 'flap K' or 'torsion K'",
        ),
        (
            lambda d: d["target"].append(
                {
                    "kind": "response",
                    "input": "eta_7",
                    "frequency": 3.0,
                    "magnitude": 1e-3,
                    "tolerance": 0.1,
                }
            ),
            r"cfg\.toml: \[\[target\]\] #2 input: input = 'eta_7' is not.*'eta_c', 'eta_s'",
        ),
        (
            lambda d: d["target"].append(
                {
                    "kind": "response",
                    "input": "eta_0",
                    "frequency": 3.0,
                    "flap_span": [0.9, 1.1],
                    "magnitude": 1e-3,
                    "tolerance": 0.1,
                }
            ),
            r"servoflap span 0.9-1.1 lies outside the aerodynamic span",
        ),
        (
            lambda d: d["target"].append(
                {"kind": "response", "input": "theta_0", "frequency": 3.0}
            ),
            r"a response target needs magnitude and/or phase_deg",
        ),
        (
            lambda d: d.update(
                hold={"table": "GJ", "mode": "torsion 1", "frequency": 4.5},
                parameter=[
                    {
                        "name": "g",
                        "kind": "scale",
                        "table": "GJ",
                        "span": [0.042, 1.0],
                        "bounds": [0.5, 2],
                    }
                ],
            ),
            r"\[hold\]: table GJ is rescaled as a whole.*\['g'\]",
        ),
        (
            lambda d: d["calibration"].update(stars=3),
            r"cfg\.toml: unknown key 'stars' in \[calibration\] \(did you mean 'starts' or "
            r"'start'\?\); allowed keys: start, name, notes",
        ),
        (
            lambda d: d.update(tables={}),
            r"cfg\.toml: unknown key 'tables' in \[top level\]; allowed keys:.*prediction, hold",
        ),
        (lambda d: d.pop("start"), r"give the start blade either as start = "),
    ],
    ids=lambda v: None if callable(v) else v[:24],
)
def test_bad_config_errors(mutate, match):
    with pytest.raises(RotorInputError, match=match):
        cfg = calibration_from_dict(_bad(mutate), "cfg.toml")
        calibrate(cfg)  # errors found only against the start blade's model


def test_target_the_start_blade_cannot_produce():
    """'torsion 3' is not among the 5 lowest modes of the start blade: a config error naming
    the target and listing the available modes."""
    data = config([dict(RG)], [{"kind": "frequency", "mode": "torsion 3", "value": 20.0,
                                "tolerance": 0.1}])  # fmt: skip
    with pytest.raises(RotorInputError, match=r"cfg.toml: \[\[target\]\] #1 \('torsion 3 "
                       r"frequency'\): the start blade has no mode 'torsion 3' among its 5 "
                       r"lowest \(rigid flap, flap 1, torsion 1"):  # fmt: skip
        calibrate(calibration_from_dict(data, "cfg.toml"))


def test_load_calibration_errors(tmp_path):
    with pytest.raises(RotorInputError, match=r"calibration config .*nope.toml.*: no such file"):
        load_calibration(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[calibration\n")
    with pytest.raises(RotorInputError, match=r"bad.toml: not valid TOML"):
        load_calibration(bad)
    rel = tmp_path / "rel.toml"
    rel.write_text('[calibration]\nstart = "missing-rotor.toml"\n')
    with pytest.raises(RotorInputError, match=r"start = 'missing-rotor.toml': not a built-in"):
        load_calibration(rel)


def test_main_cli_in_process(tmp_path, capsys):
    """``python -m hhc.models.calibrate CONFIG --json -o FILE``: exit 0, JSON report, file
    written; a bad config exits 2 with 'hhc calibrate: error:'."""
    cfg = tmp_path / "c.toml"
    rotor_file = tmp_path / "start.toml"
    rotor_file.write_text(resources.files("hhc.models").joinpath("data", "h34.toml").read_text())
    g = hover_response(
        structure(load_rotor(rotor_file).replace(tip_loss=0.97)), (0.6, 0.8), "eta_0"
    )
    cfg.write_text(
        '[calibration]\nstart = "start.toml"\nn_modes = 4\nn_elements = 12\nstarts = 1\n'
        'screen = 4\n[[parameter]]\nname = "B"\nkind = "tip_loss"\nbounds = [0.95, 0.99]\n'
        f'start = 0.99\n[[target]]\nkind = "response"\ninput = "eta_0"\nfrequency = 3.0\n'
        f"magnitude = {abs(g)!r}\ntolerance = 0.02\n"
    )
    out = tmp_path / "fit.toml"
    assert main(["calibrate", str(cfg), "--json", "-o", str(out)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["met"] and report["config"] == "c.toml"
    assert len(report["config_sha256"]) == 64
    assert load_rotor(out).name == "H-34"
    cfg.write_text('[calibration]\nstart = "h34"\n')
    assert main(["calibrate", str(cfg)]) == 2
    assert "hhc: error:" in capsys.readouterr().err
    assert main(["calibrate", str(cfg), "-o", "rotor.txt"]) == 2
    assert "ends in .toml" in capsys.readouterr().err


# -- the shipped model CH-47 -------------------------------------------------------------------
THESIS_HOVER_3P = {  # (C_T/sigma) per degree at 3/rev, hover (thesis Sec. 3, model-targets.md)
    "theta_0": 2.18e-3,
    (0.4, 0.6): 2.05e-3,
    (0.6, 0.8): 3.36e-3,
    (0.8, 1.0): 1.70e-3,
}


@pytest.fixture(scope="module")
def ch47():
    return rotor_structure("ch47-model")


def test_shipped_ch47_reproduces_thesis_hover_authority(ch47):
    """Issue 8 acceptance: each of the four hover 3/rev authorities within x1.10 of the thesis;
    the 0.6-0.8 R flap above root pitch and 'much more effective' than the 0.8-1.0 R flap
    (thesis conclusion: ratio above 1.5; the thesis's own ratio is 1.98)."""
    spans = [(0.4, 0.6), (0.6, 0.8), (0.8, 1.0)]
    m = build_model(ch47, FlightCondition(0.0), flaps=spans)
    g = m.frequency_response(np.array([3.0]))[0, 3]
    got = {"theta_0": abs(g[0]), **{s: abs(g[3 + 3 * k]) for k, s in enumerate(spans)}}
    for key, want in THESIS_HOVER_3P.items():
        assert 1 / 1.10 <= got[key] / want <= 1.10, (key, got[key], want)
    assert got[(0.6, 0.8)] > got["theta_0"]
    assert got[(0.6, 0.8)] / got[(0.8, 1.0)] > 1.5


def test_shipped_ch47_servoflap_reversal(ch47):
    """Aileron reversal of the 0.6-0.8 R flap (thesis: thrust about 180 deg from the flap input
    above the lowest frequencies): statically C_T/eta_0 < 0 (nose-down twist), and at 3/rev
    within 30 deg of 180 deg."""
    m = build_model(ch47, FlightCondition(0.0), flaps=[(0.6, 0.8)])
    g0, g3 = m.G_eta([0.0, 3.0])
    assert g0.real < 0
    assert abs(abs(math.degrees(np.angle(g3))) - 180.0) < 30.0


def test_shipped_ch47_properties_inside_documented_bounds():
    """The bounds the calibration config documents: radius of gyration 0.15-0.35 c at every
    station, cg within +-0.05 c of the pitch axis, B in 0.95-0.99; the Lock number 10.10 and
    the solidity 0.0849 of thesis Table 3.1 (0.05 %, 0.5 %)."""
    p = load_rotor("ch47-model")
    c = p.chord * p.radius
    i_cg = p.tables["torsional_inertia"]
    k = np.sqrt(i_cg.values / p.tables["mass"](i_cg.stations)) / c
    assert np.all((k >= 0.15 - 1e-9) & (k <= 0.35 + 1e-9)), k
    assert np.all(np.abs(p.tables["cg_offset"].values) <= 0.05 * c * (1 + 1e-9))
    assert 0.95 <= p.tip_loss <= 0.99
    assert p.lock_number == pytest.approx(10.10, rel=5e-4)
    assert p.solidity == pytest.approx(0.0849, rel=5e-3)


def test_shipped_ch47_meets_its_config_and_records_it():
    """The shipped rotor meets every target of the shipped config, and its header records that
    config's SHA-256 (the file was produced from the config checked in beside it)."""
    cfg = load_calibration(CONFIG)
    shipped = load_rotor("ch47-model")
    results = evaluate_targets(cfg, shipped)
    assert [t.target.name for t in results if not t.met] == []
    text = resources.files("hhc.models").joinpath("data", "ch47-model.toml").read_text()
    assert f"sha256 {cfg.sha256}" in text
    assert tomllib.loads(text)["rotor"]["name"] == "model CH-47"


def _response(**keys) -> dict:
    return {"kind": "response", "input": "eta_0", "frequency": 3.0, **keys}


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (
            lambda d: d["parameter"].append(
                {"name": "k", "kind": "knot", "table": "EI", "station": 1.5, "bounds": [1, 2]}
            ),
            r"\[\[parameter\]\] #2 \('k'\) station: station = 1\.5 must lie in \[0\.042",
        ),
        (
            lambda d: d["parameter"][0].update(bounds=[-1.0, 0.3]),
            r"#1 \('rg'\) bounds: bounds = \[-1\.0, 0\.3\]: a radius_of_gyration .* positive",
        ),
        (lambda d: d["parameter"][0].update(name=""), r"#1 name: name = '' must be a non-empty"),
        (lambda d: d.update(parameter=[]), r"cfg\.toml: \[\[parameter\]\]: declare at least one"),
        (
            lambda d: d["parameter"].extend(
                [{"name": f"B{i}", "kind": "tip_loss", "bounds": [0.95, 0.99]} for i in (1, 2)]
            ),
            r"\[\[parameter\]\]: tip_loss may be declared once",
        ),
        (lambda d: d["target"].append(dict(LOCK)), r"duplicate target name\(s\) \['Lock number'\]"),
        (
            lambda d: d["target"].append(
                _response(input="theta_0", flap_span=[0.6, 0.8], magnitude=1e-3, tolerance=0.1)
            ),
            r"\[\[target\]\] #2 flap_span: flap_span applies to servoflap inputs \(eta_\*\) only",
        ),
        (
            lambda d: d["target"].append(_response(magnitude=1e-3)),
            r"#2 tolerance: magnitude needs a relative tolerance",
        ),
        (
            lambda d: d["target"].append(
                _response(phase_deg=180.0, phase_tolerance_deg=30.0, tolerance=0.1)
            ),
            r"#2 tolerance: tolerance applies to magnitude; use phase_tolerance_deg",
        ),
        (
            lambda d: d["target"].append(_response(phase_deg=180.0)),
            r"#2 phase_tolerance_deg: phase_deg needs phase_tolerance_deg",
        ),
        (
            lambda d: d["target"].append(
                _response(magnitude=1e-3, tolerance=0.1, phase_tolerance_deg=30.0)
            ),
            r"#2 phase_tolerance_deg: phase_tolerance_deg needs phase_deg",
        ),
        (
            lambda d: d["prediction"].append({"input": "eta_0", "frequency": 3.0, "mu": 1.5}),
            r"\[\[prediction\]\] #1 mu: mu = 1\.5 is outside the allowed range \[0, 1\]",
        ),
    ],
    ids=[
        "station-past-tip",
        "log-bounds-negative",
        "empty-name",
        "no-parameters",
        "tip-loss-twice",
        "duplicate-targets",
        "flap-span-theta",
        "magnitude-no-tolerance",
        "tolerance-no-magnitude",
        "phase-no-tolerance",
        "phase-tolerance-no-phase",
        "prediction-mu",
    ],
)
def test_bad_config_key_combinations(mutate, match):
    """The checks across keys of one table (a response's magnitude / phase pairs, a knot's
    station within the start blade's span, log-scaled bounds) and across tables: the message
    names the file, the table (with its index and name) and the key."""
    with pytest.raises(RotorInputError, match=match):
        calibration_from_dict(_bad(mutate), "cfg.toml")
