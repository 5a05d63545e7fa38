"""Exact per-update map of the lifted sampled-data HHC loop against the simulated loop.

References
----------
* The simulation itself (:func:`hhc.core.simulation.simulate` with the controllers of
  :mod:`hhc.controllers` and :mod:`hhc.comparison`): the observed per-update decay of the
  command increments must equal the reported radius.  It is measured without the model by a
  Hankel dynamic-mode decomposition of the increments ``du_k = u_{k+1} - u_k`` (two delays,
  SVD rank truncation), whose largest eigenvalue modulus is the decay rate of the slowest
  modes of the simulated sequence; with two delays it resolves the 12 slowest modes, which
  separates the dominant one from the rest even when the rotor does not settle.
* Issue 9 (independent check of the controllers): 0.717 is the per-update contraction of
  the loop ``hhc compare`` builds (servoflap, mu = 0.2, model CH-47, update every revolution,
  no settling, alpha = 1), and 1.13 that loop's radius with the model 0.9 T rotated +40 deg.
  Both were measured on the first release's blade, kept as
  ``tests/reference/ch47-model-first-release.toml``; the shipped blade is recalibrated.
* Johnson, NASA TP-1996 (1982), quasi-static relaxed update with ``Wu = 0`` and a square T:
  a model ``g T e^{j phi}`` gives ``rho = |1 - alpha e^{-j phi} / g|``, hence the phase
  margin ``arccos(alpha / 2)`` and the gain range ``g > alpha / 2``; the exact loop must tend
  to it when the rotor settles fully between updates.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hhc.analysis.loop import (
    design_update_map,
    lift_plant,
    loop_spectral_radius,
    loop_update_map,
    observed_radius,
    steady_tmatrix,
    update_matrix,
)
from hhc.analysis.robustness import (
    ModelUncertainty,
    convergence_margins,
    model_error,
    model_gains,
    radius_map,
    worst_case_radius,
)
from hhc.controllers.allocation import PositionLimitedAllocator
from hhc.controllers.identification import RLSIdentifier
from hhc.controllers.limiters import ClippedHHCAllocator, actuator_groups
from hhc.controllers.tmatrix import HHCDesign, TMatrixController, rotate_phase
from hhc.core.discrete import discretize
from hhc.core.disturbance import HubDisturbance
from hhc.core.plant import make_plant
from hhc.core.simulation import simulate
from hhc.errors import InputError
from hhc.models import FlightCondition

# small enough that neither the clipper nor the allocation's limits become active
DIST = HubDisturbance(amplitude=(0.02, 0.01, 0.01), phase_deg=(10.0, 40.0, 70.0))


FIRST_RELEASE = Path(__file__).parent / "reference" / "ch47-model-first-release.toml"


@pytest.fixture(scope="module")
def first_release():
    """The first release's model CH-47 servoflap plant (the blade issue 9 was measured on)."""
    return discretize(
        make_plant(str(FIRST_RELEASE), FlightCondition(0.2), actuators="servoflap"), 64
    )


@pytest.fixture(scope="module")
def plants():
    return {
        act: discretize(make_plant("ch47-model", FlightCondition(0.2), actuators=act), 64)
        for act in ("servoflap", "swashplate")
    }


def observed_decay(ctl: TMatrixController, floor: float = 1e-9, rtol: float = 1e-10) -> float:
    """Per-update decay of the simulated command increments (module docstring)."""
    return observed_radius([h["u"] for h in ctl.history], floor=floor, rtol=rtol)


def test_observed_radius_recovers_known_modes():
    """The estimator on a synthetic sum of modes: a dominant pair 0.7 e^{+-1.2j}, a real
    0.69 and a faster pair 0.3 e^{+-2j}, mixed into 6 channels."""
    rng = np.random.default_rng(0)
    k = np.arange(80)[:, None]
    modes = np.hstack(
        [
            (0.7**k) * np.cos(1.2 * k),
            (0.7**k) * np.sin(1.2 * k),
            0.69**k,
            (0.3**k) * np.cos(2 * k),
            (0.3**k) * np.sin(2 * k),
        ]
    )
    du = modes @ rng.standard_normal((5, 6))
    u = np.vstack([np.zeros(6), np.cumsum(du, axis=0)])
    assert observed_radius(u) == pytest.approx(0.7, abs=1e-6)
    with pytest.raises(InputError, match="commands"):
        observed_radius(np.zeros((3, 6)))


def _controller(kind: str, dp, design: HHCDesign, T_hat):
    pl = dp.plant
    w = design.weights(T_hat)
    if kind == "fixed":
        return design.controller(T_hat)
    if kind == "clipped":
        lim = ClippedHHCAllocator(dp.position_map(), actuator_groups(pl), w, pl.n_blades, 3)
        return design.controller(T_hat, allocator=lim)
    if kind == "allocation":
        lim = PositionLimitedAllocator(dp.position_map(), actuator_groups(pl), w, pl.n_blades, 3)
        return design.controller(T_hat, allocator=lim)
    # identified, estimate frozen: RLS without forgetting and a vanishing covariance
    ident = RLSIdentifier(6, 6, forgetting=1.0, initial_T=T_hat, model="difference", p0=1e-300)
    return design.controller(T_hat, identifier=ident)


def test_steady_map_is_the_sampled_tmatrix(plants):
    """The lifted loop's steady state is the T-matrix of the sampled-data frequency response
    (an independent computation: C (zI - Phi)^-1 Gamma + D at z = exp(j N h))."""
    for dp in plants.values():
        T = dp.tmatrix()
        assert np.allclose(steady_tmatrix(dp), T, rtol=0, atol=1e-12 * np.abs(T).max())
        for timing in [(0, 1, False), (2, 1, False), (1, 3, True)]:
            lp = lift_plant(dp, settle_revs=timing[0], update_every=timing[1], average=timing[2])
            assert np.allclose(lp.steady_tmatrix(), T, rtol=0, atol=1e-11 * np.abs(T).max())


def test_issue_case_0717(first_release):
    """Servoflap, mu = 0.2, update every revolution, settle 0, alpha 1, exact model, on the
    blade the issue measured: the exact radius is the issue's 0.717 and the simulation decays
    at that rate; the quasi-static value is ~1e-15.  With the model 0.9 T rotated +40 deg the
    loop diverges at the issue's 1.13."""
    dp = first_release
    T = dp.tmatrix()
    ctl = TMatrixController(T, alpha=1.0)
    rho = loop_spectral_radius(dp, ctl)
    assert rho == pytest.approx(0.717, abs=5e-4)  # the issue quotes three digits
    assert loop_spectral_radius(
        dp, TMatrixController(model_error(T, 40.0, 0.9), alpha=1.0)
    ) == pytest.approx(1.13, abs=5e-3)
    assert ctl.quasi_static_spectral_radius(T) < 1e-12
    simulate(dp, ctl, revolutions=80, disturbance=DIST)
    assert observed_decay(ctl) == pytest.approx(rho, abs=1e-3)
    # the dominant mode is well separated: even the plain decay of |du| shows it
    size = np.linalg.norm(np.diff([h["u"] for h in ctl.history], axis=0), axis=1)
    assert (size[40] / size[20]) ** (1 / 20) == pytest.approx(rho, abs=1e-3)


CASES = [
    # settle, update_every, average, alpha, model phase [deg], model gain
    (0, 1, False, 1.0, 40.0, 0.9),  # the issue's diverging case (true radius 1.13)
    (0, 1, False, 0.5, -40.0, 0.9),
    (1, 1, False, 0.7, 40.0, 1.1),
    (0, 2, True, 0.6, 30.0, 1.0),
    (1, 3, True, 0.8, -50.0, 1.2),
    (0, 3, False, 0.4, 20.0, 0.8),
]


@pytest.mark.parametrize("act", ["servoflap", "swashplate"])
@pytest.mark.parametrize("case", CASES, ids=lambda c: "s{}-u{}-{}-a{}-p{:g}-g{:g}".format(*c))
def test_observed_decay_equals_exact_radius(plants, act, case):
    s, ue, avg, alpha, phi, g = case
    dp = plants[act]
    design = HHCDesign(alpha=alpha, settle_revs=s, update_every=ue, average=avg)
    ctl = design.controller(model_error(dp.tmatrix(), phi, g))
    rho = loop_spectral_radius(dp, ctl)
    simulate(dp, ctl, revolutions=min(120 * design.period, 400), disturbance=DIST)
    assert observed_decay(ctl) == pytest.approx(rho, abs=1e-3)


@pytest.mark.parametrize("kind", ["clipped", "allocation", "frozen-rls"])
@pytest.mark.parametrize(
    "case", [(0, 1, False, 1.0, 0.0, 1.0), (1, 3, True, 0.8, -50.0, 1.2)], ids=["issue", "avg"]
)
def test_every_hhc_variant_follows_the_map(plants, kind, case):
    """Clipped HHC below its limits, allocation without active limits and an identified HHC
    with a frozen estimate decay at the fixed-gain loop's exact radius."""
    s, ue, avg, alpha, phi, g = case
    dp = plants["servoflap"]
    design = HHCDesign(alpha=alpha, settle_revs=s, update_every=ue, average=avg)
    T_hat = model_error(dp.tmatrix(), phi, g)
    ctl = _controller(kind, dp, design, T_hat)
    rho = loop_spectral_radius(dp, ctl)
    assert rho == pytest.approx(design_update_map(dp, design, T_hat).radius, rel=1e-12)
    simulate(dp, ctl, revolutions=min(120 * design.period, 400), disturbance=DIST)
    # the allocator's solutions carry Clarabel's tolerance: stop the fit above it
    floor, rtol = (1e-6, 1e-7) if kind == "allocation" else (1e-9, 1e-10)
    assert observed_decay(ctl, floor, rtol) == pytest.approx(rho, abs=1e-3)


def test_quasi_static_recovered_when_the_rotor_settles(plants):
    """With a long settle the exact radius tends to the quasi-static one, which is Johnson's
    |1 - alpha e^{-j phi}| for Wu = 0 and a square T; the gap shrinks with the settle time
    like the rotor's own decay rho(Phi_rev)^(settle + 1)."""
    dp = plants["servoflap"]
    T = dp.tmatrix()
    alpha, phi = 0.5, 30.0
    analytic = abs(1 - alpha * np.exp(-1j * math.radians(phi)))
    decay = float(np.max(np.abs(np.linalg.eigvals(dp.Phi_rev))))
    gaps = []
    for settle in (0, 1, 2, 4, 8):
        ctl = TMatrixController(rotate_phase(T, phi), alpha=alpha, settle_revs=settle)
        assert ctl.quasi_static_spectral_radius(T) == pytest.approx(analytic, rel=1e-9)
        gaps.append(abs(loop_spectral_radius(dp, ctl) - analytic))
    assert gaps[-1] < 1e-6
    assert all(b < a for a, b in zip(gaps, gaps[1:], strict=False))
    assert gaps[3] < 10 * decay**5


def test_map_structure_and_revolutions(plants):
    """Block sizes, the per-revolution radius and the asymptotic revolution count."""
    dp = plants["servoflap"]
    design = HHCDesign(alpha=0.7, settle_revs=1)
    um = design_update_map(dp, design, dp.tmatrix())
    n = dp.Phi_rev.shape[0]
    assert um.matrix.shape == (n + 6, n + 6)
    assert um.period == 2
    assert um.per_revolution_radius == pytest.approx(um.radius**0.5)
    assert um.revolutions_to(10.0) == pytest.approx(2 * math.log(10) / -math.log(um.radius))
    # exact model, Wu = 0, square T: the converged loop cancels any hub disturbance
    assert np.abs(um.steady_residual()).max() < 1e-9


def test_fast_map_matches_exact(plants):
    """The reduced lifted plant of the radius map agrees with the full map."""
    for dp in plants.values():
        design = HHCDesign(alpha=0.6)
        kw = {"phase_deg": np.linspace(-80, 80, 9), "gain": np.linspace(0.6, 1.4, 5)}
        fast = radius_map(dp, design, **kw)
        exact = radius_map(dp, design, exact=True, **kw)
        assert fast.reduced_order < dp.Phi_rev.shape[0]
        # within the reduction's own bound on the radius error, and far below what a
        # convergence verdict needs (measured 2e-5 against a bound of 6e-4)
        err = np.abs(fast.radius - exact.radius).max()
        assert err <= fast.error_bound and err < 1e-4


def test_margins_quasi_static_limit(plants):
    """Long settle, Wu = 0: phase margin arccos(alpha/2), gain range (alpha/2, inf)."""
    dp = plants["swashplate"]
    alpha = 0.6
    m = convergence_margins(dp, HHCDesign(alpha=alpha, settle_revs=8), dp.tmatrix())
    assert m.phase_deg == pytest.approx(2 * [math.degrees(math.acos(alpha / 2))], abs=1e-4)
    assert m.gain[0] == pytest.approx(alpha / 2, rel=1e-5)
    assert m.gain[1] == math.inf


def test_margins_bracket_the_boundary(plants):
    """Just inside each margin the exact loop converges, just outside it diverges."""
    dp = plants["servoflap"]
    T = dp.tmatrix()
    design = HHCDesign(alpha=1.0)
    m = convergence_margins(dp, design, T)
    for sign, margin in zip((-1, 1), m.phase_deg, strict=True):
        inside = design_update_map(dp, design, model_error(T, sign * (margin - 0.01))).radius
        outside = design_update_map(dp, design, model_error(T, sign * (margin + 0.01))).radius
        assert inside < 1.0 < outside
    lo = m.gain[0]
    assert design_update_map(dp, design, model_error(T, 0, lo * 1.001)).radius < 1.0
    assert design_update_map(dp, design, model_error(T, 0, lo * 0.999)).radius > 1.0


def test_worst_case_box_quasi_static(plants):
    """Quasi-static limit: the worst case of |1 - alpha e^{-j phi}/g| over the box."""
    dp = plants["servoflap"]
    alpha = 0.7
    unc = ModelUncertainty(40.0, (0.9, 1.1))
    wc = worst_case_radius(dp, HHCDesign(alpha=alpha, settle_revs=8), unc, dp.tmatrix())
    phi = np.radians(np.linspace(-40, 40, 161))[:, None]
    g = np.linspace(0.9, 1.1, 81)[None, :]
    analytic = float(np.max(np.abs(1 - alpha * np.exp(-1j * phi) / g)))
    assert wc.radius == pytest.approx(analytic, abs=1e-6)
    assert abs(wc.phase_deg) == pytest.approx(40.0)


def test_norm_bounded_bounds_bracket_samples(plants):
    """Every sampled real additive error lies between nothing and the upper bound; the
    optimized lower bound is attained by its model and beats random sampling."""
    dp = plants["servoflap"]
    T = dp.tmatrix()
    design = HHCDesign(alpha=0.5)
    delta = 0.1
    wc = worst_case_radius(dp, design, ModelUncertainty(0.0, (1.0, 1.0), delta), T, bound=True)
    assert np.linalg.norm(wc.dT, 2) == pytest.approx(delta * np.linalg.norm(T, 2), rel=1e-9)
    attained = design_update_map(dp, design, T + wc.dT).radius
    assert attained == pytest.approx(wc.radius, rel=1e-12)
    rng = np.random.default_rng(1)
    samples = []
    for _ in range(40):
        E = rng.standard_normal(T.shape)
        E *= delta * np.linalg.norm(T, 2) / np.linalg.norm(E, 2) * rng.uniform(0.5, 1.0)
        samples.append(design_update_map(dp, design, T + E).radius)
    assert max(samples) <= wc.radius + 1e-12
    assert wc.radius <= wc.upper_bound


def test_errors(plants):
    dp = plants["servoflap"]
    with pytest.raises(InputError, match="Phi_rev"):
        lift_plant(object())
    with pytest.raises(InputError, match="settle_revs"):
        lift_plant(dp, settle_revs=-1)
    with pytest.raises(InputError, match="update_every"):
        HHCDesign(update_every=0)
    with pytest.raises(InputError, match="alpha"):
        HHCDesign(alpha=1.5)
    with pytest.raises(InputError, match="average"):
        HHCDesign(average="yes")
    with pytest.raises(InputError, match="T_hat"):
        design_update_map(dp, HHCDesign(), np.eye(4))
    with pytest.raises(InputError, match="gain"):
        ModelUncertainty(40.0, (1.1, 0.9))
    with pytest.raises(InputError, match="phase_deg"):
        ModelUncertainty(200.0)
    with pytest.raises(InputError, match="delta"):
        ModelUncertainty(delta=-0.1)
    with pytest.raises(InputError, match="wide T"):
        model_gains(HHCDesign(), np.ones((1, 6, 12)))
    with pytest.raises(InputError, match="gain"):
        radius_map(dp, HHCDesign(), gain=[0.0, 1.0])
    with pytest.raises(InputError, match="TMatrixController"):
        loop_update_map(dp, object())


def test_radius_map_plot_handle(plants, tmp_path):
    from hhc.plotting.loop import radius_map_plot

    dp = plants["servoflap"]
    rmap = radius_map(
        dp, HHCDesign(alpha=1.0), phase_deg=np.linspace(-90, 90, 13), gain=[0.6, 1.0, 1.4]
    )
    unc = ModelUncertainty(40.0, (0.9, 1.1))
    h = radius_map_plot(rmap, uncertainty=unc, title="servoflap")
    assert h.mesh.get_array().size == 13 * 3
    assert list(h.boundary.levels) == [1.0]  # the map spans converging and diverging loops
    assert h.uncertainty_box.get_width() == pytest.approx(80.0)
    assert h.axes[0].get_xlabel() == "model phase error [deg]"
    assert h.axes[0].get_legend() is None  # the legend sits outside the data
    labels = [t.get_text() for t in h.legend.get_texts()]
    assert "exact model" in labels and any("declared set" in t for t in labels)
    assert "stability boundary (radius 1)" in labels
    h.figure.savefig(tmp_path / "map.png")
    h2 = radius_map_plot(rmap, per_revolution=True)
    assert h2.uncertainty_box is None
    with pytest.raises(TypeError, match="RadiusMap"):
        radius_map_plot(object())


def test_any_plant_with_lifted_maps(plants):
    """Only Phi_rev, L_u, Z_x, Z_u and plant.g_reference are used (a periodic rotor lifted
    over a revolution will expose the same)."""
    from types import SimpleNamespace

    dp = plants["swashplate"]
    lifted_only = SimpleNamespace(
        Phi_rev=dp.Phi_rev,
        L_u=dp.L_u,
        Z_x=dp.Z_x,
        Z_u=dp.Z_u,
        plant=SimpleNamespace(g_reference=dp.plant.g_reference),
    )
    design = HHCDesign(alpha=0.5, settle_revs=1)
    T_hat = model_error(dp.tmatrix(), 30.0, 0.9)
    assert design_update_map(lifted_only, design, T_hat).radius == pytest.approx(
        design_update_map(dp, design, T_hat).radius, rel=1e-14
    )
    assert np.allclose(steady_tmatrix(lifted_only), dp.tmatrix(), atol=1e-12)


def test_observed_radius_standard_error_is_calibrated():
    """issue 18, item 6: the fit's standard error against the scatter of the estimate over
    100 noise draws on a known record (a dominant pair 0.9 e^{+-1.2j}, a fast pair
    0.3 e^{+-2j}, white noise 1e-6 on the increments): the first-order error is within a
    factor 0.5-4 of the empirical standard deviation and 2 standard errors cover >= 90 % of
    the draws (95 % nominal)."""
    k = np.arange(60)[:, None]
    modes = np.hstack(
        [(0.9**k) * np.cos(1.2 * k), (0.9**k) * np.sin(1.2 * k),
         (0.3**k) * np.cos(2 * k), (0.3**k) * np.sin(2 * k)]
    )  # fmt: skip
    mix = np.random.default_rng(0).standard_normal((4, 6))
    est, se = [], []
    for seed in range(100):
        du = modes @ mix + 1e-6 * np.random.default_rng(seed + 1).standard_normal((60, 6))
        r = observed_radius(np.vstack([np.zeros(6), np.cumsum(du, axis=0)]), floor=1e-4,
                            rtol=1e-3)  # fmt: skip
        assert r.separated and r.next_radius == pytest.approx(0.3, abs=0.05)
        est.append(float(r))
        se.append(r.std_error)
    est, se = np.array(est), np.array(se)
    assert 0.5 <= np.median(se) / est.std() <= 4.0
    assert np.mean(np.abs(est - 0.9) <= 2 * se) >= 0.9


def _default_loop(model: str, design: HHCDesign):
    """The default scenario's plant (model CH-47, mu 0.2, servoflap) simulated as ``model``,
    the fixed-gain HHC of ``design`` on the exact design model, 60 revolutions."""
    from hhc.studies.comparison import DEFAULT_DISTURBANCE
    from hhc.studies.scenario import default_study, design_of, plant_of

    sc = default_study().with_values({"plant.model": model})
    _, dp = plant_of(sc)
    T = design_of(sc)[1].tmatrix()
    ctl = design.for_model(T).controller(T)
    simulate(dp, ctl, revolutions=60, disturbance=DEFAULT_DISTURBANCE)
    ev = np.sort(np.abs(loop_update_map(dp, ctl).eigenvalues))[::-1]
    return observed_radius([h["u"] for h in ctl.history]), ev


def test_observed_radius_agrees_where_the_dominant_mode_is_separated():
    """alpha 1 on the periodic rotor the default scenario runs: the exact radius 0.76415,
    the next mode 0.533; the record separates them and the observed decay agrees to 1e-6."""
    obs, ev = _default_loop("periodic", HHCDesign(alpha=1.0))
    assert obs.separated
    assert float(obs) == pytest.approx(ev[0], abs=1e-6)
    assert obs.next_radius == pytest.approx(ev[2], abs=1e-4)  # ev[1]: the conjugate


@pytest.mark.parametrize("model", ["lti", "periodic"])
def test_observed_radius_flags_close_leading_modes(model):
    """The robust default alpha 0.5 with the exact model: leading moduli 0.4807 / 0.4700 on
    the LTI model, 0.4879 / 0.4473 on the periodic rotor; the record reaches round-off within
    ~25 updates, before they separate, so the fit is flagged (``separated`` False) and
    agrees to 1e-3 only (off by more than its standard error)."""
    from hhc.analysis.loop_design import ROBUST_DEFAULTS

    obs, ev = _default_loop(model, ROBUST_DEFAULTS)
    assert not obs.separated
    assert (obs.next_radius / float(obs)) ** obs.increments > 1e-3
    assert abs(float(obs) - ev[0]) < 1e-3
    assert abs(float(obs) - ev[0]) > obs.std_error


def test_loop_map_takes_the_controllers_gains(plants):
    """The loop map of a controller uses the gains its updates use, which are the bits of
    :func:`optimal_gain` of its model and weights."""
    from hhc.controllers.tmatrix import optimal_gain

    dp = plants["servoflap"]
    T = rotate_phase(0.9 * dp.tmatrix(), 30.0)
    ctl = HHCDesign(alpha=0.8, wu=1e-3, relative=False).controller(T)
    um = loop_update_map(dp, ctl)
    K, Ku = optimal_gain(T, ctl.weights)
    assert np.array_equal(um.K, K) and np.array_equal(um.Ku, Ku)
    um.K[:] = 0.0  # a copy: the controller's own gains are untouched
    assert np.array_equal(ctl.gain[0], K)
    direct = np.linalg.eigvals(update_matrix(*_blocks(lift_plant(dp)), K, Ku, 0.8))
    assert loop_spectral_radius(dp, ctl) == float(np.abs(direct).max())


def _blocks(lp):
    return lp.A, lp.B, lp.Cx, lp.Cu
