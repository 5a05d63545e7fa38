"""Multi-blade coordinates and the blade-frame map of fixed-frame N/rev inputs.

Conventions (``docs/conventions.md``):

* Blade ``q = 0..N-1`` sits at ``psi_q = psi + 2 pi q / N`` where ``psi`` is the fixed-frame
  reference azimuth (rad).
* Blade ``q`` deflection: ``delta_q(psi) = x_0(psi) + x_c(psi) cos psi_q + x_s(psi) sin psi_q``
  with each fixed-frame input ``x(psi) = x_trim + x_Nc cos(N psi) + x_Ns sin(N psi)``; a
  fixed-frame N/rev input gives (N-1), N and (N+1)/rev in the blade.
* The six-vector of one actuator's N/rev inputs is always ordered
  ``u6 = [x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns]`` and a trim triple is ``(x0, xc, xs)``.
  Units are whatever the caller uses (degrees for user-facing inputs); nothing here rescales.

Decisions
---------
* ``n_blades >= 3`` is required everywhere.  The MBC expansion keeps only ``(x_0, x_c, x_s)``;
  for ``N <= 2`` the summation operators of thesis Eq. B.1-B.3 are not a left inverse of the
  expansion (``sum_q cos 2 psi_q != 0``), so the round trip would silently be wrong.
* ``n_harmonic`` (the fixed-frame harmonic ``N``) is independent of ``n_blades``.  For
  ``n_harmonic % n_blades == 0`` (the usual b/rev HHC) every blade sees the same history in its
  own azimuth; otherwise blade ``q`` sees the blade-0 history with each ``(Nc, Ns)`` pair rotated
  by ``2 pi q N / n_blades``.  Functions taking a ``blade`` argument handle this, and
  :func:`peak_blade_deflection` maximises over all blades.
* All invalid arguments raise :class:`hhc.errors.InputError`, a :class:`ValueError`.
"""

from __future__ import annotations

import functools
from numbers import Integral

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hhc._validation import check_int
from hhc.core._args import (
    TWO_PI,
    FloatArray,
)
from hhc.core._args import interleave as _interleave
from hhc.core._args import n_blades_arg as _n_blades_arg
from hhc.core._args import real_array as _real_array
from hhc.core._args import u6_arg as _u6_arg
from hhc.core._args import u6_trim_args as _u6_trim_args
from hhc.errors import InputError

__all__ = [
    "BladePeak",
    "blade_deflection_histories",
    "blade_deflection_matrix",
    "blade_trim_deflection",
    "blades_to_mbc",
    "mbc_to_blades",
    "peak_blade_deflection",
    "rotating_frame_components",
    "rotating_frame_matrix",
]


# --------------------------------------------------------------------------------------------
# multiblade coordinates
# --------------------------------------------------------------------------------------------


def _blade_offsets(n_blades: int, ndim: int) -> FloatArray:
    """``2 pi q / N`` for ``q = 0..N-1``, shaped ``(N, 1, ..., 1)`` with ``ndim`` trailing ones."""
    return (TWO_PI * np.arange(n_blades) / n_blades).reshape((n_blades,) + (1,) * ndim)


def mbc_to_blades(
    x0: ArrayLike, xc: ArrayLike, xs: ArrayLike, psi: ArrayLike, n_blades: int
) -> FloatArray:
    """Blade-frame values from multiblade (fixed-frame) coordinates.

    ``x_q = x0 + xc cos psi_q + xs sin psi_q`` with ``psi_q = psi + 2 pi q / N``.

    Parameters
    ----------
    x0, xc, xs : array_like
        Collective, cosine and sine MBC coordinates (any units), mutually broadcastable with
        ``psi``.
    psi : array_like
        Fixed-frame reference azimuth (rad), i.e. the azimuth of blade 0.
    n_blades : int
        Number of blades ``N >= 3``.

    Returns
    -------
    ndarray, shape (n_blades, ...)
        ``x_q`` for each blade ``q`` (trailing axes: the broadcast shape of the inputs).

    Raises
    ------
    InputError
        If ``n_blades < 3``, the inputs do not broadcast, or any input is not finite.
    """
    nb = _n_blades_arg(n_blades)
    arrs = [_real_array(name, v) for name, v in (("x0", x0), ("xc", xc), ("xs", xs), ("psi", psi))]
    try:
        a0, ac, as_, ps = np.broadcast_arrays(*arrs)
    except ValueError:
        shapes = ", ".join(str(a.shape) for a in arrs)
        raise InputError(f"x0, xc, xs, psi must broadcast together, got {shapes}") from None
    psi_q = ps[None] + _blade_offsets(nb, ps.ndim)
    return a0[None] + ac[None] * np.cos(psi_q) + as_[None] * np.sin(psi_q)


def blades_to_mbc(
    xq: ArrayLike, psi: ArrayLike, n_blades: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Multiblade coordinates from blade values (thesis Eq. B.1-B.3).

    ``x0 = (1/N) sum_q x_q``, ``xc = (2/N) sum_q x_q cos psi_q``,
    ``xs = (2/N) sum_q x_q sin psi_q``.  For ``N >= 3`` this is the exact left inverse of
    :func:`mbc_to_blades` (reactionless/differential modes are dropped, thesis B.5).

    Parameters
    ----------
    xq : array_like, shape (n_blades, ...)
        Blade values, axis 0 indexed by blade ``q``.
    psi : array_like
        Fixed-frame reference azimuth (rad), broadcastable with ``xq.shape[1:]``.
    n_blades : int
        Number of blades ``N >= 3``.

    Returns
    -------
    x0, xc, xs : ndarray
        MBC coordinates, shape ``broadcast(xq.shape[1:], psi.shape)``, units of ``xq``.

    Raises
    ------
    InputError
        If ``n_blades < 3``, ``xq.shape[0] != n_blades``, shapes do not broadcast, or an input
        is not finite.
    """
    nb = _n_blades_arg(n_blades)
    x = _real_array("xq", xq)
    ps = _real_array("psi", psi)
    if x.ndim == 0 or x.shape[0] != nb:
        raise InputError(
            f"xq must have shape (n_blades={nb}, ...) with blades on axis 0, got shape {x.shape}"
        )
    try:
        base = np.broadcast_shapes(x.shape[1:], ps.shape)
    except ValueError:
        raise InputError(
            f"psi of shape {ps.shape} does not broadcast with xq.shape[1:] = {x.shape[1:]}"
        ) from None
    x = np.broadcast_to(x, (nb, *base))
    psi_q = np.broadcast_to(ps, base)[None] + _blade_offsets(nb, len(base))
    x0 = x.mean(axis=0)
    xc = (2.0 / nb) * np.sum(x * np.cos(psi_q), axis=0)
    xs = (2.0 / nb) * np.sum(x * np.sin(psi_q), axis=0)
    return x0, xc, xs


# --------------------------------------------------------------------------------------------
# blade-frame map of fixed-frame N/rev inputs
# --------------------------------------------------------------------------------------------


def _blade_arg(blade: object, n_blades: int) -> int:
    if isinstance(blade, bool) or not isinstance(blade, Integral) or not 0 <= int(blade) < n_blades:
        raise InputError(f"blade must be an integer in [0, {n_blades - 1}], got {blade!r}")
    return int(blade)


def _blade_phase(n_blades: int, n_harmonic: int, blade: int) -> float:
    """Phase lag ``alpha_q = 2 pi q N / n_blades`` (mod 2 pi) of blade ``q``'s N/rev inputs."""
    return TWO_PI * ((blade * n_harmonic) % n_blades) / n_blades


def _rotate_pairs(u6: FloatArray, alpha: ArrayLike) -> FloatArray:
    """Rotate each ``(Nc, Ns)`` pair so that ``c' + j s' = (c + j s) exp(j alpha)``.

    Blade ``q`` in its own azimuth sees the blade-0 history of ``_rotate_pairs(u6, alpha_q)``.
    """
    alpha = np.asarray(alpha, dtype=np.float64)[..., None]
    c, s = u6[..., 0::2], u6[..., 1::2]
    ca, sa = np.cos(alpha), np.sin(alpha)
    return _interleave(c * ca - s * sa, c * sa + s * ca)


def blade_deflection_matrix(
    n_blades: int, n_harmonic: int, psi: ArrayLike, blade: int = 0
) -> FloatArray:
    """Linear map from one actuator's N/rev MBC inputs to a blade's deflection.

    ``delta_q(psi_q) = H(psi_q) @ u6 + blade_trim_deflection(trim, psi_q)`` with
    ``u6 = [x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns]``, evaluated at the blade's own azimuth
    ``psi_q``.  With ``theta = N psi_q - alpha_q`` (``alpha_q = 2 pi q N / n_blades``, which is
    ``N`` times the fixed-frame reference azimuth ``psi_q - 2 pi q / n_blades``):

    ``H = [cos th, sin th, cos th cos psi_q, sin th cos psi_q, cos th sin psi_q, sin th sin psi_q]``
    (``th = theta``).

    For ``n_harmonic % n_blades == 0`` ``alpha_q = 0``: every blade sees the same history.

    Parameters
    ----------
    n_blades : int
        Number of blades ``>= 3``.
    n_harmonic : int
        Fixed-frame input harmonic ``N >= 1`` (per rev).
    psi : array_like
        Blade azimuth ``psi_q`` (rad, blade frame), any shape.
    blade : int, optional
        Blade index ``q`` in ``[0, n_blades - 1]``; default blade 0 (``psi_0 = psi``).

    Returns
    -------
    ndarray, shape (psi.shape + (6,))
        ``H``, deflection (units of the inputs, degrees for flaps) per unit input.

    Raises
    ------
    InputError
        If ``n_blades < 3``, ``n_harmonic < 1``, ``blade`` is out of range or ``psi`` is not
        finite.
    """
    nb = _n_blades_arg(n_blades)
    n = check_int("n_harmonic", n_harmonic, 1)
    q = _blade_arg(blade, nb)
    phi = _real_array("psi", psi)
    theta = n * phi - _blade_phase(nb, n, q)
    cn, sn = np.cos(theta), np.sin(theta)
    c1, s1 = np.cos(phi), np.sin(phi)
    return np.stack([cn, sn, cn * c1, sn * c1, cn * s1, sn * s1], axis=-1)


def blade_trim_deflection(
    trim_0: ArrayLike, trim_c: ArrayLike, trim_s: ArrayLike, psi: ArrayLike
) -> FloatArray:
    """Steady (trim) part of a blade deflection, ``trim_0 + trim_c cos psi + trim_s sin psi``.

    Identical for every blade when ``psi`` is the blade's own azimuth ``psi_q``.

    Parameters
    ----------
    trim_0, trim_c, trim_s : array_like
        Trim MBC inputs (collective, cosine, sine), e.g. degrees; broadcastable with ``psi``.
    psi : array_like
        Blade azimuth (rad, blade frame).

    Returns
    -------
    ndarray
        Trim deflection, broadcast shape, units of the inputs.

    Raises
    ------
    InputError
        If inputs are not finite or do not broadcast.
    """
    arrs = [
        _real_array(name, v)
        for name, v in (("trim_0", trim_0), ("trim_c", trim_c), ("trim_s", trim_s), ("psi", psi))
    ]
    try:
        t0, tc, ts, phi = np.broadcast_arrays(*arrs)
    except ValueError:
        shapes = ", ".join(str(a.shape) for a in arrs)
        raise InputError(
            f"trim_0, trim_c, trim_s, psi must broadcast together, got {shapes}"
        ) from None
    return t0 + tc * np.cos(phi) + ts * np.sin(phi)


def blade_deflection_histories(
    u6: ArrayLike,
    n_blades: int,
    n_harmonic: int,
    psi: ArrayLike,
    trim: ArrayLike = (0.0, 0.0, 0.0),
) -> FloatArray:
    """Deflection of every blade at the fixed-frame reference azimuth ``psi``.

    Evaluates ``x(psi) = x_trim + x_Nc cos N psi + x_Ns sin N psi`` for ``x = x0, xc, xs`` and
    then ``delta_q = x0 + xc cos psi_q + xs sin psi_q`` with ``psi_q = psi + 2 pi q / n_blades``.
    Meant for checking and plotting; :func:`blade_deflection_matrix` is the blade-own-azimuth
    form.

    Parameters
    ----------
    u6 : array_like, shape (..., 6)
        ``[x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns]`` (e.g. degrees); leading batch axes.
    n_blades : int
        Number of blades ``>= 3``.
    n_harmonic : int
        Fixed-frame input harmonic ``N >= 1``.
    psi : array_like
        Fixed-frame reference azimuth (rad), any shape.
    trim : array_like, shape (..., 3), optional
        Trim ``(x0, xc, xs)``, batch axes broadcast with those of ``u6``.

    Returns
    -------
    ndarray, shape (batch + (n_blades,) + psi.shape)
        ``delta_q(psi)``, units of the inputs.

    Raises
    ------
    InputError
        On wrong shapes (``u6`` last axis not 6, ``trim`` last axis not 3, batch axes not
        broadcastable), ``n_blades < 3``, ``n_harmonic < 1`` or non-finite input.
    """
    nb = _n_blades_arg(n_blades)
    n = check_int("n_harmonic", n_harmonic, 1)
    u, t, batch = _u6_trim_args(u6, trim)
    ps = _real_array("psi", psi)
    expand = (1,) * ps.ndim
    u = np.broadcast_to(u, (*batch, 6)).reshape(*batch, *expand, 6)
    t = np.broadcast_to(t, (*batch, 3)).reshape(*batch, *expand, 3)
    cn, sn = np.cos(n * ps), np.sin(n * ps)
    x0 = t[..., 0] + u[..., 0] * cn + u[..., 1] * sn
    xc = t[..., 1] + u[..., 2] * cn + u[..., 3] * sn
    xs = t[..., 2] + u[..., 4] * cn + u[..., 5] * sn
    out = mbc_to_blades(x0, xc, xs, ps, nb)
    return np.moveaxis(out, 0, len(batch))


def rotating_frame_matrix() -> FloatArray:
    """Real map from ``u6`` to the (N-1), N, (N+1)/rev cos/sin parts of the blade-0 deflection.

    ``[c_{N-1}, s_{N-1}, c_N, s_N, c_{N+1}, s_{N+1}] = R @ u6`` where blade 0's harmonic part is
    ``sum_k c_k cos(k psi) + s_k sin(k psi)`` in its own azimuth (rad).  Explicitly
    ``c_{N-1} = (xc_Nc + xs_Ns)/2``, ``s_{N-1} = (xc_Ns - xs_Nc)/2``, ``c_N = x0_Nc``,
    ``s_N = x0_Ns``, ``c_{N+1} = (xc_Nc - xs_Ns)/2``, ``s_{N+1} = (xc_Ns + xs_Nc)/2``
    (independent of ``N``; for ``N = 1`` the ``s_0`` row multiplies ``sin 0 = 0``).

    Returns
    -------
    ndarray, shape (6, 6)
        ``R`` (dimensionless).
    """
    h = 0.5
    return np.array(
        [
            [0, 0, h, 0, 0, h],
            [0, 0, 0, h, -h, 0],
            [1, 0, 0, 0, 0, 0],
            [0, 1, 0, 0, 0, 0],
            [0, 0, h, 0, 0, -h],
            [0, 0, 0, h, h, 0],
        ],
        dtype=np.float64,
    )


def rotating_frame_components(
    u6: ArrayLike, n_harmonic: int, *, n_blades: int | None = None, blade: int = 0
) -> dict[int, NDArray[np.complex128]]:
    """Complex amplitudes of the (N-1), N and (N+1)/rev parts of a blade's deflection.

    Component ``k`` of the blade history in its own azimuth is
    ``c_k cos(k psi) + s_k sin(k psi) = Re(A_k exp(j k psi))`` with ``A_k = c_k - j s_k``,
    so ``|A_k|`` is the amplitude and ``A_k = 2 X_k / K`` for the FFT ``X`` of ``K`` samples over
    one revolution (``A_0 = X_0 / K`` is real).  The trim part (0 and 1/rev) is not included.

    Parameters
    ----------
    u6 : array_like, shape (..., 6)
        ``[x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns]`` (e.g. degrees).
    n_harmonic : int
        Fixed-frame input harmonic ``N >= 1``.
    n_blades : int, optional
        Needed only for ``blade != 0`` (blade phase ``2 pi q N / n_blades``).
    blade : int, optional
        Blade index ``q``; default 0.

    Returns
    -------
    dict of int to ndarray
        ``{N-1: A_{N-1}, N: A_N, N+1: A_{N+1}}``, each complex of shape ``u6.shape[:-1]``,
        units of ``u6``.

    Raises
    ------
    InputError
        If ``u6`` has the wrong shape or is not finite, ``n_harmonic < 1``, or ``blade != 0``
        without a valid ``n_blades``.
    """
    n = check_int("n_harmonic", n_harmonic, 1)
    u = _u6_arg(u6)
    if blade != 0 or n_blades is not None:
        if n_blades is None:
            raise InputError(f"n_blades (>= 3) is required for blade={blade!r} != 0")
        nb = _n_blades_arg(n_blades)
        u = _rotate_pairs(u, _blade_phase(nb, n, _blade_arg(blade, nb)))
    cs = u @ rotating_frame_matrix().T
    out = {k: cs[..., 2 * i] - 1j * cs[..., 2 * i + 1] for i, k in enumerate((n - 1, n, n + 1))}
    if n == 1:
        out[0] = out[0].real + 0j
    return out


class BladePeak:
    """The steady peak ``max_{blades, psi} |delta_q(psi)|`` of one rotor's actuator harmonics.

    Each blade's deflection is a trigonometric polynomial in its azimuth with the harmonics
    0, 1 (trim) and N - 1, N, N + 1 (the N/rev inputs), linear in ``(u6, trim)``.  The
    coefficient map of every blade is fitted once from :func:`blade_deflection_histories` at
    ``4 (N + 2)`` azimuths (exact: the polynomial has those harmonics only); a call evaluates the
    batch at ``n_samples`` azimuths and takes three safeguarded Newton steps on ``p' = 0`` from
    every grid local maximum of ``|p|`` (each maximum of the polynomial lies within a spacing of
    one; the default ``max(64, 16 (N + 1))`` samples resolve the degree ``N + 1`` at 16 per
    period).  The result is at least the sampled peak.  :func:`peak_blade_deflection` is the
    checked entry; the limiters call an instance directly (:meth:`of` caches one per rotor).

    Parameters
    ----------
    n_blades : int
        Number of blades ``>= 3``.
    n_harmonic : int
        Fixed-frame input harmonic ``N >= 1``.
    n_samples : int, optional
        Azimuth samples per revolution, ``> 2 (N + 1)``.
    """

    def __init__(self, n_blades: int, n_harmonic: int, n_samples: int | None = None) -> None:
        nb = _n_blades_arg(n_blades)
        N = check_int("n_harmonic", n_harmonic, 1)
        self.k = np.array(sorted({0, 1, N - 1, N, N + 1}), dtype=float)
        n_fit = 4 * (N + 2)
        psi = TWO_PI * np.arange(n_fit) / n_fit
        basis = np.eye(9)
        H = blade_deflection_histories(basis[:, :6], nb, N, psi, trim=basis[:, 6:])
        # least squares onto cos / sin of the harmonics: exact (the polynomial has them only)
        E = np.exp(1j * np.outer(psi, self.k))
        A = np.hstack([E.real, -E.imag])  # p = Re(c e^{jk psi}) = c_r cos - c_i sin
        coef = np.linalg.lstsq(A, H.reshape(-1, n_fit).T, rcond=None)[0]  # (2 nk, nb 9)
        nk = self.k.size
        c = coef[:nk] + 1j * coef[nk:]
        self.C = c.T.reshape(9, nb, nk).transpose(1, 2, 0)  # (nb, nk, 9)
        if n_samples is None:
            self.M = max(64, 16 * (N + 1))
        else:
            self.M = check_int("n_samples", n_samples, 1)
            if self.M <= 2 * (N + 1):
                raise InputError(f"n_samples must exceed 2*degree = {2 * (N + 1)}; got {self.M}")
        self.grid = TWO_PI * np.arange(self.M) / self.M
        self.E = np.exp(1j * np.outer(self.k, self.grid))  # (nk, M)

    @staticmethod
    @functools.lru_cache(maxsize=32)
    def of(n_blades: int, n_harmonic: int, n_samples: int | None = None) -> BladePeak:
        """The cached evaluator of a rotor (same arguments as the class)."""
        return BladePeak(n_blades, n_harmonic, n_samples)

    def __call__(self, u6: ArrayLike, trim: ArrayLike = (0.0, 0.0, 0.0)) -> FloatArray:
        """Peaks of ``u6`` (..., 6) with ``trim`` (..., 3) (unchecked), batch shape
        ``broadcast(u6, trim)[:-1]``.

        The limiters call it with one vector at a time, tens of times per run: the few
        operations are written for that (no rolled copies, one maximum per batch entry), the
        arithmetic of every value unchanged."""
        V = np.asarray(u6, dtype=float)
        t = np.asarray(trim, dtype=float)
        if V.ndim == 1 and t.ndim == 1:
            batch: tuple[int, ...] = ()
            x = np.concatenate([V, t])[None, :]
        else:
            batch = np.broadcast_shapes(V.shape[:-1], t.shape[:-1])
            x = np.concatenate(
                [
                    np.broadcast_to(V, (*batch, 6)).reshape(-1, 6),
                    np.broadcast_to(t, (*batch, 3)).reshape(-1, 3),
                ],
                axis=1,
            )
        c = np.einsum("qkj,bj->bqk", self.C, x)  # (B, nb, nk)
        a = np.abs((c @ self.E).real)  # (B, nb, M)
        out = a.max(axis=(1, 2))
        # the grid's local maxima along the (periodic) azimuth: a >= both neighbours
        peak = np.empty(a.shape, dtype=bool)
        np.greater_equal(a[..., 1:], a[..., :-1], out=peak[..., 1:])
        np.greater_equal(a[..., :1], a[..., -1:], out=peak[..., :1])
        peak[..., :-1] &= a[..., :-1] >= a[..., 1:]
        peak[..., -1:] &= a[..., -1:] >= a[..., :1]
        b, q, i = np.nonzero(peak)
        cc, psi, k = c[b, q], self.grid[i], self.k
        h = TWO_PI / self.M
        jk, k2 = 1j * k, -(k**2)
        for _ in range(3):
            e = cc * np.exp(1j * k[None, :] * psi[:, None])
            d1 = (jk * e).real.sum(-1)
            d2 = (k2 * e).real.sum(-1)
            step = -d1 / np.where(d2 != 0, d2, np.inf)
            psi = psi + np.minimum(np.maximum(step, -h), h)
        val = np.abs((cc * np.exp(1j * k[None, :] * psi[:, None])).real.sum(-1))
        if out.size == 1:
            out[0] = max(out[0], val.max()) if val.size else out[0]
        else:
            np.maximum.at(out, b, val)
        return out.reshape(batch)


def peak_blade_deflection(
    u6: ArrayLike,
    n_blades: int,
    n_harmonic: int,
    trim: ArrayLike = (0.0, 0.0, 0.0),
    n_samples: int | None = None,
) -> FloatArray:
    """Peak ``|delta_q(psi)|`` over azimuth and over all blades.

    The deflection is a trigonometric polynomial of degree ``D = N + 1`` (orders 0 and 1 from
    trim; N-1, N, N+1 from ``u6``); :class:`BladePeak` samples it and refines every grid
    maximum by Newton steps (accuracy ~1e-15 relative).  When ``n_harmonic % n_blades != 0``
    blades see phase-rotated histories and the maximum over all of them is returned.

    Parameters
    ----------
    u6 : array_like, shape (..., 6)
        ``[x0_Nc, x0_Ns, xc_Nc, xc_Ns, xs_Nc, xs_Ns]`` of one actuator (e.g. degrees).
    n_blades : int
        Number of blades ``>= 3``.
    n_harmonic : int
        Fixed-frame input harmonic ``N >= 1``.
    trim : array_like, shape (..., 3), optional
        Trim ``(x0, xc, xs)`` of the same actuator; batch axes broadcast with ``u6``.
    n_samples : int, optional
        Initial samples per revolution, ``> 2 (N + 1)`` (default ``max(64, 16 (N + 1))``).

    Returns
    -------
    ndarray
        Peak deflection (units of the inputs), batch shape ``broadcast(u6, trim)[:-1]``.

    Raises
    ------
    InputError
        On wrong shapes, ``n_blades < 3``, ``n_harmonic < 1``, non-finite input, or
        ``n_samples <= 2 (N + 1)``.
    """
    nb = _n_blades_arg(n_blades)
    n = check_int("n_harmonic", n_harmonic, 1)
    u, t, _ = _u6_trim_args(u6, trim)
    return BladePeak.of(nb, n, n_samples)(u, t)
