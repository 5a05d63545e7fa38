"""Tests of the sampled-data N/rev LQG (hhc.controllers.lqg) on the CH-47 model rotor.

Plants: ``make_plant("ch47-model", FlightCondition(0.2), actuators="servoflap" | "swashplate")``
(63 states, 3 inputs in degrees, outputs CT, CM, CL in g units for the design).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.integrate as si

from hhc.controllers.lqg import (
    LQGController,
    LQGDesign,
)
from hhc.core.discrete import discretize, zoh
from hhc.core.disturbance import HubDisturbance
from hhc.core.plant import make_plant
from hhc.core.simulation import simulate
from hhc.errors import DesignError, InputError
from hhc.models import FlightCondition

K_STEPS = 64
ACTUATORS = ("servoflap", "swashplate")
# 0.1 g of N/rev thrust plus some hub moments (note: on this model the steady-state command
# that cancels it exceeds the +-5 deg flap / +-3 deg pitch limits; the linear simulation
# records limit events, which are not the subject here)
DISTURBANCE = HubDisturbance(amplitude=(0.1, 0.05, 0.05), phase_deg=(0.0, 30.0, 60.0))


@pytest.fixture(scope="module", params=ACTUATORS)
def setup(request):
    plant = make_plant("ch47-model", FlightCondition(0.2), actuators=request.param)
    dp = discretize(plant, K_STEPS)
    ctrl = LQGController(plant)
    rep = ctrl.report(dp.dt)
    return plant, dp, ctrl, rep


@pytest.fixture(scope="module")
def servoflap_plant():
    return make_plant("ch47-model", FlightCondition(0.2), actuators="servoflap")


@pytest.fixture(scope="module")
def servoflap_ctrl(servoflap_plant):
    """The default design on the servoflap plant (shared; tests must not mutate it)."""
    return LQGController(servoflap_plant)


def _closed_loop_matrix(plant, ctrl, input_gain=None):
    """Continuous closed loop of the plant (g units) with the controller, independently
    assembled; ``input_gain`` (m,) multiplies the commands at the plant input."""
    gi = 1.0 / plant.g_reference
    C, D = plant.C * gi[:, None], plant.D * gi[:, None]
    Gm = np.diag(np.ones(plant.n_inputs) if input_gain is None else input_gain)
    assert np.allclose(ctrl.Dk, 0.0)
    B = plant.B @ Gm
    return np.block([[plant.A, B @ ctrl.Ck], [ctrl.Bk @ C, ctrl.Ak + ctrl.Bk @ D @ Gm @ ctrl.Ck]])


# ---------------------------------------------------------------------------------------------
# stability
# ---------------------------------------------------------------------------------------------
def test_continuous_closed_loop_stable(setup):
    plant, _, ctrl, rep = setup
    lam = np.linalg.eigvals(_closed_loop_matrix(plant, ctrl))
    assert lam.real.max() < -1e-3
    assert rep["continuous"]["stable"]
    assert rep["continuous"]["max_real_eig"] == pytest.approx(lam.real.max(), rel=1e-6)
    # separation principle: closed-loop poles = LQR poles U Kalman poles
    expected = np.concatenate([ctrl.lqr_poles, ctrl.kalman_poles])
    assert lam.size == expected.size
    for z in expected:
        assert np.min(np.abs(lam - z)) < 1e-6 * max(1.0, abs(z))


def test_discrete_closed_loop_stable(setup):
    plant, dp, ctrl, rep = setup
    Ad, Bd, Ck, Dk = ctrl.discrete(dp.dt)
    # closed loop with the simulation's own ZOH plant (independent of zoh_discretize); the
    # sampled output y_k = C x_k + D u_k keeps the plant's feedthrough D: the pitch actuator's
    # acceleration follows its command directly, and with the cg off the pitch axis (the
    # calibrated model CH-47) pitch acceleration loads the hub inertially (m*_theta_r != 0)
    gi = 1.0 / plant.g_reference
    C, D = plant.C * gi[:, None], plant.D * gi[:, None]
    assert np.allclose(Dk, 0.0)
    Acl = np.block([[dp.Phi, dp.Gamma @ Ck], [Bd @ C, Ad + Bd @ D @ Ck]])
    rho = np.max(np.abs(np.linalg.eigvals(Acl)))
    assert rho < 0.999
    chk = ctrl.discrete_checks[dp.dt]
    assert chk["stable"] and chk["spectral_radius"] == pytest.approx(rho, rel=1e-9)
    assert rep["discrete"]["stable"]
    assert not ctrl.events


# ---------------------------------------------------------------------------------------------
# vibration reduction in the sampled simulation
# ---------------------------------------------------------------------------------------------
def test_simulated_vibration_reduction(setup):
    plant, dp, ctrl, _ = setup
    res = simulate(dp, ctrl, revolutions=80, disturbance=DISTURBANCE)
    base, final = res.baseline_vibration(), res.final_vibration()
    assert base == pytest.approx(math.sqrt(0.1**2 + 0.05**2 + 0.05**2), rel=1e-9)
    assert final < 0.1 * base  # > 90 % reduction
    assert final < 1e-6 * base  # exact N/rev rejection by the internal model
    assert res.converged_rev() is not None and res.converged_rev() < 40
    assert not [e for e in res.events if e["kind"] == "discrete_unstable"]
    assert np.all(np.isfinite(res.commands))


# ---------------------------------------------------------------------------------------------
# frequency-domain report
# ---------------------------------------------------------------------------------------------
def test_sensitivity_at_harmonic_vanishes(setup):
    plant, _, ctrl, rep = setup
    assert rep["harmonic"] == plant.harmonic == 3
    sv = np.asarray(rep["sensitivity_at_harmonic"])
    assert sv.shape == (3,)
    assert sv.max() < 1e-6
    assert np.max(rep["discrete"]["sensitivity_at_harmonic"]) < 1e-6
    # far above N/rev the loop does nothing: S -> I (S(0) is reported, see the washout test)
    assert np.allclose(ctrl.sensitivity([100.0])[0], np.eye(3), atol=0.05)
    assert np.asarray(rep["sensitivity_at_zero"]).shape == (3,)
    peak = rep["sensitivity_peak"]
    assert 1.0 < peak < 3.0 and 0.01 < rep["sensitivity_peak_per_rev"] < 100.0
    # the peak is a maximum of sigma_max(S) (checked on a grid)
    grid = np.linspace(0.5, 10.0, 400)
    grid_max = np.linalg.svd(ctrl.sensitivity(grid), compute_uv=False)[:, 0].max()
    assert peak >= grid_max * (1 - 1e-9)


def test_input_margins_reported_and_finite(setup):
    plant, _, _, rep = setup
    for rpt in (rep, rep["discrete"]):
        margins = rpt["input_margins"]
        assert [m["input"] for m in margins] == list(plant.input_names)
        for m in margins:
            assert math.isfinite(m["gain_margin_db"]) and m["gain_margin_db"] > 3.0
            assert math.isfinite(m["phase_margin_deg"]) and m["phase_margin_deg"] > 30.0
            assert 0.3 < m["stability_margin"] <= 1.0
            assert math.isfinite(m["gain_crossover_per_rev"])
            assert math.isfinite(m["phase_crossover_per_rev"])
        dm = rpt["disk_margin"]
        assert 0.3 < dm["alpha"] < 2.0
        assert math.isfinite(dm["gain_margin_db"]) and dm["gain_margin_db"] > 3.0
        assert dm["phase_margin_deg"] > 20.0


def test_gain_margin_matches_closed_loop_eigenvalues(setup):
    """Scaling one command channel by the reported gain margin puts the closed loop on the
    stability boundary (independent check of the frequency-domain margin)."""
    plant, _, ctrl, rep = setup
    for i, m in enumerate(rep["input_margins"]):
        k = 10 ** (m["gain_margin_upper_db"] / 20)
        gains = np.ones(plant.n_inputs)
        gains[i] = 0.98 * k
        assert np.linalg.eigvals(_closed_loop_matrix(plant, ctrl, gains)).real.max() < 0
        gains[i] = 1.02 * k
        assert np.linalg.eigvals(_closed_loop_matrix(plant, ctrl, gains)).real.max() > 0


# ---------------------------------------------------------------------------------------------
# exact discretization
# ---------------------------------------------------------------------------------------------
def test_discrete_controller_matches_fine_integration(servoflap_ctrl):
    ctrl = servoflap_ctrl
    h = 2 * math.pi / K_STEPS
    Ad, Bd, Ck, Dk = ctrl.discrete(h)
    np.testing.assert_array_equal(Ck, ctrl.Ck)
    np.testing.assert_array_equal(Dk, ctrl.Dk)
    rng = np.random.default_rng(1)
    nk = ctrl.n_states
    # held step in CT from rest, then random held samples from a random state
    cases = [
        (np.zeros(nk), np.tile([1.0, 0.0, 0.0], (4, 1))),
        (rng.standard_normal(nk), rng.standard_normal((4, 3))),
    ]
    for xi0, ys in cases:
        xi_d = xi0.copy()
        xi_c = xi0.copy()
        for y in ys:
            xi_d = Ad @ xi_d + Bd @ y
            sol = si.solve_ivp(
                lambda t, x, y=y: ctrl.Ak @ x + ctrl.Bk @ y,
                (0.0, h),
                xi_c,
                method="DOP853",
                rtol=1e-12,
                atol=1e-14,
            )
            xi_c = sol.y[:, -1]
            scale = max(1.0, np.max(np.abs(xi_c)))
            assert np.max(np.abs(xi_d - xi_c)) < 1e-8 * scale
    # the command sequence of the step response agrees too
    assert np.allclose(Ck @ xi_d, Ck @ xi_c, rtol=1e-8, atol=1e-12)


def test_zoh_discretize_small_system():
    A = np.array([[0.0, 1.0], [-4.0, -0.4]])
    B = np.array([[0.0], [1.0]])
    h = 0.3
    Phi, Gam = zoh(A, B, h)
    sol = si.solve_ivp(lambda t, x: A @ x + B[:, 0], (0.0, h), [0.0, 0.0], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(Gam[:, 0], sol.y[:, -1], atol=1e-10)
    np.testing.assert_allclose(
        Phi @ [1.0, 0.0],
        si.solve_ivp(lambda t, x: A @ x, (0.0, h), [1.0, 0.0], rtol=1e-12, atol=1e-14).y[:, -1],
        atol=1e-10,
    )


def test_discrete_instability_is_reported(servoflap_plant, servoflap_ctrl):
    """At 8 steps per rev the two holds (~N h = 2.4 rad of lag at N/rev) destabilize the
    loop: raised by default, recorded as an event on request."""
    h = 2 * math.pi / 8
    ctrl = servoflap_ctrl
    with pytest.raises(DesignError, match="spectral radius"):
        ctrl.discrete(h)
    assert ctrl.discrete_checks[h]["spectral_radius"] > 1.0
    ctrl_ev = LQGController(servoflap_plant, on_unstable="event")
    Ad, Bd, Ck, Dk = ctrl_ev.discrete(h)
    assert Ad.shape == (ctrl_ev.n_states, ctrl_ev.n_states)
    ev = [e for e in ctrl_ev.events if e["kind"] == "discrete_unstable"]
    assert len(ev) == 1 and "spectral radius" in ev[0]["detail"]
    ctrl_ev.reset()
    assert ctrl_ev.events == []
    ctrl_ev.discrete(h)  # cached matrices, the event is logged again after reset
    assert len(ctrl_ev.events) == 1
    rep = ctrl_ev.report(h, n_freq=200)
    assert rep["discrete"]["stable"] is False and rep["discrete"]["input_margins"] is None
    assert len(ctrl_ev.events) == 1  # the report does not add events


def test_aggressive_design_unstable_when_sampled_shows_in_simulation(servoflap_plant):
    """q_vib = 1e6: stable in continuous time, unstable at 64 steps/rev; the simulation
    result carries the event (or the simulation is refused with the default "raise")."""
    dp = discretize(servoflap_plant, K_STEPS)
    ctrl = LQGController(servoflap_plant, q_vib=1e6, on_unstable="event")
    assert ctrl.closed_loop_poles.real.max() < 0
    res = simulate(dp, ctrl, revolutions=3, disturbance=DISTURBANCE)
    ev = [e for e in res.events if e["kind"] == "discrete_unstable"]
    assert len(ev) == 1
    rho = ctrl.discrete_checks[dp.dt]["spectral_radius"]
    assert rho > 1.0 and f"{rho:.6g}" in ev[0]["detail"]
    ctrl_raise = LQGController.from_design(servoflap_plant, ctrl.design)
    with pytest.raises(DesignError, match="discrete closed loop unstable"):
        simulate(dp, ctrl_raise, revolutions=3)


# ---------------------------------------------------------------------------------------------
# design options
# ---------------------------------------------------------------------------------------------
def test_damped_internal_model_gives_finite_rejection(servoflap_plant):
    rejection = []
    for zeta in (0.001, 0.02):
        ctrl = LQGController(servoflap_plant, disturbance_damping=zeta)
        assert ctrl.closed_loop_poles.real.max() < 0
        S_N = ctrl.sensitivity([float(servoflap_plant.harmonic)])[0]
        rejection.append(np.linalg.svd(S_N, compute_uv=False).max())
    # no longer a transmission zero; attenuation degrades quickly with the damping
    assert 1e-6 < rejection[0] < 0.1 < rejection[1] < 1.0


def test_washout_leaves_trim_untouched(setup):
    plant, dp, base, rep = setup
    ctrl = LQGController(plant, washout_per_rev=0.3)
    rw = ctrl.report(dp.dt, n_freq=400)
    np.testing.assert_allclose(rw["sensitivity_at_zero"], 1.0, atol=1e-9)
    np.testing.assert_allclose(ctrl.controller_response([0.0])[0], 0.0, atol=1e-9)
    assert np.max(rw["sensitivity_at_harmonic"]) < 1e-6
    assert rw["continuous"]["stable"] and rw["discrete"]["stable"]
    # margins of the washed-out design stay close to the plain design's
    assert rw["disk_margin"]["alpha"] == pytest.approx(rep["disk_margin"]["alpha"], rel=0.1)
    res = simulate(dp, ctrl, revolutions=60, disturbance=DISTURBANCE)
    assert res.final_vibration() < 1e-6 * res.baseline_vibration()
    with pytest.raises(InputError, match=r"washout_per_rev must be 0 \(off\) or in"):
        LQGController(plant, washout_per_rev=2.0)


def test_input_noise_activates_plant_state_correction(servoflap_plant, servoflap_ctrl):
    n = servoflap_plant.n_states
    # documented: without input noise the plant-state gain vanishes (open-loop model copy);
    # the default (100 deg^2 rad) makes the estimator correct the plant states
    bare = LQGController(servoflap_plant, input_noise=0.0)
    assert np.max(np.abs(bare.L[:n])) < 1e-10 * np.max(np.abs(bare.L))
    assert np.max(np.abs(servoflap_ctrl.L[:n])) > 1e-6 * np.max(np.abs(servoflap_ctrl.L))
    ltr = LQGController(servoflap_plant, input_noise=1e4)
    assert np.max(np.abs(ltr.L[:n])) > 0.0
    assert ltr.closed_loop_poles.real.max() < 0
    S_N = ltr.sensitivity([float(servoflap_plant.harmonic)])[0]
    assert np.abs(S_N).max() < 1e-6


def test_per_channel_weights_and_from_design(servoflap_plant):
    d = LQGDesign(q_vib=[1.0, 0.5, 0.5], r_u=[0.01, 0.02, 0.02], measurement_noise=[1, 2, 2])
    ctrl = LQGController.from_design(servoflap_plant, d)
    assert ctrl.design is d
    assert ctrl.closed_loop_poles.real.max() < 0
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.q_vib = 2.0  # type: ignore[misc]
    sys = ctrl.state_space()
    assert sys.ninputs == 3 and sys.noutputs == 3 and sys.nstates == ctrl.n_states


# ---------------------------------------------------------------------------------------------
# parameter validation
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"q_vib": -1.0}, r"q_vib must be > 0"),
        ({"q_vib": 0.0}, r"q_vib must be > 0"),
        ({"q_vib": float("nan")}, r"q_vib must be finite"),
        ({"q_vib": [1.0, 2.0]}, r"q_vib must be a scalar or have 3 entries"),
        ({"q_vib": [[1.0]]}, r"q_vib must be a scalar or a non-empty 1-D list"),
        ({"q_vib": "big"}, r"q_vib must be a real number"),
        ({"r_u": 0.0}, r"r_u must be > 0"),
        ({"r_u": -0.01}, r"r_u must be > 0"),
        ({"r_u": [0.01, float("inf"), 0.01]}, r"r_u must be finite"),
        ({"q_state": -1e-3}, r"q_state must be >= 0"),
        ({"q_state": [1.0, 2.0]}, r"q_state must be a scalar"),
        ({"process_noise": 0.0}, r"process_noise must be > 0"),
        ({"process_noise": float("nan")}, r"process_noise must be finite"),
        ({"measurement_noise": -1.0}, r"measurement_noise must be > 0"),
        ({"measurement_noise": 0.0}, r"measurement_noise must be > 0"),
        ({"input_noise": -1.0}, r"input_noise must be >= 0"),
        ({"disturbance_damping": -0.01}, r"disturbance_damping = .* allowed range \[0, 0.1\]"),
        ({"disturbance_damping": 0.5}, r"disturbance_damping = .* allowed range \[0, 0.1\]"),
        ({"disturbance_damping": float("nan")}, r"disturbance_damping must be a finite real"),
        ({"washout_per_rev": -0.1}, r"washout_per_rev = -0.1 is outside the allowed range >= 0"),
        ({"washout_per_rev": float("inf")}, r"washout_per_rev must be a finite real number"),
        ({"harmonic": 0}, r"harmonic \(None or\) must be an integer >= 1"),
        ({"harmonic": 2.5}, r"harmonic \(None or\) must be an integer >= 1"),
        ({"harmonic": True}, r"harmonic \(None or\) must be an integer >= 1"),
        ({"on_unstable": "ignore"}, r"on_unstable = 'ignore'; allowed: raise, event"),
    ],
)
def test_bad_parameters_raise(servoflap_plant, kwargs, match):
    with pytest.raises(InputError, match=match) as info:
        LQGController(servoflap_plant, **kwargs)
    assert isinstance(info.value, ValueError)


def test_bad_dt_raises(servoflap_ctrl):
    ctrl = servoflap_ctrl
    for dt in (0.0, -0.1, float("nan"), "0.1"):
        with pytest.raises(InputError, match=r"dt_psi \(rad of azimuth\) (must be|= .* > 0)"):
            ctrl.discrete(dt)
    with pytest.raises(InputError, match="n_freq must be an integer >= 200"):
        ctrl.report(n_freq=10)


def test_unstabilizable_designs_are_reported(servoflap_plant):
    p = servoflap_plant
    two_inputs = dataclasses.replace(p, B=p.B[:, :2], D=p.D[:, :2], input_names=p.input_names[:2])
    with pytest.raises(DesignError, match="unstabilizable design: 2 plant inputs"):
        LQGController(two_inputs)
    B = p.B.copy()
    B[:, 2] = B[:, 1]  # two identical command channels: P(jN) has rank 2
    D = p.D.copy()
    D[:, 2] = D[:, 1]
    rank_deficient = dataclasses.replace(p, B=B, D=D)
    with pytest.raises(DesignError, match="transmission zero at the internal-model"):
        LQGController(rank_deficient)
    assert issubclass(DesignError, ValueError)


def test_riccati_solutions_are_python_controls():
    """The LQG solves its two Riccati equations with scipy (no python-control import at run
    time); the gains and poles are those of ``control.lqr`` and ``control.lqe`` (G = I), on a
    random stabilizable and detectable system, to round-off."""
    import control

    from hhc.controllers import lqg

    rng = np.random.default_rng(7)
    n, m, p = 6, 2, 3
    A = rng.standard_normal((n, n)) - 2.0 * np.eye(n)
    B, C = rng.standard_normal((n, m)), rng.standard_normal((p, n))
    Q, R = np.eye(n), np.diag([1.0, 2.0])
    K, poles = lqg._lqr(A, B, Q, R)
    K_ref, _, E_ref = control.lqr(A, B, Q, R)
    np.testing.assert_allclose(K, K_ref, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(E_ref), rtol=1e-9)
    QN, RN = np.diag(rng.uniform(0.5, 2.0, n)), np.diag([0.1, 0.2, 0.3])
    L, est = lqg._lqe(A, C, QN, RN)
    L_ref, _, F_ref = control.lqe(A, np.eye(n), C, QN, RN)
    np.testing.assert_allclose(L, L_ref, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(np.sort_complex(est), np.sort_complex(F_ref), rtol=1e-9)
