"""A ``[[servoflap]]`` table without ``lift`` / ``moment`` takes them from the flap's geometry
(issue 19): thin-airfoil flap theory, checked here against Glauert's closed form for a plain
flap (Glauert, "The Elements of Aerofoil and Airscrew Theory", Ch. 8; Abbott & von Doenhoff,
"Theory of Wing Sections", Sec. 4.6), written independently of ``hhc.models.flap_aero``:
with the hinge at x_h = 1 - E and cos(theta_h) = 1 - 2 x_h,

    c_l_eta = 2 (pi - theta_h) + 2 sin(theta_h),
    c_m_eta (quarter chord) = -1/2 sin(theta_h) (1 - cos(theta_h)),

and n-bar = c_l_eta / a, p-bar = c_m_eta / a.  The flap mass defaults are the uniform plate
stated in the key's description; the explicit values override them.
"""

from __future__ import annotations

import copy
import math
import tomllib
from importlib import resources

import numpy as np
import pytest

from hhc.models import build_model, load_rotor, rotor_file_text, rotor_from_dict
from hhc.models.actuator_loads import SI_SCALE, default_flap_mass
from hhc.models.flap_aero import flap_section_aero, servoflap_coefficients


def glauert(chord_fraction: float, lift_slope: float) -> tuple[float, float]:
    """(n-bar, p-bar) of a plain flap, thin-airfoil closed form (module docstring)."""
    th = math.acos(1.0 - 2.0 * (1.0 - chord_fraction))
    cl = 2.0 * (math.pi - th) + 2.0 * math.sin(th)
    cm = -0.5 * math.sin(th) * (1.0 - math.cos(th))
    return cl / lift_slope, cm / lift_slope


def _data(name: str = "ch47-model") -> dict:
    text = resources.files("hhc.models").joinpath("data", f"{name}.toml").read_text()
    return tomllib.loads(text)


def _without(data: dict, *keys: str, **extra) -> dict:
    d = copy.deepcopy(data)
    for f in d["servoflap"]:
        for k in keys:
            f.pop(k, None)
        f.update(extra)
    return d


@pytest.mark.parametrize("name", ["ch47-model", "h34"])
@pytest.mark.parametrize("chord_fraction", [0.1, 0.2, 0.3, 0.4])
def test_file_without_lift_and_moment_uses_thin_airfoil(name, chord_fraction):
    data = _without(_data(name), "lift", "moment", chord_fraction=chord_fraction)
    rotor = rotor_from_dict(data, "geometry.toml")
    a = rotor.lift_slope
    n_ref, p_ref = glauert(chord_fraction, a)
    for f in rotor.servoflaps:
        # closed form vs the Theodorsen-function implementation: round-off only
        assert f.lift == pytest.approx(n_ref, rel=1e-12)
        assert f.moment == pytest.approx(p_ref, rel=1e-12)
        assert (f.lift, f.moment) == servoflap_coefficients(chord_fraction, a)


def test_thesis_flap_values():
    """The 20 % chord flap with a = 7.64 (the model CH-47 file): n-bar 0.452 (thesis 0.461) and
    p-bar -0.0838 (thesis -0.084), the issue's figures; within 2.5 % of the thesis."""
    rotor = rotor_from_dict(_without(_data(), "lift", "moment"), "geometry.toml")
    f = rotor.servoflaps[0]
    assert rotor.lift_slope == 7.64
    assert f.lift == pytest.approx(0.461, rel=0.025)
    assert f.moment == pytest.approx(-0.084, rel=0.025)
    assert round(f.lift, 3) == 0.452 and round(f.moment, 4) == -0.0838


def test_effectiveness_scales_only_the_absent_values():
    data = _data()
    stated = data["servoflap"][0]
    rotor = rotor_from_dict(_without(data, "moment", effectiveness=0.8), "geometry.toml")
    f = rotor.servoflaps[0]
    n_ref, p_ref = glauert(stated.get("chord_fraction", 0.2), rotor.lift_slope)
    assert f.lift == stated["lift"]  # stated: kept exactly
    assert f.moment == pytest.approx(0.8 * p_ref, rel=1e-12)
    assert f.effectiveness == 0.8


def test_stated_values_give_todays_model_exactly():
    """A file that states lift and moment builds the same model as before: the built-in rotor
    and a copy that adds the new keys at their defaults have identical matrices."""
    data = _data()
    stated = load_rotor("ch47-model")
    extra = _without(data, effectiveness=1.0)
    same = rotor_from_dict(extra, "extra.toml")
    assert same.servoflaps[0].lift == stated.servoflaps[0].lift
    a, b = build_model(stated), build_model(same)
    assert np.array_equal(a.A, b.A) and np.array_equal(a.B, b.B)


def test_geometry_file_model_equals_explicit_values():
    """Leaving lift / moment out is the same as writing the thin-airfoil numbers in."""
    data = _data()
    geo = rotor_from_dict(_without(data, "lift", "moment"), "geometry.toml")
    n, p = geo.servoflaps[0].lift, geo.servoflaps[0].moment
    explicit = rotor_from_dict(_without(data, lift=n, moment=p), "explicit.toml")
    a, b = build_model(geo), build_model(explicit)
    assert np.array_equal(a.A, b.A) and np.array_equal(a.B, b.B)
    # the written file states them (to the writer's 8 significant digits)
    again = rotor_from_dict(tomllib.loads(rotor_file_text(geo)), "again.toml").servoflaps[0]
    assert again.lift == pytest.approx(n, rel=1e-7) and again.moment == pytest.approx(p, rel=1e-7)


@pytest.mark.parametrize("name", ["ch47-model", "h34"])
def test_default_flap_mass_is_the_stated_assumption(name):
    """Without mass keys, the flap's mass properties are the uniform plate of
    :func:`default_flap_mass` (converted to SI)."""
    rotor = load_rotor(name)
    f = rotor.servoflaps[0]
    s = SI_SCALE[rotor.units]
    m, sm, i = rotor.flap_mass(f)
    ref = default_flap_mass(rotor, f)
    assert m * s["mass"] / s["length"] == pytest.approx(ref.mass, rel=1e-12)
    assert sm * s["mass"] == pytest.approx(ref.static_moment, rel=1e-12)
    assert i * s["mass"] * s["length"] == pytest.approx(ref.inertia, rel=1e-12)
    # uniform plate: I_f m_f / S_f^2 = (c^2/3) / (c^2/4) = 4/3
    assert i * m / sm**2 == pytest.approx(4.0 / 3.0, rel=1e-12)


def test_stated_flap_mass_and_hinge_moment_are_kept():
    data = _without(
        _data(), mass_per_span=0.02, static_moment=0.0, inertia=1e-4, hinge_moment=-0.01
    )
    rotor = rotor_from_dict(data, "mass.toml")
    f = rotor.servoflaps[0]
    assert rotor.flap_mass(f) == (0.02, 0.0, 1e-4)  # a mass-balanced flap
    assert f.hinge_moment == -0.01
    # the aerodynamics of the flap itself are unchanged by an explicit hinge moment
    assert f.lift == _data()["servoflap"][0]["lift"]
    assert flap_section_aero(f.chord_fraction).hinge_eta != -0.01 * rotor.lift_slope
