"""Inflow forcing by the disk's aerodynamic moments (issue 22, item 2), standalone parts.

The disk-moment Gamma matrices of hhc.models.inflow_forcing against a direct blade-element
summation over the blades (tests/reference/momentum_inflow.py), the constant-coefficient MBC
part being the azimuth average of the fixed-frame loads; the thesis's hub-reaction Gamma
matrices pass the same check; and the Pitt-Peters gains in hover against local momentum
theory.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from hhc.errors import RotorInputError
from hhc.models import mbc
from hhc.models.inflow import FlightCondition, pitt_peters_matrices, trim_inflow
from hhc.models.inflow_forcing import (
    disk_moment_gammas,
    disk_moment_integrals,
    with_disk_moment_forcing,
)
from hhc.models.statespace import build_model, rotor_structure

sys.path.insert(0, str(Path(__file__).resolve().parent))
from reference.momentum_inflow import blade_element_loads, local_momentum_gains  # noqa: E402


@pytest.fixture(scope="module", params=["ch47-model", "h34"])
def setup(request):
    st = rotor_structure(request.param, n_modes=5, n_elements=20)
    p = st.props
    flap = p.servoflaps[0]
    fi = st.flap(flap.span, flap.lift, flap.moment)
    shifted, sflaps = disk_moment_integrals(
        st.modes,
        st.aero,
        [(flap.span, flap.lift)],
        root_cutout=p.root_cutout,
        tip_loss=p.tip_loss,
        sigma_a=st.sigma_a,
    )
    return st, flap, fi, shifted, sflaps


def _gauss_on(breaks, n=6):
    x, w = np.polynomial.legendre.leggauss(n)
    rs, ws = [], []
    for lo, hi in zip(breaks[:-1], breaks[1:], strict=True):
        rs.append(0.5 * (hi - lo) * x + 0.5 * (hi + lo))
        ws.append(0.5 * (hi - lo) * w)
    return np.concatenate(rs), np.concatenate(ws)


def _blade_element(st, flap, state, mu, n_psi=48):
    """Azimuth-averaged blade-element [C_T, C_M, C_L] (hub reactions, disk moments)."""
    p = st.props
    N = p.blades
    a, ad, lam, th, eta = state
    lo, hi = p.root_cutout, p.tip_loss
    f1, f2 = flap.span[0], min(flap.span[1], hi)
    nodes = st.modes.stations
    breaks = np.unique(np.concatenate([[lo, hi, f1, f2], nodes[(nodes > lo) & (nodes < hi)]]))
    r, w = _gauss_on(breaks)
    W, S, T = st.modes.evaluate(r)
    in_flap = (r > f1) & (r < f2)
    sa = st.sigma_a
    hub_sum, disk_sum = np.zeros(3), np.zeros(3)
    for psi in 2 * math.pi * np.arange(n_psi) / n_psi:
        psq = psi + 2 * math.pi * np.arange(N) / N
        lift = np.zeros((N, r.size))
        for q, pq in enumerate(psq):
            c, s = math.cos(pq), math.sin(pq)
            aq = a[0] + a[1] * c + a[2] * s
            adq = ad[0] + (ad[1] + a[2]) * c + (ad[2] - a[1]) * s
            thq = th[0] + th[1] * c + th[2] * s
            etq = eta[0] + eta[1] * c + eta[2] * s
            uT = r + mu * s
            uP = lam[0] + r * (lam[1] * c + lam[2] * s) + mu * c * (S @ aq) + W @ adq
            alpha = thq + T @ aq - uP / uT
            lift[q] = sa / N * 0.5 * (uT**2 * alpha + np.where(in_flap, flap.lift * uT**2 * etq, 0))
        hub, disk = blade_element_loads(r, w, lift, psq, p.hinge_offset)
        hub_sum += hub
        disk_sum += disk
    return hub_sum / n_psi, disk_sum / n_psi


def _state(nm, seed):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(3, nm)) * 0.01
    ad = rng.normal(size=(3, nm)) * 0.01
    return a, ad, rng.normal(size=3) * 0.01, rng.normal(size=3) * 0.02, rng.normal(size=3) * 0.02


def _gamma_times(G, G_eta, state):
    a, ad, lam, th, eta = state
    return (
        G["Gamma_a"] @ a.ravel()
        + G["Gamma_a_dot"] @ ad.ravel()
        + G["Gamma_lambda"] @ lam
        + G["Gamma_theta_r"] @ th
        + G_eta @ eta
    )


@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_gamma_matrices_equal_blade_element_summation(setup, mu):
    """Both forcings' [C_T, C_M, C_L]_aero of a random MBC state equal the azimuth-averaged
    blade-element sum over the blades (1e-12 relative): the thesis's Gamma (e x root shear)
    and the disk-moment Gamma (int r dF_z)."""
    st, flap, fi, shifted, sflaps = setup
    e = st.props.hinge_offset
    for seed in range(3):
        state = _state(st.n_modes, seed)
        hub_ref, disk_ref = _blade_element(st, flap, state, mu)
        hub = _gamma_times(mbc.gamma_matrices(st.aero, mu, e), mbc.gamma_eta(fi, mu, e), state)
        D = disk_moment_gammas(st.aero, shifted, [fi], sflaps, mu, e)
        disk = _gamma_times(D, D["Gamma_eta"], state)
        scale = np.abs(disk_ref).max()
        np.testing.assert_allclose(hub, hub_ref, atol=1e-12 * scale, rtol=0)
        np.testing.assert_allclose(disk, disk_ref, atol=1e-12 * scale, rtol=0)


def test_disk_moment_is_about_r_lift_over_e_times_the_hub_reaction(setup):
    """Issue 22: for the same cyclic loading the disk moment exceeds e x root shear by the
    lift's mean radius over the hinge offset (0.7 / 0.042 ~ 17 on the model CH-47)."""
    st, flap, fi, shifted, sflaps = setup
    e = st.props.hinge_offset
    hub = mbc.gamma_matrices(st.aero, 0.0, e)["Gamma_theta_r"]
    disk = disk_moment_gammas(st.aero, shifted, [fi], sflaps, 0.0, e)["Gamma_theta_r"]
    ratio = disk[2, 2] / hub[2, 2]  # C_L per theta_s (cyclic pitch, uniform along span)
    r_lift = shifted.F[2] / st.aero.F[2]  # int r^3 / int r^2 over [r_c, B]
    assert ratio == pytest.approx(r_lift / e, rel=1e-12)
    assert 0.7 < r_lift < 0.8
    if "CH-47" in st.props.name:
        assert 16 < ratio < 19
    assert np.allclose(disk[0], hub[0])  # thrust row unchanged


def test_pitt_peters_hover_gains_are_local_momentum_theory():
    """Thesis App. C: in axial flight the Pitt-Peters gains L equal momentum theory's; in hover
    dlambda_0/dC_T = 1/(4 lambda_i), dlambda_c/dC_M = -1/lambda_i, dlambda_s/dC_L = 1/lambda_i
    for a given aerodynamic load (with disk moments that load is the disk's own)."""
    for ct in (0.004, 0.0085, 0.012):
        state = trim_inflow(FlightCondition(0.0), ct)
        _, L = pitt_peters_matrices(state)
        ref = local_momentum_gains(state.lambda_i)
        np.testing.assert_allclose(L, ref, atol=1e-12 / state.lambda_i, rtol=0)
        assert ref[2, 2] == pytest.approx(1 / math.sqrt(ct / 2), rel=1e-12)


@pytest.fixture(scope="module", params=["ch47-model", "h34"])
def full_structure(request):
    return rotor_structure(request.param)


@pytest.mark.parametrize("mu", [0.0, 0.2, 0.4])
def test_disk_moment_model_is_stable_and_keeps_the_collective(full_structure, mu):
    """With the disk-moment forcing both rotors stay stable at mu 0-0.4; in hover the
    collective (thrust per theta_0 and eta_0) is unchanged (1e-12): the C_T row is the same."""
    model = build_model(full_structure, FlightCondition(mu))
    disk = with_disk_moment_forcing(model)
    assert np.max(disk.eigenvalues().real) < -0.05
    if mu == 0.0:
        w = [0.0, 1.0, 3.0, 4.0]
        G0, G1 = model.frequency_response(w), disk.frequency_response(w)
        for j in (0, 3):
            np.testing.assert_allclose(G1[:, 0, j], G0[:, 0, j], rtol=1e-12, atol=0)


@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_steady_inflow_follows_the_disk_loads(full_structure, mu):
    """At zero frequency the inflow states satisfy lambda = L [C_T, C_M, C_L]_disk (Eq. C.2
    with lambda' = 0) for the disk-moment loads of the steady state: the hub-reaction forcing is
    gone from the inflow rows, the disk's is in."""
    model = build_model(full_structure, FlightCondition(mu))
    disk = with_disk_moment_forcing(model)
    A, (B0, _, _), _, _ = disk.angle_form()
    n = A.shape[0]
    _, L = pitt_peters_matrices(disk.inflow)
    n_modes = full_structure.n_modes
    il = slice(6 * n_modes, 6 * n_modes + 3)
    C_aero, D_aero = disk.parts["C_aero"], disk.parts["D_aero"]
    for j in range(3, B0.shape[1]):  # the servoflap inputs (theta states are inputs here)
        x = -np.linalg.solve(A, B0[:, j])
        u = np.zeros(D_aero.shape[1])
        u[j] = 1.0
        y = C_aero[:, :n] @ x + D_aero @ u
        np.testing.assert_allclose(x[il], L @ y, atol=1e-12 * np.abs(x[il]).max(), rtol=0)


def test_disk_forcing_needs_dynamic_inflow(full_structure):
    with pytest.raises(RotorInputError, match="inflow='dynamic'"):
        with_disk_moment_forcing(build_model(full_structure, inflow="off"))
