"""Check-only routines for the harmonic-balance periodic rotor of ``hhc.models.periodic``.

Two independent routes to what the package computes, used by the tests only:

* :func:`mbc_truncated_response` restricts the package's harmonic-balance system to the
  thesis's MBC ansatz (blade harmonics h-1, h, h+1, inflow harmonic h, complex input
  e^{i h psi} only), which is the procedure of App. B (substitute x_0 + x_c cos + x_s sin, apply
  the summation operators, drop the periodic terms): it must equal the LTI model's frequency
  response, checking every A.3-A.6 matrix (including its mu^2 entries) through another route.
* :func:`floquet_tmatrix` computes the periodic T-matrix by time integration of the
  blade-by-blade equations (monodromy-matrix periodic steady state, DOP853), a check on the
  harmonic-balance machinery itself.
"""

from __future__ import annotations

import numpy as np
import scipy.integrate

from hhc.conventions import DEG
from hhc.errors import RotorInputError
from hhc.models.periodic import (
    PeriodicRotor,
    default_harmonic,
    harmonic_balance,
    periodic_rotor,
)

__all__ = ["floquet_tmatrix", "mbc_truncated_response"]


def mbc_truncated_response(
    rotor_or_system, flight=None, *, harmonic=None, flaps=None, inflow: str = "dynamic"
) -> np.ndarray:
    """Complex (3, n_u) response per degree of [C_T, C_M, C_L] at ``harmonic`` of the
    blade-by-blade equations restricted to the thesis's MBC ansatz.

    Every blade's modal amplitudes only at harmonics h-1, h, h+1 (a_q = x_0 + x_c cos psi_q +
    x_s sin psi_q with x ~ e^{i h psi}), the inflow only at h, complex input e^{i h psi},
    equations projected on the same harmonics (= summation operators plus dropping the periodic
    coefficients, App. B).  It equals the LTI model's frequency response if mbc.py's matrices
    are the MBC of the rotating-frame equations.

    Parameters
    ----------
    rotor_or_system : str, RotorProperties, RotorStructure or PeriodicRotor
        The rotor, or a prebuilt :class:`PeriodicRotor` (``flight``, ``flaps`` and ``inflow``
        are then ignored).
    flight : FlightCondition or float, optional
        Flight condition or advance ratio mu (default hover).
    harmonic : int, optional
        Fixed-frame harmonic h (per rev), >= 1; default the blade count N.
    flaps : list of (float, float), optional
        Servoflap spans r/R overriding the rotor file's.
    inflow : str, optional
        ``"dynamic"``, ``"quasi-static"`` or ``"off"``.

    Returns
    -------
    numpy.ndarray, complex, shape (3, n_u)
        [C_T, C_M, C_L] per degree of each fixed-frame input (complex input e^{i h psi}).
    """
    system = (
        rotor_or_system
        if isinstance(rotor_or_system, PeriodicRotor)
        else periodic_rotor(rotor_or_system, flight, flaps=flaps, inflow=inflow)
    )
    h = default_harmonic(system, harmonic)
    K = h + 4
    ks = np.arange(-K, K + 1)
    mask = np.zeros((ks.size, system.n_x), dtype=bool)
    nb = system.n_blades * system.n_modes
    for k in (h - 1, h, h + 1):
        mask[K + k, :nb] = True
        mask[K + k, nb + 3 :] = True  # the blades' aerodynamic lag states (unsteady model)
    mask[K + h, nb : nb + 3] = True
    U = np.zeros((ks.size, system.n_u, system.n_u), dtype=complex)
    U[K + h] = np.eye(system.n_u)
    sol = harmonic_balance(system, U, K, mask=mask)
    return sol.coefficient(h) * DEG


# ---------------------------------------------------------------------------------------------
# time-domain cross-check: periodic steady state from the monodromy matrix
# ---------------------------------------------------------------------------------------------
def floquet_tmatrix(
    system: PeriodicRotor,
    harmonic=None,
    *,
    rtol: float = 1e-11,
    atol: float = 1e-13,
    n_fourier: int = 128,
    return_multipliers: bool = False,
):
    """The periodic T-matrix (per degree) by time integration of the blade-by-blade equations,
    an independent check of the harmonic-balance machinery.

    First-order form z = [a (N n_m), a' (N n_m), lambda (3)]: a'' from the blade rows (M_LL
    nonsingular), lambda' from the inflow rows (dynamic inflow; neither row block holds the
    other's highest derivative).  The periodic steady state for each unit input cos(h psi),
    sin(h psi) is z(0) = (I - Phi)^-1 z_p(2 pi), Phi the monodromy matrix and z_p the response
    from rest, integrated together over one revolution with DOP853 at tight tolerances; the
    output harmonics are trapezoidal Fourier sums of y(psi) over one more revolution from z(0)
    (spectrally accurate for the smooth periodic steady state).  ``return_multipliers`` also
    returns the Floquet multipliers eig(Phi): the steady state exists and attracts only if all
    lie inside the unit circle (they are exp(2 pi s) of the LTI eigenvalues s in hover).

    Parameters
    ----------
    system : PeriodicRotor
        The periodic rotor, built with ``inflow="dynamic"``.
    harmonic : int, optional
        Fixed-frame harmonic h (per rev), >= 1; default the blade count N.
    rtol, atol : float, optional
        Relative and absolute tolerances of the DOP853 integration.
    n_fourier : int, optional
        Samples per revolution of the trapezoidal Fourier sums.
    return_multipliers : bool, optional
        Also return the Floquet multipliers eig(Phi).

    Returns
    -------
    T : numpy.ndarray, shape (6, 6 (1 + n_flaps))
        Periodic T-matrix per degree of input (rows and columns as :func:`periodic_tmatrix`).
    multipliers : numpy.ndarray, complex
        Only with ``return_multipliers=True``.

    Raises
    ------
    RotorInputError
        If the system does not use the dynamic inflow model or ``harmonic`` is invalid.
    """
    if system.inflow_model != "dynamic":
        raise RotorInputError("floquet_tmatrix supports the dynamic inflow model only")
    h = default_harmonic(system, harmonic)
    nb, nu = system.n_blades * system.n_modes, system.n_u
    nz = 2 * nb + 3
    P, Q, O, V, Mw = system.P, system.Q, system.O, system.V, system.Mw
    M2inv = np.linalg.inv(P[2](0.0)[:nb, :nb])
    M1inv = np.linalg.inv(P[1](0.0)[nb:, nb:])
    ncols = 2 * nu

    def inputs(psi):
        """Blade angles w^(d)(psi), d = 0, 1, 2, for the 2 n_u unit inputs (columns)."""
        c, s = np.cos(h * psi), np.sin(h * psi)
        u = np.zeros((3, nu, ncols))
        for i in range(nu):
            u[:, i, 2 * i] = (c, -h * s, -(h**2) * c)
            u[:, i, 2 * i + 1] = (s, h * c, -(h**2) * s)
        M = [Mw.evaluate(psi, d)[0] for d in range(3)]
        return (M[0] @ u[0], M[1] @ u[0] + M[0] @ u[1], M[2] @ u[0] + 2 * M[1] @ u[1] + M[0] @ u[2])

    def derivatives(psi, Z, forced):
        """(a'', lambda', x, x', x'') for state columns Z (nz, m); ``forced`` adds the inputs."""
        a, ad, lm = Z[:nb], Z[nb : 2 * nb], Z[2 * nb :]
        x = np.vstack([a, lm])
        xd = np.vstack([ad, np.zeros_like(lm)])
        rhs = -P[0](psi) @ x - P[1](psi) @ xd
        w = inputs(psi) if forced else None
        if forced:
            rhs += sum(Q[d](psi) @ w[d] for d in range(3))
        add = M2inv @ rhs[:nb]
        lmd = M1inv @ rhs[nb:]
        return add, lmd, (x, np.vstack([ad, lmd]), np.vstack([add, np.zeros_like(lm)])), w

    m_hom = nz

    def f(psi, zz):
        Z = zz.reshape(nz, -1)
        out = np.empty_like(Z)
        out[:nb] = Z[nb : 2 * nb]
        hom = derivatives(psi, Z[:, :m_hom], False)
        par = derivatives(psi, Z[:, m_hom:], True)
        out[nb : 2 * nb, :m_hom], out[2 * nb :, :m_hom] = hom[0], hom[1]
        out[nb : 2 * nb, m_hom:], out[2 * nb :, m_hom:] = par[0], par[1]
        return out.ravel()

    Z0 = np.hstack([np.eye(nz), np.zeros((nz, ncols))])
    sol = scipy.integrate.solve_ivp(
        f, (0.0, 2 * np.pi), Z0.ravel(), method="DOP853", rtol=rtol, atol=atol
    )
    ZT = sol.y[:, -1].reshape(nz, -1)
    z0 = np.linalg.solve(np.eye(nz) - ZT[:, :nz], ZT[:, nz:])  # periodic initial states

    def g(psi, zz):
        Z = zz.reshape(nz, ncols)
        add, lmd, _, _ = derivatives(psi, Z, True)
        return np.vstack([Z[nb : 2 * nb], add, lmd]).ravel()

    psis = 2 * np.pi * np.arange(n_fourier) / n_fourier
    sol2 = scipy.integrate.solve_ivp(
        g, (0.0, 2 * np.pi), z0.ravel(), method="DOP853", rtol=rtol, atol=atol, t_eval=psis
    )
    Y = np.empty((n_fourier, 3, ncols))
    for n, psi in enumerate(psis):
        _, _, x, w = derivatives(psi, sol2.y[:, n].reshape(nz, ncols), True)
        Y[n] = sum(O[d](psi) @ x[d] + V[d](psi) @ w[d] for d in range(3))
    T = np.empty((6, ncols))
    T[0::2] = 2 * np.einsum("n,npm->pm", np.cos(h * psis), Y) / n_fourier
    T[1::2] = 2 * np.einsum("n,npm->pm", np.sin(h * psis), Y) / n_fourier
    if return_multipliers:
        return T * DEG, np.linalg.eigvals(ZT[:, :nz])
    return T * DEG
