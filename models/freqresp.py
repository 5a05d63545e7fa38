"""Fast frequency responses of G(s) = C (sI - A)^-1 (B0 + s B1 + s^2 B2) + D0 + s D1 + s^2 D2.

The polynomial input matrices let the root-pitch *angle* input of thesis Eq. 3.1
(G_theta = s^2 G_theta_ddot) be evaluated exactly without the double integrator at s = 0.

Method: one eigendecomposition A = V diag(l) V^-1, then every frequency costs an elementwise
product (a batched modal sum).  When V is ill-conditioned (defective or nearly defective A,
cond(V) above ``max_condition``) the response is computed by batched direct solves instead.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "DIRECT_POINTS",
    "frequency_response",
]

#: With ``method="auto"``, up to this many frequencies are solved directly: one complex solve
#: of the model's size costs about 1/20 of the eigendecomposition and condition estimate the
#: modal sum needs (the T-matrix at one harmonic is one solve).
DIRECT_POINTS = 8


def _poly(mats, s):
    """sum_k s^k mats[k] for a batch of s: returns (F, ...) arrays."""
    out = None
    for k, m in enumerate(mats):
        if m is None:
            continue
        term = (s**k)[:, None, None] * m[None, :, :]
        out = term if out is None else out + term
    return out


def frequency_response(
    A: np.ndarray,
    Bs,
    C: np.ndarray,
    Ds,
    s: np.ndarray,
    *,
    max_condition: float = 1e8,
    method: str = "auto",
) -> np.ndarray:
    """Complex response (len(s), p, m) at Laplace points ``s`` (here s = j omega/Omega).

    G(s) = C (sI - A)^-1 (B0 + s B1 + s^2 B2) + D0 + s D1 + s^2 D2.

    Parameters
    ----------
    A : numpy.ndarray, shape (n, n)
        State matrix (psi time: rates per rev).
    Bs : sequence of array_like or None
        ``(B0, B1, B2)``, each (n, m) or ``None`` for zero (at least one given).
    C : numpy.ndarray, shape (p, n)
        Output matrix.
    Ds : sequence of array_like or None
        ``(D0, D1, D2)``, each (p, m) or ``None`` for zero.
    s : array_like, complex
        Laplace points, normalized by Omega (s = j omega/Omega for a frequency response).
    max_condition : float, optional
        With ``method="auto"``, the largest condition number of the eigenvector matrix V for
        which the modal sum is used; above it, direct solves.
    method : str, optional
        ``"auto"`` (direct solves for up to :data:`DIRECT_POINTS` points, else the modal sum
        with a conditioning check), ``"modal"`` (always the modal sum) or ``"solve"``
        (batched direct solves).

    Returns
    -------
    numpy.ndarray, complex, shape (len(s), p, m)
    """
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    Bs = [None if b is None else np.asarray(b, dtype=float) for b in Bs]
    Ds = [None if d is None else np.asarray(d, dtype=float) for d in Ds]
    n = A.shape[0]
    p = C.shape[0]
    m = next(b.shape[1] for b in Bs if b is not None)
    D = _poly(Ds, s)
    if D is None:
        D = np.zeros((s.size, p, m), dtype=complex)
    if n == 0:
        return D
    if method == "auto" and s.size <= DIRECT_POINTS:
        method = "solve"  # a few points: direct solves beat one eigendecomposition
    if method in ("auto", "modal"):
        lam, V = np.linalg.eig(A)
        cond = np.linalg.cond(V)
        if method == "modal" or cond < max_condition:
            # residue form: G(s) = sum_k s^k sum_i R_k,i / (s - l_i) + D(s), one matmul per k
            Ct = C @ V  # (p, n)
            Rinv = 1.0 / (s[:, None] - lam[None, :])  # (F, n)
            G = D.astype(complex)
            for k, b in enumerate(Bs):
                if b is None:
                    continue
                Bt = np.linalg.solve(V, b)  # (n, m)
                res = (Ct.T[:, :, None] * Bt[:, None, :]).reshape(n, p * m)
                G = G + (s**k)[:, None, None] * (Rinv @ res).reshape(s.size, p, m)
            return G
    # direct solves: one point at a time for a few points (no batched copies of A)
    Bsum = _poly(Bs, s)
    if s.size <= DIRECT_POINTS:
        out = np.empty((s.size, p, m), dtype=complex)
        diag = np.arange(n) * (n + 1)
        for i, si in enumerate(s):
            M = -A.astype(complex)
            M.flat[diag] += si
            out[i] = C @ np.linalg.solve(M, Bsum[i]) + D[i]
        return out
    eye = np.eye(n)
    out = np.empty((s.size, p, m), dtype=complex)
    chunk = max(1, 4_000_000 // (n * n))
    for i in range(0, s.size, chunk):
        ss = s[i : i + chunk]
        X = np.linalg.solve(ss[:, None, None] * eye[None] - A[None], Bsum[i : i + chunk])
        out[i : i + chunk] = np.einsum("pn,fnm->fpm", C, X) + D[i : i + chunk]
    return out
