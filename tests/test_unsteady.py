"""Unsteady section aerodynamics (issue 22, part 1): lift deficiency, Wagner response, and a
pitching, plunging and flapped section against Theodorsen's theory.

The references are in tests/reference/theodorsen.py: C(k) from Hankel functions, Wagner's
function by the inverse transform of C(k), and the section loads of a flapped thin airfoil from
Glauert's series, the non-circulatory potential and the wake's Kutta correction (no
T-function appears there, so agreement also checks the model's T-function formulas).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from hhc.errors import RotorInputError
from hhc.models.properties import load_rotor
from hhc.models.unsteady import (
    DEFICIENCIES,
    FIT4,
    JONES,
    SECTION_MODELS,
    FiniteStateDeficiency,
    SectionAirfoil,
    reduced_frequency,
    section_model,
    theodorsen_functions,
)

sys.path.insert(0, str(Path(__file__).resolve().parent))
from reference.theodorsen import (  # noqa: E402
    flap_section_loads,
    jones_wagner,
    pitch_plunge_loads,
    theodorsen_c,
    wagner,
)

K_CHECK = (0.1, 0.3, 1.0)
AXES = {"quarter-chord": -0.5, "aft": 0.2}
# the reference's Glauert and apparent-mass series stop after N terms; the hinge makes the
# downwash discontinuous, so its flap loads converge like 1/N^2 (2e-6 at N = 300, measured by
# test_reference_series_converge); loads are O(1-10) per rho U^2 b
N_TERMS = 300
REF_TOL = 1e-5


# -- the lift deficiency --------------------------------------------------------------------
def test_theodorsen_c_published_values_and_limits():
    """C(k) from Hankel functions against Theodorsen's tabulated F + iG (as reproduced in
    Bisplinghoff, Ashley & Halfman, *Aeroelasticity*, 1955, Ch. 5: F(0.1) = 0.832,
    G(0.1) = -0.172, F(1) = 0.539, G(1) = -0.100), C(0) = 1, and the large-k expansion
    C = 1/2 - i/(8k) + O(1/k^2) of the Hankel functions."""
    C = theodorsen_c([0.0, 0.1, 1.0])
    assert C[0] == 1.0
    # three published digits: each part within half a unit of the last digit
    for got, (F, G) in zip(C[1:], ((0.832, -0.172), (0.539, -0.100)), strict=True):
        assert got.real == pytest.approx(F, abs=5e-4)
        assert got.imag == pytest.approx(G, abs=5e-4)
    for k in (50.0, 200.0):
        assert theodorsen_c(k)[0] == pytest.approx(0.5 - 1j / (8 * k), abs=2 / k**2)


# measured maxima over 0 <= k <= 2: |C_fs - C|, its location, the phase error [deg], and the
# indicial response's distance from the exact Wagner function (s in 0-200)
DEFICIENCY_FACTS = {
    "jones": {"k_max": (0.35, 0.45), "phase": 1.4, "wagner": 0.01},
    "fit4": {"k_max": (0.0, 0.01), "phase": 0.15, "wagner": 0.001},
}


@pytest.mark.parametrize("name", DEFICIENCY_FACTS)
def test_deficiency_error_over_k_range(name):
    """The stated approximation error over 0 <= k <= 2 is the true maximum (to 2 %), at the
    stated place, with the stated phase error; C(0) = 1 and C(inf) = 1/2 exactly."""
    d, facts = DEFICIENCIES[name], DEFICIENCY_FACTS[name]
    k = np.linspace(0.0, 2.0, 2001)
    exact = theodorsen_c(k)
    err = np.abs(d(k) - exact)
    assert err.max() <= d.max_error
    assert err.max() >= 0.98 * d.max_error
    lo, hi = facts["k_max"]
    assert lo <= k[err.argmax()] <= hi
    phase = np.degrees(np.abs(np.angle(d(k)) - np.angle(exact)))
    assert phase.max() < facts["phase"]
    assert d(0.0) == pytest.approx(1.0, abs=1e-15)
    assert d.A0 == pytest.approx(0.5, abs=1e-15)
    assert all(a > 0 for a in d.A)  # monotonic indicial response


def test_wagner_reference_two_inverse_forms_agree_and_start_at_one_half():
    """The two inverse transforms of C(k) (real and imaginary part) give the same phi(s), which
    starts at 1/2 with slope 1/8 (the large-k expansion of C) and rises towards 1."""
    for s in (0.5, 2.0, 10.0, 50.0):
        assert wagner(s, "sin") == pytest.approx(wagner(s, "cos"), abs=1e-8)
    s = 0.01
    assert wagner(s) == pytest.approx(0.5 + s / 8, abs=0.1 * s / 8)
    values = [wagner(s) for s in (1.0, 5.0, 20.0, 100.0)]
    assert all(np.diff(values) > 0) and 0.98 < values[-1] < 1.0
    # Garrick's approximation (s + 2) / (s + 4) is within 2.5 % of the exact function
    for s in (1.0, 5.0, 20.0):
        assert wagner(s) == pytest.approx((s + 2) / (s + 4), rel=0.025)


def test_indicial_response_of_the_realization_is_jones_wagner_function():
    """The state-space deficiency's response to a unit step of Q, integrated exactly (matrix
    exponential), is Jones' 1 - 0.165 e^{-0.0455 s} - 0.335 e^{-0.3 s} (1e-12)."""
    s = np.array([0.0, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0])
    step = _step_response(JONES, s)
    np.testing.assert_allclose(step, jones_wagner(s), atol=1e-12)
    np.testing.assert_allclose(step, JONES.indicial(s), atol=1e-12)


@pytest.mark.parametrize("name", DEFICIENCY_FACTS)
def test_indicial_response_against_the_exact_wagner_function(name):
    """Each realization's step response is within its stated distance of Wagner's function
    (the inverse transform of C(k)), from s = 0 (where both are 1/2) to s = 200."""
    d = DEFICIENCIES[name]
    s = np.array([0.0, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 85.0, 200.0])
    step = _step_response(d, s)
    np.testing.assert_allclose(step, d.indicial(s), atol=1e-12)
    exact = np.array([0.5] + [wagner(x) for x in s[1:]])
    assert np.max(np.abs(step - exact)) < DEFICIENCY_FACTS[name]["wagner"]


def _step_response(d, s):
    A, B, C, D = d.realization()
    n = A.shape[0]
    out = []
    for si in s:
        # x(s) = int_0^s e^{A tau} B dtau via the augmented exponential
        aug = np.zeros((n + 1, n + 1))
        aug[:n, :n], aug[:n, n:] = A, B
        x = scipy.linalg.expm(aug * si)[:n, n]
        out.append((C @ x + D[:, 0])[0])
    return np.array(out)


# -- the section model against Theodorsen ----------------------------------------------------
@pytest.fixture(scope="module")
def reference_loads():
    """Reference loads per (axis, k): exact C, Jones' C, C = 1 and C = 0."""
    out = {}
    c = SectionAirfoil().hinge
    for name, a in AXES.items():
        for k in K_CHECK:
            out[name, k] = {
                "exact": flap_section_loads(k, a, c, n_terms=N_TERMS),
                "jones": flap_section_loads(k, a, c, n_terms=N_TERMS, C=JONES(k)[()]),
                "one": flap_section_loads(k, a, c, n_terms=N_TERMS, C=1.0),
                "zero": flap_section_loads(k, a, c, n_terms=N_TERMS, C=0.0),
            }
    return out


@pytest.mark.parametrize("k", K_CHECK)
@pytest.mark.parametrize("axis", AXES, ids=list(AXES))
def test_section_reproduces_theodorsen_to_the_approximation_error(reference_loads, axis, k):
    """Lift, pitch moment and flap hinge moment of a pitching, plunging and flapped section
    (20 % chord flap) equal the thin-airfoil loads: exactly (to the reference's series error)
    with Jones' C in the reference, and with Theodorsen's exact C within the deficiency's stated
    error times the circulatory load (the loads are affine in C: circulatory = ref(1) - ref(0))."""
    ref = reference_loads[axis, k]
    model = section_model(SectionAirfoil(pitch_axis=AXES[axis]))
    G = model.motion_response(k)[0]
    np.testing.assert_allclose(G, ref["jones"], atol=REF_TOL, rtol=0)
    circulatory = np.abs(ref["one"] - ref["zero"])
    excess = np.abs(G - ref["exact"]) - JONES.max_error * circulatory
    assert np.all(excess <= REF_TOL)
    # and the deficiency matters there: the loads differ from C = 1 by more than that error
    assert np.max(np.abs(G - ref["one"])) > 10 * REF_TOL


@pytest.mark.parametrize("k", K_CHECK)
@pytest.mark.parametrize("axis", AXES, ids=list(AXES))
def test_four_state_section_is_ten_times_closer(reference_loads, axis, k):
    """With the four-state fit the section is within FIT4's stated error times the circulatory
    load of Theodorsen's (and exactly the affine reference with C = FIT4(k))."""
    ref = reference_loads[axis, k]
    G = section_model(SectionAirfoil(pitch_axis=AXES[axis]), deficiency=FIT4).motion_response(k)
    affine = ref["zero"] + FIT4(k)[()] * (ref["one"] - ref["zero"])
    np.testing.assert_allclose(G[0], affine, atol=REF_TOL, rtol=0)
    excess = np.abs(G[0] - ref["exact"]) - FIT4.max_error * np.abs(ref["one"] - ref["zero"])
    assert np.all(excess <= REF_TOL)
    assert section_model(deficiency=FIT4).n_states == 4


@pytest.mark.parametrize("k", K_CHECK)
def test_apparent_mass_option_is_theodorsen_with_unit_deficiency(reference_loads, k):
    """``apparent-mass`` keeps every non-circulatory term and sets C = 1."""
    for name, a in AXES.items():
        G = section_model(SectionAirfoil(pitch_axis=a), model="apparent-mass").motion_response(k)
        np.testing.assert_allclose(G[0], reference_loads[name, k]["one"], atol=REF_TOL, rtol=0)


def test_pitch_and_plunge_columns_equal_textbook_theodorsen():
    """Without the flap the reference is exact (its series stop at n = 2): the model's h and
    alpha columns equal Theodorsen's closed form with Jones' C to rounding."""
    for a in AXES.values():
        model = section_model(SectionAirfoil(pitch_axis=a))
        for k in K_CHECK:
            G = model.motion_response(k)[0]
            np.testing.assert_allclose(
                G[:2, :2], pitch_plunge_loads(k, a, C=JONES(k)[()]), atol=1e-12, rtol=0
            )


def test_reference_series_converge():
    """The reference's flap loads change by less than REF_TOL / 4 when the series double."""
    c = SectionAirfoil().hinge
    for k in (0.0, 1.0):
        lo = flap_section_loads(k, 0.2, c, n_terms=N_TERMS)
        hi = flap_section_loads(k, 0.2, c, n_terms=2 * N_TERMS)
        assert np.max(np.abs(lo - hi)) < REF_TOL / 4


# -- limits ---------------------------------------------------------------------------------
THESIS_SECTIONS = {
    "thin-airfoil": SectionAirfoil(),
    "ch47-model": SectionAirfoil(lift_slope=7.64, flap_lift=0.461, flap_moment=-0.084),
    "h34-aft-axis": SectionAirfoil(
        pitch_axis=-0.3, lift_slope=6.30, flap_lift=0.5, flap_moment=-0.082
    ),
}


@pytest.mark.parametrize("airfoil", THESIS_SECTIONS.values(), ids=list(THESIS_SECTIONS))
def test_zero_frequency_gives_the_quasi_steady_loads_exactly(airfoil):
    """At k = 0 every model gives the thesis's steady loads (Eqs. 2.29, 2.32, per unit span):
    L = 1/2 rho U^2 c a (alpha + nbar eta), M_c/4 = 1/2 rho U^2 c^2 a pbar eta, moved to the
    pitch axis; plunge gives no steady load.  1e-12 (U = 1.7, b = 0.3, rho = 1.2)."""
    U, b, rho = 1.7, 0.3, 1.2
    c = 2 * b
    a_l, nb, pb = airfoil.lift_slope, airfoil.nbar, airfoil.pbar
    arm = (airfoil.pitch_axis + 0.5) * b  # quarter chord to the pitch axis (aft positive)
    lift = 0.5 * rho * U**2 * c * a_l * np.array([0.0, 1.0, nb])
    moment = 0.5 * rho * U**2 * c**2 * a_l * np.array([0.0, 0.0, pb]) + arm * lift
    models = {
        m: section_model(airfoil, model=m, speed=U, semichord=b, density=rho)
        for m in SECTION_MODELS
    }
    for m in SECTION_MODELS:
        S = models[m].steady()
        np.testing.assert_allclose(S[0], lift, atol=1e-12, rtol=0)
        np.testing.assert_allclose(S[1], moment, atol=1e-12, rtol=0)
        np.testing.assert_allclose(S[2], models["quasi-steady"].steady()[2], atol=1e-12, rtol=0)
    # and the unsteady state space's DC gain is its quasi-steady limit (C(0) = 1)
    G0 = models["unsteady"].motion_response([0.0])[0]
    np.testing.assert_allclose(G0, models["quasi-steady"].steady(), atol=1e-12, rtol=0)


def test_thin_airfoil_steady_flap_loads_match_glauert():
    """The steady flap loads of the thin-airfoil section (T10, T4 + T10, T5 - T4 T10, T12) equal
    Glauert's steady thin-airfoil theory computed by the reference's series (REF_TOL)."""
    af = SectionAirfoil(pitch_axis=0.2)
    ref = flap_section_loads(0.0, af.pitch_axis, af.hinge, n_terms=N_TERMS).real
    np.testing.assert_allclose(section_model(af).steady(), ref, atol=REF_TOL, rtol=0)


def test_quasi_steady_pitch_damping_is_theodorsens_at_the_quarter_chord():
    """The thesis's pitch damping -(a/16) rho U c^3 theta' (Eq. 2.50) is Theodorsen's
    non-circulatory pitch-rate moment about the quarter chord for a = 2 pi, and the thesis
    (quasi-steady) lift has no pitch-rate term, unlike Theodorsen's three-quarter-chord Q."""
    qs = section_model(model="quasi-steady")
    am = section_model(model="apparent-mass")
    i_rate = 4  # alpha_dot
    assert qs.D[1, i_rate] == pytest.approx(-(2 * math.pi / 16) * 2**3, rel=1e-14)
    assert am.D[1, i_rate] == pytest.approx(qs.D[1, i_rate], rel=1e-14)
    assert qs.D[0, i_rate] == 0.0
    assert am.D[0, i_rate] == pytest.approx(math.pi + 2 * math.pi, rel=1e-14)


def test_apparent_mass_matrix_is_symmetric_positive_definite():
    """The acceleration terms are the potential flow's added mass: with generalized forces
    (-L, M, H) conjugate to (h, alpha, eta) the matrix of -d(force)/d(acceleration) is symmetric
    and positive definite (it is the fluid's kinetic energy), for several hinges and axes."""
    for E in (0.1, 0.2, 0.3):
        for a in (-0.5, 0.0, 0.4):
            D = section_model(SectionAirfoil(pitch_axis=a, flap_chord_fraction=E)).D
            acc = [2, 5, 8]
            sign = np.array([-1.0, 1.0, 1.0])[:, None]
            Mass = -(sign * D[:, acc])
            np.testing.assert_allclose(Mass, Mass.T, atol=1e-12)
            assert np.all(np.linalg.eigvalsh(0.5 * (Mass + Mass.T)) > 0)


def test_t_functions_against_their_defining_integrals():
    """T10 / pi is the thin-airfoil flap lift effectiveness (Glauert: c_l_eta = 2 (pi - theta_h
    + sin theta_h) with cos theta_h = -c) and T12 = 2 int_c^1 sqrt((1-X)/(1+X)) (X - c) dX, the
    hinge moment of the flat-plate (Kutta) loading."""
    from scipy import integrate

    for c in (0.2, 0.6, 0.8):
        t = theodorsen_functions(c)
        th = math.acos(-c)
        assert 2 * t.T10 == pytest.approx(2 * (math.pi - th + math.sin(th)), rel=1e-13)
        val, _ = integrate.quad(lambda X, c=c: math.sqrt((1 - X) / (1 + X)) * (X - c), c, 1.0)
        assert t.T12 == pytest.approx(2 * val, rel=1e-9)


# -- the reduced-frequency facts ----------------------------------------------------
def test_ch47_reduced_frequency_and_deficiency_at_3_per_rev():
    """Issue 22: on the model CH-47 at 3/rev, k = 3 c / (2 r) is about 0.18 at 0.75 R and 0.33
    at 0.4 R, where |C(k)| is 0.77 and 0.67 with a phase lag of 14-15 deg."""
    chord = load_rotor("ch47-model").chord
    k75 = reduced_frequency(3, chord, 0.75)
    k40 = reduced_frequency(3, chord, 0.4)
    assert k75 == pytest.approx(0.18, abs=0.005)
    assert k40 == pytest.approx(0.33, abs=0.005)
    C75, C40 = theodorsen_c([k75, k40])
    assert abs(C75) == pytest.approx(0.77, abs=0.005)
    assert abs(C40) == pytest.approx(0.67, abs=0.005)
    for C in (C75, C40):
        assert 14.0 <= -math.degrees(np.angle(C)) <= 15.1
    # Jones' form reproduces them to its stated error
    for k, C in ((k75, C75), (k40, C40)):
        assert abs(JONES(k) - C) <= JONES.max_error


# -- bad input ------------------------------------------------------------------------------
def test_bad_input_names_the_field():
    with pytest.raises(RotorInputError, match="section model = 'viscous'"):
        section_model(model="viscous")
    with pytest.raises(RotorInputError, match="flap_chord_fraction"):
        SectionAirfoil(flap_chord_fraction=1.2)
    with pytest.raises(RotorInputError, match="pitch_axis"):
        SectionAirfoil(pitch_axis=-1.5)
    with pytest.raises(RotorInputError, match="lift_slope"):
        SectionAirfoil(lift_slope=-1.0)
    with pytest.raises(RotorInputError, match="flap hinge c"):
        theodorsen_functions(1.0)
    with pytest.raises(RotorInputError, match="semichord"):
        section_model(semichord=0.0)
    with pytest.raises(RotorInputError, match="same"):
        FiniteStateDeficiency(A=(0.5,), b=(0.1, 0.2))
    with pytest.raises(RotorInputError, match="lift deficiency bad b"):
        FiniteStateDeficiency(A=(0.5,), b=(-0.1,), name="bad")
    with pytest.raises(RotorInputError, match="station r/R"):
        reduced_frequency(3, 0.09, 0.0)
