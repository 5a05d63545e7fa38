"""Branch-and-bound subdivision of a phase x gain uncertainty box (issue 18).

The guaranteed bound of :mod:`hhc.analysis.uncertainty` encloses each element's phase x gain
set ``{g e^{j phi}: phi in [a, b], g in [g1, g2]}`` by one disc.  The disc holds models outside
the set (gains below ``g1`` and above ``g2`` near its rim), and for a wide phase range it can
hold a model whose update is singular: then no radius is certified at all.  The disc of a
sub-box is much smaller, so the set is cut into boxes and the bound over the set is the
largest bound over its boxes.

A box with the asymmetric phase range ``[a, b]`` is the symmetric set of half-width
``(b - a) / 2`` around the element rotated by ``(a + b) / 2``:

    g e^{j phi} T_ij = g e^{j (phi - theta)} (e^{j theta} T_ij),   theta = (a + b) / 2,

so the certificate of a box is the existing one for a symmetric set around the *rotated*
nominal model ``T'_ij = e^{j theta_ij} T_ij`` (only the controller model is described by
``T'``; the lifted true plant is unchanged).  :class:`Box` holds the bounds of every element
and gives the rotation, half-width and gains of that equivalent symmetric set.

:func:`branch_and_bound` keeps the boxes ("leaves") in a priority queue, worst first (largest
certified bound; among leaves with no bound, the largest D-scaled gain where their
certificate failed), and splits the worst one in two along the element and direction (phase
or gain) that the evaluation scores highest.  Each leaf also carries the exact radius of a
model inside it (its centre, the ascent of its parent's worst model if that lies inside, and
a few steps of ascent): a lower bound.  The search stops when

* the bounds are within ``gap`` of each other and the question is decided (the bound below
  ``target``, or a model at or above it) -- ``"tight"``;
* a leaf holds a model with radius ``>= target``: divergence proven -- ``"diverges"``;
* the budget of leaves or processor seconds is spent -- ``"budget"`` (undecided within
  budget).  The time budget counts processor time (``time.process_time``), not wall time:
  on a machine shared with other jobs the same budget decides the same way.

At every stage the largest leaf bound is valid for the whole set: the leaves cover it.

Split choice (:func:`structured_shares`): the certificate fails where the D-scaled gain
``sigma(Dq M Dw^-1)`` of the loop's error channels reaches 1.  Scaling the rows of block
``k`` by ``1 + eps`` changes that gain by ``sigma ||u_k||^2 eps`` to first order (``u`` its
top left singular vector, ``u_k`` the part on block ``k``'s rows), and halving a box along a
direction scales the block's rows by the ratio of the children's relative disc radii
``r / c0`` to the parent's.  The score of (element, direction) is ``||u_k||^2 (1 - ratio)``:
the first-order decrease of the failing gain.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from hhc._validation import FloatArray
from hhc.errors import InputError

__all__ = [
    "Box",
    "LeafBound",
    "Subdivision",
    "branch_and_bound",
    "structured_shares",
]

#: directions of a split: the phase range (0) or the gain interval (1) of one element
PHASE, GAIN = 0, 1


@dataclass(frozen=True, eq=False)
class Box:
    """A product of per-element phase x gain boxes, each array (p, m) (one element for a
    uniform set).

    Attributes
    ----------
    phase_lo, phase_hi : numpy.ndarray
        Phase range of each element [deg].
    gain_lo, gain_hi : numpy.ndarray
        Gain interval of each element.
    depth : int
        Splits from the root box.
    """

    phase_lo: FloatArray
    phase_hi: FloatArray
    gain_lo: FloatArray
    gain_hi: FloatArray
    depth: int = 0

    def __post_init__(self) -> None:
        arrs = [np.asarray(a, dtype=float) for a in (self.phase_lo, self.phase_hi)]
        arrs += [np.asarray(a, dtype=float) for a in (self.gain_lo, self.gain_hi)]
        if len({a.shape for a in arrs}) != 1 or arrs[0].ndim != 2:
            raise InputError(
                "Box bounds must be four arrays of one shape (p, m); got shapes "
                f"{[a.shape for a in arrs]}"
            )
        if np.any(arrs[0] > arrs[1]) or np.any(arrs[2] > arrs[3]) or np.any(arrs[2] <= 0):
            raise InputError("Box bounds must have phase_lo <= phase_hi and 0 < gain_lo <= gain_hi")
        for name, a in zip(("phase_lo", "phase_hi", "gain_lo", "gain_hi"), arrs, strict=True):
            object.__setattr__(self, name, a)

    @classmethod
    def symmetric(cls, phase_deg: ArrayLike, gain_lo: ArrayLike, gain_hi: ArrayLike) -> Box:
        """The box ``|phi| <= phase_deg``, ``g in [gain_lo, gain_hi]`` (arrays (p, m)).

        Parameters
        ----------
        phase_deg : array_like, shape (p, m)
            Phase bound of each element [deg], >= 0.
        gain_lo, gain_hi : array_like, shape (p, m)
            Gain interval of each element.
        """
        ph = np.asarray(phase_deg, dtype=float)
        return cls(-ph, ph.copy(), np.asarray(gain_lo, float), np.asarray(gain_hi, float))

    @property
    def shape(self) -> tuple[int, ...]:
        """(p, m): elements of the box."""
        return self.phase_lo.shape

    @property
    def rotation_deg(self) -> FloatArray:
        """Centre of each element's phase range [deg]: the rotation of the nominal element."""
        return 0.5 * (self.phase_lo + self.phase_hi)

    @property
    def half_width_deg(self) -> FloatArray:
        """Half-width of each element's phase range [deg]: the symmetric set's bound."""
        return 0.5 * (self.phase_hi - self.phase_lo)

    def centre(self) -> tuple[FloatArray, FloatArray]:
        """Phase [deg] and gain of the box's centre model, each (p, m)."""
        return self.rotation_deg, 0.5 * (self.gain_lo + self.gain_hi)

    def contains(self, phase_deg: ArrayLike, gain: ArrayLike, tol: float = 1e-9) -> bool:
        """True if the model with these element phases [deg] and gains lies in the box.

        Parameters
        ----------
        phase_deg, gain : array_like, shape (p, m)
            Phase [deg] and gain of each element.
        tol : float
            Slack of the comparison.
        """
        ph, g = np.asarray(phase_deg, dtype=float), np.asarray(gain, dtype=float)
        return bool(
            np.all(ph >= self.phase_lo - tol)
            and np.all(ph <= self.phase_hi + tol)
            and np.all(g >= self.gain_lo - tol)
            and np.all(g <= self.gain_hi + tol)
        )

    def split(self, element: int, direction: int) -> tuple[Box, Box]:
        """The two halves of the box along one element's phase (``direction`` 0) or gain (1).

        Parameters
        ----------
        element : int
            Flat (row-major) index of the element.
        direction : int
            0: halve the phase range; 1: halve the gain interval.
        """
        idx = np.unravel_index(int(element), self.shape)
        lo, hi = (
            (self.phase_lo, self.phase_hi) if direction == PHASE else (self.gain_lo, self.gain_hi)
        )
        mid = 0.5 * (lo[idx] + hi[idx])
        hi1, lo2 = hi.copy(), lo.copy()
        hi1[idx], lo2[idx] = mid, mid
        if direction == PHASE:
            a = Box(self.phase_lo, hi1, self.gain_lo, self.gain_hi, self.depth + 1)
            b = Box(lo2, self.phase_hi, self.gain_lo, self.gain_hi, self.depth + 1)
        else:
            a = Box(self.phase_lo, self.phase_hi, self.gain_lo, hi1, self.depth + 1)
            b = Box(self.phase_lo, self.phase_hi, lo2, self.gain_hi, self.depth + 1)
        return a, b


@dataclass(frozen=True, eq=False)
class LeafBound:
    """What the evaluation of one box gives.

    Attributes
    ----------
    upper : float
        Certified bound of the loop radius over the box (``inf``: none).
    lower : float
        Exact radius of the model ``point`` of the box.
    point : tuple of numpy.ndarray
        Phase [deg] and gain (each (p, m)) of that model.
    failing_gain : float
        D-scaled gain where the box's certificate failed (orders leaves without a bound).
    scores : numpy.ndarray, shape (p * m, 2)
        Expected decrease of that gain from halving each element's phase range (column 0)
        or gain interval (column 1); zeros when the box is certified.
    tight : bool
        ``upper`` is the box's bound to the search's tolerance (not only a goal it passed).
    """

    upper: float
    lower: float
    point: tuple[FloatArray, FloatArray]
    failing_gain: float = 0.0
    scores: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    tight: bool = False


@dataclass(frozen=True, eq=False)
class Subdivision:
    """Outcome of :func:`branch_and_bound`.

    Attributes
    ----------
    upper : float
        Largest certified bound over the leaves: valid for every model of the root box.
    lower : float
        Largest exact radius of a model found in a leaf (at least the one given).
    point : tuple of numpy.ndarray
        Phase [deg] and gain of that model.
    leaves : int
        Leaves covering the root box at the end.
    outcome : str
        ``"tight"`` (bounds within ``gap`` and decided), ``"diverges"`` (a model with radius
        ``>= target``) or ``"budget"`` (undecided within the budget of leaves or seconds).
    seconds : float
        Processor time [s].
    worst : Box
        The leaf with the largest bound.
    """

    upper: float
    lower: float
    point: tuple[FloatArray, FloatArray]
    leaves: int
    outcome: str
    seconds: float
    worst: Box


def branch_and_bound(
    root: Box,
    evaluate: Callable[[Box, float, tuple[FloatArray, FloatArray] | None], LeafBound],
    *,
    tighten: Callable[[Box, LeafBound, float], LeafBound] | None = None,
    settle: Callable[[Box, LeafBound], LeafBound] | None = None,
    root_bound: LeafBound | None = None,
    lower: float = 0.0,
    point: tuple[FloatArray, FloatArray] | None = None,
    target: float = 1.0,
    gap: float = 0.1,
    max_leaves: int = 64,
    max_seconds: float = math.inf,
) -> Subdivision:
    """Bound a function over ``root`` by splitting the worst leaf first (module docstring).

    Parameters
    ----------
    root : Box
        The set to cover.
    evaluate : callable
        ``evaluate(box, lower, point) -> LeafBound``: the certified bound over ``box`` (it
        may start above ``lower``, a radius attained in the set: the bound over the set is at
        least that anyway) and the exact radius of a model in it; ``point`` is the best model
        found so far if it lies in ``box`` (else ``None``), a start for the leaf's search.
    tighten : callable, optional
        ``tighten(box, leaf_bound, lower) -> LeafBound``: a certified box's bound brought
        down from the goal it passed (``tight`` set).  When the search ends with every box
        certified, the worst box is tightened (and the next worst, while it is not tight): its
        bound is the set's.
    settle : callable, optional
        ``settle(box, leaf_bound) -> LeafBound``: when the budget ends first, each box still
        without a bound is certified below ``target`` if it can be (the question is then
        decided although the gap is not reached), worst first, until one cannot.
    root_bound : LeafBound, optional
        The root's evaluation if already done.
    lower : float
        A radius attained by a model of the set (e.g. the worst case found).
    point : (phase, gain), optional
        That model's element phases [deg] and gains.
    target : float
        Stop when a model reaches it (divergence proven for 1); the bound is decided when it
        is below it.
    gap : float
        Relative gap ``upper / lower - 1`` at which a decided search stops.
    max_leaves : int
        Budget of leaves (>= 1).
    max_seconds : float
        Budget of processor time [s].

    Returns
    -------
    Subdivision
    """
    t0 = time.process_time()
    if max_leaves < 1:
        raise InputError(f"max_leaves must be >= 1; got {max_leaves}")
    best_lower, best_point = float(lower), point

    def note(lb: LeafBound) -> None:
        nonlocal best_lower, best_point
        if lb.lower > best_lower:
            best_lower, best_point = lb.lower, lb.point

    def key(lb: LeafBound) -> tuple[float, float]:
        return (-lb.upper, -lb.failing_gain)

    def start(box: Box) -> tuple[FloatArray, FloatArray] | None:
        pt = best_point
        return pt if pt is not None and box.contains(*pt) else None

    first = evaluate(root, lower, start(root)) if root_bound is None else root_bound
    note(first)
    heap: list[tuple[tuple[float, float], int, Box, LeafBound]] = [(key(first), 0, root, first)]
    count = 1
    outcome = "budget"
    while True:
        _, _, box, lb = heap[0]
        lo = best_lower
        if lo >= target:
            outcome = "diverges"
            break
        if lb.upper <= (1.0 + gap) * lo and lb.upper <= target:
            outcome = "tight"
            break
        if len(heap) >= max_leaves or time.process_time() - t0 > max_seconds:
            break
        scores = np.asarray(lb.scores, dtype=float)
        if scores.size == 0 or not np.any(scores > 0):
            break  # nothing left to cut (a single model): the search cannot improve
        element, direction = np.unravel_index(int(np.argmax(scores)), scores.shape)
        heapq.heappop(heap)
        for child in box.split(int(element), int(direction)):
            c = evaluate(child, best_lower, start(child))
            note(c)
            count += 1
            heapq.heappush(heap, (key(c), count, child, c))
    if outcome == "budget" and settle is not None:
        # undecided within the budget: can each box without a bound at the gap's goal at
        # least be certified below the target (one circle each)?
        # worst first; one box that fails leaves the set undecided, so the rest is skipped
        settled = []
        failed = False
        for _, n, b, lb in sorted(heap, key=lambda e: (e[0], e[1])):
            if not failed and not math.isfinite(lb.upper):
                lb = settle(b, lb)
                failed = not math.isfinite(lb.upper)
            settled.append((key(lb), n, b, lb))
        heap = settled
        heapq.heapify(heap)
    while (
        outcome != "budget"
        and tighten is not None
        and math.isfinite(heap[0][3].upper)
        and not heap[0][3].tight
    ):
        _, n, box, lb = heapq.heappop(heap)
        lb = tighten(box, lb, best_lower)
        heapq.heappush(heap, (key(lb), n, box, lb))
    _, _, worst, wlb = heap[0]
    return Subdivision(
        upper=float(wlb.upper),
        lower=best_lower,
        point=best_point if best_point is not None else worst.centre(),
        leaves=len(heap),
        outcome=outcome,
        seconds=time.process_time() - t0,
        worst=worst,
    )


def structured_shares(
    M: ArrayLike, q_scale: ArrayLike, w_scale: ArrayLike, steps: int = 10
) -> tuple[float, FloatArray]:
    """D-scaled gain of ``M`` and the share of each scale's rows in the top left singular
    vector of the scaled matrix (module docstring).

    Row ``i`` of ``M`` carries the scale ``q_scale[i]`` and column ``j`` the scale
    ``w_scale[j]`` (one scale per scalar of the structure: the output and the input of one
    uncertain scalar share it), chosen by Osborne balancing of the scaled row and column
    norms of each scale (damped simultaneous sweeps).

    Parameters
    ----------
    M : array_like, shape (nq, nw)
        The loop's error channels at the point where the certificate failed (complex).
    q_scale : array_like of int, shape (nq,)
        Scale index of each row, in ``range(n)``.
    w_scale : array_like of int, shape (nw,)
        Scale index of each column.
    steps : int
        Balancing sweeps.

    Returns
    -------
    (float, numpy.ndarray)
        The scaled gain and ``||u_s||^2`` per scale (they sum to 1).
    """
    A = np.asarray(M, dtype=complex)
    gq, gw = np.asarray(q_scale, dtype=int), np.asarray(w_scale, dtype=int)
    n = int(max(gq.max(initial=-1), gw.max(initial=-1))) + 1
    Sq = np.zeros((A.shape[0], n))
    Sq[np.arange(A.shape[0]), gq] = 1.0
    Sw = np.zeros((A.shape[1], n))
    Sw[np.arange(A.shape[1]), gw] = 1.0
    ld = np.zeros(n)
    for _ in range(steps):
        A2 = np.abs(_scaled(A, gq, gw, ld)) ** 2
        rows, cols = A2.sum(axis=1) @ Sq, A2.sum(axis=0) @ Sw
        ok = (rows > 1e-300) & (cols > 1e-300)
        # half of each scale's own balancing step: updating all scales at once with the full
        # step overshoots (a scale and the one it couples to both move)
        ld = ld + np.where(
            ok, 0.125 * (np.log(np.where(ok, cols, 1.0)) - np.log(np.where(ok, rows, 1.0))), 0.0
        )
    U, s, _ = np.linalg.svd(_scaled(A, gq, gw, ld))
    return float(s[0]), (np.abs(U[:, 0]) ** 2) @ Sq


def _scaled(A: np.ndarray, gq: np.ndarray, gw: np.ndarray, ld: FloatArray) -> np.ndarray:
    d = np.exp(ld)
    return d[gq][:, None] * A / d[gw][None, :]
