"""The periodic (blade-by-blade) rotor as a truth plant: hhc.models.ltp and hhc.periodic_plant.

Checks, strongest first:

* a brute-force reference (tests/reference/periodic_blade.py: per-blade equations with the
  section loads integrated along the span at every instant, solve_ivp at rtol 1e-11) agrees
  with the sampled periodic plant's time history, states, tip twist and section lift;
* the steady-state N/rev response of the sampled plant equals the harmonic-balance T-matrix
  of hhc.models.periodic behind the actuators;
* in hover the periodic plant equals the LTI plant in time histories (harmonic and sampled
  controllers);
* the Floquet multipliers of the period map equal those of floquet_tmatrix's monodromy
  (DOP853), and in hover exp(2 pi s) of the LTI eigenvalues (plus the reactionless modes);
* the per-step maps converge at sixth order to a tight DOP853 reference, and the blade symmetry
  (period 2 pi / N) gives the same maps as integrating the whole revolution;
* a fixed-gain HHC designed on the LTI model: on the periodic H-34 at mu = 0.4 its observed
  per-update growth equals the exact lifted-loop spectral radius, which tends to the
  T-matrices' quasi-static 1.03 when the rotor settles between updates.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.integrate

from hhc.analysis.identify import identify_tmatrix
from hhc.analysis.loop import loop_spectral_radius
from hhc.controllers.base import OpenLoopInput
from hhc.controllers.lqg import LQGController
from hhc.controllers.tmatrix import HHCWeights, TMatrixController, update_map
from hhc.core.discrete import discretize
from hhc.core.disturbance import AirloadDisturbance, Disturbance, HubDisturbance, Noise
from hhc.core.periodic import PeriodicPlant
from hhc.core.plant import make_plant
from hhc.core.simulation import simulate
from hhc.core.steady import output_harmonics, steady_blade_outputs, steady_harmonics
from hhc.errors import InputError as SimulationError
from hhc.models import FlightCondition, RotorInputError, build_model, rotor_structure
from hhc.models.ltp import (
    blade_outputs,
    blade_response,
    floquet_multipliers,
    ltp_rotor,
    transition_maps,
)
from hhc.models.periodic import periodic_rotor, periodic_tmatrix

sys.path.insert(0, str(Path(__file__).resolve().parent))
from reference.periodic_blade import PeriodicRotorReference  # noqa: E402
from reference.periodic_checks import floquet_tmatrix  # noqa: E402

K_STEPS = 64
DEG = math.pi / 180.0
WEIGHTS = HHCWeights(1.0, 0.0, 0.0)


def rel(a, b) -> float:
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b))


@pytest.fixture(scope="module")
def structures():
    return {name: rotor_structure(name) for name in ("ch47-model", "h34")}


@pytest.fixture(scope="module")
def forward(structures):
    """Periodic plants (both actuators) in forward flight, discretized with the continuous-
    command maps: the model CH-47 at mu = 0.3 and the H-34 at mu = 0.4."""
    out = {}
    for name, mu in (("ch47-model", 0.3), ("h34", 0.4)):
        pp = PeriodicPlant.of(make_plant(structures[name], FlightCondition(mu)))
        out[name] = (pp, discretize(pp, K_STEPS, exact_commands=True))
    return out


def _rotor_inputs(pp, u_plant: np.ndarray) -> np.ndarray:
    """Rotor input harmonic vector [deg] (theta_0 .. eta_s) from plant-input harmonics."""
    uh = np.zeros(2 * pp.rotor.n_inputs)
    for i, (cols, _) in enumerate(pp.info["channels"]):
        uh[2 * cols.start : 2 * cols.stop] = u_plant[6 * i : 6 * i + 6]
    return uh


# ---------------------------------------------------------------------------------------------
# the per-step maps
# ---------------------------------------------------------------------------------------------
def test_step_maps_converge_to_a_tight_reference(forward):
    """Model CH-47, mu = 0.3, both actuators: the step maps [Phi_j | Gamma_j | G_air_j] of two
    steps against DOP853 at rtol 1e-13 on the augmented matrix ODE.  Halving the Magnus
    sub-step divides the error by 2^6 = 64 (sixth order: the ratio must lie in [40, 100]); at
    the default tolerance 1e-10 the maps are within it, and the Richardson estimate the
    scheme reports bounds the true error."""
    pp, dp = forward["ch47-model"]
    n, m, N = pp.n_states, pp.n_inputs, pp.harmonic
    h = 2 * math.pi / K_STEPS

    def generator(psi):
        M = pp.matrices(psi)
        c, s = np.cos(N * M.psi)[:, None, None], np.sin(N * M.psi)[:, None, None]
        return np.concatenate([M.A, M.B, M.B_alpha * c, M.B_alpha * s], axis=2)

    def reference(j):
        nq = m + 6

        def f(t, y):
            return (generator(np.array([t]))[0] @ y.reshape(n + nq, n)).ravel()

        def g(t, y):  # augmented [x; v] columns
            Y = y.reshape(n + nq, n + nq)
            out = np.zeros_like(Y)
            out[:n] = generator(np.array([t]))[0] @ Y
            return out.ravel()

        sol = scipy.integrate.solve_ivp(
            g,
            (j * h, (j + 1) * h),
            np.eye(n + nq).ravel(),
            method="DOP853",
            rtol=1e-13,
            atol=1e-16,
        )
        return sol.y[:, -1].reshape(n + nq, n + nq)[:n]

    steps = (5, 40)
    refs = [reference(j) for j in steps]

    def errors(tm):
        F = np.concatenate([tm.Phi, tm.Gamma], axis=2)
        return max(
            max(rel(F[j, :, :n], r[:, :n]), rel(F[j, :, n:], r[:, n:]))
            for j, r in zip(steps, refs, strict=True)
        )

    perm = pp.permutation()
    e4, e8 = (
        errors(transition_maps(generator, n, K_STEPS, permutation=perm, symmetry=N, substeps=s))
        for s in (4, 8)
    )
    assert 40.0 < e4 / e8 < 100.0
    tm = transition_maps(generator, n, K_STEPS, permutation=perm, symmetry=N, tol=1e-10)
    err = errors(tm)
    assert err < 1e-10
    assert err <= tm.error_estimate <= 1e-10
    # the plant's own maps are these
    assert rel(dp.Phi_j[steps[0]], refs[0][:, :n]) < 1e-10
    assert rel(dp.Gamma_j[steps[1]], refs[1][:, n : n + m]) < 1e-10


def test_blade_symmetry_gives_the_full_revolution(structures):
    """H-34 (N = 4) at mu = 0.4: Fourier samples of 1/4 revolution extended by the blade
    permutation give the same maps as integrating every sample."""
    pp = PeriodicPlant.of(
        make_plant(structures["h34"], FlightCondition(0.4), actuators="servoflap")
    )
    a = discretize(pp, K_STEPS)
    b = discretize(pp, K_STEPS, symmetry=False)
    assert rel(a.Phi_j, b.Phi_j) < 1e-12
    assert rel(a.Gamma_j, b.Gamma_j) < 1e-12
    assert rel(a.G_air, b.G_air) < 1e-12
    # and the state permutation is the symmetry of the matrices: A(psi + 2 pi/N) = Pi A Pi^T
    perm = pp.permutation()
    M0, M1 = pp.matrices(0.3), pp.matrices(0.3 + 2 * math.pi / pp.n_blades)
    assert np.abs(M1.A[0] - M0.A[0][perm][:, perm]).max() < 1e-12 * np.abs(M0.A).max()
    assert np.abs(M1.C[0] - M0.C[0][:, perm]).max() < 1e-12 * np.abs(M0.C).max()


# ---------------------------------------------------------------------------------------------
# steady state against harmonic balance
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["ch47-model", "h34"])
def test_simulated_steady_state_equals_periodic_tmatrix(forward, name):
    """The simulated steady-state N/rev response equals periodic_tmatrix to 1e-8.

    Why the comparison is exact: with continuous sinusoidal commands (the command input
    integrated exactly over every step, :meth:`continuous_commands`) the second-order
    actuators, which are time-invariant, turn an N/rev command into an exactly N/rev blade
    angle input with the gain w^2 / (w^2 - N^2 + 2 j zeta w N); the periodic rotor answers with
    harmonics N, 0, 2N, 3N, ... of which the DFT of the K = 64 samples per revolution returns
    the N/rev one exactly up to aliasing from harmonics >= K - N (negligible: the response
    falls off geometrically with harmonic order).  So the simulated T is periodic_tmatrix
    (harmonic balance, an independent solver of the same equations) times the actuator blocks.
    With the zero-order hold instead, the simulation realizes exactly the lifted T of
    :meth:`tmatrix`, and the hold's half-step lag separates the two by far more than 1e-8."""
    pp, dp = forward[name]
    T_hb = periodic_tmatrix(pp.rotor.system)  # (6, 12) per degree of blade angle
    cols = np.concatenate([np.r_[2 * c.start : 2 * c.stop] for c, _ in pp.info["channels"]])
    g = np.repeat(pp.g_reference, 2)[:, None]
    T_ref = T_hb[:, cols] @ pp.actuator_tmatrix() / g
    dpc = dp.continuous_commands()
    T_sim = identify_tmatrix(dpc, revolutions=15)
    assert rel(T_sim, T_ref) < 1e-8
    assert rel(dp.tmatrix(hold="exact"), T_ref) < 1e-8
    assert rel(pp.tmatrix(), T_ref) < 1e-12
    # zero-order hold: the simulation realizes the lifted T exactly; the hold matters
    T_zoh = identify_tmatrix(dp, revolutions=15)
    assert rel(T_zoh, dp.tmatrix()) < 1e-10
    assert rel(T_zoh, T_ref) > 1e-2


def test_continuous_peak_with_continuous_commands(forward):
    """With continuous sinusoidal commands (the quadrature term between samples) each servo's
    steady position is exactly the N/rev sinusoid of gain w^2 / (w^2 - N^2 + 2 j zeta w N), so
    the continuous blade peak of a settled revolution equals the exact peak of those position
    harmonics (:func:`peak_blade_deflection`) to the refined grid's 1e-6 deg; the held-command
    plant's peak differs by its hold ripple and lag."""
    from hhc.core.bladeframe import peak_blade_deflection

    pp, dp = forward["ch47-model"]
    u = np.array([0.8, -0.3, 0.5, 0.2, -0.4, 0.6] * 2)  # swashplate, servoflap
    res = simulate(dp.continuous_commands(), OpenLoopInput(u), revolutions=3)
    held = simulate(dp, OpenLoopInput(u), revolutions=3)
    N = pp.harmonic
    for g in pp.groups:
        w, z = g.actuator.bandwidth_per_rev, g.actuator.damping
        gain = w**2 / (w**2 - N**2 + 2j * z * w * N)
        c = u[2 * g.index[0] : 2 * g.index[0] + 6].reshape(3, 2) @ np.array([1.0, -1.0j])
        v = np.column_stack([(gain * c).real, -(gain * c).imag]).ravel()
        exact = float(peak_blade_deflection(v, pp.n_blades, N))
        assert res.peak_deflection[g.name][-1] == pytest.approx(exact, abs=1e-6)
        assert abs(held.peak_deflection[g.name][-1] - exact) > 1e-3


@pytest.mark.parametrize(
    "mu, inflow, flaps",
    [
        (0.0, "quasi-static", None),
        (0.0, "off", None),
        (0.3, "quasi-static", None),
        (0.3, "dynamic", [(0.45, 0.6), (0.7, 0.85)]),
    ],
    ids=["hover-qs", "hover-off", "0.3-qs", "0.3-two-flaps"],
)
def test_inflow_models_and_flap_sets(structures, mu, inflow, flaps):
    """The algebraic inflow branches and several servoflaps: the continuous-command T equals
    harmonic balance behind the actuators (1e-8), and in hover the held-command T equals the
    LTI plant's sampled T."""
    pp = PeriodicPlant.of(
        make_plant(structures["ch47-model"], FlightCondition(mu), inflow=inflow, flaps=flaps)
    )
    assert pp.rotor.has_inflow_states == (inflow == "dynamic")
    dp = discretize(pp, K_STEPS, exact_commands=True)
    T_hb = periodic_tmatrix(pp.rotor.system)
    cols = np.concatenate([np.r_[2 * c.start : 2 * c.stop] for c, _ in pp.info["channels"]])
    T_ref = T_hb[:, cols] @ pp.actuator_tmatrix() / np.repeat(pp.g_reference, 2)[:, None]
    assert rel(dp.tmatrix(hold="exact"), T_ref) < 1e-8
    if mu == 0.0:
        assert rel(dp.tmatrix(), discretize(pp.lti, K_STEPS).tmatrix()) < 1e-9


def test_other_harmonics_of_the_periodic_plant(forward, structures):
    """An N/rev command gives 0 and 2N/rev hub loads on the periodic rotor (the N/rev
    coefficients mix harmonics N apart) and none in hover, where the blade-by-blade rotor is
    time-invariant in the fixed frame.  The steady-state harmonics of the samples equal those
    of the simulation's last revolution, and their N/rev part is T u."""
    pp, dp = forward["ch47-model"]
    N = pp.harmonic
    u = np.zeros(2 * pp.n_inputs)
    u[6], u[1] = 1.0, 0.5  # eta_0 cos, theta_0 sin [deg]
    sh = steady_harmonics(dp, u)
    coef = dict(zip(sh["harmonics"].tolist(), sh["coefficients"], strict=True))
    size = {k: np.linalg.norm(v) for k, v in coef.items()}
    assert size[0] > 1e-2 * size[N] and size[2 * N] > 1e-3 * size[N]
    assert max(size[k] for k in range(2 * N + 1) if k % N) < 1e-12 * size[N]
    np.testing.assert_allclose(coef[N], dp.tmatrix() @ u, rtol=0, atol=1e-12 * size[N])
    res = simulate(dp, OpenLoopInput(u), revolutions=15)
    last = output_harmonics(res)["coefficients"][-1]
    np.testing.assert_allclose(last, sh["coefficients"], rtol=0, atol=1e-12 * size[N])
    hover = PeriodicPlant.of(make_plant(structures["ch47-model"], FlightCondition(0.0)))
    sh0 = steady_harmonics(discretize(hover, K_STEPS), u)
    rest = [
        np.linalg.norm(c)
        for k, c in zip(sh0["harmonics"], sh0["coefficients"], strict=True)
        if k != N
    ]
    assert max(rest) < 1e-11 * np.linalg.norm(sh0["coefficients"][N])


# ---------------------------------------------------------------------------------------------
# hover: the periodic plant is the LTI plant
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["ch47-model", "h34"])
def test_hover_equals_lti_in_time_histories(structures, name):
    """Hover: the blade-by-blade rotor summed into hub loads is the MBC model exactly (the
    H-34's reactionless blade modes are not excited by fixed-frame inputs), so the sampled
    time histories must agree to 1e-9 of their size, for a harmonic controller (lifted maps)
    and for the LQG (per-step maps), with airload and hub disturbances and noise."""
    pp = PeriodicPlant.of(make_plant(structures[name], FlightCondition(0.0)))
    dp, dl = discretize(pp, K_STEPS), discretize(pp.lti, K_STEPS)
    dist = Disturbance(
        hub=HubDisturbance(amplitude=(0.05, 0.02, 0.02), phase_deg=(0.0, 20.0, 40.0)),
        airload=AirloadDisturbance(amplitude=(0.1, 0.05, 0.05), phase_deg=(0.0, 30.0, 60.0)),
    )
    noise = Noise(std_g=(1e-3, 1e-3, 1e-3), seed=3)
    lqg = LQGController(pp.lti)
    weights = HHCWeights(1.0, 1e-3, 0.0)  # both actuators: 12 inputs, 6 outputs
    for make in (lambda: TMatrixController(dl.tmatrix(), weights=weights, alpha=0.5), lambda: lqg):
        a = simulate(dp, make(), revolutions=10, disturbance=dist, noise=noise)
        b = simulate(dl, make(), revolutions=10, disturbance=dist, noise=noise)
        for key in ("outputs", "positions", "commands"):
            x, y = getattr(a, key), getattr(b, key)
            assert np.abs(x - y).max() < 1e-9 * np.abs(y).max(), key
        assert np.abs(a.harmonics - b.harmonics).max() < 1e-9 * np.abs(b.harmonics).max()


# ---------------------------------------------------------------------------------------------
# brute force
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "name, mu, n_modes", [("ch47-model", 0.3, 9), ("h34", 0.4, 3)], ids=["ch47-0.3", "h34-0.4"]
)
def test_brute_force_reference_time_history(name, mu, n_modes):
    """One revolution from rest under held N/rev commands on both actuators and an N/rev
    airload: hub loads, every state, the elastic tip twist and the tip section lift
    coefficient of the sampled periodic plant against the independent per-blade integration
    (the H-34 with three modes to keep the stiff torsion modes affordable for DOP853).
    Tolerance 1e-9 of each signal's size: the reference integrates at rtol 1e-11, the maps are
    accurate to 1e-10 per step."""
    st = rotor_structure(name, n_modes=n_modes)
    fl = FlightCondition(mu)
    pp = PeriodicPlant.of(make_plant(st, fl))
    dp = discretize(pp, K_STEPS)
    u = np.zeros(2 * pp.n_inputs)
    u[0], u[3], u[6], u[11] = 0.5, -0.3, 1.0, 0.7  # theta_0 c, theta_c s, eta_0 c, eta_s s
    air = AirloadDisturbance(amplitude=(0.2, 0.1, 0.05), phase_deg=(0.0, 40.0, -70.0))
    res = simulate(dp, OpenLoopInput(u), revolutions=1, disturbance=air)
    channels = [
        ("pitch", None, g.actuator.bandwidth_per_rev, g.actuator.damping)
        if g.name == "swashplate"
        else ("flap", 0, g.actuator.bandwidth_per_rev, g.actuator.damping)
        for g in pp.groups
    ]
    ref = PeriodicRotorReference(st, fl, channels)
    a6 = air.coefficients(1)[0]
    Y_ref, X_ref = ref.simulate(res.commands, a6, K_STEPS)
    scale = np.abs(Y_ref).max(axis=0)
    assert np.all(np.abs(res.outputs - Y_ref).max(axis=0) < 1e-9 * scale)
    # states: the plant's own step maps from rest, same ordering as the reference
    X = np.zeros((K_STEPS, pp.n_states))
    for j in range(K_STEPS - 1):
        X[j + 1] = dp.Phi_j[j] @ X[j] + dp.Gamma_j[j] @ res.commands[j] + dp.G_air[j] @ a6
    assert np.all(np.abs(X - X_ref).max(axis=0) <= 1e-9 * np.abs(X_ref).max(axis=0) + 1e-15)
    # blade outputs from the plant's states against the reference's section kinematics
    nb = pp.rotor.n_blades * pp.rotor.n_modes
    psi = dp.dt * np.arange(K_STEPS)
    N = pp.harmonic
    alpha = DEG * np.stack(
        [a6[2 * k] * np.cos(N * psi) + a6[2 * k + 1] * np.sin(N * psi) for k in range(3)], 1
    )
    nz = pp.n_rotor_states
    ang = np.zeros((K_STEPS, pp.rotor.n_inputs))
    for i, (cols, _) in enumerate(pp.info["channels"]):
        ang[:, cols] = X[:, nz + 6 * i : nz + 6 * i + 3]
    for station in (1.0, 0.7):
        bo = blade_outputs(
            pp.rotor,
            psi,
            X[:, :nb],
            X[:, nb : 2 * nb],
            X[:, 2 * nb : 2 * nb + 3],
            ang,
            alpha=alpha,
            station=station,
        )
        tw, cl = zip(
            *(
                ref.blade_quantities(p, x, v, al, station)
                for p, x, v, al in zip(psi, X_ref, res.commands, alpha, strict=True)
            ),
            strict=True,
        )
        tw, cl = np.degrees(np.array(tw)).T, np.array(cl).T
        assert np.abs(bo.twist_tip_deg - tw).max() < 1e-9 * np.abs(tw).max()
        assert np.abs(bo.lift_coefficient - cl).max() < 1e-9 * np.abs(cl).max()


# ---------------------------------------------------------------------------------------------
# Floquet multipliers
# ---------------------------------------------------------------------------------------------
def _match(expected, got) -> float:
    """Largest distance after pairing every expected multiplier with its nearest unused one."""
    got = list(got)
    worst = 0.0
    for z in sorted(expected, key=abs, reverse=True):
        i = int(np.argmin(np.abs(np.asarray(got) - z)))
        worst = max(worst, abs(got.pop(i) - z))
    return worst


def test_floquet_multipliers_match_floquet_tmatrix():
    """Model CH-47 (three modes), mu = 0.3: the multipliers of the period map built from the
    2 pi / N map and the blade permutation equal the eigenvalues of floquet_tmatrix's
    monodromy matrix (DOP853 over the whole revolution, rtol 1e-11)."""
    st = rotor_structure("ch47-model", n_modes=3)
    fl = FlightCondition(0.3)
    fr = floquet_multipliers(st, fl)
    _, rho = floquet_tmatrix(periodic_rotor(st, fl), return_multipliers=True)
    assert fr.multipliers.size == rho.size
    assert _match(rho, fr.multipliers) < 1e-9
    assert fr.spectral_radius == pytest.approx(np.abs(rho).max(), rel=1e-9)
    assert fr.least_damped_exponent == pytest.approx(np.log(np.abs(rho).max()) / (2 * np.pi))
    assert fr.least_damped_exponent < 0


@pytest.mark.parametrize("name", ["ch47-model", "h34"])
def test_floquet_multipliers_in_hover_are_the_lti_eigenvalues(structures, name):
    """Hover: multipliers = exp(2 pi s) of the LTI eigenvalues, plus for the four-bladed H-34
    the reactionless (differential) mode, which the MBC model drops: each blade then moves
    as the isolated rotating blade without inflow, M a'' - (C^1 + M^1) a' + (K - A^2) a = 0
    (Eqs. 2.20, 2.45, 2.48, 2.52 at mu = 0)."""
    st = structures[name]
    fr = floquet_multipliers(st, FlightCondition(0.0))
    expected = list(np.exp(2 * np.pi * build_model(st, FlightCondition(0.0)).eigenvalues()))
    if st.props.blades == 4:
        ai, md = st.aero, st.modes
        nm = md.n_modes
        Mi = np.linalg.inv(md.M_LL)
        A = np.block(
            [
                [np.zeros((nm, nm)), np.eye(nm)],
                [-Mi @ (md.K_LL - ai.A[2]), Mi @ (ai.C[1] + ai.M[1])],
            ]
        )
        expected += list(np.exp(2 * np.pi * np.linalg.eigvals(A)))
    assert len(expected) == fr.multipliers.size
    assert _match(expected, fr.multipliers) < 1e-10


def test_plant_period_map_contains_rotor_and_actuator_multipliers(forward):
    """The sampled plant's revolution map Phi_rev (product of its 64 step maps) has as
    eigenvalues the rotor's Floquet multipliers (computed on another grid by
    floquet_multipliers) and exp(2 pi s) of the actuator poles."""
    pp, dp = forward["ch47-model"]
    fr = floquet_multipliers(pp.rotor)
    act = []
    for g in pp.groups:
        w, z = g.actuator.bandwidth_per_rev, g.actuator.damping
        s = -z * w + 1j * w * math.sqrt(1 - z * z)
        act += 3 * [np.exp(2 * np.pi * s), np.exp(2 * np.pi * np.conj(s))]
    lam = np.linalg.eigvals(dp.Phi_rev)
    assert _match(np.concatenate([fr.multipliers, act]), lam) < 1e-9


# ---------------------------------------------------------------------------------------------
# blade-frame outputs
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["ch47-model", "h34"])
def test_steady_blade_outputs_equal_harmonic_balance(forward, name):
    """Tip twist, section lift coefficient and hub loads of the sampled plant's steady state
    under continuous N/rev commands equal those of the harmonic-balance solution
    (blade_response) fed with the actuators' N/rev positions, at every sample and blade."""
    pp, dp = forward[name]
    u = np.zeros(2 * pp.n_inputs)
    u[6], u[1], u[9] = 1.0, 0.3, -0.4
    bo = steady_blade_outputs(dp.continuous_commands(), u, station=0.7)
    uh = _rotor_inputs(pp, pp.actuator_tmatrix() @ u)
    br = blade_response(pp.rotor, uh, n_points=K_STEPS, station=0.7)
    for key in ("twist_tip_deg", "pitch_tip_deg", "lift_coefficient", "hub"):
        x, y = getattr(bo, key), getattr(br, key)
        assert np.abs(x - y).max() < 1e-9 * np.abs(y).max(), key


def test_servoflap_twists_the_blade_nose_down(structures):
    """Aileron reversal (thesis Sec. 3, model-targets): on the model CH-47 in hover, a
    trailing-edge-down servoflap (positive eta, nose-down flap moment, pbar < 0) twists the
    blade nose down; at 3/rev, below the first torsion frequency (4.5/rev), a damped torsion
    mode answers a nose-down moment with a lag of less than 90 deg behind antiphase, so the
    tip twist correlates negatively with the flap angle (-cos of that lag; measured -0.76 on
    the calibrated blade, whose aerodynamic and flap-coupled torsion damping set the lag)."""
    R = ltp_rotor(structures["ch47-model"], 0.0)
    uh = np.zeros(2 * R.n_inputs)
    uh[6] = 1.0  # eta_0 = cos(3 psi) deg
    br = blade_response(R, uh)
    eta = np.cos(3 * br.psi)
    for q in range(R.n_blades):  # eta_0 is the same on every blade
        assert np.corrcoef(br.twist_tip_deg[q], eta)[0, 1] < 0


# ---------------------------------------------------------------------------------------------
# HHC designed on the LTI model, running on the periodic rotor
# ---------------------------------------------------------------------------------------------
def _per_update_rate(ctl, res) -> float:
    """Asymptotic per-update growth of the vibration index: log-linear fit over the second
    half of the updates still above round-off."""
    revs = np.array([h["rev"] for h in ctl.history])
    v = res.vibration[revs]
    keep = np.nonzero(v > 1e-9 * v.max())[0]
    keep = keep[keep.size // 2 :]
    return float(np.exp(np.polyfit(keep, np.log(v[keep]), 1)[0]))


@pytest.fixture(scope="module")
def h34_servoflap(structures):
    pp = PeriodicPlant.of(
        make_plant(structures["h34"], FlightCondition(0.4), actuators="servoflap")
    )
    return pp, discretize(pp, K_STEPS), discretize(pp.lti, K_STEPS)


@pytest.mark.parametrize(
    "design, alpha, settle",
    [("lti", 1.0, 2), ("lti", 1.0, 0), ("lti", 0.5, 2), ("periodic", 1.0, 0)],
    ids=["lti-a1-settle2", "lti-a1-every-rev", "lti-a0.5", "periodic-T"],
)
def test_hhc_on_the_periodic_h34(h34_servoflap, design, alpha, settle):
    """H-34, mu = 0.4, servoflap, Wz = I, Wu = 0.  The quasi-static radius of the LTI-designed
    gain on the periodic T is 1.03 (> 1).  When the rotor settles before each update the exact
    lifted loop has that radius and the simulation diverges at it; updating every revolution
    the rotor's transient changes the loop (radius 0.80 here) and it converges; alpha = 0.5 or
    a design on the periodic T converge.  In every case the observed per-update rate of the
    vibration index equals the lifted radius to 2 %."""
    pp, dp, dl = h34_servoflap
    T_hat = dl.tmatrix() if design == "lti" else dp.tmatrix()
    ctl = TMatrixController(T_hat, weights=WEIGHTS, alpha=alpha, settle_revs=settle)
    rho = loop_spectral_radius(dp, ctl)
    _, rho_qs = update_map(dp.tmatrix(), dl.tmatrix(), WEIGHTS, 1.0)
    assert 1.02 < rho_qs < 1.04
    if design == "lti" and alpha == 1.0 and settle > 0:
        assert rho == pytest.approx(rho_qs, rel=1e-3)
    res = simulate(
        dp, ctl, revolutions=60 * (settle + 1), disturbance=HubDisturbance((0.05, 0.02, 0.02))
    )
    observed = _per_update_rate(ctl, res)
    assert observed == pytest.approx(rho, rel=0.02)
    assert (res.vibration[-1] > res.vibration[0]) == (rho > 1)


# ---------------------------------------------------------------------------------------------
# interface and errors
# ---------------------------------------------------------------------------------------------
def test_plant_interface(forward):
    pp, dp = forward["ch47-model"]
    lti = make_plant(pp.lti.model, actuators="both")
    assert pp.input_names == lti.input_names and pp.output_names == lti.output_names
    assert len(pp.state_names) == pp.n_states == pp.n_rotor_states + 12
    assert pp.rotor.n_states == 2 * 3 * 9 + 3
    K, n, m = K_STEPS, pp.n_states, pp.n_inputs
    shapes = {
        "Phi_j": (K, n, n),
        "Gamma_j": (K, n, m),
        "C_j": (K, 3, n),
        "D_j": (K, 3, m),
        "G_air": (K, n, 6),
        "O": (K, 3, n),
        "H_u": (K, 3, 2 * m),
        "Phi_rev": (n, n),
        "L_u": (n, 2 * m),
        "Z_x": (6, n),
    }
    for key, shape in shapes.items():
        assert getattr(dp, key).shape == shape, key
    # actuator positions read the actuator states only, in degrees
    x = np.zeros(n)
    x[pp.n_rotor_states + 1] = DEG
    assert pp.C_pos @ x == pytest.approx(np.eye(m)[1])
    assert dp.maps_info["error_estimate"] <= dp.maps_info["tol"]
    fr = floquet_multipliers(pp.rotor)
    assert set(fr.as_dict()) >= {"mu", "spectral_radius", "least_damped_exponent_per_rev"}
    # simulate / discretize accept the continuous periodic plant and discretize it themselves
    u = np.zeros(2 * m)
    u[4] = 1.0
    a = simulate(pp, OpenLoopInput(u), revolutions=3, steps_per_rev=K_STEPS)
    b = simulate(dp, OpenLoopInput(u), revolutions=3)
    assert np.abs(a.outputs - b.outputs).max() < 1e-12 * np.abs(b.outputs).max()
    with pytest.raises(SimulationError, match="Plant or a PeriodicPlant"):
        discretize(object(), K_STEPS)


def test_errors(forward):
    pp, dp = forward["ch47-model"]
    with pytest.raises(SimulationError, match="steps_per_rev"):
        discretize(pp, 6)
    with pytest.raises(SimulationError, match="PeriodicPlant"):
        discretize(pp.lti, K_STEPS, exact_commands=True)
    with pytest.raises(SimulationError, match="needs an LTI Plant"):
        PeriodicPlant.of(pp)
    with pytest.raises(SimulationError, match="frequency response"):
        dp.frequency_response([3.0])
    with pytest.raises(SimulationError, match="hold"):
        dp.tmatrix(hold="foh")
    with pytest.raises(SimulationError, match="harmonic"):
        dp.tmatrix(harmonic=2)
    with pytest.raises(SimulationError, match="harmonic controllers"):
        dp.continuous_commands().step_matrices()
    zoh_only = discretize(PeriodicPlant.of(make_plant("ch47-model", FlightCondition(0.1))), K_STEPS)
    with pytest.raises(SimulationError, match="exact_commands"):
        zoh_only.continuous_commands()
    with pytest.raises(SimulationError, match="exact_commands"):
        zoh_only.tmatrix(hold="exact")
    with pytest.raises(SimulationError, match="u must be 12"):
        steady_harmonics(dp, np.zeros(5))
    with pytest.raises(RotorInputError, match="station"):
        blade_response(pp.rotor, np.zeros(12), station=1.2)
    with pytest.raises(RotorInputError, match="u_harmonics"):
        blade_response(pp.rotor, np.zeros(5))
    with pytest.raises(RotorInputError, match="tol"):
        transition_maps(lambda psi: np.zeros((psi.size, 2, 2)), 2, 8, tol=0.0)
    with pytest.raises(RotorInputError, match="psi"):
        pp.rotor.matrices(np.array([np.nan]))


def test_matrices_at_the_samples_are_kept_and_equal_pointwise(forward):
    """The plant's matrices at the sample azimuths (kept: the discretization and the loads of
    every run ask for them) equal their evaluation one azimuth at a time, are read-only, and
    a second request returns the kept ones."""
    pp, dp = forward["ch47-model"]
    psi = dp.dt * np.arange(dp.steps_per_rev)
    M = pp.matrices(psi)
    assert pp.matrices(2 * np.pi / dp.steps_per_rev * np.arange(dp.steps_per_rev)) is M
    assert not M.A.flags.writeable and not M.B.flags.writeable
    for j in (0, 7, dp.steps_per_rev - 1):
        one = pp.matrices(psi[j])  # a single azimuth: evaluated, not kept
        for name in ("A", "B", "B_alpha", "C", "D", "D_alpha"):
            np.testing.assert_allclose(
                getattr(M, name)[j],
                getattr(one, name)[0],
                rtol=0,
                atol=1e-13 * np.abs(getattr(M, name)).max(),
            )
