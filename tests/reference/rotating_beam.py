"""Independent spectral reference for rotating-blade flap and torsion frequencies.

This module is a *test oracle*: it is deliberately written from the governing
differential equations with a method unrelated to the Hermite-cubic finite
elements it is meant to check.  Nothing here imports ``hhc``.

Nondimensionalisation
---------------------
Lengths are divided by the rotor radius ``R`` (so ``r`` runs over ``[e, 1]``,
hinge/root offset to tip), time is measured in ``1/Omega`` so every frequency
``nu`` is in *per rev*.  ``EI``, ``GJ``, ``m`` and ``I`` are the correspondingly
nondimensional stiffness / mass distributions (e.g. ``EI/(m0 Omega^2 R^4)``).

Flap (out-of-plane bending) equation
------------------------------------
::

    d2/dr2 ( EI(r) w'' ) - d/dr ( T(r) w' ) - nu^2 m(r) w = 0,   e < r < 1
    T(r) = int_r^1 m(s) s ds          (centrifugal tension, Omega = 1)

``T = 0`` in the non-rotating case.  Boundary conditions:

* hinged (articulated) root, ``r = e``:  ``w = 0``, ``EI w'' = 0``
* clamped (cantilever) root, ``r = e``: ``w = 0``, ``w' = 0``
* free tip, ``r = 1``: ``EI w'' = 0`` and ``(EI w'')' - T w' = 0``
  (``T(1) = 0``, so the latter is the zero-shear condition).

Torsion equation (clamped root, free tip)
-----------------------------------------
::

    (GJ(r) theta')' + nu^2 I(r) theta = 0,   theta(e) = 0,   GJ theta'(1) = 0

Method
------
Chebyshev spectral collocation in *integral* (highest-derivative) form,
Greengard / Mai-Duy style.  For the flap problem the unknowns are the values of
``u = w''''`` at the ``n + 1`` Chebyshev-Gauss-Lobatto points (mapped affinely
onto ``[e, 1]``) plus the four root Taylor coefficients of ``w``::

    w(r) = (J^4 u)(r) + c0 + c1 (r-e) + c2 (r-e)^2 + c3 (r-e)^3

where ``J`` is exact integration (from ``r = e``) of the Chebyshev interpolant
of ``u``, carried out in Chebyshev-coefficient space.  ``w, w', w'', w'''`` are
therefore obtained through O(1)-norm integration matrices instead of
ill-conditioned O(n^8) fourth-derivative matrices; this is what keeps the
eigenvalues accurate to ~1e-12 at any ``n`` (a first version with classical
Chebyshev differentiation matrices lost accuracy like ``n^5 eps`` and produced
spurious complex modes at ``n = 80``).

The PDE is applied in expanded form
``(EI w'')'' - (T w')' = EI w'''' + 2 EI' w''' + EI'' w'' - T w'' - T' w'``
and collocated at *all* ``n + 1`` nodes; ``T' = -m r`` is used analytically,
``T = m (1 - r^2)/2`` for uniform mass, otherwise the exact integral of a
Chebyshev interpolant of ``m(s) s``; ``EI', EI''`` are exact zeros for uniform
``EI`` and otherwise analytic derivatives of a Chebyshev interpolant of ``EI``.
The four boundary conditions are appended as extra rows, giving a square
pencil ``A z = nu^2 B z`` (``B`` has zero BC rows -> 4 infinite eigenvalues,
discarded) that is solved by QZ (LAPACK ``ggev`` via ``scipy.linalg.eig``).
Torsion is the same with ``u = theta''`` and two Taylor coefficients.

Accuracy (demonstrated in ``tests/test_reference_beam.py``)
----------------------------------------------------------
For smooth (analytic) ``EI``, ``m``, ``GJ``, ``I`` the error decays
geometrically with ``n`` and saturates at ~1e-13..1e-11 relative (round-off).
Demonstrated with the defaults (``n = 80`` flap, ``n = 60`` torsion):

* non-rotating uniform cantilever ``beta_n L`` (n = 1..4): < 1e-11 relative;
* hinged, ``e = 0``: rigid mode ``nu = 1`` to < 1e-12 for any EI, m (uniform
  or not) -- ``w = r`` is an exact eigenfunction;
* hinged, ``e > 0``: first mode ``<=`` rigid value and the exact 1/EI
  perturbation coefficient is reproduced (see ``flap_frequencies``);
* string limit (``EI = 1e-9``, ``n = 160``): ``nu^2 = k(2k-1)`` to < 1e-6;
* ``n = 40`` vs ``n = 80``: < 1e-10 relative;
* torsion, uniform and an exact non-uniform case: < 1e-12 relative.

Spectral accuracy is lost for non-smooth (e.g. piecewise-constant) properties;
this reference is intended for smooth distributions only.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.linalg as sla
from numpy.polynomial import chebyshev as npcheb

__all__ = [
    "cheb_points",
    "flap_frequencies",
    "torsion_frequencies",
]

Profile = float | Callable[[np.ndarray], np.ndarray]


# --------------------------------------------------------------------------- #
# Chebyshev machinery
# --------------------------------------------------------------------------- #
def cheb_points(n: int) -> np.ndarray:
    """Chebyshev-Gauss-Lobatto points ``cos(pi j/n)``, j = 0..n (descending, +1 -> -1).

    Computed as ``sin(pi (n - 2j) / (2n))``, which is exactly antisymmetric.
    """
    return np.sin(np.pi * np.arange(n, -n - 1, -2) / (2.0 * n))


class _IntegralBasis:
    """Represent ``w`` through its ``p``-th derivative ``u`` plus a Taylor polynomial.

    On ``r in [e, 1]`` (``x = 2 (r - e)/L - 1``, ``L = 1 - e``)::

        w(r) = (J^p u)(r) + sum_{k<p} c_k (r - e)^k

    where ``u`` is the degree-``n`` interpolant of its values at the ``n + 1``
    Chebyshev-Gauss-Lobatto nodes and ``J`` is exact integration from the root
    ``r = e`` (done in Chebyshev-coefficient space).  ``node[j]`` / ``tip[j]``
    / ``root[j]`` are matrices/rows mapping the unknown vector
    ``z = [u_0..u_n, c_0..c_{p-1}]`` to ``w^(j)`` at the nodes / at ``r = 1`` /
    at ``r = e``.  Every derivative up to order ``p`` is thus evaluated exactly
    for the discrete polynomial ``w`` (degree ``n + p``), and all matrices
    involved have O(1) norm (integration instead of differentiation).
    """

    def __init__(self, n: int, ebar: float, p: int):
        self.n, self.p = n, p
        L = 1.0 - ebar
        self.x = cheb_points(n)
        self.r = ebar + 0.5 * L * (self.x + 1.0)
        rho = self.r - ebar
        vinv = np.linalg.inv(npcheb.chebvander(self.x, n))  # nodal -> coefficients
        eye = np.eye(n + 1)
        nz = n + 1 + p
        self.node, self.tip, self.root = [], [], []
        for j in range(p + 1):  # derivative order of w
            k = p - j  # number of integrations applied to u
            if k == 0:
                Q = eye
            else:
                Q = npcheb.chebint(eye, m=k, lbnd=-1.0, scl=0.5 * L, axis=0)
            Qv = Q @ vinv  # (n+1+k, n+1): coefficients of J^k u
            Nd = np.zeros((n + 1, nz))
            Tp = np.zeros(nz)
            Rt = np.zeros(nz)
            Nd[:, : n + 1] = npcheb.chebvander(self.x, n + k) @ Qv
            Tp[: n + 1] = np.ones(n + 1 + k) @ Qv  # T_k(1) = 1
            if k == 0:
                Rt[n] = 1.0  # node n is x = -1 (the root)
            for q in range(j, p):  # d^j/dr^j (r-e)^q
                fac = float(np.prod(np.arange(q - j + 1, q + 1)))
                Nd[:, n + 1 + q] = fac * rho ** (q - j)
                Tp[n + 1 + q] = fac * L ** (q - j)
                Rt[n + 1 + q] = fac if q == j else 0.0
            self.node.append(Nd)
            self.tip.append(Tp)
            self.root.append(Rt)


def _sample(prop: Profile, r: np.ndarray, name: str) -> np.ndarray:
    """Evaluate a constant or a callable property at the nodes ``r``."""
    if callable(prop):
        try:
            vals = np.asarray(prop(r), dtype=float)
        except (TypeError, ValueError):  # non-vectorised callable (math.* on an array)
            vals = np.array([float(prop(float(ri))) for ri in r])
        vals = np.broadcast_to(vals, r.shape).astype(float)
    else:
        vals = np.full(r.shape, float(prop))
    if not np.all(np.isfinite(vals)) or np.any(vals <= 0.0):
        raise ValueError(f"{name} must be finite and strictly positive on [e, 1]")
    return vals


def _tension(mass: Profile, ebar: float, r: np.ndarray, n: int) -> np.ndarray:
    """Centrifugal tension T(r) = int_r^1 m(s) s ds (Omega = 1)."""
    if not callable(mass):
        return float(mass) * (1.0 - r**2) / 2.0
    deg = max(n, 64)

    def f(s):
        return _sample(mass, np.asarray(s, dtype=float), "mass") * s

    F = npcheb.Chebyshev.interpolate(f, deg, domain=[ebar, 1.0]).integ()
    return F(1.0) - F(r)


def _smooth_derivs(prop: Profile, ebar: float, r: np.ndarray, n: int, name: str, nder: int):
    """Values and first ``nder`` derivatives of a property at ``r``.

    Constants give exact zeros; callables are interpolated by a Chebyshev
    polynomial of degree ``max(n, 64)`` on ``[e, 1]`` which is differentiated
    analytically (spectrally accurate for smooth properties).
    """
    vals = _sample(prop, r, name)
    if not callable(prop):
        return [vals] + [np.zeros_like(r) for _ in range(nder)]
    P = npcheb.Chebyshev.interpolate(
        lambda s: _sample(prop, np.asarray(s, dtype=float), name), max(n, 64), domain=[ebar, 1.0]
    )
    return [vals] + [P.deriv(k)(r) for k in range(1, nder + 1)]


def _lowest(A: np.ndarray, B: np.ndarray, n_modes: int) -> np.ndarray:
    """Lowest ``n_modes`` finite eigenvalues nu^2 of the pencil ``A z = nu^2 B z`` -> nu.

    ``B`` has zero rows for the boundary conditions, which produce infinite
    eigenvalues; these are discarded.  The QZ algorithm (LAPACK ggev) is used.
    """
    alpha, beta = sla.eig(A, B, right=False, homogeneous_eigvals=True)
    finite = np.abs(beta) > 1e-12 * np.abs(alpha)
    lam = alpha[finite] / beta[finite]
    lam = lam[np.argsort(lam.real)]
    if n_modes > lam.size:
        raise ValueError("n_modes exceeds the number of discrete modes; increase n")
    low = lam[:n_modes]
    scale = max(1.0, float(np.max(np.abs(low))))
    if np.any(np.abs(low.imag) > 1e-8 * scale):
        raise RuntimeError(f"complex eigenvalues among the lowest modes ({low}); increase n")
    lr = low.real
    if np.any(lr < -1e-8 * scale):
        raise RuntimeError(f"negative eigenvalue nu^2 found: {lr}")
    return np.sqrt(np.clip(lr, 0.0, None))


# --------------------------------------------------------------------------- #
# Public API
# --------------------------------------------------------------------------- #
def flap_frequencies(
    ebar: float,
    ei: Profile,
    mass: Profile = 1.0,
    n_modes: int = 4,
    root: str = "hinged",
    rotating: bool = True,
    n: int = 80,
) -> np.ndarray:
    """Flap (out-of-plane bending) natural frequencies of a rotating blade.

    Solves, on ``e = ebar <= r <= 1`` (radius-normalised, time in ``1/Omega``)::

        (EI w'')'' - (T w')' - nu^2 m w = 0,   T(r) = int_r^1 m(s) s ds

    (``T = 0`` if ``rotating=False``) with

    * ``root="hinged"``:  ``w(e) = 0``, ``EI w''(e) = 0``
    * ``root="clamped"``: ``w(e) = 0``, ``w'(e) = 0``
    * free tip: ``EI w''(1) = 0``, ``(EI w'')'(1) - T(1) w'(1) = 0``.

    Parameters
    ----------
    ebar : hinge (hinged) or root-clamp (clamped) offset, ``0 <= ebar < 1``.
    ei, mass : nondimensional bending stiffness and mass per length; constants
        for a uniform blade or vectorised callables ``f(r)`` (smooth, > 0).
    n_modes : number of frequencies returned.
    root : ``"hinged"`` (articulated) or ``"clamped"`` (cantilever/hingeless).
    rotating : include centrifugal stiffening (``Omega = 1``) or not.
    n : Chebyshev degree of ``w''''`` (``n + 1`` collocation points).

    Returns
    -------
    nu : ``(n_modes,)`` ascending frequencies in per rev.  For a hinged root the
        first entry is the (quasi-)rigid flap mode: exactly ``1`` for
        ``ebar = 0`` (``w = r`` is then an exact eigenfunction for any EI, m),
        ``0`` when non-rotating, and for ``ebar > 0`` slightly *below* the
        rigid-blade value ``sqrt(int m r (r-e) / int m (r-e)^2)`` (that value
        is the Rayleigh quotient of ``w = r - e``, which is not an exact
        eigenfunction when ``e > 0``) and tending to it as ``EI -> inf``.

    Method / accuracy
    -----------------
    Chebyshev collocation in integral form: the unknowns are ``w''''`` at the
    ``n + 1`` Gauss-Lobatto nodes plus the Taylor coefficients
    ``w(e), w'(e), w''(e)/2, w'''(e)/6``; the PDE (expanded as
    ``EI w'''' + 2 EI' w''' + EI'' w'' - T w'' - T' w'``, ``T' = -m r``) is
    collocated at all nodes and the four BCs are appended as extra rows, giving
    a pencil solved by QZ.  With ``n = 80`` the first 4 frequencies are
    accurate to ~1e-12 relative for smooth properties (tested: cantilever
    ``beta L`` < 1e-11, ``n=40`` vs ``n=80`` < 1e-11).  Very small ``EI``
    (string limit) gives a tip boundary layer of width ~``EI^(1/3)``;
    ``EI >= 1e-8`` is resolved by ``n = 80``.
    """
    if not 0.0 <= ebar < 1.0:
        raise ValueError("ebar must satisfy 0 <= ebar < 1")
    if root not in ("hinged", "clamped"):
        raise ValueError("root must be 'hinged' or 'clamped'")
    if n < 8:
        raise ValueError("n must be >= 8")

    bas = _IntegralBasis(n, ebar, 4)
    r = bas.r
    EI, dEI, ddEI = _smooth_derivs(ei, ebar, r, n, "ei", 2)
    m = _sample(mass, r, "mass")
    if rotating:
        Tn = _tension(mass, ebar, r, n)
        dT = -m * r
    else:
        Tn = np.zeros_like(r)
        dT = np.zeros_like(r)
    T_tip = 0.0  # T(1) = 0 identically (rotating or not)
    W = bas.node
    A_pde = (
        EI[:, None] * W[4]
        + 2.0 * dEI[:, None] * W[3]
        + ddEI[:, None] * W[2]
        - Tn[:, None] * W[2]
        - dT[:, None] * W[1]
    )
    B_pde = m[:, None] * W[0]
    EI1, dEI1 = EI[0], dEI[0]  # node 0 is the tip r = 1
    bc = [
        EI1 * bas.tip[2],  # EI w''(1) = 0
        EI1 * bas.tip[3] + dEI1 * bas.tip[2] - T_tip * bas.tip[1],  # (EI w'')' - T w' = 0
        bas.root[0],  # w(e) = 0
        bas.root[2] if root == "hinged" else bas.root[1],  # w''(e) = 0  |  w'(e) = 0
    ]
    A = np.vstack([A_pde, np.vstack(bc)])
    B = np.vstack([B_pde, np.zeros((4, B_pde.shape[1]))])
    return _lowest(A, B, n_modes)


def torsion_frequencies(
    ebar: float,
    gj: Profile,
    inertia: Profile,
    n_modes: int = 3,
    n: int = 60,
) -> np.ndarray:
    """Torsion natural frequencies of a clamped-free blade (per rev).

    Solves ``(GJ theta')' + nu^2 I theta = 0`` on ``[ebar, 1]`` with
    ``theta(ebar) = 0`` and ``GJ theta'(1) = 0``.  No propeller-moment term is
    included (for a uniform blade that term would add ``1`` to ``nu^2``).
    ``gj`` and ``inertia`` are constants or smooth positive callables of ``r``.

    Uniform exact solution: ``nu_k = (2k-1) pi/2 * sqrt(GJ/I) / (1 - ebar)``.

    Method: Chebyshev collocation in integral form (unknowns ``theta''`` at the
    ``n + 1`` Gauss-Lobatto nodes plus ``theta(e), theta'(e)``), PDE expanded as
    ``GJ theta'' + GJ' theta'`` and collocated at all nodes, the two BCs
    appended as rows, pencil solved by QZ.  Accuracy with ``n = 60``: ~1e-13
    relative for the first 3 modes (tested against the uniform closed form and
    an exact non-uniform solution).
    """
    if not 0.0 <= ebar < 1.0:
        raise ValueError("ebar must satisfy 0 <= ebar < 1")
    if n < 4:
        raise ValueError("n must be >= 4")
    bas = _IntegralBasis(n, ebar, 2)
    r = bas.r
    GJ, dGJ = _smooth_derivs(gj, ebar, r, n, "gj", 1)
    Ip = _sample(inertia, r, "inertia")
    A_pde = -(GJ[:, None] * bas.node[2] + dGJ[:, None] * bas.node[1])
    B_pde = Ip[:, None] * bas.node[0]
    A = np.vstack([A_pde, bas.tip[1], bas.root[0]])  # theta'(1) = 0, theta(e) = 0
    B = np.vstack([B_pde, np.zeros((2, B_pde.shape[1]))])
    return _lowest(A, B, n_modes)
