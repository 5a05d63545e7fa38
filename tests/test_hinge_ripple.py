"""The servoflap hinge-moment limit between samples (issue 19 item 5: "held at every instant").

The held (staircase) command makes the servo's acceleration jump at every step; the flap's
own inertia and apparent mass turn that into a hinge-moment ripple the steady N/rev map does
not see.  hhc.controllers.loadlimits bounds it (hold_acceleration_ripple, hinge_moment_ripple).
Checks:

* hold_acceleration_ripple against an independent calculation: the servo's closed-form
  response to the held phasor (modal solution of the second-order servo, tests/reference);
* the own-term coefficients k0, k1, k2 reproduce the hinge-moment map's flap-only column
  less the blade's motion (k2 N^2 is the flap's inertia, 28 % / 41 % of the N/rev moment);
* the simulated rotor's hinge moment at 128 exact instants per step of the whole run
  (transients included, every blade): the run's held commands replayed through the plant
  discretized at 64 x 128 steps per revolution (exact zero-order hold, independent of the
  ripple bound), the loads from the full state (blade motion, inflow, servo) at every instant.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import sys

import numpy as np
import pytest

from hhc.controllers import loadlimits
from hhc.controllers.allocation import FlapLimitedAllocator
from hhc.controllers.limiters import ActuatorGroup, amplitude_sum
from hhc.controllers.loadlimits import (
    hinge_moment_limit,
    hinge_moment_ripple,
    hold_acceleration_ripple,
    hold_rate_ripple,
)
from hhc.core.discrete import discretize
from hhc.core.loads import load_histories
from hhc.core.plant import make_plant
from hhc.models.actuator_loads import (
    hinge_moment_map,
    servoflap_hinge_moment,
    servoflap_own_hinge_coefficients,
)
from hhc.models.blade_motion import blade_harmonics
from hhc.studies.run import run_scenario
from hhc.studies.scenario import design_of, scenario_from_dict

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from reference.held_servo import held_servo_ripples  # noqa: E402

ROTORS = ("ch47-model", "h34")
POINTS = 128  # exact instants per step of the fine-grid check


@pytest.mark.parametrize("K", [64, 128, 256])
def test_acceleration_ripple_against_the_closed_form_servo(K):
    """hold_acceleration_ripple (and hold_rate_ripple) equal the sup over 4096 instants per
    step of the closed-form held-servo response (tests/reference/held_servo.py) within their
    Lipschitz pad (half a spacing x 1.25 x the slope, at 256 instants: measured +0.5-0.7 %
    on the acceleration, +1.5-1.8 % on the rate, whose sup sits at the step where the rate's
    slope jumps; allowed 3 %) and are never below it; the closed form's values: 2.02 at 64
    steps per revolution, 0.914 at 128, 0.433 at 256."""
    eps_r, eps_a = held_servo_ripples(10.0, 0.7, 3, K, 4096)
    a = hold_acceleration_ripple(10.0, 0.7, 3, K)
    r = hold_rate_ripple(10.0, 0.7, 3, K)
    assert eps_a * (1 - 1e-9) <= a <= eps_a * (1 + 3e-2)
    assert eps_r * (1 - 1e-9) <= r <= eps_r * (1 + 3e-2)
    expected = {64: 2.017, 128: 0.9141, 256: 0.4335}[K]
    assert eps_a == pytest.approx(expected, rel=1e-3)


@pytest.mark.parametrize("rotor", ROTORS)
def test_own_coefficients_are_the_flap_part_of_the_map(rotor):
    """k0 + jN k1 + (jN)^2 k2 (per degree) is the flap-only part of the N/rev hinge moment of
    eta_0: the map's collective-flap column less its blade-motion part, which is what the map
    gives with the flap's own coefficients zeroed (here: evaluated on the same response with
    the flap angle removed).  The inertial k2 N^2 share matches the figures quoted in the brief
    (28 % model CH-47, 41 % H-34)."""
    plant = make_plant(rotor, actuators="servoflap")
    N = plant.harmonic
    k = servoflap_own_hinge_coefficients(plant.model)
    own = math.radians(1.0) * (k[0] + 1j * N * k[1] + (1j * N) ** 2 * k[2])
    hm = hinge_moment_map(plant.model, plant.input_names)
    total = hm.coefficients[0, 1, 0]  # blade 0, N/rev, eta_0 cosine
    comp = [c for c in blade_harmonics(plant.model, "eta_0", float(N), blade=0)
            if np.isclose(c.omega[0], N)][0]  # fmt: skip
    mo = comp.motion()
    z = np.zeros_like(mo.eta)
    blade_only = servoflap_hinge_moment(dataclasses.replace(mo, eta=z, eta_rate=z, eta_acc=z))[
        "total"
    ][0]
    assert own + blade_only == pytest.approx(total, rel=1e-10)
    share = abs(math.radians(1.0) * N**2 * k[2]) / abs(total)
    assert share == pytest.approx({"ch47-model": 0.279, "h34": 0.407}[rotor], abs=2e-3)


def _scenario(limit=None, use="servoflap"):
    flap = {} if limit is None else {"hinge_moment_limit_Nm": limit}
    return scenario_from_dict(
        {
            "rotor": {"name": "ch47-model"},
            "flight": {"mu": 0.0},
            "actuators": {"use": use, "servoflap": flap},
            "disturbance": {"hub": {"amplitude_g": [0.04, 0.03, 0.03], "phase_deg": [0, 60, -30]}},
            "controller": {"name": "allocation"},
            "simulation": {"revolutions": 40, "steps_per_rev": 64},
        }
    )


def _fine_hinge_moment(sc, sim) -> np.ndarray:
    """The simulated rotor's hinge moment [N m] at POINTS exact instants of every step, every
    blade, shape (n_blades, S POINTS): the run's held commands replayed through the plant's
    exact discretization at K POINTS steps per revolution from the run's zero initial state
    (the revolution-start states from the K-step discretization, exact at the samples), the
    loads of the full state (hhc.core.loads.load_histories) at the start of every fine step.
    The hub disturbance is output-additive: it moves no blade."""
    plant, dp = design_of(sc)
    K = sim.steps_per_rev
    V = np.asarray(sim.commands, float)  # (S, m) held commands
    R = V.shape[0] // K
    Phi, Gam = dp.Phi, dp.Gamma
    X = np.zeros((R, Phi.shape[0]))
    x = np.zeros(Phi.shape[0])
    for j in range(R * K):
        if j % K == 0:
            X[j // K] = x
        x = Phi @ x + Gam @ V[j]
    fine = discretize(plant, K * POINTS)
    Vf = np.repeat(V, POINTS, axis=0).reshape(R, K * POINTS, -1)
    m = V.shape[1]
    out = []
    for r0 in range(0, R, 5):  # five revolutions at a time (memory)
        r1 = min(R, r0 + 5)
        h = load_histories(
            fine, X[r0:r1], Vf[r0:r1], np.zeros((r1 - r0, 2 * m)), np.zeros((r1 - r0, 6)), r0
        )
        out.append(h.hinge_moment["servoflap"][:, :, 0])
    return np.concatenate(out, axis=1)


@pytest.fixture(scope="module")
def free_run():
    sc = _scenario()
    run = run_scenario(sc, details=False)
    plant, dp = design_of(sc)
    return sc, run, plant, dp


def test_the_fine_replay_is_the_run_at_its_samples(free_run):
    """The replay at 128 instants per step, read at the samples, is the run's own hinge-moment
    history (load_histories of the K-step discretization) to 1e-9 of its peak: the fine grid
    is the simulated rotor, not another model."""
    sc, run, plant, _ = free_run
    fine = _fine_hinge_moment(sc, run.simulation)
    own = run.simulation.actuator_loads().hinge_moment["servoflap"][:, :, 0]
    np.testing.assert_allclose(fine[:, ::POINTS], own, rtol=0, atol=1e-9 * np.abs(own).max())


def test_the_hinge_ripple_bounds_the_simulated_departure(free_run):
    """No limit: over the last five revolutions (the command converged) the simulated hinge
    moment at 128 instants per step departs from the steady N/rev moment of the sampled
    positions by at most hinge_moment_ripple x (A_{N-1} + A_N + A_{N+1}) (measured 0.93 x:
    the bound is not loose by more than 2 x) -- the blade's own motion between samples,
    not in the bound, is filtered well below the flap's own terms."""
    sc, run, plant, dp = free_run
    sim = run.simulation
    K = sim.steps_per_rev
    fine = _fine_hinge_moment(sc, sim).reshape(plant.n_blades, -1, POINTS)[:, -5 * K :]
    v = dp.position_map() @ sim.u_history[-1]
    g = plant.group("servoflap")
    lim = hinge_moment_limit(plant, g, 1.0)
    tau = 2 * math.pi / K * np.arange(POINTS) / POINTS
    steady = np.stack([lim.history(v, p + tau) for p in sim.psi[-5 * K :]], axis=1)
    u6 = v[[2 * i + k for i in g.index for k in (0, 1)]]
    bound = hinge_moment_ripple(plant, g, K) * float(amplitude_sum(u6))
    dev = np.abs(fine - steady).max()
    assert dev <= bound
    assert dev > 0.5 * bound


def test_a_hinge_limit_holds_at_every_instant_of_the_simulated_rotor(free_run, monkeypatch):
    """Limit 0.6 x the unconstrained run's peak (fine grid): the simulated hinge moment at 128
    exact instants per step of the whole run, every blade, transients included, stays within
    the limit (measured peak 0.80 x the limit: the conservatism of the ripple bound, a sum of
    absolute values of the three own terms), and the reduction falls (100 % -> 51 %).
    Without the ripple (the steady N/rev map only, before issue 19's between-sample bound)
    the same limit is exceeded between samples (measured 1.19 x)."""
    sc0, run0, plant, _ = free_run
    free_peak = np.abs(_fine_hinge_moment(sc0, run0.simulation)).max()
    limit = 0.6 * free_peak
    sc = _scenario(limit)
    run = run_scenario(sc, details=False)
    peak = np.abs(_fine_hinge_moment(sc, run.simulation)).max()
    assert peak <= limit
    assert peak > 0.7 * limit
    red0 = run0.summary["vibration_reduction_percent"]
    assert run.summary["vibration_reduction_percent"] < red0 - 10.0
    assert run.summary["failed_updates"] == 0
    monkeypatch.setattr(loadlimits, "hinge_moment_ripple", lambda *args: 0.0)
    steady_only = run_scenario(_scenario(limit), details=False)
    assert np.abs(_fine_hinge_moment(sc, steady_only.simulation)).max() > 1.1 * limit


def test_root_pitch_and_flap_hold_the_hinge_limit_at_every_instant():
    """Root pitch and servoflap together: the allocation moves the work to the swashplate,
    whose servo ripple (the root pitch's acceleration in the flap's inertial hinge moment)
    enters as a second ripple term (BladeLoadLimit.extra_ripples).  Limit 0.3 x the free
    peak: the simulated hinge moment at 128 instants per step of the whole run is within it
    (measured 0.82 x); with the flap's ripple term alone it was 2.09 x the limit."""
    sc0 = _scenario(use="both")
    run0 = run_scenario(sc0, details=False)
    limit = 0.3 * np.abs(_fine_hinge_moment(sc0, run0.simulation)).max()
    sc = _scenario(limit, use="both")
    plant, _ = design_of(sc)
    lim = hinge_moment_limit(plant, plant.group("servoflap"), limit, steps_per_rev=64)
    assert len(lim.ripple_terms) == 2 and lim.extra_ripples[0][0] > 0.0
    run = run_scenario(sc, details=False)
    peak = np.abs(_fine_hinge_moment(sc, run.simulation)).max()
    assert 0.5 * limit < peak <= limit
    red0 = run0.summary["vibration_reduction_percent"]
    assert run.summary["vibration_reduction_percent"] < red0 - 10.0


@pytest.mark.parametrize("constraint", ["sampled", "cone"])
def test_the_scale_solvers_agree_with_two_ripple_terms(constraint):
    """max_feasible_scale with the hinge limit of root pitch and flap (two ripple terms):
    Clarabel's hand-built SOCP and the cvxpy statement agree (1e-6), and the command at that
    scale holds steady peak + both ripple terms x their amplitudes <= limit on 720 azimuths."""
    plant = make_plant("ch47-model", actuators="both")
    rng = np.random.default_rng(11)
    T, z = rng.normal(size=(6, 12)), rng.normal(size=6)
    lim = hinge_moment_limit(plant, plant.group("servoflap"), 0.05, steps_per_rev=64)
    groups = [
        ActuatorGroup("swashplate", tuple(range(0, 6)), 50.0),
        ActuatorGroup("servoflap", tuple(range(6, 12)), 50.0),
    ]
    a = FlapLimitedAllocator(
        (6, 12), groups, (1.0, 1e-2, 0.0), 3, 3, constraint=constraint, load_limits=[lim]
    )
    s_cl, u = a.max_feasible_scale(z, T, 0.9, return_command=True)
    s_cv = a.max_feasible_scale(z, T, 0.9, method="cvxpy")
    assert s_cl == pytest.approx(s_cv, rel=1e-6)
    psi = 2 * math.pi * np.arange(720) / 720
    peak = np.abs(lim.history(u, psi)).max()
    peak += sum(eps * float(amplitude_sum(u[list(idx)])) for eps, idx in lim.ripple_terms)
    assert peak <= 0.05 * (1 + 1e-6)
