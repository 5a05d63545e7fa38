"""Where no fixed HHC gain can hold over a per-element uncertainty set: proof and search.

A fixed-gain T-matrix controller updates ``u+ = u - alpha (K z + Ku u)`` with gains built
once.  *Integral action* (``Ku = 0``: every design without a control weight, ``wu = 0``, any
``Wz``, ``Wdu``, ``alpha``, settle time, update spacing or averaging) stops only where
``K z = 0``.  On a rotor whose steady T-matrix ``T'`` is singular, ``T' v = 0``, such a loop
has an eigenvalue of exactly 1 whatever ``K`` is: in the lifted loop of
:mod:`hhc.analysis.loop` (``xi+ = A xi + B u``, ``z = Cx xi + Cu u``) the state
``(xi, u) = ((I - A)^-1 B v, v)`` is mapped to itself (``xi+ = A (I - A)^-1 B v + B v =
(I - A)^-1 B v``, ``z = T' v = 0``, so ``u+ = u``); quasi-statically, ``(I - alpha K T') v =
v``.  Such a loop does not converge (its radius is at least 1) for any fixed ``K``.

The per-element set (:class:`~hhc.analysis.uncertainty.PerElementUncertainty`) says a model
is off from the rotor by ``T_hat_ij = c_ij T_ij``, ``|arg c_ij| <= phi_ij``, ``|c_ij|`` in
``[g1_ij, g2_ij]``.  A controller whose model is this rotor's exact ``T`` cannot tell this
rotor from any rotor ``T'`` with ``T_ij = c_ij T'_ij``, ``c`` in the set: a gain guaranteed
over the set must converge on each of them.  If one of them is singular, **no fixed gain with
integral action can be guaranteed to converge over the set**, by the argument above.
:func:`singular_member` constructs such a ``T'``:

* the rotors ``T'_ij = T_ij / c_ij`` are searched for the smallest ``sigma_min / sigma_max``
  (random points of the set shrunk by ``1e-3`` of each bound, then bounded quasi-Newton
  steps from the best), so that the member found lies strictly inside the set;
* near a minimum close to 0 the member is made singular exactly: for a T whose 2 x 2 blocks
  are complex numbers (``[[a, b], [-b, a]]``, every LTI plant), ``det T'`` of the complex
  ``p x p`` matrix is affine in each element, ``det = a_k + b_k T'_k`` (``b_k`` the
  cofactor), so ``T'_k = -a_k / b_k`` is solved for and ``c_k = T_k / T'_k`` checked to lie
  in its phase x gain box; for general real blocks (the periodic rotor), the real
  determinant is followed to a change of sign on a segment inside the set and bisected
  (intermediate value theorem: a singular member lies on the segment);
* the member is verified: ``sigma_min / sigma_max`` at round-off, its factors in the set.

A uniform set (``T_hat = c T``) or a norm-bounded one (``T = T_hat (I + Delta)``,
``||Delta|| < 1``) around a nonsingular T has no singular member, and a wide T (more inputs
than outputs) is singular on the inputs for every member (so its designs carry a control
weight, ``Ku != 0``, and the argument does not apply): there only the design family is
searched.

The same search finds a singular **model** ``T_hat = c o T`` (the factors inverted, the gain
interval ``[1 / g2, 1 / g1]``).  This one is about the rotor at hand: a design without weights
(``wu = wdu = 0``) has the gain ``K = T_hat^-1`` (for any ``Wz``), unbounded near that model,
and with it ``det(alpha K T) = alpha^p det T / det T_hat`` grows without bound, so for every
``alpha`` the settled loop has an eigenvalue far outside the unit circle for some model of the
set.  :mod:`hhc.analysis.uncertainty` evaluates the exact radius on models near it (the
segment to the nominal model stays in the set), which a random search rarely reaches.

Where no singular member is found, nothing is claimed about every fixed gain;
:func:`family_search` then tries the designs the toolbox offers (a grid of ``alpha``, the
relative control weight ``wu`` and the settle time), each through a worst-case search, and
reports whether every one of them has a diverging model in the set, or names the fastest the
certificate proves.  That is a claim about the designs tried, worded so
(:meth:`FixedGainLimit.notes`).  The notes of a report are thus, from strongest to weakest: no
integral-action gain can be guaranteed (proof); no unweighted design converges on every model
(singular model); no design of the family tried converges (search); this design diverges on a
model found.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.optimize as sopt
from numpy.typing import ArrayLike

from hhc._validation import FloatArray, check_int
from hhc.errors import InputError

__all__ = [
    "FamilySearch",
    "FixedGainLimit",
    "SingularMember",
    "family_search",
    "singular_member",
]

#: the remedy the notes name where no fixed gain holds
REMEDY = "the identified controllers (hhc-rls, hhc-kalman) are the remedy"
#: relative shrink of each bound during the search, so that a member found lies inside the set
_SHRINK = 1e-3
#: a member is singular "to round-off" below this sigma_min / sigma_max
SINGULAR_RTOL = 1e-11


def _blocks(T: FloatArray, d: np.ndarray) -> FloatArray:
    """``T`` with each 2 x 2 block (i, j) multiplied on the right by ``D(d_ij)`` (complex d)."""
    p2, m2 = T.shape
    D = np.empty((*d.shape, 2, 2))
    D[..., 0, 0] = D[..., 1, 1] = d.real
    D[..., 0, 1] = d.imag
    D[..., 1, 0] = -d.imag
    Tb = T.reshape(p2 // 2, 2, m2 // 2, 2).transpose(0, 2, 1, 3)
    out = Tb @ D
    return out.swapaxes(-3, -2).reshape(*out.shape[:-4], p2, m2)


def _complex_form(T: FloatArray) -> np.ndarray | None:
    """The complex ``p x m`` matrix of T if every 2 x 2 block is ``[[a, b], [-b, a]]``."""
    a, b = T[0::2, 0::2], T[0::2, 1::2]
    dev = np.max(np.abs(T[1::2, 1::2] - a) + np.abs(T[1::2, 0::2] + b))
    return a + 1j * b if dev <= 1e-9 * np.max(np.abs(T)) else None


def _ratio(M: np.ndarray) -> float:
    s = np.linalg.svd(M, compute_uv=False)
    return float(s[-1] / s[0]) if s[0] > 0 else 0.0


@dataclass(frozen=True, eq=False)
class SingularMember:
    """A singular rotor of the set around a T: ``T_ij = c_ij T'_ij`` with ``c`` in the set.

    Attributes
    ----------
    tmatrix : numpy.ndarray, shape (2p, 2p)
        The singular ``T'`` (g units per degree).
    factors : numpy.ndarray of complex, shape (p, p)
        ``c_ij`` (``T = c o T'`` block-wise).
    params : numpy.ndarray, shape (2 p^2,)
        The same as parameters of the set (phases [deg], then gains), so that
        ``uncertainty.models(tmatrix, params[None])[0]`` is the given T.
    sigma_ratio : float
        ``sigma_min / sigma_max`` of ``T'`` (round-off: singular).
    margin : float
        Smallest distance of a factor from its box's edge, relative to the box (> 0: inside).
    method : str
        ``"affine"`` (one complex element solved) or ``"bisection"`` (real determinant).
    """

    tmatrix: FloatArray
    factors: np.ndarray
    params: FloatArray
    sigma_ratio: float
    margin: float
    method: str

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly fields."""
        return {
            "tmatrix": self.tmatrix.tolist(),
            "factor_phase_deg": np.degrees(np.angle(self.factors)).tolist(),
            "factor_gain": np.abs(self.factors).tolist(),
            "sigma_ratio": self.sigma_ratio,
            "margin": self.margin,
            "method": self.method,
        }


def _margin(c: np.ndarray, ph: np.ndarray, g1: np.ndarray, g2: np.ndarray) -> float:
    """Smallest relative distance of the factors ``c`` inside their boxes (< 0: outside; a
    bound of zero width counts as inside when met to round-off)."""
    ang = np.abs(np.angle(c))
    mod = np.abs(c)
    ph_r = np.radians(ph)
    width = g2 - g1
    tiny = 1e-9
    m_ph = np.where(
        ph_r > 0, (ph_r - ang) / np.where(ph_r > 0, ph_r, 1.0), np.where(ang <= tiny, 1, -1)
    )
    m_g = np.where(
        width > 0,
        np.minimum(mod - g1, g2 - mod) / np.where(width > 0, width, 1.0),
        np.where(np.abs(mod - g1) <= tiny * g1, 1, -1),
    )
    return float(min(np.min(m_ph), np.min(m_g)))


def singular_member(
    T: ArrayLike,
    phase_deg: ArrayLike,
    gain_lo: ArrayLike,
    gain_hi: ArrayLike,
    *,
    n_samples: int = 1000,
    n_starts: int = 4,
    seed: int = 0,
) -> SingularMember | None:
    """A singular T-matrix ``T'`` with ``T_ij = c_ij T'_ij``, each ``c_ij`` within its phase and
    gain bounds, or ``None`` if the search finds none (module docstring).

    Parameters
    ----------
    T : array_like, shape (2p, 2p)
        The rotor's (square) T-matrix, g units per degree.
    phase_deg, gain_lo, gain_hi : array_like, shape (p, p)
        Per-element phase bound [deg] and gain interval of the set
        (:meth:`~hhc.analysis.uncertainty.PerElementUncertainty.bounds`).
    n_samples : int
        Random members tried before the local search (>= 1).
    n_starts : int
        Local searches from the best samples (>= 1).
    seed : int
        Seed of the samples.

    Returns
    -------
    SingularMember or None
        ``None`` proves nothing: no singular member was found.

    Raises
    ------
    InputError
        If T is not square in harmonic pairs or the bounds do not match it.
    """
    T0 = np.asarray(T, dtype=float)
    if T0.ndim != 2 or T0.shape[0] != T0.shape[1] or T0.shape[0] % 2 or T0.size == 0:
        raise InputError(f"T must be a square (2p, 2p) array; got shape {T0.shape}")
    p = T0.shape[0] // 2
    ph = np.broadcast_to(np.asarray(phase_deg, dtype=float), (p, p))
    g1 = np.broadcast_to(np.asarray(gain_lo, dtype=float), (p, p))
    g2 = np.broadcast_to(np.asarray(gain_hi, dtype=float), (p, p))
    if np.any(ph < 0) or np.any(g1 <= 0) or np.any(g2 < g1):
        raise InputError("phase_deg must be >= 0 and 0 < gain_lo <= gain_hi per element")
    n_samples = check_int("n_samples", n_samples, 1)
    n_starts = check_int("n_starts", n_starts, 1)
    # the search box, shrunk so that a member found lies strictly inside the set
    ph_s = np.radians(ph) * (1.0 - _SHRINK)
    lo_s = g1 + _SHRINK * (g2 - g1)
    hi_s = g2 - _SHRINK * (g2 - g1)
    k = p * p

    def factors(x: np.ndarray) -> np.ndarray:
        phi = x[:k].reshape(p, p) * ph_s
        g = lo_s + (hi_s - lo_s) * 0.5 * (x[k:].reshape(p, p) + 1.0)
        return g * np.exp(1j * phi)

    Tc = _complex_form(T0)

    def member(x: np.ndarray) -> np.ndarray:
        d = 1.0 / factors(x)
        return Tc * d if Tc is not None else _blocks(T0, d)

    def f(x: np.ndarray) -> float:
        return _ratio(member(x))

    rng = np.random.default_rng(seed)
    X = np.vstack([rng.uniform(-1.0, 1.0, (n_samples, 2 * k)), rng.choice([-1.0, 1.0], (1, 2 * k))])
    vals = np.array([f(x) for x in X])
    best_x, best_f = X[int(np.argmin(vals))], float(vals.min())
    for i in np.argsort(vals)[:n_starts]:
        res = sopt.minimize(f, X[i], method="L-BFGS-B", bounds=[(-1.0, 1.0)] * (2 * k))
        if res.fun < best_f:
            best_x, best_f = np.asarray(res.x), float(res.fun)
        if best_f < 1e-6:
            break
    if best_f > 1e-3:
        return None
    c = factors(best_x)
    if Tc is not None:
        found = _solve_affine(T0, Tc, c, ph, g1, g2)
    else:
        found = _bisect_real(T0, member, best_x, c, factors, ph, g1, g2)
    return found


def _finish(
    T0: FloatArray, c: np.ndarray, ph: np.ndarray, g1: np.ndarray, g2: np.ndarray, method: str
) -> SingularMember | None:
    Tp = _blocks(T0, 1.0 / c)
    ratio = _ratio(Tp)
    margin = _margin(c, ph, g1, g2)
    if ratio > SINGULAR_RTOL or margin <= 0.0:
        return None
    params = np.concatenate([np.degrees(np.angle(c)).ravel(), np.abs(c).ravel()])
    return SingularMember(Tp, c, params, ratio, margin, method)


def _solve_affine(
    T0: FloatArray,
    Tc: np.ndarray,
    c: np.ndarray,
    ph: np.ndarray,
    g1: np.ndarray,
    g2: np.ndarray,
) -> SingularMember | None:
    """Solve ``det T' = 0`` for one complex element (the others as found) and keep the first
    solution whose factor lies in its box."""
    p = Tc.shape[0]
    best: SingularMember | None = None
    for i in range(p):
        for j in range(p):
            Tp = Tc / c
            minor = np.delete(np.delete(Tp, i, axis=0), j, axis=1)
            b = (-1.0) ** (i + j) * (np.linalg.det(minor) if p > 1 else 1.0)
            Tp[i, j] = 0.0
            a = np.linalg.det(Tp)
            if b == 0:
                continue
            x = -a / b  # the element T'_ij that makes det T' = 0
            if x == 0:
                continue
            trial = c.copy()
            trial[i, j] = Tc[i, j] / x
            m = _finish(T0, trial, ph, g1, g2, "affine")
            if m is not None and (best is None or m.margin > best.margin):
                best = m
    return best


def _bisect_real(
    T0: FloatArray,
    member: Callable[[np.ndarray], np.ndarray],
    x0: np.ndarray,
    c0: np.ndarray,
    factors: Callable[[np.ndarray], np.ndarray],
    ph: np.ndarray,
    g1: np.ndarray,
    g2: np.ndarray,
) -> SingularMember | None:
    """Follow the real determinant from the near-singular ``x0`` to a change of sign inside
    the (shrunk) box and bisect the segment between the two points."""
    n = x0.size
    det0 = float(np.linalg.det(member(x0)))
    h0 = 1e-7
    grad = np.array(
        [(np.linalg.det(member(np.clip(x0 + h0 * e, -1, 1))) - det0) / h0 for e in np.eye(n)]
    )
    if not np.any(grad):
        return None
    direction = -np.sign(det0) * grad / np.linalg.norm(grad)
    for step in 10.0 ** np.arange(-8, 0):
        x1 = np.clip(x0 + step * direction, -1.0, 1.0)
        d1 = float(np.linalg.det(member(x1)))
        if np.sign(d1) != np.sign(det0) and d1 != 0.0:
            a, b, da = x0, x1, det0
            for _ in range(200):
                mid = 0.5 * (a + b)
                dm = float(np.linalg.det(member(mid)))
                if dm == 0.0:
                    a = b = mid
                    break
                if np.sign(dm) == np.sign(da):
                    a, da = mid, dm
                else:
                    b = mid
            return _finish(T0, factors(0.5 * (a + b)), ph, g1, g2, "bisection")
    return None


@dataclass(frozen=True, eq=False)
class FamilySearch:
    """Worst radius found for each design of a family over one set.

    Attributes
    ----------
    rows : tuple of dict
        ``alpha``, ``wu``, ``settle_revs``, ``worst_radius`` (per update, the largest found over
        the set), ``nominal_radius`` (exact model, per revolution) and ``guaranteed_radius``
        (per update; ``None`` if not bounded) per design tried.
    """

    rows: tuple[dict[str, Any], ...]

    @property
    def all_diverge(self) -> bool:
        """True if every design tried has a model of the set with radius >= 1."""
        return bool(self.rows) and all(r["worst_radius"] >= 1.0 for r in self.rows)

    @property
    def guaranteed(self) -> list[dict[str, Any]]:
        """The designs proven to converge over the set (guaranteed radius below 1)."""
        return [
            r
            for r in self.rows
            if r.get("guaranteed_radius") is not None and r["guaranteed_radius"] < 1.0
        ]

    @property
    def best(self) -> dict[str, Any]:
        """The design with the smallest worst radius found."""
        return min(self.rows, key=lambda r: r["worst_radius"])

    def describe(self) -> str:
        """The grid searched, e.g. ``alpha 0.1-0.5 x wu 0, 0.1 x settle 0 rev (8 designs)``."""

        def span(key: str) -> str:
            vals = sorted({r[key] for r in self.rows})
            return ", ".join(f"{v:g}" for v in vals)

        return (
            f"alpha {span('alpha')} x relative wu {span('wu')} x settle {span('settle_revs')} rev "
            f"({len(self.rows)} designs, worst case by sampling and ascent)"
        )

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly fields."""
        return {"rows": list(self.rows), "all_diverge": self.all_diverge}


def family_search(
    designs: Sequence[Any], worst: Callable[[Any], Mapping[str, Any]]
) -> FamilySearch:
    """The worst radius found over a set for each design of a family.

    Parameters
    ----------
    designs : sequence of HHCDesign
        The family (each with ``alpha``, ``wu``, ``settle_revs``).
    worst : callable
        ``worst(design)`` gives a mapping with ``worst_radius`` (the largest found over the set,
        per update, e.g. from :func:`hhc.analysis.uncertainty.worst_case`), ``nominal_radius``
        (exact model, per revolution) and optionally ``guaranteed_radius`` (per update).

    Returns
    -------
    FamilySearch
    """
    if not designs:
        raise InputError("designs must hold at least one design")
    rows = []
    for d in designs:
        rows.append(
            {
                "alpha": float(d.alpha),
                "wu": float(np.max(d.wu)),
                "settle_revs": int(d.settle_revs),
                "guaranteed_radius": None,
                **worst(d),
            }
        )
    return FamilySearch(tuple(rows))


def _wu(row: Mapping[str, Any]) -> str:
    """A row's control weight as a user sets it."""
    if not row["wu"]:
        return "wu 0"
    text = f"relative wu {row['wu']:g}"
    if row.get("wu_abs") is not None:
        text += f" ([controller] wu = {row['wu_abs']:.3g})"
    return text + " (a control weight: it converges to a weighted optimum, above the minimum)"


@dataclass(frozen=True, eq=False)
class FixedGainLimit:
    """What is known about fixed gains over one set (:func:`singular_member`,
    :func:`family_search`).

    Attributes
    ----------
    singular : SingularMember or None
        A singular rotor of the set: no fixed gain with integral action can be guaranteed.
    family : FamilySearch or None
        The design family searched (``None`` if not searched).
    not_searched : str
        Why no singular member was searched for (``""`` if it was).
    singular_model : bool
        The set also holds a singular model ``T_hat = c o T`` (near it the gain of a design
        without weights, the model's inverse, is unbounded).
    """

    singular: SingularMember | None = None
    family: FamilySearch | None = None
    not_searched: str = ""
    singular_model: bool = False

    @property
    def proven(self) -> bool:
        """True if no fixed gain with integral action can converge over the set (proof)."""
        return self.singular is not None

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly fields."""
        return {
            "no_integral_gain_proven": self.proven,
            "singular_member": None if self.singular is None else self.singular.as_dict(),
            "family": None if self.family is None else self.family.as_dict(),
            "singular_search": self.not_searched or "done",
            "singular_model": self.singular_model,
        }

    def notes(self) -> tuple[str, ...]:
        """The claims, each worded as strong as it was shown: the proof for every
        integral-action gain, then the family search."""
        out = []
        if self.singular is not None:
            s = self.singular
            ph = float(np.degrees(np.abs(np.angle(s.factors))).max())
            g = np.abs(s.factors)
            out.append(
                "no fixed gain with integral action (wu = 0: any K, alpha, settle time) can be "
                "guaranteed to converge over the set: proof by a rotor whose T-matrix T' is "
                f"singular (sigma_min / sigma_max = {s.sigma_ratio:.1g}) and differs from this "
                f"T by per-element factors within the set (phase up to {ph:.1f} deg, gain "
                f"{g.min():.3f}-{g.max():.3f}); a controller holding this T cannot tell the two "
                "apart, and on T' every such loop has an eigenvalue 1"
            )
        f = self.family
        if f is not None:
            if f.all_diverge:
                b = f.best
                out.append(
                    f"no design of the family tried ({f.describe()}) converges on the whole "
                    f"set: the least diverging, alpha {b['alpha']:g}, wu {b['wu']:g}, settle "
                    f"{b['settle_revs']} rev, has a model with radius {b['worst_radius']:.4g}"
                )
            elif f.guaranteed:
                b = min(f.guaranteed, key=lambda r: r["nominal_radius"])
                out.append(
                    f"the family tried ({f.describe()}) holds a design guaranteed to converge "
                    "over the set (the fastest certified of those with no diverging model "
                    f"found): alpha {b['alpha']:g}, {_wu(b)}, settle {b['settle_revs']} rev "
                    f"(guaranteed radius {b['guaranteed_radius']:.4g}, nominal "
                    f"{b['nominal_radius']:.4g}/rev)"
                )
            else:
                ok = [r for r in f.rows if r["worst_radius"] < 1.0]
                b = min(ok, key=lambda r: r["nominal_radius"])
                out.append(
                    f"of the family tried ({f.describe()}), {len(ok)} design(s) had no "
                    f"diverging model found, the fastest alpha {b['alpha']:g}, {_wu(b)}, "
                    f"settle {b['settle_revs']} rev (worst found {b['worst_radius']:.4g}, "
                    f"nominal {b['nominal_radius']:.4g}/rev; found by search, not certified)"
                )
        return tuple(out)
