"""The structured small-gain certificate of the guaranteed bound (issue 18): its scaled gain in
the error channels' independent directions, and its full D-scales on repeated scalars.

References
----------
* The scaled gain ``sigma(D M(z) D^-1)`` of the loop's linear fractional form, ``M(z) = C (zI -
  A)^-1 B + D`` in the basis where every cos/sin pair's ``D(delta)`` is ``diag(delta, conj
  delta)``, computed here by brute force (dense resolvent, full SVD) from the loop's matrices
  and the D-scales themselves (diagonal times a full block on every repeated scalar).
* Packard, A., Doyle, J., "The complex structured singular value", Automatica 29(1), 1993:
  for a complex structure ``mu(M) = max rho(M Delta)`` over the unit-bounded structured
  ``Delta`` (Sec. 6), and ``mu(M) <= sigma(D M D^-1)`` for every ``D`` commuting with the
  structure (Sec. 7); the commutant of a repeated scalar ``delta I_k`` holds every invertible
  k x k matrix, so full scales can only lower the bound of diagonal ones, never below ``mu``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hhc.analysis import uncertainty as U
from hhc.analysis.loop import steady_tmatrix
from hhc.controllers.tmatrix import HHCDesign
from hhc.core.discrete import discretize
from hhc.core.plant import make_plant
from hhc.models import FlightCondition

_U2 = np.array([[1.0, 1.0], [1.0j, -1.0j]]) / math.sqrt(2.0)


def _pair_basis(sys):
    """Unitary ``Uq, Uw`` with ``D(delta) = U2 diag(delta, conj delta) U2^H`` on every pair."""
    Uq = np.eye(sys.C.shape[0], dtype=complex)
    Uw = np.eye(sys.B.shape[1], dtype=complex)
    for b in sys.blocks:
        if b.kind == "complex":
            Ub = np.kron(np.eye(len(b.q) // 2), _U2)
            Uq[np.ix_(b.q, b.q)] = Ub
            Uw[np.ix_(b.w, b.w)] = Ub
    return Uq, Uw


def _scale_matrix(d, Ys, classes, side):
    """The dense D-scale of one point: ``diag(d)``, then each class's blocks on their rows."""
    D = np.diag(d).astype(complex)
    for (cq, cw), Y in zip(classes, Ys, strict=True):
        for idx, Yb in zip(cq if side == "q" else cw, Y, strict=True):
            D[idx, :] = Yb @ D[idx, :]
    return D


@pytest.fixture(scope="module")
def wide_certificate():
    """H-34 hover on both actuator sets: a wide T whose per-element error appears twice
    (``E du`` and ``E' q2``) and a relative weight's real scalar (repeated six times)."""
    dp = discretize(make_plant("h34", FlightCondition(0.0), actuators="both"), 64)
    T = steady_tmatrix(dp)
    design = HHCDesign().for_model(T)
    cert, _, _ = U._certificate(dp, design, U.PerElementUncertainty(20.0, (0.9, 1.1)), None)
    return U._Certificate(cert.sys, full_scales=True)


def test_factored_scaled_gain_equals_brute_force(wide_certificate):
    """The certificate's gain (in the channels' rq = 24 independent directions instead of
    nq = 78 channels, block-sparse Gram matrices) equals ``sigma(D M D^-1)`` of the dense
    transfer for random diagonal and full block scales, to 1e-9."""
    cert = wide_certificate
    sys = cert.sys
    assert sys.Lq is not None and sys.Lq.shape[1] < sys.C.shape[0]  # the factors are used
    assert cert.classes  # repeated scalars: full block scales
    rng = np.random.default_rng(3)
    z = 0.8 * np.exp(1j * np.array([0.05, 0.9, 2.2, 3.1]))
    K = z.size
    for full in (False, True):
        sc = cert._unit(K)
        sc[0] = rng.normal(0.0, 0.7, sc[0].shape)
        if full:
            for Y in sc[1:]:
                Y += 0.4 * (rng.normal(size=Y.shape) + 1j * rng.normal(size=Y.shape))
        got = cert.gain(z, sc)
        Uq, Uw = _pair_basis(sys)
        d = np.exp(sc[0])
        ns = sys.A.shape[0]
        for k in range(K):
            M = sys.C @ np.linalg.solve(z[k] * np.eye(ns) - sys.A, sys.B) + sys.D
            Mu = Uq.conj().T @ M @ Uw
            Dq = _scale_matrix(d[k, cert.gq], [Y[k] for Y in sc[1:]], cert.classes, "q")
            Dw = _scale_matrix(d[k, cert.gw], [Y[k] for Y in sc[1:]], cert.classes, "w")
            brute = np.linalg.svd(Dq @ Mu @ np.linalg.inv(Dw), compute_uv=False)[0]
            assert got[k] == pytest.approx(brute, rel=1e-9)
            assert got[k] >= brute * (1 - 1e-12)  # rounded up: a bound


def _static_loop(M, blocks):
    """A loop LFT with no dynamics felt by the error: ``M(z) = M`` for every ``z``."""
    n = M.shape[0]
    return U._LoopLft(
        A=np.array([[0.2]]),
        B=np.zeros((1, n)),
        C=np.zeros((n, 1)),
        D=M,
        blocks=blocks,
        order=1,
    )


def test_full_scales_never_looser_than_diagonal_and_above_brute_force_mu():
    """A repeated complex scalar on two cos/sin pairs (the E / E' double appearance) and a
    repeated real scalar of three channels: the certificate's gain at infinity with full
    block scales is never above the one with diagonal scales (they start from its end and
    keep their best), and never below the brute-force
    ``max rho(M Delta)`` over the relaxed structure (``delta_1 I_2 (+) delta_2 I_2 (+)
    delta_3 I_3`` in the pair basis; its maximum is on the unit torus) nor over the true one
    (``I_2 (x) D(delta)`` and a real ``d``)."""
    rng = np.random.default_rng(11)
    blocks = (
        U._Block("complex", (0, 1, 2, 3), (0, 1, 2, 3)),
        U._Block("real", (4, 5, 6), (4, 5, 6)),
    )
    M0 = rng.normal(size=(7, 7))
    diag0 = U._Certificate(_static_loop(M0, blocks), full_scales=False).infinity_gain
    M = 1.3 * M0 / diag0  # diagonal scales end at 1.3: the full ones are tried
    diag = U._Certificate(_static_loop(M, blocks), full_scales=False)
    full = U._Certificate(_static_loop(M, blocks), full_scales=True)
    assert diag.infinity_gain == pytest.approx(1.3, rel=1e-6)
    assert full.infinity_gain <= diag.infinity_gain * (1 + 1e-12)
    # brute force, relaxed structure in the pair basis: entries (0, 2) carry delta_1, (1, 3)
    # delta_2 (the conjugate's place), (4, 5, 6) delta_3
    Uq, Uw = _pair_basis(diag.sys)
    Mu = Uq.conj().T @ M @ Uw
    ph = np.exp(2j * np.pi * np.arange(24) / 24)
    d1, d2, d3 = (a.ravel() for a in np.meshgrid(ph, ph, ph, indexing="ij"))
    Dl = np.zeros((d1.size, 7), dtype=complex)
    Dl[:, [0, 2]] = d1[:, None]
    Dl[:, [1, 3]] = d2[:, None]
    Dl[:, 4:] = d3[:, None]
    relaxed = np.max(np.abs(np.linalg.eigvals(Mu[None] * Dl[:, None, :])))
    # the true structure: real 2 x 2 D(delta) on both pairs and a real d (its extremes)
    th = 2 * np.pi * np.arange(360) / 360
    true = 0.0
    for d in (-1.0, 1.0):
        Dt = np.zeros((th.size, 7, 7))
        for i in (0, 2):
            Dt[:, i, i] = Dt[:, i + 1, i + 1] = np.cos(th)
            Dt[:, i, i + 1], Dt[:, i + 1, i] = np.sin(th), -np.sin(th)
        Dt[:, 4:, 4:] = d * np.eye(3)
        true = max(true, float(np.max(np.abs(np.linalg.eigvals(M[None] @ Dt)))))
    mu_lower = max(relaxed, true)  # the true set lies in the relaxed one: both bound its mu
    assert full.infinity_gain >= mu_lower
    # and here they close most of the diagonal scales' gap to mu (1.300 -> 1.288, mu >= 1.286)
    assert diag.infinity_gain - full.infinity_gain >= 0.5 * (diag.infinity_gain - mu_lower)
