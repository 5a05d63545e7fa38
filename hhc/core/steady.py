"""The periodic steady state of a discretized plant (LTI or periodic) and the harmonics of a run.

The periodic plant maps an N/rev command onto N/rev and also onto 0, 2N, 3N, ... /rev hub loads
(and, in the blade frame, onto every harmonic): :func:`steady_harmonics` and
:func:`output_harmonics` report harmonics 0..2N of the sampled outputs, and
:func:`steady_blade_outputs` the blade-frame tip twist and section lift coefficient.  The exact
per-update radius of an HHC loop on such a plant is :func:`hhc.analysis.loop.loop_spectral_radius`
(it reads only the lifted maps).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hhc.conventions import DEG
from hhc.core.discrete import DiscretePlant, PeriodicDiscretePlant
from hhc.core.harmonics import per_revolution_harmonics
from hhc.core.periodic import PeriodicPlant
from hhc.core.plant import resolve_units
from hhc.errors import InputError
from hhc.models.ltp import BladeOutputs, blade_outputs

if TYPE_CHECKING:
    from hhc.core.results import SimulationResult

__all__ = ["output_harmonics", "steady_blade_outputs", "steady_harmonics"]


def _as_vector(name: str, v, size: int) -> np.ndarray:
    x = np.zeros(size) if v is None else np.asarray(v, dtype=float).reshape(-1)
    if x.shape != (size,) or not np.all(np.isfinite(x)):
        raise InputError(f"{name} must be {size} finite numbers; got shape {x.shape}")
    return x


def _steady_states(dp: DiscretePlant, u, airload) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """States (K, n) at the samples of one revolution in the periodic steady state under the
    held N/rev command harmonics u [deg] and airload coefficients [deg], and the (u, a) used."""
    pl = dp.plant
    K, n, m = dp.steps_per_rev, pl.n_states, pl.n_inputs
    u = _as_vector("u", u, 2 * m)
    a = _as_vector("airload", airload, 6)
    x = np.linalg.solve(np.eye(n) - dp.Phi_rev, dp.L_u @ u + dp.L_air @ a)
    Phi, Gam, _, _ = _step_arrays(dp)
    # continuous (not held) commands enter through their own per-step maps
    G_cmd = dp.G_cmd if isinstance(dp, PeriodicDiscretePlant) and dp.commands != "zoh" else None
    X = np.empty((K, n))
    for j in range(K):
        X[j] = x
        du = Gam[j] @ (dp.S[j] @ u) if G_cmd is None else G_cmd[j] @ u
        x = Phi[j] @ x + du + dp.G_air[j] @ a
    return X, u, a


def _step_arrays(dp: DiscretePlant):
    """Per-step (Phi, Gamma, C, D) of any discretized plant (held or continuous commands)."""
    if isinstance(dp, PeriodicDiscretePlant):
        return dp.Phi_j, dp.Gamma_j, dp.C_j, dp.D_j
    return dp.step_matrices()


def steady_harmonics(
    dp: DiscretePlant,
    u=None,
    airload=None,
    *,
    harmonics=None,
    units: str = "g",
    g_units: bool | None = None,
) -> dict:
    """Harmonics of the sampled hub loads in the periodic steady state of a discretized plant.

    Parameters
    ----------
    dp : DiscretePlant or PeriodicDiscretePlant
    u : (2m,) array, optional
        N/rev command harmonic vector [deg] (zero-order held as in the simulation).
    airload : (6,) array, optional
        Airload coefficients [alpha_0_c, alpha_0_s, ...] [deg].
    harmonics : sequence of int, optional
        Harmonics to report, each in [0, K/2) (default 0..2N).
    units : {"g", "coefficient"}, optional
        Hub loads divided by the g reference (default) or coefficients.
    g_units : bool, optional
        Deprecated spelling of ``units``; warns.

    Returns
    -------
    dict
        ``harmonics`` (H,) ints and ``coefficients`` (H, 6): interleaved [CT_kc, CT_ks, CM_kc,
        CM_ks, CL_kc, CL_ks] per harmonic k (for k = 0 the mean and 0), ``samples`` (K, 3).
    """
    units = resolve_units(units, g_units, "steady_harmonics")
    pl = dp.plant
    K = dp.steps_per_rev
    hs = list(range(0, 2 * pl.harmonic + 1)) if harmonics is None else [int(k) for k in harmonics]
    X, u, a = _steady_states(dp, u, airload)
    _, _, C, D = _step_arrays(dp)
    Y = np.einsum("jpn,jn->jp", C, X) + np.einsum("jpm,jmk,k->jp", D, dp.S, u)
    Y += np.einsum("jpk,k->jp", dp.D_air, a)
    if units == "g":
        Y = Y / pl.g_reference[None, :]
    coef = np.array([per_revolution_harmonics(Y, k, K)[0] for k in hs])
    return {"harmonics": np.array(hs), "coefficients": coef, "samples": Y}


def output_harmonics(
    result: SimulationResult,
    harmonics=None,
    *,
    units: str = "g",
    g_units: bool | None = None,
) -> dict:
    """Per-revolution harmonics of the simulated (sampled) hub loads.

    Parameters
    ----------
    result : SimulationResult
    harmonics : sequence of int, optional
        Harmonics in [0, K/2) (default 0..2N).
    units : {"g", "coefficient"}, optional
        Hub loads divided by the g reference (default) or coefficients.
    g_units : bool, optional
        Deprecated spelling of ``units``; warns.

    Returns
    -------
    dict
        ``harmonics`` (H,) and ``coefficients`` (R, H, 6): per revolution and harmonic k the
        interleaved [CT_kc, CT_ks, CM_kc, CM_ks, CL_kc, CL_ks] (k = 0: mean and 0).
    """
    units = resolve_units(units, g_units, "output_harmonics")
    pl = result.plant
    K = result.steps_per_rev
    hs = list(range(0, 2 * pl.harmonic + 1)) if harmonics is None else [int(k) for k in harmonics]
    Y = result.outputs / (pl.g_reference[None, :] if units == "g" else 1.0)
    coef = np.stack([per_revolution_harmonics(Y, k, K) for k in hs], axis=1)
    return {"harmonics": np.array(hs), "coefficients": coef}


def steady_blade_outputs(
    dp: PeriodicDiscretePlant, u=None, airload=None, *, station: float = 1.0
) -> BladeOutputs:
    """Blade-frame tip twist and section lift coefficient in the periodic steady state.

    Parameters
    ----------
    dp : PeriodicDiscretePlant
        Held commands, or continuous ones after :meth:`~PeriodicDiscretePlant.continuous_commands`.
    u : (2m,) array, optional
        N/rev command harmonic vector [deg].
    airload : (6,) array, optional
        Airload coefficients [alpha_0_c, alpha_0_s, ...] [deg].
    station : float
        r/R of the section lift coefficient.

    Returns
    -------
    BladeOutputs
        At the K samples of one revolution, every blade, from the states
        (:func:`hhc.models.ltp.blade_outputs`), with the hub loads.
    """
    pl = dp.plant
    if not isinstance(dp, PeriodicDiscretePlant) or not isinstance(pl, PeriodicPlant):
        raise InputError("steady_blade_outputs needs a PeriodicDiscretePlant")
    R = pl.rotor
    K = dp.steps_per_rev
    X, u, a = _steady_states(dp, u, airload)
    psi = dp.dt * np.arange(K)
    nz, nb = pl.n_rotor_states, R.n_blades * R.n_modes
    Z = X[:, :nz]
    # blade-angle inputs (rad) and their rates/accelerations from the actuator states
    nu = R.n_inputs
    ang = [np.zeros((K, nu)) for _ in range(3)]
    v = np.einsum("jmk,k->jm", dp.S, u)  # held command at the samples [deg]
    for i, (cols, act) in enumerate(pl.info["channels"]):
        w, zeta = act.bandwidth_per_rev, act.damping
        p0 = nz + 6 * i
        pos, vel = X[:, p0 : p0 + 3], X[:, p0 + 3 : p0 + 6]
        ang[0][:, cols] = pos
        ang[1][:, cols] = vel
        ang[2][:, cols] = w**2 * (DEG * v[:, 3 * i : 3 * i + 3] - pos) - 2 * zeta * w * vel
    alpha = DEG * np.stack(
        [
            a[2 * k] * np.cos(pl.harmonic * psi) + a[2 * k + 1] * np.sin(pl.harmonic * psi)
            for k in range(3)
        ],
        axis=1,
    )
    M = R.matrices(psi)
    lam = np.einsum("jkz,jz->jk", M.L_z, Z) + np.einsum("jka,ja->jk", M.L_alpha, alpha)
    for d in range(3):
        lam += np.einsum("jku,ju->jk", M.L_u[d], ang[d])
    hub = np.einsum("jpn,jn->jp", dp.C_j, X) + np.einsum("jpm,jm->jp", dp.D_j, v)
    hub += np.einsum("jpk,k->jp", dp.D_air, a)
    return blade_outputs(
        R, psi, Z[:, :nb], Z[:, nb : 2 * nb], lam, ang[0], alpha=alpha, station=station, hub=hub
    )
