"""Branch-and-bound subdivision of the guaranteed bound (issue 18, :mod:`hhc.analysis.subdivision`).

References
----------
The hand example of ``tests/test_uncertainty.py``: one complex element ``t``, a static plant
(``z = T u``), ``Wu = 0``: the controller of the model ``c t`` gives the command error map
``e+ = (1 - alpha / c) e``, radius ``|1 - alpha / c|``.  A box ``phi in [a, b]``,
``g in [g1, g2]`` lies in the disc of centre ``C = c0 e^{j theta}`` (``theta = (a + b) / 2``,
``c0, r`` the enclosing disc of the symmetric set of half-width ``(b - a) / 2``) and radius
``r``; ``1 / c`` maps it to the disc of centre ``conj(C) / (|C|^2 - r^2)`` and radius
``r / (|C|^2 - r^2)``, so on that disc (where the scalar certificate is exact)

    max |1 - alpha / c| = |1 - alpha conj(C) / (|C|^2 - r^2)| + alpha r / (|C|^2 - r^2).

Brute force: over the whole box the radius is largest at a corner (fixed ``g``: it grows with
``|phi|``; fixed ``phi``: convex in ``alpha / g``), ``max_g sqrt(1 - 2 (alpha / g) cos phi_m
+ (alpha / g)^2)``; it stays below 1 while ``cos phi > alpha / (2 g)`` for every gain.
"""

from __future__ import annotations

import math
import types

import numpy as np
import pytest
from scipy.optimize import brentq

from hhc.analysis.subdivision import Box, branch_and_bound, structured_shares
from hhc.analysis.uncertainty import (
    PerElementUncertainty,
    UniformUncertainty,
    enclosing_disc,
    guaranteed_phase_tolerance,
    guaranteed_radius,
    sampled_radii,
    worst_case,
)
from hhc.controllers.tmatrix import HHCDesign
from hhc.errors import InputError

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


def _real(G):
    """The real (2p, 2m) layout of a complex (p, m) matrix (hhc.conventions)."""
    T = np.empty((2 * G.shape[0], 2 * G.shape[1]))
    T[0::2, 0::2], T[0::2, 1::2] = G.real, G.imag
    T[1::2, 0::2], T[1::2, 1::2] = -G.imag, G.real
    return T


@pytest.fixture(scope="module")
def scalar_case():
    T = _real(np.array([[0.8 * np.exp(0.3j)]]))
    return _static_plant(T), T


def _hand_box(a_deg, b_deg, g1, g2, alpha=ALPHA):
    """The certificate's exact value on the disc enclosing the box (module docstring)."""
    c0, r = enclosing_disc(0.5 * (b_deg - a_deg), (g1, g2))
    C = c0 * np.exp(1j * math.radians(0.5 * (a_deg + b_deg)))
    den = abs(C) ** 2 - r**2
    return abs(1 - alpha * np.conj(C) / den) + alpha * r / den


def _hand_worst(phi_deg, gains, alpha=ALPHA):
    c = math.cos(math.radians(phi_deg))
    return max(math.sqrt(1 - 2 * (alpha / g) * c + (alpha / g) ** 2) for g in gains)


def _box_models(T, box, n, seed):
    """``n`` random models with every element's phase and gain inside ``box``."""
    rng = np.random.default_rng(seed)
    ph = rng.uniform(box.phase_lo, box.phase_hi, (n, *box.shape))
    g = rng.uniform(box.gain_lo, box.gain_hi, (n, *box.shape))
    uset = PerElementUncertainty(180.0 - 1e-9)  # only its parametrisation is used
    return uset.models(T, np.hstack([ph.reshape(n, -1), g.reshape(n, -1)]))


def _rotated(T, box):
    """The nominal model with every element rotated by the centre of its phase range."""
    G = T[0::2, 0::2] + 1j * T[0::2, 1::2]
    return _real(G * np.exp(1j * np.radians(box.rotation_deg)))


def test_sub_box_certificate_is_the_rotated_symmetric_set(scalar_case):
    """A box with the asymmetric phase range [10, 40] deg is the symmetric set of half-width
    15 deg around the element rotated by 25 deg: its certificate (the lifted true plant
    unchanged) equals the hand value of the rotated disc, and no model of the box exceeds
    it."""
    plant, T = scalar_case
    design = HHCDesign(alpha=ALPHA)
    box = Box(np.array([[10.0]]), np.array([[40.0]]), np.array([[0.9]]), np.array([[1.0]]))
    assert box.rotation_deg[0, 0] == pytest.approx(25.0)
    assert box.half_width_deg[0, 0] == pytest.approx(15.0)
    leaf = PerElementUncertainty(box.half_width_deg, np.stack([box.gain_lo, box.gain_hi], -1))
    gb = guaranteed_radius(
        plant, design, leaf, _rotated(T, box), lower=0.5, rtol=1e-3, subdivide=False
    )
    hand = _hand_box(10.0, 40.0, 0.9, 1.0)
    assert hand * (1 - 1e-9) <= gb.radius <= hand * (1 + 2e-3)
    # the same set as a uniform set around the rotated model: the same certificate
    uni = UniformUncertainty(15.0, (0.9, 1.0))
    gu = guaranteed_radius(
        plant, design, uni, _rotated(T, box), lower=0.5, rtol=1e-3, subdivide=False
    )
    assert gu.radius == pytest.approx(gb.radius, rel=1e-12)
    r = sampled_radii(plant, design, _box_models(T, box, 400, seed=2))
    assert r.max() <= gb.radius
    assert r.max() >= 0.98 * _hand_worst(40.0, (0.9, 1.0))  # the samples reach the corner


def test_subdivided_hand_example_is_tighter_and_still_above_brute_force(scalar_case):
    """+-40 deg x 0.9-1.1: the undivided bound is 0.7675 (the disc's gains reach 0.46), the
    brute-force worst 0.7143; subdividing to a 1 % gap stays above the worst and gets
    closer to it."""
    plant, T = scalar_case
    design = HHCDesign(alpha=ALPHA)
    uset = PerElementUncertainty(40.0, (0.9, 1.1))
    worst = _hand_worst(40.0, (0.9, 1.1))
    one = guaranteed_radius(plant, design, uset, lower=worst, rtol=1e-3, subdivide=False)
    sub = guaranteed_radius(plant, design, uset, lower=worst, rtol=1e-3, gap=0.01, subdivide=True)
    assert one.leaves == 1 and one.outcome == "single"
    assert sub.leaves > 1 and sub.outcome == "tight"
    assert worst <= sub.radius <= 1.01 * worst
    assert sub.radius < one.radius
    assert sub.decided and sub.converges
    models = uset.sample(T, 500, seed=5)
    assert sampled_radii(plant, design, models).max() <= sub.radius


def test_leaf_bounds_hold_in_every_leaf(scalar_case):
    """Each leaf of a subdivision of +-60 deg x 0.8-1.2 (cut into 8 boxes) certified through
    its rotated symmetric set bounds the models drawn inside it, their largest bound bounds
    the whole set, and it is below the undivided bound."""
    plant, T = scalar_case
    design = HHCDesign(alpha=ALPHA)
    leaves = [Box.symmetric([[60.0]], [[0.8]], [[1.2]])]
    for direction in (0, 0, 1):
        leaves = [half for b in leaves for half in b.split(0, direction)]
    bounds = []
    for i, box in enumerate(leaves):
        leaf = PerElementUncertainty(box.half_width_deg, np.stack([box.gain_lo, box.gain_hi], -1))
        gb = guaranteed_radius(
            plant, design, leaf, _rotated(T, box), lower=0.3, rtol=1e-3, subdivide=False
        )
        lo, hi = box.phase_lo[0, 0], box.phase_hi[0, 0]
        assert gb.radius >= _hand_box(lo, hi, box.gain_lo[0, 0], box.gain_hi[0, 0]) * (1 - 1e-9)
        assert sampled_radii(plant, design, _box_models(T, box, 100, seed=i)).max() <= gb.radius
        bounds.append(gb.radius)
    uset = PerElementUncertainty(60.0, (0.8, 1.2))
    whole = sampled_radii(plant, design, uset.sample(T, 400, seed=9)).max()
    one = guaranteed_radius(plant, design, uset, lower=whole, rtol=1e-3, subdivide=False)
    assert whole <= max(bounds) < one.radius


@pytest.fixture(scope="module")
def four_elements():
    """2 outputs x 2 inputs (4 complex elements), a static plant."""
    rng = np.random.default_rng(7)
    G = np.eye(2) + 0.35 * (rng.standard_normal((2, 2)) + 1j * rng.standard_normal((2, 2)))
    T = _real(G)
    return _static_plant(T), T


def test_subdivision_decides_where_one_disc_is_singular(four_elements):
    """+-40 deg x 0.8-1.2 per element on a 2 x 2 static plant: the enclosing discs hold a
    singular model, so one certificate gives no bound; the subdivided bound is finite, above
    every sampled model (whole set) and decided."""
    plant, T = four_elements
    design = HHCDesign(alpha=ALPHA)
    uset = PerElementUncertainty(40.0, (0.8, 1.2))
    wc = worst_case(plant, design, uset, n_samples=100, n_starts=1, iterations=5)
    one = guaranteed_radius(plant, design, uset, lower=wc.radius, subdivide=False)
    sub = guaranteed_radius(
        plant, design, uset, lower=wc.radius, lower_params=wc.params, max_leaves=400, subdivide=True
    )
    sampled = sampled_radii(plant, design, uset.sample(T, 400, seed=3))
    assert not math.isfinite(one.radius)
    assert math.isfinite(sub.radius) and sub.leaves > 1
    assert sub.radius >= max(sampled.max(), wc.radius)
    assert sub.lower >= wc.radius
    assert sub.decided


def test_phase_tolerance_subdivided_between_disc_and_brute_force(scalar_case):
    """Gain 0.9-1.1: the undivided tolerance is where the disc bound reaches 1; every model
    converges while cos phi > alpha / (2 * 0.9) (brute force, 73.9 deg).  Subdividing raises
    the proven tolerance and never passes the brute-force limit."""
    plant, _ = scalar_case
    design = HHCDesign(alpha=ALPHA)
    uset = PerElementUncertainty(0.0, (0.9, 1.1))
    disc = brentq(
        lambda ph: _hand_box(-ph, ph, 0.9, 1.1) - 1.0, 1.0, 85.0
    )  # the undivided tolerance
    limit = math.degrees(math.acos(ALPHA / (2 * 0.9)))
    one = guaranteed_phase_tolerance(plant, design, uset, tol_deg=0.1)
    sub = guaranteed_phase_tolerance(
        plant, design, uset, tol_deg=0.1, max_leaves=16, subdivide=True
    )
    assert disc - 0.15 <= one <= disc + 1e-9
    assert one + 1.0 < sub < limit


def test_box_split_and_contains():
    box = Box.symmetric(np.full((1, 2), 20.0), np.full((1, 2), 0.9), np.full((1, 2), 1.1))
    a, b = box.split(1, 0)
    assert a.phase_hi[0, 1] == 0.0 and b.phase_lo[0, 1] == 0.0
    assert a.phase_hi[0, 0] == 20.0 and a.depth == 1
    c, d = box.split(0, 1)
    assert c.gain_hi[0, 0] == pytest.approx(1.0) and d.gain_lo[0, 0] == pytest.approx(1.0)
    pt = (np.array([[5.0, -10.0]]), np.array([[1.0, 0.95]]))
    assert box.contains(*pt) and a.contains(*pt) and not b.contains(*pt)
    with pytest.raises(InputError, match="phase_lo <= phase_hi"):
        Box(np.ones((1, 1)), np.zeros((1, 1)), np.ones((1, 1)), np.ones((1, 1)))
    with pytest.raises(InputError, match="one shape"):
        Box(np.ones((1, 1)), np.ones((1, 2)), np.ones((1, 1)), np.ones((1, 1)))


def test_structured_shares_of_a_diagonal():
    """A diagonal matrix with one scale per entry: the gain is its largest entry and its
    whole singular vector lies on that scale."""
    g, shares = structured_shares(np.diag([0.5, 2.0, 1.0]), [0, 1, 2], [0, 1, 2])
    assert g == pytest.approx(2.0)
    assert shares == pytest.approx([0.0, 1.0, 0.0], abs=1e-12)
    # an off-diagonal pair: D-scales bring [[0, 4], [1, 0]] to sqrt(4 * 1) = 2
    g2, _ = structured_shares(np.array([[0.0, 4.0], [1.0, 0.0]]), [0, 1], [0, 1], steps=30)
    assert g2 == pytest.approx(2.0, rel=1e-6)


def test_budget_outcome_and_argument_errors(scalar_case):
    plant, _ = scalar_case
    design = HHCDesign(alpha=ALPHA)
    uset = PerElementUncertainty(40.0, (0.9, 1.1))
    gb = guaranteed_radius(
        plant, design, uset, lower=0.7143, gap=1e-4, max_leaves=3, subdivide=True
    )
    assert gb.outcome == "budget" and gb.leaves <= 3
    # the gap is not reached within 3 boxes, but each is certified below 1: decided
    assert gb.decided and 0.7143 < gb.radius < 1.0
    assert gb.as_dict()["leaves"] == gb.leaves and gb.as_dict()["outcome"] == "budget"
    with pytest.raises(InputError, match="max_leaves"):
        guaranteed_radius(plant, design, uset, max_leaves=0, subdivide=True)
    with pytest.raises(InputError, match="gap"):
        guaranteed_radius(plant, design, uset, gap=-1.0)
    with pytest.raises(InputError, match="max_leaves"):
        branch_and_bound(Box.symmetric([[1.0]], [[1.0]], [[1.0]]), None, max_leaves=0)
