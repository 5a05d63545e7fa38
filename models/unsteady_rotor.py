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

import numpy as np

from hhc._validation import check_int
from hhc.conventions import MBC
from hhc.errors import RotorInputError

from . import mbc
from .inflow import pitt_peters_matrices
from .properties import INFLOW_FORCINGS
from .unsteady import JONES, FiniteStateDeficiency

__all__ = ["INFLOW_FORCINGS", "aero_stations", "station_modes", "with_lift_deficiency"]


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
        (named ``x{i}_{p}_{0|c|s}``, pole i, station p).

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
    parts = dict(model.parts)
    for key in ("B_alpha", "B2_eta"):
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
