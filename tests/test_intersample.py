"""Actuator positions between samples: the exact hold maps and the continuous blade peak."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.integrate

from hhc.controllers.base import OpenLoopInput
from hhc.core.discrete import discretize
from hhc.core.intersample import IntersampleMaps, intersample_maps
from hhc.core.plant import SERVOFLAP_DEFAULT, make_plant
from hhc.core.simulation import simulate
from hhc.errors import InputError
from hhc.models import FlightCondition
from hhc.studies.run import run_scenario
from hhc.studies.scenario import default_study

sys.path.insert(0, str(Path(__file__).resolve().parent))
from reference import servo  # noqa: E402
from reference.capacity import beyond_capacity  # noqa: E402

W, ZETA = SERVOFLAP_DEFAULT.bandwidth_per_rev, SERVOFLAP_DEFAULT.damping


@pytest.fixture(scope="module")
def dplant():
    plant = make_plant("ch47-model", FlightCondition(0.2), actuators="servoflap")
    return discretize(plant, 64)


@pytest.fixture(scope="module")
def clipped_x2():
    """The clipped HHC beyond the servoflap's capacity (1.23 x: the first release's x2 case):
    updates every revolution, saturated from revolution ~10 on."""
    amp = list(beyond_capacity())
    sc = default_study().with_values(
        {
            "controller.name": "hhc-clipped",
            "simulation.revolutions": 16,
            "disturbance.hub.amplitude_g": amp,
        }
    )
    return run_scenario(sc).simulation


def _independent_deflection(commands, K, n_blades, points):
    """Blade deflection and its largest second derivative at ``points`` instants per step, from
    the held commands (deg) by the servo's closed form (tests/reference/servo.py), from rest."""
    Y, Yd, Ydd = servo.held_response(commands, K, W, ZETA, points)
    return servo.blade_deflection(Y, Yd, Ydd, K, n_blades)


def test_hold_maps_match_an_ode_solver():
    """The exact maps E(tau), G(tau), Gq(tau) of one servo channel, with a held and with a
    continuous N/rev command, reproduce scipy's solve_ivp (rtol 1e-11) at every instant."""
    A = np.array([[0.0, 1.0], [-(W**2), -2 * ZETA * W]])
    B = np.array([[0.0], [W**2]])
    h, pts = 2 * math.pi / 64, 8
    x0, v, w = np.array([0.3, -2.0]), 1.5, -0.7
    for omega in (0.0, 3.0):
        E, G, Gq = intersample_maps(A, B, h, pts, omega=omega)
        taus = h * np.arange(pts + 1) / pts
        sol = scipy.integrate.solve_ivp(
            lambda t, x, om=omega: A @ x + B[:, 0] * (v * np.cos(om * t) + w * np.sin(om * t)),
            (0.0, h),
            x0,
            t_eval=taus,
            rtol=1e-11,
            atol=1e-13,
        )
        ours = E @ x0 + G[:, :, 0] * v + Gq[:, :, 0] * w
        np.testing.assert_allclose(ours, sol.y.T, rtol=0, atol=1e-10)
    with pytest.raises(InputError, match="points"):
        intersample_maps(A, B, h, 0)


def test_continuous_peak_matches_independent_servo_solution(clipped_x2):
    """The reported continuous peak of every revolution equals the peak of the blade deflection
    computed independently (the damped servo's closed-form step response over every held
    command, at 256 instants per step).  Where the maximum lies, our refinement evaluates the
    same 256 instants per step, so the two agree to round-off (1e-10 deg); without refinement
    the 16-instant grid falls short by up to (h / 16)^2 / 8 max|delta''| (the linear
    interpolation error between instants, with max|delta''| from the closed form)."""
    sim = clipped_x2
    K, R = sim.steps_per_rev, sim.revolutions
    d, d2max = _independent_deflection(sim.commands, K, sim.plant.n_blades, 256)
    indep = np.abs(d).reshape(sim.plant.n_blades, R, -1).max(axis=(0, 2))
    np.testing.assert_allclose(sim.peak_deflection["servoflap"], indep, rtol=0, atol=1e-10)
    coarse = sim.continuous_peaks(16, refine=1)["servoflap"]
    bound = (2 * math.pi / K / 16) ** 2 / 8 * d2max
    assert np.all(coarse <= indep + 1e-10)
    assert np.all(coarse >= indep - bound)
    assert np.max(indep - coarse) > 1e-6  # the refinement matters in the transients


def test_sampled_peak_is_below_the_continuous_peak(clipped_x2):
    """The samples are instants of the continuous deflection: per revolution the sampled peak
    is at most the continuous one, and strictly below it at the limit in steady state (the
    hold's ripple peaks between samples: measured 0.008 deg over the last revolutions; in the
    transient the margin depends on where the peak falls between samples); the summary
    reports both."""
    sim = clipped_x2
    cont = sim.peak_deflection["servoflap"]
    samp = sim.sampled_peak_deflection["servoflap"]
    assert np.all(samp <= cont)
    assert np.all(cont[-5:] > samp[-5:] + 1e-4)
    s = sim.summary
    assert s["peak_deflection_deg"]["servoflap"] == pytest.approx(float(cont.max()), rel=1e-15)
    assert s["sampled_peak_deflection_deg"]["servoflap"] == pytest.approx(float(samp.max()))
    # the deflection at one instant per step is the sampled one
    psi, fine = sim.continuous_blade_deflection(1)
    np.testing.assert_allclose(psi, sim.psi, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fine["servoflap"], sim.blade_deflection["servoflap"], atol=1e-12)


def test_limit_violations_count_the_peak_between_samples(dplant):
    """A steady N/rev command whose sampled peak is within a limit that its continuous peak
    exceeds is a violation in every settled revolution (limit between the two peaks)."""
    u = np.array([2.0, 1.0, -1.0, 0.5, 0.8, -0.3])
    res = simulate(dplant, OpenLoopInput(u), revolutions=6)
    cont, samp = res.peak_deflection["servoflap"][-1], res.sampled_peak_deflection["servoflap"][-1]
    assert cont > samp
    lim = 0.5 * (cont + samp)
    plant = make_plant(
        dplant.plant.model,
        actuators="servoflap",
        servoflap=type(SERVOFLAP_DEFAULT)(W, ZETA, lim),
    )
    res = simulate(discretize(plant, 64), OpenLoopInput(u), revolutions=6)
    assert res.limit_violations()["servoflap"] >= 5
    assert np.sum(res.sampled_peak_deflection["servoflap"] > lim) == 0
    assert any(e["kind"] == "limit" for e in res.events)


def test_intersample_maps_of_a_plant(dplant):
    """The maps read the plant's actuator block: at 1 instant per step the positions are the
    sampled ones, and one step of the block is the plant's own (exact) discretization."""
    maps = IntersampleMaps.of(dplant, 4)
    act = dplant.actuator_states
    np.testing.assert_allclose(maps.Phi, dplant.Phi[np.ix_(act, act)], atol=1e-13)
    np.testing.assert_allclose(maps.Gamma, dplant.Gamma[act], atol=1e-13)
    assert maps.quadrature(np.zeros((2, 6)), 64) is None
    with pytest.raises(InputError, match="points_per_step"):
        simulate(dplant, None, revolutions=1).continuous_peaks(0)


def test_peak_candidates_are_the_whole_rows_partition():
    """The refined peak's candidates (the largest local maxima of each revolution) are the
    same index sets as the partition of the whole rows, also for the rows where that set is
    not unique (ties at the cut, fewer local maxima than candidates, a constant row: there the
    whole row is partitioned, as before)."""
    from hhc.core.intersample import PEAK_CANDIDATES, _top_local_maxima

    rng = np.random.default_rng(3)
    L, top = 1024, PEAK_CANDIDATES
    t = np.arange(L) / L * 2 * math.pi
    a = np.abs(np.sin(3 * t[None, :] + rng.uniform(0, 6, (12, 1))) * rng.uniform(1, 2, (12, 1)))
    a[:, ::37] += rng.uniform(0, 0.05, a[:, ::37].shape)  # ~30 local maxima, distinct heights
    a[3] = 1.0  # constant: every instant a local maximum
    a[4] = np.abs(np.sin(t))  # two local maxima, fewer than the candidates
    a[5] = np.round(a[5], 2)  # plateaus
    a[6] = 1e-6 * np.arange(L)  # 26 isolated spikes, three of them tied at the cut
    a[6, 10::40] = np.r_[np.arange(20.0, 13.0, -1.0), 5.0, 5.0, 5.0, np.linspace(1.0, 2.0, 16)]
    loc = np.ones_like(a, dtype=bool)
    loc[:, 1:] &= a[:, 1:] >= a[:, :-1]
    loc[:, :-1] &= a[:, :-1] >= a[:, 1:]
    whole = np.argpartition(np.where(loc, a, -np.inf), L - top, axis=1)[:, L - top :]
    ours = _top_local_maxima(a, loc, top)
    np.testing.assert_array_equal(np.sort(ours, axis=1), np.sort(whole, axis=1))


def _random_run(dp, revolutions, seed, amplitude=5.0):
    """A RunDeflection of random commands held on the plant's servos, the states by the exact
    recursion from a random start (revolution after revolution), and its fine maps."""
    from hhc.core.intersample import RunDeflection

    rng = np.random.default_rng(seed)
    K, m = dp.steps_per_rev, dp.plant.n_inputs
    maps = {}

    def of(P):
        if P not in maps:
            maps[P] = IntersampleMaps.of(dp, P)
        return maps[P]

    v = amplitude * rng.standard_normal((revolutions, K, m))
    x = rng.standard_normal((1, of(1).Phi.shape[0]))
    xa = []
    for r in range(revolutions):
        xs = of(1).sample_states(x, v[r : r + 1])
        xa.append(xs[0])
        x = xs[:, -1] @ of(1).Phi.T + v[r : r + 1, -1] @ of(1).Gamma.T
    run = RunDeflection(
        of,
        np.concatenate(xa),
        v.reshape(-1, m),
        None,
        tuple(dp.plant.groups),
        dp.plant.n_blades,
        K,
    )
    return run


def _fine_peak(run, g, P):
    """(S P,) peak over blades at the P instants of every step, directly from the maps."""
    R, K = run.revolutions, run.steps_per_rev
    pos = run.maps(P).positions(run.actuator_states, run.commands)  # (S, P, m)
    psi = (np.arange(K * P) / P) * (2 * math.pi / K)
    d = run.deflection(g, pos.reshape(R, K * P, -1), psi)
    return np.abs(d).max(axis=0).ravel()


def test_pruned_peaks_equal_refining_every_candidate(clipped_x2, dplant):
    """Refining only the windows that may rise above the grid peak gives exactly the peaks of
    refining all of them (the same maximum of the same values), on a clipped closed-loop run
    (transients and saturation), on a steady N/rev input (the blade-passage repeats of the
    peak in every revolution: the bound is tight there, those windows are all refined) and on
    random held commands."""
    u = np.array([2.0, 1.0, -1.0, 0.5, 0.8, -0.3])
    steady = simulate(dplant, OpenLoopInput(u), revolutions=6)
    for sim in (clipped_x2, steady):
        direct = sim.continuous_peaks(prune=False)
        for g, v in sim.continuous_peaks().items():
            np.testing.assert_array_equal(v, direct[g])
    for seed in range(3):
        run = _random_run(dplant, 3, seed)
        direct = run.peaks(16, 16, prune=False)
        for g, v in run.peaks(16, 16).items():
            np.testing.assert_array_equal(v, direct[g])


def test_interval_bounds_hold_and_are_tight(dplant):
    """Every grid interval's bound is at least the largest deflection at its fine instants
    (evaluated directly at 256 instants per step, random held commands of 5 deg rms: peaks
    of ~100 deg, the servo's states driven hard), and above it by the parabola fit's
    third-order remainder only, ~(h / 16)^3 |d3|: below 1e-5 of the peak, where the
    refinement's own gain over the grid (second order, (h / 16)^2 / 8 |d2|) reaches more
    than that; at the interval holding the run's peak the bound is as close."""
    M, refine = 16, 16
    run = _random_run(dplant, 2, 7)
    S = run.revolutions * run.steps_per_rev
    for g in run.groups:
        fine = _fine_peak(run, g, M * refine).reshape(S * M, refine)
        # the interval's end (the next interval's first instant; the run's last has none)
        true = np.maximum(fine[:-1].max(axis=1), fine[1:, 0])
        bound = run.interval_bounds(g, np.arange(S * M), M, refine)
        peak = fine.max()
        assert np.all(bound[:-1] >= true - 1e-12 * peak)
        assert bound[-1] >= fine[-1].max() - 1e-12 * peak
        assert np.max(bound[:-1] - true) < 1e-5 * peak
        gain = fine[:-1].max(axis=1) - np.maximum(fine[:-1, 0], fine[1:, 0])
        assert np.max(gain) > 1e-5 * peak  # the refinement finds more than the bound's slack
        k = np.argmax(fine.max(axis=1))
        assert 0.0 <= bound[k] - fine[k].max() < 1e-5 * peak


@pytest.mark.parametrize("actuators", ["servoflap", "swashplate", "both"])
def test_periodic_actuator_block_is_its_matrices_at_an_azimuth(actuators):
    """A periodic plant's actuator block is read from its LTI plant (constant matrices, no
    evaluation of the periodic rotor): the same bits as the periodic plant's own matrices at
    psi = 0 (and at another azimuth: the servos do not depend on it)."""
    from hhc.core.intersample import actuator_block
    from hhc.core.periodic import PeriodicPlant

    plant = make_plant("ch47-model", FlightCondition(0.3), actuators=actuators)
    pp = PeriodicPlant.of(plant)
    act = np.arange(pp.n_rotor_states, len(pp.state_names))  # the servo states, after the rotor
    block = actuator_block(pp, act)
    for psi in (0.0, 1.1):
        M = pp.matrices(np.array([psi]))
        np.testing.assert_array_equal(block.A, M.A[0][np.ix_(act, act)])
        np.testing.assert_array_equal(block.B, M.B[0][act])
    np.testing.assert_array_equal(block.C, pp.C_pos[:, act])
    np.testing.assert_array_equal(block.states, act)
