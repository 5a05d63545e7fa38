"""Finite-element blade checks (thesis Sec. 2.3, Eqs. 2.3-2.13): ``hhc.models.fem``.

Every expected value here comes from outside the code under test:

* closed-form Euler-Bernoulli cantilever roots beta_n L (1 + cos b cosh b = 0) and the clamped-free
  torsion frequencies (2n - 1) pi/2 sqrt(GJ / (I L^2));
* the independent Chebyshev reference ``tests/reference/rotating_beam.py`` (validated in
  ``tests/test_reference_beam.py``) for a non-uniform rotating cantilever;
* a brute-force 40-point Gauss evaluation of the element energies with Hermite/linear shape
  functions built here from their interpolation conditions (Eq. 2.9), not copied from fem.py;
* closed-form centrifugal tension T(r) = int_r^1 m s ds;
* the kinetic energy of Eq. 2.4, 1/2 int m (w_dot - x_cg theta_dot)^2 + I_cg theta_dot^2, evaluated
  by quadrature of the interpolated velocities.

Non-rotating checks use ``make_mesh(..., rotating=False)`` (T = 0).  ``element_matrices`` recomputes
T from the mass, so replacing ``Mesh.tension`` alone could not switch tension off; the keyword was
added to fem.py/modes.py for these tests (see the report of the test-writing session).
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import sys

import numpy as np
import pytest
import scipy.linalg as sla

from hhc.models import NondimensionalBlade, fem

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from reference.rotating_beam import flap_frequencies  # noqa: E402

# roots of 1 + cos(b) cosh(b) = 0 (Blevins, Formulas for Natural Frequency, Table 8-1)
BETA_L = np.array([1.8751040687119611, 4.6940911329741745, 7.8547574382376126])
GAUSS40_X, GAUSS40_W = np.polynomial.legendre.leggauss(40)


# -- helpers ----------------------------------------------------------------------------------
def blade(r, mass, inertia, EI, GJ, xcg, k_theta=math.inf, delta3=0.0):
    """A NondimensionalBlade on stations ``r`` (scalars broadcast to uniform tables)."""
    r = np.asarray(r, dtype=float)

    def tab(v):
        return np.broadcast_to(np.asarray(v, dtype=float), r.shape).copy()

    return NondimensionalBlade(
        r=r,
        mass=tab(mass),
        inertia=tab(inertia),
        EI=tab(EI),
        GJ=tab(GJ),
        xcg=tab(xcg),
        k_theta=k_theta,
        delta3=delta3,
        hinge=float(r[0]),
        stations=r,
    )


def uniform(e=0.0, mass=1.5, inertia=2e-3, EI=2.0, GJ=0.7, xcg=0.0):
    return blade([e, 1.0], mass, inertia, EI, GJ, xcg)


def cantilever_matrices(b, n, *, rotating):
    """K, M with the root theta, w and w' removed (clamped root), DOF order theta, w, w'."""
    mesh = fem.make_mesh(b, n, rotating=rotating)
    K, M = fem.assemble(mesh)
    keep = np.arange(3, K.shape[0])
    return K, M, keep


def sub_eig(K, M, idx, k):
    lam = sla.eigh(K[np.ix_(idx, idx)], M[np.ix_(idx, idx)], eigvals_only=True)
    return np.sqrt(lam[:k])


def clamped_flap(b, n, rotating=False, k=3):
    K, M, keep = cantilever_matrices(b, n, rotating=rotating)
    return sub_eig(K, M, keep[keep % 3 != 0], k)  # w, w' DOFs (decoupled: x_cg = 0)


def clamped_torsion(b, n, k=3):
    K, M, keep = cantilever_matrices(b, n, rotating=False)
    return sub_eig(K, M, keep[keep % 3 == 0], k)  # theta DOFs


def hermite_basis(h):
    """Cubic coefficient columns (ascending powers of x in [0, h]) of the 4 Hermite functions
    with (p(0), p'(0), p(h), p'(h)) = unit vectors: Eq. 2.9, solved rather than transcribed."""
    V = np.array(
        [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [1.0, h, h**2, h**3],
            [0.0, 1.0, 2 * h, 3 * h**2],
        ]
    )
    return np.linalg.solve(V, np.eye(4))  # column j = coefficients of basis j


def shape_values(x, h):
    """Shape-function values and derivatives at local x, DOF order [th_a, w_a, w'_a, th_b, w_b,
    w'_b]: (N_theta, N_theta', N_w, N_w', N_w''), each (len(x), 6)."""
    C = hermite_basis(h)
    P = np.vander(x, 4, increasing=True)
    dP = np.column_stack([0 * x, np.ones_like(x), 2 * x, 3 * x**2])
    ddP = np.column_stack([0 * x, 0 * x, 2 * np.ones_like(x), 6 * x])
    z = np.zeros((x.size, 6))
    Nt, dNt, Nw, dNw, ddNw = (z.copy() for _ in range(5))
    Nt[:, 0], Nt[:, 3] = 1 - x / h, x / h
    dNt[:, 0], dNt[:, 3] = -1 / h, 1 / h
    for M_, Pm in ((Nw, P), (dNw, dP), (ddNw, ddP)):
        M_[:, [1, 2, 4, 5]] = Pm @ C
    return Nt, dNt, Nw, dNw, ddNw


def gauss(a, b):
    return a + (b - a) * 0.5 * (GAUSS40_X + 1), 0.5 * (b - a) * GAUSS40_W


def tension_bruteforce(b, r):
    """T(r) = int_r^1 m(s) s ds by 40-point Gauss on each table interval (exact: piecewise
    quadratic integrand)."""
    out = []
    for ri in np.atleast_1d(r):
        cuts = np.concatenate([[ri], b.r[b.r > ri]])
        total = 0.0
        for a, c in zip(cuts[:-1], cuts[1:], strict=True):
            s, w = gauss(a, c)
            total += np.sum(w * np.interp(s, b.r, b.mass) * s)
        out.append(total)
    return np.array(out)


def tapered_blade():
    """Piecewise-linear properties with kinks, x_cg changing sign (all positive elsewhere)."""
    r = [0.05, 0.3, 0.55, 0.8, 1.0]
    return blade(
        r,
        mass=[3.0, 2.2, 1.4, 1.9, 1.1],
        inertia=[4e-3, 3e-3, 2.5e-3, 2e-3, 1.2e-3],
        EI=[0.04, 0.03, 0.02, 0.012, 0.01],
        GJ=[0.3, 0.25, 0.2, 0.18, 0.15],
        xcg=[0.004, 0.002, -0.001, 0.003, 0.006],
    )


# -- 1. non-rotating cantilever ---------------------------------------------------------------
@pytest.mark.parametrize("e", [0.0, 0.1], ids=["e=0", "e=0.1"])
def test_nonrotating_cantilever_flap_matches_beta_L(e):
    """Uniform clamped-free beam, T = 0: omega_n = (beta_n L)^2 / L^2 sqrt(EI/m), L = 1 - e.

    Reference: the closed-form roots of 1 + cos(bL) cosh(bL) = 0.  Tolerance 0.1 % at 12 elements
    (brief); Hermite cubics are far better (measured 4e-7, 1.6e-5, 1.2e-4 for n = 1, 2, 3), so
    e.g. a wrong EI or h scaling in the element (errors of order 1) fails at once.
    """
    b = uniform(e=e, mass=1.5, EI=2.0)
    L = 1.0 - e
    exact = BETA_L**2 / L**2 * math.sqrt(2.0 / 1.5)
    got = clamped_flap(b, 12)
    np.testing.assert_allclose(got, exact, rtol=1e-3)


def test_nonrotating_cantilever_torsion_matches_closed_form():
    """Clamped-free uniform torsion, omega_n = (2n - 1) pi/2 sqrt(GJ / (I L^2)) (I = I_cg + m x_cg^2
    with x_cg = 0).

    Linear elements converge only like h^2 (relative error ~ (k h)^2 / 24), so 0.1 % holds for the
    first mode at 20 elements (measured 2.6e-4) and for the first three at 80 elements (measured
    1.6e-5, 1.4e-4, 4.0e-4); a wrong GJ/inertia or length scaling is an O(1) error.
    """
    e, I, GJ = 0.1, 2e-3, 0.7
    b = uniform(e=e, inertia=I, GJ=GJ)
    L = 1.0 - e
    exact = (2 * np.arange(1, 4) - 1) * math.pi / 2 * math.sqrt(GJ / (I * L**2))
    np.testing.assert_allclose(clamped_torsion(b, 20, k=1), exact[:1], rtol=1e-3)
    np.testing.assert_allclose(clamped_torsion(b, 80, k=3), exact, rtol=1e-3)


def test_rotating_cantilever_matches_spectral_reference():
    """Rotating (T = int m s ds) clamped blade with linear taper in m and EI, e = 0.1, against the
    spectral reference (1e-11 accurate).  Checks the tension stiffness term with a clamped root,
    which the production (hinged) model cannot; 1e-4 relative at 20 elements (measured 4e-7,
    1.4e-6, 1.3e-5 rotating; 4e-8, 1.9e-6, 1.6e-5 non-rotating)."""
    e = 0.1
    b = blade([e, 1.0], mass=[2.0, 1.0], inertia=1e-3, EI=[0.02, 0.01], GJ=1.0, xcg=0.0)

    def m(r):
        return 2.0 + (1.0 - 2.0) * (r - e) / (1 - e)

    def ei(r):
        return 0.02 + (0.01 - 0.02) * (r - e) / (1 - e)

    ref = flap_frequencies(e, ei, m, n_modes=3, root="clamped", rotating=True)
    np.testing.assert_allclose(clamped_flap(b, 20, rotating=True), ref, rtol=1e-4)
    ref0 = flap_frequencies(e, ei, m, n_modes=3, root="clamped", rotating=False)
    np.testing.assert_allclose(clamped_flap(b, 20, rotating=False), ref0, rtol=1e-4)


# -- 2. convergence order -----------------------------------------------------------------------
def test_flap_frequencies_converge_like_h4():
    """Hermite-cubic flap frequencies converge like h^4 (eigenvalue error O(h^(2(k+1-m))),
    k = 3, m = 2; Strang & Fix).  Observed order log2(err(n)/err(2n)) between 8 and 16 elements
    must lie in [3.7, 4.3] for the first three cantilever modes (measured 3.99, 3.97, 3.94); a
    lumped or inconsistent mass matrix would give order 2."""
    b = uniform(e=0.0, mass=1.5, EI=2.0)
    exact = BETA_L**2 * math.sqrt(2.0 / 1.5)
    e8 = np.abs(clamped_flap(b, 8) / exact - 1)
    e16 = np.abs(clamped_flap(b, 16) / exact - 1)
    order = np.log2(e8 / e16)
    assert np.all((order > 3.7) & (order < 4.3)), order
    assert np.all(e16 < e8)


def test_torsion_frequencies_converge_like_h2():
    """Linear torsion elements with consistent mass: order 2 (k = 1, m = 1), observed between 10
    and 20 elements in [1.9, 2.1] (measured 2.00 for the first three modes)."""
    b = uniform(e=0.0, inertia=2e-3, GJ=0.7)
    exact = (2 * np.arange(1, 4) - 1) * math.pi / 2 * math.sqrt(0.7 / 2e-3)
    e10 = np.abs(clamped_torsion(b, 10) / exact - 1)
    e20 = np.abs(clamped_torsion(b, 20) / exact - 1)
    order = np.log2(e10 / e20)
    assert np.all((order > 1.9) & (order < 2.1)), order


# -- 3. symmetry and definiteness -----------------------------------------------------------------
def test_element_and_global_matrices_symmetric():
    """Energies are quadratic forms, so K_i, M_i and the assembled K_w, M_w are symmetric
    (1e-14 relative: the einsum only reorders round-off)."""
    mesh = fem.make_mesh(tapered_blade(), 12)
    Ke, Me = fem.element_matrices(mesh)
    K, M = fem.assemble(mesh)
    for X in (Ke, Me):
        assert np.max(np.abs(X - np.swapaxes(X, 1, 2))) <= 1e-14 * np.max(np.abs(X))
    for X in (K, M):
        assert np.max(np.abs(X - X.T)) <= 1e-14 * np.max(np.abs(X))
    assert K.shape == M.shape == (3 * (mesh.n_elements + 1),) * 2


def test_mass_positive_definite_stiffness_semidefinite():
    """M_w is positive definite (pointwise [[I + m x^2, -m x], [-m x, m]] has determinant I m > 0).
    The free rotating K_w is positive semidefinite with exactly two zero-energy modes (constant
    theta, constant w: the hinge and the pitch link are not yet applied); the non-rotating free
    K_w has three (plus rigid rotation w = r).  Eigenvalues are counted as zero below 1e-9 of the
    largest, the others must be positive."""
    b = tapered_blade()
    for rotating, nullity in ((True, 2), (False, 3)):
        K, M = fem.assemble(fem.make_mesh(b, 12, rotating=rotating))
        assert np.linalg.eigvalsh(M).min() > 0
        lam = np.linalg.eigvalsh(K)
        tol = 1e-9 * lam.max()
        assert lam.min() > -tol
        assert int(np.sum(np.abs(lam) < tol)) == nullity


def test_stiffness_definite_after_boundary_conditions():
    """After the root conditions K is positive definite: hinged rotating blade with a rigid or a
    finite pitch link (constrained_blade), and the clamped non-rotating cantilever; the hinged
    non-rotating blade keeps its rigid flap mode (one zero eigenvalue)."""
    b = tapered_blade()
    for link in (math.inf, 0.5):
        fe = fem.constrained_blade(dataclasses.replace(b, k_theta=link), 12)
        np.linalg.cholesky(fe.K)  # raises if not positive definite
        np.linalg.cholesky(fe.M)
    K, M, keep = cantilever_matrices(b, 12, rotating=False)
    np.linalg.cholesky(K[np.ix_(keep, keep)])
    fe0 = fem.constrained_blade(b, 12, rotating=False)
    lam = np.linalg.eigvalsh(fe0.K)
    assert int(np.sum(np.abs(lam) < 1e-9 * lam.max())) == 1


# -- 4. exact quadrature ------------------------------------------------------------------------
def test_element_matrices_equal_bruteforce_quadrature():
    """Element K_i, M_i (Eqs. 2.12, 2.13 with the -m x_cg coupling) for linearly varying
    properties equal a 40-point Gauss evaluation with independently built shape functions and an
    independently integrated tension, to 1e-12 relative to each matrix's largest entry.  The
    integrands are polynomials of degree <= 7, so 5-point Gauss is exact and only round-off
    remains (measured <= 7e-15)."""
    b = tapered_blade()
    mesh = fem.make_mesh(b, 12)
    Ke, Me = fem.element_matrices(mesh)
    for i, (a, c) in enumerate(zip(mesh.nodes[:-1], mesh.nodes[1:], strict=True)):
        h = c - a
        r, w = gauss(a, c)
        x = r - a

        def lin(v, i=i, x=x, h=h):
            return v[i] + (v[i + 1] - v[i]) * x / h

        m, I, EI, GJ, xc = (lin(v) for v in (mesh.mass, mesh.inertia, mesh.EI, mesh.GJ, mesh.xcg))
        T = tension_bruteforce(b, r)
        Nt, dNt, Nw, dNw, ddNw = shape_values(x, h)

        def q(coef, P, Q, w=w):
            return np.einsum("g,gi,gj->ij", w * coef, P, Q)

        K_ref = q(GJ, dNt, dNt) + q(EI, ddNw, ddNw) + q(T, dNw, dNw)
        M_ref = q(I + m * xc**2, Nt, Nt) - q(m * xc, Nt, Nw) - q(m * xc, Nw, Nt) + q(m, Nw, Nw)
        np.testing.assert_allclose(Ke[i], K_ref, rtol=0, atol=1e-12 * np.abs(K_ref).max())
        np.testing.assert_allclose(Me[i], M_ref, rtol=0, atol=1e-12 * np.abs(M_ref).max())


def test_rotating_flag_removes_only_the_tension_term():
    """rotating=False: tension zero at the nodes, M unchanged, and K_rot - K_nonrot equals the
    brute-force tension stiffness int T N_w' N_w'^T (1e-12)."""
    b = tapered_blade()
    m1, m0 = fem.make_mesh(b, 10), fem.make_mesh(b, 10, rotating=False)
    assert np.all(m0.tension == 0) and np.all(m1.tension > -1e-15)
    K1, M1 = fem.element_matrices(m1)
    K0, M0 = fem.element_matrices(m0)
    np.testing.assert_array_equal(M0, M1)
    for i, (a, c) in enumerate(zip(m1.nodes[:-1], m1.nodes[1:], strict=True)):
        r, w = gauss(a, c)
        dNw = shape_values(r - a, c - a)[3]
        KT = np.einsum("g,gi,gj->ij", w * tension_bruteforce(b, r), dNw, dNw)
        np.testing.assert_allclose(K1[i] - K0[i], KT, rtol=0, atol=1e-12 * np.abs(K1[i]).max())


# -- 5. centrifugal tension ------------------------------------------------------------------------
@pytest.mark.parametrize("m0,m1", [(2.0, 0.0), (2.5, -1.5)], ids=["uniform", "tapered"])
def test_centrifugal_tension_closed_form(m0, m1):
    """m(s) = m0 + m1 s on [e, 1]: T(r) = m0 (1 - r^2)/2 + m1 (1 - r^3)/3 (Omega = 1), at the
    mesh nodes and at arbitrary r (1e-13 absolute, T is O(1))."""
    e = 0.06
    b = blade([e, 1.0], [m0 + m1 * e, m0 + m1], 1e-3, 0.01, 0.1, 0.0)

    def exact(r):
        return m0 * (1 - r**2) / 2 + m1 * (1 - r**3) / 3

    mesh = fem.make_mesh(b, 15)
    np.testing.assert_allclose(mesh.tension, exact(mesh.nodes), rtol=0, atol=1e-13)
    r = np.random.default_rng(0).uniform(e, 1.0, 50)
    got = fem.centrifugal_tension(mesh.nodes, mesh.mass, r)
    np.testing.assert_allclose(got, exact(r), rtol=0, atol=1e-13)
    assert abs(mesh.tension[-1]) < 1e-15


def test_mesh_contains_every_station_and_enough_elements():
    """Element boundaries include every table station (properties linear inside elements, as
    Sec. 2.3 requires) and there are at least n_elements elements."""
    b = tapered_blade()
    mesh = fem.make_mesh(b, 13)
    assert mesh.n_elements >= 13
    assert np.all(np.diff(mesh.nodes) > 0)
    for s in b.r:
        assert np.min(np.abs(mesh.nodes - s)) < 1e-15


# -- 6. sign of the cg coupling -------------------------------------------------------------------
def test_mass_matrix_is_the_kinetic_energy_of_eq_2_4():
    """1/2 qdot^T M_w qdot equals T* = 1/2 int m (w_dot - x_cg theta_dot)^2 + I_cg theta_dot^2
    (Eq. 2.4) evaluated by 40-point quadrature of the interpolated nodal velocities, for random
    velocities (1e-12 relative).  The printed Eq. 2.11/2.13 sign (+m x_cg) would give the energy of
    (w_dot + x_cg theta_dot); the test checks that this differs by far more than the tolerance,
    so it can tell the two signs apart."""
    b = tapered_blade()
    mesh = fem.make_mesh(b, 12)
    _, M = fem.assemble(mesh)
    rng = np.random.default_rng(1)
    for _ in range(5):
        qd = rng.standard_normal(M.shape[0])
        qd[0::3] *= 30.0  # make the twist-rate term comparable with the flap rate
        model = 0.5 * qd @ M @ qd
        minus = plus = 0.0
        for i, (a, c) in enumerate(zip(mesh.nodes[:-1], mesh.nodes[1:], strict=True)):
            r, w = gauss(a, c)
            Nt, _, Nw, _, _ = shape_values(r - a, c - a)
            loc = qd[3 * i : 3 * i + 6]
            th, wd = Nt @ loc, Nw @ loc
            m = np.interp(r, b.r, b.mass)
            x = np.interp(r, b.r, b.xcg)
            I = np.interp(r, b.r, b.inertia)
            minus += 0.5 * np.sum(w * (m * (wd - x * th) ** 2 + I * th**2))
            plus += 0.5 * np.sum(w * (m * (wd + x * th) ** 2 + I * th**2))
        assert abs(model - minus) <= 1e-12 * abs(minus)
        assert abs(plus - minus) > 1e-6 * abs(minus)
