"""Actuator loads as time histories of a simulation (issue 19, item 3): per blade, SI.

The references are the harmonic loads of :mod:`hhc.models.actuator_loads`, computed from the
LTI model's own frequency response (:func:`hhc.models.blade_motion.blade_response`), an
independent route to the blade motion: the simulation integrates the plant in the time domain
(the periodic rotor blade by blade, or the MBC model), the harmonic response solves the
MBC model at N/rev.

* Periodic plant in hover with continuous sinusoidal commands: in hover the blade-by-blade
  rotor is time-invariant in each blade's frame, so its periodic steady state under an N/rev
  collective input is the pure N/rev harmonic of the LTI model's collective response (MBC is
  exact for the collective coordinates).  The simulation starts in that steady state; the load
  history at every sample of every blade equals Re(M exp(i N psi_q)) to the transition maps'
  tolerance (1e-10), so the mean power equals ``harmonic_power``'s 1/2 omega Im(M conj(x)) to
  1e-9 of the power amplitude and the peak equals the amplitude |M| within the sampling
  bound |M| (1 - cos(pi N / K)) of a sinusoid sampled K times per revolution.
* LTI plant with held (zero-order-hold) commands, as a digital controller applies them: the
  held staircase adds images at K +- N per rev that the harmonic response has not, and the
  actuator accelerations jump at the samples.  With the hold's fundamental (gain
  sinc(N h / 2), lag N h / 2) in the reference, the mean power (the trapezoidal rule over
  every step) converges at second order in the step h = 2 pi / K (the measured error of the
  mean, relative to the power's amplitude: servoflap 12 %, 3.3 %, 0.8 %; swashplate 3.4 %,
  0.8 %, 0.2 % at K = 64, 128, 256: most of the flap's power is reactive, so its small net
  mean is the sensitive part).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hhc.controllers.base import HarmonicController
from hhc.core.discrete import discretize
from hhc.core.loads import blade_motions
from hhc.core.periodic import PeriodicPlant
from hhc.core.plant import make_plant
from hhc.core.results import SimulationResult
from hhc.core.simulation import simulate
from hhc.errors import InputError, RunError
from hhc.models import FlightCondition, build_model
from hhc.models.actuator_loads import (
    flap_properties,
    harmonic_power,
    pitch_link_loads,
    pitch_link_moment,
    servoflap_hinge_moment,
    servoflap_loads,
)
from hhc.models.blade_motion import blade_response
from hhc.models.flap_aero import flap_section_aero
from hhc.models.properties import load_rotor

ROTOR = "ch47-model"
N = 3  # the model CH-47's blade count: the N/rev harmonic
CASES = [("servoflap", "eta_0"), ("swashplate", "theta_0")]


class Fixed(HarmonicController):
    """An open-loop N/rev command held from revolution 0."""

    def __init__(self, u):
        self.u = np.asarray(u, dtype=float)
        self.events = []

    def reset(self):
        self.events = []

    def initial_command(self):
        return self.u

    def update(self, rev, z):
        return self.u


def _command(plant, name, cos_deg=1.0, sin_deg=0.4):
    u = np.zeros(2 * plant.n_inputs)
    j = plant.input_names.index(name)
    u[2 * j], u[2 * j + 1] = cos_deg, sin_deg
    return u, j


def _steady_run(dp, u, revolutions=2):
    """A run started in the exact periodic steady state of the constant command u."""
    x0 = np.linalg.solve(np.eye(dp.Phi_rev.shape[0]) - dp.Phi_rev, dp.L_u @ u)
    return simulate(dp, Fixed(u), revolutions=revolutions, x0=x0)


def _reference(model, inp, amplitude):
    """(moment amplitude [N m], angle amplitude [rad], power stats) of the harmonic response
    to the complex input amplitude [deg] (x(psi) = Re(amplitude e^{i N psi}))."""
    resp = blade_response(model, inp, [float(N)], amplitude_deg=1.0).scaled(amplitude)
    w = N * model.structure.props.omega
    if inp == "theta_0":
        pl = pitch_link_loads(resp)
        return pl.moment[0], pl.theta_r[0], harmonic_power(pl.moment, pl.theta_r, w)
    props = model.structure.props
    aero, mass = flap_properties(props, resp.flaps[0])
    sl = servoflap_loads(resp, 0, aero=aero, mass=mass)
    return sl.hinge_moment[0], sl.eta[0], harmonic_power(sl.hinge_moment, sl.eta, w)


def _history(loads, actuators):
    if actuators == "swashplate":
        return loads.pitch_link_moment, loads.power["swashplate"]
    return loads.hinge_moment["servoflap"], loads.power["servoflap"]


@pytest.fixture(scope="module")
def hover_lti():
    return make_plant(ROTOR, FlightCondition(mu=0.0), actuators="both")


@pytest.mark.parametrize(("actuators", "inp"), CASES, ids=[c[0] for c in CASES])
def test_periodic_hover_history_is_the_harmonic_response(hover_lti, actuators, inp):
    K = 48
    plant = make_plant(hover_lti.model, actuators=actuators)
    pp = PeriodicPlant.of(plant)
    dp = discretize(pp, K, exact_commands=True).continuous_commands()
    u, j = _command(plant, inp)
    sim = _steady_run(dp, u)
    loads = sim.actuator_loads(1)
    moment, power = _history(loads, actuators)
    # the actuator's steady N/rev response to the continuous command, deg
    g = (pp.actuator_tmatrix()[2 * j : 2 * j + 2, 2 * j : 2 * j + 2] @ u[2 * j : 2 * j + 2]) @ [
        1.0,
        -1.0j,
    ]
    M, x, P = _reference(plant.model, inp, complex(g))
    psi_q = loads.psi[None, :] + 2 * np.pi * np.arange(N)[:, None] / N
    for end in (0, 1):  # at the samples and at the ends of the steps
        expected = np.real(M * np.exp(1j * N * (psi_q + end * 2 * np.pi / K)))
        assert np.max(np.abs(moment[..., end] - expected)) < 1e-9 * abs(M)
    scale = float(0.5 * N * plant.omega * abs(M) * abs(x))  # the power's amplitude
    assert abs(power.mean() - float(P.mean[0])) < 1e-9 * scale
    peak = np.max(np.abs(moment))
    assert abs(M) * math.cos(math.pi * N / K) * (1 - 1e-9) <= peak <= abs(M) * (1 + 1e-9)
    summary = sim.load_summary
    assert summary["actuator_power_W"][actuators] == pytest.approx(np.mean(np.abs(power)))
    # continuous commands: nothing jumps, the end of a step is the next sample
    np.testing.assert_allclose(moment[:, :-1, 1], moment[:, 1:, 0], rtol=0, atol=1e-10 * abs(M))


@pytest.mark.parametrize(("actuators", "inp"), CASES, ids=[c[0] for c in CASES])
def test_lti_held_commands_converge_to_the_harmonic_power(hover_lti, actuators, inp):
    plant = make_plant(hover_lti.model, actuators=actuators)
    errors = []
    for K in (64, 128, 256):
        dp = discretize(plant, K)
        u, j = _command(plant, inp)
        sim = _steady_run(dp, u)
        _, power = _history(sim.actuator_loads(1), actuators)
        h = 2 * np.pi / K
        c = (u[2 * j] - 1j * u[2 * j + 1]) * np.sinc(N * h / 2 / np.pi) * np.exp(-0.5j * N * h)
        act = plant.groups[0].actuator
        w, z = act.bandwidth_per_rev, act.damping
        g = w**2 / (w**2 - N**2 + 2j * z * w * N)  # the servo's N/rev response
        M, x, P = _reference(plant.model, inp, complex(g * c))
        scale = float(0.5 * N * plant.omega * abs(M) * abs(x))
        errors.append(abs(power.mean() - float(P.mean[0])) / scale)
    # second order in the step: the trapezoidal rule over the steps of the held commands
    # (measured 1.93-2.00); 0.8 % of the power amplitude at 256 steps per revolution
    order = [math.log2(errors[i] / errors[i + 1]) for i in range(2)]
    assert 1.8 < min(order) and max(order) < 2.2, (errors, order)
    assert errors[-1] < 0.01


def test_forward_flight_run_reports_loads_per_group():
    plant = make_plant(ROTOR, FlightCondition(mu=0.2), actuators="both")
    dp = discretize(PeriodicPlant.of(plant), 48)
    u = np.zeros(2 * plant.n_inputs)
    u[2 * plant.input_names.index("eta_0")] = 1.0
    u[2 * plant.input_names.index("theta_c") + 1] = 0.3
    sim = simulate(dp, Fixed(u), revolutions=6)
    s = sim.summary
    assert set(s["peak_hinge_moment_Nm"]) == {"servoflap"}
    assert set(s["peak_pitch_moment_Nm"]) == {"swashplate"}
    assert set(s["actuator_power_W"]) == {"swashplate", "servoflap"}
    for g in ("swashplate", "servoflap"):
        assert 0 < s["actuator_power_W"][g] <= s["peak_actuator_power_W"][g]
        assert abs(s["mean_actuator_power_W"][g]) <= s["actuator_power_W"][g]
    props = plant.model.structure.props
    r_mid = 0.5 * sum(plant.model.flaps[0])
    g_mid = props.omega**2 * r_mid * props.radius * 0.3048 / 9.80665  # ft -> m
    assert s["servoflap_centrifugal_g"]["servoflap"] == pytest.approx(g_mid, rel=1e-12)
    # the summary is the last revolution (10 % of 6, at least one)
    last = sim.actuator_loads(5)
    assert s["peak_hinge_moment_Nm"]["servoflap"] == np.max(np.abs(last.hinge_moment["servoflap"]))
    # histories: blades x samples; the power is moment x rate
    full = sim.actuator_loads()
    assert full.pitch_link_moment.shape == (N, 6 * 48, 2)
    np.testing.assert_allclose(
        full.power["swashplate"], full.pitch_link_moment * full.pitch_rate, rtol=0, atol=0
    )


def test_saved_result_keeps_the_load_summary(hover_lti):
    dp = discretize(hover_lti, 32)
    u, _ = _command(hover_lti, "eta_0")
    sim = simulate(dp, Fixed(u), revolutions=3)
    back = SimulationResult.from_dict(sim.to_dict())
    for key in ("peak_hinge_moment_Nm", "peak_pitch_moment_Nm", "actuator_power_W"):
        assert back.summary[key] == sim.summary[key]
    with pytest.raises(RunError, match="saved result"):
        back.actuator_loads()
    with pytest.raises(InputError, match="first = 2, stop = 1"):
        sim.actuator_loads(2, 1)


def test_quasi_static_inflow_has_no_load_summary():
    plant = make_plant(ROTOR, FlightCondition(mu=0.0), actuators="servoflap", inflow="quasi-static")
    sim = simulate(discretize(plant, 32), revolutions=2)
    assert "peak_hinge_moment_Nm" not in sim.summary
    with pytest.raises(RunError, match="quasi-static"):
        sim.actuator_loads()


def test_load_defaults_are_the_rotor_files_values():
    """Item 4: the load functions take the rotor file's flap aerodynamics and mass when it
    states them, thin-airfoil theory of the chord fraction (and the plate mass) otherwise."""
    props = load_rotor(ROTOR)
    fl = props.servoflaps[0]
    assert fl.hinge_moment is None and fl.mass_per_span is None  # the built-in: geometry
    aero, mass = flap_properties(props, fl)
    thin = flap_section_aero(fl.chord_fraction, effectiveness=fl.effectiveness)
    assert aero.hinge_eta == thin.hinge_eta
    stated = dataclasses.replace(fl, hinge_moment=-0.01, mass_per_span=0.002)
    props2 = props.replace(servoflaps=(stated,))
    aero2, mass2 = flap_properties(props2, props2.servoflaps[0])
    assert aero2.hinge_eta == pytest.approx(-0.01 * props.lift_slope, rel=1e-15)
    assert mass2.mass == pytest.approx(0.002 * 14.593902937 / 0.3048, rel=1e-12)  # slug/ft
    assert mass2.mass != mass.mass
    # the default of servoflap_loads is flap_properties of the response's flap
    model = build_model(props2, FlightCondition(mu=0.0))
    resp = blade_response(model, "eta_0", [3.0])
    default = servoflap_loads(resp)
    explicit = servoflap_loads(resp, aero=aero2, mass=mass2)
    np.testing.assert_array_equal(default.hinge_moment, explicit.hinge_moment)
    plain = servoflap_loads(resp, aero=thin, mass=mass)
    assert abs(default.hinge_moment[0] - plain.hinge_moment[0]) > 1e-3 * abs(plain.hinge_moment[0])


def test_blade_motions_at_the_samples_and_the_step_ends(hover_lti):
    dp = discretize(hover_lti, 32)
    u, _ = _command(hover_lti, "theta_0")
    sim = _steady_run(dp, u)
    R, K, m = 2, 32, hover_lti.n_inputs
    x0 = np.linalg.solve(np.eye(dp.Phi_rev.shape[0]) - dp.Phi_rev, dp.L_u @ u)
    args = (
        np.tile(x0, (R, 1)),  # every revolution starts in the steady state
        sim.commands.reshape(R, K, m),
        sim.u_history,
        np.zeros((R, 6)),
    )
    start, end = (blade_motions(dp, *args, at=at) for at in ("start", "end"))
    # positions and rates do not jump: the end of a step is the next sample
    np.testing.assert_allclose(end[0].theta_r[:-1], start[0].theta_r[1:], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(
        end[0].modal_rate[:-1], start[0].modal_rate[1:], rtol=1e-10, atol=1e-14
    )
    # the held command's step makes the servo acceleration jump at the samples
    assert np.max(np.abs(end[0].theta_r_acc[:-1] - start[0].theta_r_acc[1:])) > 1e-3 * np.max(
        np.abs(start[0].theta_r_acc)
    )
    with pytest.raises(InputError, match="at = 'middle'"):
        blade_motions(dp, *args, at="middle")


def test_forward_flight_loads_are_the_load_functions_on_every_blade():
    """The loads are evaluated through linear maps of each blade's motion (coefficients of
    degree 2 in its azimuth, hhc.core.loads._linear_maps); in forward flight they equal the
    load functions of hhc.models.actuator_loads applied to every blade's motion directly."""
    plant = make_plant(ROTOR, FlightCondition(mu=0.3), actuators="both")
    dp = discretize(PeriodicPlant.of(plant), 48)
    u = np.zeros(2 * plant.n_inputs)
    u[2 * plant.input_names.index("eta_c")] = 1.0
    u[2 * plant.input_names.index("theta_s") + 1] = 0.4
    x0 = np.linalg.solve(np.eye(dp.Phi_rev.shape[0]) - dp.Phi_rev, dp.L_u @ u)
    sim = simulate(dp, Fixed(u), revolutions=1, x0=x0)
    loads = sim.actuator_loads()
    V = sim.commands.reshape(1, 48, plant.n_inputs)
    aero, mass = flap_properties(
        plant.model.structure.props, plant.model.structure.props.servoflaps[0]
    )
    for end, at in enumerate(("start", "end")):
        motions = blade_motions(dp, x0[None], V, sim.u_history, np.zeros((1, 6)), at=at)
        for q, m in enumerate(motions):
            h = servoflap_hinge_moment(m, 0, aero=aero, mass=mass)["total"]
            link = pitch_link_moment(m)["total"]
            # the load histories' shortcut (the total alone) gives the same bits
            np.testing.assert_array_equal(pitch_link_moment(m, total_only=True)["total"], link)
            hq = loads.hinge_moment["servoflap"][q, :, end]
            np.testing.assert_allclose(hq, h, rtol=0, atol=1e-12 * np.max(np.abs(h)))
            lq = loads.pitch_link_moment[q, :, end]
            np.testing.assert_allclose(lq, link, rtol=0, atol=1e-12 * np.max(np.abs(link)))


def test_state_rates_at_the_step_ends_are_the_plant_equation_there():
    """The psi-derivatives at the ends of the steps (shift 1: the states at psi_{j+1} under
    the command of step j) are x' = A(psi_{j+1}) x + B(psi_{j+1}) v_j + B_alpha(psi_{j+1})
    alpha(psi_{j+1}), evaluated here directly from the periodic plant's matrices at those
    azimuths (the loads pair the operands with the matrices kept at the samples), 1e-12."""
    from hhc.core.loads import _state_rates

    pp = PeriodicPlant.of(make_plant("ch47-model", FlightCondition(0.3), actuators="both"))
    K = 16
    dp = discretize(pp, K)
    rng = np.random.default_rng(4)
    R, n, m = 2, len(pp.state_names), pp.n_inputs
    x, V, air = (
        rng.standard_normal((R, K, n)),
        rng.standard_normal((R, K, m)),
        rng.standard_normal((R, 6)),
    )
    got = _state_rates(dp, x, V, air, 1)
    psi = dp.dt * (np.arange(K) + 1)
    M = pp.matrices(psi)
    N = pp.harmonic
    alpha = (
        air[:, None, 0::2] * np.cos(N * psi)[None, :, None]
        + air[:, None, 1::2] * np.sin(N * psi)[None, :, None]
    )
    want = np.einsum("jab,rjb->rja", M.A, x) + np.einsum("jab,rjb->rja", M.B, V)
    want += np.einsum("jab,rjb->rja", M.B_alpha, alpha)
    rows = [i for i, s in enumerate(pp.state_names) if s.endswith(("_dot", "_rate"))]
    scale = np.max(np.abs(want[:, :, rows]))
    np.testing.assert_allclose(got[:, :, rows], want[:, :, rows], rtol=0, atol=1e-12 * scale)
