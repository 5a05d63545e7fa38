"""T-matrix uncertainty sets: the worst case found and the guaranteed bound (issue 18, item 1).

References
----------
* Hand solution on a 2 x 2 example (one complex element ``t``, a static plant: ``Z_u = T``,
  no state dynamics, so the lifted loop is quasi-static).  With ``Wu = 0`` the controller of
  the model ``c t`` steps ``du = -(c t)^-1 z`` and the command error obeys
  ``e+ = (1 - alpha / c) e``: the radius is ``|1 - alpha / c|``, and
  ``|1 - (alpha / g) e^{-j phi}|^2 = 1 - 2 (alpha / g) cos phi + (alpha / g)^2``.

  - **worst case** over ``|phi| <= phi_m``, ``g in [g1, g2]``: for fixed ``g`` the radius
    grows with ``|phi|``, and for fixed ``phi`` it is convex in ``x = alpha / g``, so the
    maximum is at a corner: ``max_{g in {g1, g2}} sqrt(1 - 2 (alpha/g) cos phi_m +
    (alpha/g)^2)``.  At ``alpha = 0.5``, ``phi_m = 40 deg``, ``[0.9, 1.1]``: 0.7143 (g = 1.1).
  - **guaranteed bound** of the certificate: it covers the disc ``|c - c0| <= r`` with
    ``c0 = (g1 + g2) / (2 cos phi_m)`` (equidistant from the corners ``g_i e^{j phi_m}``;
    smallest ``r / c0`` here) and, the loop being scalar, is exact on that disc.  The Moebius
    map ``1 / c`` sends the disc to the disc of centre ``c0 / (c0^2 - r^2)`` and radius
    ``r / (c0^2 - r^2)``, so the bound is ``|1 - alpha c0 / (c0^2 - r^2)| + alpha r /
    (c0^2 - r^2)`` = 0.7675 here (7.5 % above the worst case: the disc's gains reach 0.46).
  - **guaranteed phase tolerance** at gain [0.9, 1.1]: the ``phi_m`` at which that bound
    reaches 1 (solved here by root finding).
* Brute force on the built-in plants: random per-element models (``sampled_radii``) never
  exceed the guaranteed bound, and the worst case found reaches the largest of them.
"""

from __future__ import annotations

import math
import types

import numpy as np
import pytest
from scipy.optimize import brentq

from hhc.analysis.loop import steady_tmatrix
from hhc.analysis.robustness import model_error
from hhc.analysis.uncertainty import (
    NormBoundedUncertainty,
    PerElementUncertainty,
    UniformUncertainty,
    analyze_uncertainty,
    enclosing_disc,
    guaranteed_phase_tolerance,
    guaranteed_radius,
    sampled_radii,
    worst_case,
)
from hhc.controllers.tmatrix import HHCDesign
from hhc.core.discrete import discretize
from hhc.core.plant import make_plant
from hhc.errors import InputError
from hhc.models import FlightCondition

ALPHA = 0.5


def _static_plant(T):
    """A plant with lifted maps and no dynamics: ``z = T u`` every revolution."""
    return types.SimpleNamespace(
        Phi_rev=np.zeros((1, 1)),
        L_u=np.zeros((1, T.shape[1])),
        Z_x=np.zeros((T.shape[0], 1)),
        Z_u=T,
        plant=types.SimpleNamespace(g_reference=np.ones(T.shape[0] // 2)),
    )


@pytest.fixture(scope="module")
def scalar_case():
    t = 0.8 * np.exp(0.3j)
    T = np.array([[t.real, t.imag], [-t.imag, t.real]])
    return _static_plant(T), T


def _hand_worst(phi_deg, gains, alpha=ALPHA):
    c = math.cos(math.radians(phi_deg))
    return max(math.sqrt(1 - 2 * (alpha / g) * c + (alpha / g) ** 2) for g in gains)


def _hand_disc(phi_deg, gains, alpha=ALPHA):
    g1, g2 = gains
    ph = math.radians(phi_deg)
    c0 = (g1 + g2) / (2 * math.cos(ph))
    r = abs(g2 * complex(math.cos(ph), math.sin(ph)) - c0)
    den = c0**2 - r**2
    return c0, r, abs(1 - alpha * c0 / den) + alpha * r / den


def test_hand_example_worst_case_and_bound(scalar_case):
    plant, T = scalar_case
    design = HHCDesign(alpha=ALPHA)
    for uset in (PerElementUncertainty(40.0, (0.9, 1.1)), UniformUncertainty(40.0, (0.9, 1.1))):
        wc = worst_case(plant, design, uset, n_samples=50)
        assert wc.radius == pytest.approx(_hand_worst(40.0, (0.9, 1.1)), abs=1e-9)
        assert wc.radius == pytest.approx(0.7143, abs=1e-4)
        c0, r, disc = _hand_disc(40.0, (0.9, 1.1))
        assert enclosing_disc(40.0, (0.9, 1.1)) == pytest.approx((c0, r), rel=1e-9)
        gb = guaranteed_radius(plant, design, uset, lower=wc.radius, rtol=1e-3)
        # bisection: the bound is above the disc's exact value and within the bracket
        assert disc * (1 - 1e-9) <= gb.radius <= disc * (1 + 2e-3)
        assert disc == pytest.approx(0.7675, abs=1e-4)
        assert gb.radius >= wc.radius


def test_hand_example_phase_tolerance(scalar_case):
    plant, _ = scalar_case
    design = HHCDesign(alpha=ALPHA)
    hand = brentq(lambda ph: _hand_disc(ph, (0.9, 1.1))[2] - 1.0, 1.0, 85.0)
    tol = guaranteed_phase_tolerance(
        plant, design, PerElementUncertainty(0.0, (0.9, 1.1)), tol_deg=0.1
    )
    assert hand - 0.15 <= tol <= hand + 1e-9


def test_norm_bounded_hand_example(scalar_case):
    """``T = T_hat (I + Delta)`` on the scalar loop: ``du = -(I + Delta) T^-1 z`` gives the
    command error map ``I - alpha (I + Delta)``, radius ``<= 1 - alpha + alpha delta`` with
    equality at ``Delta = delta I`` (the certificate's full real block is exact here)."""
    plant, T = scalar_case
    design = HHCDesign(alpha=ALPHA)
    nb = NormBoundedUncertainty(0.3)
    exact = 1 - ALPHA + ALPHA * 0.3
    wc = worst_case(plant, design, nb, n_samples=50)
    assert wc.radius <= exact + 1e-9
    assert wc.radius >= 0.98 * exact
    gb = guaranteed_radius(plant, design, nb, lower=wc.radius, rtol=1e-3)
    assert exact * (1 - 1e-9) <= gb.radius <= exact * (1 + 2e-3)


# ----------------------------------------------------------------------------------------------
# the sets
# ----------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def T3():
    rng = np.random.default_rng(3)
    G = rng.standard_normal((3, 3)) + 1j * rng.standard_normal((3, 3))
    T = np.empty((6, 6))
    T[0::2, 0::2], T[0::2, 1::2] = G.real, G.imag
    T[1::2, 0::2], T[1::2, 1::2] = -G.imag, G.real
    return T


def _elements(T):
    """Complex elements of a real T-matrix in the block layout of hhc.conventions."""
    return T[..., 0::2, 0::2] + 1j * T[..., 0::2, 1::2]


def test_models_match_model_error_and_definitions(T3):
    uu = UniformUncertainty(30.0, (0.9, 1.1))
    assert np.allclose(uu.models(T3, [[30.0, 0.95]])[0], model_error(T3, 30.0, 0.95))
    pe = PerElementUncertainty(20.0, (0.9, 1.1))
    x = np.concatenate([np.full(9, -12.0), np.full(9, 1.05)])
    assert np.allclose(pe.models(T3, x[None])[0], model_error(T3, -12.0, 1.05))
    models = pe.sample(T3, 50, seed=4)
    ratio = _elements(models) / _elements(T3)
    assert np.all(np.abs(np.angle(ratio, deg=True)) <= 20.0 + 1e-9)
    assert np.all((np.abs(ratio) >= 0.9 - 1e-12) & (np.abs(ratio) <= 1.1 + 1e-12))
    assert np.ptp(np.angle(ratio[0])) > 0  # elements differ within one model
    assert np.array_equal(models, pe.sample(T3, 50, seed=4))
    nb = NormBoundedUncertainty(0.25)
    X = nb.sample_params(T3, 5, np.random.default_rng(0))
    for T_hat, D in zip(nb.models(T3, X), X.reshape(5, 6, 6), strict=True):
        assert np.linalg.norm(D, 2) <= 0.25 + 1e-12
        assert np.allclose(T_hat @ (np.eye(6) + D), T3)
    assert uu.vertices(T3).shape == (4, 6, 6)


def test_per_block_bounds(T3):
    ph = np.array([[0.0, 10.0, 20.0], [5.0, 5.0, 5.0], [30.0, 0.0, 0.0]])
    gains = np.broadcast_to([0.8, 1.0], (3, 3, 2)).copy()
    pe = PerElementUncertainty(ph, gains)
    ratio = _elements(pe.sample(T3, 100, seed=1)) / _elements(T3)
    assert np.all(np.abs(np.angle(ratio, deg=True)) <= ph + 1e-9)
    assert np.allclose(np.angle(ratio[:, 0, 0]), 0.0)
    assert np.all(np.abs(ratio) <= 1.0 + 1e-12)


def test_set_validation(T3):
    with pytest.raises(InputError, match="phase_deg"):
        PerElementUncertainty(-1.0)
    with pytest.raises(InputError, match="gain"):
        PerElementUncertainty(10.0, (1.1, 0.9))
    with pytest.raises(InputError, match="delta"):
        NormBoundedUncertainty(1.2)
    with pytest.raises(InputError, match="phase_deg"):
        UniformUncertainty(200.0)
    with pytest.raises(InputError, match="one value per element"):
        PerElementUncertainty(np.zeros((2, 2))).sample(T3, 3)
    with pytest.raises(InputError, match="vertices"):
        PerElementUncertainty(10.0).vertices(T3)
    with pytest.raises(InputError, match="no finite set of vertices"):
        NormBoundedUncertainty(0.1).vertices(T3)
    with pytest.raises(InputError, match="T must be"):
        PerElementUncertainty().sample(np.zeros((3, 4)), 2)
    assert PerElementUncertainty(10.0).vertices(T3[:2, :4]).shape == (16, 2, 4)


def test_analysis_argument_errors(scalar_case):
    plant, T = scalar_case
    with pytest.raises(InputError, match="design"):
        worst_case(plant, "hhc", PerElementUncertainty())
    with pytest.raises(InputError, match="uncertainty"):
        guaranteed_radius(plant, HHCDesign(), (20.0, 0.9))
    with pytest.raises(InputError, match="models"):
        sampled_radii(plant, HHCDesign(), np.zeros((2, 3, 3)))
    with pytest.raises(InputError, match="rtol"):
        guaranteed_radius(plant, HHCDesign(), PerElementUncertainty(), rtol=0.5)
    with pytest.raises(InputError, match="uncertainty"):
        guaranteed_phase_tolerance(plant, HHCDesign(), NormBoundedUncertainty())


# ----------------------------------------------------------------------------------------------
# every built-in plant
# ----------------------------------------------------------------------------------------------
CASES = [
    (rotor, mu, act)
    for rotor in ("ch47-model", "h34")
    for mu in (0.0, 0.3)
    for act in ("swashplate", "servoflap", "both")
]


@pytest.mark.parametrize(
    ("rotor", "mu", "act"), CASES, ids=[f"{r}-mu{m:g}-{a}" for r, m, a in CASES]
)
def test_bound_above_samples_and_worst_case_reaches_them(rotor, mu, act):
    """Random per-element models (+-20 deg x 0.9-1.1, the issue's default set) on the LTI
    plant: none exceeds the guaranteed bound, and the worst case found (other seed) reaches
    >= 95 % of the largest of them."""
    dp = discretize(make_plant(rotor, FlightCondition(mu), actuators=act), 64)
    T = steady_tmatrix(dp)
    design = HHCDesign().for_model(T)
    uset = PerElementUncertainty(20.0, (0.9, 1.1))
    sampled = sampled_radii(dp, design, uset.sample(T, 60, seed=11))
    wc = worst_case(dp, design, uset, n_samples=60, n_starts=2, iterations=10, seed=0)
    assert wc.radius >= 0.95 * sampled.max()
    assert wc.radius == pytest.approx(sampled_radii(dp, design, wc.model[None])[0], rel=1e-12)
    gb = guaranteed_radius(dp, design, uset, lower=wc.radius, rtol=2e-2)
    assert gb.radius >= sampled.max()
    assert gb.radius >= wc.radius


def test_report_fields():
    dp = discretize(make_plant("ch47-model", FlightCondition(0.0), actuators="servoflap"), 64)
    T = steady_tmatrix(dp)
    rep = analyze_uncertainty(
        dp, HHCDesign().for_model(T), PerElementUncertainty(10.0, (0.95, 1.05)), n_samples=40
    )
    d = rep.as_dict()
    assert d["worst_radius_found"] <= d["guaranteed_radius"]
    assert d["guaranteed_radius"] < 1.0  # a small error is proven to converge
    assert 10.0 <= d["guaranteed_phase_tolerance_deg"] < 89.0
    assert d["uncertainty"] == {"kind": "per-element", "phase_deg": 10.0, "gain": [0.95, 1.05]}


SQUARE = [
    c for c in CASES if c[2] != "both" and c != ("h34", 0.3, "servoflap")
]  # h34 mu 0.3 servoflap diverges for +-10 deg already (cond T = 15)


@pytest.mark.parametrize(
    ("rotor", "mu", "act"), SQUARE, ids=[f"{r}-mu{m:g}-{a}" for r, m, a in SQUARE]
)
def test_bounds_close_and_convergence_guaranteed_for_small_errors(rotor, mu, act):
    """+-10 deg x 0.95-1.05 per element on a square model: the certificate proves
    convergence, and it lies within 15 % of the worst case found (measured 2-11 %: the disc
    reaches gains outside the interval and conj(delta) is relaxed to an independent scalar;
    the bisection adds up to 1 %)."""
    dp = discretize(make_plant(rotor, FlightCondition(mu), actuators=act), 64)
    T = steady_tmatrix(dp)
    design = HHCDesign().for_model(T)
    uset = PerElementUncertainty(10.0, (0.95, 1.05))
    wc = worst_case(dp, design, uset, n_samples=60, n_starts=2, iterations=10)
    gb = guaranteed_radius(dp, design, uset, lower=wc.radius)
    assert wc.radius <= gb.radius < 1.0
    assert gb.radius <= 1.15 * wc.radius


def test_norm_bounded_on_a_rotor():
    """``T = T_hat (I + Delta)``, ``||Delta|| <= 0.2``: samples below the bound, bounds within
    5 % (one full block: only the D-scale relaxation remains)."""
    dp = discretize(make_plant("h34", FlightCondition(0.3), actuators="swashplate"), 64)
    T = steady_tmatrix(dp)
    design = HHCDesign().for_model(T)
    nb = NormBoundedUncertainty(0.2)
    sampled = sampled_radii(dp, design, nb.sample(T, 100, seed=2))
    wc = worst_case(dp, design, nb, n_samples=60, n_starts=2, iterations=10)
    gb = guaranteed_radius(dp, design, nb, lower=wc.radius)
    assert wc.radius >= 0.95 * sampled.max()
    assert sampled.max() <= gb.radius
    assert gb.radius <= 1.05 * wc.radius


def _closed(sys, Dl):
    nq = sys.C.shape[0]
    return sys.A + sys.B @ Dl @ np.linalg.solve(np.eye(nq) - sys.D @ Dl, sys.C)


@pytest.mark.parametrize("act", ["swashplate", "both"])
@pytest.mark.parametrize("wu", [None, 1e-2])
def test_linear_fractional_loop_reproduces_the_exact_map(act, wu):
    """The derivation of the module docstring: closing the loop LFT with the error of a model
    of the set (per-element, uniform, norm-bounded; square and wide T, relative Tikhonov
    weights and their kappa) gives that model's exact map, radius to 1e-12."""
    from hhc.analysis import uncertainty as U

    dp = discretize(make_plant("h34", FlightCondition(0.3), actuators=act), 64)
    T = steady_tmatrix(dp)
    design = (HHCDesign() if wu is None else HHCDesign(alpha=ALPHA, wu=wu)).for_model(T)
    lp = U._lift(dp, design)
    Wz = U._square(design.wz, T.shape[0])
    rng = np.random.default_rng(5)
    p, m = T.shape[0] // 2, T.shape[1] // 2
    for uset in (PerElementUncertainty(15.0, (0.9, 1.1)), UniformUncertainty(15.0, (0.9, 1.1))):
        lft = uset._lft(T, Wz)
        sys = U._loop_lft(lp, design, lft)
        c0, r = enclosing_disc(15.0, (0.9, 1.1))
        Dl = np.zeros((sys.B.shape[1], sys.C.shape[0]))
        c = np.empty((p, m), complex)
        blocks = [b for b in sys.blocks if b.kind == "complex"]
        for b, g in zip(blocks, lft.groups, strict=True):
            d = rng.uniform(0, 1) * np.exp(2j * np.pi * rng.uniform())
            Dd = np.array([[d.real, d.imag], [-d.imag, d.real]])
            Dl[np.ix_(b.w, b.q)] = np.kron(np.eye(len(b.q) // 2), Dd)
            for k in g:
                c.flat[k if isinstance(uset, PerElementUncertainty) else slice(None)] = c0 + r * d
        T_hat = U._element_blocks(T, c)
        for b in sys.blocks:
            if b.kind == "real":
                lo, hi = lft.kappa_range
                kappa = np.trace(T_hat.T @ Wz @ T_hat) / T.shape[1]
                Dl[np.ix_(b.w, b.q)] = (
                    (kappa - 0.5 * (lo + hi)) / (0.5 * (hi - lo)) * np.eye(len(b.q))
                )
        rho = np.max(np.abs(np.linalg.eigvals(_closed(sys, Dl))))
        assert rho == pytest.approx(sampled_radii(dp, design, T_hat[None])[0], abs=1e-12)
    nb = NormBoundedUncertainty(0.2)
    lft = nb._lft(T, Wz)
    sys = U._loop_lft(lp, design, lft)
    Delta = nb.random_vertex_params(T, 1, rng).reshape(2 * m, 2 * m)
    Dl = np.zeros((sys.B.shape[1], sys.C.shape[0]))
    full = [b for b in sys.blocks if b.kind == "full"]
    for b, D in zip(full, (Delta, Delta.T), strict=False):
        Dl[np.ix_(b.w, b.q)] = D / 0.2
    T_hat = nb.models(T, Delta.reshape(1, -1))[0]
    for b in sys.blocks:
        if b.kind == "real":
            lo, hi = lft.kappa_range
            kappa = np.trace(T_hat.T @ Wz @ T_hat) / T.shape[1]
            Dl[np.ix_(b.w, b.q)] = (kappa - 0.5 * (lo + hi)) / (0.5 * (hi - lo)) * np.eye(len(b.q))
    rho = np.max(np.abs(np.linalg.eigvals(_closed(sys, Dl))))
    assert rho == pytest.approx(sampled_radii(dp, design, T_hat[None])[0], abs=1e-12)


@pytest.mark.parametrize(
    ("rotor", "mu", "act"),
    [("ch47-model", 0.0, "servoflap"), ("h34", 0.3, "swashplate"), ("h34", 0.0, "both")],
    ids=["ch47-hover-servoflap", "h34-mu0.3-swashplate", "h34-hover-both"],
)
def test_arc_bound_covers_every_point_of_the_arc(rotor, mu, act):
    """The certificate's bound over an arc (first and second order, with the D-scales of the
    arc's midpoint) is never below the scaled gain at 41 points of the arc, for arcs of every
    width from the initial 1/12 of the half circle down, on circles near the bound."""
    from hhc.analysis import uncertainty as U

    dp = discretize(make_plant(rotor, FlightCondition(mu), actuators=act), 64)
    T = steady_tmatrix(dp)
    design = HHCDesign().for_model(T)
    cert, _, _ = U._certificate(dp, design, PerElementUncertainty(20.0, (0.9, 1.1)), None)
    rng = np.random.default_rng(0)
    for rho in (0.7, 0.8, 1.0):
        for width in (math.pi / 12, math.pi / 48, math.pi / 192):
            lo = rng.uniform(0.0, math.pi - width, 6)
            hi = lo + width
            mid = 0.5 * (lo + hi)
            z = rho * np.exp(1j * mid)
            N = cert._core(z)
            sc = cert._balance(N, cert._unit(mid.size))
            fr = cert._frame(sc)
            bound = cert._bounds(z, 0.5 * (hi - lo), rho, fr, N, cert._gain(N, fr))
            for k in range(mid.size):
                th = np.linspace(lo[k], hi[k], 41)
                gains = cert.gain(
                    rho * np.exp(1j * th), [np.repeat(a[k : k + 1], 41, 0) for a in sc]
                )
                assert gains.max() <= bound[k] * (1 + 1e-9)


def test_bound_above_random_vertices_on_every_plant():
    """Random vertices of the per-element set (every element at a corner of its phase x gain
    box: the extreme models) on every built-in plant never exceed the guaranteed bound (its
    search started at 0.9 x their largest radius, so it could end below them)."""
    for rotor, mu, act in CASES:
        dp = discretize(make_plant(rotor, FlightCondition(mu), actuators=act), 64)
        T = steady_tmatrix(dp)
        design = HHCDesign().for_model(T)
        uset = PerElementUncertainty(15.0, (0.9, 1.1))
        X = uset.random_vertex_params(T, 40, np.random.default_rng(21))
        r = sampled_radii(dp, design, uset.models(T, X))
        gb = guaranteed_radius(dp, design, uset, lower=0.9 * float(r.max()))
        assert gb.radius >= r.max(), (rotor, mu, act)
