"""Rotor integrals of thesis Appendix A.1 (aerodynamic) and A.2 (structural).

Within each element the mode shapes are polynomials in r (Hermite cubic flap, linear twist),
so every integral is evaluated exactly by 5-point Gauss-Legendre quadrature on each element's
part of the integration span (integrands up to degree 8 in r).  Superscript k is the power of
r in the integrand (k = 0, 1, 2); arrays are indexed [k, m] or [k, m, n] with m the mode whose
generalized force is taken and n the mode whose motion produces it (thesis A.1).

Aerodynamic span: root cutout r_c to the tip-loss station B.  Servoflap integrals (E, K, L) run
over the flap span clipped at B (documented decision, revisited for issue 8):

* B is an equivalent-span model of the tip loss: the real loading falls smoothly to zero at the
  free tip (Prandtl's factor F(r) multiplies the circulation), and int_rc^1 F f dr is replaced
  by int_rc^B f dr.  A flap's lift is circulation like any other lift (its trailed vorticity
  leaves the same tip), so the same equivalent span applies to it.  Clipping does *not* remove
  a tip flap's lift: a 0.8-1.0 R flap keeps (B^3 - 0.8^3) / (1 - 0.8^3), 82 % at B = 0.97,
  of its u_T^2-weighted lift, as the blade's own lift does.
* The flap's pitching moment about the quarter chord (p-bar) does not depend on the induced
  angle in lifting-line theory, which argues for keeping it to the tip; lifting-surface theory
  makes all chordwise loading vanish at the tip edge within about a chord (c/R = 0.089 on the
  model CH-47, longer than 1 - B).  The two bracket the truth.
* The thesis listing clips lift and moment at B, and its hover authorities (the calibration
  targets of models/data/ch47-model.calibration.toml) were computed that way; a model that
  treats the tip differently would bias the calibrated blade to compensate.  The quasi-steady
  pitch-damping moments (M, N) are clipped at B too.  Not clipping the lift would contradict
  the equivalent-span meaning of B.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fem import GAUSS_W, GAUSS_X
from .modes import BladeModes

__all__ = [
    "AeroIntegrals",
    "FlapIntegrals",
    "StructuralIntegrals",
    "aero_integrals",
    "flap_integrals",
    "span_quadrature",
    "structural_integrals",
]

POWERS = np.arange(3)


def span_quadrature(nodes: np.ndarray, a: float, b: float) -> tuple[np.ndarray, np.ndarray]:
    """Gauss points and weights integrating exactly, element by element, over [a, b].

    5-point Gauss-Legendre on each element's part of [a, b]: exact for integrands that are
    polynomials of degree <= 9 within each element.

    Parameters
    ----------
    nodes : numpy.ndarray, shape (E + 1,)
        Element nodes r/R, increasing.
    a, b : float
        Integration limits r/R (clipped to the mesh).

    Returns
    -------
    r, w : numpy.ndarray, shape (P,)
        Quadrature points r/R and weights, ``int_a^b f dr ~ sum(w * f(r))``.
    """
    lo = np.maximum(nodes[:-1], a)
    hi = np.minimum(nodes[1:], b)
    keep = hi > lo
    lo, hi = lo[keep], hi[keep]
    h = hi - lo
    r = (lo[:, None] + h[:, None] * GAUSS_X[None, :]).ravel()
    w = (h[:, None] * GAUSS_W[None, :]).ravel()
    return r, w


@dataclass(frozen=True)
class AeroIntegrals:
    """A^k_mn ... S^k_m of App. A.1 over [r_c, B] for one blade (flap-independent part).

    Index ``k`` = 0, 1, 2 is the power of r in the integrand, ``m`` the mode whose generalized
    force is taken, ``n`` the mode whose motion produces it; ``nm`` modes.  phi^w is the flap
    shape (units of R), phi^w' its slope, phi^theta the twist (rad), phi^theta_r = 1 the
    rigid-pitch mode; gamma is the Lock number, sigma a solidity times lift slope and cbar
    = c/R.

    Parameters
    ----------
    A : numpy.ndarray, shape (3, nm, nm)
        gamma/2 int r^k phi_n^theta phi_m^w.
    B : numpy.ndarray, shape (3, nm, nm)
        -gamma/2 int r^k phi_n^w' phi_m^w.
    C : numpy.ndarray, shape (3, nm, nm)
        -gamma/2 int r^k phi_n^w phi_m^w.
    D : numpy.ndarray, shape (3, nm)
        gamma/2 int r^k phi_m^w.
    F : numpy.ndarray, shape (3,)
        sigma a int r^k phi^theta_r (phi^theta_r = 1).
    G : numpy.ndarray, shape (3, nm)
        sigma a int r^k phi_m^theta.
    H : numpy.ndarray, shape (3, nm)
        -sigma a int r^k phi_m^w'.
    J : numpy.ndarray, shape (3, nm)
        -sigma a int r^k phi_m^w.
    M : numpy.ndarray, shape (3, nm, nm)
        -gamma cbar^2/16 int r^k phi_n^theta phi_m^theta.
    N : numpy.ndarray, shape (3, nm)
        -gamma cbar^2/16 int r^k phi^theta_r phi_m^theta.
    S : numpy.ndarray, shape (3, nm)
        gamma/2 int r^k phi^theta_r phi_m^w (= D, as phi^theta_r = 1).
    """

    A: np.ndarray  # (3, nm, nm)  gamma/2 int r^k phi_n^theta phi_m^w
    B: np.ndarray  # (3, nm, nm) -gamma/2 int r^k phi_n^w' phi_m^w
    C: np.ndarray  # (3, nm, nm) -gamma/2 int r^k phi_n^w phi_m^w
    D: np.ndarray  # (3, nm)      gamma/2 int r^k phi_m^w
    F: np.ndarray  # (3,)         sigma a int r^k phi^theta_r  (phi^theta_r = 1)
    G: np.ndarray  # (3, nm)      sigma a int r^k phi_m^theta
    H: np.ndarray  # (3, nm)     -sigma a int r^k phi_m^w'
    J: np.ndarray  # (3, nm)     -sigma a int r^k phi_m^w
    M: np.ndarray  # (3, nm, nm) -gamma cbar^2/16 int r^k phi_n^theta phi_m^theta
    N: np.ndarray  # (3, nm)     -gamma cbar^2/16 int r^k phi^theta_r phi_m^theta
    S: np.ndarray  # (3, nm)      gamma/2 int r^k phi^theta_r phi_m^w  (= D, as phi^theta_r = 1)


@dataclass(frozen=True)
class FlapIntegrals:
    """E^k_m, K^k, L^k_m of App. A.1 for one servoflap.

    Integrals over the flap span clipped at the tip-loss station B; index ``k`` is the power
    of r, ``m`` the mode; nbar and pbar are the flap lift and moment coefficients
    (:class:`~hhc.models.properties.Servoflap`).

    Parameters
    ----------
    E : numpy.ndarray, shape (3, nm)
        gamma/2 nbar int_flap r^k phi_m^w.
    K : numpy.ndarray, shape (3,)
        sigma a nbar int_flap r^k.
    L : numpy.ndarray, shape (3, nm)
        gamma/2 pbar cbar int_flap r^k phi_m^theta.
    """

    E: np.ndarray  # (3, nm)  gamma/2 nbar int_flap r^k phi_m^w
    K: np.ndarray  # (3,)     sigma a nbar int_flap r^k
    L: np.ndarray  # (3, nm)  gamma/2 pbar cbar int_flap r^k phi_m^theta


@dataclass(frozen=True)
class StructuralIntegrals:
    """m*_a (per mode) and m*_theta_r of App. A.2 (nondimensional, sigma a / gamma factor in).

    Parameters
    ----------
    m_a : numpy.ndarray, shape (nm,)
        sigma a/gamma int_e^1 (m x_cg phi^theta - m phi^w) dr.
    m_theta_r : float
        sigma a/gamma int_e^1 m x_cg phi^theta_r dr.
    """

    m_a: np.ndarray  # (nm,)  sigma a/gamma int_e^1 (m x_cg phi^theta - m phi^w) dr
    m_theta_r: float  #       sigma a/gamma int_e^1 m x_cg phi^theta_r dr


def aero_integrals(
    modes: BladeModes,
    *,
    root_cutout: float,
    tip_loss: float,
    lock: float,
    sigma_a: float,
    chord: float,
) -> AeroIntegrals:
    """App. A.1 integrals over the aerodynamic span [r_c, B].

    Parameters
    ----------
    modes : BladeModes
        The blade modes (shapes on the finite-element mesh).
    root_cutout : float
        Root cutout r_c/R, the inboard end of the aerodynamic span.
    tip_loss : float
        Tip-loss station B (r/R), the outboard end.
    lock : float
        Lock number gamma = rho a c R^4 / I_b.
    sigma_a : float
        Solidity times lift-curve slope, sigma a (1/rad).
    chord : float
        Blade chord cbar = c/R.

    Returns
    -------
    AeroIntegrals
    """
    r, w = span_quadrature(modes.stations, root_cutout, tip_loss)
    W, S, T = modes.evaluate(r)
    wk = w[None, :] * r[None, :] ** POWERS[:, None]  # (3, P)
    g2 = 0.5 * lock
    pitch = -lock * chord**2 / 16.0
    Wk = wk[:, :, None] * W[None, :, :]  # (3, P, nm) weighted flap shape
    Tk = wk[:, :, None] * T[None, :, :]
    D = g2 * wk @ W
    return AeroIntegrals(
        A=g2 * np.einsum("kpm,pn->kmn", Wk, T),
        B=-g2 * np.einsum("kpm,pn->kmn", Wk, S),
        C=-g2 * np.einsum("kpm,pn->kmn", Wk, W),
        D=D,
        F=sigma_a * wk.sum(axis=1),
        G=sigma_a * wk @ T,
        H=-sigma_a * wk @ S,
        J=-sigma_a * wk @ W,
        M=pitch * np.einsum("kpm,pn->kmn", Tk, T),
        N=pitch * wk @ T,
        S=D.copy(),
    )


def flap_integrals(
    modes: BladeModes,
    span: tuple[float, float],
    *,
    tip_loss: float,
    lock: float,
    sigma_a: float,
    chord: float,
    lift: float,
    moment: float,
) -> FlapIntegrals:
    """App. A.1 servoflap integrals over [r_1, min(r_2, B)].

    Parameters
    ----------
    modes : BladeModes
        The blade modes.
    span : (float, float)
        Flap edges (r_1, r_2) as r/R.
    tip_loss : float
        Tip-loss station B (r/R); the flap span is clipped at B.
    lock : float
        Lock number gamma.
    sigma_a : float
        Solidity times lift-curve slope, sigma a (1/rad).
    chord : float
        Blade chord cbar = c/R.
    lift : float
        Flap lift effectiveness nbar = c_l_eta / a.
    moment : float
        Flap moment effectiveness pbar = c_m_eta / a (about the quarter chord).

    Returns
    -------
    FlapIntegrals
    """
    r1, r2 = span
    r, w = span_quadrature(modes.stations, r1, min(r2, tip_loss))
    W, _, T = modes.evaluate(r)
    wk = w[None, :] * r[None, :] ** POWERS[:, None]
    return FlapIntegrals(
        E=0.5 * lock * lift * wk @ W,
        K=sigma_a * lift * wk.sum(axis=1),
        L=0.5 * lock * moment * chord * wk @ T,
    )


def structural_integrals(
    modes: BladeModes, *, mass_table, xcg_table, lock: float, sigma_a: float
) -> StructuralIntegrals:
    """App. A.2: m*_a(m) and m*_theta_r over the blade [e, 1].

    Parameters
    ----------
    modes : BladeModes
        The blade modes.
    mass_table : (numpy.ndarray, numpy.ndarray)
        (stations r/R, values) of the nondimensional mass m R^3 / I_b, linear between
        stations, which are element nodes.
    xcg_table : (numpy.ndarray, numpy.ndarray)
        (stations r/R, values) of the cg offset x_cg / R (positive aft), likewise.
    lock : float
        Lock number gamma.
    sigma_a : float
        Solidity times lift-curve slope, sigma a (1/rad).

    Returns
    -------
    StructuralIntegrals
    """
    nodes = modes.stations
    r, w = span_quadrature(nodes, nodes[0], nodes[-1])
    m = np.interp(r, *mass_table)
    x = np.interp(r, *xcg_table)
    W, _, T = modes.evaluate(r)
    factor = sigma_a / lock
    m_a = factor * (w * m) @ (x[:, None] * T - W)
    m_theta_r = factor * float(np.sum(w * m * x))
    return StructuralIntegrals(m_a=m_a, m_theta_r=m_theta_r)
