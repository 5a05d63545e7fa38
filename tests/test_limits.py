"""Limits that hold at every instant: the servo's hold ripple and switching envelope, the
bounds built on them, and the closed loops that must respect them between samples and during
the transient after every update (checked on the exact continuous deflection, 16 instants per
step refined to 256 around each revolution's peak)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from hhc import defaults
from hhc.controllers.allocation import FlapLimitedAllocator, PositionLimitedAllocator
from hhc.controllers.base import HarmonicController
from hhc.controllers.identification import RLSIdentifier
from hhc.controllers.limiters import (
    ActuatorGroup,
    ClippedHHCAllocator,
    TransitionGovernor,
    actuator_groups,
    amplitude_sum,
    default_weights,
    group_envelopes,
    group_peaks,
)
from hhc.controllers.tmatrix import HHCWeights, TMatrixController
from hhc.core.bladeframe import blade_deflection_matrix, peak_blade_deflection
from hhc.core.discrete import discretize
from hhc.core.disturbance import HubDisturbance
from hhc.core.intersample import hold_envelope, min_steps_per_rev
from hhc.core.plant import Actuator, make_plant
from hhc.core.simulation import simulate
from hhc.errors import InputError
from hhc.models import FlightCondition
from hhc.studies.scenario import build, default_study

sys.path.insert(0, str(Path(__file__).resolve().parent))
from reference import servo  # noqa: E402
from reference.capacity import beyond_capacity  # noqa: E402

K = defaults.STEPS_PER_REV
LIMIT = defaults.SERVOFLAP_LIMIT_DEG
W, ZETA = defaults.SERVOFLAP_BANDWIDTH_PER_REV, defaults.SERVOFLAP_DAMPING


class _Steps(HarmonicController):
    """``u_old`` until revolution ``at``, then ``u_new`` (an open-loop step)."""

    def __init__(self, u_old, u_new, at):
        self.u_old, self.u_new, self.at = u_old, u_new, at

    def reset(self):
        self.events = []

    def initial_command(self):
        return self.u_old.copy()

    def update(self, rev, z):
        return (self.u_new if rev + 1 >= self.at else self.u_old).copy()


@pytest.fixture(scope="module")
def flap():
    """Model CH-47 at mu = 0.2 with the servoflap (10/rev, zeta 0.7, +-5 deg) and with a trim
    (0.5, -0.3, 0.2) deg, at 64 steps per revolution."""
    model = make_plant("ch47-model", FlightCondition(0.2), actuators="servoflap").model
    trimmed = Actuator(W, ZETA, LIMIT, trim_deg=(0.5, -0.3, 0.2))
    out = {}
    for name, act in (("plain", None), ("trimmed", trimmed)):
        plant = make_plant(
            model, actuators="servoflap", **({} if act is None else {"servoflap": act})
        )
        out[name] = discretize(plant, K)
    return out


def _governor(dp):
    plant = dp.plant
    return TransitionGovernor(
        dp.position_map(),
        actuator_groups(plant, steps_per_rev=dp.steps_per_rev),
        plant.n_blades,
        plant.harmonic,
        group_envelopes(plant, dp.steps_per_rev),
    )


# -- the servo's response between samples and after an update ---------------------------------
def test_hold_envelope_matches_the_servo_closed_form():
    """The envelope's ripple factor omega(tau) = g(tau) e^{-jN tau} / g(0) and switching
    envelope s(t), recomputed from the servo's closed-form step response (tests/reference)
    at 100 instants per step (instants between the envelope's own 256): the gain g(0) agrees to
    1e-12, sup|omega - 1| lies within the reported ripple and at most 1 % below it, and every
    instant satisfies the interval rows (sigma <= a, e <= (c / a) sigma) and the tail."""
    N, pts = 3, 100
    env = hold_envelope(W, ZETA, N, K)
    h = 2 * math.pi / K
    j = np.arange(3 * K)
    # complex response to the unit phasor command e^{jN psi_j}: cos and sin commands
    cos_cmd, sin_cmd = np.cos(N * h * j), np.sin(N * h * j)
    Yc = servo.held_response(cos_cmd[:, None], K, W, ZETA, pts)[0][..., 0]
    Ys = servo.held_response(sin_cmd[:, None], K, W, ZETA, pts)[0][..., 0]
    Y = Yc + 1j * Ys  # (steps, pts)
    t = (j[:, None] + np.arange(pts)[None, :] / pts) * h
    g0 = Y[-K:, 0] * np.exp(-1j * N * t[-K:, 0])  # settled: the same at every sample
    assert np.ptp(np.abs(g0)) < 1e-12 and abs(g0[0] - env.gain) < 1e-12
    omega = Y[-K:] * np.exp(-1j * N * t[-K:]) / env.gain
    ripple = float(np.max(np.abs(omega - 1.0)))
    assert 0.99 * env.ripple <= ripple <= env.ripple
    s = (Y[:K] / Y[-K:]).ravel()  # from rest, over the settled response at the same instants
    tt = t[:K].ravel()
    sigma = np.clip(s.real, 0.0, 1.0)
    e = np.abs(s - sigma)
    for i, a, c in env.rows:
        inside = (tt >= env.edges[int(i)]) & (tt <= env.edges[int(i) + 1]) & (tt > 0)
        assert np.all(sigma[inside] <= a + 1e-12)
        assert np.all(e[inside] <= (c / a) * sigma[inside] + 1e-12)
    assert np.all(np.abs(s[tt >= env.edges[-1]] - 1.0) <= env.tail)
    assert 0.05 < env.rows[:, 2].max() < 0.2  # the transient's quadrature: up to 15 % of a step


def test_hold_envelope_inputs_and_slow_servos():
    """Bad servo data are refused naming the quantity; a servo slower than the harmonic (lag
    >= 90 deg) still gets finite bounds (rows on sigma and e separately)."""
    with pytest.raises(InputError, match="bandwidth"):
        hold_envelope(0.0, 0.7, 3, 64)
    with pytest.raises(InputError, match="steps_per_rev"):
        hold_envelope(10.0, 0.7, 3, 6)
    with pytest.raises(InputError, match="intervals_per_step"):
        hold_envelope(10.0, 0.7, 3, 64, intervals_per_step=3)
    slow = hold_envelope(2.0, 0.7, 3, 64)
    assert np.isfinite(slow.rows).all() and math.isfinite(slow.remnant) and slow.remnant > 1e-6


@pytest.mark.parametrize("case", ["plain", "trimmed"])
def test_transition_bound_holds_on_the_exact_response(flap, case):
    """For random steps between settled commands (generic, phase rotations along a limit,
    scalings), the continuous peak of the revolutions after the step, from the exact
    response, never exceeds :meth:`TransitionGovernor.peak_bound`; the bound is tight for some
    steps (>= 98 % reached), and the transient does exceed both steady peaks (by > 1 % of the
    step's blade amplitudes), so it is not the steady bounds that hold."""
    dp = flap[case]
    gov = _governor(dp)
    Pi = np.linalg.inv(dp.position_map())
    rng = np.random.default_rng(3)
    ratio, excess = 0.0, 0.0
    for k in range(45):
        v_old = rng.normal(size=6) * rng.uniform(0.2, 2.0)
        if k % 3 == 0:
            v_new = rng.normal(size=6) * rng.uniform(0.2, 2.0)
        elif k % 3 == 1:
            a = rng.uniform(-1.0, 1.0)
            v_new = np.kron(np.eye(3), [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]) @ v_old
        else:
            v_new = v_old * rng.uniform(-1.0, 2.0)
        u_old, u_new = Pi @ v_old, Pi @ v_new
        peak = simulate(dp, _Steps(u_old, u_new, 2), revolutions=4).peak_deflection["servoflap"]
        bound = gov.peak_bound(u_old, u_new)["servoflap"]
        assert max(peak[2], peak[3]) <= bound + 1e-9
        ratio = max(ratio, max(peak[2], peak[3]) / bound)
        excess = max(excess, (peak[2] - max(peak[1], peak[3])) / amplitude_sum(v_new - v_old))
    assert ratio >= 0.98
    assert excess > 0.01


def test_governor_fraction(flap):
    """The governor leaves a small step from inside alone, shortens a large one from near the
    limit to a step whose bound is within it, and what earlier updates leave is negligible
    for the 10/rev servo (~1e-12 deg)."""
    dp = flap["plain"]
    gov = _governor(dp)
    P = dp.position_map()
    g = gov.groups[0]
    assert gov.remnant_deg(g) < 1e-10
    v = np.array([2.0, 1.0, 1.5, -0.5, -1.0, 0.8])
    F = float(peak_blade_deflection(v, 3, 3)) + g.ripple * float(amplitude_sum(v))
    v_old = v * (0.99 * LIMIT) / F  # steady (ripple included) at 99 % of the limit
    rot = np.kron(np.eye(3), [[0.0, -1.0], [1.0, 0.0]])  # 90 deg phase: along the limit
    u_old, u_big = np.linalg.solve(P, v_old), np.linalg.solve(P, rot @ v_old)
    np.testing.assert_array_equal(gov.fraction(0.5 * u_old, 0.52 * u_old), np.ones(6))
    lam = gov.fraction(u_old, u_big)
    assert np.all(lam == lam[0]) and 0.0 < lam[0] < 1.0
    short = u_old + lam * (u_big - u_old)
    assert gov.peak_bound(u_old, short)["servoflap"] <= LIMIT
    assert gov.peak_bound(u_old, u_big)["servoflap"] > LIMIT
    with pytest.raises(InputError, match="no hold envelope"):
        TransitionGovernor(P, gov.groups, 3, 3, {})


@pytest.mark.parametrize("case", ["plain", "trimmed"])
def test_governor_takes_the_whole_step_exactly_when_its_bound_allows(flap, case):
    """Over random steps between commands inside the limit (small and large, from far inside to
    near the limit), the governor takes the whole step (lam = 1) exactly when the transition
    bound of the whole step (:meth:`TransitionGovernor.peak_bound`) is within the limit, and
    otherwise a shorter step whose bound is: its quick amplitude test only ever settles steps
    the exact bound also admits."""
    dp = flap[case]
    gov = _governor(dp)
    g = gov.groups[0]
    P = dp.position_map()
    rng = np.random.default_rng(17)
    whole = short = 0
    for _ in range(120):
        v_old = rng.normal(size=6)
        F = float(peak_blade_deflection(v_old, 3, 3, trim=g.trim_deg))
        F += g.ripple * float(amplitude_sum(v_old))
        v_old *= rng.uniform(0.1, 0.99) * (LIMIT - g.trim_peak_deg) / (F - g.trim_peak_deg)
        v_new = v_old + rng.normal(size=6) * rng.uniform(0.01, 2.0)
        u_old, u_new = np.linalg.solve(P, v_old), np.linalg.solve(P, v_new)
        if gov.peak_bound(u_old, u_old)["servoflap"] > LIMIT:
            continue  # (the trim's peak does not scale): an old command over the limit
        lam = gov.fraction(u_old, u_new)[0]
        bound = gov.peak_bound(u_old, u_new)["servoflap"]
        if lam == 1.0:
            assert bound <= LIMIT + 1e-9
            whole += 1
        else:
            assert bound > LIMIT
            assert gov.peak_bound(u_old, u_old + lam * (u_new - u_old))["servoflap"] <= LIMIT
            short += 1
    assert whole > 20 and short > 20


@pytest.mark.parametrize("n_blades, harmonic", [(3, 3), (4, 4), (5, 3)], ids=str)
def test_bound_without_a_step_is_the_steady_bound(n_blades, harmonic):
    """Without a step the transition bound is the steady one, the exact peak of the position
    harmonics (:func:`peak_blade_deflection`) plus eps x the blade amplitudes (+ a remnant of
    ~1e-12 deg), for random commands with a trim and several blade counts / harmonics."""
    env = hold_envelope(W, ZETA, harmonic, K)
    g = ActuatorGroup("flap", tuple(range(6)), LIMIT, trim_deg=(0.3, -0.2, 0.1), ripple=env.ripple)
    gov = TransitionGovernor(None, [g], n_blades, harmonic, {"flap": env})
    rng = np.random.default_rng(11)
    for v in rng.normal(size=(20, 6)):
        steady = float(peak_blade_deflection(v, n_blades, harmonic, trim=g.trim_deg))
        steady += env.ripple * float(amplitude_sum(v))
        assert gov.peak_bound(v, v)["flap"] == pytest.approx(steady, abs=1e-10)


def test_tmatrix_hhc_shortens_command_and_probe_alike():
    """TMatrixController(transition=) applies the governor's fraction to the whole step, the probing
    excitation included: the applied command and the unprobed command both move by lam of
    their candidate steps, so the applied probe stays within the probe amplitude."""

    class Half:
        def fraction(self, u_old, u_new):
            return np.full(u_old.shape, 0.5)

    rng = np.random.default_rng(0)
    T = rng.normal(size=(6, 6))
    ident = RLSIdentifier(6, 6, initial_T=T)
    free = TMatrixController(T, identifier=RLSIdentifier(6, 6, initial_T=T), probing=0.1, alpha=1.0)
    half = TMatrixController(T, identifier=ident, probing=0.1, alpha=1.0, transition=Half())
    z = rng.normal(size=6)
    u0 = half.initial_command()
    assert np.array_equal(u0, free.initial_command())
    u_free = free.update(0, z)
    u_half = half.update(0, z)
    np.testing.assert_allclose(u_half, u0 + 0.5 * (u_free - u0), atol=1e-12)
    np.testing.assert_allclose(half.u_cmd, 0.5 * free.u_cmd, atol=1e-12)  # u_cmd starts at 0
    assert np.max(np.abs(half.u - half.u_cmd)) <= 0.1 + 1e-12

    class Bad:
        def fraction(self, u_old, u_new):
            return np.full(u_old.shape, 1.5)

    with pytest.raises(InputError, match="transition fraction"):
        TMatrixController(T, transition=Bad()).update(0, z)
    with pytest.raises(InputError, match="transition must provide"):
        TMatrixController(T, transition=object())


# -- the steady limits between samples --------------------------------------------------------
def test_clipper_with_the_hold_ripple_keeps_the_continuous_peak(flap):
    """The clipped command at the limit of its position harmonics peaks above the limit
    between samples (the hold's ripple; 5.0012 deg in the first release's x2 closed loop);
    with the groups' hold ripple the clipper leaves eps x the blade amplitudes free and the
    exact continuous
    peak stays within the limit, giving up at most eps x sqrt(6) of it (S <= sqrt(6) x peak,
    Parseval)."""
    dp = flap["plain"]
    P = dp.position_map()
    w = default_weights(dp.tmatrix())
    u = np.linalg.solve(P, np.array([4.0, -1.0, 2.0, 3.0, -2.5, 1.5]))
    peaks = {}
    for rip in (False, True):
        groups = actuator_groups(dp.plant, steps_per_rev=K if rip else None)
        c = ClippedHHCAllocator(P, groups, w, 3, 3).clip(u)
        res = simulate(dp, _Steps(c, c, 99), revolutions=3)
        peaks[rip] = float(res.peak_deflection["servoflap"][-1])
    eps = hold_envelope(W, ZETA, 3, K).ripple
    assert peaks[False] > LIMIT * (1 + 1e-4)
    assert LIMIT * (1 - math.sqrt(6) * eps) <= peaks[True] <= LIMIT


def test_allocation_with_the_hold_ripple(flap):
    """The allocation's ripple-tightened limits: the compiled Clarabel path and the cvxpy
    specification give the same solution on random data (to solver tolerance), the solution
    satisfies every sampled row with the ripple term, and on the saturated default problem the
    exact continuous peak of the steady command is within the limit."""
    rng = np.random.default_rng(5)
    eps = hold_envelope(W, ZETA, 3, K).ripple
    groups = [ActuatorGroup.for_actuator("flap", 0, 2.0, ripple=eps, trim_deg=(0.2, 0.1, 0.0))]
    alloc = FlapLimitedAllocator((6, 6), groups, (1.0, 1e-3, 1e-2), 3, 3)
    psi = 2 * np.pi * np.arange(alloc.n_azimuth) / alloc.n_azimuth  # N = N_b: all blades alike
    rows = blade_deflection_matrix(3, 3, psi)
    trim = 0.2 + 0.1 * np.cos(psi)
    active = 0
    for _ in range(4):
        T, z, u = rng.normal(size=(6, 6)), 4 * rng.normal(size=6), 0.3 * rng.normal(size=6)
        du_c, st_c = alloc.solve_compiled(z, u, T)
        du_p, st_p = alloc.solve_parametric(z, u, T)
        assert st_c == st_p == "optimal"
        np.testing.assert_allclose(du_c, du_p, atol=2e-5)
        v = u + du_c
        sampled = np.max(np.abs(rows @ v + trim))  # the rows of every blade: the same here
        bound = alloc.sampling_factor * sampled + eps * amplitude_sum(v)
        assert bound <= 2.0 + 1e-6
        active += bound > 2.0 - 1e-5
    assert active >= 2  # the limit (with its ripple term) binds
    dp = flap["plain"]
    P = dp.position_map()
    T = dp.tmatrix()
    limited = PositionLimitedAllocator(
        P, actuator_groups(dp.plant, steps_per_rev=K), default_weights(T), 3, 3
    )
    z0 = HubDisturbance(amplitude=beyond_capacity()).coefficients(1)[0]
    du, status = limited.solve(z0, np.zeros(6), T)
    assert status == "optimal"
    peak = simulate(dp, _Steps(du, du, 99), revolutions=3).peak_deflection["servoflap"][-1]
    assert 0.95 * LIMIT < peak <= LIMIT


def test_capacity_cost_of_the_hold_ripple(flap):
    """The steady limit with the ripple, peak + eps S <= limit, contains the limit without it
    scaled by 1 / (1 + sqrt(6) eps) (S <= sqrt(6) peak, Parseval; no trim, so the feasible set
    scales with the limit): the capacity of the default disturbance loses at most that factor,
    and something (the ripple term is active)."""
    dp = flap["plain"]
    P, T = dp.position_map(), dp.tmatrix()
    z = HubDisturbance(amplitude=defaults.HUB_DISTURBANCE_G).coefficients(1)[0]
    scale = {}
    for rip in (False, True):
        groups = actuator_groups(dp.plant, steps_per_rev=K if rip else None)
        alloc = PositionLimitedAllocator(P, groups, HHCWeights(), 3, 3, compiled=False)
        scale[rip] = alloc.max_feasible_scale(z, T, 0.9)
    eps = hold_envelope(W, ZETA, 3, K).ripple
    ratio = scale[True] / scale[False]
    assert 1.0 / (1.0 + math.sqrt(6) * eps) <= ratio < 1.0 - 1e-4


# -- closed loops ------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["allocation", "hhc-clipped", "hhc-rls"])
def test_governed_loop_holds_the_limit_through_a_disturbance_jump(name):
    """Without relaxation (alpha = 1), with a disturbance beyond capacity (1.23 x) and its
    phase turned at revolution 12 by 90, 135 or 180 deg (the command must move along the
    limit): the registered loop keeps every blade within +-5 deg at every instant for every
    jump.  For the fixed-model variants the same limiter without the governor crosses the
    limit in the transient after at least one of the jumps (which one depends on where the
    transient's overshoot falls; measured 5.08 deg clipped at 135 deg, 5.11 deg allocation at
    90 deg), and the governor costs no final reduction (within 0.5 points)."""
    amp = beyond_capacity()
    sc = default_study().with_values(
        {"controller.name": name, "controller.alpha": 1.0, "disturbance.hub.amplitude_g": amp}
    )
    _, dp, ctl, _, _ = build(sc)
    assert ctl.transition is not None
    free_peaks = []
    for jump in (90.0, 135.0, 180.0):
        dist = HubDisturbance(amplitude=amp, step_rev=12, step_phase_deg=jump)
        governed = simulate(dp, ctl, revolutions=24, disturbance=dist)
        assert governed.limit_violations() == {"servoflap": 0}
        assert np.max(governed.peak_deflection["servoflap"]) <= LIMIT
        if name == "hhc-rls":  # identified: its probe margin absorbs this transient
            continue
        free = TMatrixController(ctl.T_hat, weights=ctl.weights, alpha=1.0, allocator=ctl.allocator)
        free = simulate(dp, free, revolutions=24, disturbance=dist)
        free_peaks.append(np.max(free.peak_deflection["servoflap"][12:]))
        assert governed.reduction_percent() >= free.reduction_percent() - 0.5
    if free_peaks:
        assert max(free_peaks) > LIMIT * (1 + 1e-3)


def test_group_peaks_against_dense_sampling():
    """The per-group steady peak (trim included) of two actuator groups equals the maximum of
    the blade deflections sampled densely over a revolution for every blade (an independent
    evaluation: with 2^18 samples the sampled maximum of the degree-5 polynomial lies below the
    peak by at most (5 pi / 2^18)^2 / 2 = 1.8e-9 relative)."""
    from hhc.controllers.limiters import group_peaks
    from hhc.core.bladeframe import blade_deflection_histories

    rng = np.random.default_rng(3)
    v = rng.normal(size=12)
    groups = [
        ActuatorGroup.for_actuator("root_pitch", 0, 3.0, trim_deg=(0.2, -0.1, 0.3)),
        ActuatorGroup.for_actuator("servoflap1", 1, 5.0),
    ]
    peaks = group_peaks(v, groups, 4, 4)
    psi = 2 * np.pi * np.arange(2**18) / 2**18
    for g in groups:
        dense = blade_deflection_histories(v[list(g.indices)], 4, 4, psi, trim=g.trim_deg)
        sampled = float(np.abs(dense).max())
        assert sampled <= peaks[g.name] * (1 + 1e-12)
        assert peaks[g.name] <= sampled * (1 + 2e-9)


def test_min_steps_per_rev_is_where_the_hold_ripple_drops_below_one():
    """The fewest steps per revolution with a hold ripple below 1, checked against the ripple
    itself on both sides (the model CH-47's 10/rev servoflap: 1.067 at 9 steps, the issue's
    figure; the faster swashplate servo already passes at the hold's floor 2 (N + 1) + 1)."""
    for bw, zeta in ((10.0, 0.7), (15.0, 0.7), (6.0, 0.5)):
        k = min_steps_per_rev(bw, zeta, 3)
        assert hold_envelope(bw, zeta, 3, k).ripple < 1.0
        if k > 9:
            assert hold_envelope(bw, zeta, 3, k - 1).ripple >= 1.0
    assert min_steps_per_rev(10.0, 0.7, 3) == 10
    assert hold_envelope(10.0, 0.7, 3, 9).ripple == pytest.approx(1.067, abs=1e-3)


@pytest.mark.parametrize("name", ["hhc-clipped", "allocation", "hhc-rls"])
def test_too_few_steps_for_a_limiter_is_an_input_error_naming_the_minimum(name):
    """steps_per_rev = 9 passes the hold's own floor (> 2 (N + 1) = 8) but leaves the
    servoflap's hold ripple above 1: the limit-aware controllers refuse it when the scenario
    is read (before any model is built), naming the minimum, instead of an internal range
    message."""
    with pytest.raises(InputError, match=r"steps_per_rev = 9 .*use steps_per_rev >= 10"):
        build(default_study().with_values({"controller.name": name, "simulation.steps_per_rev": 9}))
    plain = default_study().with_values({"controller.name": "hhc", "simulation.steps_per_rev": 9})
    build(plain)  # no limiter, no hold-ripple bound needed


def test_clipped_hhc_on_several_groups_holds_one_and_reoptimises_the_others():
    """On the ``both`` set (model CH-47, mu 0.2), hub loads whose unconstrained optimum takes
    one group to 1.5 x its limit and leaves the other below 0.7 x its own: every group ends
    within its limit (peak + ripple x amplitudes), one is held at it, and the other's entries
    minimise the same HHC cost with the held one fixed (zero gradient along the free group's
    positions, the KKT condition of the equality-constrained quadratic)."""
    dp = discretize(make_plant("ch47-model", FlightCondition(0.2), actuators="both"), 64)
    T, P = dp.tmatrix(), dp.position_map()
    groups = actuator_groups(dp.plant, steps_per_rev=64)
    w = default_weights(T)
    clip = ClippedHHCAllocator(P, groups, w, dp.plant.n_blades, dp.plant.harmonic)
    rng = np.random.default_rng(3)
    u = np.zeros(T.shape[1])
    K, _ = clip._gains(T)
    mixed = 0
    for _ in range(40):
        # a hub load whose unconstrained optimum takes one group to 1.5 x its limit, while the
        # other stays within its own (the case where re-optimising the other matters)
        z = rng.normal(size=T.shape[0])
        ratio = {
            g.name: group_peaks(-P @ K @ z, [g], dp.plant.n_blades, dp.plant.harmonic)[g.name]
            / g.limit_deg
            for g in groups
        }
        top = max(ratio.values())
        z *= 1.5 / top
        if sorted(ratio.values())[0] * 1.5 / top > 0.7:
            continue
        du, status = clip.solve(z, u, T)
        v = P @ (u + du)
        peaks = {
            g.name: float(
                peak_blade_deflection(
                    v[list(g.indices)], dp.plant.n_blades, dp.plant.harmonic, trim=g.trim_deg
                )
                + g.ripple * amplitude_sum(v[list(g.indices)])
            )
            for g in groups
        }
        for g in groups:
            assert peaks[g.name] <= g.limit_deg * (1 + 1e-9)
        held = [g for g in groups if peaks[g.name] >= g.limit_deg * (1 - 1e-9)]
        free = [i for g in groups if g not in held for i in g.indices]
        if held and free:
            mixed += 1
            # gradient of z' Wz z + u' Wu u + du' Wdu du (halved) at the command, free entries
            H = w.hessian(T)
            Wz, Wu, _ = w.matrices(*T.shape)
            grad = T.T @ Wz @ z + Wu @ u + H @ du
            Pinv = np.linalg.inv(P)
            # the free directions: position changes of the free groups only
            basis = Pinv[:, free]
            assert np.abs(basis.T @ grad).max() <= 1e-9 * max(1.0, np.abs(T.T @ z).max())
    assert mixed >= 1  # one group held, one re-optimised


@pytest.mark.parametrize("fraction", [0.8, 0.9])
@pytest.mark.parametrize(
    "rotor, mu",
    [("ch47-model", 0.0), ("ch47-model", 0.2), ("h34", 0.3)],
    ids=["ch47-mu0", "ch47-mu0.2", "h34-mu0.3"],
)
def test_clipped_hhc_on_both_reaches_ninety_percent_at_0p8_capacity(rotor, mu, fraction):
    """issue 18, item 4: the clipped HHC on the ``both`` set with the exact model, at 0.8 and
    0.9 x the disturbance capacity (hhc.analysis.capacity, the allocation's 90 % limit),
    reaches >= 90 % reduction in 60 revolutions with 0 violations (the group-wise clipper of
    the first release settled at 86.8 % and 85.8 % at 0.8 x on the model CH-47 mu 0.2 and the
    H-34 mu 0.3; the held-and-re-optimised one at 88.8 % and 82.8 % at 0.9 x on the model
    CH-47 mu 0 and the H-34 mu 0.3, where the joint allocation reaches 97.9 % and 98.0 %)."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import verify_robust_defaults as vrd

    from hhc.analysis.capacity import disturbance_capacity
    from hhc.analysis.loop_design import ROBUST_DEFAULTS
    from hhc.studies.comparison import DEFAULT_DISTURBANCE

    dp = discretize(make_plant(rotor, FlightCondition(mu), actuators="both"), 64)
    T, P = dp.tmatrix(), dp.position_map()
    auth = disturbance_capacity(dp, DEFAULT_DISTURBANCE, P=P).scale
    out = vrd.run_case(dp, ROBUST_DEFAULTS, 0.0, 1.0, fraction * auth, P, T, controllers=("hhc",))
    assert out["hhc"]["violations"] == 0
    assert out["hhc"]["reduction_percent"] >= 90.0


@pytest.mark.parametrize("n_blades, harmonic", [(3, 3), (4, 4)], ids=str)
def test_governor_sample_maps_shared_equal_the_direct_ones(n_blades, harmonic):
    """The governor's sampled-peak maps, shared between governors of one blade count and
    harmonic, are the bits of the direct computation (every blade's deflection at 256
    equispaced azimuths of the unit harmonics and trims); another blade count is a miss."""
    from hhc.controllers.limiters import _sample_maps
    from hhc.core.bladeframe import blade_deflection_histories
    from hhc.core.harmonics import sampling_error_factor

    env = hold_envelope(W, ZETA, harmonic, K)
    g = ActuatorGroup("flap", tuple(range(6)), LIMIT, ripple=env.ripple)
    a = TransitionGovernor(None, [g], n_blades, harmonic, {"flap": env})
    b = TransitionGovernor(None, [g], n_blades, harmonic, {"flap": env})
    k = TransitionGovernor._SAMPLES
    psi = 2 * np.pi * np.arange(k) / k
    H = blade_deflection_histories(np.eye(6), n_blades, harmonic, psi).reshape(6, -1).T
    T = blade_deflection_histories(np.zeros((3, 6)), n_blades, harmonic, psi, trim=np.eye(3))
    Hs, Ts, factor = a._samples
    assert b._samples is a._samples  # shared
    assert np.array_equal(Hs, H) and np.array_equal(Ts, T.reshape(3, -1).T)
    assert factor == float(sampling_error_factor(harmonic + 1, k))
    assert not Hs.flags.writeable and not Ts.flags.writeable
    other = _sample_maps(n_blades + 1, harmonic, k)
    assert other[0] is not Hs and other[0].shape == (k * (n_blades + 1), 6)


def test_one_governor_per_controller_build(monkeypatch):
    """A scenario's allocation controller builds one transition governor, the one its groups'
    margins come from: each allocator limit is the full limit less that governor's remnant."""
    import hhc.controllers.registry as registry

    built = []
    real = registry._governor

    def counting(ctx):
        built.append(real(ctx))
        return built[-1]

    monkeypatch.setattr(registry, "_governor", counting)
    _, _, ctl, _, _ = build(default_study().with_values({"controller.name": "allocation"}))
    assert len(built) == 1 and ctl.transition is built[0]
    full = {g.name: g for g in built[0].groups}
    for g in ctl.allocator.groups:
        r = built[0].remnant_deg(full[g.name])
        assert g.limit_deg == full[g.name].limit_deg - r
