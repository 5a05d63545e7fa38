"""Rotor-level physics of the LTI model (thesis Secs. 2.4-2.7, App. C) against closed forms.

References (all derived here, none read from the model):

* rigid articulated blade flapping (Johnson, Helicopter Theory, Ch. 9; Bramwell): coning
  eigenvalue from I s^2 + C s + K = 0 and the MBC shift of the cyclic modes by +-1/rev;
* blade-element momentum theory with uniform inflow for the hover DC thrust derivative;
* momentum theory (App. C, Eqs. C.5-C.9) for the trim inflow;
* python-control's own frequency evaluation of ``model.state_space()``;
* rotational symmetry of the hover rotor for the cyclic channels; linearity for split flaps.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hhc.models import (
    FlightCondition,
    build_model,
    load_rotor,
    pitt_peters_matrices,
    rotor_from_dict,
    rotor_structure,
    trim_inflow,
)
from hhc.models.properties import SpanTable


def test_rotor(
    e=0.0,
    rc=1e-6,
    B=1.0,
    EI=1000.0,
    GJ=1000.0,
    gamma=8.0,
    m=3.0,
    a=6.0,
    chord=0.05,
    blades=3,
    flaps=((0.6, 0.8),),
):
    """A uniform rotor file (R = 1 ft, Omega = 1 rad/s) whose nondimensional EI, GJ are the given
    numbers (EI_dim = EI * I_b R Omega^2) and whose Lock number is ``gamma``.

    The root cutout must be > 0 in a rotor file; 1e-6 stands for r_c = 0 (its effect, r_c^4, is
    1e-24)."""
    Ib = m * (1 - e**3) / 3  # int_e^1 m r^2 dr, R = 1
    rho = gamma * Ib / (a * chord)
    data = {
        "units": "ft-slug-s",
        "rotor": {
            "name": "test rotor",
            "blades": blades,
            "radius": 1.0,
            "rotor_speed_rpm": 60 / (2 * math.pi),
            "air_density": rho,
            "chord": chord,
            "hinge_offset": e,
            "root_cutout": max(rc, e),
            "tip_loss": B,
            "lift_slope": a,
            "ct_sigma": 0.1,
            # a nondimensional rotor (tip speed 0.3 m/s, r_c ~ 0, EI up to 1e4...): past the
            # plausibility bounds on purpose, the hard checks still apply
            "allow_implausible": True,
        },
        "tables": {
            "mass": [[e, m], [1, m]],
            "torsional_inertia": [[e, 1e-3 * m], [1, 1e-3 * m]],
            "EI": [[e, EI * Ib], [1, EI * Ib]],
            "GJ": [[e, GJ * Ib], [1, GJ * Ib]],
            "cg_offset": [[e, 0.0], [1, 0.0]],
        },
        "servoflap": [{"inner": lo, "outer": hi, "lift": 0.5, "moment": -0.08} for lo, hi in flaps],
    }
    return rotor_from_dict(data, "test rotor")


test_rotor.__test__ = False  # a factory, not a test


def per_channel_error(G, H):
    """max |G - H| over frequencies and inputs, relative to max |H| of each output row."""
    scale = np.abs(H).max(axis=(0, 2), keepdims=True)
    return float(np.max(np.abs(G - H) / scale))


# -- (a) rigid-blade flapping -------------------------------------------------------------------
@pytest.mark.parametrize(
    "e,rc,B",
    [(0.0, 1e-6, 1.0), (0.0, 0.2, 0.97), (0.05, 0.2, 0.97), (0.1, 0.15, 0.98)],
    ids=["e0-full-span", "e0-cutout-tiploss", "e0.05", "e0.1"],
)
def test_rigid_blade_flap_eigenvalues(e, rc, B):
    """Rigid articulated blade in hover, inflow 'off', x_cg = 0, one mode (the rigid flap).

    Flap equation about the hinge (nondimensional with I_b = int_e^1 m r^2 dr, the model's
    definition; Omega = 1):  I_beta b'' + C b' + K b = 0 with
        I_beta = int_e^1 m (r-e)^2 / I_b,   K = int_e^1 m r (r-e) / I_b,
        C = (gamma/2) int_{r_c}^B r (r-e)^2 dr    (lift gamma/2 u_T^2 (-u_P/u_T), u_P = (r-e) b',
                                                   moment arm r - e),
    so s = -C/(2 I_beta) +- j sqrt(K/I_beta - (C/(2 I_beta))^2).  For e = 0, r_c = 0, B = 1:
    I_beta = K = 1, C = gamma/8, i.e. s = -gamma/16 +- j sqrt(1 - (gamma/16)^2).  In hover the
    rotating-frame coefficients are constant, so the MBC cyclic modes are exactly s +- j.  gamma is
    computed here from the mass table (rho a c R^4 / I_b).

    Tolerance 1e-6 (brief).  EI = GJ = 1000 (first elastic flap ~490/rev) makes the elastic
    correction to the e > 0 formulas ~1e-8 (c/EI, see test_modes); much stiffer blades only add
    eigen-solver round-off (it grows like EI).  Measured error 7e-10 (e = 0) to 1.0e-7 (e = 0.1)."""
    rotor = test_rotor(e=e, rc=rc, B=B, gamma=8.0)
    R, c = rotor.radius, rotor.chord * rotor.radius
    mass = rotor.tables["mass"].values[0]
    Ib = mass * (R**3 - (e * R) ** 3) / 3
    gamma = rotor.air_density * rotor.lift_slope * c * R**4 / Ib
    assert abs(rotor.lock_number / gamma - 1) < 1e-12
    mbar = mass * R**3 / Ib
    I_beta = mbar * (1 - e) ** 3 / 3
    K = mbar * ((1 - e) ** 3 / 3 + e * (1 - e) ** 2 / 2)
    C = gamma / 2 * ((B**4 - rc**4) / 4 - 2 * e * (B**3 - rc**3) / 3 + e**2 * (B**2 - rc**2) / 2)
    s = -C / (2 * I_beta) + 1j * math.sqrt(K / I_beta - (C / (2 * I_beta)) ** 2)
    if e == 0 and rc < 1e-3 and B == 1:
        assert abs(s - complex(-gamma / 16, math.sqrt(1 - (gamma / 16) ** 2))) < 1e-12
    model = build_model(rotor, inflow="off", n_modes=1, n_elements=8)
    assert model.structure.modes.kinds == ("rigid-flap",)
    ev = model.eigenvalues()
    expected = np.array([s, s + 1j, s - 1j])
    expected = np.concatenate([expected, expected.conj()])
    assert ev.size == 6
    for x in expected:
        assert np.min(np.abs(ev - x)) < 1e-6, (x, ev)


def test_rigid_blade_with_elastic_modes_retained():
    """The same rigid blade with three modes (rigid flap + stiff elastic flap/torsion): the extra
    modes sit far above (> 100/rev) and move the flap eigenvalues by < 1e-5 (measured 4e-7)."""
    rotor = test_rotor(gamma=8.0)
    ev = build_model(rotor, inflow="off", n_modes=3, n_elements=8).eigenvalues()
    s = complex(-0.5, math.sqrt(1 - 0.25))
    for x in (s, s + 1j, s - 1j):
        assert np.min(np.abs(ev - x)) < 1e-5
    assert np.sum(np.abs(ev.imag) < 5) == 6


# -- (b) hover DC thrust ------------------------------------------------------------------------
def bemt_dc_slope(props):
    """dC_T/dtheta_0 (per rad) in hover from blade-element momentum theory, uniform inflow.

    Blade element: C_T = (sigma a / 2) int_{r_c}^B (theta r^2 - lambda r) dr
                       = (sigma a / 2) (theta I_2 - lambda I_1),   I_k = int_{r_c}^B r^k dr.
    Momentum (hover): C_T = 2 lambda^2, so dC_T = 4 lambda dlambda.  Eliminating dlambda:
        dC_T/dtheta = (sigma a / 2) I_2 / (1 + (sigma a / 2) I_1 / (4 lambda)),
    lambda = sqrt(C_T/2), C_T = sigma (C_T/sigma)_nominal.  (Pitt-Peters in hover has static gain
    L_11 = 1/(2 v_P) = 1/(4 lambda), the same.)  With inflow 'off' the slope is (sigma a/2) I_2."""
    sa = props.solidity * props.lift_slope
    rc, B = props.root_cutout, props.tip_loss
    I1, I2 = (B**2 - rc**2) / 2, (B**3 - rc**3) / 3
    lam = math.sqrt(props.solidity * props.ct_sigma / 2)
    return (sa / 2) * I2 / (1 + (sa / 2) * I1 / (4 * lam)), (sa / 2) * I2


@pytest.mark.parametrize(
    "rotor",
    [
        "ch47-model",
        "h34",
        "stiff-test-rotor",
    ],
)
def test_hover_dc_thrust_equals_bemt(rotor):
    """Hover DC thrust to collective equals blade-element momentum theory (see bemt_dc_slope) to
    1e-9 relative (1e-3 with the cg off the pitch axis, below), with dynamic and quasi-static
    inflow, and (sigma a/2) I_2 with inflow off.

    Why the elastic blades obey the rigid formula at DC: in hover the flap deflection changes
    the angle of attack only through w_dot (zero at DC) and mu w' cos psi (zero in hover); the
    stiffness has no flap-torsion term and the only steady torsional loads are the servoflap
    moment and the rate-dependent pitch damping, so a collective input produces no steady
    elastic twist; inertial hub loads vanish at DC.  With x_cg = 0 (H-34, the test rotor) the
    modes are pure flap or pure torsion and the model is exact (measured ~1e-14).  The
    calibrated model CH-47 has its cg off the pitch axis: its modes couple flap and torsion
    through the mass matrix, and the static solution projected on 9 of them carries a spurious
    twist (modal truncation) that vanishes as modes are added: 1e-3 at 9 modes (measured
    1.4e-4), and below a tenth of that at 40 modes (measured 6e-6).  (This test exposed the
    eigen-solver round-off of the flap-stiff H-34: with eigh(K, M) its rigid flap mode carried
    8.5e-5 rad of spurious twist and the DC thrust was off by 4e-5; fixed by the reversed-pencil
    solve in modes.py.)"""
    props = (
        test_rotor(e=0.04, rc=0.2, B=0.97, EI=50.0, GJ=50.0)
        if rotor == "stiff-test-rotor"
        else load_rotor(rotor)
    )
    st = rotor_structure(props, n_modes=9, n_elements=40)  # the model's default mesh
    slope, slope_off = bemt_dc_slope(props)
    coupled = bool(np.any(props.tables["cg_offset"].values != 0.0))
    tol = 1e-3 if coupled else 1e-9
    for inflow, ref in (("dynamic", slope), ("quasi-static", slope), ("off", slope_off)):
        G = build_model(st, inflow=inflow).frequency_response([0.0], per_degree=False)[0]
        assert abs(G[0, 0] / ref - 1) < tol, (inflow, G[0, 0] / ref - 1)
        assert abs(G[3, 0] * props.solidity / ref - 1) < tol  # C_T/sigma output
    if coupled:  # the truncation error falls as modes are added
        err9 = abs(build_model(st).frequency_response([0.0], per_degree=False)[0][0, 0] / slope - 1)
        st40 = rotor_structure(props, n_modes=40, n_elements=40)
        G40 = build_model(st40).frequency_response([0.0], per_degree=False)[0]
        assert abs(G40[0, 0] / slope - 1) < 0.1 * err9


# -- (c) inflow ---------------------------------------------------------------------------------
@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_dynamic_and_quasi_static_inflow_agree_at_dc(mu):
    """At DC the Pitt-Peters states are at their static values lambda = L y_aero, which is exactly
    what 'quasi-static' substitutes: all 4 x 6 DC gains agree to 1e-10 relative (measured 9e-15).
    They must differ at 1/rev (time lag of the inflow; measured 2.7e-2 and 2.0e-2), so the check
    can fail."""
    st = rotor_structure("ch47-model", n_modes=6, n_elements=30)
    f = FlightCondition(mu=mu)
    dyn, qs = build_model(st, f, inflow="dynamic"), build_model(st, f, inflow="quasi-static")
    G0d, G0q = dyn.frequency_response([0.0]), qs.frequency_response([0.0])
    assert per_channel_error(G0d, G0q) < 1e-10
    G1d, G1q = dyn.frequency_response([1.0]), qs.frequency_response([1.0])
    assert per_channel_error(G1d, G1q) > 1e-4


ALPHAS = [-10.0, -5.0, 0.0, 5.0, 10.0, 20.0, 45.0, 60.0, 80.0, 89.0]
MUS = [0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5]


@pytest.mark.parametrize("ct", [0.004, 0.0085, 0.02])
def test_inflow_dynamics_stable(ct):
    """-M^-1 L^-1 (Eq. 2.57, App. C) has eigenvalues in the open left half plane for alpha_d in
    [-10, 89] deg x mu in [0, 0.5], and in hover (alpha_d = 90, mu = 0).  Measured max real part
    -0.21 (ct 0.0085).  (For alpha_d <= -30 deg, i.e. strong up-flow through the disk, the printed
    sin(alpha_d) form of L turns unstable; see the report.)"""
    cases = [(0.0, 90.0)] + [(mu, a) for mu in MUS for a in ALPHAS]
    for mu, a in cases:
        state = trim_inflow(FlightCondition(mu=mu, alpha_d_deg=a), ct)
        M, L = pitt_peters_matrices(state)
        ev = np.linalg.eigvals(-np.linalg.inv(M) @ np.linalg.inv(L))
        assert ev.real.max() < 0, (mu, a, ev)


def test_trim_inflow_momentum_theory():
    """Hover lambda = lambda_i = sqrt(C_T/2) (C.7); axial climb C_T = 2 (lambda_c + lambda_i)
    lambda_i (momentum theory, the physical reading of C.6); forward flight lambda = mu tan(alpha)
    + C_T / (2 sqrt(mu^2 + lambda^2)) (C.8-C.9) with residual < 1e-12; v_P from C.5 recomputed
    (1e-14).  The C.10 start value is not a solution (residual > 1e-4), so convergence matters."""
    ct = 0.0085
    h = trim_inflow(FlightCondition(), ct)
    assert abs(h.lam - math.sqrt(ct / 2)) < 1e-15 and h.lambda_f == 0.0
    assert abs(h.v_p - 2 * h.lam) < 1e-15
    for vc in (0.01, 0.05, 0.1):
        c = trim_inflow(FlightCondition(climb_ratio=vc), ct)
        assert abs(c.lambda_f - vc) < 1e-15
        assert abs(2 * (vc + c.lambda_i) * c.lambda_i - ct) < 1e-14
    for mu in (0.05, 0.1, 0.2, 0.35, 0.5):
        for a in (-10.0, 0.0, 5.0, 30.0, 80.0):
            s = trim_inflow(FlightCondition(mu=mu, alpha_d_deg=a), ct)
            lam_f = mu * math.tan(math.radians(a))
            assert abs(s.lambda_f - lam_f) < 1e-15
            res = s.lam - lam_f - ct / (2 * math.sqrt(mu**2 + s.lam**2))
            assert abs(res) < 1e-12
            vp = (mu**2 + (lam_f + s.lambda_i) * (lam_f + 2 * s.lambda_i)) / math.sqrt(
                mu**2 + s.lam**2
            )
            assert abs(s.v_p - vp) < 1e-14
    start = ct / (2 * math.sqrt(0.1**2 + ct / 2))
    s = trim_inflow(FlightCondition(mu=0.1, alpha_d_deg=0.0), ct)
    assert abs(start - s.lam) > 1e-4


# -- (d) frequency-response paths ---------------------------------------------------------------
W = np.array([0.0, 0.3, 0.9, 1.0, 2.0, 3.0, 4.5, 7.0])


@pytest.fixture(scope="module")
def ch47():
    return rotor_structure("ch47-model", n_modes=9, n_elements=30)


@pytest.mark.parametrize("mu", [0.0, 0.3])
@pytest.mark.parametrize("w", [W[5:6], W, np.linspace(0.0, 7.0, 41)], ids=["1", "8", "41"])
def test_modal_equals_direct_solve(ch47, mu, w):
    """method='modal' (eigen-decomposition) equals method='solve' (linear solves: one point at a
    time up to DIRECT_POINTS, batched beyond) and 'auto' to 1e-10 relative per output (measured
    7e-14)."""
    m = build_model(ch47, FlightCondition(mu=mu))
    Gm = m.frequency_response(w, method="modal")
    Gs = m.frequency_response(w, method="solve")
    assert per_channel_error(Gm, Gs) < 1e-10
    assert per_channel_error(Gm, m.frequency_response(w)) < 1e-10


@pytest.mark.parametrize("mu", [0.0, 0.3])
@pytest.mark.parametrize("inflow", ["dynamic", "quasi-static"])
def test_frequency_response_equals_python_control(ch47, mu, inflow):
    """python-control's frequency response of ``state_space()`` (root-pitch *acceleration* and
    flap-angle inputs, rad) times (j w)^2 for the root-pitch columns equals
    ``frequency_response(per_degree=False)`` (Eq. 3.1) to 1e-8 relative per output (measured
    8e-14); DC is excluded (double integrator).  Per-degree output is the radian one times
    pi/180, G_theta / G_eta pick the C_T/sigma channels, and thesis_frequency_response (the
    acceleration-input form) equals python-control directly."""
    m = build_model(ch47, FlightCondition(mu=mu), inflow=inflow)
    w = W[W > 0]
    G = m.frequency_response(w, per_degree=False)
    H_acc = np.moveaxis(np.asarray(m.state_space()(1j * w)), -1, 0)
    H = H_acc.copy()
    H[:, :, :3] *= ((1j * w) ** 2)[:, None, None]
    assert per_channel_error(G, H) < 1e-8
    np.testing.assert_allclose(m.frequency_response(w), G * math.pi / 180, rtol=1e-15)
    np.testing.assert_allclose(m.G_theta(w), G[:, 3, 0] * math.pi / 180, rtol=1e-15)
    np.testing.assert_allclose(m.G_eta(w), G[:, 3, 3] * math.pi / 180, rtol=1e-15)
    assert per_channel_error(m.thesis_frequency_response(w), H_acc) < 1e-8


# -- (e) symmetry and limits --------------------------------------------------------------------
def test_hover_symmetry(ch47):
    """Hover: the rotor is invariant under a rotation of the azimuth origin, which turns the (c, s)
    pair of every MBC state, input and of the blade-shear harmonics (S_c, S_s) by the same angle.
    A 2 x 2 transfer commuting with rotations has the form [[a, b], [-b, a]].  With C_M = -(e/2)
    S_c and C_L = +(e/2) S_s (Eqs. 2.72-2.73) this gives, for root pitch and servoflap alike,

        G(C_M <- x_c) = -G(C_L <- x_s),    G(C_M <- x_s) = G(C_L <- x_c),

    while collective inputs give no C_M, C_L and cyclic inputs no C_T.  Checked to 1e-10 of the
    channel scale (measured exact zeros and <= 9e-14); at mu = 0.3 the first identity is broken by
    more than 1e-3 (so the test can fail)."""
    m = build_model(ch47)
    G = m.frequency_response(W)
    i = {n: k for k, n in enumerate(m.angle_input_names)}
    for x in ("theta", "eta"):
        scale = np.abs(G[:, 1:3, [i[f"{x}_c"], i[f"{x}_s"]]]).max()
        assert np.abs(G[:, 1:3, i[f"{x}_0"]]).max() < 1e-10 * scale
        assert np.abs(G[:, 0, [i[f"{x}_c"], i[f"{x}_s"]]]).max() < 1e-10 * np.abs(G[:, 0]).max()
        assert np.abs(G[:, 1, i[f"{x}_c"]] + G[:, 2, i[f"{x}_s"]]).max() < 1e-10 * scale
        assert np.abs(G[:, 1, i[f"{x}_s"]] - G[:, 2, i[f"{x}_c"]]).max() < 1e-10 * scale
    Gf = build_model(ch47, FlightCondition(mu=0.3)).frequency_response(W)
    scale = np.abs(Gf[:, 1:3, 1:3]).max()
    assert np.abs(Gf[:, 1, i["theta_c"]] + Gf[:, 2, i["theta_s"]]).max() > 1e-3 * scale


@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_zero_length_flap_limit(ch47, mu):
    """A flap of span eps: every servoflap response is O(eps) (all flap integrals are integrals over
    the flap span), so G(eps = 1e-6) / G(eps = 1e-4) = 1e-2 within 1 % (measured within 0.06 %
    in hover, 0.4 % at mu = 0.3: the O(eps^2) span term) and the response tends to zero: below 3e-5
    of the 0.2 R flap's (linear scaling predicts 1e-6 / 0.2 = 5e-6; measured 6.9e-6)."""
    f = FlightCondition(mu=mu)

    def G(eps):
        return build_model(ch47, f, flaps=[(0.7, 0.7 + eps)]).frequency_response(W)[:, :, 3:]

    a, b = G(1e-4), G(1e-6)
    big = np.abs(a) > 1e-3 * np.abs(a).max()
    np.testing.assert_allclose(b[big] / a[big], 1e-2, rtol=1e-2)
    assert np.abs(b).max() < 3e-5 * np.abs(G(0.2)).max()


@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_split_flap_equals_single_flap(ch47, mu):
    """Linearity / multi-flap support: a 0.6-0.8 R flap split into two (0.6-0.7, 0.7-0.8) or three
    adjacent flaps driven together gives the single flap's response (sum of the flap columns), to
    1e-12 relative (measured 4e-16); input names become eta1_*, eta2_*, ..."""
    f = FlightCondition(mu=mu)
    one = build_model(ch47, f, flaps=[(0.6, 0.8)]).frequency_response(W)[:, :, 3:6]
    for spans in ([(0.6, 0.7), (0.7, 0.8)], [(0.6, 0.65), (0.65, 0.72), (0.72, 0.8)]):
        m = build_model(ch47, f, flaps=spans)
        assert m.angle_input_names[3:6] == ("eta1_0", "eta1_c", "eta1_s")
        G = m.frequency_response(W)
        total = sum(G[:, :, 3 + 3 * k : 6 + 3 * k] for k in range(len(spans)))
        assert np.abs(total - one).max() < 1e-12 * np.abs(one).max()


# -- (f) aileron reversal -----------------------------------------------------------------------
def test_ch47_servoflap_thrust_near_180_degrees_at_3_per_rev(ch47):
    """Model CH-47, hover: G_eta0(3j) = (C_T/sigma)/eta_0 is roughly 180 deg out of phase with the
    (positive, trailing-edge-down) flap.  Measured: -159.9 deg, |G| = 3.25e-3 per deg; asserted
    within 30 deg of 180.  (Caveat from the measurements: a torsionally stiff copy, GJ x 1000, is
    also at ~180 deg at 3/rev, because above the rigid-flap frequency the hub thrust is
    inertia-dominated; the DC sign test below isolates the torsional reversal.)"""
    g = build_model(ch47).G_eta([3.0])[0]
    phase = math.degrees(math.atan2(g.imag, g.real))
    assert abs(abs(phase) - 180.0) < 30.0, phase


def test_aileron_reversal_is_torsional():
    """At DC (no inertia, no flap damping): the soft-torsion model CH-47 (torsion 4.5/rev) is in
    reversal, C_T/eta_0 < 0 (measured -2.33e-3 per deg), because the flap's nose-down moment
    (p-bar < 0) twists the blade; the same rotor with GJ x 1000 is not (measured +1.93e-3), nor is
    the torsionally stiff H-34 (7.65/rev; measured +1.20e-4; the thesis: 'in hover at DC the H-34
    blade is too stiff torsionally for reversal')."""
    p = load_rotor("ch47-model")
    assert build_model(p, n_elements=30).G_eta([0.0])[0].real < 0
    tables = dict(p.tables)
    gj = p.tables["GJ"]
    tables["GJ"] = SpanTable("GJ", gj.stations, gj.values * 1e3)
    stiff = dataclasses.replace(p, tables=tables)
    assert build_model(stiff, n_elements=30).G_eta([0.0])[0].real > 0
    assert build_model("h34", n_elements=30).G_eta([0.0])[0].real > 0
