"""Rotating blade modes (thesis Eqs. 2.2, 2.14-2.20): ``hhc.models.modes.blade_modes``.

Independent references:

* rigid flap of an articulated blade: w = r is an exact eigenfunction for e = 0 (nu = 1 for any
  EI and mass, and w = r lies in the Hermite space, so the discrete problem has it exactly); with a
  hinge offset the rigid-blade value nu^2 = int m r (r - e) / int m (r - e)^2, uniform mass
  1 + 3 e / (2 (1 - e)), is the EI -> infinity limit (Rayleigh quotient of w = r - e);
* elastic flap and torsion frequencies of rotating beams from the spectral collocation oracle
  ``tests/reference/rotating_beam.py`` (validated separately in tests/test_reference_beam.py);
* modal masses from direct quadrature of the kinetic energy of Eq. 2.4 with the returned shapes.
"""

from __future__ import annotations

import math
import pathlib
import sys

import numpy as np
import pytest

from hhc.models import NondimensionalBlade, blade_modes

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from reference.rotating_beam import flap_frequencies, torsion_frequencies  # noqa: E402

GX, GW = np.polynomial.legendre.leggauss(40)


def blade(r, mass, inertia, EI, GJ, xcg, k_theta=math.inf):
    r = np.asarray(r, dtype=float)

    def tab(v):
        return np.broadcast_to(np.asarray(v, dtype=float), r.shape).copy()

    return NondimensionalBlade(
        r, tab(mass), tab(inertia), tab(EI), tab(GJ), tab(xcg), k_theta, 0.0, float(r[0]), r
    )


def integrate(f, a=0.0, b=1.0, cuts=()):
    """40-point Gauss on each piece between ``cuts`` (exact for piecewise polynomials of degree
    < 80 whose breakpoints are in ``cuts``)."""
    pts = np.unique(np.concatenate([[a, b], np.asarray(cuts, dtype=float)]))
    pts = pts[(pts >= a) & (pts <= b)]
    total = 0.0
    for lo, hi in zip(pts[:-1], pts[1:], strict=True):
        r = lo + (hi - lo) * 0.5 * (GX + 1)
        total = total + np.tensordot(0.5 * (hi - lo) * GW, f(r), axes=(0, 0))
    return total


def realistic_blade(xcg=0.0):
    """Tapered blade with CH-47-like stiffness ratios (elastic flap ~2.8/rev, torsion ~10/rev)."""
    return blade(
        [0.042, 0.5, 1.0],
        [1.6, 1.2, 1.0],
        [2e-3, 1.5e-3, 1.2e-3],
        [0.012, 0.008, 0.006],
        [0.06, 0.05, 0.04],
        xcg,
    )


# -- rigid flap ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "mass", [(1.0, 1.0), (2.0, 0.5), (0.5, 2.0)], ids=["uniform", "taper", "tipheavy"]
)
@pytest.mark.parametrize("EI", [0.003, 0.03, 0.3])
def test_rigid_flap_exactly_one_per_rev_without_offset(mass, EI):
    """e = 0: nu = 1 exactly and the mode is w = r, theta = 0 (any EI, any mass distribution,
    any mesh, since w = r lies in the finite-element space).

    Tolerance 1e-10 on nu and on the shape (brief), at 20 elements.  The discrete problem is
    exact, so only eigen-solver round-off remains: measured <= 1.6e-11 (nu) and 5e-13 (shape).
    (Before the reversed-pencil solve was adopted in modes.py, the same cases gave up to 3e-9.)"""
    m = blade([0.0, 1.0], mass, 1e-3, EI, 0.5, 0.0)
    md = blade_modes(m, n_modes=3, n_elements=20)
    assert md.kinds[0] == "rigid-flap"
    assert abs(md.frequencies[0] - 1.0) < 1e-10
    r = md.stations
    np.testing.assert_allclose(md.nodal("w")[:, 0], r, rtol=0, atol=1e-10)
    np.testing.assert_allclose(md.nodal("slope")[:, 0], 1.0, rtol=0, atol=1e-10)
    np.testing.assert_allclose(md.nodal("theta")[:, 0], 0.0, rtol=0, atol=1e-10)


@pytest.mark.parametrize("e", [0.042, 0.1])
def test_rigid_flap_with_hinge_offset(e):
    """Uniform blade, hinge offset e: nu -> sqrt(1 + 3e / (2 (1 - e))) as EI -> infinity.

    w = r - e is in the FE space, so Rayleigh-Ritz gives nu_FE <= nu_rigid; w = r - e is not an
    exact eigenfunction for e > 0 (reference docs), the deficit is c/EI + O(1/EI^2) with c =
    1.37e-6 (e = 0.042) and 6.6e-6 (e = 0.1), measured.  Checks at 8 elements:

    * the deficit is positive and follows 1/EI (ratio EI = 1 vs 10 in [8, 12]; measured 9.8, 9.9);
    * at EI = 100, |nu - nu_rigid| < 1e-7 (measured 1.4e-8, 6.7e-8: the physical deficit);
    * Richardson extrapolation of EI = 10, 100 to EI -> infinity, (100 nu_100 - 10 nu_10) / 90,
      equals the closed form to 5e-10 (measured 5e-11; the brief's 1e-10 is the round-off floor).

    A wrong centrifugal stiffness with offset (T integrated from r = 0, or r in place of r - e)
    is an O(e) = 1e-2 error."""
    rigid = math.sqrt(1 + 1.5 * e / (1 - e))

    def nu(EI):
        md = blade_modes(blade([e, 1.0], 1.0, 1e-3, EI, 0.5, 0.0), n_modes=2, n_elements=8)
        assert md.kinds[0] == "rigid-flap"
        return md.frequencies[0]

    n1, n10, n100 = nu(1.0), nu(10.0), nu(100.0)
    d1, d10 = rigid - n1, rigid - n10
    assert d1 > 0 and d10 > 0
    assert 8.0 < d1 / d10 < 12.0
    assert abs(n100 - rigid) < 1e-7
    assert abs((100 * n100 - 10 * n10) / 90 - rigid) < 5e-10


@pytest.mark.parametrize("EI,tol", [(1e3, 1e-7), (1e4, 1e-5)], ids=["EI=1e3", "EI=1e4"])
def test_rigid_flap_of_stiff_blade(EI, tol):
    """Flap-stiff blade (the H-34 file uses EI/(I_b R Omega^2) = 3.2e4 for 'rigid flapping'),
    e = 0, 20 elements: nu must still be 1.  Regression test for the eigen-solver round-off found
    while writing these tests: eigh(K, M) lost ~eps * lambda_max (~ EI n^4) and gave errors 1.7e-6
    and 2.1e-4 here; the reversed pencil M q = (1/w^2) K q now used gives 8.8e-9 and 8.8e-7
    (measured).  Tolerances 1e-7 / 1e-5 sit between the two."""
    md = blade_modes(blade([0.0, 1.0], 1.0, 1e-3, EI, 1.0, 0.0), n_modes=3, n_elements=20)
    assert abs(md.frequencies[0] - 1.0) < tol


# -- elastic modes against the spectral reference -------------------------------------------------
@pytest.mark.parametrize("EI", [0.002, 0.005, 0.02, 0.1])
def test_uniform_rotating_hinged_flap_matches_reference(EI):
    """Uniform rotating articulated blade, e = 0.042: the four lowest flap frequencies (rigid +
    three elastic) equal the spectral reference to 0.1 % (brief) at 40 elements; measured
    <= 3e-6 (Hermite h^4), so a missing or mis-scaled tension or EI term fails by orders of
    magnitude."""
    e = 0.042
    md = blade_modes(blade([e, 1.0], 1.0, 1e-3, EI, 1.0, 0.0), n_modes=6, n_elements=40)
    flap = md.frequencies[[k != "torsion" for k in md.kinds]][:4]
    ref = flap_frequencies(e, EI, 1.0, n_modes=4, root="hinged")
    np.testing.assert_allclose(flap, ref, rtol=1e-3)


def test_tapered_rotating_hinged_flap_matches_reference():
    """Linearly tapered mass and EI (smooth, so the spectral reference is exact), e = 0.042:
    four flap frequencies within 0.1 % (measured <= 3e-6)."""
    e = 0.042
    m0, m1, E0, E1 = 1.8, 0.9, 0.012, 0.005
    b = blade([e, 1.0], [m0, m1], 1e-3, [E0, E1], 2.0, 0.0)

    def lin(a, c):
        return lambda r: a + (c - a) * (np.asarray(r) - e) / (1 - e)

    md = blade_modes(b, n_modes=6, n_elements=40)
    flap = md.frequencies[[k != "torsion" for k in md.kinds]][:4]
    ref = flap_frequencies(e, lin(E0, E1), lin(m0, m1), n_modes=4, root="hinged")
    np.testing.assert_allclose(flap, ref, rtol=1e-3)


@pytest.mark.parametrize("taper", [False, True], ids=["uniform", "tapered"])
def test_torsion_matches_reference(taper):
    """Rigid pitch link, x_cg = 0: torsion decouples and equals the clamped-free reference (no
    propeller moment in either).  Linear elements converge like h^2, so the first two torsion
    modes meet 0.1 % at 40 elements (measured 6e-5, 5.8e-4)."""
    e = 0.042
    GJ, I = ((0.08, 0.04), (2e-3, 1.2e-3)) if taper else ((0.05, 0.05), (1.5e-3, 1.5e-3))
    b = blade([e, 1.0], 1.0, I, 0.01, GJ, 0.0)
    md = blade_modes(b, n_modes=9, n_elements=40)
    tors = md.frequencies[[k == "torsion" for k in md.kinds]][:2]

    def lin(a, c):
        return lambda r: a + (c - a) * (np.asarray(r) - e) / (1 - e)

    ref = torsion_frequencies(e, lin(*GJ), lin(*I), n_modes=2)
    np.testing.assert_allclose(tors, ref, rtol=1e-3)


# -- classification and normalization -------------------------------------------------------------
@pytest.mark.parametrize("xcg", [0.0, [0.01, -0.005, 0.02]], ids=["xcg=0", "xcg-coupled"])
def test_classification_and_node_counts(xcg):
    """Kinds follow the dominant kinetic energy: the first mode is 'rigid-flap' (no node outboard
    of the hinge), the n-th elastic flap mode has n nodes, the j-th torsion mode j - 1 nodes.
    Node positions are checked against sign changes of the cubic evaluate() on a fine grid: the
    model interpolates linearly between nodal values, which is accurate to O(h^2) (measured
    <= 5e-4 = 0.02 h for the fifth elastic mode), so the tolerance is 0.05 h (h = largest
    element); nodes must lie strictly inside (e, 1)."""
    b = realistic_blade(xcg)
    md = blade_modes(b, n_modes=9, n_elements=40)
    assert md.kinds[0] == "rigid-flap"
    assert set(md.kinds) <= {"rigid-flap", "flap", "torsion"}
    assert md.kinds.count("rigid-flap") == 1
    assert md.kinds.count("torsion") >= 2
    fine = np.linspace(b.hinge, 1.0, 4001)
    W, _, TH = md.evaluate(fine)
    n_flap = n_tors = 0
    for k, kind in enumerate(md.kinds):
        nodes = md.nodes_r[k]
        if kind == "torsion":
            assert nodes.size == n_tors
            n_tors += 1
            y = TH[:, k]
        else:
            assert nodes.size == n_flap
            n_flap += 1
            y = W[:, k]
        assert (md.flap_energy_fraction[k] >= 0.5) == (kind != "torsion")
        y = np.where(np.abs(y) < 1e-9, 0.0, y)[1:]
        s = np.sign(y)
        crossings = fine[1:][:-1][(s[:-1] * s[1:]) < 0]
        assert crossings.size == nodes.size
        h = np.max(np.diff(md.stations))
        np.testing.assert_allclose(crossings, nodes, rtol=0, atol=0.05 * h)
        assert np.all((nodes > b.hinge) & (nodes < 1.0))


@pytest.mark.parametrize("xcg", [0.0, [0.01, -0.005, 0.02]], ids=["xcg=0", "xcg-coupled"])
def test_normalization_dominant_motion_peaks_at_plus_one(xcg):
    """Flap modes: max |w| = 1 with w(tip) > 0, torsion modes: max |theta| = 1 with theta(tip) > 0;
    for these free-tip blades the peak is the tip, so the peak value is +1 (1e-12)."""
    md = blade_modes(realistic_blade(xcg), n_modes=9, n_elements=40)
    for k, kind in enumerate(md.kinds):
        y = md.nodal("theta" if kind == "torsion" else "w")[:, k]
        assert abs(np.max(np.abs(y)) - 1.0) < 1e-12
        assert abs(np.max(y) - 1.0) < 1e-12
        assert y[-1] > 0


@pytest.mark.parametrize("xcg", [0.0, [0.01, -0.005, 0.02]], ids=["xcg=0", "xcg-coupled"])
def test_modal_matrices(xcg):
    """M_LL is diagonal (M-orthogonal modes, off-diagonal < 1e-10 of the smallest diagonal), K_LL =
    diag(omega^2) M_LL equals the projection of the finite-element stiffness onto the shapes
    (1e-9 relative), and M_LL, M_L0, M_00 equal direct quadratures of the Eq. 2.4 kinetic energy
    with the interpolated shapes, int m (w_k - x theta_k)(w_l - x theta_l) + I theta_k theta_l,
    int (I + m x^2) theta_k - m x w_k and int (I + m x^2) (1e-10 relative)."""
    b = realistic_blade(xcg)
    md = blade_modes(b, n_modes=9, n_elements=40)
    d = np.diag(md.M_LL)
    assert np.all(d > 0)
    off = md.M_LL - np.diag(d)
    assert np.max(np.abs(off)) < 1e-10 * d.min()
    np.testing.assert_allclose(md.K_LL, np.diag(md.frequencies**2 * d), rtol=1e-12, atol=0)
    S = md.shapes[md.fe.free]
    K_proj = S.T @ md.fe.K @ S
    np.testing.assert_allclose(K_proj, md.K_LL, rtol=0, atol=1e-9 * np.abs(md.K_LL).max())

    def props(r):
        return (np.interp(r, b.r, p) for p in (b.mass, b.xcg, b.inertia))

    def energy(r):
        m, x, I = props(r)
        W, _, TH = md.evaluate(r)
        a = W - x[:, None] * TH
        return m[:, None, None] * a[:, :, None] * a[:, None, :] + I[:, None, None] * (
            TH[:, :, None] * TH[:, None, :]
        )

    def coupling(r):
        m, x, I = props(r)
        W, _, TH = md.evaluate(r)
        return (I + m * x**2)[:, None] * TH - (m * x)[:, None] * W

    cuts = md.stations
    np.testing.assert_allclose(
        md.M_LL, integrate(energy, b.hinge, 1.0, cuts), rtol=0, atol=1e-10 * d.max()
    )
    np.testing.assert_allclose(
        md.M_L0, integrate(coupling, b.hinge, 1.0, cuts), rtol=0, atol=1e-10 * np.abs(md.M_L0).max()
    )

    def pitch(r):
        m, x, I = props(r)
        return I + m * x**2

    assert abs(md.M_00 - integrate(pitch, b.hinge, 1.0, cuts)) < 1e-12 * md.M_00


def test_evaluate_interpolates_the_nodal_values():
    """evaluate(r) reproduces the nodal (w, w', theta) at the nodes and its w' is the derivative
    of its w (central differences, 1e-6 relative to max |w'|)."""
    md = blade_modes(realistic_blade([0.01, -0.005, 0.02]), n_modes=6, n_elements=30)
    W, S, TH = md.evaluate(md.stations)
    np.testing.assert_allclose(W, md.nodal("w"), atol=1e-14)
    np.testing.assert_allclose(S, md.nodal("slope"), atol=1e-12)
    np.testing.assert_allclose(TH, md.nodal("theta"), atol=1e-14)
    r = np.linspace(0.05, 0.99, 37)
    h = 1e-6
    Wp, _, _ = md.evaluate(r + h)
    Wm, _, _ = md.evaluate(r - h)
    _, S, _ = md.evaluate(r)
    np.testing.assert_allclose((Wp - Wm) / (2 * h), S, rtol=0, atol=1e-6 * np.abs(S).max())


def test_frequencies_independent_of_mesh_beyond_convergence():
    """Doubling 40 -> 80 elements: pure flap modes (x_cg = 0, Hermite h^4) below 12/rev change by
    < 1e-5 (measured 3e-8, 2e-8, 4e-7, 1.9e-6 for 1.03 ... 10.9/rev); torsion (linear, h^2) and,
    with x_cg coupling, every mode carrying twist converge like h^2: < 1e-3 for all eight modes
    (measured <= 4e-4, second torsion mode).  Kinds are unchanged."""
    for xcg, flap_tol in ((0.0, 1e-5), ([0.01, -0.005, 0.02], 1e-3)):
        b = realistic_blade(xcg)
        m40 = blade_modes(b, n_modes=8, n_elements=40)
        m80 = blade_modes(b, n_modes=8, n_elements=80)
        assert m40.kinds == m80.kinds
        flap = np.array([k != "torsion" for k in m40.kinds]) & (m40.frequencies < 12)
        rel = np.abs(m80.frequencies / m40.frequencies - 1)
        assert np.all(rel[flap] < flap_tol), rel
        assert np.all(rel < 1e-3), rel


@pytest.mark.parametrize("rotor", ["ch47-model", "h34"])
@pytest.mark.parametrize("n_elements", [12, 40])
def test_numpy_pencil_solver_matches_lapack_sygv(rotor, n_elements):
    """The numpy reduction of the pencil (M, K) (``_generalized_eigh``, which keeps
    scipy.linalg out of ``hhc modes``) against LAPACK's symmetric-definite solver through
    ``scipy.linalg.eigh`` on the built-in blades, the H-34's nearly rigid one (cond K ~ 1e14)
    included: the lowest eight frequencies to 1e-11 relative and the K-normalized vectors to
    1e-10 of their largest entry (round-off of cond K 1e14 times eps on 1/omega^2, under the
    square root)."""
    import scipy.linalg

    from hhc.models import load_rotor, nondimensional
    from hhc.models.fem import constrained_blade
    from hhc.models.modes import _generalized_eigh

    fe = constrained_blade(nondimensional(load_rotor(rotor)), n_elements, rotating=True)
    mu_ref, v_ref = scipy.linalg.eigh(fe.M, fe.K)
    mu, v = _generalized_eigh(fe.M, fe.K)
    k = 8
    np.testing.assert_allclose(np.sqrt(mu[-k:]), np.sqrt(mu_ref[-k:]), rtol=1e-11)
    sign = np.sign(np.sum(v[:, -k:] * v_ref[:, -k:], axis=0))
    scale = np.abs(v_ref[:, -k:]).max()
    np.testing.assert_allclose(v[:, -k:] * sign, v_ref[:, -k:], atol=1e-10 * scale)


def test_numpy_pencil_solver_rejects_indefinite_stiffness():
    """An indefinite K (a pencil with no real positive reduction) is a LinAlgError, which
    blade_modes reports as a ModelError; a NaN is a ValueError."""
    from hhc.models.modes import _generalized_eigh

    m = np.eye(2)
    with pytest.raises(np.linalg.LinAlgError):
        _generalized_eigh(m, np.diag([1.0, -1.0]))
    with pytest.raises(ValueError, match="NaN"):
        _generalized_eigh(m, np.array([[1.0, math.nan], [math.nan, 1.0]]))
