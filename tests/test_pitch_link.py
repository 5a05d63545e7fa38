"""Pitch-link load: force summation against the modal internal moment (issue 19, "What it must
show": within 1 % at 9 modes for the built-in rotors at N/rev).

The mode-displacement internal moment (PitchLinkLoads.modal) is 1-13 % off at 9 modes and
converges only by ~40 modes (table in hhc.models.actuator_loads's module docstring and in
tests/test_actuator_loads.py::test_pitch_link_methods_converge_as_modes_are_added).  Measured
cause, checked below: the static correction.  The error persists in vacuo (no aerodynamic
torque) and under the servoflap input (no rigid pitch motion), and the propeller moment is in
neither form; adding the static response of the discarded modes to the modal displacement,
computed here from the finite-element matrices, gives the mode-acceleration moment, which
meets the force summation to round-off at 9 modes.

The static collective case in vacuo against the propeller-moment closed form of a rigid blade
is tests/test_actuator_loads.py::test_static_collective_in_vacuo_is_the_propeller_moment; the
mode-acceleration moment is checked to vanish there too (no acceleration, no air).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hhc.models import build_model, rotor_structure
from hhc.models.actuator_loads import SI_SCALE, pitch_link_loads, pitch_link_moment
from hhc.models.blade_motion import blade_response, blade_response_in_vacuo
from hhc.models.fem import assemble

ROTORS = ("ch47-model", "h34")
INPUTS = ("theta_0", "eta_0")


def _scale(props) -> float:
    """I_b Omega^2 in N m: the unit of the nondimensional moments."""
    s = SI_SCALE[props.units]
    return props.blade_inertia * s["mass"] * s["length"] ** 2 * props.omega**2


@pytest.mark.parametrize("inp", INPUTS)
@pytest.mark.parametrize("rotor", ROTORS)
def test_mode_acceleration_meets_force_summation_at_9_modes(rotor, inp):
    """At the default 9 modes and N/rev, in the model (air, dynamic inflow): the
    mode-acceleration internal moment equals the force summation within the issue's 1 %;
    measured 2e-16 (both integrate the same linear section properties: the finite element's
    mass matrix is exact for them), asserted to 1e-9.  The mode displacement is not (> 0.5 %
    here, up to 13 %)."""
    m = build_model(rotor, n_modes=9)
    n = float(m.structure.props.blades)
    pl = pitch_link_loads(blade_response(m, inp, [n]))
    fs = pl.force_summation[0]
    assert abs(pl.mode_acceleration[0] - fs) <= 1e-9 * abs(fs)
    assert abs(pl.modal[0] - fs) > 5e-3 * abs(fs)


@pytest.mark.parametrize("rotor", ROTORS)
def test_the_mode_displacement_error_is_the_missing_static_correction(rotor):
    """In vacuo (no aerodynamic torque) under root pitch at N/rev: the mode displacement is
    still 4-6 % off at 9 modes, and adding the static response of the discarded modes,
    (K^-1 - Phi K_LL^-1 Phi') (f - M u_ddot) on the free degrees of freedom (here f = 0), to the
    modal displacement makes its finite-element root reaction the mode-acceleration moment
    (1e-8: the solve with the blade's stiffness matrix)."""
    st = rotor_structure(rotor, n_modes=9)
    n = float(st.props.blades)
    motion = blade_response_in_vacuo(st, [n], theta_r=math.radians(1.0)).motion()
    t = pitch_link_moment(motion)
    fs = t["force_summation"][0]
    assert abs(t["modal"][0] - fs) > 0.01 * abs(fs)

    fe, modes = st.modes.fe, st.modes
    assert fe.root_clamped
    K, _ = assemble(fe.mesh)
    M = fe.M_full
    free = np.asarray(fe.free)
    Phi, q0 = modes.shapes, modes.q0
    a, a_acc = motion.modal[0], motion.modal_acc[0]
    u = Phi @ a + motion.theta_r[0] * q0
    u_acc = Phi @ a_acc + motion.theta_r_acc[0] * q0
    load = -(M @ u_acc)[free]  # f - M u_ddot, f = 0 in vacuo
    Kff = K[np.ix_(free, free)]
    Pf = Phi[free]
    K_LL = Pf.T @ Kff @ Pf
    residual = np.linalg.solve(Kff, load) - Pf @ np.linalg.solve(K_LL, Pf.T @ load)
    u_corrected = u.copy()
    u_corrected[free] += residual
    reaction = (K[0] @ u_corrected + M[0] @ u_acc) * _scale(st.props)
    assert reaction == pytest.approx(t["mode_acceleration"][0], rel=1e-8)
    assert reaction == pytest.approx(fs, rel=1e-8)


@pytest.mark.parametrize("rotor", ROTORS)
def test_static_collective_in_vacuo_has_no_internal_moment_by_mode_acceleration(rotor):
    """A static root pitch in vacuo: no acceleration and no air, so both the force summation
    and the mode-acceleration moment are zero; the link holds the propeller moment only
    (its closed form: tests/test_actuator_loads.py)."""
    st = rotor_structure(rotor)
    pl = pitch_link_loads(blade_response_in_vacuo(st, [0.0], theta_r=math.radians(8.0)))
    assert pl.mode_acceleration[0] == 0 and pl.force_summation[0] == 0
    assert pl.moment[0] == pl.propeller[0] != 0


@pytest.mark.parametrize("inp", INPUTS)
def test_complete_torsion_terms_are_in_the_model_and_in_the_link_load(inp):
    """With ``torsion_terms = "complete"`` the propeller and centrifugal cg-offset moments are
    in the dynamics: the force summation then includes them and equals the link moment, and
    the mode-acceleration moment, now q0' (M u_ddot + K u - f) with K q0 != 0, meets it to
    round-off at 9 modes (1.1e-14 measured; 1e-9 asserted as above).  With the thesis's terms
    the link moment is the model's torques plus those two moments as loads on the motion."""
    m = build_model("ch47-model-complete", n_modes=9)
    n = float(m.structure.props.blades)
    pl = pitch_link_loads(blade_response(m, inp, [n]))
    fs = pl.force_summation[0]
    assert abs(pl.mode_acceleration[0] - fs) <= 1e-9 * abs(fs)
    assert pl.moment[0] == fs
    assert abs(pl.centrifugal[0]) > 0.05 * abs(fs)  # the cg offsets make it a real share
    thesis = pitch_link_loads(blade_response(build_model("ch47-model", n_modes=9), inp, [n]))
    extra = thesis.propeller[0] + thesis.centrifugal[0]
    assert thesis.moment[0] == pytest.approx(thesis.force_summation[0] + extra, rel=1e-12)
