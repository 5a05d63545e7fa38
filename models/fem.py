"""Finite-element blade model, thesis Section 2.3 (Eqs. 2.3-2.13).

Each element carries torsion theta (linear shape functions) and flap bending w (Hermite
cubics); nodal degrees of freedom are ordered node by node as ``[theta_i, w_i, w'_i]``.
Properties are linear within an element (element boundaries include every table station),
the centrifugal tension T(r) = int_r^1 m s ds is the exact cubic that follows from the
linear mass, and every element integral is evaluated with 5-point Gauss-Legendre quadrature,
which is exact for the polynomial integrands (degree <= 9; the highest here is 7, m L_w L_w^T
and T L_w' L_w'^T).

Everything is nondimensional (lengths / R, time * Omega, energies / (I_b Omega^2)); see
:class:`hhc.models.properties.NondimensionalBlade`.

Sign of the flap-torsion inertial coupling: the kinetic energy of Eq. 2.4,
1/2 int m (w_dot - x_cg theta_dot)^2, gives the cross term **-m x_cg** L_theta L_w^T (a cg aft of
the pitch axis moves down when the section pitches nose up), consistent with the shear force of
Eq. 2.59 and the structural integral m*_a of App. A.2.  Eqs. 2.11/2.13 and the thesis's element
routine print +m x_cg; we follow the energy (documented decision, see README).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hhc._limits import check_memory
from hhc._validation import check_int
from hhc.errors import ModelError, RotorInputError

from .properties import NondimensionalBlade

__all__ = [
    "DOF_PER_NODE",
    "BladeFE",
    "Mesh",
    "assemble",
    "centrifugal_tension",
    "constrained_blade",
    "element_matrices",
    "make_mesh",
    "shape_functions",
]

DOF_PER_NODE = 3  # theta, w, w'
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(5)
GAUSS_X = 0.5 * (_GAUSS_X + 1.0)  # on [0, 1]
GAUSS_W = 0.5 * _GAUSS_W


@dataclass(frozen=True)
class Mesh:
    """Element nodes r/R (hinge to tip) and nondimensional properties at the nodes.

    Properties are in the units of :class:`~hhc.models.properties.NondimensionalBlade`
    (normalized by R, Omega, I_b) and linear within each element.

    Parameters
    ----------
    nodes : numpy.ndarray, shape (E + 1,)
        Node stations r/R, increasing from the hinge to the tip; every table station is a node.
    mass : numpy.ndarray, shape (E + 1,)
        Mass per length m R^3 / I_b at the nodes.
    inertia : numpy.ndarray, shape (E + 1,)
        Sectional polar inertia about the cg, I_cg R / I_b.
    EI : numpy.ndarray, shape (E + 1,)
        Flap bending stiffness EI / (I_b R Omega^2).
    GJ : numpy.ndarray, shape (E + 1,)
        Torsional stiffness GJ / (I_b R Omega^2).
    xcg : numpy.ndarray, shape (E + 1,)
        Chordwise cg offset x_cg / R, positive aft of the pitch axis.
    tension : numpy.ndarray, shape (E + 1,)
        Centrifugal tension T(r) = int_r^1 m s ds at the nodes (exact, nondimensional with
        Omega = 1); zeros for a non-rotating blade.
    rotating : bool, optional
        False: no centrifugal tension (non-rotating blade, T = 0).
    complete_torsion : bool, optional
        True adds the torsion terms the thesis leaves out (``[rotor] torsion_terms =
        "complete"``): the propeller moment and the centrifugal half of the cg-offset coupling
        (see :func:`element_matrices`).
    """

    nodes: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    EI: np.ndarray
    GJ: np.ndarray
    xcg: np.ndarray
    tension: np.ndarray  # T at the nodes (exact)
    rotating: bool = True  # False: no centrifugal tension (non-rotating blade, T = 0)
    complete_torsion: bool = False  # True: propeller moment and centrifugal cg coupling

    @property
    def n_elements(self) -> int:
        return self.nodes.size - 1


def make_mesh(blade: NondimensionalBlade, n_elements: int = 40, *, rotating: bool = True) -> Mesh:
    """The finite-element mesh of a blade: nodes and nodal properties.

    Nodes: every table station, with each interval subdivided so that the blade has at
    least ``n_elements`` elements of roughly equal length.

    Parameters
    ----------
    blade : NondimensionalBlade
        The blade in nondimensional form (:func:`hhc.models.properties.nondimensional`).
    n_elements : int, optional
        Minimum number of elements, >= 2 (more when the table stations require it).
    rotating : bool, optional
        False gives the non-rotating blade (centrifugal tension T = 0), used by the cantilever
        checks of the tests.

    Returns
    -------
    Mesh
        Nodes r/R and the blade properties interpolated linearly to them.

    Raises
    ------
    RotorInputError
        If ``n_elements`` is not an integer >= 2.
    """
    n_elements = check_int("n_elements", n_elements, 2, error=RotorInputError)
    r = blade.r
    # dense mass, stiffness and eigenvector matrices of the (DOF_PER_NODE (elements + 1))^2
    # problem and the solver's workspace: about 8 of them
    n_dof = DOF_PER_NODE * (int(n_elements) + r.size + 1)
    check_memory(
        8.0 * 8 * float(n_dof) ** 2,
        f"a finite-element mesh of {n_elements} elements ({n_dof} degrees of freedom)",
        "use fewer elements (the default 40 converges the low modes to 1e-6)",
    )
    span = r[-1] - r[0]
    counts = np.maximum(1, np.ceil(np.diff(r) / span * n_elements - 1e-9).astype(int))
    pieces = [
        np.linspace(a, b, c, endpoint=False) for a, b, c in zip(r[:-1], r[1:], counts, strict=True)
    ]
    nodes = np.concatenate([*pieces, r[-1:]])

    def at(v: np.ndarray) -> np.ndarray:
        return np.interp(nodes, r, v)

    mass = at(blade.mass)
    return Mesh(
        nodes=nodes,
        mass=mass,
        inertia=at(blade.inertia),
        EI=at(blade.EI),
        GJ=at(blade.GJ),
        xcg=at(blade.xcg),
        tension=centrifugal_tension(nodes, mass, nodes) if rotating else np.zeros_like(nodes),
        rotating=bool(rotating),
        complete_torsion=bool(blade.complete_torsion),
    )


def centrifugal_tension(nodes: np.ndarray, mass: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Centrifugal tension T(r) = int_r^1 m(s) s ds (nondimensional, Omega = 1).

    Exact for mass linear between nodes (the integrand is a quadratic within each element).

    Parameters
    ----------
    nodes : numpy.ndarray, shape (E + 1,)
        Node stations r/R, increasing, the last one the tip.
    mass : numpy.ndarray, shape (E + 1,)
        Mass per length at the nodes (m R^3 / I_b), linear in between.
    r : array_like
        Stations r/R at which to evaluate T, within ``[nodes[0], nodes[-1]]``.

    Returns
    -------
    numpy.ndarray
        T at ``r`` (shape of ``r``), in units of I_b Omega^2 / R.
    """
    r = np.asarray(r, dtype=float)
    a, b = nodes[:-1], nodes[1:]
    slope = (mass[1:] - mass[:-1]) / (b - a)
    c0 = mass[:-1] - slope * a  # m(s) = c0 + slope s on the element

    def prim(s, i):  # antiderivative of (c0 + slope s) s
        return c0[i] * s**2 / 2.0 + slope[i] * s**3 / 3.0

    idx = np.arange(a.size)
    full = prim(b, idx) - prim(a, idx)
    outboard = np.concatenate([np.cumsum(full[::-1])[::-1][1:], [0.0]])  # int from b_i to tip
    e = np.clip(np.searchsorted(nodes, r, side="right") - 1, 0, a.size - 1)
    return outboard[e] + prim(b[e], e) - prim(r, e)


def shape_functions(xt: np.ndarray, h: np.ndarray):
    """Thesis Eq. 2.7 shape functions at local coordinates ``xt`` = x/h for element lengths h.

    Torsion theta uses linear shape functions, flap bending w Hermite cubics.

    Parameters
    ----------
    xt : array_like, shape (G,)
        Local coordinates x/h in [0, 1] along an element (e.g. the Gauss points).
    h : array_like, shape (E,)
        Element lengths (r/R).

    Returns
    -------
    N_theta, dN_theta, N_w, dN_w, ddN_w : numpy.ndarray, shape (E, G, 6)
        Shape functions and their derivatives with respect to r, in the local DOF order
        [theta_a, w_a, w'_a, theta_b, w_b, w'_b].
    """
    xt = np.asarray(xt)[None, :]
    h = np.asarray(h)[:, None]
    one = np.ones_like(xt * h)
    zero = np.zeros_like(one)
    Nt = np.stack([1 - xt + zero, zero, zero, xt + zero, zero, zero], axis=-1)
    dNt = np.stack([-one / h, zero, zero, one / h, zero, zero], axis=-1)
    Nw = np.stack(
        [
            zero,
            1 - 3 * xt**2 + 2 * xt**3 + zero,
            h * (xt - 2 * xt**2 + xt**3),
            zero,
            3 * xt**2 - 2 * xt**3 + zero,
            h * (-(xt**2) + xt**3),
        ],
        axis=-1,
    )
    dNw = np.stack(
        [
            zero,
            (-6 * xt + 6 * xt**2) / h,
            1 - 4 * xt + 3 * xt**2 + zero,
            zero,
            (6 * xt - 6 * xt**2) / h,
            -2 * xt + 3 * xt**2 + zero,
        ],
        axis=-1,
    )
    ddNw = np.stack(
        [
            zero,
            (-6 + 12 * xt) / h**2,
            (-4 + 6 * xt) / h,
            zero,
            (6 - 12 * xt) / h**2,
            (-2 + 6 * xt) / h,
        ],
        axis=-1,
    )
    return Nt, dNt, Nw, dNw, ddNw


def element_matrices(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """Element stiffness and mass matrices K_i, M_i (thesis Eqs. 2.12, 2.13), shape (E, 6, 6).

    ::

        K_i = int GJ L_theta' L_theta'^T + EI L_w'' L_w''^T + T L_w' L_w'^T
        M_i = int (I_cg + m x_cg^2) L_theta L_theta^T - m x_cg (L_theta L_w^T + L_w L_theta^T)
                  + m L_w L_w^T

    With ``mesh.complete_torsion`` (``[rotor] torsion_terms = "complete"``) the rotating
    blade's stiffness gains the two centrifugal torsion terms the thesis leaves out, both from
    the potential energy of the centrifugal field, -1/2 Omega^2 int (distance from the shaft)^2
    dm, of a thin section (all mass on the chord line)::

        K_i += int (I_cg + m x_cg^2) L_theta L_theta^T                      (propeller moment)
             - int m r x_cg (L_theta L_w'^T + L_w' L_theta^T)        (centrifugal cg coupling)

    The first is the propeller moment Omega^2 (I_flapwise - I_chordwise) theta ~ Omega^2 I_theta
    theta about the pitch axis (the chordwise mass pulled back into the rotor plane); the
    second is the radial centrifugal force m Omega^2 r acting at the chordwise cg offset of a
    flapped section (the cg of a pitched section moves out radially by x_cg theta w'), the
    centrifugal half of Johnson's "beta'' + beta" pitch-flap inertia coupling whose inertial
    half, -m x_cg w'', the mass matrix carries.  With both, a rigid flapping of a blade hinged at
    the shaft (w = r beta) is an exact 1/rev mode whatever x_cg (tests/test_torsion_terms.py).

    Parameters
    ----------
    mesh : Mesh
        The blade mesh (nondimensional properties at the nodes).

    Returns
    -------
    K, M : numpy.ndarray, shape (E, 6, 6)
        Element stiffness and mass matrices in the local DOF order
        [theta_a, w_a, w'_a, theta_b, w_b, w'_b] (nondimensional).
    """
    a, b = mesh.nodes[:-1], mesh.nodes[1:]
    h = b - a
    xt = GAUSS_X
    r = a[:, None] + h[:, None] * xt[None, :]

    def lin(v):  # property linear on each element, at the Gauss points
        return v[:-1, None] + (v[1:] - v[:-1])[:, None] * xt[None, :]

    m, inertia, EI, GJ, x = (lin(v) for v in (mesh.mass, mesh.inertia, mesh.EI, mesh.GJ, mesh.xcg))
    T = centrifugal_tension(mesh.nodes, mesh.mass, r.ravel()).reshape(r.shape)
    if not mesh.rotating:  # non-rotating blade: no centrifugal stiffening
        T = np.zeros_like(T)
    Nt, dNt, Nw, dNw, ddNw = shape_functions(xt, h)
    wq = GAUSS_W[None, :] * h[:, None]  # (E, G)

    def quad(coef, P, Q):
        return np.einsum("eg,egi,egj->eij", wq * coef, P, Q)

    K = quad(GJ, dNt, dNt) + quad(EI, ddNw, ddNw) + quad(T, dNw, dNw)
    if mesh.rotating and mesh.complete_torsion:
        centrifugal = quad(m * r * x, Nt, dNw)
        K = K + quad(inertia + m * x**2, Nt, Nt) - centrifugal - np.swapaxes(centrifugal, 1, 2)
    cross = quad(m * x, Nt, Nw)
    M = quad(inertia + m * x**2, Nt, Nt) - cross - np.swapaxes(cross, 1, 2) + quad(m, Nw, Nw)
    return K, M


def assemble(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """Global K_w, M_w of size 3(N_e + 1) (thesis Fig. 2-4: overlapping 3x3 node blocks).

    Parameters
    ----------
    mesh : Mesh
        The blade mesh with N_e elements.

    Returns
    -------
    K, M : numpy.ndarray, shape (3 (N_e + 1), 3 (N_e + 1))
        Unconstrained global stiffness and mass matrices, DOFs node by node
        ``[theta_i, w_i, w'_i]``.
    """
    Ke, Me = element_matrices(mesh)
    n = DOF_PER_NODE * (mesh.n_elements + 1)
    idx = DOF_PER_NODE * np.arange(mesh.n_elements)[:, None] + np.arange(6)[None, :]
    rows = np.broadcast_to(idx[:, :, None], Ke.shape).ravel()
    cols = np.broadcast_to(idx[:, None, :], Ke.shape).ravel()
    K = np.zeros(n * n)
    M = np.zeros(n * n)
    flat = rows * n + cols
    np.add.at(K, flat, Ke.ravel())
    np.add.at(M, flat, Me.ravel())
    return K.reshape(n, n), M.reshape(n, n)


@dataclass(frozen=True)
class BladeFE:
    """The constrained finite-element blade: K, M on the free DOFs and the map back.

    Parameters
    ----------
    mesh : Mesh
        The mesh the matrices were assembled on.
    K : numpy.ndarray, shape (n_free, n_free)
        Stiffness matrix on the free DOFs (including the pitch-link spring).
    M : numpy.ndarray, shape (n_free, n_free)
        Mass matrix on the free DOFs.
    free : numpy.ndarray of int, shape (n_free,)
        Indices of the free DOFs in the full 3(N_e+1) vector.
    n_full : int
        Size 3(N_e + 1) of the unconstrained DOF vector.
    root_clamped : bool
        True for a rigid pitch link (root torsion theta_1 removed).
    M_full : numpy.ndarray, shape (n_full, n_full)
        Unconstrained mass matrix (q0 moves the root theta too).
    K_full : numpy.ndarray, shape (n_full, n_full)
        Unconstrained blade stiffness matrix without the pitch-link spring (its product with
        the rigid-pitch mode q0 is zero with the thesis's torsion terms and the propeller /
        centrifugal cg stiffness of a rigid pitch rotation with the complete ones).
    """

    mesh: Mesh
    K: np.ndarray
    M: np.ndarray
    free: np.ndarray  # indices of the free DOFs in the full 3(N_e+1) vector
    n_full: int
    root_clamped: bool
    M_full: np.ndarray  # unconstrained mass matrix (q0 moves the root theta too)
    K_full: np.ndarray  # unconstrained stiffness, no pitch-link spring


def constrained_blade(
    blade: NondimensionalBlade, n_elements: int = 40, *, rotating: bool = True
) -> BladeFE:
    """Assemble the blade and apply the root conditions (thesis Sec. 2.3 and App. D).

    * w = 0 at the hinge (the flap hinge carries no moment, so w' stays free);
    * root torsion restrained by the pitch link: a spring k_theta acting on
      cos(delta3) theta_1 + sin(delta3) w'_1 (the pitch-link stretch, pitch-flap coupling
      delta3), or theta_1 = 0 for a rigid link.  The thesis listing adds the spring at the
      reduced indices [3 5], which after deleting w_1 are theta and w' of the *second* node;
      the pitch link acts at the root, so we apply it to the root node's theta_1 and w'_1
      (documented decision).

    Parameters
    ----------
    blade : NondimensionalBlade
        The blade in nondimensional form.
    n_elements : int, optional
        Minimum number of finite elements (see :func:`make_mesh`).
    rotating : bool, optional
        False drops the centrifugal tension (non-rotating blade).

    Returns
    -------
    BladeFE
        The constrained matrices, the mesh and the free-DOF map.

    Raises
    ------
    RotorInputError
        If ``n_elements`` is invalid.
    ModelError
        If the assembled matrices contain non-finite entries.
    """
    mesh = make_mesh(blade, n_elements, rotating=rotating)
    K, M = assemble(mesh)
    M_full = M.copy()
    K_full = K.copy()
    n = K.shape[0]
    clamped = not np.isfinite(blade.k_theta)
    if not clamped:
        d = np.array([np.cos(blade.delta3), np.sin(blade.delta3)])
        K[np.ix_([0, 2], [0, 2])] += blade.k_theta * np.outer(d, d)
    removed = [1] + ([0] if clamped else [])
    keep = np.ones(n, dtype=bool)
    keep[removed] = False
    free = np.flatnonzero(keep)  # (np.setdiff1d would import numpy.ma at start-up)
    Kf = K[np.ix_(free, free)]
    Mf = M[np.ix_(free, free)]
    if not np.all(np.isfinite(Kf)) or not np.all(np.isfinite(Mf)):
        raise ModelError("finite-element matrices contain non-finite entries")
    return BladeFE(
        mesh=mesh,
        K=Kf,
        M=Mf,
        free=free,
        n_full=n,
        root_clamped=clamped,
        M_full=M_full,
        K_full=K_full,
    )
