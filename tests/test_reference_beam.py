"""Validation of the independent spectral reference ``tests/reference/rotating_beam.py``.

These tests prove the *oracle* is right (closed forms, exact eigenfunctions,
rigorous variational bounds, perturbation theory, convergence), so that it can
then be used to check the Hermite-cubic finite-element blade model.

Tolerances (asserted -> typically observed):
  * non-rotating cantilever beta_n L, n = 1..4 .......... 1e-10 rel  (~1e-13)
  * hinged e = 0 rigid mode nu = 1 (any EI, m) ........... 1e-10 rel  (~1e-15)
  * hinged e > 0: nu_1 <= rigid value; 1/EI coefficient . 2e-3  rel  (O(1/EI) truncation)
  * string limit EI = 1e-9: nu_k = sqrt(k(2k-1)), k<=3 ... 1e-6  rel  (<= 4.2e-7)
  * string-side 1st-order bracket, EI = 1e-8 ............. ratio in [0.9, 1]
  * rotating > non-rotating, Weyl bound nu^2 >= nu0^2 + 1  strict inequalities
  * n = 40 vs n = 80 ..................................... 1e-9  rel  (~1e-12)
  * torsion, uniform and exact non-uniform ............... 1e-11 rel  (~1e-14)
  * literature (rotating cantilever, Lambda = 12) ........ 6e-5 abs (4-decimal table)
"""

from __future__ import annotations

import math
import pathlib
import sys

import numpy as np
import pytest
from numpy.polynomial import legendre as npleg
from scipy.optimize import brentq

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from reference.rotating_beam import flap_frequencies, torsion_frequencies  # noqa: E402

EBAR = 0.042


# --------------------------------------------------------------------------- #
# helpers (closed forms computed independently of the module under test)
# --------------------------------------------------------------------------- #
def cantilever_roots(k: int) -> np.ndarray:
    """Roots of 1 + cos(b) cosh(b) = 0 to machine precision."""
    f = lambda b: 1.0 + math.cos(b) * math.cosh(b)  # noqa: E731
    return np.array(
        [
            brentq(
                f,
                (j - 0.5) * math.pi - 0.5,
                (j - 0.5) * math.pi + 0.5,
                xtol=1e-15,
                rtol=4 * np.finfo(float).eps,
            )
            for j in range(1, k + 1)
        ]
    )


def gauss(f, lo: float, hi: float, npts: int = 60) -> float:
    """Gauss-Legendre quadrature (exact for polynomials of degree < 2 npts)."""
    x, w = npleg.leggauss(npts)
    r = lo + 0.5 * (hi - lo) * (x + 1.0)
    return 0.5 * (hi - lo) * float(np.sum(w * f(r)))


def rigid_flap_sq(ebar: float, mass=lambda r: np.ones_like(r)) -> float:
    """nu_R^2 = int m r (r-e) / int m (r-e)^2 (Rayleigh quotient of w = r - e)."""
    num = gauss(lambda r: mass(r) * r * (r - ebar), ebar, 1.0)
    den = gauss(lambda r: mass(r) * (r - ebar) ** 2, ebar, 1.0)
    return num / den


def inv_ei_coefficient(ebar: float, ei_shape, mass) -> float:
    """K1 in  nu_1^2 = nu_R^2 - K1 / c + O(1/c^2)  for EI(r) = c * ei_shape(r), c -> inf.

    Singular perturbation about the rigid mode w0 = r - e of the hinged-free
    beam: the residual load q = nu_R^2 m w0 - m r (zero net hinge moment by
    definition of nu_R) bends the blade with the statically determinate moment
    M(r) = int_r^1 (s - r) q(s) ds, and K1 = int M^2 / ei_shape / int m w0^2.
    """
    lam = rigid_flap_sq(ebar, mass)
    q = lambda s: lam * mass(s) * (s - ebar) - mass(s) * s  # noqa: E731
    assert abs(gauss(lambda s: (s - ebar) * q(s), ebar, 1.0)) < 1e-14  # M(e) = 0
    M = np.vectorize(lambda r: gauss(lambda s: (s - r) * q(s), r, 1.0, 30))
    num = gauss(lambda r: M(r) ** 2 / ei_shape(r), ebar, 1.0, 80)
    den = gauss(lambda r: mass(r) * (r - ebar) ** 2, ebar, 1.0)
    return num / den


def legendre_string(kmax: int, ei=lambda r: np.ones_like(r)):
    """String eigenvalues k(2k-1) (e = 0, m = 1, T = (1 - r^2)/2; w = P_{2k-1}) and the
    first-order EI coefficients  K_k = int ei P'' ^2 / int P^2  (Rayleigh quotient of P)."""
    x, wq = npleg.leggauss(60)
    r, wq = 0.5 * (x + 1.0), 0.5 * wq
    s, K = [], []
    for k in range(1, kmax + 1):
        c = np.zeros(2 * k)
        c[-1] = 1.0
        P = npleg.Legendre(c)
        s.append(k * (2 * k - 1))
        K.append(np.sum(wq * ei(r) * P.deriv(2)(r) ** 2) / np.sum(wq * P(r) ** 2))
    return np.array(s, float), np.array(K)


# --------------------------------------------------------------------------- #
# non-rotating cantilever
# --------------------------------------------------------------------------- #
def test_cantilever_roots_match_quoted_values():
    quoted = np.array([1.8751041, 4.6940911, 7.8547574])
    np.testing.assert_allclose(cantilever_roots(3), quoted, rtol=0, atol=5e-8)


@pytest.mark.parametrize("ebar,ei,mass", [(0.0, 1.0, 1.0), (EBAR, 0.005, 1.0), (0.2, 3.7, 0.6)])
def test_nonrotating_cantilever_beta_L(ebar, ei, mass):
    L = 1.0 - ebar
    nu = flap_frequencies(ebar, ei, mass, n_modes=4, root="clamped", rotating=False)
    betaL = np.sqrt(nu / math.sqrt(ei / (mass * L**4)))
    np.testing.assert_allclose(betaL, cantilever_roots(4), rtol=1e-10, atol=0)


# --------------------------------------------------------------------------- #
# hinged blade: rigid flap mode
# --------------------------------------------------------------------------- #
@pytest.mark.parametrize(
    "ei,mass",
    [
        (0.002, 1.0),
        (0.01, 2.5),
        (100.0, 1.0),
        (lambda r: 0.004 * (1.5 - r) ** 2, lambda r: 1.0 + 0.8 * r**2),
    ],
)
def test_hinged_zero_offset_rigid_mode_exact(ei, mass):
    # e = 0: w = r gives (EI w'')'' = 0 and -(T w')' = -T' = m r = 1^2 m w exactly.
    nu = flap_frequencies(0.0, ei, mass, n_modes=3)
    assert abs(nu[0] - 1.0) < 1e-10
    assert nu[1] > 1.5


@pytest.mark.parametrize("ebar", [EBAR, 0.1, 0.25])
def test_hinged_offset_rigid_value_formula(ebar):
    # closed form for uniform mass, checked against the quadrature definition
    assert rigid_flap_sq(ebar) == pytest.approx(1.0 + 1.5 * ebar / (1.0 - ebar), rel=1e-13)


@pytest.mark.parametrize("ebar", [EBAR, 0.1, 0.25])
def test_hinged_offset_first_mode_below_and_tending_to_rigid(ebar):
    """For e > 0, sqrt(1 + 3e/(2(1-e))) is NOT exact for an elastic blade:
    w = r - e is only a trial function (the residual load m r - nu^2 m (r - e)
    bends the blade), so by Rayleigh nu_1 <= nu_R, with equality only as EI -> inf."""
    lam_r = 1.0 + 1.5 * ebar / (1.0 - ebar)
    eis = [0.002, 0.005, 0.01, 0.1, 1.0, 100.0]
    nu1 = np.array([flap_frequencies(ebar, ei, n_modes=1)[0] for ei in eis])
    assert np.all(nu1 <= math.sqrt(lam_r) + 1e-13)
    assert np.all(np.diff(nu1) > 0)  # stiffer blade -> closer to rigid
    # the deficit is real but small for realistic EI (e = 0.042, EI = 0.005: ~5e-5 per rev)
    assert math.sqrt(lam_r) - nu1[1] > 1e-6
    # exact 1/EI asymptotics:  EI (nu_R^2 - nu_1^2) -> K1
    K1 = inv_ei_coefficient(ebar, lambda r: np.ones_like(r), lambda r: np.ones_like(r))
    assert (lam_r - nu1[-1] ** 2) * eis[-1] == pytest.approx(K1, rel=2e-3)


def test_hinged_offset_rigid_limit_nonuniform():
    """Same asymptotics with non-uniform EI and mass (exercises T(r) integration,
    EI' and EI'' terms of the expanded strong form)."""
    ebar, c = 0.1, 200.0
    mass = lambda r: 1.0 + r - 0.5 * r**2  # noqa: E731
    shape = lambda r: (1.6 - r) ** 3  # noqa: E731  (tapering stiffness)
    lam_r = rigid_flap_sq(ebar, mass)
    K1 = inv_ei_coefficient(ebar, shape, mass)
    nu1 = flap_frequencies(ebar, lambda r: c * shape(r), mass, n_modes=1)[0]
    assert nu1 <= math.sqrt(lam_r)
    assert (lam_r - nu1**2) * c == pytest.approx(K1, rel=2e-3)


# --------------------------------------------------------------------------- #
# string limit (EI -> 0, e = 0): Legendre polynomials, nu^2 = k(2k-1)
# --------------------------------------------------------------------------- #
def test_string_limit_closed_form():
    # EI must be > 0 here; with EI = 1e-9 the O(EI) shift is <= 4.2e-7 on nu (k <= 3).
    s, _ = legendre_string(3)
    nu = flap_frequencies(0.0, 1e-9, 1.0, n_modes=3, n=160)
    np.testing.assert_allclose(nu, np.sqrt(s), rtol=1e-6, atol=0)
    assert np.sqrt([1.0, 6.0, 15.0]) == pytest.approx(np.sqrt(s), rel=1e-15)


@pytest.mark.parametrize(
    "ei_shape", [lambda r: np.ones_like(r), lambda r: (1.0 + r) ** 2], ids=["uniform", "varying"]
)
def test_string_limit_first_order_bracket(ei_shape):
    """Rigorous bracket  k(2k-1) <= nu_k^2 <= k(2k-1) + eps K_k  (lower: added
    stiffness; upper: Rayleigh quotient of P_{2k-1}, which meets the hinge BCs
    w = w'' = 0 while the tip BCs are natural), and nu^2 - s -> eps K_k."""
    eps = 1e-8
    s, K = legendre_string(4, ei_shape)
    nu2 = flap_frequencies(0.0, lambda r: eps * ei_shape(r), 1.0, n_modes=4, n=160) ** 2
    ratio = (nu2[1:] - s[1:]) / (eps * K[1:])
    assert np.all(ratio <= 1.0) and np.all(ratio >= 0.9), ratio
    assert abs(nu2[0] - 1.0) < 1e-10


# --------------------------------------------------------------------------- #
# Southwell / Weyl sanity
# --------------------------------------------------------------------------- #
@pytest.mark.parametrize("root", ["hinged", "clamped"])
@pytest.mark.parametrize("ei", [0.002, 0.005, 0.01])
def test_rotation_stiffens(root, ei):
    rot = flap_frequencies(EBAR, ei, root=root)
    non = flap_frequencies(EBAR, ei, root=root, rotating=False)
    assert np.all(rot > non)
    if root == "hinged":
        assert abs(non[0]) < 1e-6  # non-rotating hinged: zero-frequency rigid mode


@pytest.mark.parametrize("root", ["hinged", "clamped"])
def test_weyl_bounds_zero_offset(root):
    """e = 0: K_T has minimum Rayleigh quotient 1 (attained by w = r) on any space
    containing the beam modes, so nu_k^2 >= nu0_k^2 + 1 (Weyl); and since the
    beam space is a subspace of the string space, nu_k^2 >= k(2k-1)."""
    s, _ = legendre_string(4)
    for ei in (0.002, 0.01, 0.1):
        rot2 = flap_frequencies(0.0, ei, root=root) ** 2
        non2 = flap_frequencies(0.0, ei, root=root, rotating=False) ** 2
        assert np.all(rot2 >= non2 + 1.0 - 1e-10)
        assert np.all(rot2 >= s - 1e-10)


# --------------------------------------------------------------------------- #
# spectral convergence and API consistency
# --------------------------------------------------------------------------- #
@pytest.mark.parametrize(
    "kw",
    [
        dict(ebar=EBAR, ei=0.005, root="hinged"),
        dict(ebar=EBAR, ei=0.01, root="clamped"),
        dict(ebar=0.1, ei=0.02, root="clamped", rotating=False),
        dict(ebar=EBAR, ei=lambda r: 0.01 * (1.3 - r), mass=lambda r: 1.2 - 0.4 * r),
    ],
)
def test_spectral_convergence(kw):
    a = flap_frequencies(n=40, **kw)
    b = flap_frequencies(n=80, **kw)
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=0)


def test_callables_reproduce_uniform():
    u = flap_frequencies(EBAR, 0.005, 1.3, n_modes=4)
    c = flap_frequencies(EBAR, lambda r: 0.005 + 0.0 * r, lambda r: 1.3 + 0.0 * r, n_modes=4)
    scalar_only = flap_frequencies(EBAR, lambda r: 0.005 * math.exp(0.0 * r), 1.3, n_modes=4)
    np.testing.assert_allclose(c, u, rtol=1e-11)
    np.testing.assert_allclose(scalar_only, u, rtol=1e-11)


def test_literature_rotating_cantilever():
    """Uniform rotating cantilever, e = 0, Lambda^2 = m Omega^2 R^4 / EI = 144:
    omega / sqrt(EI / m R^4) = 13.1702, 37.6031, 79.6145 (4-decimal tables of
    Wright et al. 1982 / Hodges & Rutkowski 1981; secondary check only)."""
    lam = 12.0
    nu = flap_frequencies(0.0, 1.0 / lam**2, n_modes=3, root="clamped")
    np.testing.assert_allclose(nu * lam, [13.1702, 37.6031, 79.6145], rtol=0, atol=6e-5)


def test_input_validation():
    with pytest.raises(ValueError):
        flap_frequencies(EBAR, 0.005, root="gimballed")
    with pytest.raises(ValueError):
        flap_frequencies(1.0, 0.005)
    with pytest.raises(ValueError):
        flap_frequencies(EBAR, -1.0)
    with pytest.raises(ValueError):
        torsion_frequencies(EBAR, 1.0, 0.0)


# --------------------------------------------------------------------------- #
# torsion
# --------------------------------------------------------------------------- #
@pytest.mark.parametrize("ebar,gj,inertia", [(0.0, 1.0, 1.0), (EBAR, 2.0, 3.0), (0.2, 0.05, 1e-3)])
def test_torsion_uniform(ebar, gj, inertia):
    k = np.arange(1, 4)
    exact = (2 * k - 1) * math.pi / 2 * math.sqrt(gj / inertia) / (1.0 - ebar)
    np.testing.assert_allclose(torsion_frequencies(ebar, gj, inertia), exact, rtol=1e-11)
    np.testing.assert_allclose(torsion_frequencies(ebar, gj, inertia, n=30), exact, rtol=1e-11)


def test_torsion_nonuniform_exact():
    """GJ = I = p(r)^2, p = 1 + a r: theta = sin(nu (r - e)) / p exactly, with
    tan(nu L) = nu p(1) / a from theta'(1) = 0."""
    ebar, a = 0.1, 0.5
    L, p1 = 1.0 - ebar, 1.0 + a
    c = p1 / (a * L)
    g = lambda x: math.sin(x) - c * x * math.cos(x)  # noqa: E731  (x = nu L)
    roots = [brentq(g, 1e-3, math.pi / 2, xtol=1e-15)]
    roots += [brentq(g, (j - 1) * math.pi, (j - 0.5) * math.pi, xtol=1e-15) for j in (2, 3)]
    exact = np.array(roots) / L
    prof = lambda r: (1.0 + a * r) ** 2  # noqa: E731
    np.testing.assert_allclose(torsion_frequencies(ebar, prof, prof), exact, rtol=1e-11)
