"""Lift deficiency in the LTI (MBC) rotor (issue 22): the lag states of the unsteady model.

Adds the circulatory lift deficiency of :mod:`hhc.models.unsteady` to the LTI rotor
(:func:`hhc.models.statespace.build_model`) by the recipe of ``docs/unsteady-aerodynamics.md``:
lag states at aerodynamic stations, in multi-blade coordinates, driven by the section
downwash and feeding the modal forces, the hub loads and the inflow forcing through station
sums, with the dynamic or no inflow.  ``build_model`` calls it for ``[aerodynamics] model =
"unsteady"`` on a model that already carries the apparent mass and the rate terms, passing the
three-quarter-chord pitch-rate and flap-rate coefficients of Q (``pitch_rate``,
``flap_rate``); called alone on a quasi-steady model (the defaults) it adds the deficiency to
the thesis's own downwash.

Formulation (thesis normalization, psi time).  The thesis's lift is (gamma/2) u_T Q with
Q = u_T (theta_r + theta) - u_P + u_T nbar eta (Eqs. 2.34-2.36).  With the finite-state
deficiency C = A_0 + sum A_i b_i / (p + b_i) (sum A_i = 1 - A_0) the circulatory lift is

    (gamma/2) u_T C Q = (gamma/2) u_T Q - sum_i A_i (gamma/2) u_T (Q - x_i),
    dx_i / dpsi = (2 b_i / cbar) r (Q - x_i)

at each station r. The lag pole uses the station's mean speed r rather than u_T = r + mu sin
psi: u_T changes sign in the reverse-flow region (r < mu), where a finite-state wake with the
signed speed grows, and the MBC model with it is unstable at mu = 0.4. The first term is the
thesis's model, unchanged (its exact integrals); only the deficit Q - x_i is sampled at the
stations. So when the lag states settle to Q (rotating frame steady: the collective in hover at
zero frequency) the model is the thesis's exactly, whatever the station count. In the fixed
frame a cyclic state at zero frequency is a 1/rev quantity on the blade (k = cbar / (2 r), 0.06
at 0.75 R on the model CH-47), so the cyclic steady response does change, as it physically
should.

Stations: ``stations_per_segment`` Gauss-Legendre points on each segment between the root
cutout, the flap edges and the tip-loss station B.  States: per pole, per station, the three
MBC components (x_0, x_c, x_s); ``2 x 3 x P`` for Jones' two-pole form
(:data:`hhc.models.unsteady.FIT4`: ``4 x 3 x P``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np

from hhc._validation import check_int
from hhc.conventions import MBC
from hhc.errors import RotorInputError

from . import mbc
from .inflow import pitt_peters_matrices
from .integrals import StructuralIntegrals, span_quadrature
from .properties import INFLOW_FORCINGS
from .unsteady import JONES, FiniteStateDeficiency, theodorsen_functions

__all__ = [
    "INFLOW_FORCINGS",
    "NoncirculatoryTerms",
    "aero_stations",
    "flap_unsteady_integrals",
    "flap_unsteady_terms",
    "noncirculatory_terms",
    "rate_hub_loads",
    "station_modes",
    "with_lift_deficiency",
]


def aero_stations(
    root_cutout: float, tip_loss: float, edges, per_segment: int
) -> tuple[np.ndarray, np.ndarray]:
    """Aerodynamic stations r/R and weights: Gauss-Legendre points on each segment between
    the root cutout, the flap edges inside the span and the tip-loss station.

    Parameters
    ----------
    root_cutout, tip_loss : float
        Aerodynamic span [r_c, B] (r/R).
    edges : iterable of float
        Flap edges r/R (those outside (r_c, B) are ignored).
    per_segment : int
        Points per segment (>= 1).

    Returns
    -------
    r, w : numpy.ndarray, shape (P,)
    """
    n = check_int("stations_per_segment", per_segment, 1, error=RotorInputError)
    inner = [float(x) for x in edges if root_cutout < x < tip_loss]
    breaks = np.unique(np.array([root_cutout, tip_loss, *inner]))
    x, w = _leggauss(n)
    lo, hi = breaks[:-1, None], breaks[1:, None]
    return (
        (0.5 * (hi - lo) * x + 0.5 * (hi + lo)).ravel(),
        (0.5 * (hi - lo) * w).ravel(),
    )


@functools.lru_cache(maxsize=16)
def _leggauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.polynomial.legendre.leggauss(n)


def _blockdiag3(X: np.ndarray) -> np.ndarray:
    m, n = X.shape
    out = np.zeros((3 * m, 3 * n))
    for b in range(3):
        out[b * m : (b + 1) * m, b * n : (b + 1) * n] = X
    return out


def station_modes(structure, edges, per_segment: int):
    """(r, w, W, S, T): :func:`aero_stations` and the mode shapes there, computed once per
    rotor structure, flap edges and station count (kept on the structure: they do not depend
    on the flight condition).

    Parameters
    ----------
    structure : RotorStructure
        The rotor.
    edges : iterable of float
        Flap edges r/R.
    per_segment : int
        Gauss points per segment.

    Returns
    -------
    tuple of numpy.ndarray
    """
    cache = structure.__dict__.setdefault("_station_modes", {})
    key = (tuple(float(x) for x in edges), per_segment)
    if key not in cache:
        p = structure.props
        r, w = aero_stations(p.root_cutout, p.tip_loss, key[0], per_segment)
        cache[key] = (r, w, *structure.modes.evaluate(r))
    return cache[key]


def with_lift_deficiency(
    model,
    *,
    deficiency: FiniteStateDeficiency = JONES,
    stations_per_segment: int = 4,
    inflow_forcing: str = "hub-reactions",
    pitch_rate: float = 0.0,
    flap_rate=None,
    mass: np.ndarray | None = None,
    structural=None,
):
    """The model with the circulatory lift deficiency (module docstring).

    Parameters
    ----------
    model : RotorModel
        A model of :func:`~hhc.models.statespace.build_model` with ``inflow`` ``"dynamic"`` or
        ``"off"``, built with the thesis's (hub-reaction) forcing.
    deficiency : FiniteStateDeficiency, optional
        Finite-state C (default R. T. Jones').
    stations_per_segment : int, optional
        Gauss points per segment of the aerodynamic span (default 4).
    inflow_forcing : str, optional
        Forcing of the lag states' share of the inflow, ``"hub-reactions"`` (as the model) or
        ``"disk-moments"`` (that share only; the model's own forcing is not changed here).
    pitch_rate : float, optional
        Coefficient of the pitch rate theta_dot (root pitch and elastic twist) in the
        downwash Q: cbar / 2 for the three-quarter-chord term of Theodorsen's theory, 0 (the
        default) for the thesis's Q; the model must then carry the same term in its lift.
    flap_rate : sequence of float, optional
        Per servoflap, the coefficient of its rate in Q (cbar T11 / 4 pi of Theodorsen's
        theory; default none): the flap rate is an input of the angle form, carried in
        ``parts["B1_eta"]`` and ``parts["D1_eta"]``.
    mass : numpy.ndarray, optional
        The modal mass the model was built with (default the structure's M_LL; with the
        apparent mass, M_LL plus the added mass).
    structural : StructuralIntegrals, optional
        The hub-load integrals the model was built with (default the structure's).

    Returns
    -------
    RotorModel
        Same inputs and outputs; the lag states are inserted before the root-pitch states
        (named ``x{i}_{p}_{0|c|s}``, pole i, station p).  The airload disturbance
        (``parts["B_alpha"]``, ``parts["D_alpha"]``, a uniform angle of attack) takes the
        deficiency as the root pitch's lift does, as in the periodic rotor.

    Raises
    ------
    RotorInputError
        For a quasi-static inflow model or an unknown option.
    """
    # duck-typed: statespace.build_model calls this function (model = "unsteady")
    if not all(hasattr(model, k) for k in ("structure", "inflow_model", "parts", "A")):
        raise RotorInputError("model must be a RotorModel of build_model")
    if model.inflow_model not in ("dynamic", "off"):
        raise RotorInputError(
            f"with_lift_deficiency: inflow model {model.inflow_model!r} is not supported; "
            "build the model with inflow='dynamic' or 'off'"
        )
    if inflow_forcing not in INFLOW_FORCINGS:
        raise RotorInputError(
            f"inflow_forcing = {inflow_forcing!r}; allowed: {', '.join(INFLOW_FORCINGS)}"
        )
    st = model.structure
    p = st.props
    nm, mu, e = st.n_modes, model.flight.mu, p.hinge_offset
    flaps = (
        p.servoflaps
        if tuple(f.span for f in p.servoflaps) == model.flaps
        else p.with_servoflaps(model.flaps).servoflaps
    )
    edges = [x for f in flaps for x in f.span]
    r, w, W, S, T = station_modes(st, edges, stations_per_segment)
    P = r.size
    rk = r[None, :] ** np.arange(3)[:, None]  # (3, P)
    ones = np.ones(P)

    def u_t_times(X) -> np.ndarray:
        """MBC of u_T X (X^1 + mu sin psi X^0) acting on a blade quantity (not a rate)."""
        return mbc.rate_pattern(X, mu)[1]

    def blocks(entries, shape) -> np.ndarray:
        out = np.zeros((3 * shape[0], 3 * shape[1]))
        for (bi, bj), blk in entries.items():
            out[bi * shape[0] : (bi + 1) * shape[0], bj * shape[1] : (bj + 1) * shape[1]] += blk
        return out

    # Q = u_T (theta_r + theta) - lambda - mu w' cos psi - w_dot + u_T nbar eta at the
    # stations, MBC (Eqs. 2.25-2.36; the N/rev periodic terms dropped as in App. B)
    Q_theta = u_t_times([ones, r, r**2])  # (3P, 3)
    Q_a = u_t_times([rk[k][:, None] * T for k in range(3)])
    Q_a += blocks({(0, 1): -0.5 * mu * S, (1, 0): -mu * S}, S.shape)  # -mu w' cos psi
    Q_a += blocks({(1, 2): -W, (2, 1): W}, W.shape)  # -w_dot: rotating-frame part
    Q_ad = blocks({(0, 0): -W, (1, 1): -W, (2, 2): -W}, W.shape)
    # + pitch_rate theta_dot (elastic twist and root pitch), rotating-frame derivative
    kr = float(pitch_rate)
    Q_a += kr * blocks({(1, 2): T, (2, 1): -T}, T.shape)
    Q_ad += kr * blocks({(0, 0): T, (1, 1): T, (2, 2): T}, T.shape)
    one = ones[:, None]
    Q_theta_rate = kr * blocks({(1, 2): one, (2, 1): -one}, (P, 1))
    Q_theta_dot = kr * blocks({(0, 0): one, (1, 1): one, (2, 2): one}, (P, 1))
    Q_lam = blocks({(0, 0): -ones[:, None], (1, 1): -r[:, None], (2, 2): -r[:, None]}, (P, 1))
    eta_parts = []
    for f in flaps:
        inside = ((r > f.span[0]) & (r < min(f.span[1], p.tip_loss))).astype(float)
        eta_parts.append(u_t_times([f.lift * inside * rk[k] for k in range(3)]))
    Q_eta = np.hstack(eta_parts)  # (3P, 3 n_flaps)
    # + flap_rate eta_dot inside each flap: rotating-frame derivative (angle and rate parts)
    n_eta = Q_eta.shape[1]
    Q_eta_dot = np.zeros((3 * P, n_eta))
    for k, (f, q) in enumerate(zip(flaps, flap_rate or [0.0] * len(flaps), strict=True)):
        inside = ((r > f.span[0]) & (r < min(f.span[1], p.tip_loss))).astype(float)[:, None]
        cols = slice(3 * k, 3 * k + 3)
        Q_eta[:, cols] += q * blocks({(1, 2): inside, (2, 1): -inside}, (P, 1))
        Q_eta_dot[:, cols] = q * blocks({(0, 0): inside, (1, 1): inside, (2, 2): inside}, (P, 1))
    # u_T v of station values v (MBC); the lag states' pole uses the mean speed r (u_T
    # changes sign in the reverse-flow region r < mu sin psi, where a finite-state wake
    # model with the signed speed would grow), and the rotating-frame derivative
    _, Upat = mbc.rate_pattern([np.eye(P), np.diag(r), np.diag(r**2)], mu)
    Rpole = np.kron(np.eye(3), np.diag(r))
    eye = np.eye(P)
    Rot = np.zeros((3 * P, 3 * P))
    Rot[P : 2 * P, 2 * P :] = -eye
    Rot[2 * P :, P : 2 * P] = eye
    # station sums: modal forces (gamma/2) sum w phi^w_m v, hub loads of v = u_T Q - u_T x
    Wphi = _blockdiag3(0.5 * st.lock * (W * w[:, None]).T)  # (3 nm, 3P)

    def hub_map(arm: np.ndarray) -> np.ndarray:
        Hm = np.zeros((3, 3 * P))
        Hm[0, :P] = 0.5 * st.sigma_a * w
        Hm[1, P : 2 * P] = -0.25 * st.sigma_a * w * arm
        Hm[2, 2 * P :] = 0.25 * st.sigma_a * w * arm
        return Hm

    H_hub = hub_map(np.full(P, e))
    H_force = H_hub if inflow_forcing == "hub-reactions" else hub_map(r)

    # layout of the model: [a (3nm), a_dot (3nm), lambda (3)?, theta (3), theta_dot (3)]
    A, B, C, D = model.A, model.B, model.C, model.D
    n0 = A.shape[0]
    n = 3 * nm
    dyn = model.inflow_model == "dynamic"
    ia, iad = slice(0, n), slice(n, 2 * n)
    il = slice(2 * n, 2 * n + 3) if dyn else None
    i_th = slice(n0 - 6, n0 - 3)
    # Q at the stations as a map of the model's states and inputs
    Qx = np.zeros((3 * P, n0))
    Qx[:, ia], Qx[:, iad], Qx[:, i_th] = Q_a, Q_ad, Q_theta + Q_theta_rate
    Qx[:, n0 - 3 : n0] = Q_theta_dot
    if dyn:
        Qx[:, il] = Q_lam
    Qu = np.zeros((3 * P, B.shape[1]))
    Qu[:, 3:] = Q_eta
    Pq, Pu = Upat @ Qx, Upat @ Qu  # u_T Q
    Pud = Upat @ Q_eta_dot  # u_T Q per flap rate (the angle form's B1 columns)

    A_sum = 1.0 - deficiency.A0  # sum of the residues
    nx = deficiency.n_states * 3 * P
    N = n0 + nx
    pos = n0 - 6  # lag states go before the root-pitch states
    # assembled with the lag states appended (contiguous slices), permuted once at the end
    lag = slice(n0, N)
    A2 = np.zeros((N, N))
    A2[:n0, :n0] = A
    B2 = np.zeros((N, B.shape[1]))
    B2[:n0] = B
    C2 = np.zeros((C.shape[0], N))
    C2[:, :n0] = C
    D2 = D.copy()
    # the deficit's modal force and hub loads: -sum A_i (S [u_T Q] - S U x_i)
    # the inflow rows are M_lambda^-1 (forcing) (Eq. 2.57), the a_dot rows
    # Delta_a_ddot^-1 (forces) (Eq. 2.81), the hub loads add Phi_a_ddot a_ddot (Eq. 2.86)
    Minv_aero = np.linalg.inv(pitt_peters_matrices(model.inflow)[0])
    Dinv = _blockdiag3(np.linalg.inv(st.modes.M_LL if mass is None else mass))
    Pdd = mbc.phi_matrices(st.structural if structural is None else structural, e)["Phi_a_ddot"]
    DW = Dinv @ Wphi  # (3 nm, 3P): station lift -> a_ddot
    PW = Pdd @ DW  # its hub loads
    # the lag part's lift per lag state, S U x (all poles: A_i times it)
    U_lag = np.hstack([Ai * Upat for Ai in deficiency.A])  # (3P, nx)
    # model states: -A_sum S [u_T Q]
    A2[iad, :n0] += -A_sum * DW @ Pq
    C2[:3, :n0] += -A_sum * (H_hub + PW) @ Pq
    B2[iad] += -A_sum * DW @ Pu
    D2[:3] += -A_sum * (H_hub + PW) @ Pu
    # the flap rate's share (angle form B1, D1; zero without flap_rate)
    B1e = np.zeros((N, n_eta))
    D1e = np.zeros((C.shape[0], n_eta))
    if "B1_eta" in model.parts:
        B1e[:n0] = model.parts["B1_eta"]
        D1e = model.parts["D1_eta"].copy()
    B1e[iad] += -A_sum * DW @ Pud
    D1e[:3] += -A_sum * (H_hub + PW) @ Pud
    # the lag states' lift: + sum A_i S U x_i
    A2[iad, lag] += DW @ U_lag
    C2[:3, lag] += (H_hub + PW) @ U_lag
    if dyn:
        assert il is not None  # set whenever the inflow is dynamic
        MH = Minv_aero @ H_force
        A2[il, :n0] += -A_sum * MH @ Pq
        B2[il] += -A_sum * MH @ Pu
        B1e[il] += -A_sum * MH @ Pud
        A2[il, lag] += MH @ U_lag
    # the airload disturbance alpha (a uniform angle of attack, circulatory: u_T alpha in Q)
    # takes the deficiency as the root pitch's lift does (the periodic rotor's airload too)
    Pal = Upat @ Q_theta
    Bal = np.zeros((N, 3))
    Dal = np.zeros((C.shape[0], 3))
    if "B_alpha" in model.parts:
        Bal[:n0] = model.parts["B_alpha"]
        Dal = model.parts["D_alpha"].copy()
        Bal[iad] += -A_sum * DW @ Pal
        Dal[:3] += -A_sum * (H_hub + PW) @ Pal
        if dyn:
            Bal[il] += -A_sum * Minv_aero @ H_force @ Pal
    # lag states: dx/dpsi = beta r (Q - x) + Rot x
    names = list(model.state_names[:pos])
    RQx, RQu, RQd = Rpole @ Qx, Rpole @ Qu, Rpole @ Q_eta_dot
    for i, bi in enumerate(deficiency.b):
        cols = slice(n0 + i * 3 * P, n0 + (i + 1) * 3 * P)
        beta = 2.0 * bi / p.chord
        A2[cols, :n0] += beta * RQx
        A2[cols, cols] += -beta * Rpole + Rot
        B2[cols] += beta * RQu
        B1e[cols] += beta * RQd
        if "B_alpha" in model.parts:
            Bal[cols] += beta * Rpole @ Q_theta
        names += [f"x{i + 1}_{k + 1}_{b}" for b in MBC for k in range(P)]
    # the layout of the model: the lag states before the root-pitch states
    perm = np.r_[np.arange(pos), np.arange(n0, N), np.arange(pos, n0)]
    A2 = A2[np.ix_(perm, perm)]
    B2, C2, B1e = B2[perm], C2[:, perm], B1e[perm]
    old = np.r_[np.arange(pos), np.arange(pos + nx, N)]
    names += list(model.state_names[pos:])
    C2[3] = C2[0] / p.solidity
    D2[3] = D2[0] / p.solidity
    D1e[3] = D1e[0] / p.solidity
    Dal[3] = Dal[0] / p.solidity
    parts = dict(model.parts)
    if "B_alpha" in parts:
        parts["B_alpha"], parts["D_alpha"] = Bal[perm], Dal
    for key in ("B2_eta",):
        if key in parts:
            padded = np.zeros((N, parts[key].shape[1]))
            padded[old] = parts[key]
            parts[key] = padded
    if "B1_eta" in parts or np.any(B1e) or np.any(D1e):
        parts["B1_eta"], parts["D1_eta"] = B1e, D1e
        parts.setdefault("B2_eta", np.zeros((N, n_eta)))
        parts.setdefault("D2_eta", np.zeros((C.shape[0], n_eta)))
    parts.pop("C_aero", None)
    return dataclasses.replace(model, A=A2, B=B2, C=C2, D=D2, state_names=tuple(names), parts=parts)


# -- the unsteady section's terms beyond the lag states (build_model adds them) ----------
@dataclass(frozen=True)
class NoncirculatoryTerms:
    """The blade terms of the unsteady section model that the thesis's airloads lack, in the
    thesis's normalization (modal forces per I_b Omega^2, psi time; App. A.1 conventions).

    Theodorsen's non-circulatory loads about the quarter chord (a = -1/2) are those of an added
    section mass m_nc = (gamma/2) (pi cbar / 2 a) at mid-chord (cbar/4 aft of the pitch axis)
    with the polar inertia m_nc cbar^2/32 about it, plus the lift (gamma/2)(pi cbar / 2a) u_T
    theta_dot; the circulatory downwash gains the three-quarter-chord pitch-rate term
    (cbar / 2) theta_dot (the thesis keeps its moment, the c^2/16 pitch damping, only).

    Parameters
    ----------
    M_LL : (n_m, n_m)
        Added modal mass, m_nc int (phi^w - cbar/4 phi^theta)_m (...)_n + cbar^2/32
        phi^theta_m phi^theta_n over [r_c, B].
    M_L0 : (n_m,)
        Added coupling with the root pitch (phi^w = 0, phi^theta = 1).
    m_a : (n_m,)
        Added App. A.2 hub-load integral per mode (sigma a / gamma factor in).
    m_theta_r : float
        Added App. A.2 hub-load integral of the root pitch.
    X_a : (3, n_m, n_m)
        gamma/2 kappa int r^k phi^w_m phi^theta_n: the pitch-rate lift of the elastic twist,
        kappa = pi cbar / 2 a + cbar / 2 (non-circulatory + circulatory).
    X_r : (3, n_m)
        gamma/2 kappa int r^k phi^w_m: the pitch-rate lift of the root pitch.
    J_circ, J_nc : (3, n_m + 1)
        sigma a kappa_(c|nc) int r^k phi^theta_m (last column: phi^theta_r = 1): the
        pitch-rate lift's hub loads, circulatory (kappa_c = cbar/2) and non-circulatory.
    pitch_rate : float
        cbar / 2, the coefficient of theta_dot in the three-quarter-chord downwash.
    """

    M_LL: np.ndarray
    M_L0: np.ndarray
    m_a: np.ndarray
    m_theta_r: float
    X_a: np.ndarray
    X_r: np.ndarray
    J_circ: np.ndarray
    J_nc: np.ndarray
    pitch_rate: float


def noncirculatory_terms(st) -> NoncirculatoryTerms:
    """:class:`NoncirculatoryTerms` of a rotor structure (span quadrature over [r_c, B], exact
    for the mode shapes' piecewise polynomials as App. A.1's integrals).

    Parameters
    ----------
    st : RotorStructure
        The rotor (its modes, Lock number, sigma a and properties).

    Returns
    -------
    NoncirculatoryTerms
    """
    p = st.props
    cb = p.chord
    r, w = span_quadrature(st.modes.stations, p.root_cutout, p.tip_loss)
    W, _, T = st.modes.evaluate(r)
    m_nc = 0.5 * st.lock * math.pi * cb / (2.0 * p.lift_slope)
    x, j = cb / 4.0, cb * cb / 32.0
    P = W - x * T  # motion of the mid-chord point
    M_add = m_nc * ((P * w[:, None]).T @ P + j * (T * w[:, None]).T @ T)
    M_L0 = m_nc * (w @ (-x * P + j * T))
    factor = st.sigma_a / st.lock
    m_a = -factor * m_nc * (w @ P)
    m_theta_r = factor * m_nc * x * float(np.sum(w))
    k_nc, k_c = math.pi * cb / (2.0 * p.lift_slope), 0.5 * cb
    rk = r[None, :] ** np.arange(3)[:, None] * w[None, :]  # (3, P): w r^k
    g2 = 0.5 * st.lock * (k_nc + k_c)
    X_a = g2 * np.einsum("kp,pm,pn->kmn", rk, W, T)
    X_r = g2 * rk @ W
    TT = np.hstack([T, np.ones((r.size, 1))])
    return NoncirculatoryTerms(
        M_LL=0.5 * (M_add + M_add.T),
        M_L0=M_L0,
        m_a=m_a,
        m_theta_r=m_theta_r,
        X_a=X_a,
        X_r=X_r,
        J_circ=st.sigma_a * k_c * rk @ TT,
        J_nc=st.sigma_a * k_nc * rk @ TT,
        pitch_rate=k_c,
    )


def _rate_hub(J: np.ndarray, mu: float, e: float) -> tuple[np.ndarray, np.ndarray]:
    """App. A.5's rate pattern of J (gamma_matrices' rate_stiff, rate_damp), written out:
    the hub loads (3, 3 width) of sigma a u_T (J x_dot) per MBC amplitude and per rate."""
    J0, J1 = np.atleast_2d(J[0]), np.atleast_2d(J[1])
    width = J0.shape[-1]
    stiff, damp = np.zeros((3, 3 * width)), np.zeros((3, 3 * width))
    for out, pattern in (
        (stiff, ((0, 1, -0.25 * mu, 0.0), (1, 2, 0.0, -e / 4), (2, 1, 0.0, -e / 4))),
        (
            damp,
            (
                (0, 0, 0.0, 0.5),
                (0, 2, 0.25 * mu, 0.0),
                (1, 1, 0.0, -e / 4),
                (2, 0, e / 4 * mu, 0.0),
                (2, 2, 0.0, e / 4),
            ),
        ),
    ):
        for row, blk, c0, c1 in pattern:
            out[row, blk * width : (blk + 1) * width] += (c0 * J0 + c1 * J1)[0]
    return stiff, damp


def _rate_hub_disk(J: np.ndarray, mu: float, e: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_rate_hub` of the disk moments: int r^(k+1) (J[k + 1]) with arm 1, the C_T row
    the hub's (the rate pattern uses k = 0, 1 only)."""
    hub = _rate_hub(J, mu, e)
    shifted = np.stack([np.asarray(J[1]), np.asarray(J[2]), np.zeros_like(np.asarray(J[0]))])
    disk = _rate_hub(shifted, mu, 1.0)
    for d, h in zip(disk, hub, strict=True):
        d[0] = h[0]
    return disk


def flap_unsteady_terms(st, flaps, mu: float, e: float, disk: bool) -> dict:
    """The servoflaps' unsteady terms (Theodorsen, hinge at c = 1 - 2E, pitch axis at the
    quarter chord) in the thesis's normalization: per (gamma/2) the lift

        u_T eta_dot [(pi cbar / 2a)(-T4 / pi) + C (cbar / 4 pi) T11] - (pi cbar / 2a)
        (cbar T1 / 2 pi) eta_ddot

    and the quarter-chord moment -(K1 / 4a) cbar^2 u_T eta_dot + (K2 / 8a) cbar^3 eta_ddot,
    K1 = T1 - T8 - (c + 1/2) T4 + T11/2, K2 = T7 + (c + 1/2) T1, over each flap's span.

    Parameters
    ----------
    st : RotorStructure
        The rotor.
    flaps : sequence of Servoflap
        The model's servoflaps (span, chord fraction).
    mu : float
        Advance ratio.
    e : float
        Hinge offset e/R.
    disk : bool
        Force the inflow with the disk moments (else the hub reactions).

    Returns
    -------
    dict
        ``F0, F1, F2`` (3 n_m, 3 n_flaps): MBC modal forces per flap angle, rate and
        acceleration; ``H0, H1, H2`` (3, 3 n_flaps): their hub loads; ``A0, A1``: the
        circulatory share forcing the inflow (hub reactions or disk moments); ``q_rate``:
        per flap the coefficient cbar T11 / (4 pi) of the flap rate in the downwash Q.
    """
    out: dict[str, list] = {k: [] for k in ("F0", "F1", "F2", "H0", "H1", "H2", "A0", "A1")}
    q_rate = []
    for f in flaps:
        X1, X2, span, cw1_c, cw1_nc, cw2 = flap_unsteady_integrals(st, f)
        stiff, damp = mbc.rate_pattern(X1, mu)
        dd, d, a = mbc.psi_matrices(-X2)  # the force X2 eta_ddot as a -M_L0-like coupling
        out["F0"].append(stiff - a)
        out["F1"].append(damp - d)
        out["F2"].append(-dd)
        hc = _rate_hub(st.sigma_a * cw1_c * span[:, None], mu, e)
        hn = _rate_hub(st.sigma_a * cw1_nc * span[:, None], mu, e)
        acc = mbc.phi_matrices(
            StructuralIntegrals(np.array([0.5 * st.sigma_a * cw2 * span[0]]), 0.0), e
        )
        out["H0"].append(hc[0] + hn[0] + acc["Phi_a"])
        out["H1"].append(hc[1] + hn[1] + acc["Phi_a_dot"])
        out["H2"].append(acc["Phi_a_ddot"])
        fc = _rate_hub_disk(st.sigma_a * cw1_c * span[:, None], mu, e) if disk else hc
        out["A0"].append(fc[0])
        out["A1"].append(fc[1])
        q_rate.append(cw1_c)
    res: dict = {k: np.hstack(v) for k, v in out.items()}
    res["q_rate"] = q_rate
    return res


def flap_unsteady_integrals(st, f) -> tuple:
    """The flight-independent part of :func:`flap_unsteady_terms` for one flap, computed once
    per structure and flap (kept on the structure); the periodic rotor uses it blade by blade.

    Parameters
    ----------
    st : RotorStructure
        The rotor.
    f : Servoflap
        The servoflap (span, chord fraction).

    Returns
    -------
    tuple
        X1 (3, n_m) and X2 (n_m,) of the modal forces per u_T eta_dot and eta_ddot, int r^k
        over the span (3,), and the lift coefficients cw1_c, cw1_nc, cw2 (circulatory and
        non-circulatory flap-rate lift, flap-acceleration lift).
    """
    cache = st.__dict__.setdefault("_flap_unsteady", {})
    key = (f.span, f.chord_fraction)
    if key in cache:
        return cache[key]
    p = st.props
    cb, a_l = p.chord, p.lift_slope
    knc = math.pi * cb / (2.0 * a_l)
    t = theodorsen_functions(1.0 - 2.0 * f.chord_fraction, -0.5)
    ch = t.c
    cw1_c = cb * t.T11 / (4.0 * math.pi)
    cw1_nc = -knc * t.T4 / math.pi
    ct1 = -(t.T1 - t.T8 - (ch + 0.5) * t.T4 + 0.5 * t.T11) / (4.0 * a_l) * cb**2
    cw2 = -knc * cb * t.T1 / (2.0 * math.pi)
    ct2 = (t.T7 + (ch + 0.5) * t.T1) / (8.0 * a_l) * cb**3
    r, w = span_quadrature(st.modes.stations, f.span[0], min(f.span[1], p.tip_loss))
    W, _, T = st.modes.evaluate(r)
    rk = r[None, :] ** np.arange(3)[:, None] * w[None, :]  # (3, P)
    g2 = 0.5 * st.lock
    X1 = g2 * rk @ ((cw1_c + cw1_nc) * W + ct1 * T)  # (3, n_m): u_T eta_dot
    X2 = g2 * w @ (cw2 * W + ct2 * T)  # (n_m,): eta_ddot
    cache[key] = (X1, X2, rk.sum(axis=1), cw1_c, cw1_nc, cw2)
    return cache[key]


def rate_hub_loads(
    J: np.ndarray, mu: float, e: float, n: int, nx: int, *, disk: bool = False
) -> np.ndarray:
    """[C_T, C_M, C_L] (3, nx) of the lift sigma a u_T (J theta_dot) per blade, in the state
    layout of :func:`hhc.models.statespace.build_model` before the inflow loop closes: the
    Gamma rate pattern of App. A.5 (J of Eq. 2.65) on the elastic twist (columns of J but the
    last) and on the root pitch (the last).

    Parameters
    ----------
    J : numpy.ndarray, shape (3, n_m + 1)
        sigma a kappa int r^k phi^theta_m (last column: the root pitch), k = 0, 1, 2.
    mu : float
        Advance ratio.
    e : float
        Hinge offset e/R.
    n : int
        3 n_m, the size of the modal-amplitude block.
    nx : int
        The state count (2 n + 9).
    disk : bool, optional
        The disk's moments (one more power of r, arm 1; the C_T row the hub's).

    Returns
    -------
    numpy.ndarray, shape (3, nx)
    """
    if disk:
        hub = rate_hub_loads(J, mu, e, n, nx)
        # int r^(k+1) (...) is J[k + 1]; the rate pattern uses k = 0, 1 only
        shifted = np.stack([J[1], J[2], np.zeros_like(J[0])])
        out = rate_hub_loads(shifted, mu, 1.0, n, nx)
        out[0] = hub[0]
        return out
    nm = J.shape[1] - 1
    out = np.zeros((3, nx))
    # App. A.5's rate pattern of J (gamma_matrices' rate_stiff / rate_damp), written out:
    # (row, MBC column block, coefficient of J0, of J1) for the amplitude and the rate
    stiff = ((0, 1, -0.25 * mu, 0.0), (1, 2, 0.0, -e / 4), (2, 1, 0.0, -e / 4))
    damp = (
        (0, 0, 0.0, 0.5),
        (0, 2, 0.25 * mu, 0.0),
        (1, 1, 0.0, -e / 4),
        (2, 0, e / 4 * mu, 0.0),
        (2, 2, 0.0, e / 4),
    )
    for cols, width, amp0, rate0 in (
        (slice(0, nm), nm, 0, n),  # elastic twist: a, a_dot
        (slice(nm, nm + 1), 1, 2 * n + 3, 2 * n + 6),  # root pitch and its rate
    ):
        J0, J1 = J[0, cols], J[1, cols]
        for start, pattern in ((amp0, stiff), (rate0, damp)):
            for row, blk, c0, c1 in pattern:
                out[row, start + blk * width : start + (blk + 1) * width] += c0 * J0 + c1 * J1
    return out
