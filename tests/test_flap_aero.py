"""Servoflap section aerodynamics from geometry (hhc.models.flap_aero) against independent
references: a discrete-vortex thin-airfoil solver written for the test
(tests/reference/lumped_vortex.py), the thesis's XFOIL values (thesis Table 3.1,
../shared/reference/model-targets.md), and limits and symmetries of thin-airfoil theory."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hhc.errors import RotorInputError
from hhc.models.flap_aero import (
    FLAP_LOADS,
    flap_section_aero,
    servoflap_coefficients,
    theodorsen_functions,
)
from tests.reference.lumped_vortex import lumped_vortex_flap, lumped_vortex_rotation_lift

CHORD_FRACTIONS = (0.1, 0.2, 0.3, 0.4)
PITCH_AXES = (0.25, 0.35)


@pytest.mark.parametrize("pitch_axis", PITCH_AXES, ids=lambda x: f"xp{x}")
@pytest.mark.parametrize("chord_fraction", CHORD_FRACTIONS, ids=lambda x: f"E{x}")
def test_steady_coefficients_match_lumped_vortex(chord_fraction, pitch_axis):
    """Lift, moment about the pitch axis and hinge moment, per alpha and per eta, within 1 %
    of the 200-panel lumped-vortex solution (its discretization error is O(1/n): 0.2 % at 200
    panels for these flaps, so 1 % leaves room and still catches a wrong T-function, which
    changes a coefficient by tens of percent).  The moment per alpha about the quarter chord
    is zero in both (the aerodynamic centre): an absolute tolerance of 1e-9 covers it."""
    ref = lumped_vortex_flap(chord_fraction, pitch_axis, panels=200)
    aero = flap_section_aero(chord_fraction, pitch_axis=pitch_axis)
    for i, load in enumerate(FLAP_LOADS):
        np.testing.assert_allclose(
            aero.stiffness[i], ref[load], rtol=0.01, atol=1e-9, err_msg=f"{load} per [alpha, eta]"
        )


def test_lumped_vortex_converges_to_the_closed_form():
    """The oracle itself converges: the flap-lift error falls with the panel count."""
    exact = flap_section_aero(0.2).lift_eta
    errors = [abs(lumped_vortex_flap(0.2, 0.25, n)["lift"][1] - exact) for n in (50, 100, 200)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-3 * exact


def test_thesis_twenty_percent_flap():
    """Issue 19: a 20 % chord flap with a = 7.64 gives n-bar = 0.452 and p-bar = -0.0838; the
    thesis's XFOIL values (Table 3.1, model CH-47) are 0.461 and -0.084: within 2.5 %."""
    aero = flap_section_aero(0.2)
    n_bar, p_bar = aero.n_bar(7.64), aero.p_bar(7.64)
    assert n_bar == pytest.approx(0.452, abs=5e-4)
    assert p_bar == pytest.approx(-0.0838, abs=5e-5)
    assert n_bar == pytest.approx(0.461, rel=0.025)
    assert p_bar == pytest.approx(-0.084, rel=0.025)
    # Glauert's closed forms, theta_h = acos(1 - 2 x_h): c_l_eta = 2 (pi - theta_h + sin theta_h)
    th = math.acos(1.0 - 2.0 * 0.8)
    assert aero.lift_eta == pytest.approx(2.0 * (math.pi - th + math.sin(th)), rel=1e-13)
    assert aero.moment_eta == pytest.approx(-0.5 * math.sin(th) * (1 - math.cos(th)), rel=1e-13)


def test_signs():
    """Flap down: lift up, nose down about the quarter chord, hinge moment pushing it back."""
    aero = flap_section_aero(0.25)
    assert aero.lift_eta > 0 and aero.moment_eta < 0 and aero.hinge_eta < 0
    assert aero.lift_alpha == pytest.approx(2 * math.pi, rel=1e-14)
    assert aero.hinge_alpha < 0


def test_effectiveness_scales_the_flap_angle_terms_only():
    ideal = flap_section_aero(0.2)
    lossy = flap_section_aero(0.2, effectiveness=0.8)
    for name in ("stiffness", "damping", "inertia"):
        a, b = getattr(ideal, name), getattr(lossy, name)
        np.testing.assert_allclose(b[:, 1], 0.8 * a[:, 1], rtol=1e-14)
        np.testing.assert_array_equal(np.delete(b, 1, axis=1), np.delete(a, 1, axis=1))


def test_whole_chord_flap_is_the_plate_pitching_about_its_leading_edge():
    """E = 1 with the pitch axis at the leading edge: the flap angle is the pitch angle and
    the hinge moment is the pitching moment, term by term (stiffness, damping and apparent
    mass): checks every T-function combination, circulatory and not, at c = a = -1."""
    aero = flap_section_aero(1.0, pitch_axis=0.0)
    for name in ("stiffness", "damping", "inertia"):
        m = getattr(aero, name)
        np.testing.assert_allclose(m[:, 1], m[:, 0], rtol=1e-12, atol=1e-14, err_msg=name)
        np.testing.assert_allclose(m[2], m[1], rtol=1e-12, atol=1e-14, err_msg=name)
    # and the plate's own quasi-steady values (Theodorsen with C = 1, a = -1)
    np.testing.assert_allclose(aero.stiffness[:, 0], [2 * math.pi, -0.5 * math.pi, -0.5 * math.pi])


def test_vanishing_flap_has_no_flap_loads():
    """T-functions vanish as the flap chord goes to zero (c -> 1); the flap loads with it."""
    T = theodorsen_functions(1.0, -0.5)
    for k, v in T.items():
        if k != "T14":
            assert v == pytest.approx(0.0, abs=1e-15), k
    small = flap_section_aero(1e-6)
    assert abs(small.lift_eta) < 1e-2 and abs(small.hinge_eta) < 1e-12


def test_apparent_mass_is_symmetric():
    """The noncirculatory loads come from the kinetic energy of the fluid, a quadratic form in
    (h_dot, alpha_dot, beta_dot): the apparent-mass matrix is symmetric.  In these
    coefficients (c_l per rho V^2 b, c_m and c_h per 2 rho V^2 b^2; w_ddot* carries one b
    fewer) that reads: moment per eta_ddot* = hinge per alpha_ddot*, lift per eta_ddot* =
    2 x hinge per w_ddot*, lift per alpha_ddot* = 2 x moment per w_ddot*."""
    for E in CHORD_FRACTIONS:
        for xp in PITCH_AXES:
            m = flap_section_aero(E, pitch_axis=xp).inertia
            assert m[1, 1] == pytest.approx(m[2, 0], rel=1e-12)
            assert m[0, 1] == pytest.approx(2.0 * m[2, 2], rel=1e-12)
            assert m[0, 0] == pytest.approx(2.0 * m[1, 2], rel=1e-12, abs=1e-15)


def test_pitch_damping_matches_the_thesis_term():
    """Quasi-steady pitch damping about the quarter chord: c_m = -(pi/4) c alpha_dot / V, the
    thesis's -gamma cbar^2/16 u_T theta_dot term (Eq. 2.50) with a = 2 pi."""
    aero = flap_section_aero(0.2, pitch_axis=0.25)
    # per alpha_dot* = alpha_dot b / V = (c alpha_dot / V) / 2
    assert aero.damping[1, 0] == pytest.approx(-0.5 * math.pi, rel=1e-14)


def test_moment_transfers_with_the_pitch_axis():
    """Loads that do not depend on the rotation axis (flap angle, plunge) transfer rigidly:
    c_m(x2) = c_m(x1) + (x2 - x1) c_l, and the hinge moment does not change."""
    a1 = flap_section_aero(0.3, pitch_axis=0.2)
    a2 = flap_section_aero(0.3, pitch_axis=0.45)
    for name, cols in (("stiffness", [0, 1]), ("damping", [1, 2]), ("inertia", [1, 2])):
        m1, m2 = getattr(a1, name), getattr(a2, name)
        np.testing.assert_allclose(m2[1, cols], m1[1, cols] + 0.25 * m1[0, cols], atol=1e-13)
        np.testing.assert_allclose(m2[2, cols], m1[2, cols], atol=1e-14)
        np.testing.assert_allclose(m2[0, cols], m1[0, cols], atol=1e-14)


def test_coefficients_of_a_motion():
    aero = flap_section_aero(0.2)
    out = aero.coefficients(alpha=0.01, eta=np.array([0.0, 0.02]), eta_rate=0.1)
    assert out.shape == (3, 2)
    expect = aero.stiffness[:, 0] * 0.01 + aero.stiffness[:, 1] * 0.02 + aero.damping[:, 1] * 0.1
    np.testing.assert_allclose(out[:, 1], expect, rtol=1e-14)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"chord_fraction": 0.0}, "chord_fraction"),
        ({"chord_fraction": 1.2}, "chord_fraction"),
        ({"chord_fraction": float("nan")}, "chord_fraction"),
        ({"chord_fraction": 0.2, "pitch_axis": 0.9}, "pitch_axis"),
        ({"chord_fraction": 0.2, "effectiveness": 0.0}, "effectiveness"),
        ({"chord_fraction": "wide"}, "chord_fraction"),
    ],
)
def test_bad_geometry_is_refused(kwargs, match):
    with pytest.raises(RotorInputError, match=match):
        flap_section_aero(**kwargs)


def test_bad_lift_slope_is_refused():
    with pytest.raises(RotorInputError, match="lift_slope"):
        flap_section_aero(0.2).n_bar(0.0)


def test_servoflap_coefficients_for_a_rotor_file():
    """What a rotor file without lift / moment gets: the thin-airfoil n-bar and p-bar of its
    chord fraction for its lift slope, scaled by the effectiveness."""
    n_bar, p_bar = servoflap_coefficients(0.2, 7.64)
    aero = flap_section_aero(0.2)
    assert (n_bar, p_bar) == (aero.n_bar(7.64), aero.p_bar(7.64))
    n2, p2 = servoflap_coefficients(0.2, 7.64, effectiveness=0.9)
    assert n2 == pytest.approx(0.9 * n_bar, rel=1e-14)
    assert p2 == pytest.approx(0.9 * p_bar, rel=1e-14)


def test_explicit_values_override_the_steady_flap_terms():
    aero = flap_section_aero(0.2)
    over = aero.with_overrides(lift_eta=0.461 * 7.64, hinge_eta=-0.02)
    assert over.lift_eta == pytest.approx(0.461 * 7.64) and over.hinge_eta == -0.02
    assert over.moment_eta == aero.moment_eta
    np.testing.assert_array_equal(over.damping, aero.damping)
    with pytest.raises(RotorInputError, match="hinge_eta"):
        aero.with_overrides(hinge_eta=float("nan"))


@pytest.mark.parametrize("pitch_axis", PITCH_AXES, ids=lambda x: f"xp{x}")
@pytest.mark.parametrize("chord_fraction", CHORD_FRACTIONS, ids=lambda x: f"E{x}")
def test_circulatory_rate_lift_matches_lumped_vortex(chord_fraction, pitch_axis):
    """The quasi-steady circulation of a pitching plate and a rotating flap (the lumped-vortex
    solution with the rotation's extra angle of attack) gives Theodorsen's circulatory lift:
    2 pi (1/2 - a) per alpha_dot b/V and T11 per eta_dot b/V (within 1 % at 200 panels).  The
    rest of the rate terms is apparent mass, checked by the whole-chord limit and symmetry."""
    la, le = lumped_vortex_rotation_lift(chord_fraction, pitch_axis, panels=200)
    a = 2 * pitch_axis - 1
    T = theodorsen_functions(2 * (1 - chord_fraction) - 1, a)
    assert la == pytest.approx(2 * math.pi * (0.5 - a), rel=0.01)
    assert le == pytest.approx(T["T11"], rel=0.01)
    # and it is what flap_section_aero carries beyond the apparent-mass lift
    aero = flap_section_aero(chord_fraction, pitch_axis=pitch_axis)
    assert aero.damping[0, 1] + T["T4"] == pytest.approx(T["T11"], rel=1e-12)
