"""The plant: actuator dynamics in series with the rotor, T-matrices and the discretization.

References: the rotor model's own frequency response times the closed-form second-order
actuator transfer function (an independent path through the algebra), the exact sampled-data
frequency response of the ZOH discretization, and python-control's ``forced_response``.
"""

from __future__ import annotations

import numpy as np
import pytest

from hhc.controllers.base import OpenLoopInput
from hhc.conventions import tmatrix_from_response
from hhc.core.discrete import discretize
from hhc.core.disturbance import AirloadDisturbance, HubDisturbance
from hhc.core.plant import Actuator, make_plant
from hhc.core.simulation import simulate
from hhc.errors import InputError
from hhc.models import FlightCondition, build_model, rotor_structure


@pytest.fixture(scope="module")
def structure():
    return rotor_structure("ch47-model")


@pytest.fixture(scope="module")
def model(structure):
    return build_model(structure, FlightCondition(0.2))


@pytest.fixture(scope="module")
def plant(model):
    return make_plant(model, actuators="both")


def _actuator(w, wa, zeta):
    s = 1j * w
    return wa**2 / (s**2 + 2 * zeta * wa * s + wa**2)


def test_plant_is_rotor_times_actuators(model, plant):
    """Series connection: G_plant = G_rotor(angle inputs) * w_a^2/(s^2 + 2 zeta w_a s + w_a^2)
    per channel, to round-off (1e-12 relative)."""
    w = np.array([0.3, 1.0, 3.0, 6.5])
    Gp = plant.response(w, units="coefficient")
    Gm = model.frequency_response(w, per_degree=True)[:, :3, :]
    sw, sf = plant.group("swashplate").actuator, plant.group("servoflap").actuator
    ref = Gm.copy()
    ref[:, :, :3] *= _actuator(w, sw.bandwidth_per_rev, sw.damping)[:, None, None]
    ref[:, :, 3:] *= _actuator(w, sf.bandwidth_per_rev, sf.damping)[:, None, None]
    assert np.max(np.abs(Gp - ref)) <= 1e-12 * np.max(np.abs(ref))


@pytest.mark.parametrize("use", ["swashplate", "servoflap", "both"])
def test_actuator_selection(model, use):
    p = make_plant(model, actuators=use)
    expect = {"swashplate": 3, "servoflap": 3, "both": 6}[use]
    assert p.n_inputs == expect
    assert p.is_stable()
    assert p.tmatrix().shape == (6, 2 * expect)


def test_tmatrix_blocks_follow_convention(plant):
    """T blocks [[g_r, g_i], [-g_i, g_r]] from G(jN) in g units."""
    G = plant.response([3.0], units="g")[0]
    T = plant.tmatrix()
    assert np.allclose(T, tmatrix_from_response(G), rtol=0, atol=1e-15)
    assert np.isclose(T[0, 0], G[0, 0].real) and np.isclose(T[0, 1], G[0, 0].imag)


def test_tmatrix_from_simulation_equals_sampled_data_response(plant):
    """T identified from simulated steady state (unit N/rev input in each channel) equals the
    exact sampled-data T of the discretization to 1e-9, and tends to the continuous-time T as
    the step count grows, with the first-order error of the zero-order hold (half-step lag
    N pi / K)."""
    dp = discretize(plant, 64)
    m = plant.n_inputs
    T_sim = np.empty((6, 2 * m))
    for j in range(2 * m):
        u = np.zeros(2 * m)
        u[j] = 1.0
        res = simulate(dp, OpenLoopInput(u), revolutions=60)
        T_sim[:, j] = res.harmonics[-1]
    T_d = dp.tmatrix()
    assert np.max(np.abs(T_sim - T_d)) <= 1e-9 * np.max(np.abs(T_d))
    T_c = plant.tmatrix()
    errs = [np.max(np.abs(discretize(plant, k).tmatrix() - T_c)) for k in (64, 128, 256)]
    assert errs[0] > errs[1] > errs[2]
    assert errs[0] / errs[1] == pytest.approx(2.0, rel=0.05)  # first order in h
    # the size of the error is the hold's lag at 3/rev: |1 - e^{-j N pi/K}| ~ N pi / K
    assert errs[0] / np.max(np.abs(T_c)) < 2 * 3 * np.pi / 64


def test_open_loop_inverse_cancels_hub_disturbance(plant):
    """u = -T^-1 z0 (T square: servoflap or swashplate alone) cancels an output-additive
    disturbance in steady state (exactly, as T is the sampled-data T)."""
    p = make_plant(plant.model, actuators="servoflap")
    dp = discretize(p, 64)
    dist = HubDisturbance(amplitude=(0.05, 0.02, 0.03), phase_deg=(20.0, -50.0, 110.0))
    z0 = simulate(dp, None, revolutions=5, disturbance=dist).harmonics[-1]
    u = -np.linalg.solve(dp.tmatrix(), z0)
    res = simulate(dp, OpenLoopInput(u), revolutions=80, disturbance=dist)
    assert res.baseline_vibration() > 0.05
    assert res.final_vibration() < 1e-9 * res.baseline_vibration()


def test_airload_disturbance_is_integrated_exactly(plant):
    """The airload sinusoid is integrated exactly: the steady N/rev hub response does not depend
    on the step count and equals the continuous frequency response of its input matrix."""
    dist = AirloadDisturbance(amplitude=(0.5, 0.2, 0.1), phase_deg=(0.0, 30.0, 60.0))
    h = [
        simulate(discretize(plant, k), None, revolutions=40, disturbance=dist).harmonics[-1]
        for k in (32, 256)
    ]
    assert np.allclose(h[0], h[1], rtol=0, atol=1e-12)
    # continuous reference: G_alpha(jN) applied to the disturbance's complex amplitudes
    from hhc.models.freqresp import frequency_response

    G = frequency_response(
        plant.A, (plant.B_alpha, None, None), plant.C, (plant.D_alpha, None, None), np.array([3j])
    )[0]
    G = G / plant.g_reference[:, None]
    c = dist.coefficients(1)[0]
    a = c[0::2] - 1j * c[1::2]
    y = G @ a
    ref = np.empty(6)
    ref[0::2], ref[1::2] = y.real, -y.imag
    assert np.allclose(h[1], ref, rtol=1e-10, atol=1e-14)


def test_simulation_matches_control_forced_response(plant):
    """The lifted simulation equals python-control's forced_response of the same ZOH-discretized
    system driven by the same held command samples (1e-9 relative)."""
    import control

    dp = discretize(plant, 64)
    rng = np.random.default_rng(3)
    u = rng.normal(size=2 * plant.n_inputs)
    R = 20
    res = simulate(dp, OpenLoopInput(u), revolutions=R)
    sysd = control.ss(dp.Phi, dp.Gamma, plant.C, plant.D, dp.dt)
    t = dp.dt * np.arange(R * 64)
    resp = control.forced_response(sysd, T=t, U=res.commands.T)
    y = np.asarray(resp.outputs).T
    assert np.max(np.abs(y - res.outputs)) <= 1e-9 * np.max(np.abs(y))


def test_seconds_time_scaling(plant):
    """d/dt = Omega d/dpsi: the seconds system at omega [rad/s] equals the psi system at
    omega / Omega per rev."""
    sys_s = plant.state_space(time="s")
    w = 3.0 * plant.omega
    G_s = sys_s(1j * w)
    G_p = plant.response([3.0], units="g")[0]
    assert np.allclose(G_s, G_p, rtol=1e-10, atol=0)


def test_state_space_has_named_signals(plant):
    sys = plant.state_space()
    assert list(sys.input_labels) == list(plant.input_names)
    assert list(sys.output_labels) == ["CT", "CM", "CL"]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"bandwidth_per_rev": -1.0, "damping": 0.7, "limit_deg": 5.0}, "bandwidth_per_rev"),
        ({"bandwidth_per_rev": 10.0, "damping": 0.0, "limit_deg": 5.0}, "damping"),
        ({"bandwidth_per_rev": 10.0, "damping": 0.7, "limit_deg": 0.0}, "limit_deg"),
        (
            {"bandwidth_per_rev": float("nan"), "damping": 0.7, "limit_deg": 5.0},
            "bandwidth_per_rev",
        ),
        ({"bandwidth_per_rev": True, "damping": 0.7, "limit_deg": 5.0}, "bandwidth_per_rev"),
    ],
)
def test_bad_actuator(kwargs, match):
    with pytest.raises(InputError, match=match):
        Actuator(**kwargs)


def test_bad_actuator_choice(model):
    with pytest.raises(InputError, match="actuators"):
        make_plant(model, actuators="tail-rotor")


def test_identify_tmatrix_api(plant):
    """The public identification helper reproduces the sampled-data T (1e-9)."""
    from hhc.analysis.identify import identify_tmatrix

    p = make_plant(plant.model, actuators="servoflap")
    dp = discretize(p, 64)
    T_id = identify_tmatrix(dp, revolutions=60, amplitude_deg=0.5)
    assert np.max(np.abs(T_id - dp.tmatrix())) <= 1e-9 * np.max(np.abs(T_id))
