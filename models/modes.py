"""Rotating in-vacuo blade modes, the rigid-pitch mode q0 and the modal reduction
(thesis Eqs. 2.2, 2.14-2.20).

The generalized eigenproblem K q = omega^2 M q (Eq. 2.2) of the constrained finite-element
blade is solved for the lowest ``n_modes`` by reduction through the Cholesky factor of K
(:func:`_generalized_eigh`, numpy only).  Frequencies are per rev
(the model is nondimensional in time).  Each mode is scaled so that its dominant motion peaks
at +1: tip-positive flap deflection w/R for flap modes, tip-positive twist (rad) for torsion
modes; the generalized masses M_LL are then diagonal but not unity.

Classification uses kinetic-energy fractions: a mode whose flap kinetic energy exceeds its
torsion kinetic energy is a flap mode, ``rigid-flap`` when its deflection has no node outboard
of the hinge, ``flap`` otherwise; the others are ``torsion``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hhc._validation import check_int
from hhc.errors import ModelError, RotorInputError

from .fem import DOF_PER_NODE, BladeFE, constrained_blade
from .properties import NondimensionalBlade

__all__ = [
    "KINDS",
    "BladeModes",
    "blade_modes",
]

KINDS = ("rigid-flap", "flap", "torsion")


@dataclass(frozen=True)
class BladeModes:
    """Blade modes and the reduced structural matrices of thesis Eq. 2.19.

    Attributes
    ----------
    fe : BladeFE
        The constrained finite-element blade the modes were solved on.
    frequencies : (n_modes,) rotating natural frequencies omega_k / Omega [per rev]
    kinds : mode kinds, one of ``KINDS``
    shapes : (3 (N_e + 1), n_modes) nodal vectors [theta_i, w_i, w'_i] per node (w in units of R)
    q0 : (3 (N_e + 1),) rigid-pitch mode (theta = 1 rad everywhere, w = w' = 0)
    M_LL, K_LL : (n_modes, n_modes) modal mass and stiffness (K_LL = diag(omega^2) M_LL)
    M_L0 : (n_modes,) inertial coupling of the modes with q0 (Eq. 2.20)
    M_00 : rigid-pitch inertia q0^T M q0
    K_L0 : (n_modes,) or None, stiffness coupling of the modes with q0: ``None`` (zero) with the
        thesis's torsion terms (Sec. 2.3); with ``torsion_terms = "complete"`` the propeller
        moment and centrifugal cg-offset stiffness of a rigid pitch rotation
    flap_energy_fraction : (n_modes,) share of the modal kinetic energy in flap motion
    nodes_r : node positions r/R of each mode's dominant motion (outboard of the hinge)
    """

    fe: BladeFE
    frequencies: np.ndarray
    kinds: tuple[str, ...]
    shapes: np.ndarray
    q0: np.ndarray
    M_LL: np.ndarray
    K_LL: np.ndarray
    M_L0: np.ndarray
    M_00: float
    flap_energy_fraction: np.ndarray
    nodes_r: tuple[np.ndarray, ...]
    K_L0: np.ndarray | None = None

    @property
    def n_modes(self) -> int:
        return self.frequencies.size

    @property
    def stations(self) -> np.ndarray:
        return self.fe.mesh.nodes

    def nodal(self, which: str) -> np.ndarray:
        """Nodal values (N_e + 1, n_modes) of ``'theta'``, ``'w'`` or ``'slope'``.

        Parameters
        ----------
        which : {'theta', 'w', 'slope'}
            Torsion theta (rad), flap deflection w (units of R) or flap slope w' = dw/dr.

        Returns
        -------
        numpy.ndarray, shape (N_e + 1, n_modes)
            The chosen nodal DOF of every mode at the mesh nodes (:attr:`stations`).
        """
        k = {"theta": 0, "w": 1, "slope": 2}[which]
        return self.shapes[k::DOF_PER_NODE, :]

    def evaluate(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Mode shapes at stations ``r`` (r/R in [e, 1]): (w, w', theta), each (len(r), n_modes).

        Exact within the finite-element discretization (Hermite cubic w, linear theta).

        Parameters
        ----------
        r : array_like, shape (n,)
            Stations r/R in [e, 1].

        Returns
        -------
        w, dw, theta : numpy.ndarray, shape (n, n_modes)
            Flap deflection w/R, slope w' = dw/dr and torsion theta (rad) of every mode.
        """
        nodes = self.stations
        r = np.asarray(r, dtype=float)
        e = np.clip(np.searchsorted(nodes, r, side="right") - 1, 0, nodes.size - 2)
        h = nodes[e + 1] - nodes[e]
        x = (r - nodes[e]) / h
        th, w, s = self.nodal("theta"), self.nodal("w"), self.nodal("slope")
        h1 = (1 - 3 * x**2 + 2 * x**3)[:, None]
        h2 = (h * (x - 2 * x**2 + x**3))[:, None]
        h3 = (3 * x**2 - 2 * x**3)[:, None]
        h4 = (h * (-(x**2) + x**3))[:, None]
        d1 = ((-6 * x + 6 * x**2) / h)[:, None]
        d2 = (1 - 4 * x + 3 * x**2)[:, None]
        d3 = ((6 * x - 6 * x**2) / h)[:, None]
        d4 = (-2 * x + 3 * x**2)[:, None]
        wa, wb, sa, sb = w[e], w[e + 1], s[e], s[e + 1]
        w_r = h1 * wa + h2 * sa + h3 * wb + h4 * sb
        dw_r = d1 * wa + d2 * sa + d3 * wb + d4 * sb
        th_r = (1 - x)[:, None] * th[e] + x[:, None] * th[e + 1]
        return w_r, dw_r, th_r

    @property
    def labels(self) -> tuple[str, ...]:
        """'rigid flap', 'flap 1' (first elastic flap), ..., 'torsion 1', ... per mode."""
        count: dict[str, int] = {}
        out = []
        for k in self.kinds:
            count[k] = count.get(k, 0) + 1
            out.append("rigid flap" if k == "rigid-flap" else f"{k} {count[k]}")
        return tuple(out)

    def table(self) -> list[dict]:
        """JSON-friendly rows: index, frequency per rev, kind, label, node positions."""
        labels = self.labels
        return [
            {
                "index": i + 1,
                "frequency_per_rev": float(self.frequencies[i]),
                "kind": self.kinds[i],
                "label": labels[i],
                "nodes_r": [float(v) for v in self.nodes_r[i]],
                "flap_energy_fraction": float(self.flap_energy_fraction[i]),
            }
            for i in range(self.n_modes)
        ]


def _generalized_eigh(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All eigenpairs of the symmetric-definite pencil ``a v = lam b v`` (``b`` positive
    definite), ascending, ``v`` normalized to ``v^T b v = 1``: LAPACK's ``sygv`` reduction
    (``b = L L^T``, the standard problem ``L^-1 a L^-T``) in numpy, so that the blade modes do
    not import ``scipy.linalg`` (a quarter of a second at start-up, most of ``hhc modes``).

    Raises ``numpy.linalg.LinAlgError`` if ``b`` is not positive definite or the standard
    problem does not converge, ``ValueError`` on a non-finite entry.
    """
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("array must not contain infs or NaNs")
    low = np.linalg.cholesky(b)
    # L^-1 by a solve against the identity (L is triangular: LU of L is L itself)
    inv = np.linalg.solve(low, np.eye(low.shape[0]))
    c = inv @ a @ inv.T
    lam, y = np.linalg.eigh(0.5 * (c + c.T))
    return lam, inv.T @ y


def _zero_crossings(r: np.ndarray, y: np.ndarray, start: float) -> np.ndarray:
    """Sign changes of y(r) for r > start (linear interpolation), ignoring round-off noise."""
    tol = 1e-8 * np.max(np.abs(y))
    yy = np.where(np.abs(y) < tol, 0.0, y)
    keep = r > start + 1e-12
    r, yy = r[keep], yy[keep]
    nz = yy != 0.0
    r, yy = r[nz], yy[nz]
    idx = np.nonzero(np.sign(yy[:-1]) != np.sign(yy[1:]))[0]
    return r[idx] - yy[idx] * (r[idx + 1] - r[idx]) / (yy[idx + 1] - yy[idx])


def _interpolate(nodes: np.ndarray, full: np.ndarray, r: np.ndarray):
    """Hermite-cubic w and linear theta of nodal vectors ``full`` at stations r."""
    e = np.clip(np.searchsorted(nodes, r, side="right") - 1, 0, nodes.size - 2)
    h = nodes[e + 1] - nodes[e]
    x = ((r - nodes[e]) / h)[:, None]
    hh = h[:, None]
    th, w, s = full[0::DOF_PER_NODE], full[1::DOF_PER_NODE], full[2::DOF_PER_NODE]
    w_r = (
        (1 - 3 * x**2 + 2 * x**3) * w[e]
        + hh * (x - 2 * x**2 + x**3) * s[e]
        + (3 * x**2 - 2 * x**3) * w[e + 1]
        + hh * (-(x**2) + x**3) * s[e + 1]
    )
    th_r = (1 - x) * th[e] + x * th[e + 1]
    return w_r, th_r


def blade_modes(
    blade: NondimensionalBlade, n_modes: int = 9, n_elements: int = 40, *, rotating: bool = True
) -> BladeModes:
    """Blade modes, the rigid-pitch mode q0 and the reduced matrices of Eq. 2.19.

    Solves Eq. 2.2, normalizes and classifies the lowest ``n_modes`` modes, builds q0 and the
    reduced matrices M_LL, K_LL, M_L0 (Eq. 2.19; K_L0 = K_00 = 0, see Sec. 2.3).

    Parameters
    ----------
    blade : NondimensionalBlade
        The blade in nondimensional form.
    n_modes : int, optional
        Number of modes kept (the lowest), >= 1 and at most the free finite-element DOFs.
    n_elements : int, optional
        Minimum number of finite elements (see :func:`hhc.models.fem.make_mesh`).
    rotating : bool, optional
        ``rotating=False`` gives the non-rotating blade (no centrifugal tension).  Its hinged
        rigid flap mode then has zero frequency and K is singular: depending on round-off the
        solve either fails (ModelError) or returns a spurious near-zero frequency, so
        non-rotating modes are only meaningful with a restrained root (tests/test_fem.py builds
        a clamped root itself).

    Returns
    -------
    BladeModes
        Frequencies per rev, kinds, shapes (dominant motion +1 at its peak, tip-positive) and
        the modal matrices.

    Raises
    ------
    RotorInputError
        If ``n_modes`` is not a positive integer or exceeds the finite-element DOFs.
    ModelError
        If the eigenproblem fails or gives a non-positive eigenvalue.
    """
    n_modes = check_int("n_modes", n_modes, 1, error=RotorInputError)
    fe = constrained_blade(blade, n_elements, rotating=rotating)
    nfree = fe.K.shape[0]
    if n_modes > nfree:
        raise RotorInputError(
            f"n_modes = {n_modes} exceeds the {nfree} finite-element degrees of freedom; "
            "reduce n_modes or refine the mesh"
        )
    # Solved inverted, M q = (1/omega^2) K q for the largest 1/omega^2: a nearly rigid blade
    # (the thesis's H-34 has EI ~ 1e6 times the real one) makes K very stiff and the slope
    # DOFs give M tiny eigenvalues, so reducing K q = omega^2 M q through the Cholesky factor
    # of M loses the low modes (the rigid flap moved by ~1 %); through K's factor the lowest
    # modes are the best-conditioned, largest eigenvalues.
    try:
        mu, vec = _generalized_eigh(fe.M, fe.K)
        mu, vec = mu[nfree - n_modes :], vec[:, nfree - n_modes :]
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ModelError(
            f"blade eigenproblem failed ({exc}); the stiffness matrix must be positive definite "
            "(check the stiffness tables and the pitch-link condition)"
        ) from exc
    if np.any(mu <= 0):
        raise ModelError("blade eigenproblem gave a non-positive eigenvalue; check the tables")
    order = np.argsort(mu)[::-1]
    lam, vec = 1.0 / mu[order], vec[:, order]
    full = np.zeros((fe.n_full, n_modes))
    full[fe.free, :] = vec
    th = full[0::DOF_PER_NODE]
    w = full[1::DOF_PER_NODE]
    # energy split of the mass-normalized modes
    Mf = fe.M
    theta_mask = fe.free % DOF_PER_NODE == 0
    flap_mask = ~theta_mask
    Mtt = Mf[np.ix_(theta_mask, theta_mask)]
    Mww = Mf[np.ix_(flap_mask, flap_mask)]
    vt, vw = vec[theta_mask], vec[flap_mask]
    e_t = np.einsum("im,ij,jm->m", vt, Mtt, vt)
    e_w = np.einsum("im,ij,jm->m", vw, Mww, vw)
    flap_frac = e_w / (e_t + e_w)
    nodes = fe.mesh.nodes
    hinge = nodes[0]
    kinds, node_list, scale = [], [], np.ones(n_modes)
    fine = np.linspace(nodes[0], nodes[-1], 16 * (nodes.size - 1) + 1)
    fine_w, fine_t = _interpolate(nodes, full, fine)
    for k in range(n_modes):
        is_flap = flap_frac[k] >= 0.5
        y = w[:, k] if is_flap else th[:, k]
        peak = y[np.argmax(np.abs(y))]
        tip_sign = np.sign(y[-1]) if abs(y[-1]) > 1e-8 * abs(peak) else np.sign(peak)
        scale[k] = tip_sign / abs(peak)
        # node positions from the element polynomials on a fine grid (Hermite cubic w)
        crossings = _zero_crossings(fine, (fine_w if is_flap else fine_t)[:, k], hinge)
        node_list.append(crossings)
        if is_flap:
            kinds.append("rigid-flap" if crossings.size == 0 else "flap")
        else:
            kinds.append("torsion")
    shapes = full * scale[None, :]
    q0 = np.zeros(fe.n_full)
    q0[0::DOF_PER_NODE] = 1.0
    # reduced matrices on the full DOF vector (constrained DOFs are zero in every mode, but
    # q0 moves the root theta, so its coupling needs the unconstrained mass matrix)
    Mfull = fe.M_full
    M_LL = shapes.T @ Mfull @ shapes
    M_LL = 0.5 * (M_LL + M_LL.T)
    freq = np.sqrt(lam)
    K_LL = np.diag(np.diag(M_LL) * lam)
    M_L0 = shapes.T @ Mfull @ q0
    M_00 = float(q0 @ Mfull @ q0)
    # with the thesis's terms a rigid pitch rotation strains nothing (K_full q0 = 0 exactly)
    K_L0 = shapes.T @ fe.K_full @ q0 if fe.mesh.complete_torsion and fe.mesh.rotating else None
    return BladeModes(
        fe=fe,
        frequencies=freq,
        kinds=tuple(kinds),
        shapes=shapes,
        q0=q0,
        M_LL=M_LL,
        K_LL=K_LL,
        M_L0=M_L0,
        M_00=M_00,
        flap_energy_fraction=flap_frac,
        nodes_r=tuple(node_list),
        K_L0=K_L0,
    )
