"""Tests of hhc.controllers.allocation (flap-limited convex HHC allocation)."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import minimize, nnls

from hhc.controllers.allocation import FlapLimitedAllocator
from hhc.controllers.limiters import ActuatorGroup
from hhc.core.bladeframe import blade_deflection_matrix, peak_blade_deflection
from hhc.core.harmonics import sampling_error_factor
from hhc.errors import InputError

TOL = 1e-7  # solver feasibility tolerance (deg) for limits of O(1) deg
WEIGHTS = (1.0, 1e-3, 1e-2)


def _groups(n_inputs, limits=(0.5, 2.0), rates=(None, None), trims=None):
    names = ("root_pitch", "servoflap1")
    trims = trims or ((0.0, 0.0, 0.0),) * 2
    return [
        ActuatorGroup.for_actuator(
            names[k], k, limits[k], rate_limit_deg=rates[k], trim_deg=trims[k]
        )
        for k in range(n_inputs // 6)
    ]


def _alloc(n_inputs=12, n_blades=3, n_harmonic=3, groups=None, weights=WEIGHTS, **kw):
    groups = groups if groups is not None else _groups(n_inputs)
    return FlapLimitedAllocator((6, n_inputs), groups, weights, n_blades, n_harmonic, **kw)


def _peaks(alloc, u):
    return {
        g.name: float(
            peak_blade_deflection(
                u[list(g.indices)], alloc.n_blades, alloc.n_harmonic, trim=g.trim_deg
            )
        )
        for g in alloc.groups
    }


def _assert_within_limits(alloc, u):
    peaks = _peaks(alloc, u)
    for g in alloc.groups:
        assert peaks[g.name] <= g.limit_deg + TOL, (g.name, peaks[g.name], g.limit_deg)
    return peaks


@pytest.fixture(scope="module")
def rng_data():
    rng = np.random.default_rng(20240611)
    return {n: rng.normal(size=(6, n)) for n in (6, 12)}, rng


@pytest.fixture(scope="module")
def alloc12():
    return {kind: _alloc(12, constraint=kind) for kind in ("sampled", "cone")}


# ---------------------------------------------------------------------------------------------
# construction
# ---------------------------------------------------------------------------------------------


def test_problem_is_dpp_and_compiled(alloc12):
    for alloc in alloc12.values():
        assert alloc.problem.is_dpp()
        assert alloc.compiled
    a = alloc12["sampled"]
    assert a.n_azimuth == 48  # 12 (N + 1)
    assert a.sampling_factor == pytest.approx(1.0 / np.cos(np.pi / 12))
    assert a.sampling_factor == pytest.approx(sampling_error_factor(4, 48))


def test_actuator_group_normalisation():
    g = ActuatorGroup("servoflap1", slice(6, 12), 3, rate_limit_deg=1, trim_deg=[1, 0.5, 0])
    assert g.indices == (6, 7, 8, 9, 10, 11)
    assert g.limit_deg == 3.0 and g.rate_limit_deg == 1.0 and g.trim_deg == (1.0, 0.5, 0.0)
    assert g.trim_peak_deg == pytest.approx(1.5)
    assert ActuatorGroup("a", [5, 4, 3, 2, 1, 0], 1.0).indices == (5, 4, 3, 2, 1, 0)
    assert ActuatorGroup.for_actuator("x", 1, 1.0).indices == tuple(range(6, 12))
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.limit_deg = 4.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"limit_deg": 0.0}, "limit_deg = 0.0 is outside the allowed range > 0"),
        ({"limit_deg": -1.0}, "limit_deg = -1.0 is outside the allowed range > 0"),
        ({"limit_deg": float("nan")}, "limit_deg must be a finite real number"),
        ({"limit_deg": "a"}, "limit_deg must be a finite real number"),
        ({"rate_limit_deg": 0.0}, "rate_limit_deg = 0.0 is outside the allowed range > 0"),
        ({"rate_limit_deg": -0.1}, "rate_limit_deg = -0.1 is outside the allowed range > 0"),
        ({"indices": slice(0, 5)}, "exactly 6 indices"),
        ({"indices": slice(0, None)}, "explicit, non-negative"),
        ({"indices": (0, 1, 2, 3, 4, 4)}, "distinct"),
        ({"indices": (0, 1, 2, 3, 4, 5.5)}, "1-D sequence of ints"),
        ({"trim_deg": (0.0, 1.0)}, "trim_deg must be 3 finite"),
        ({"name": ""}, "non-empty str"),
    ],
)
def test_actuator_group_bad_parameters(kwargs, match):
    args = {"name": "servoflap1", "indices": slice(0, 6), "limit_deg": 1.0} | kwargs
    with pytest.raises(ValueError, match=match):
        ActuatorGroup(**args)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"constraint": "box"}, "unknown constraint kind 'box'"),
        ({"shape": (6,)}, "shape must be"),
        ({"shape": (6, 0)}, "shape must be two positive ints"),
        ({"shape": (6, 5)}, "out of range for n_inputs = 5"),
        ({"n_blades": 2}, "n_blades must be an integer >= 3"),
        ({"n_harmonic": 0}, "n_harmonic must be an integer >= 1"),
        ({"n_azimuth": 8}, r"n_azimuth must be an integer >= 9; got 8"),
        ({"weights": (np.eye(5), 0.0, 0.0)}, r"Wz must have shape \(6, 6\)"),
        ({"weights": (1.0, -np.eye(6), 0.0)}, "Wu must be symmetric positive semidefinite"),
        ({"weights": (1.0, 0.0, np.triu(np.ones((6, 6))))}, "Wdu must be symmetric"),
        ({"weights": (1.0, 0.0)}, r"weights must be \(Wz, Wu, Wdu\)"),
        ({"weights": {"Wz": 1.0}}, "weights mapping lacks"),
        ({"groups": []}, "at least one ActuatorGroup"),
        (
            {
                "shape": (6, 12),
                "groups": [ActuatorGroup("a", slice(0, 6), 1), ActuatorGroup("b", range(3, 9), 1)],
            },
            "overlaps",
        ),
        ({"groups": [object()]}, "ActuatorGroup instances"),
        ({"solver_options": {"no_such_setting": 1}}, "unknown Clarabel setting"),
        ({"solver_options": {"verbose": "yes"}}, "solver_options verbose = 'yes'; allowed"),
    ],
)
def test_allocator_bad_parameters(kwargs, match):
    args = {
        "shape": (6, 6),
        "groups": [ActuatorGroup("servoflap1", slice(0, 6), 1.0)],
        "weights": WEIGHTS,
        "n_blades": 3,
        "n_harmonic": 3,
    } | kwargs
    with pytest.raises(ValueError, match=match):
        FlapLimitedAllocator(**args)


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "parametric"])
def test_solver_verbose_is_honoured(rng_data, capfd, compiled):
    """``solver_options={"verbose": True}`` prints Clarabel's log on both solve paths (it used
    to be dropped silently), and the answer is the quiet solver's (to round-off: cvxpy's
    verbose path may order its work differently, far below the solver tolerance of 1e-8)."""
    T = rng_data[0][12]
    z, u = 3.0 * np.ones(6), np.zeros(12)
    quiet = _alloc(12, compiled=compiled).solve(z, u, T)[0]
    assert "Clarabel" not in capfd.readouterr().out
    loud = _alloc(12, compiled=compiled, solver_options={"verbose": True}).solve(z, u, T)[0]
    assert "Clarabel" in capfd.readouterr().out
    np.testing.assert_allclose(loud, quiet, rtol=0, atol=1e-12)


def test_weights_forms_are_equivalent(rng_data):
    """(Wz, Wu, Wdu) tuple, mapping, attribute object (like HHCWeights) and full matrices."""
    T = rng_data[0][12]
    z, u = 3.0 * np.ones(6), np.zeros(12)
    ref = _alloc(12).solve(z, u, T)[0]
    forms = [
        {"Wz": 1.0, "Wu": 1e-3, "Wdu": 1e-2},
        SimpleNamespace(Wz=np.eye(6), Wu=np.full(12, 1e-3), Wdu=1e-2 * np.eye(12)),
    ]
    for w in forms:
        np.testing.assert_allclose(_alloc(12, weights=w).solve(z, u, T)[0], ref, atol=1e-7)


def test_solve_bad_shapes(alloc12, rng_data):
    T = rng_data[0][12]
    a = alloc12["sampled"]
    with pytest.raises(ValueError, match=r"z_meas must have shape \(6,\)"):
        a.solve(np.zeros(5), np.zeros(12), T)
    with pytest.raises(ValueError, match=r"u_curr must have shape \(12,\)"):
        a.solve_parametric(np.zeros(6), np.zeros(6), T)
    with pytest.raises(ValueError, match=r"T must have shape \(6, 12\)"):
        a.solve_compiled(np.zeros(6), np.zeros(12), T[:, :6])
    with pytest.raises(ValueError, match="target_reduction must be in"):
        a.max_feasible_scale(np.ones(6), T, target_reduction=1.5)
    with pytest.raises(ValueError, match="zero weighted norm"):
        a.max_feasible_scale(np.zeros(6), T)


def test_nonfinite_input_holds(alloc12, rng_data):
    T = rng_data[0][12]
    for path in ("solve_parametric", "solve_compiled"):
        du, status = getattr(alloc12["sampled"], path)(np.full(6, np.nan), np.zeros(12), T)
        assert status == "nonfinite_input" and np.all(du == 0.0)


# ---------------------------------------------------------------------------------------------
# feasibility and optimality
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["sampled", "cone"])
@pytest.mark.parametrize(
    ("n_inputs", "n_blades", "n_harmonic"), [(6, 3, 3), (12, 3, 3), (12, 4, 4), (6, 4, 3)]
)
def test_solution_feasible_on_dense_grid(kind, n_inputs, n_blades, n_harmonic):
    rng = np.random.default_rng(100 * n_inputs + 10 * n_blades + n_harmonic)
    T = rng.normal(size=(6, n_inputs))
    groups = _groups(n_inputs, trims=((0.1, -0.2, 0.05), (0.3, 0.0, 0.4)))
    alloc = _alloc(n_inputs, n_blades, n_harmonic, groups=groups, constraint=kind)
    u = np.zeros(n_inputs)
    for k in range(5):
        z = 5.0 * rng.normal(size=6) + T @ u
        du, status = alloc.solve(z, u, T)
        assert status == "optimal"
        peaks = _assert_within_limits(alloc, u + du)
        if k == 0:  # the limits must actually bind (large disturbance)
            free = u + alloc.unconstrained_optimum(z, u, T)
            assert any(_peaks(alloc, free)[g.name] > g.limit_deg for g in alloc.groups)
            assert max(peaks[g.name] / g.limit_deg for g in alloc.groups) > 0.7
        u = u + du
    # guarantee of the sampled form: continuous peak within [limit / c, limit] when active
    if kind == "sampled":
        c = alloc.sampling_factor
        assert any(peaks[g.name] >= g.limit_deg / c - 1e-6 for g in alloc.groups)
    # blade_peaks reports the same continuous peaks
    assert alloc.blade_peaks(u) == pytest.approx(_peaks(alloc, u), abs=1e-12)


def _sampled_constraints(n_blades, n_harmonic, n_azimuth, limit, trim):
    psi = 2 * np.pi * np.arange(n_azimuth) / n_azimuth
    rows = np.vstack(
        [blade_deflection_matrix(n_blades, n_harmonic, psi, blade=q) for q in range(n_blades)]
    )
    tr = np.tile(trim[0] + trim[1] * np.cos(psi) + trim[2] * np.sin(psi), n_blades)
    lim = limit / sampling_error_factor(n_harmonic + 1, n_azimuth)
    return rows, tr, lim


def test_matches_slsqp_on_small_problem():
    """One servoflap group: allocator optimum == SLSQP optimum with the same sampled rows."""
    rng = np.random.default_rng(7)
    T = rng.normal(size=(6, 6))
    trim = (0.2, 0.1, -0.1)
    group = ActuatorGroup("servoflap1", slice(0, 6), 1.5, trim_deg=trim)
    alloc = _alloc(6, groups=[group])
    u0 = 0.1 * rng.normal(size=6)
    z = 4.0 * rng.normal(size=6)
    du, status = alloc.solve(z, u0, T)
    assert status == "optimal"

    rows, tr, lim = _sampled_constraints(3, 3, alloc.n_azimuth, 1.5, trim)
    cons = [
        {"type": "ineq", "fun": lambda d: lim - (rows @ (u0 + d) + tr), "jac": lambda d: -rows},
        {"type": "ineq", "fun": lambda d: lim + (rows @ (u0 + d) + tr), "jac": lambda d: rows},
    ]

    def f(d):
        return alloc.objective(d, z, u0, T)

    def grad(d):
        return 2 * (T.T @ (z + T @ d) + alloc.Wu @ (u0 + d) + alloc.Wdu @ d)

    ref = minimize(f, np.zeros(6), jac=grad, constraints=cons, method="SLSQP",
                   options={"ftol": 1e-12, "maxiter": 500})  # fmt: skip
    assert np.all(rows @ (u0 + ref.x) + tr <= lim + 1e-8)
    assert np.all(rows @ (u0 + ref.x) + tr >= -lim - 1e-8)
    assert f(du) <= ref.fun + 1e-8
    assert f(du) == pytest.approx(ref.fun, rel=1e-6)
    np.testing.assert_allclose(du, ref.x, atol=1e-3)
    # KKT: grad J + sum_i lambda_i grad g_i = 0 with lambda >= 0 over the active rows
    val = rows @ (u0 + du) + tr
    assert np.abs(val).max() == pytest.approx(lim, abs=1e-7)  # the limit binds
    active = np.abs(val) >= lim - 1e-6
    G = np.sign(val[active])[:, None] * rows[active]
    lam, res = nnls(G.T, -grad(du))
    assert res <= 1e-6 * np.linalg.norm(grad(du))
    assert np.linalg.norm(grad(du)) > 1.0  # a genuinely constrained optimum


def test_matches_brute_force_grid_two_inputs():
    """Reduced 2-input problem (T acts on x0_Nc, x0_Ns only): polygon-constrained LS."""
    rng = np.random.default_rng(11)
    T = np.zeros((6, 6))
    T[:, :2] = rng.normal(size=(6, 2))
    alloc = _alloc(6, groups=[ActuatorGroup("servoflap1", slice(0, 6), 1.0)], weights=(1, 0, 0.05))
    z = -T[:, :2] @ np.array([3.0, -2.0])  # unconstrained optimum far outside the limit
    du, status = alloc.solve(z, np.zeros(6), T)
    assert status == "optimal"
    np.testing.assert_allclose(du[2:], 0.0, atol=1e-9)
    # brute force over the 2-D feasible polygon: coarse grid, then a fine grid around the best
    rows, _, lim = _sampled_constraints(3, 3, alloc.n_azimuth, 1.0, (0, 0, 0))
    centre, half = np.zeros(2), 1.0
    for _ in range(3):
        g = np.linspace(-half, half, 201)
        pts = centre + np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
        pts = pts[np.all(np.abs(pts @ rows[:, :2].T) <= lim, axis=1)]
        res = z[None, :] + pts @ T[:, :2].T
        vals = np.sum(res**2, axis=1) + 0.05 * np.sum(pts**2, axis=1)
        centre, half = pts[np.argmin(vals)], 10 * (g[1] - g[0])
    assert alloc.objective(du, z, np.zeros(6), T) <= vals.min() + 1e-9
    np.testing.assert_allclose(du[:2], centre, atol=1e-4)


@pytest.mark.parametrize("kind", ["sampled", "cone"])
def test_returns_unconstrained_optimum_when_within_limits(kind, rng_data):
    T = rng_data[0][12]
    alloc = _alloc(12, groups=_groups(12, limits=(50.0, 50.0), rates=(20.0, 20.0)), constraint=kind)
    rng = np.random.default_rng(3)
    u = 0.2 * rng.normal(size=12)
    z = rng.normal(size=6)
    free = alloc.unconstrained_optimum(z, u, T)
    assert max(_peaks(alloc, u + free).values()) < 50.0 / alloc.sampling_factor
    for path in ("solve_parametric", "solve_compiled"):
        du, status = getattr(alloc, path)(z, u, T)
        assert status == "optimal"
        np.testing.assert_allclose(du, free, atol=1e-6)


def test_unconstrained_optimum_closed_form(alloc12, rng_data):
    T = rng_data[0][12]
    a = alloc12["sampled"]
    z, u = np.arange(6.0), np.linspace(-1, 1, 12)
    du = a.unconstrained_optimum(z, u, T)
    grad = T.T @ a.Wz @ (z + T @ du) + a.Wu @ (u + du) + a.Wdu @ du
    np.testing.assert_allclose(grad, 0.0, atol=1e-10)


#: interior-point tolerances for comparing the two solve paths (Clarabel settings)
TIGHT = {"tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9, "max_iter": 400}


@pytest.mark.parametrize("kind", ["sampled", "cone"])
def test_compiled_equals_parametric_over_20_resolves(kind, rng_data):
    """The structure-built Clarabel problem (compiled path) and cvxpy's canonicalization of
    the specification (parametric path) reach the same optimum on random data: the same
    objective to 1e-8 relative and the same feasible increment.  Both are interior-point
    solutions, accurate to the solver tolerance in the objective; the increment itself is
    determined only as well as the cost's curvature allows (Wu = 1e-3, Wdu = 1e-2 on the
    null space of the wide T): the bound on du follows from the objective's (strong
    convexity).  Measured: 1e-7 (sampled) and 1e-5 (cone) with cvxpy 1.9 / Clarabel 0.11,
    1.5e-7 and 1.2e-5 at the declared minimum versions (``make test-min``)."""
    T = rng_data[0][12]
    # the cone form's optimum sits at a cone apex, where an interior point locates the apex
    # only to ~sqrt(tolerance): at the declared minimum versions (cvxpy 1.5, Clarabel 0.9) the
    # two paths' objectives differ by 1.4e-8 relative there (2e-10 with cvxpy 1.9)
    eps = 1e-8 if kind == "sampled" else 5e-8
    groups = _groups(12, rates=(0.3, 0.8), trims=((0.0, 0.1, 0.0), (0.5, -0.2, 0.2)))
    alloc = _alloc(12, groups=groups, constraint=kind, solver_options=TIGHT)
    lam = float(np.linalg.eigvalsh(T.T @ alloc.Wz @ T + alloc.Wu + alloc.Wdu)[0])
    rng = np.random.default_rng(5)
    zd = 3.0 * rng.normal(size=6)
    u = np.zeros(12)
    for _ in range(20):
        zd = zd + 0.5 * rng.normal(size=6)
        z = zd + T @ u
        d1, s1 = alloc.solve_parametric(z, u, T)
        d2, s2 = alloc.solve_compiled(z, u, T)
        assert s1 == s2 == "optimal"
        J1, J2 = alloc.objective(d1, z, u, T), alloc.objective(d2, z, u, T)
        assert abs(J2 - J1) <= eps * abs(J1)
        # two points within eps |J| of the minimum of a cost whose Hessian is
        # 2 (T' Wz T + Wu + Wdu) >= 2 lam I lie within sqrt(eps / lam) of the minimiser each
        assert np.linalg.norm(d2 - d1) <= 2.0 * math.sqrt(eps * abs(J1) / lam)
        for g, peak in alloc.blade_peaks(u + d2).items():
            limit = next(gr.limit_deg for gr in groups if gr.name == g)
            assert peak <= limit * (1 + 1e-9)
        u = u + d1
    assert alloc.solve(z, u, T)[1] == "optimal"  # default path is the compiled one


def _sampled_rows(alloc):
    """Blade rows (a, c) of the sampled form, rebuilt from the public blade-frame matrices:
    delta = a v + c trim at every blade and azimuth sample."""
    from hhc.core.bladeframe import blade_trim_deflection

    psi = 2.0 * np.pi * np.arange(alloc.n_azimuth) / alloc.n_azimuth
    rows = [
        np.asarray(blade_deflection_matrix(alloc.n_blades, alloc.n_harmonic, psi, blade=q))
        for q in range(alloc.n_blades)
    ]
    c = np.column_stack([blade_trim_deflection(*e, psi) for e in np.eye(3)])
    return np.vstack(rows), np.vstack([c] * alloc.n_blades)


def test_active_set_shortcut_is_the_optimum(rng_data):
    """The compiled path's exact shortcut (the last active rows, checked by the KKT
    conditions) answers many updates of a slowly varying loop where limits bind (8-9 sampled
    rows of 12 unknowns here), with the optimum of the specification: the increment of the
    parametric path to 1e-7 and an objective no worse than its interior-point one, every
    sampled row satisfied.  When the binding rows change it falls back to Clarabel (whose
    increments agree with the parametric path's only as well as this nearly degenerate
    problem determines them: compared by the objective here, by du in the test above)."""
    T = rng_data[0][12]
    groups = _groups(12, rates=(None, 0.8), trims=((0.0, 0.1, 0.0), (0.5, -0.2, 0.2)))
    alloc = _alloc(12, groups=groups, solver_options=TIGHT)
    reference = _alloc(12, groups=groups, compiled=False, solver_options=TIGHT)
    rng = np.random.default_rng(11)
    rot = np.kron(np.eye(3), [[np.cos(0.02), -np.sin(0.02)], [np.sin(0.02), np.cos(0.02)]])
    zd = 3.0 * rng.normal(size=6)
    u = np.zeros(12)
    binding_shortcuts = 0
    a, c = _sampled_rows(alloc)
    for _ in range(60):
        zd = rot @ zd
        z = zd + T @ u
        before = alloc.solve_counts["active_set"]
        du, status = alloc.solve(z, u, T)
        ref, ref_status = reference.solve(z, u, T)
        assert status == ref_status == "optimal"
        J, J_ref = alloc.objective(du, z, u, T), reference.objective(ref, z, u, T)
        assert abs(J - J_ref) <= 1e-8 * abs(J_ref)
        if alloc.solve_counts["active_set"] > before:
            np.testing.assert_allclose(du, ref, atol=1e-7)
            # no worse than the interior point's optimum within that solver's relative gap
            # tolerance (its iterate may sit that far inside the limits' tolerance, below the
            # exact optimum: 1.0e-10 relative with Clarabel 0.9 / cvxpy 1.5)
            assert J <= J_ref * (1 + TIGHT["tol_gap_rel"])
            if np.abs(du - alloc.unconstrained_optimum(z, u, T)).max() > 1e-6:
                binding_shortcuts += 1
        for g in groups:  # every sampled row of the position and the rate limit holds
            idx = list(g.indices)
            pos = a @ (u + du)[idx] + c @ np.asarray(g.trim_deg)
            assert np.abs(pos).max() <= g.limit_deg / alloc.sampling_factor * (1 + 1e-9)
            if g.rate_limit_deg is not None:
                rate = np.abs(a @ du[idx]).max()
                assert rate <= g.rate_limit_deg / alloc.sampling_factor * (1 + 1e-9)
        u = u + du
    counts = alloc.solve_counts
    assert counts["active_set"] + counts["clarabel"] == 60
    assert counts["clarabel"] >= 2
    assert binding_shortcuts >= 20


def test_shortcut_needs_curvature_in_every_input(rng_data):
    """A cost without curvature in some input (P singular) goes to Clarabel every time."""
    T = rng_data[0][12]
    z, u = 3.0 * rng_data[1].normal(size=6), np.zeros(12)
    flat = _alloc(12, weights=(1.0, 0.0, 0.0))  # T' T of rank 6 < 12: P singular
    du, status = flat.solve(z, u, T)
    assert status == "optimal"
    assert flat.solve_counts == {"active_set": 0, "clarabel": 1, "polished": 0}


@pytest.mark.parametrize("kind, ripple", [("cone", 0.0), ("sampled", 0.02)], ids=["cone", "ripple"])
def test_shortcut_with_amplitude_cones(rng_data, kind, ripple):
    """With amplitude cones in the problem (the cone form, a hold ripple) the unconstrained
    optimum is taken when it is within every limit (the parametric path's answer), and a
    binding limit goes to Clarabel."""
    T = rng_data[0][12]
    groups = [
        ActuatorGroup.for_actuator(name, k, lim, ripple=ripple)
        for k, (name, lim) in enumerate((("root_pitch", 0.5), ("servoflap1", 2.0)))
    ]
    alloc = _alloc(12, groups=groups, constraint=kind, solver_options=TIGHT)
    reference = _alloc(12, groups=groups, constraint=kind, compiled=False, solver_options=TIGHT)
    rng = np.random.default_rng(4)
    u = np.zeros(12)
    z_small = 0.02 * rng.normal(size=6)  # cancelled well within the limits
    du, status = alloc.solve(z_small, u, T)
    assert status == "optimal" and alloc.solve_counts == {
        "active_set": 1,
        "clarabel": 0,
        "polished": 0,
    }
    np.testing.assert_allclose(du, alloc.unconstrained_optimum(z_small, u, T), atol=1e-12)
    np.testing.assert_allclose(du, reference.solve(z_small, u, T)[0], atol=1e-6)
    z_big = 20.0 * rng.normal(size=6)  # far beyond the limits
    du, status = alloc.solve(z_big, u, T)
    ref, _ = reference.solve(z_big, u, T)
    assert status == "optimal" and alloc.solve_counts == {
        "active_set": 1,
        "clarabel": 1,
        "polished": 1,
    }
    J, J_ref = alloc.objective(du, z_big, u, T), reference.objective(ref, z_big, u, T)
    assert abs(J - J_ref) <= 1e-6 * abs(J_ref)


def test_scale_invariance_raw_coefficient_units(rng_data):
    """z, T in CT-like units (1e-5) with correspondingly scaled Wu, Wdu give the same du."""
    T = rng_data[0][12]
    rng = np.random.default_rng(9)
    z, u = 3.0 * rng.normal(size=6), 0.1 * rng.normal(size=12)
    ref, s_ref = _alloc(12).solve(z, u, T)
    sc = 1e-5
    alloc = _alloc(12, weights=(1.0, 1e-3 * sc**2, 1e-2 * sc**2))
    for path in ("solve_parametric", "solve_compiled"):
        du, status = getattr(alloc, path)(sc * z, u, sc * T)
        assert status == s_ref == "optimal"
        np.testing.assert_allclose(du, ref, atol=1e-6)


def test_cone_feasible_and_not_less_conservative_than_samples(rng_data):
    """J_cone >= J_exact >= J_sampled(untightened); the cone form is always feasible."""
    T = rng_data[0][12]
    cone = _alloc(12, constraint="cone")
    outer = _alloc(12, tighten=False)
    rng = np.random.default_rng(13)
    for _ in range(10):
        z, u = 4.0 * rng.normal(size=6), np.zeros(12)
        dc, sc = cone.solve(z, u, T)
        ds, ss = outer.solve(z, u, T)
        assert sc == ss == "optimal"
        _assert_within_limits(cone, u + dc)
        assert cone.objective(dc, z, u, T) >= outer.objective(ds, z, u, T) - 1e-7


def test_cone_vs_tightened_sampled_not_ordered():
    """Documented: a pure N/rev command is exact in the cone form but tightened when sampled."""
    T = np.zeros((6, 6))
    T[:2, :2] = np.eye(2)
    group = [ActuatorGroup("servoflap1", slice(0, 6), 1.0)]
    z = np.array([-3.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    cone = _alloc(6, groups=group, constraint="cone", weights=(1.0, 0.0, 0.0))
    samp = _alloc(6, groups=group, weights=(1.0, 0.0, 0.0))
    dc, _ = cone.solve(z, np.zeros(6), T)
    ds, _ = samp.solve(z, np.zeros(6), T)
    assert dc[0] == pytest.approx(1.0, abs=1e-7)  # exactly at the limit
    assert cone.objective(dc, z, np.zeros(6), T) < samp.objective(ds, z, np.zeros(6), T)


@pytest.mark.parametrize("kind", ["sampled", "cone"])
def test_rate_limits_hold(kind, rng_data):
    T = rng_data[0][12]
    rates = (0.1, 0.25)
    alloc = _alloc(12, groups=_groups(12, rates=rates), constraint=kind)
    rng = np.random.default_rng(17)
    u = np.zeros(12)
    active = False
    for _ in range(8):
        z = 5.0 * rng.normal(size=6) + T @ u
        du, status = alloc.solve(z, u, T)
        assert status == "optimal"
        for g, r in zip(alloc.groups, rates, strict=True):
            step = float(peak_blade_deflection(du[list(g.indices)], 3, 3))
            assert step <= r + TOL
            active |= step > 0.9 * r
        _assert_within_limits(alloc, u + du)
        u = u + du
    assert active


@pytest.mark.parametrize("kind", ["sampled", "cone"])
def test_infeasible_trim_holds(kind, rng_data):
    """A collective trim beyond the limit: the mean deflection cannot be cancelled by HHC."""
    T = rng_data[0][12]
    bad = _groups(12, trims=((0.0, 0.0, 0.0), (2.2, 0.1, 0.0)))  # servoflap limit 2.0
    alloc = _alloc(12, groups=bad, constraint=kind)
    z = np.ones(6)
    for path in ("solve_parametric", "solve_compiled"):
        du, status = getattr(alloc, path)(z, np.zeros(12), T)
        assert status != "optimal" and status.startswith("infeasible")
        assert np.all(du == 0.0)
        assert alloc.last_status == status and alloc.last_objective is None
    assert alloc.max_feasible_scale(z, T) == 0.0


@pytest.mark.parametrize("kind", ["sampled", "cone"])
def test_rate_limit_conflicts_with_position_limit(kind, rng_data):
    """u_curr beyond the limit, rate too small to return in one step: hold, then recover."""
    T = rng_data[0][12]
    alloc = _alloc(12, groups=_groups(12, rates=(0.05, 0.05)), constraint=kind)
    u = np.zeros(12)
    u[6] = 2.5  # servoflap x0_Nc amplitude 2.5 > limit 2.0
    for path in ("solve_parametric", "solve_compiled"):
        du, status = getattr(alloc, path)(np.ones(6), u, T)
        assert status != "optimal" and np.all(du == 0.0)
    # the re-used compiled solver works again on feasible data
    z = 3.0 * np.ones(6)
    d2, s2 = alloc.solve_compiled(z, np.zeros(12), T)
    d1, s1 = alloc.solve_parametric(z, np.zeros(12), T)
    assert s1 == s2 == "optimal" and np.any(d2 != 0.0)
    J1, J2 = (alloc.objective(d, z, np.zeros(12), T) for d in (d1, d2))
    assert abs(J2 - J1) <= 1e-6 * abs(J1)  # default (looser) solver tolerances


# ---------------------------------------------------------------------------------------------
# authority
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["sampled", "cone"])
def test_max_feasible_scale(kind, rng_data):
    T = rng_data[0][12]
    alloc = _alloc(12, constraint=kind)
    ls = _alloc(12, constraint=kind, weights=(1.0, 0.0, 0.0))  # min residual allocator
    zd = np.random.default_rng(19).normal(size=6)
    s, u = alloc.max_feasible_scale(zd, T, target_reduction=0.9, return_command=True)
    assert 0.0 < s < np.inf
    # at s: the returned command is feasible and reduces the vibration by 90 %
    _assert_within_limits(alloc, u)
    base = np.linalg.norm(zd)
    assert np.linalg.norm(s * zd + T @ u) <= 0.1 * s * base * (1 + 1e-6)
    # slightly above s the best feasible residual misses the target
    z_hi = 1.02 * s * zd
    du, status = ls.solve(z_hi, np.zeros(12), T)
    assert status == "optimal"
    assert np.linalg.norm(z_hi + T @ du) > 0.1 * 1.02 * s * base
    # homogeneity: the authority of a scaled disturbance scales inversely
    assert alloc.max_feasible_scale(3.0 * zd, T) == pytest.approx(s / 3.0, rel=1e-6)
    # the SOCP built for Clarabel directly is the cvxpy statement's
    s_cp, u_cp = alloc.max_feasible_scale(zd, T, return_command=True, method="cvxpy")
    assert s == pytest.approx(s_cp, rel=1e-6)
    _assert_within_limits(alloc, u_cp)


def test_max_feasible_scale_methods_agree_with_trims(rng_data):
    """With trims (sampled rows and cone bounds shift) both statements give the same scale,
    and a trim beyond the limit gives 0 in both; an unknown method is refused."""
    T = rng_data[0][12]
    zd = np.random.default_rng(23).normal(size=6)
    trims = ((0.1, 0.2, -0.1), (0.5, -0.2, 0.3))
    for kind in ("sampled", "cone"):
        alloc = _alloc(12, groups=_groups(12, trims=trims), constraint=kind)
        s1 = alloc.max_feasible_scale(zd, T, target_reduction=0.8)
        s2 = alloc.max_feasible_scale(zd, T, target_reduction=0.8, method="cvxpy")
        assert 0.0 < s1 == pytest.approx(s2, rel=1e-6)
        bad = _alloc(12, groups=_groups(12, trims=((0, 0, 0), (2.2, 0.1, 0.0))), constraint=kind)
        assert bad.max_feasible_scale(zd, T) == bad.max_feasible_scale(zd, T, method="cvxpy") == 0
    with pytest.raises(InputError, match="method = 'scs'"):
        alloc.max_feasible_scale(zd, T, method="scs")


# ---------------------------------------------------------------------------------------------
# one formulation: the compiled path is cvxpy's compilation of the statement
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["sampled", "cone"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compiled_equals_cvxpy_solution_on_random_data(kind, seed):
    """The compiled path and cvxpy's own solve of :attr:`problem` (``solve_parametric``) give
    the same increment to 1e-8 on random data (sampled form): both hand Clarabel the same conic
    program (the compiled one with cvxpy's ``sum_squares`` auxiliaries eliminated exactly, and
    answered exactly by the active-set shortcut where it applies) and Clarabel stops at
    tolerances of 1e-11 here: measured differences 1e-12..2e-10.  The cone form (an SOCP)
    compares at 1e-8 too: its optimum puts amplitudes at a cone's apex, where an interior
    point locates x only to ~sqrt(tolerance) (raw differences 1e-6..7e-6), and both paths'
    answers are polished to the exact, KKT-verified optimum (``test_allocation_exact.py``)."""
    rng = np.random.default_rng(100 + seed)
    T = rng.normal(size=(6, 12))
    groups = _groups(12, rates=(0.4, 1.0), trims=((0.0, 0.1, 0.0), (0.3, -0.2, 0.2)))
    tol, atol = (1e-11, 1e-8) if kind == "sampled" else (1e-9, 1e-8)
    tight = {"tol_gap_abs": tol, "tol_gap_rel": tol, "tol_feas": tol, "max_iter": 400}
    alloc = _alloc(
        12, groups=groups, weights=(1.0, 0.3, 0.3), constraint=kind, solver_options=tight
    )
    n_binding = 0
    for _ in range(5):
        z, u = 4.0 * rng.normal(size=6), 0.05 * rng.normal(size=12)
        d_c, s_c = alloc.solve_compiled(z, u, T)
        d_p, s_p = alloc.solve_parametric(z, u, T)
        assert s_c == s_p == "optimal"
        np.testing.assert_allclose(d_c, d_p, rtol=0.0, atol=atol)
        n_binding += bool(np.abs(d_c - alloc.unconstrained_optimum(z, u, T)).max() > 1e-3)
    assert n_binding >= 3  # the limits bind: the comparison is not of unconstrained optima


def test_compiled_data_is_cvxpy_problem_data(rng_data):
    """Clarabel's data of the compiled path are cvxpy's ``get_problem_data`` for the same
    parameter values: the inequality rows and offsets identical, and the quadratic cost equal
    to cvxpy's once its ``sum_squares`` auxiliaries ``w = z_w + T_w du`` are substituted (the
    objective over ``du`` written out independently here)."""
    import cvxpy as cp

    T = rng_data[0][12]
    alloc = _alloc(12, groups=_groups(12, rates=(0.3, None)))
    rng = np.random.default_rng(8)
    z, u = rng.normal(size=6), 0.1 * rng.normal(size=12)
    Pv, q, b = alloc._compiled_data(z, u, T)
    vals = alloc._parameter_values(z, u, T)
    for p, v in zip(alloc._params, vals, strict=True):
        p.value = v
    data, _, _ = alloc.problem.get_problem_data(solver=cp.CLARABEL)
    n_eq = data["dims"].zero
    np.testing.assert_allclose(b, data["b"][n_eq:], rtol=1e-14, atol=1e-15)
    # the objective over du: 2 (T_w' T_w + W2 / kappa) and 2 (T_w' z_w + g)
    kappa = alloc._kappa(T)
    Tw, zw = alloc._Rz @ T / math.sqrt(kappa), alloc._Rz @ z / math.sqrt(kappa)
    P_ref = 2.0 * (Tw.T @ Tw + (alloc.Wu + alloc.Wdu) / kappa)
    q_ref = 2.0 * (Tw.T @ zw + alloc.Wu @ u / kappa)
    iu = np.triu_indices(12)
    np.testing.assert_allclose(Pv, P_ref[alloc._P_rows, alloc._P_cols], rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(q[:12], q_ref, rtol=1e-13, atol=1e-15)
    assert Pv.size == iu[0].size


def _hinge_moment(rng):
    """A hinge-moment-like linear map of the servoflap's six harmonic inputs (indices 6-11)
    and its limit: |h . v_flap| <= 0.15."""
    h = np.zeros(12)
    h[6:] = rng.normal(size=6)
    return h / np.linalg.norm(h), 0.15


@pytest.mark.parametrize("kind", ["sampled", "cone"])
def test_extra_constraint_reaches_the_compiled_solver(kind, rng_data):
    """A user's constraint added to the cvxpy statement through ``extra_constraints`` (a
    hinge-moment-like linear limit on the inputs) is honoured by the compiled path, the one
    the controllers use: the free allocation violates it, the constrained one holds it to
    solver tolerance, binds it, and equals cvxpy's solve of the same statement; the limits
    of the groups still hold."""
    T = rng_data[0][12]
    rng = np.random.default_rng(21)
    h, m_max = _hinge_moment(rng)

    def hinge(v_total, du):
        return [h @ v_total <= m_max, -(h @ v_total) <= m_max]

    tol = 1e-11 if kind == "sampled" else 1e-10  # cvxpy's SOCP: 'AlmostSolved' below
    tight = {"tol_gap_abs": tol, "tol_gap_rel": tol, "tol_feas": tol, "max_iter": 400}
    free = _alloc(12, weights=(1.0, 0.3, 0.3), constraint=kind, solver_options=tight)
    lim = _alloc(
        12,
        weights=(1.0, 0.3, 0.3),
        constraint=kind,
        solver_options=tight,
        extra_constraints=hinge,
    )
    assert lim.compiled and lim._A.shape[0] == free._A.shape[0] + 2  # two rows more
    u = np.zeros(12)
    checked = 0
    for _ in range(8):
        z = 3.0 * rng.normal(size=6)
        d_free, s_free = free.solve(z, u, T)
        if abs(h @ d_free) <= 1.2 * m_max:
            continue  # the hinge limit would not bind
        d, s = lim.solve(z, u, T)
        assert s_free == s == "optimal"
        assert abs(h @ (u + d)) <= m_max * (1 + 1e-9)
        assert abs(h @ (u + d)) >= m_max * (1 - 1e-6)  # binding
        # both polished to the exact optimum (the SOCP's apex, which interior points locate to
        # ~sqrt(tol) only, included)
        np.testing.assert_allclose(d, lim.solve_parametric(z, u, T)[0], atol=1e-8)
        _assert_within_limits(lim, u + d)
        checked += 1
    assert checked >= 3


def test_extra_constraints_bad_input():
    with pytest.raises(InputError, match="extra_constraints must be a callable"):
        _alloc(12, extra_constraints=[1])
    with pytest.raises(InputError, match="extra_constraints must return a list"):
        _alloc(12, extra_constraints=lambda v, du: 3)
    with pytest.raises(InputError, match="equality constraints"):
        _alloc(12, extra_constraints=lambda v, du: [v[0] == 0.0])


def test_structure_is_shared_between_allocators(rng_data):
    """Allocators of the same structure share one statement and its compiled map (the
    set-up is amortised per structure): limits, trims and weights are parameters of the
    statement, so an allocator with other limits shares it and still holds its own limits;
    a rate limit more is another statement."""
    a, b = _alloc(12), _alloc(12, weights=(2.0, 1e-2, 1e-1))
    assert a.problem is b.problem and a._map is b._map
    tight = _groups(12, limits=(0.2, 0.7), trims=((0.0, 0.05, 0.0), (0.1, 0.0, 0.0)))
    c = _alloc(12, groups=tight)
    assert c.problem is a.problem
    T = rng_data[0][12]
    z, u = 5.0 * np.random.default_rng(3).normal(size=6), np.zeros(12)
    for alloc, groups in ((a, _groups(12)), (c, tight)):
        du, status = alloc.solve(z, u, T)
        assert status == "optimal"
        for g, peak in alloc.blade_peaks(u + du).items():
            limit = next(gr.limit_deg for gr in groups if gr.name == g)
            assert limit * 0.9 <= peak <= limit * (1 + 1e-9)  # binding, within its own limit
    d = _alloc(12, groups=_groups(12, rates=(None, 0.5)))
    assert d.problem is not a.problem


@pytest.mark.parametrize("n_blades, n_harmonic", [(3, 3), (4, 3), (4, 4)], ids=str)
def test_sample_rows_shared_equal_the_direct_rows(n_blades, n_harmonic):
    """The sampled constraint rows, shared by allocators of one blade count, harmonic and
    azimuth count, hold exactly the distinct rows of every blade's deflection map and trim at
    the equispaced azimuths (computed here directly); another azimuth count is a miss."""
    from hhc.core.bladeframe import blade_trim_deflection

    a1 = _alloc(n_blades=n_blades, n_harmonic=n_harmonic)
    a2 = _alloc(n_blades=n_blades, n_harmonic=n_harmonic)
    a, c = a1._rows
    assert a2._rows is a1._rows and not a.flags.writeable and not c.flags.writeable
    n = a1.n_azimuth
    psi = 2.0 * np.pi * np.arange(n) / n
    trim = np.column_stack([blade_trim_deflection(*e, psi) for e in np.eye(3)])
    direct = np.vstack(
        [
            np.hstack(
                [np.asarray(blade_deflection_matrix(n_blades, n_harmonic, psi, blade=q)), trim]
            )
            for q in range(n_blades)
        ]
    )
    got = np.hstack([a, c])
    assert {r.tobytes() for r in got} == {r.tobytes() for r in direct}
    assert len(got) == len({r.tobytes() for r in direct})  # each distinct row once
    other = _alloc(n_blades=n_blades, n_harmonic=n_harmonic, n_azimuth=n + 1)
    assert other._rows is not a1._rows
