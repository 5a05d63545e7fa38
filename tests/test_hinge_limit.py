"""Servoflap hinge-moment and flap-rate limits in the allocation (issue 19 item 5).

The limits are held at every instant of every blade as the deflection limit is
(hhc.controllers.allocation, "Load limits").  Checks:

* the linear maps they are built on: the hinge moment per degree of each N/rev harmonic
  (hhc.models.actuator_loads.hinge_moment_map) against servoflap_hinge_moment evaluated on the
  blade's *time history* (a real BladeMotion sampled at 720 azimuths, built here from the blade
  harmonics), and the flap rate against the spectral derivative of the blade deflection of
  hhc.core.bladeframe;
* closed-loop scenarios with a limit tighter than what the unconstrained allocation uses: the
  final command's steady hinge moment (or flap rate), evaluated independently on 720 azimuths
  per revolution on every blade, within the limit (tolerance: the solver's, 1e-7 relative) and
  at it within the sampling factor (the limit binds), and the vibration reduction no better
  than without the limit;
* both solve paths and both constraint forms, the capacity, and hostile input.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hhc.analysis.capacity import disturbance_capacity
from hhc.controllers.allocation import BladeLoadLimit, FlapLimitedAllocator
from hhc.controllers.limiters import ActuatorGroup, amplitude_sum
from hhc.controllers.loadlimits import (
    actuator_load_limits,
    flap_rate_limit,
    hinge_moment_ripple,
    hold_rate_ripple,
)
from hhc.core.bladeframe import blade_deflection_histories
from hhc.core.harmonics import sampling_error_factor
from hhc.core.plant import Actuator, make_plant
from hhc.errors import InputError, ScenarioError
from hhc.models.actuator_loads import hinge_moment_map, servoflap_hinge_moment
from hhc.models.blade_motion import BladeMotion, blade_harmonics, combine_harmonics
from hhc.studies.run import run_scenario
from hhc.studies.scenario import design_of, scenario_from_dict

ROTORS = ("ch47-model", "h34")
N_FINE = 720  # azimuths per revolution of the fine-grid checks
PSI = 2 * math.pi * np.arange(N_FINE) / N_FINE
#: the solver's relative tolerance on a limit (Clarabel's default feasibility 1e-8; the exact
#: active-set shortcut meets the limit to round-off)
SOLVER_RTOL = 1e-7


def _time_motion(model, inputs, u, trim, blade, psi) -> BladeMotion:
    """A blade's real time history at azimuths psi for the N/rev harmonics u (interleaved over
    ``inputs``, deg) and the inputs' trims (deg): the blade harmonics superposed."""
    n = model.structure.props.blades
    groups = []
    for i, name in enumerate(inputs):
        amp = u[2 * i] - 1j * u[2 * i + 1]  # x_c cos N psi + x_s sin N psi
        groups.append(tuple(c.scaled(amp) for c in blade_harmonics(model, name, n, blade=blade)))
        if trim[i]:
            groups.append(
                tuple(c.scaled(trim[i]) for c in blade_harmonics(model, name, 0.0, blade=blade))
            )
    comps = combine_harmonics(*groups)
    st = comps[0].structure

    def hist(key, order=0):
        acc = 0.0
        for c in comps:
            x = getattr(c, key)
            x = np.zeros(1, complex) if x is None else x
            nu = float(c.omega[0])
            e = np.exp(1j * nu * psi)
            f = (1j * nu) ** order
            acc = acc + np.real(f * (x[0][None, ...] * (e[:, None] if x.ndim > 1 else e)))
        return np.asarray(acc, float)

    return BladeMotion(
        structure=st,
        flaps=comps[0].flaps,
        modal=hist("modal"),
        modal_rate=hist("modal", 1),
        modal_acc=hist("modal", 2),
        theta_r=hist("theta_r"),
        theta_r_rate=hist("theta_r", 1),
        theta_r_acc=hist("theta_r", 2),
        eta=hist("eta"),
        eta_rate=hist("eta", 1),
        eta_acc=hist("eta", 2),
        inflow=hist("inflow"),
        inflow_r=hist("inflow_r"),
    )


def _hinge_histories(plant, v, flap=0, psi=PSI) -> np.ndarray:
    """Every blade's hinge moment [N m] for position harmonics v, from the time histories."""
    trim = np.zeros(plant.n_inputs)
    for g in plant.groups:
        trim[list(g.index)] = g.actuator.trim_deg
    return np.array(
        [
            servoflap_hinge_moment(
                _time_motion(plant.model, plant.input_names, v, trim, q, psi), flap
            )["total"]
            for q in range(plant.n_blades)
        ]
    )


def _flap_rate_histories(plant, v, group="servoflap") -> np.ndarray:
    """Every blade's flap rate [deg/s]: spectral derivative of the bladeframe deflection."""
    g = plant.group(group)
    u6 = np.array([v[2 * i + k] for i in g.index for k in (0, 1)])
    d = blade_deflection_histories(
        u6, plant.n_blades, plant.harmonic, PSI, trim=g.actuator.trim_deg
    )
    k = np.fft.fftfreq(N_FINE, 1.0 / N_FINE)
    return np.real(np.fft.ifft(1j * k * np.fft.fft(d, axis=-1), axis=-1)) * plant.omega


# -- the linear maps ---------------------------------------------------------------------------
@pytest.mark.parametrize("rotor", ROTORS)
def test_hinge_moment_map_is_the_hinge_moment_of_the_time_history(rotor):
    """The map's hinge moment of random harmonics and trims of all six inputs (root pitch and
    flap) equals servoflap_hinge_moment of the real time history, on every blade, to 1e-10;
    the time history's flap angle is bladeframe's deflection (the phase conventions agree)."""
    plant = make_plant(rotor, actuators="both")
    rng = np.random.default_rng(7)
    v = rng.normal(size=2 * plant.n_inputs)
    trim = rng.normal(size=plant.n_inputs)
    hm = hinge_moment_map(plant.model, plant.input_names)
    mapped = hm.history(v, PSI, trim)
    flap = plant.group("servoflap")
    u6 = np.array([v[2 * i + k] for i in flap.index for k in (0, 1)])
    eta = blade_deflection_histories(
        u6, plant.n_blades, plant.harmonic, PSI, trim=tuple(trim[list(flap.index)])
    )
    for q in range(plant.n_blades):
        mo = _time_motion(plant.model, plant.input_names, v, trim, q, PSI)
        direct = servoflap_hinge_moment(mo)["total"]
        scale = np.abs(direct).max()
        np.testing.assert_allclose(mapped[q], direct, rtol=0, atol=1e-10 * scale)
        np.testing.assert_allclose(np.degrees(mo.eta[:, 0]), eta[q], rtol=0, atol=1e-10)


@pytest.mark.parametrize("rotor", ROTORS)
def test_flap_rate_map_is_the_derivative_of_the_deflection(rotor):
    """The flap-rate limit's load (with a cyclic trim: a 1/rev rate) is Omega d delta / dpsi of
    bladeframe's deflection polynomial (spectral derivative on 720 azimuths) to 1e-10."""
    plant = make_plant(rotor, actuators="both")
    g = plant.group("servoflap")
    g = dataclasses.replace(g, actuator=dataclasses.replace(g.actuator, trim_deg=(0.3, 0.4, -0.2)))
    plant = dataclasses.replace(
        plant, groups=tuple(g if x.name == g.name else x for x in plant.groups)
    )
    lim = flap_rate_limit(plant, g, 100.0)
    v = np.random.default_rng(3).normal(size=2 * plant.n_inputs)
    ref = _flap_rate_histories(plant, v)
    np.testing.assert_allclose(lim.history(v, PSI), ref, rtol=0, atol=1e-10 * np.abs(ref).max())


# -- closed-loop scenarios ---------------------------------------------------------------------
def _scenario(servoflap=None, **sections):
    d = {
        "rotor": {"name": "ch47-model"},
        "flight": {"mu": 0.0},
        "actuators": {"use": "servoflap", "servoflap": dict(servoflap or {})},
        "disturbance": {"hub": {"amplitude_g": [0.04, 0.03, 0.03], "phase_deg": [0, 60, -30]}},
        "controller": {"name": "allocation"},
        "simulation": {"revolutions": 40, "steps_per_rev": 64},
    }
    for k, v in sections.items():
        d[k] = {**d.get(k, {}), **v}
    return scenario_from_dict(d)


@pytest.fixture(scope="module")
def unlimited():
    """The allocation without load limits (the deflection limit inactive: 2.8 of 5 deg)."""
    sc = _scenario()
    run = run_scenario(sc, details=False)
    plant, dp = design_of(sc)
    v = dp.position_map() @ run.simulation.u_history[-1]
    return sc, run, plant, dp, v


def test_a_tight_hinge_moment_limit_holds_at_every_instant(unlimited):
    """Hinge-moment limit 0.6 x the unconstrained allocation's peak: the final command's hinge
    moment (time histories on 720 azimuths, every blade) is within the limit to the solver's
    tolerance, and with its between-sample ripple bound (hinge_moment_ripple x the blade
    amplitudes) above limit / c (c = sec 15 deg, the sampling factor): the limit binds.
    The reduction is no better than without the limit (and falls)."""
    _, run0, plant, dp, v0 = unlimited
    free_peak = np.abs(_hinge_histories(plant, v0)).max()
    limit = 0.6 * free_peak
    sc = _scenario({"hinge_moment_limit_Nm": limit})
    run = run_scenario(sc, details=False)
    v = dp.position_map() @ run.simulation.u_history[-1]
    peak = np.abs(_hinge_histories(plant, v)).max()
    c = sampling_error_factor(plant.harmonic + 1, 12 * (plant.harmonic + 1))
    assert peak <= limit * (1 + SOLVER_RTOL)
    g = plant.group("servoflap")
    u6 = v[[2 * i + k for i in g.index for k in (0, 1)]]
    ripple = hinge_moment_ripple(plant, g, 64) * float(amplitude_sum(u6))
    assert limit / c * (1 - 1e-6) <= peak + ripple <= limit * (1 + SOLVER_RTOL)
    red0 = run0.summary["vibration_reduction_percent"]
    red = run.summary["vibration_reduction_percent"]
    assert red <= red0 + 1e-9
    assert red < red0 - 10.0  # the limit costs reduction: it binds
    assert run.summary["failed_updates"] == 0


#: the differencing error of _servo_blade_rates (1.1e-3 of the peak rate measured), doubled
FD_RTOL = 2.5e-3


def _servo_blade_rates(sim, plant, group="servoflap", points=128) -> np.ndarray:
    """The simulated servo's blade flap rate [deg/s], every blade, shape (n_blades, S, points):
    central differences of the exact deflection between samples
    (SimulationResult.continuous_blade_deflection at ``points`` instants per step; with the
    acceleration jumping at the steps, 128 and 256 instants differ by 1.1e-3 of the peak
    rate: FD_RTOL)."""
    psi, defl = sim.continuous_blade_deflection(points)
    d = defl[group]  # (n_blades, S points) deg
    rate = plant.omega * np.gradient(d, psi, axis=1)
    return rate.reshape(plant.n_blades, -1, points)


def test_a_tight_flap_rate_limit_holds_at_every_instant(unlimited):
    """Flap-rate limit 0.5 x the unconstrained peak rate.  The limit covers the servo between
    samples (its rate ripple: hold_rate_ripple, 0.081 at 64 steps/rev): the simulated servo's
    blade flap rate at 128 exact instants per step of the whole run, every blade, transients
    included, stays within the limit (measured 0.92 x); the final command's steady rate plus
    its ripple bound lies within [limit / c, limit] (the limit binds); the reduction falls."""
    _, run0, plant, dp, v0 = unlimited
    limit = 0.5 * np.abs(_flap_rate_histories(plant, v0)).max()
    sc = _scenario({"flap_rate_limit_deg_s": limit})
    run = run_scenario(sc, details=False)
    sim = run.simulation
    assert np.abs(_servo_blade_rates(sim, plant)).max() <= limit * (1 + FD_RTOL)
    v = dp.position_map() @ sim.u_history[-1]
    g = plant.group("servoflap")
    u6 = v[[2 * i + k for i in g.index for k in (0, 1)]]
    ripple = flap_rate_limit(plant, g, limit, steps_per_rev=64).ripple
    bound = np.abs(_flap_rate_histories(plant, v)).max() + ripple * float(amplitude_sum(u6))
    c = sampling_error_factor(plant.harmonic + 1, 12 * (plant.harmonic + 1))
    assert limit / c * (1 - 1e-6) <= bound <= limit * (1 + SOLVER_RTOL)
    red0 = run0.summary["vibration_reduction_percent"]
    assert run.summary["vibration_reduction_percent"] < red0 - 10.0


def test_the_rate_ripple_is_the_servo_between_samples():
    """hold_rate_ripple against the simulated servo: with no limit, the blade flap rate of the
    servo at the samples departs from the steady N/rev rate of the positions (measured 0.93 x
    at the samples), and over 128 instants per step the departure stays within
    Omega (N eps_r + eps) (A_{N-1} + A_N + A_{N+1}), eps_r, eps at 64 steps/rev."""
    sc = _scenario()
    plant, dp = design_of(sc)
    sim = run_scenario(sc, details=False).simulation
    g = plant.group("servoflap")
    K = sim.steps_per_rev
    last = slice(-5 * K, None)  # steady: the command has converged
    rates = _servo_blade_rates(sim, plant)[:, last]
    v = dp.position_map() @ sim.u_history[-1]
    u6 = v[[2 * i + k for i in g.index for k in (0, 1)]]
    tau = 2 * math.pi / K * np.arange(128) / 128
    steady = np.stack(
        [flap_rate_limit(plant, g, 1.0).history(v, p + tau) for p in sim.psi[last]], axis=1
    )  # (n_blades, S, 128)
    bound = flap_rate_limit(plant, g, 1.0, steps_per_rev=K).ripple * float(amplitude_sum(u6))
    dev = np.abs(rates - steady).max()
    assert dev <= bound + FD_RTOL * np.abs(rates).max()  # measured 0.95 x the bound
    assert dev > 0.5 * bound  # the bound is not loose by more than 2 x
    assert hold_rate_ripple(10.0, 0.7, 3, 64) == pytest.approx(0.0813, abs=5e-4)


def test_loose_limits_change_nothing(unlimited):
    """Limits above what the allocation uses leave the closed loop as it was (to 1e-9 of the
    command): the rows are inactive, the optimum the same."""
    _, run0, plant, _, v0 = unlimited
    hinge = 2.0 * np.abs(_hinge_histories(plant, v0)).max()
    rate = 2.0 * np.abs(_flap_rate_histories(plant, v0)).max()
    run = run_scenario(
        _scenario({"hinge_moment_limit_Nm": hinge, "flap_rate_limit_deg_s": rate}),
        details=False,
    )
    u0, u = run0.simulation.u_history, run.simulation.u_history
    np.testing.assert_allclose(u, u0, rtol=0, atol=1e-9 * np.abs(u0).max())


# -- the allocator: both paths, both forms, the capacity -----------------------------------------
@pytest.fixture(scope="module")
def design():
    """Root pitch and flap of the model CH-47 in hover, a random T and disturbance."""
    plant = make_plant("ch47-model", actuators="both")
    rng = np.random.default_rng(11)
    return plant, rng.normal(size=(6, 12)), rng.normal(size=6)


#: a wide T (12 inputs, 6 outputs): Wu > 0 makes the optimum unique
WEIGHTS = (1.0, 1e-2, 0.0)


def _allocator(plant, limit, constraint, *, rate=None, **kw):
    hm = hinge_moment_map(plant.model, plant.input_names)
    g_root = ActuatorGroup("swashplate", tuple(range(0, 6)), 50.0)
    g_flap = ActuatorGroup("servoflap", tuple(range(6, 12)), 50.0)
    lims = []
    if limit is not None:
        lims.append(BladeLoadLimit("hinge", limit, hm.frequencies, hm.coefficients, unit="N m"))
    if rate is not None:  # with the servo's rate ripple at 64 steps per revolution
        lims.append(flap_rate_limit(plant, plant.group("servoflap"), rate, steps_per_rev=64))
    return FlapLimitedAllocator(
        (6, 12), [g_root, g_flap], WEIGHTS, 3, 3, constraint=constraint,
        load_limits=lims, **kw,
    )  # fmt: skip


@pytest.mark.parametrize("constraint", ["sampled", "cone"])
def test_both_paths_hold_the_hinge_limit_and_agree(design, constraint):
    """Root pitch and flap together (the flap's hinge moment moves with both): the compiled and
    the cvxpy path give the same optimum (to Clarabel's accuracy, below), the
    hinge peak on 720 azimuths within the limit, and the cost no lower than without it."""
    plant, T, z = design
    u0 = np.zeros(12)
    free = _allocator(plant, None, constraint)
    du_free, _ = free.solve(z, u0, T)
    hm = hinge_moment_map(plant.model, plant.input_names)
    limit = 0.5 * np.abs(hm.history(du_free, PSI)).max()
    a = _allocator(plant, limit, constraint)
    du_c, st_c = a.solve_compiled(z, u0, T)
    du_p, st_p = a.solve_parametric(z, u0, T)
    assert st_c == st_p == "optimal"
    # objectives to 5e-8 in the sampled form (as test_allocation's); in the cone form to 1e-6
    # (measured 1e-7: the binding cones move J by their multiplier x Clarabel's 1e-8
    # feasibility), its optimum located to ~sqrt(1e-8) = 1e-4 (near a cone's apex)
    j_c, j_p = (a.objective(du, z, u0, T) for du in (du_c, du_p))
    assert j_c == pytest.approx(j_p, rel=5e-8 if constraint == "sampled" else 1e-6)
    tol = 1e-5 if constraint == "sampled" else 1e-4
    np.testing.assert_allclose(du_c, du_p, rtol=0, atol=tol * np.abs(du_p).max())
    for du in (du_c, du_p):
        assert np.abs(hm.history(du, PSI)).max() <= limit * (1 + 1e-6)
        assert a.load_peaks(du)["hinge"] <= limit * (1 + 1e-6)
    assert a.objective(du_c, z, u0, T) >= free.objective(du_free, z, u0, T)


@pytest.mark.parametrize("constraint", ["sampled", "cone"])
@pytest.mark.parametrize("rate", [None, 30.0], ids=["hinge", "hinge+rate"])
def test_the_scale_solvers_agree_with_load_limits(design, constraint, rate):
    """max_feasible_scale with a hinge limit (and a flap-rate limit with its ripple cones):
    Clarabel's hand-built SOCP and the cvxpy statement agree (1e-6), the scale falls below
    the unlimited one, and the command at that scale holds the limits on 720 azimuths."""
    plant, T, z = design
    a = _allocator(plant, 0.05, constraint, rate=rate)
    s_cl, u = a.max_feasible_scale(z, T, 0.9, return_command=True)
    s_cv = a.max_feasible_scale(z, T, 0.9, method="cvxpy")
    assert s_cl == pytest.approx(s_cv, rel=1e-6)
    hm = hinge_moment_map(plant.model, plant.input_names)
    assert np.abs(hm.history(u, PSI)).max() <= 0.05 * (1 + 1e-6)
    if rate is not None:
        lim = a.load_limits[1]
        g6 = list(lim.ripple_indices)
        peak = np.abs(lim.history(u, PSI)).max() + lim.ripple * float(amplitude_sum(u[g6]))
        assert peak <= rate * (1 + 1e-6)
    free = _allocator(plant, None, constraint)
    assert s_cl < free.max_feasible_scale(z, T, 0.9)


def test_capacity_accounts_for_the_hinge_limit(unlimited):
    """The disturbance capacity (hhc authority's, the verify scripts') with a hinge-moment
    limit below what the capacity's command uses is smaller than the one without (the scale
    test above checks that such a command holds the limit)."""
    sc, _, _, dp, _ = unlimited
    cap0 = disturbance_capacity(dp, sc.hub)
    sc1 = _scenario({"hinge_moment_limit_Nm": 0.05})
    _, dp1 = design_of(sc1)
    cap1 = disturbance_capacity(dp1, sc1.hub)
    assert 0.0 < cap1.scale < 0.9 * cap0.scale


# -- hostile input -------------------------------------------------------------------------------
@pytest.mark.parametrize("key", ["hinge_moment_limit_Nm", "flap_rate_limit_deg_s"])
@pytest.mark.parametrize(
    "value, match",
    [(-1.0, "> 0"), (0.0, "> 0"), (float("nan"), ""), ("strong", ""), (True, "")],
    ids=["negative", "zero", "nan", "string", "bool"],
)
def test_bad_limits_are_refused(key, value, match):
    with pytest.raises(ScenarioError, match=key):
        _scenario({key: value})


@pytest.mark.parametrize("key", ["hinge_moment_limit_Nm", "flap_rate_limit_deg_s"])
def test_a_limit_without_a_servoflap_is_refused(key):
    with pytest.raises(ScenarioError, match=f"{key}.*'swashplate' has none"):
        _scenario({key: 1.0}, actuators={"use": "swashplate"})
    with pytest.raises(ScenarioError, match=key):  # not a swashplate key
        _scenario(actuators={"use": "swashplate", "swashplate": {key: 1.0}})


def test_a_limit_with_a_controller_that_ignores_it_is_refused():
    with pytest.raises(ScenarioError, match="'allocation' controller only"):
        _scenario({"hinge_moment_limit_Nm": 1.0}, controller={"name": "hhc"})


def test_a_hinge_limit_in_forward_flight_is_refused():
    """The hinge-moment map is the hover rotor's: forward flight and the quasi-static inflow
    (no inflow state) are refused when the file is read, and by the builder."""
    with pytest.raises(ScenarioError, match="hinge_moment_limit_Nm.*needs hover"):
        _scenario({"hinge_moment_limit_Nm": 1.0}, flight={"mu": 0.2})
    with pytest.raises(ScenarioError, match="needs hover"):
        _scenario({"hinge_moment_limit_Nm": 1.0}, rotor={"inflow": "quasi-static"})
    sc = _scenario(flight={"mu": 0.2})
    plant, _ = design_of(sc)
    g = plant.group("servoflap")
    g = dataclasses.replace(g, actuator=dataclasses.replace(g.actuator, hinge_moment_limit_Nm=1.0))
    with pytest.raises(InputError, match="needs hover"):
        actuator_load_limits(dataclasses.replace(plant, groups=(g,)))
    # the flap rate is kinematic: any flight condition
    rate = _scenario({"flap_rate_limit_deg_s": 50.0}, flight={"mu": 0.2})
    assert run_scenario(rate, details=False).summary["failed_updates"] == 0


def test_api_errors_name_the_field():
    with pytest.raises(InputError, match="hinge_moment_limit_Nm"):
        Actuator(10.0, 0.7, 5.0, hinge_moment_limit_Nm=-2.0)
    with pytest.raises(InputError, match="flap_rate_limit_deg_s"):
        Actuator(10.0, 0.7, 5.0, flap_rate_limit_deg_s=float("inf"))
    plant = make_plant("ch47-model", actuators="both")
    g = plant.group("swashplate")
    bad = dataclasses.replace(
        g, actuator=dataclasses.replace(g.actuator, flap_rate_limit_deg_s=1.0)
    )
    with pytest.raises(InputError, match="servoflap only"):
        actuator_load_limits(dataclasses.replace(plant, groups=(bad, plant.groups[1])))
    with pytest.raises(InputError, match="positive finite"):
        BladeLoadLimit("h", float("nan"), [3.0], np.zeros((3, 1, 6)))
    with pytest.raises(InputError, match="coefficients"):
        BladeLoadLimit("h", 1.0, [3.0], np.zeros((3, 2, 6)))
    with pytest.raises(InputError, match="ripple"):
        BladeLoadLimit("h", 1.0, [3.0], np.zeros((3, 1, 6)), ripple=-0.1)
    with pytest.raises(InputError, match="ripple_indices"):
        BladeLoadLimit("h", 1.0, [3.0], np.zeros((3, 1, 6)), ripple=0.1)
    with pytest.raises(InputError, match="ripple_indices"):
        BladeLoadLimit("h", 1.0, [3.0], np.zeros((3, 1, 6)), extra_ripples=((0.1, (0, 1)),))
    with pytest.raises(InputError, match="extra_ripples"):
        BladeLoadLimit("h", 1.0, [3.0], np.zeros((3, 1, 6)), extra_ripples=(0.1,))
    with pytest.raises(InputError, match="at most N \\+ 1"):
        FlapLimitedAllocator(
            (6, 6), [ActuatorGroup("f", tuple(range(6)), 5.0)], (1.0, 0.0, 0.0), 3, 3,
            load_limits=[BladeLoadLimit("h", 1.0, [5.0], np.ones((3, 1, 6)))],
        )  # fmt: skip
    with pytest.raises(InputError, match="3 blades x 6 inputs"):
        FlapLimitedAllocator(
            (6, 6), [ActuatorGroup("f", tuple(range(6)), 5.0)], (1.0, 0.0, 0.0), 3, 3,
            load_limits=[BladeLoadLimit("h", 1.0, [3.0], np.ones((4, 1, 6)))],
        )  # fmt: skip


def test_compare_on_a_base_with_load_limits_gives_them_to_the_allocation_only():
    """``hhc.compare`` derives every actuator set and controller from the base: the servoflap
    load limits go with the allocation on servoflap sets (the only runs that hold them) and
    are dropped elsewhere, where the scenario would refuse them."""
    from hhc.studies.comparison import compare

    base = _scenario({"hinge_moment_limit_Nm": 50.0}, simulation={"revolutions": 20})
    res = compare(
        base,
        actuators=["swashplate", "servoflap"],
        controllers=["hhc-clipped", "allocation"],
        capacity=False,
    )
    held = {
        (r.scenario.actuators, r.scenario.controller.name): (
            r.scenario.servoflap.hinge_moment_limit_Nm
        )
        for r in res.runs
    }
    assert held == {
        ("swashplate", "hhc-clipped"): None,
        ("swashplate", "allocation"): None,
        ("servoflap", "hhc-clipped"): None,
        ("servoflap", "allocation"): 50.0,
    }
