"""Where no fixed HHC gain can hold: :mod:`hhc.analysis.fixed_gain` and the notes' wording.

The proof: a rotor ``T'`` with ``T = c o T'`` (per-element factors ``c`` in the set) that is
singular, ``T' v = 0``, gives every integral-action loop ``u+ = u - alpha K z`` an eigenvalue
of exactly 1 (the lifted state ``((I - A)^-1 B v, v)`` is a fixed point).  The hand example is
a 2 x 2 complex T (4 x 4 real): ``det(T / c) = 0`` iff
``c12 c21 / (c11 c22) = t12 t21 / (t11 t22)``, whose argument ranges over +-4 phi and whose
modulus over ``[(g1 / g2)^2, (g2 / g1)^2]``.
"""

from __future__ import annotations

import cmath
import sys
from pathlib import Path

import numpy as np
import pytest

from hhc.analysis.fixed_gain import (
    FamilySearch,
    FixedGainLimit,
    family_search,
    singular_member,
)
from hhc.analysis.loop import lift_plant, steady_tmatrix
from hhc.analysis.robustness import model_gains
from hhc.analysis.uncertainty import (
    PerElementUncertainty,
    analyze_uncertainty,
    fastest_guaranteed_design,
    sampled_radii,
    worst_case,
)
from hhc.controllers.tmatrix import HHCDesign
from hhc.errors import InputError

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))


def _real(Tc: np.ndarray) -> np.ndarray:
    """The real layout of a complex matrix: element ``a + jb`` -> block ``[[a, b], [-b, a]]``."""
    p, m = Tc.shape
    T = np.empty((2 * p, 2 * m))
    T[0::2, 0::2] = T[1::2, 1::2] = Tc.real
    T[0::2, 1::2] = Tc.imag
    T[1::2, 0::2] = -Tc.imag
    return T


def _check_member(T: np.ndarray, uset: PerElementUncertainty, member) -> None:
    """In the set, exactly relating T and T', singular to round-off."""
    params = member.params[None]
    # inside the box: the projection (a clip, with its unit conversions) returns the point to
    # round-off (bitwise with numpy 2.4, 1 ulp apart at the declared minimum versions)
    np.testing.assert_allclose(uset.project(member.tmatrix, params), params, rtol=1e-13, atol=0)
    assert member.margin > 0
    assert np.allclose(uset.models(member.tmatrix, params)[0], T, rtol=0, atol=1e-14)
    s = np.linalg.svd(member.tmatrix, compute_uv=False)
    assert s[-1] / s[0] < 1e-11


HAND_PHASE = _real(np.array([[1.0, 1.0], [1.0, cmath.exp(1j * np.radians(60.0))]]))


@pytest.mark.parametrize(
    "T, phase, gain, exists",
    [
        (HAND_PHASE, 20.0, (1.0, 1.0), True),  # 60 deg <= 4 x 20
        (HAND_PHASE, 12.0, (1.0, 1.0), False),  # 60 deg > 4 x 12: no singular member
        (_real(np.array([[1.0, 1.0], [1.0, 1.2]])), 0.0, (0.9, 1.1), True),  # 1/1.2 >= 0.669
        (_real(np.array([[1.0, 1.0], [1.0, 2.0]])), 0.0, (0.9, 1.1), False),  # 0.5 < 0.669
    ],
    ids=["phase-20", "phase-12", "gain-1.2", "gain-2"],
)
def test_hand_example(T, phase, gain, exists):
    """The 2 x 2 example solved by hand: a singular member is found exactly where one exists,
    and none is claimed where none exists."""
    uset = PerElementUncertainty(phase, gain)
    member = singular_member(T, *uset.bounds(T))
    assert (member is not None) is exists
    if member is None:
        return
    _check_member(T, uset, member)
    # the hand condition on the factors
    c = member.factors
    ratio = c[0, 1] * c[1, 0] / (c[0, 0] * c[1, 1])
    t = T[0::2, 0::2] + 1j * T[0::2, 1::2]
    assert ratio == pytest.approx(t[0, 1] * t[1, 0] / (t[0, 0] * t[1, 1]), rel=1e-12)
    # every integral-action gain has an eigenvalue 1 on T' (quasi-static update)
    rng = np.random.default_rng(0)
    for K in [model_gains(HHCDesign(), T[None])[0][0], rng.standard_normal((4, 4))]:
        ev = np.linalg.eigvals(np.eye(4) - 0.5 * K @ member.tmatrix)
        assert np.min(np.abs(ev - 1.0)) < 1e-10


@pytest.fixture(scope="module")
def h34_servoflap():
    from bench_uncertainty import _plant

    return _plant("h34", 0.3, "servoflap")


def test_builtin_singular_member_and_lifted_eigenvalue_one(h34_servoflap):
    """H-34 mu 0.3 servoflap (cond T 15): the set +-20 deg x 0.9-1.1 holds a singular rotor;
    on the exact lifted loop of a plant with that steady T-matrix (the measurement's direct
    term shifted by T' - T), every integral-action gain has an eigenvalue 1."""
    dp = h34_servoflap
    T = steady_tmatrix(dp)
    uset = PerElementUncertainty(20.0, (0.9, 1.1))
    member = singular_member(T, *uset.bounds(T))
    assert member is not None and member.method == "affine"  # LTI: complex blocks
    _check_member(T, uset, member)
    lp = lift_plant(dp, settle_revs=1, update_every=1, average=False)
    n = lp.A.shape[0]
    Cu = lp.Cu + (member.tmatrix - T)
    steady = lp.Cx @ np.linalg.solve(np.eye(n) - lp.A, lp.B) + Cu
    assert np.allclose(steady, member.tmatrix, rtol=0, atol=1e-12 * np.abs(T).max())
    K = model_gains(HHCDesign(), T[None])[0][0]
    for gain in (K, 3.0 * K @ np.diag(np.linspace(0.5, 1.5, 6))):
        M = np.block([[lp.A, lp.B], [-0.3 * gain @ lp.Cx, np.eye(6) - 0.3 * gain @ Cu]])
        assert np.min(np.abs(np.linalg.eigvals(M) - 1.0)) < 1e-8


def test_notes_wording_proof_and_weighted_design(h34_servoflap):
    """The proof's note on a singular set, naming the remedy; a design with a control weight
    is said not to be covered."""
    uset = PerElementUncertainty(20.0, (0.9, 1.1))
    rep = analyze_uncertainty(h34_servoflap, HHCDesign(), uset, phase_tolerance=False, n_samples=20)
    assert rep.fixed_gain is not None and rep.fixed_gain.proven
    assert rep.notes[0].startswith("no fixed gain with integral action (wu = 0")
    assert "hhc-rls" in rep.notes[-1] and "hhc-kalman" in rep.notes[-1]
    assert rep.as_dict()["fixed_gain"]["no_integral_gain_proven"] is True
    # a singular model too: the unweighted gain is unbounded near it; the worst case found is
    # a model of the set (inside its box) whose exact radius is the one reported
    T = steady_tmatrix(h34_servoflap)
    assert rep.fixed_gain.singular_model and "also holds a singular model" in rep.notes[1]
    x = rep.worst.params[None]
    assert np.allclose(uset.project(T, x), x, rtol=0, atol=1e-12)
    r = sampled_radii(h34_servoflap, HHCDesign(), uset.models(T, x))[0]
    assert r == pytest.approx(rep.worst.radius, rel=1e-9) and r > 100.0
    # every integral-action design of the family is shown to diverge (the proof's consequence)
    rows = rep.fixed_gain.family.rows
    assert all(row["worst_radius"] >= 1.0 for row in rows if row["wu"] == 0.0)
    rep = analyze_uncertainty(
        h34_servoflap, HHCDesign(wu=0.1), uset, phase_tolerance=False, n_samples=50
    )
    assert "the proof does not cover it" in rep.notes[0]


def test_no_claim_without_singular_member(h34_servoflap):
    """A small set (+-5 deg x 0.98-1.02) has no singular member: no claim about every fixed
    gain."""
    T = steady_tmatrix(h34_servoflap)
    small = PerElementUncertainty(5.0, (0.98, 1.02))
    assert singular_member(T, *small.bounds(T)) is None
    rep = analyze_uncertainty(
        h34_servoflap, HHCDesign(), small, phase_tolerance=False, n_samples=50
    )
    assert not rep.fixed_gain.proven and rep.worst.radius < 1.0
    assert not any("no fixed gain" in n or "no design of the family" in n for n in rep.notes)


def _rows(*rows):
    return FamilySearch(
        tuple(
            {"alpha": a, "wu": 0.0, "settle_revs": 0, "worst_radius": w, "nominal_radius": n,
             "guaranteed_radius": g}
            for a, w, n, g in rows
        )
    )  # fmt: skip


def test_family_wording():
    """The family claims, as strong as the search showed."""
    diverge = FixedGainLimit(family=_rows((0.1, 1.2, 0.9, None), (0.5, 3.0, 0.5, None)))
    (text,) = diverge.notes()
    assert text.startswith("no design of the family tried (alpha 0.1, 0.5 x relative wu 0 x settle")
    assert "the least diverging, alpha 0.1" in text and "1.2" in text
    held = FixedGainLimit(family=_rows((0.3, 0.8, 0.72, 0.89), (0.5, 1.3, 0.57, None)))
    assert "holds a design guaranteed to converge over the set" in held.notes()[0]
    assert "alpha 0.3, wu 0, settle 0 rev (guaranteed radius 0.89" in held.notes()[0]
    found = FixedGainLimit(family=_rows((0.3, 0.8, 0.72, None), (0.5, 1.3, 0.57, None)))
    assert "not certified" in found.notes()[0]
    weighted = {"alpha": 0.3, "wu": 0.3, "settle_revs": 0, "worst_radius": 0.8,
                "nominal_radius": 0.7, "guaranteed_radius": 0.85, "wu_abs": 5.46e-4}  # fmt: skip
    text = FixedGainLimit(family=FamilySearch((weighted,))).notes()[0]
    assert "relative wu 0.3 ([controller] wu = 0.000546) (a control weight" in text
    assert not diverge.proven and diverge.family.all_diverge and not held.family.all_diverge


def test_family_search_rows_and_errors():
    """family_search records each design's figures; bad input is refused by name."""
    res = family_search(
        [HHCDesign(alpha=0.2), HHCDesign(alpha=0.4, wu=0.1)],
        lambda d: {"worst_radius": 2 * d.alpha, "nominal_radius": 1 - d.alpha},
    )
    assert [r["worst_radius"] for r in res.rows] == [0.4, 0.8]
    assert res.rows[1]["wu"] == 0.1 and res.rows[0]["guaranteed_radius"] is None
    with pytest.raises(InputError, match="designs"):
        family_search([], lambda d: {})
    with pytest.raises(InputError, match="square"):
        singular_member(np.ones((2, 4)), 20.0, 0.9, 1.1)
    with pytest.raises(InputError, match="gain_lo"):
        singular_member(np.eye(4), 20.0, 1.1, 0.9)


def test_fastest_guaranteed_design_on_a_set_the_default_does_not_hold():
    """Model CH-47 hover, swashplate, +-20 deg x 0.9-1.1: the default alpha 0.5 has a model
    with radius 1.31 (found by search), so the fastest proven design is slower than it; its
    guaranteed radius lies above every sampled model's radius and below 1."""
    from bench_uncertainty import _plant

    dp = _plant("ch47-model", 0.0, "swashplate")
    T = steady_tmatrix(dp)
    uset = PerElementUncertainty(20.0, (0.9, 1.1))
    res = fastest_guaranteed_design(dp, uset)
    assert res.design is not None and res.design.alpha < 0.5
    assert res.guaranteed_radius < 1.0 and res.radius_per_rev > 0.57  # slower than the default
    d = res.design.for_model(T)
    rng = np.random.default_rng(2)
    corners = uset.models(T, uset.random_vertex_params(T, 100, rng))
    r = sampled_radii(dp, d, np.vstack([uset.sample(T, 100, seed=2), corners]))
    assert r.max() <= res.guaranteed_radius
    assert worst_case(dp, HHCDesign().for_model(T), uset, n_samples=60).radius >= 1.0


def test_real_blocks_are_bisected_to_a_singular_member():
    """A T whose 2 x 2 blocks are not complex numbers (the periodic rotor's): the real
    determinant changes sign inside the set and is bisected (intermediate value theorem); the
    member is verified the same way."""
    T = HAND_PHASE.copy()
    T[0, 1] += 0.05  # element (0, 0) is no longer [[a, b], [-b, a]]
    T[3, 2] -= 0.03
    uset = PerElementUncertainty(20.0, (0.9, 1.1))
    member = singular_member(T, *uset.bounds(T))
    assert member is not None and member.method == "bisection"
    _check_member(T, uset, member)
