"""python-control interop: the plant in g units and seconds, the controllers as python-control
systems with named signals, and python-control systems as controllers.  Every closed loop built
in python-control is checked against the toolbox's own simulation or loop analysis."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from hhc.analysis.loop import loop_spectral_radius
from hhc.controllers.base import OpenLoopInput
from hhc.controllers.compensators import (
    StateSpaceController,
    hhc_compensator,
    hhc_update_system,
)
from hhc.controllers.lqg import LQGController
from hhc.controllers.tmatrix import HHCWeights, TMatrixController, fixed_point
from hhc.conventions import harmonic_vector_names, tmatrix_from_response
from hhc.core.disturbance import HubDisturbance
from hhc.core.simulation import simulate
from hhc.errors import InputError
from hhc.studies.scenario import default_study, plant_of

#: hub disturbance (g) and its phases (deg) used throughout
AMP, PHASE = np.array([0.05, 0.02, 0.02]), np.array([0.0, 30.0, -60.0])


@pytest.fixture(scope="module")
def hover():
    """The model CH-47 servoflap plant in hover (LTI) and its discretization at 64 steps."""
    return plant_of(default_study().with_values({"flight.mu": 0.0}))


def _hub_samples(pl, K, R):
    """The hub disturbance A cos(N psi + phi) [g] at every sample (independent of hhc)."""
    psi = 2 * math.pi / K * np.arange(R * K)
    return AMP[:, None] * np.cos(pl.harmonic * psi[None, :] + np.radians(PHASE)[:, None])


def _closed(P, C, names):
    """P and C closed in python-control (names connect them, no sign added: C must be made
    with ``sign=+1``, u = +C y) with an additive disturbance ``<name>_d`` on each of P's
    outputs; outputs: P's (disturbed) outputs and C's outputs."""
    Pr = control.ss(
        P.A, P.B, P.C, P.D, dt=P.dt, inputs=P.input_labels, outputs=[f"{n}_p" for n in names]
    )
    sums = [control.summing_junction([f"{n}_p", f"{n}_d"], n, dt=P.dt) for n in names]
    return control.interconnect(
        [Pr, C, *sums],
        inplist=[f"{n}_d" for n in names],
        outlist=[*names, *C.output_labels],
        dt=P.dt,
    )


def test_state_space_in_g_and_seconds_gives_the_tmatrix(hover):
    """The frequency response of state_space(units='g', time='s') at N Omega rad/s is the
    plant's T-matrix; in coefficients it is g_reference times larger; in psi-time the same
    response is at N per rev."""
    pl, _ = hover
    N, Om = pl.harmonic, pl.omega
    G_s = pl.state_space(units="g", time="s")(1j * N * Om)
    np.testing.assert_allclose(tmatrix_from_response(G_s), pl.tmatrix(), rtol=1e-10, atol=1e-14)
    G_c = pl.state_space(units="coefficient")(1j * N)
    np.testing.assert_allclose(G_c, G_s * pl.g_reference[:, None], rtol=1e-10)
    sys = pl.state_space(units="g", time="s")
    assert sys.input_labels == list(pl.input_names) and sys.output_labels == ["CT", "CM", "CL"]
    with pytest.raises(InputError, match="units = 'G'; allowed: 'g', 'coefficient'"):
        pl.state_space(units="G")
    with pytest.raises(InputError, match="time = 'sec'; allowed: 'psi', 's'"):
        pl.state_space(time="sec")


def test_forced_response_equals_simulate(hover):
    """python-control's own ZOH discretization of state_space(units='g', time='s'), driven by
    the held commands of an open-loop run, gives the simulation's hub loads in g."""
    pl, dp = hover
    K, R = dp.steps_per_rev, 3
    u = np.array([0.3, -0.1, 0.2, 0.0, -0.25, 0.15])
    sim = simulate(dp, OpenLoopInput(u), revolutions=R)
    h_s = dp.dt / pl.omega
    sysd = control.sample_system(pl.state_space(units="g", time="s"), h_s, method="zoh")
    t = h_s * np.arange(R * K)
    resp = control.forced_response(sysd, t, sim.commands.T)
    y = sim.outputs / pl.g_reference[None, :]
    np.testing.assert_allclose(resp.outputs.T, y, rtol=1e-9, atol=1e-12 * np.abs(y).max())
    # the toolbox's discrete plant is the same system
    sd = dp.state_space(time="s")
    assert math.isclose(sd.dt, h_s, rel_tol=1e-12)
    np.testing.assert_allclose(sd.A, sysd.A, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(sd.B, sysd.B, rtol=1e-9, atol=1e-12)


def test_lqg_compensator_closes_in_python_control(hover):
    """The LQG's sampled compensator closed with the discrete plant in python-control (named
    signals, no scaling) reproduces the simulation under an N/rev hub disturbance."""
    pl, dp = hover
    K, R = dp.steps_per_rev, 4
    lqg = LQGController(pl)
    sim = simulate(dp, lqg, revolutions=R, disturbance=HubDisturbance(AMP, PHASE))
    Kc = lqg.compensator(dp.dt, sign=+1)
    assert Kc.input_labels == ["CT", "CM", "CL"] and Kc.output_labels == list(pl.input_names)
    assert Kc.dt == dp.dt and lqg.compensator().dt == 0
    cl = _closed(dp.state_space(), Kc, list(pl.output_names))
    resp = control.forced_response(cl, dp.dt * np.arange(R * K), _hub_samples(pl, K, R))
    y = sim.outputs / pl.g_reference[None, :]
    np.testing.assert_allclose(resp.outputs[:3].T, y, atol=1e-10 * np.abs(y).max())
    np.testing.assert_allclose(resp.outputs[3:].T, sim.commands, atol=1e-9)
    # the same compensator in seconds has its dt in seconds
    assert math.isclose(lqg.compensator(dp.dt, time="s").dt, dp.dt / pl.omega)


def _lifted(Ph, D, dt):
    """The plant's revolution map held over D revolutions, measured on the last (lifted)."""
    if D == 1:
        return Ph
    A, B = Ph.A, Ph.B
    AD = np.linalg.matrix_power(A, D)
    BD = sum(np.linalg.matrix_power(A, i) for i in range(D)) @ B
    Ap = np.linalg.matrix_power(A, D - 1)
    Sp = sum(np.linalg.matrix_power(A, i) for i in range(D - 1)) @ B
    return control.ss(
        AD, BD, Ph.C @ Ap, Ph.C @ Sp + Ph.D, dt=dt,
        inputs=Ph.input_labels, outputs=Ph.output_labels,
    )  # fmt: skip


_COMPENSATORS = ("lqg-sampled", "lqg-continuous", "lqg-state-space", "hhc-lti", "hhc-update")


def _plant_and_compensator(which, pl, dp, sign):
    """(G, K, reference): a compensator made with ``sign`` and the plant it closes with, and
    the toolbox's own figure for that loop (max |pole| or max Re(pole)), independent of
    python-control's feedback."""
    if which.startswith("lqg"):
        lqg = LQGController(pl)
        if which == "lqg-sampled":
            K = lqg.compensator(dp.dt, sign=sign)
            lqg.discrete(dp.dt)  # the toolbox's own check of this loop
            return dp.state_space(), K, lqg.discrete_checks[dp.dt]["spectral_radius"]
        K = lqg.compensator(sign=sign) if which == "lqg-continuous" else lqg.state_space(sign=sign)
        return pl.state_space(units="g"), K, None
    ctl = TMatrixController(dp.tmatrix(), alpha=0.5, settle_revs=1)
    if which == "hhc-lti":
        return dp.state_space(), hhc_compensator(ctl, dp, sign=sign), None
    H = hhc_update_system(ctl, dp, sign=sign)
    return _lifted(dp.harmonic_state_space(), 2, H.dt), H, loop_spectral_radius(dp, ctl)


@pytest.mark.parametrize("which", _COMPENSATORS)
def test_every_compensator_closes_with_control_feedback(hover, which):
    """python-control's convention: ``control.feedback(G, K)`` (negative feedback, u = -K y)
    with each returned compensator is the stable loop the toolbox designs and simulates
    (max |pole| < 1 sampled, max Re < 0 continuous; equal to the toolbox's own loop analysis
    where it has one), and ``sign=+1`` is the same loop closed with ``feedback(..., sign=+1)``."""
    pl, dp = hover
    G, K, ref = _plant_and_compensator(which, pl, dp, -1)
    assert K.input_labels == list(G.output_labels)[: K.ninputs]
    poles = control.feedback(G, K).poles()
    if K.dt:
        rho = float(np.max(np.abs(poles)))
        assert rho < 1.0
        if ref is not None:
            assert rho == pytest.approx(ref, rel=1e-9)
    else:
        assert float(np.max(poles.real)) < 0.0
    _, Kp, _ = _plant_and_compensator(which, pl, dp, +1)
    np.testing.assert_allclose(Kp.C, -K.C, rtol=0, atol=0)
    poles_p = control.feedback(G, Kp, sign=+1).poles()
    np.testing.assert_allclose(np.sort_complex(poles_p), np.sort_complex(poles), atol=1e-9)


def test_state_space_controller_takes_either_sign(hover):
    """The default LQG compensator (u = -K y) run by StateSpaceController, and its sign=+1
    form run with sign=+1, both reproduce the LQG's own simulation."""
    pl, dp = hover
    lqg = LQGController(pl)
    hub = HubDisturbance(AMP, PHASE)
    ref = simulate(dp, lqg, revolutions=3, disturbance=hub)
    for ctl in (
        StateSpaceController(lqg.compensator(dp.dt)),
        StateSpaceController(lqg.compensator(dp.dt, sign=+1), sign=+1),
    ):
        sim = simulate(dp, ctl, revolutions=3, disturbance=hub)
        np.testing.assert_allclose(sim.commands, ref.commands, atol=1e-9)
    for bad in (0, 2, "+1", True):
        with pytest.raises(InputError, match=r"sign = .*allowed: -1"):
            StateSpaceController(lqg.compensator(dp.dt), sign=bad)
        with pytest.raises(InputError, match=r"sign = .*allowed: -1"):
            lqg.compensator(dp.dt, sign=bad)


@pytest.mark.parametrize("settle_revs", [0, 1], ids=["every-rev", "settle-one-rev"])
def test_hhc_update_system_is_the_simulated_loop(hover, settle_revs):
    """At the update rate the HHC is exactly LTI: closed with the plant's per-interval map in
    python-control it reproduces the simulated harmonics, and its poles are the exact loop's
    (hhc.analysis.loop.loop_spectral_radius).  With one settling revolution each command is
    held two revolutions and the second is measured."""
    pl, dp = hover
    ctl = TMatrixController(dp.tmatrix(), alpha=0.5, settle_revs=settle_revs)
    H = hhc_update_system(ctl, dp, sign=+1)
    D = settle_revs + 1
    assert H.dt == pytest.approx(2 * math.pi * D)
    # hold u over D revolutions and measure the last one: lift the revolution map
    Ph = _lifted(dp.harmonic_state_space(), D, H.dt)
    names = harmonic_vector_names(list(pl.output_names), pl.harmonic)
    cl = _closed(Ph, H, names)
    rho = float(np.max(np.abs(np.linalg.eigvals(cl.A))))
    assert rho == pytest.approx(loop_spectral_radius(dp, ctl), rel=1e-9)
    R = 12 * D
    hub = HubDisturbance(AMP, PHASE)
    sim = simulate(dp, ctl, revolutions=R, disturbance=hub)
    d = np.tile(hub.coefficients(1)[0], (R // D, 1)).T
    resp = control.forced_response(cl, H.dt * np.arange(R // D), d)
    z = sim.harmonics[D - 1 :: D]
    np.testing.assert_allclose(resp.outputs[:6].T, z, atol=1e-10 * np.abs(z).max())


def test_hhc_compensator_runs_as_a_controller_exactly(hover):
    """The Hall-Wereley compensator run by the toolbox's simulation (StateSpaceController) and
    closed in python-control give the same samples: one system, two simulators."""
    pl, dp = hover
    K, R = dp.steps_per_rev, 3
    Kc = hhc_compensator(TMatrixController(dp.tmatrix(), alpha=0.5), dp, sign=+1)
    ctl = StateSpaceController(Kc, sign=+1)
    ctl.check_signals(pl)
    sim = simulate(dp, ctl, revolutions=R, disturbance=HubDisturbance(AMP, PHASE))
    cl = _closed(dp.state_space(), Kc, list(pl.output_names))
    resp = control.forced_response(cl, dp.dt * np.arange(R * K), _hub_samples(pl, K, R))
    y = sim.outputs / pl.g_reference[None, :]
    np.testing.assert_allclose(resp.outputs[:3].T, y, atol=1e-10 * np.abs(y).max())


def test_hhc_compensator_has_the_hhc_fixed_point(hover):
    """Under a steady N/rev disturbance the LTI equivalent settles where the HHC converges:
    the closed loop's response at N/rev (sensitivity at z = e^{j N h}) gives the residual
    harmonics of the HHC's fixed point (hhc.controllers.tmatrix.fixed_point, a control weight
    makes it non-zero) and of its simulation."""
    pl, dp = hover
    T = dp.tmatrix()
    w = HHCWeights(Wz=1.0, Wu=2.0 * float(np.mean(np.linalg.svd(T, compute_uv=False) ** 2)))
    ctl = TMatrixController(T, weights=w, alpha=1.0)
    cl = _closed(dp.state_space(), hhc_compensator(ctl, dp, sign=+1), list(pl.output_names))
    zN = np.exp(1j * pl.harmonic * dp.dt)
    S = cl(zN)[:3, :3]  # disturbed outputs per disturbance, at N/rev
    hub = HubDisturbance(AMP, PHASE)
    d = hub.coefficients(1)[0]
    z_lti = tmatrix_from_response(S) @ d
    z_hhc = d + T @ fixed_point(T, T, w, d)
    np.testing.assert_allclose(z_lti, z_hhc, rtol=1e-8, atol=1e-12)
    assert np.linalg.norm(z_hhc) > 0.2 * np.linalg.norm(d)  # the weight leaves a residual
    sim = simulate(dp, ctl, revolutions=40, disturbance=hub)
    np.testing.assert_allclose(sim.harmonics[-1], z_hhc, rtol=1e-7, atol=1e-12)


def test_hhc_compensator_converges_like_the_hhc_as_alpha_vanishes(hover):
    """Per update interval the LTI equivalent contracts like the HHC's exact sampled-data loop
    to second order in alpha: halving alpha divides the difference by at least 4."""
    pl, dp = hover
    K = dp.steps_per_rev
    err = []
    for alpha in (0.1, 0.05):
        ctl = TMatrixController(dp.tmatrix(), alpha=alpha)
        cl = _closed(dp.state_space(), hhc_compensator(ctl, dp, sign=+1), list(pl.output_names))
        rho_lti = float(np.max(np.abs(np.linalg.eigvals(cl.A)))) ** K
        err.append(abs(rho_lti - loop_spectral_radius(dp, ctl)))
    assert err[0] < 0.1 * 0.1**2
    assert err[1] <= err[0] / 4


def test_hhc_compensator_refuses_gains_without_phase_symmetry(hover):
    """Weights that treat the cos and sin parts differently make the HHC periodic at 2N/rev:
    no LTI equivalent, and the error says why."""
    pl, dp = hover
    T = dp.tmatrix()
    wz = np.diag([1.0, 2.0, 1.0, 1.0, 1.0, 1.0])
    ctl = TMatrixController(T, weights=HHCWeights(Wz=wz, Wu=0.1 * float(np.mean(T**2))))
    with pytest.raises(InputError, match="not a complex gain per harmonic pair"):
        hhc_compensator(ctl, dp)


def test_state_space_controller_checks_signals_and_sample_time(hover):
    pl, dp = hover
    Kc = hhc_compensator(TMatrixController(dp.tmatrix()), dp)
    with pytest.raises(InputError, match="not the simulation's sample time"):
        StateSpaceController(Kc).discrete(2 * dp.dt)
    swapped = control.ss(Kc.A, Kc.B, Kc.C, Kc.D, dt=Kc.dt, inputs=["CM", "CT", "CL"])
    with pytest.raises(InputError, match=r"inputs are \['CM', 'CT', 'CL'\]"):
        StateSpaceController(swapped).check_signals(pl)
    with pytest.raises(InputError, match="omega"):
        StateSpaceController(Kc, time="s")
