"""The linear time-periodic rotor (hhc.models.periodic) and the error of the LTI MBC model.

Cross-checks, strongest first:

* hover: the blade-by-blade periodic equations are time-invariant in the fixed frame, so their
  T-matrix must equal the LTI model's to round-off (an independent route through the MBC
  algebra of App. A: summation over the individual blades instead of the MBC matrices);
* forward flight, MBC ansatz: the same harmonic-balance system restricted to the thesis's MBC
  ansatz (blade harmonics h-1, h, h+1, inflow at h) must reproduce the LTI frequency response
  exactly at every mu: this is App. B's "substitute, sum, drop the periodic terms" done
  numerically, and checks every mu and mu^2 entry of App. A.4-A.6;
* the harmonic-balance truncation converges, and a time-domain periodic steady state
  (monodromy matrix, DOP853) agrees with it;
* the LTI error grows with mu and is O(mu^2) (with the mu-parity structure of the T-matrix);
* the thesis's worked MBC example, Eqs. B.14-B.19.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from reference.periodic_checks import floquet_tmatrix, mbc_truncated_response

from hhc.analysis.lti_error import lti_error, lti_tmatrix, split_block
from hhc.conventions import tmatrix_from_response
from hhc.errors import RotorInputError
from hhc.models import FlightCondition, build_model, mbc, rotor_structure
from hhc.models.periodic import (
    _real_inputs,
    _ut_coefficient,
    harmonic_balance,
    periodic_rotor,
    periodic_tmatrix,
    tp_eval,
)

ROTORS = ("ch47-model", "h34")


@pytest.fixture(scope="module")
def structures():
    return {name: rotor_structure(name) for name in ROTORS}


def rel(a, b):
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b))


# -- hover: the periodic model is time-invariant and equals the LTI model --------------------
@pytest.mark.parametrize("name", ROTORS)
def test_hover_periodic_equals_lti(structures, name):
    st = structures[name]
    hover = FlightCondition(0.0)
    T = periodic_tmatrix(st, hover)
    assert T.shape == (6, 12)
    assert rel(T, lti_tmatrix(st, hover)) < 1e-8  # observed ~5e-14
    # no coupling to the mirror harmonic: every 2x2 block is [[g_r, g_i], [-g_i, g_r]]
    for i in range(3):
        for j in range(6):
            g, g_img = split_block(T[2 * i : 2 * i + 2, 2 * j : 2 * j + 2])
            assert abs(g_img) <= 1e-10 * np.abs(T).max()


@pytest.mark.parametrize("inflow", ["quasi-static", "off"])
@pytest.mark.parametrize("harmonic", [1, 2, 3, 6])
def test_hover_equality_other_harmonics_and_inflow(structures, harmonic, inflow):
    st = structures["ch47-model"]
    hover = FlightCondition(0.0)
    T = periodic_tmatrix(st, hover, harmonic=harmonic, inflow=inflow)
    assert rel(T, lti_tmatrix(st, hover, harmonic=harmonic, inflow=inflow)) < 1e-8


def test_hover_equality_two_flaps(structures):
    st = structures["h34"]
    flaps = [(0.4, 0.6), (0.7, 0.9)]
    T = periodic_tmatrix(st, FlightCondition(0.0), flaps=flaps)
    assert T.shape == (6, 18)
    assert rel(T, lti_tmatrix(st, FlightCondition(0.0), flaps=flaps)) < 1e-8


# -- forward flight: the MBC ansatz of the blade equations IS the LTI model ------------------
@pytest.mark.parametrize("name", ROTORS)
@pytest.mark.parametrize("mu", [0.2, 0.4])
def test_mbc_truncation_reproduces_lti(structures, name, mu):
    st = structures[name]
    fl = FlightCondition(mu)
    G = mbc_truncated_response(st, fl)
    G_lti = build_model(st, fl).frequency_response([st.props.blades])[0, :3, :]
    # every entry, relative to its output row (C_M, C_L are ~e times smaller than C_T)
    for i in range(3):
        assert np.abs(G[i] - G_lti[i]).max() < 1e-10 * np.abs(G_lti[i]).max()


def test_mbc_truncation_two_flaps_quasi_static(structures):
    st = structures["ch47-model"]
    fl = FlightCondition(0.35)
    flaps = [(0.5, 0.7), (0.75, 0.95)]
    G = mbc_truncated_response(st, fl, flaps=flaps, inflow="quasi-static")
    model = build_model(st, fl, flaps=flaps, inflow="quasi-static")
    G_lti = model.frequency_response([3])[0, :3, :]
    assert G.shape == (3, 9)
    assert np.abs(G - G_lti).max() < 1e-10 * np.abs(G_lti).max()


# -- the periodic solution itself ----------------------------------------------------------------
@pytest.mark.parametrize("name", ROTORS)
def test_harmonic_balance_converges(structures, name):
    st = structures[name]
    system = periodic_rotor(st, FlightCondition(0.2))
    N = st.props.blades
    Ts = [periodic_tmatrix(system, n_harmonics=K) for K in (N + 8, N + 16, N + 32)]
    assert rel(Ts[0], Ts[2]) < 1e-8
    assert rel(Ts[1], Ts[2]) < 1e-8
    T, info = periodic_tmatrix(system, return_info=True)
    assert info["convergence"] < 1e-11
    assert rel(T, Ts[2]) < 1e-10
    # and the truncation matters at all: too few harmonics give a visibly different answer
    assert rel(periodic_tmatrix(system, n_harmonics=N + 3), Ts[2]) > 1e-8


def test_time_domain_steady_state_matches_harmonic_balance():
    """Independent solver: monodromy-matrix periodic steady state of the blade-by-blade ODEs
    (DOP853, rtol 1e-11) against Hill's method, three modes to keep it fast."""
    st = rotor_structure("ch47-model", n_modes=3)
    system = periodic_rotor(st, FlightCondition(0.3))
    T_hb = periodic_tmatrix(system)
    T_td = floquet_tmatrix(system)
    assert rel(T_td, T_hb) < 1e-9  # observed ~4e-13
    assert rel(T_hb, lti_tmatrix(st, FlightCondition(0.3))) > 1e-3  # a genuinely periodic case


def test_blades_respond_identically_in_their_own_azimuth(structures):
    """For an N/rev fixed-frame input every blade sees the same history in its own azimuth, so
    the individually solved blades must satisfy a_q(psi) = a_0(psi + 2 pi q / N)."""
    st = structures["h34"]
    system = periodic_rotor(st, FlightCondition(0.3))
    N, nm, K = system.n_blades, system.n_modes, 20
    U = np.zeros((2 * K + 1, system.n_u, 1), dtype=complex)
    U[K + N, 1, 0] = 1.0  # theta_c ~ e^{i N psi}
    U[K + 4, 3, 0] = 0.3  # and eta_0 ~ e^{i 4 psi}
    sol = harmonic_balance(system, U, K)
    ks = sol.ks
    X0 = sol.X[:, 0:nm, 0]
    for q in range(1, N):
        Xq = sol.X[:, q * nm : (q + 1) * nm, 0]
        shifted = X0 * np.exp(1j * ks * 2 * np.pi * q / N)[:, None]
        assert np.abs(Xq - shifted).max() < 1e-10 * np.abs(X0).max()
    # real inputs give real outputs: Y_{-k} = conj(Y_k) for the cosine/sine input pairs
    Y = harmonic_balance(system, _real_inputs(system.n_u, N, K), K).Y
    assert np.abs(Y[::-1] - Y.conj()).max() < 1e-12 * np.abs(Y).max()


# -- the LTI error ------------------------------------------------------------------------------
def test_lti_error_grows_with_mu(structures):
    rows = lti_error(structures["ch47-model"], [0.0, 0.1, 0.2, 0.3, 0.4])
    err = [r["rel_frobenius"] for r in rows]
    assert err[0] < 1e-10
    assert all(b > a for a, b in zip(err, err[1:], strict=False))
    for key in ("ct_theta0_mag_pct", "ct_eta0_mag_pct", "ct_theta0_phase_deg", "ct_eta0_phase_deg"):
        assert abs(rows[0][key]) < 1e-8
        mags = [abs(r[key]) for r in rows]
        assert mags[-1] > mags[1]
    assert {"mu", "rel_frobenius", "ct_theta0_direct_rel", "ct_eta0_image_ratio"} <= set(rows[0])
    # small channels are hit far harder than the Frobenius measure suggests
    assert rows[0]["worst_channel_rel"] < 1e-10
    assert rows[-1]["worst_channel_rel"] > 3 * rows[-1]["rel_frobenius"]
    assert rows[-1]["row_rel"]["CM"] > rows[-1]["row_rel"]["CT"]


@pytest.mark.parametrize("name", ROTORS)
def test_lti_error_is_order_mu_squared(structures, name):
    """e(mu) = ||T_p - T_LTI||_F / ||T_LTI||_F is dominated by the cyclic-to-cyclic blocks,
    which are O(mu^2) (no N/rev periodic coefficient maps the N/rev input back onto N/rev in one
    step; it takes two).  Asymptotically e(2 mu)/e(mu) -> 4: at mu = 0.005 -> 0.01 the ratio is
    4.018, within 2 %: the next term is e = c2 mu^2 (1 + s mu^2), s ~ 60 (fitted below), which
    moves the ratio by 4 s (0.01^2 - 0.005^2) ~ 0.02, i.e. 0.5 %, well inside.

    Between mu = 0.05 and 0.1 that same mu^4 term is no longer small (s mu^2 ~ 0.6 at 0.1), so
    the ratio is ~5.2, not 4: we require 4 < ratio < 6 and check that it is the mu^2 + mu^4
    law at work: the two-term fit through mu = 0.05 and 0.1 must extrapolate to the small-mu
    coefficient c2 = e/mu^2 (mu = 0.005) within 5 %."""
    st = structures[name]
    mus = [0.005, 0.01, 0.05, 0.1]
    e = dict(zip(mus, (r["rel_frobenius"] for r in lti_error(st, mus)), strict=True))
    assert e[0.01] / e[0.005] == pytest.approx(4.0, rel=0.02)
    ratio = e[0.1] / e[0.05]
    assert 4.0 < ratio < 6.0
    a, b = e[0.05] / 0.05**2, e[0.1] / 0.1**2  # = c2 + c4 mu^2 at the two points
    c4 = (b - a) / (0.1**2 - 0.05**2)
    c2_fit = a - c4 * 0.05**2
    c2_small = e[0.005] / 0.005**2
    assert c2_fit == pytest.approx(c2_small, rel=0.05)
    assert 20 < c4 / c2_small < 120  # the s ~ 60 quoted above


def test_error_parity_structure():
    """Without the (skewed, mu-sign-blind) Pitt-Peters wake the rotor is symmetric under
    mu -> -mu combined with psi -> psi + pi, which flips every cyclic signal: T(-mu) = D T(mu) D.
    Hence collective-collective errors are even in mu, collective-cyclic odd, cyclic-cyclic
    even, and with no one-step N/rev -> N/rev coupling the leading orders are mu^4 (observed),
    mu^3 and mu^2."""
    st = rotor_structure("ch47-model")
    d = []
    for mu in (0.005, 0.01):
        fl = FlightCondition(mu)
        d.append(periodic_tmatrix(st, fl, inflow="off") - lti_tmatrix(st, fl, inflow="off"))
    order = np.log2(np.abs(d[1]) / np.abs(d[0]))
    # rows CT_c, CM_c; columns theta_0_c, theta_c_c, theta_s_c
    assert order[0, 0] == pytest.approx(4.0, abs=0.05)  # C_T <- theta_0
    assert order[2, 0] == pytest.approx(3.0, abs=0.05)  # C_M <- theta_0
    assert order[0, 2] == pytest.approx(3.0, abs=0.05)  # C_T <- theta_c
    assert order[2, 2] == pytest.approx(2.0, abs=0.05)  # C_M <- theta_c
    assert order[2, 4] == pytest.approx(2.0, abs=0.05)  # C_M <- theta_s


# -- the thesis's worked example, App. B.14-B.19 -------------------------------------------------
def test_thesis_mbc_example_B14_B19():
    """f = (1 + mu sin psi)^2 x on a three-bladed rotor, x_q = x0 + xc cos psi_q + xs sin psi_q.

    It is the pitch pattern of Eq. 2.45 with X^0 = X^1 = X^2 = 1.  Direct evaluation of the
    summation operators B.11-B.13 gives the periodic MBC coefficients; the constant parts are
    B.19 (and mbc.pitch_pattern).  Two printed coefficients disagree with B.15 and the direct
    sums: B.16 has -1/2 mu^2 cos 3psi on x_c (it is -1/4 mu^2 cos 3psi), and B.17 drops the
    + mu sin 3psi x_c term; both are periodic terms that B.19 discards, so the LTI model is
    unaffected."""
    mu, N = 0.37, 3
    rng = np.random.default_rng(7)
    x0, xc, xs = rng.normal(size=3)
    ones = np.ones(3)
    got, fixed, printed = [], [], []
    for psi in rng.uniform(0, 2 * np.pi, 8):
        f0 = fc = fs = 0.0
        for q in range(N):
            pq = psi + 2 * np.pi * q / N
            coef = tp_eval(_ut_coefficient(ones, 2, mu, 2 * np.pi * q / N), psi)
            assert coef == pytest.approx((1 + mu * math.sin(pq)) ** 2, abs=1e-14)
            f = coef * (x0 + xc * math.cos(pq) + xs * math.sin(pq))
            f0 += f / N  # B.11
            fc += 2 / N * f * math.cos(pq)  # B.12
            fs += 2 / N * f * math.sin(pq)  # B.13
        got.append((f0, fc, fs))
        c3, s3 = math.cos(3 * psi), math.sin(3 * psi)
        fs_ref = (2 * mu - mu**2 / 2 * s3) * x0 - (mu * c3) * xc + (1 + 0.75 * mu**2 - mu * s3) * xs
        # B.16, B.17 corrected: -1/4 (not -1/2) mu^2 cos 3psi x_c; + mu sin 3psi x_c restored
        fixed.append(
            (
                (1 + mu**2 / 2) * x0 - (mu**2 / 4 * c3) * xc + (mu - mu**2 / 4 * s3) * xs,
                (-(mu**2) / 2 * c3) * x0 + (1 + mu**2 / 4 + mu * s3) * xc - (mu * c3) * xs,
                fs_ref,
            )
        )
        printed.append(
            (
                (1 + mu**2 / 2) * x0 - (mu**2 / 2 * c3) * xc + (mu - mu**2 / 4 * s3) * xs,
                (-(mu**2) / 2 * c3) * x0 + (1 + mu**2 / 4) * xc - (mu * c3) * xs,
                fs_ref,  # B.18 is right as printed
            )
        )
    got, fixed, printed = map(np.array, (got, fixed, printed))
    np.testing.assert_allclose(got, fixed, rtol=0, atol=1e-13)
    miss = np.abs(got - printed).max(axis=0)
    assert miss[0] > 1e-3 and miss[1] > 1e-2 and miss[2] < 1e-13
    B19 = np.array([[1 + mu**2 / 2, 0, mu], [0, 1 + mu**2 / 4, 0], [2 * mu, 0, 1 + 0.75 * mu**2]])
    np.testing.assert_allclose(mbc.pitch_pattern(ones, mu), B19, atol=1e-15)


# -- API -------------------------------------------------------------------------------------------
def test_api_and_errors(structures):
    T = periodic_tmatrix("ch47-model", 0.1, n_harmonics=16)
    assert T.shape == (6, 12) and np.all(np.isfinite(T))
    np.testing.assert_allclose(
        T, periodic_tmatrix(structures["ch47-model"], FlightCondition(0.1)), rtol=0, atol=1e-12
    )
    with pytest.raises(RotorInputError):
        periodic_tmatrix(structures["ch47-model"], 0.1, harmonic=0)
    with pytest.raises(RotorInputError):
        periodic_tmatrix(structures["ch47-model"], 0.1, n_harmonics=4)
    with pytest.raises(RotorInputError):
        periodic_tmatrix(structures["ch47-model"], 0.1, inflow="wake")
    g = np.array([[1 + 2j, -0.5j]])
    Tg = tmatrix_from_response(g)
    np.testing.assert_allclose(Tg[:, :2], [[1, 2], [-2, 1]])
    assert split_block(Tg[:, :2]) == pytest.approx((1 + 2j, 0))
