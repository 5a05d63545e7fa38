"""The allocation's exact answers: the compiled path and cvxpy's solve of the same statement
equal to 1e-8 on random data in both constraint forms, each answer verified optimal by an
independent KKT check (``tests/reference/allocation_kkt.py``, written from the blade-frame
physics), and the shortcut that re-uses a verified binding structure."""

from __future__ import annotations

import numpy as np
import pytest

from hhc.controllers.allocation import FlapLimitedAllocator
from hhc.controllers.limiters import ActuatorGroup
from tests.reference.allocation_kkt import kkt_residuals

#: interior-point tolerances at which the cone form's raw iterates differ by ~1e-5 in du
#: (an apex located to ~sqrt(tol)), the solver's 'optimal' on both paths
MODERATE = {"tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9, "max_iter": 400}
TIGHT = {"tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11, "tol_feas": 1e-11, "max_iter": 400}


def _groups(rates=(0.4, 1.0), ripple=0.0):
    trims = ((0.0, 0.1, 0.0), (0.3, -0.2, 0.2))
    return [
        ActuatorGroup.for_actuator(name, k, lim, rate_limit_deg=rate, trim_deg=trim, ripple=ripple)
        for k, (name, lim, rate, trim) in enumerate(
            zip(("root_pitch", "servoflap1"), (0.5, 2.0), rates, trims, strict=True)
        )
    ]


def _alloc(kind, groups, solver_options=MODERATE, **kw):
    return FlapLimitedAllocator(
        (6, 12), groups, (1.0, 0.3, 0.3), 3, 3, constraint=kind, solver_options=solver_options, **kw
    )


def _assert_optimal(alloc, du, z, u, T):
    r = kkt_residuals(alloc, du, z, u, T)
    assert r["primal"] <= 1e-10, r
    assert r["stationarity"] <= 1e-10, r
    assert r["dual"] <= 1e-10, r


@pytest.mark.parametrize("kind", ["sampled", "cone"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compiled_equals_cvxpy_to_1e8_and_is_kkt_optimal(kind, seed):
    """Random T, z, u with rate limits and trims: the compiled path's increment and cvxpy's
    (``solve_parametric``: cvxpy canonicalises the statement and calls Clarabel) agree to 1e-8
    (absolute, on O(1) degrees), and every answer that is exact (the polish or the shortcut
    verified it) satisfies the KKT conditions to 1e-10 by the independent check.

    Cone form: without the polish the two interior-point iterates differ by up to ~1e-5 (an
    apex located to ~sqrt(tol); asserted, so the agreement is the polish's).  Sampled form: a
    degenerate vertex (more near-binding samples than unknowns, adjacent samples of one peak)
    may defeat the polish's structure guesses; the iterate is then kept, so this form is
    solved at tolerances of 1e-11, where the iterates agree to 1e-8 by themselves."""
    rng = np.random.default_rng(100 + seed)
    T = rng.normal(size=(6, 12))
    options = MODERATE if kind == "cone" else TIGHT
    alloc = _alloc(kind, _groups(), solver_options=options)
    raw = _alloc(kind, _groups(), solver_options=options, polish=False)
    n_binding, n_exact, raw_gap = 0, 0, 0.0
    for _ in range(5):
        z, u = 4.0 * rng.normal(size=6), 0.05 * rng.normal(size=12)
        before = alloc.solve_counts["active_set"] + alloc.solve_counts["polished"]
        d_c, s_c = alloc.solve_compiled(z, u, T)
        exact = alloc.solve_counts["active_set"] + alloc.solve_counts["polished"] > before
        d_p, s_p = alloc.solve_parametric(z, u, T)
        assert s_c == s_p == "optimal"
        np.testing.assert_allclose(d_c, d_p, rtol=0.0, atol=1e-8)
        if exact:
            _assert_optimal(alloc, d_c, z, u, T)
            n_exact += 1
        raw_gap = max(raw_gap, float(np.abs(raw.solve_parametric(z, u, T)[0] - d_c).max()))
        n_binding += bool(np.abs(d_c - alloc.unconstrained_optimum(z, u, T)).max() > 1e-3)
    assert n_binding >= 3  # the limits bind: not a comparison of unconstrained optima
    assert n_exact >= (5 if kind == "cone" else 3)
    if kind == "cone":
        assert raw_gap > 1e-7


def test_kkt_check_rejects_a_perturbed_optimum():
    """The reference check is not vacuous: the optimum scaled towards zero (feasible: the
    limits are convex and hold at u) fails stationarity or dual feasibility, the total
    command scaled outward fails a limit."""
    rng = np.random.default_rng(101)
    T = rng.normal(size=(6, 12))
    alloc = _alloc("cone", _groups())
    z, u = 4.0 * rng.normal(size=6), 0.05 * rng.normal(size=12)
    du, _ = alloc.solve(z, u, T)
    _assert_optimal(alloc, du, z, u, T)
    r = kkt_residuals(alloc, 0.999 * du, z, u, T)
    assert r["stationarity"] > 1e-6 or r["dual"] > 1e-6
    r = kkt_residuals(alloc, 1.001 * (u + du) - u, z, u, T)
    assert r["primal"] > 1e-6


def test_shortcut_reuses_the_binding_structure():
    """A slowly varying closed loop whose limits bind (the sweeps' servoflap with its hold
    ripple, whose sampled rows hold amplitude cones): after the first interior-point solve
    most updates are answered by the exact KKT solve of the last binding structure (Newton
    steps on the amplitudes), each equal to cvxpy's polished answer to 1e-8 and KKT-optimal
    by the independent check.  (The cone form's warm start: the tests below.)"""
    kind, ripple = "sampled", 0.003
    rng = np.random.default_rng(11)
    T = rng.normal(size=(6, 12))
    groups = _groups(rates=(None, None), ripple=ripple)
    alloc = _alloc(kind, groups)
    rot = np.kron(np.eye(3), [[np.cos(0.02), -np.sin(0.02)], [np.sin(0.02), np.cos(0.02)]])
    zd, u = 3.0 * rng.normal(size=6), np.zeros(12)
    binding = 0
    for k in range(30):
        zd = rot @ zd
        z = zd + T @ u
        before = alloc.solve_counts["active_set"]
        du, status = alloc.solve(z, u, T)
        assert status == "optimal"
        free = np.abs(du - alloc.unconstrained_optimum(z, u, T)).max() > 1e-6
        if alloc.solve_counts["active_set"] > before and free:
            binding += 1
        if k % 5 == 0:  # spot checks (cvxpy's solve costs ~10 ms)
            np.testing.assert_allclose(du, alloc.solve_parametric(z, u, T)[0], atol=1e-8)
            _assert_optimal(alloc, du, z, u, T)
        u = u + du
    assert binding >= 20
    # measured: 21 of 30 updates by the shortcut (the rest: new binding samples as the
    # disturbance turns, and the first update)
    assert alloc.solve_counts["active_set"] >= 2 * alloc.solve_counts["clarabel"]


def test_degenerate_vertex_is_polished():
    """More samples bind than there are unknowns (9 of 48 samples x 6 inputs at this seed: a
    peak held equal at several azimuths), so the binding rows' gradients are dependent: the
    point is solved on an independent subset and the multipliers over all of them by
    nonnegative least squares.  The answer is the cvxpy path's to 1e-8 and KKT-optimal by the
    independent check."""
    rng = np.random.default_rng(3)
    T = rng.normal(size=(6, 6))
    groups = [ActuatorGroup.for_actuator("servoflap", 0, 1.0)]
    alloc = FlapLimitedAllocator((6, 6), groups, (1.0, 1e-4, 0.0), 3, 3)
    z, u = 3.0 * rng.normal(size=6), np.zeros(6)
    du, status = alloc.solve(z, u, T)
    assert status == "optimal"
    assert alloc.solve_counts == {"active_set": 0, "clarabel": 1, "polished": 1}
    a = _sampled_rows_of(alloc)
    binding = np.abs(a @ du) >= 1.0 / alloc.sampling_factor - 1e-12
    assert binding.sum() > 6  # degenerate: more binding samples than unknowns
    _assert_optimal(alloc, du, z, u, T)
    np.testing.assert_allclose(du, alloc.solve_parametric(z, u, T)[0], rtol=0.0, atol=1e-8)
    # the next update with the same data: the shortcut takes the degenerate structure
    du2, _ = alloc.solve(z, u, T)
    assert alloc.solve_counts["active_set"] == 1
    np.testing.assert_allclose(du2, du, rtol=0.0, atol=1e-12)


def _sampled_rows_of(alloc):
    """Blade deflection rows at the allocator's samples (every blade), from the public
    blade-frame matrix: delta = a v (no trim)."""
    from hhc.core.bladeframe import blade_deflection_matrix

    psi = 2.0 * np.pi * np.arange(alloc.n_azimuth) / alloc.n_azimuth
    rows = [
        np.asarray(blade_deflection_matrix(alloc.n_blades, alloc.n_harmonic, psi, blade=q))
        for q in range(alloc.n_blades)
    ]
    return np.vstack(rows)


def _rotating_loop(kind, n_updates, seed, groups, step_rad=0.05, noise=0.1):
    """(T, [z_dist]): a slowly rotating disturbance large enough that the limits bind."""
    rng = np.random.default_rng(seed)
    T = rng.normal(size=(6, 12))
    rot = np.kron(
        np.eye(3), [[np.cos(step_rad), -np.sin(step_rad)], [np.sin(step_rad), np.cos(step_rad)]]
    )
    zs = [4.0 * rng.normal(size=6)]
    for _ in range(n_updates - 1):
        zs.append(rot @ zs[-1] + noise * rng.normal(size=6))
    return T, zs


@pytest.mark.parametrize("rates", [(None, None), (0.4, 1.0)], ids=["position", "rate"])
def test_cone_warm_start_equals_the_cold_path(rates):
    """Cone form, closed loop: the warm start (the last verified binding structure, Newton
    from du = 0, before any interior-point solve) answers most updates, on data in the affine
    form of the repeated T from the second update on, and each answer equals the cold path's
    (a new allocator: the map's data, Clarabel, then the polish from its duals) to 1e-12 and
    is KKT-optimal by the independent check when it is exact (one update of the rate case
    is a structure no polish guess verifies, in the cold path too: the interior point's answer
    is kept by both); every fourth exact update also cvxpy's to 1e-8 when cvxpy's answer is
    exact too (its polish verified)."""
    groups = _groups(rates=rates)
    T, zs = _rotating_loop("cone", 24, 21, groups)
    warm = _alloc("cone", groups)
    u = np.zeros(12)
    n_exact = n_cvxpy = 0
    for k, zd in enumerate(zs):
        z = zd + T @ u
        before = warm.solve_counts["active_set"] + warm.solve_counts["polished"]
        du, status = warm.solve(z, u, T)
        exact = warm.solve_counts["active_set"] + warm.solve_counts["polished"] > before
        cold = _alloc("cone", groups)
        du_cold, status_cold = cold.solve(z, u, T)
        assert status == status_cold == "optimal"
        assert cold.solve_counts["active_set"] == 0  # the cold path: Clarabel and the polish
        np.testing.assert_allclose(du, du_cold, rtol=0.0, atol=1e-12)
        if exact:
            _assert_optimal(warm, du, z, u, T)
            n_exact += 1
            polished = warm.solve_counts["polished"]
            du_cvxpy = warm.solve_parametric(z, u, T)[0] if k % 4 == 0 else None
            if du_cvxpy is not None and warm.solve_counts["polished"] > polished:
                np.testing.assert_allclose(du, du_cvxpy, rtol=0.0, atol=1e-8)
                n_cvxpy += 1
        u = u + du
    # measured: 22 (position) and 21 (rate) of 24 updates by the warm start
    assert warm.solve_counts["active_set"] >= 18
    assert n_exact >= 23
    # measured: 6 of 6 compared (position); with the rate limits the parametric path's polish,
    # which has no duals to read the structure from, verifies none of them (its interior
    # point's answer is kept), so there the exactness is the independent check's
    assert n_cvxpy >= (4 if rates[0] is None else 0)


def test_cone_wrong_warm_structure_falls_back():
    """A jump of the disturbance after a binding update: the last structure no longer holds,
    the warm start's point does not verify, and the update falls back to Clarabel and the
    polish.  Where that answer is exact (polished; a new allocator's answer polished too) it
    is the cold path's to 1e-12 and KKT-optimal by the independent check."""
    groups = _groups()
    rng = np.random.default_rng(31)
    T = rng.normal(size=(6, 12))
    alloc = _alloc("cone", groups)
    u = 0.05 * rng.normal(size=12)
    n_compared = 0
    for _ in range(6):
        z1 = 4.0 * rng.normal(size=6)
        du1, _ = alloc.solve(z1, u, T)
        assert np.abs(du1 - alloc.unconstrained_optimum(z1, u, T)).max() > 1e-3  # binding
        z2 = 4.0 * rng.normal(size=6)  # unrelated: another binding structure
        counts = dict(alloc.solve_counts)
        du2, status = alloc.solve(z2, u + du1, T)
        assert status == "optimal"
        assert alloc.solve_counts["clarabel"] == counts["clarabel"] + 1  # fell back
        assert alloc.solve_counts["active_set"] == counts["active_set"]
        cold = _alloc("cone", groups)
        du_cold, _ = cold.solve(z2, u + du1, T)
        if alloc.solve_counts["polished"] > counts["polished"] and cold.solve_counts["polished"]:
            np.testing.assert_allclose(du2, du_cold, rtol=0.0, atol=1e-12)
            _assert_optimal(alloc, du2, z2, u + du1, T)
            n_compared += 1
    assert n_compared >= 4


@pytest.mark.parametrize("kind", ["cone", "sampled"])
def test_an_inaccurate_solve_is_returned_only_when_the_polish_verifies_it(kind, monkeypatch):
    """Clarabel's 'AlmostSolved' ('optimal_inaccurate') is held (du = 0) unless the exact polish
    verifies a point from its iterate: then that point, KKT-optimal by the independent check
    and the answer of an accurate solve to 1e-12, is returned as 'optimal' (the declared
    minimum Clarabel, 0.9.0, stops short on one update of the closed loop above).  Every
    Clarabel status is read as 'AlmostSolved' here, so the rule is exercised on any version;
    an iterate the polish cannot verify (the rate-limited cone case: polished 0 times in an
    accurate solve too) and an allocator without the polish are held."""
    import hhc.controllers.allocation as allocation

    groups = _groups(rates=(None, None))
    T, zs = _rotating_loop(kind, 1, 5, groups)
    z, u = zs[0], np.zeros(12)
    ref = _alloc(kind, groups)
    du_ref, status_ref = ref.solve(z, u, T)
    assert status_ref == "optimal" and ref.solve_counts["polished"] == 1
    cone_rates = _groups()
    T_r, zs_r = _rotating_loop("cone", 1, 5, cone_rates)
    unverified = _alloc("cone", cone_rates)
    assert unverified.solve(zs_r[0], u, T_r)[1] == "optimal"
    assert unverified.solve_counts["polished"] == 0
    inaccurate = "optimal_inaccurate"
    monkeypatch.setattr(
        allocation, "_CLARABEL_STATUS", {"Solved": inaccurate, "AlmostSolved": inaccurate}
    )
    alloc = _alloc(kind, groups)
    du, status = alloc.solve(z, u, T)
    assert alloc.solve_counts["clarabel"] == 1 and alloc.solve_counts["polished"] == 1
    assert status == "optimal"
    np.testing.assert_allclose(du, du_ref, rtol=0.0, atol=1e-12)
    _assert_optimal(alloc, du, z, u, T)
    du0, status0 = _alloc(kind, groups, polish=False).solve(z, u, T)
    assert status0 == inaccurate and not np.any(du0)
    du1, status1 = _alloc("cone", cone_rates).solve(zs_r[0], u, T_r)
    assert status1 == inaccurate and not np.any(du1)
