"""What drives the Pitt-Peters inflow: hub reactions (thesis) or disk moments (issue 22, item 2).

The thesis forces the inflow (Eqs. 2.56-2.57, 2.74; App. C) with the aerodynamic part of the
hub reactions: C_T and, for the moments, the hinge offset e times the blade's aerodynamic root
shear (Eqs. 2.70-2.73).  Pitt and Peters' model is driven by the moments of the aerodynamic
loading on the disk, C_M = -sum_q int r dF_z cos psi_q, C_L = sum_q int r dF_z sin psi_q.

Every entry of the moment rows of the thesis's Gamma matrices (App. A.5) is e times an
integral with r^k in its integrand.  The disk moment puts r in place of e inside the integral,
so its Gamma rows are the thesis's with (e, X^k) replaced by (1, X^(k+1)) for X = F, G, H, J, K:
:func:`disk_moment_integrals` computes the shifted integrals (k + 1 = 1, 2, 3) and
:func:`disk_moment_gammas` the [C_T, C_M, C_L]_aero matrices (the C_T row unchanged).  They
replace ``C_aero`` / ``D_aero`` of :func:`hhc.models.statespace.build_model` when
``inflow_forcing = "disk-moments"``; the hub-load *outputs* (Eq. 2.75) stay the hub
reactions (``build_model`` and ``periodic_rotor`` do so for ``[aerodynamics] inflow_forcing =
"disk-moments"``); :func:`with_disk_moment_forcing` does it on a built quasi-steady model.

On the model CH-47 the disk moment is r_lift / e ~ 0.7 / 0.042 ~ 17 times the hub-reaction
moment for the same loading (tests/test_inflow_forcing.py).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hhc.errors import RotorInputError

from . import mbc
from .inflow import pitt_peters_matrices
from .integrals import AeroIntegrals, FlapIntegrals, span_quadrature
from .modes import BladeModes

__all__ = [
    "disk_forcing_rows",
    "disk_moment_gammas",
    "disk_moment_integrals",
    "with_disk_moment_forcing",
]

_SHIFTED = np.arange(1, 4)  # r^(k+1), k = 0, 1, 2


def disk_moment_integrals(
    modes: BladeModes,
    aero: AeroIntegrals,
    flaps: list[tuple[tuple[float, float], float]],
    *,
    root_cutout: float,
    tip_loss: float,
    sigma_a: float,
) -> tuple[AeroIntegrals, list[FlapIntegrals]]:
    """F, G, H, J and K of App. A.1 with one more power of r (k + 1 = 1, 2, 3).

    Parameters
    ----------
    modes : BladeModes
        The blade modes.
    aero : AeroIntegrals
        The thesis's integrals (the fields not used by the hub loads are kept).
    flaps : list of ((float, float), float)
        Per servoflap its span (r_1, r_2) r/R and nbar = c_l_eta / a.
    root_cutout, tip_loss : float
        Aerodynamic span [r_c, B] (r/R); flap spans are clipped at B as in App. A.1.
    sigma_a : float
        Solidity times lift-curve slope (1/rad).

    Returns
    -------
    AeroIntegrals, list of FlapIntegrals
        ``F, G, H, J`` (and per flap ``K``) indexed [k] = sigma a int r^(k+1) (...) ; the
        other fields are those of ``aero`` (E and L of the flaps are set to zero: the hub loads
        do not use them).
    """
    r, w = span_quadrature(modes.stations, root_cutout, tip_loss)
    W, S, T = modes.evaluate(r)
    wk = w[None, :] * r[None, :] ** _SHIFTED[:, None]  # (3, P)
    shifted = replace(
        aero,
        F=sigma_a * wk.sum(axis=1),
        G=sigma_a * wk @ T,
        H=-sigma_a * wk @ S,
        J=-sigma_a * wk @ W,
    )
    nm = modes.n_modes
    out = []
    for (r1, r2), nbar in flaps:
        rf, wf = span_quadrature(modes.stations, r1, min(r2, tip_loss))
        wkf = wf[None, :] * rf[None, :] ** _SHIFTED[:, None]
        out.append(
            FlapIntegrals(
                E=np.zeros((3, nm)), K=sigma_a * nbar * wkf.sum(axis=1), L=np.zeros((3, nm))
            )
        )
    return shifted, out


def disk_moment_gammas(
    aero: AeroIntegrals,
    shifted: AeroIntegrals,
    flaps: list[FlapIntegrals],
    shifted_flaps: list[FlapIntegrals],
    mu: float,
    e: float,
) -> dict[str, np.ndarray]:
    """Aerodynamic [C_T, C_M, C_L] driving the inflow, with the disk moments (module docstring).

    Parameters
    ----------
    aero, shifted : AeroIntegrals
        The thesis's integrals and :func:`disk_moment_integrals`' shifted ones.
    flaps, shifted_flaps : list of FlapIntegrals
        Per servoflap, the thesis's and the shifted integrals.
    mu : float
        Advance ratio.
    e : float
        Hinge offset e/R (used by the C_T row only through the thesis's matrices; C_T does not
        depend on it).

    Returns
    -------
    dict of str to numpy.ndarray
        ``"Gamma_a"``, ``"Gamma_a_dot"``, ``"Gamma_theta_r"``, ``"Gamma_lambda"`` as
        :func:`hhc.models.mbc.gamma_matrices` and ``"Gamma_eta"`` (3, 3 n_flaps), rows
        [C_T, C_M_disk, C_L_disk].
    """
    hub = mbc.gamma_matrices(aero, mu, e)
    disk = mbc.gamma_matrices(shifted, mu, 1.0)
    out = {}
    for name, H in hub.items():
        M = disk[name].copy()
        M[0] = H[0]
        out[name] = M
    etas = []
    for fi, fs in zip(flaps, shifted_flaps, strict=True):
        M = mbc.gamma_eta(fs, mu, 1.0)
        M[0] = mbc.gamma_eta(fi, mu, e)[0]
        etas.append(M)
    out["Gamma_eta"] = np.hstack(etas) if etas else np.zeros((3, 0))
    return out


def with_disk_moment_forcing(model):
    """The model with the Pitt-Peters inflow forced by the disk moments (module docstring).

    Works on a model of :func:`~hhc.models.statespace.build_model` with dynamic inflow: the
    inflow rows M_lambda^-1 C_aero x + M_lambda^-1 D_aero u (Eqs. 2.57, 2.83, 2.88) get the
    disk-moment Gammas in place of the hub-reaction ones; the hub-load outputs (Eq. 2.86) are
    unchanged.

    Parameters
    ----------
    model : RotorModel
        Built with ``inflow="dynamic"``.

    Returns
    -------
    RotorModel
        Same states, inputs and outputs; ``parts["C_aero"]``, ``parts["D_aero"]`` the disk
        forcing.

    Raises
    ------
    RotorInputError
        If the model's inflow is not dynamic.
    """
    # duck-typed: statespace imports this module (build_model's inflow_forcing option)
    if getattr(model, "inflow_model", None) != "dynamic" or not hasattr(model, "structure"):
        raise RotorInputError(
            "with_disk_moment_forcing needs a RotorModel built with inflow='dynamic'"
        )
    st = model.structure
    nx = model.A.shape[0]
    C_disk, D_disk = disk_forcing_rows(st, model.flaps, model.flight.mu, st.props.hinge_offset, nx)
    il = slice(6 * st.n_modes, 6 * st.n_modes + 3)  # the inflow rows
    C_hub, D_hub = model.parts["C_aero"], model.parts["D_aero"]
    Minv = np.linalg.inv(pitt_peters_matrices(model.inflow)[0])
    A = model.A.copy()
    B = model.B.copy()
    A[il] += Minv @ (C_disk - C_hub)
    dB = Minv @ (D_disk - D_hub)
    nu = B.shape[1]
    B[il] += dB[:, :nu]
    parts = dict(model.parts, C_aero=C_disk, D_aero=D_disk)
    if "B_alpha" in parts:
        Ba = parts["B_alpha"].copy()
        Ba[il] += dB[:, nu:]
        parts["B_alpha"] = Ba
    return replace(model, A=A, B=B, parts=parts)


def disk_forcing_rows(
    st, flap_spans, mu: float, e: float, nx: int
) -> tuple[np.ndarray, np.ndarray]:
    """C_aero (3, nx) and D_aero (3, 3 + 3 n_flaps + 3) of the disk-moment inflow forcing, in
    the state layout of :func:`hhc.models.statespace.build_model` before the inflow loop is
    closed (the last three input columns: the uniform angle-of-attack disturbance, which loads
    like a rigid pitch).

    Parameters
    ----------
    st : RotorStructure
        The rotor.
    flap_spans : sequence of (float, float)
        The model's servoflap spans.
    mu : float
        Advance ratio.
    e : float
        Hinge offset e/R.
    nx : int
        State count of the model (2 x 3 n_m + 9).

    Returns
    -------
    C_aero, D_aero : numpy.ndarray
    """
    p = st.props
    if tuple(f.span for f in p.servoflaps) == tuple(flap_spans):
        flaps = p.servoflaps
    else:
        flaps = p.with_servoflaps(flap_spans).servoflaps
    fis = [st.flap(f.span, f.lift, f.moment) for f in flaps]
    shifted, sflaps = disk_moment_integrals(
        st.modes,
        st.aero,
        [(f.span, f.lift) for f in flaps],
        root_cutout=p.root_cutout,
        tip_loss=p.tip_loss,
        sigma_a=st.sigma_a,
    )
    G = disk_moment_gammas(st.aero, shifted, fis, sflaps, mu, e)
    n = 3 * st.n_modes
    C_aero = np.zeros((3, nx))
    C_aero[:, :n], C_aero[:, n : 2 * n] = G["Gamma_a"], G["Gamma_a_dot"]
    C_aero[:, 2 * n : 2 * n + 3] = G["Gamma_lambda"]
    C_aero[:, 2 * n + 3 : 2 * n + 6] = G["Gamma_theta_r"]
    D_aero = np.hstack([np.zeros((3, 3)), G["Gamma_eta"], G["Gamma_theta_r"]])
    return C_aero, D_aero
