"""``[rotor] torsion_terms = "complete"``: the propeller moment and the centrifugal cg-offset
coupling the thesis's torsion equation leaves out (hhc.models.fem.element_matrices).

Independent references:

* a uniform blade with the cg on the pitch axis: the propeller moment adds exactly Omega^2 to
  every torsion eigenvalue (omega_theta^2 = omega_theta,NR^2 + Omega^2 for a thin section, the
  classical result, e.g. Johnson, Helicopter Theory, Sec. 9.4 / Bielawa, Rotary Wing Structural
  Dynamics, Ch. 4), and the non-rotating clamped-free torsion frequencies are
  ((2k - 1) pi / 2)^2 GJ / (I L^2);
* a blade hinged at the shaft (e = 0) with a cg offset: the rigid flapping w = r beta is an exact
  1/rev mode only when both halves of the pitch-flap coupling are present (Johnson's
  "beta'' + beta" term: the inertial -m x_cg w'' and the centrifugal -m x_cg r w'); with the
  thesis's inertial half alone it is not;
* the static twist of a uniform rotating blade under a rigid root pitch theta_r, from the
  torsion equation GJ phi'' - I (phi + theta_r) = 0, phi(e) = 0, phi'(1) = 0:
  theta_r + phi = theta_r cosh(kappa (1 - r)) / cosh(kappa (1 - e)), kappa^2 = I / GJ.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hhc._files import parse_toml
from hhc.errors import RotorInputError
from hhc.models import NondimensionalBlade, blade_modes, build_model, load_rotor
from hhc.models.fem import DOF_PER_NODE, constrained_blade
from hhc.models.properties import rotor_file_text, rotor_from_dict


def blade(r, mass, inertia, EI, GJ, xcg, *, complete, k_theta=math.inf):
    r = np.asarray(r, dtype=float)

    def tab(v):
        return np.broadcast_to(np.asarray(v, dtype=float), r.shape).copy()

    return NondimensionalBlade(
        r,
        tab(mass),
        tab(inertia),
        tab(EI),
        tab(GJ),
        tab(xcg),
        k_theta,
        0.0,
        float(r[0]),
        r,
        complete_torsion=complete,
    )


UNIFORM = dict(mass=1.0, inertia=2e-3, EI=0.01, GJ=0.02)


def torsion_frequencies_sq(md):
    return np.array([f**2 for f, k in zip(md.frequencies, md.kinds, strict=True) if k == "torsion"])


@pytest.mark.parametrize("hinge", [0.0, 0.05])
def test_propeller_moment_adds_one_per_rev_squared_to_torsion(hinge):
    """Uniform blade, cg on the pitch axis: torsion decouples from flap, and the propeller
    stiffness int I L_theta L_theta^T equals the torsion block of the mass matrix, so every
    torsion eigenvalue moves by exactly Omega^2 = 1 (round-off: 1e-9 on eigenvalues ~25-230).
    The non-rotating clamped-free value (beta_k / L)^2 GJ / I, beta_k = (2k-1) pi/2, L = 1 - e,
    is met to the linear-element (consistent mass) discretization error, which overestimates
    the eigenvalue by (beta_k h / L)^2 / 12 relative for h = L / 40 (1.3e-4 and 1.2e-3 for the
    two modes): the test allows 1.1 times that."""
    r = [hinge, 1.0]
    thesis = blade_modes(blade(r, **UNIFORM, xcg=0.0, complete=False), n_modes=6, n_elements=40)
    full = blade_modes(blade(r, **UNIFORM, xcg=0.0, complete=True), n_modes=6, n_elements=40)
    lt, lf = torsion_frequencies_sq(thesis), torsion_frequencies_sq(full)
    assert lt.size == 2
    np.testing.assert_allclose(lf - lt, 1.0, rtol=0, atol=1e-9)
    L = 1.0 - hinge
    beta = (2 * np.arange(1, 3) - 1) * math.pi / 2
    closed = (beta / L) ** 2 * UNIFORM["GJ"] / UNIFORM["inertia"]
    fe_error = (beta / 40) ** 2 / 12
    assert np.all(np.abs(lt / closed - 1.0) < 1.1 * fe_error)
    assert np.all(np.abs((lf - 1.0) / closed - 1.0) < 1.1 * fe_error)
    # flap modes are untouched (cg on the pitch axis: no coupling term)
    flap = [k != "torsion" for k in full.kinds]
    np.testing.assert_allclose(full.frequencies[flap], thesis.frequencies[flap], rtol=1e-12)


@pytest.mark.parametrize("xcg", [-0.004, 0.002, 0.005])
def test_cg_offset_keeps_rigid_flap_at_one_per_rev_only_when_complete(xcg):
    """e = 0 and a chordwise cg offset: w = r beta, theta = 0 is an exact 1/rev eigenvector of
    the complete equations (K q = M q row by row), so the rigid-flap frequency is 1 to
    eigen-solver round-off (1e-10, as the x_cg = 0 case of tests/test_modes.py) and the mode has
    no torsion.  The thesis's equations carry only the inertial half of the coupling and move
    the rigid-flap frequency off 1/rev by an amount that grows with x_cg^2 (4e-5 at x_cg = 0.002,
    far above the 1e-10 round-off)."""
    r = [0.0, 1.0]
    full = blade_modes(blade(r, **UNIFORM, xcg=xcg, complete=True), n_modes=4, n_elements=30)
    thesis = blade_modes(blade(r, **UNIFORM, xcg=xcg, complete=False), n_modes=4, n_elements=30)
    assert full.kinds[0] == thesis.kinds[0] == "rigid-flap"
    assert abs(full.frequencies[0] - 1.0) < 1e-10
    shape = full.shapes[:, 0]
    theta = shape[0::DOF_PER_NODE]
    w = shape[1::DOF_PER_NODE]
    assert np.max(np.abs(theta)) < 1e-8 * np.max(np.abs(w))
    np.testing.assert_allclose(w / w[-1], full.fe.mesh.nodes / full.fe.mesh.nodes[-1], atol=1e-9)
    assert abs(thesis.frequencies[0] - 1.0) > 1e-5


def test_stiffness_stays_symmetric_and_thesis_matrices_unchanged():
    """The added terms come from a potential energy, so K stays symmetric; with the thesis's
    terms the matrices are bit-for-bit those of a blade without the option."""
    b = blade([0.04, 0.5, 1.0], [1.6, 1.2, 1.0], [2e-3, 1.5e-3, 1.2e-3], [0.012, 0.008, 0.006],
              [0.06, 0.05, 0.04], [0.003, 0.0, -0.004], complete=True)  # fmt: skip
    fe = constrained_blade(b, 30)
    np.testing.assert_allclose(fe.K, fe.K.T, rtol=0, atol=1e-14 * np.abs(fe.K).max())
    thesis = constrained_blade(dataclasses.replace(b, complete_torsion=False), 30)
    plain = constrained_blade(dataclasses.replace(b, complete_torsion=False), 30)
    assert np.array_equal(thesis.K, plain.K) and np.array_equal(thesis.M, fe.M)
    # the rigid pitch rotation strains nothing with the thesis's terms
    modes = blade_modes(dataclasses.replace(b, complete_torsion=False), n_modes=6, n_elements=30)
    assert modes.K_L0 is None


@pytest.mark.parametrize("hinge", [0.0, 0.05])
def test_static_twist_under_root_pitch_matches_closed_form(hinge):
    """Rigid root pitch theta_r on a uniform rotating blade (cg on the axis), in vacuo and
    static: the propeller moment untwists the blade, theta_r + phi = theta_r cosh(kappa (1-r)) /
    cosh(kappa (1-e)).  Finite elements (linear theta, 80 elements): nodal values superconverge;
    1e-5 relative to theta_r.  Also the modal route: K_LL a = -K_L0 theta_r with the torsion
    modes (mode displacement, 12 modes: the truncation error, measured 3e-4, is below 1e-3)."""
    GJ, inertia = 0.002, 2e-3  # kappa = 1: a visible untwist (tip 0.65 theta_r at e = 0)
    b = blade([hinge, 1.0], 1.0, inertia, 0.01, GJ, 0.0, complete=True)
    fe = constrained_blade(b, 80)
    q0 = np.zeros(fe.n_full)
    q0[0::DOF_PER_NODE] = 1.0
    u = np.zeros(fe.n_full)
    u[fe.free] = np.linalg.solve(fe.K, -(fe.K_full @ q0)[fe.free])
    r = fe.mesh.nodes
    kappa = math.sqrt(inertia / GJ)
    exact = np.cosh(kappa * (1.0 - r)) / math.cosh(kappa * (1.0 - hinge))
    np.testing.assert_allclose(1.0 + u[0::DOF_PER_NODE], exact, atol=1e-5)
    modes = blade_modes(b, n_modes=12, n_elements=80)
    a = np.linalg.solve(modes.K_LL, -modes.K_L0)
    twist = 1.0 + (modes.shapes @ a)[0::DOF_PER_NODE]
    np.testing.assert_allclose(twist, exact, atol=1e-3)


def test_rotor_file_option_round_trip_and_refusal():
    """The option reads, writes and reads back; a bad value names the key and the choices."""
    props = dataclasses.replace(load_rotor("ch47-model"), torsion_terms="complete")
    text = rotor_file_text(props)
    assert 'torsion_terms = "complete"' in text
    back = rotor_from_dict(parse_toml(text, "written"), "written")
    assert back.torsion_terms == "complete"
    data = parse_toml(text.replace('"complete"', '"full"'), "bad")
    with pytest.raises(RotorInputError, match=r"torsion_terms.*thesis.*complete"):
        rotor_from_dict(data, "bad")


def test_complete_torsion_rotor_model_is_stable_and_shifts_torsion():
    """The built-in model CH-47 with the complete terms: a stable LTI model at mu 0-0.4.  With
    its cg moved onto the pitch axis flap and torsion decouple, and the propeller stiffness
    int I theta^2 equals the torsion kinetic energy for ANY spanwise distribution, so each
    torsion eigenvalue moves by exactly 1 (per rev)^2 (1e-9); with the calibrated cg offsets
    the centrifugal coupling also pushes the first torsion mode (4.50/rev) and the second
    elastic flap mode (4.73/rev) apart."""
    base = load_rotor("ch47-model")
    full = dataclasses.replace(base, torsion_terms="complete")
    for mu in (0.0, 0.2, 0.4):
        assert np.max(build_model(full, flight=mu).eigenvalues().real) < 0.0
    from hhc.models import rotor_structure

    cg = base.tables["cg_offset"]
    on_axis = dataclasses.replace(
        base, tables={**base.tables, "cg_offset": dataclasses.replace(cg, values=0 * cg.values)}
    )

    def torsion_sq(props):
        md = rotor_structure(props).modes
        return np.array(
            [f**2 for f, k in zip(md.frequencies, md.kinds, strict=True) if k == "torsion"]
        )

    shift = torsion_sq(dataclasses.replace(on_axis, torsion_terms="complete")) - torsion_sq(on_axis)
    np.testing.assert_allclose(shift, 1.0, rtol=0, atol=1e-9)
    md_t, md_c = rotor_structure(base).modes, rotor_structure(full).modes
    assert md_t.kinds[2:4] == md_c.kinds[2:4] == ("torsion", "flap")
    gap_t = md_t.frequencies[3] - md_t.frequencies[2]
    gap_c = md_c.frequencies[3] - md_c.frequencies[2]
    assert gap_c > 1.5 * gap_t


@pytest.fixture(scope="module")
def complete_structure():
    from hhc.models import rotor_structure

    return rotor_structure("ch47-model-complete", n_modes=5)


def test_periodic_rotor_carries_the_pitch_stiffness_coupling(complete_structure):
    """In hover the blade-by-blade periodic rotor is the LTI model exactly, inputs included:
    the rigid-pitch stiffness coupling K_L0 (zero with the thesis's terms) enters both, so
    their N/rev T-matrices agree to round-off (5e-15 relative measured; 1e-12 taken).  With
    K_L0 dropped from the periodic rotor alone the difference is 0.12 (0.17 on the root-pitch
    columns), so the check sees the term."""
    from hhc.analysis.lti_error import lti_error

    row = lti_error(complete_structure, [0.0])[0]
    assert row["rel_frobenius"] < 1e-12


@pytest.mark.parametrize("mu", [0.2, 0.4])
def test_complete_torsion_periodic_rotor_is_stable(complete_structure, mu):
    """Floquet multipliers of the periodic rotor inside the unit circle at mu 0.2 and 0.4."""
    from hhc.models import FlightCondition
    from hhc.models.ltp import floquet_multipliers

    fr = floquet_multipliers(complete_structure, FlightCondition(mu))
    assert fr.least_damped_exponent < 0.0
