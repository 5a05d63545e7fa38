"""Time-domain simulation of a plant with injected N/rev hub disturbances.

Discretization (exact, psi-time, K = ``steps_per_rev`` steps of h = 2 pi / K per revolution):

* plant: x+ = Phi x + Gamma v with Phi = expm(A h) and Gamma = int_0^h expm(A s) ds B from one
  augmented matrix exponential; commands v are held constant over a step (**zero-order hold**,
  what a digital controller outputs);
* disturbances: the airload sinusoid is integrated exactly over each step (Van Loan's augmented
  exponential with the N/rev generator, complex form), so a 3/rev disturbance at 64 steps/rev
  carries none of the ~15 % amplitude/phase error of a ZOH or FOH approximation; hub-load
  disturbances add to the sampled outputs at the sample instants.

Controllers that act once per revolution (``controller.kind == "harmonic"``, the default) are
simulated a whole revolution per step (lifting): precomputed maps from the state at the start
of a revolution and that revolution's commands / disturbance coefficients to the next state,
to the K output samples, to the actuator positions and to the N/rev harmonics.  Controllers
with ``kind == "sampled"`` (an LQG) are simulated step by step.

Controller interface (implemented in :mod:`hhc.controllers`):

``kind`` (``"harmonic"`` or ``"sampled"``), ``reset()``, and for harmonic controllers
``initial_command() -> u`` and ``update(rev, z) -> u``: called at the end of revolution ``rev``
with its measured N/rev harmonic vector z (g units, [CT_Nc, CT_Ns, CM_Nc, ...]); ``u`` is the
interleaved N/rev command harmonic vector in degrees [x1_Nc, x1_Ns, ...] over the plant inputs,
applied from the next revolution on.  Sampled controllers provide ``discrete(dt_psi)`` returning
(Ak, Bk, Ck, Dk) from the sampled outputs in g units to the commands in degrees.

The vibration index is the Euclidean norm of the N/rev hub-load harmonic vector in g units,
sqrt(z^T W z) with W = I by default (``vibration_weights``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.linalg

from hhc.disturbance import AirloadDisturbance, HubDisturbance, Noise
from hhc.harmonics import harmonic_vector_names, tmatrix_from_response
from hhc.models import RotorInputError
from hhc.plant import Plant


class SimulationError(RotorInputError):
    """Invalid simulation arguments."""


@dataclass(frozen=True)
class Disturbance:
    """The disturbances of one simulation (either may be ``None``)."""

    hub: HubDisturbance | None = None
    airload: AirloadDisturbance | None = None


class OpenLoopInput:
    """A fixed N/rev harmonic command (degrees, interleaved cos/sin over the plant inputs)."""

    kind = "harmonic"

    def __init__(self, u) -> None:
        self.u = np.asarray(u, dtype=float).copy()
        if not np.all(np.isfinite(self.u)):
            raise SimulationError("open-loop input contains NaN or infinite values")
        self.events: list[dict] = []

    def reset(self) -> None:
        self.events = []

    def initial_command(self) -> np.ndarray:
        return self.u.copy()

    def update(self, rev: int, z: np.ndarray) -> np.ndarray:
        return self.u.copy()


@dataclass(frozen=True)
class DiscretePlant:
    """Exact one-step and one-revolution maps of a plant at K steps per revolution."""

    plant: Plant
    steps_per_rev: int
    Phi: np.ndarray
    Gamma: np.ndarray
    G_air: np.ndarray  # (K, n, 6): airload coefficient [a0_c, a0_s, ...] -> state, step j
    D_air: np.ndarray  # (K, p, 6): airload coefficient -> output at sample j
    S: np.ndarray  # (K, m, 2m): command harmonic vector -> held command at step j
    # lifted maps over one revolution (x at its start, samples j = 0..K-1)
    Phi_rev: np.ndarray
    L_u: np.ndarray
    L_air: np.ndarray
    O: np.ndarray  # (K, p, n)
    H_u: np.ndarray  # (K, p, 2m)
    H_air: np.ndarray  # (K, p, 6)
    O_pos: np.ndarray  # (K, m, n) actuator positions [deg]
    Hpos_u: np.ndarray  # (K, m, 2m)
    Hpos_air: np.ndarray
    analyzer: np.ndarray  # (2p, K p): samples (K, p) flattened -> harmonic vector (raw units)
    actuator_states: np.ndarray  # indices of the actuator states (positions depend on these only)
    # N/rev output harmonics of a revolution (raw coefficient units) from its start state, its
    # command harmonics and its airload coefficients: analyzer composed with O, H_u, H_air
    Z_x: np.ndarray  # (2p, n)
    Z_u: np.ndarray  # (2p, 2m)
    Z_air: np.ndarray  # (2p, 6)

    @property
    def dt(self) -> float:
        return 2.0 * math.pi / self.steps_per_rev

    def step_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(Phi, Gamma, C, D) of every step j = 0..K-1, (K, ...) arrays: the same matrices at
        every step here (read-only views); a periodic plant has its own per step."""
        K, pl = self.steps_per_rev, self.plant
        return tuple(np.broadcast_to(M, (K, *M.shape)) for M in (self.Phi, self.Gamma, pl.C, pl.D))

    def frequency_response(self, omega_per_rev, *, g_units: bool = False) -> np.ndarray:
        """(F, p, m) exact sampled-data response C (zI - Phi)^-1 Gamma + D, z = e^{j omega h}:
        the steady-state response of the samples to a sampled, zero-order-held sinusoid."""
        w = np.atleast_1d(np.asarray(omega_per_rev, dtype=float))
        z = np.exp(1j * w * self.dt)
        n = self.Phi.shape[0]
        pl = self.plant
        X = np.linalg.solve(z[:, None, None] * np.eye(n)[None] - self.Phi[None], self.Gamma[None])
        G = np.einsum("pn,fnm->fpm", pl.C, X) + pl.D[None]
        return G / pl.g_reference[None, :, None] if g_units else G

    def tmatrix(self, harmonic: int | None = None, *, g_units: bool = True) -> np.ndarray:
        """The T-matrix the sampled simulation realizes exactly (ZOH commands, sampled
        outputs); it tends to :meth:`Plant.tmatrix` as steps_per_rev grows (the hold's
        half-step lag is N pi / K rad)."""
        n = self.plant.harmonic if harmonic is None else harmonic
        G = self.frequency_response([float(n)], g_units=g_units)[0]
        return tmatrix_from_response(G)


def _zoh(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = scipy.linalg.expm(M * h)
    return E[:n, :n], E[:n, n:]


def discretize(plant: Plant, steps_per_rev: int = 64) -> DiscretePlant:
    """Exact discretization and the per-revolution lifted maps (see module docstring); a
    periodic plant (:mod:`hhc.periodic_plant`) is discretized by its own
    :func:`~hhc.periodic_plant.discretize_periodic` at the default tolerance."""
    if not isinstance(plant, Plant):
        from hhc.periodic_plant import PeriodicPlant, discretize_periodic

        if isinstance(plant, PeriodicPlant):
            return discretize_periodic(plant, steps_per_rev)
        raise SimulationError(f"plant must be a Plant or a PeriodicPlant; got {type(plant)!r}")
    N = plant.harmonic
    if not isinstance(steps_per_rev, int | np.integer) or steps_per_rev <= 2 * (N + 1):
        raise SimulationError(
            f"steps_per_rev = {steps_per_rev!r} must be an integer > {2 * (N + 1)} "
            f"(to resolve the {N + 1}/rev blade-frame content)"
        )
    K = int(steps_per_rev)
    h = 2 * math.pi / K
    A, B, C, D = plant.A, plant.B, plant.C, plant.D
    n, m = B.shape
    p = C.shape[0]
    Phi, Gamma = _zoh(A, B, h)
    # exact sinusoid integration: W = int_0^h e^{A(h-s)} B_alpha e^{jNs} ds (Van Loan)
    q = plant.B_alpha.shape[1]
    M = np.zeros((n + q, n + q), dtype=complex)
    M[:n, :n], M[:n, n:] = A, plant.B_alpha
    M[n:, n:] = 1j * N * np.eye(q)
    W = scipy.linalg.expm(M * h)[:n, n:]
    psi = h * np.arange(K)
    rot = np.exp(1j * N * psi)  # e^{jN psi_j}
    cosN, sinN = np.cos(N * psi), np.sin(N * psi)
    # a cos + b sin = Re{(a - j b) e^{jN psi}}  ->  contribution Re{W e} a + Im{W e} b
    Wj = W[None, :, :] * rot[:, None, None]
    G_air = np.empty((K, n, 2 * q))
    G_air[:, :, 0::2], G_air[:, :, 1::2] = Wj.real, Wj.imag
    D_air = np.empty((K, p, 2 * q))
    D_air[:, :, 0::2] = plant.D_alpha[None] * cosN[:, None, None]
    D_air[:, :, 1::2] = plant.D_alpha[None] * sinN[:, None, None]
    S = np.zeros((K, m, 2 * m))
    idx = np.arange(m)
    S[:, idx, 2 * idx] = cosN[:, None]
    S[:, idx, 2 * idx + 1] = sinN[:, None]
    # lifting over one revolution
    O = np.empty((K, p, n))
    O_pos = np.empty((K, m, n))
    H_u = np.empty((K, p, 2 * m))
    H_air = np.empty((K, p, 2 * q))
    Hpos_u = np.empty((K, m, 2 * m))
    Hpos_air = np.empty((K, m, 2 * q))
    Px = np.eye(n)  # state at sample j as a map of x_start
    Pu = np.zeros((n, 2 * m))
    Pa = np.zeros((n, 2 * q))
    Cp = plant.C_pos
    for j in range(K):
        O[j], O_pos[j] = C @ Px, Cp @ Px
        H_u[j] = C @ Pu + D @ S[j]
        H_air[j] = C @ Pa + D_air[j]
        Hpos_u[j], Hpos_air[j] = Cp @ Pu, Cp @ Pa
        Px = Phi @ Px
        Pu = Phi @ Pu + Gamma @ S[j]
        Pa = Phi @ Pa + G_air[j]
    # the actuators are not driven by the rotor: positions depend on the actuator states only,
    # and the rotor columns of the position maps hold only round-off, removed here
    nr = dict(plant.info.get("blocks", [])).get("rotor", 0)
    act = np.arange(nr, n)
    O_pos[:, :, :nr] = 0.0
    analyzer = np.zeros((2 * p, K, p))
    for i in range(p):
        analyzer[2 * i, :, i] = 2.0 / K * cosN
        analyzer[2 * i + 1, :, i] = 2.0 / K * sinN
    return DiscretePlant(
        plant=plant,
        steps_per_rev=K,
        Phi=Phi,
        Gamma=Gamma,
        G_air=G_air,
        D_air=D_air,
        S=S,
        Phi_rev=Px,
        L_u=Pu,
        L_air=Pa,
        O=O,
        H_u=H_u,
        H_air=H_air,
        O_pos=O_pos,
        Hpos_u=Hpos_u,
        Hpos_air=Hpos_air,
        analyzer=analyzer.reshape(2 * p, K * p),
        actuator_states=act,
        Z_x=analyzer.reshape(2 * p, K * p) @ O.reshape(K * p, n),
        Z_u=analyzer.reshape(2 * p, K * p) @ H_u.reshape(K * p, 2 * m),
        Z_air=analyzer.reshape(2 * p, K * p) @ H_air.reshape(K * p, 2 * q),
    )


@dataclass(frozen=True)
class SimulationResult:
    """Time histories and per-revolution summaries of a simulation.

    Time: ``psi`` [rad] (``revs`` = psi / 2 pi, ``seconds`` via the rotor speed).  The
    per-revolution results are computed during the run; the per-sample histories
    (``outputs``, ``commands``, ``positions``, ``blade_deflection``) and what derives from them
    (``peak_deflection``, limit ``events``) are formed from the recorded revolution start
    states on first access, in one vectorized pass.
    """

    plant: Plant
    steps_per_rev: int
    harmonics: np.ndarray  # (R, 2p) measured N/rev harmonics per revolution, g units
    baseline_harmonics: np.ndarray  # (R, 2p) open-loop steady-state harmonics, g units
    u_history: np.ndarray  # (R, 2m) command harmonic vector applied in each revolution
    vibration: np.ndarray  # (R,) vibration index per revolution [g]
    baseline: np.ndarray  # (R,) open-loop steady-state vibration index [g]
    limits: dict  # actuator group -> limit [deg]
    controller_events: tuple = ()
    harmonic_names: tuple[str, ...] = ()
    vibration_weights: np.ndarray | None = None
    _histories: object = field(default=None, repr=False, compare=False)

    @cached_property
    def _samples(self) -> dict:
        return self._histories()

    @property
    def psi(self) -> np.ndarray:
        """(S,) azimuth of every sample [rad]."""
        return 2 * math.pi / self.steps_per_rev * np.arange(self.revolutions * self.steps_per_rev)

    @property
    def outputs(self) -> np.ndarray:
        """(S, 3) measured CT, CM, CL (coefficients, including disturbance and noise)."""
        return self._samples["outputs"]

    @property
    def commands(self) -> np.ndarray:
        """(S, m) held actuator commands [deg]."""
        return self._samples["commands"]

    @property
    def positions(self) -> np.ndarray:
        """(S, m) actuator positions [deg] (fixed-frame MBC components)."""
        return self._samples["positions"]

    @cached_property
    def blade_deflection(self) -> dict:
        """Actuator group -> (N_blades, S) blade-frame deflection [deg] (trim included)."""
        K = self.steps_per_rev
        psi_rev = 2 * math.pi / K * np.arange(K)
        pos = self.positions
        return {
            g.name: _blade_deflection(
                pos[:, list(g.index)], psi_rev, self.plant.n_blades, g.actuator.trim_deg
            )
            for g in self.plant.groups
        }

    @cached_property
    def peak_deflection(self) -> dict:
        """Actuator group -> (R,) peak blade deflection over blades and samples [deg]."""
        R, K, nb = self.revolutions, self.steps_per_rev, self.plant.n_blades
        return {
            name: np.max(np.abs(d).reshape(nb, R, K), axis=(0, 2))
            for name, d in self.blade_deflection.items()
        }

    @cached_property
    def events(self) -> list:
        """Controller events and one 'limit' event per revolution and actuator over its limit."""
        events = list(self.controller_events)
        for name, pk in self.peak_deflection.items():
            lim = self.limits[name]
            for r in np.nonzero(pk > lim * (1 + 1e-9))[0]:
                events.append(
                    {
                        "rev": int(r),
                        "kind": "limit",
                        "detail": f"{name} blade deflection {pk[r]:.3f} deg exceeds +-{lim} deg",
                    }
                )
        return events

    @property
    def revolutions(self) -> int:
        return self.harmonics.shape[0]

    @property
    def revs(self) -> np.ndarray:
        return self.psi / (2 * math.pi)

    @property
    def seconds(self) -> np.ndarray:
        return self.psi / self.plant.omega

    def final_vibration(self, window: int | None = None) -> float:
        """Mean vibration index over the last ``window`` revolutions (default 10 % of the run,
        at least one)."""
        w = self._window(window)
        return float(np.mean(self.vibration[-w:]))

    def baseline_vibration(self, window: int | None = None) -> float:
        """Open-loop steady-state vibration index for the disturbance of the same final window."""
        w = self._window(window)
        return float(np.mean(self.baseline[-w:]))

    def _window(self, window):
        R = self.revolutions
        return max(1, R // 10) if window is None else max(1, min(R, int(window)))

    def reduction_percent(self, window: int | None = None) -> float:
        b = self.baseline_vibration(window)
        if b <= 0:
            return 0.0
        return 100.0 * (1.0 - self.final_vibration(window) / b)

    def converged_rev(self, fraction: float = 0.95) -> int | None:
        """First revolution from which the vibration index stays within (1 - fraction) of the
        achieved reduction of its final value: VI_r <= final + (1 - fraction)(baseline - final)
        for every later revolution.  ``None`` if nothing was reduced."""
        final, base = self.final_vibration(), self.baseline_vibration()
        if base <= final:
            return None
        bound = final + (1 - fraction) * (base - final)
        above = np.nonzero(self.vibration > bound)[0]
        return 0 if above.size == 0 else int(above[-1] + 1)

    def limit_violations(self, tol: float = 1e-9) -> dict:
        """Number of revolutions in which each actuator exceeded its blade-frame limit."""
        return {
            g: int(np.sum(self.peak_deflection[g] > self.limits[g] * (1 + tol)))
            for g in self.peak_deflection
        }

    def summary(self) -> dict:
        peak = {g: float(np.max(v)) for g, v in self.peak_deflection.items()}
        return {
            "baseline_vibration": self.baseline_vibration(),
            "final_vibration": self.final_vibration(),
            "vibration_reduction_percent": self.reduction_percent(),
            "peak_actuator_deg": peak,
            "actuator_limit_deg": dict(self.limits),
            "limit_violations": self.limit_violations(),
            "converged_rev": self.converged_rev(),
            "revolutions": self.revolutions,
            "steps_per_rev": self.steps_per_rev,
            "events": len(self.events),
        }


def _blade_deflection(pos: np.ndarray, psi_rev: np.ndarray, n_blades: int, trim) -> np.ndarray:
    """(N_blades, S) blade deflection from fixed-frame MBC positions (S, 3) plus trim:
    delta_q = x_0 + x_c cos psi_q + x_s sin psi_q, psi_q = psi + 2 pi q / N, where the samples
    repeat the azimuths ``psi_rev`` of one revolution."""
    t0, tc, ts = (float(v) for v in trim)
    x0, xc, xs = pos[:, 0] + t0, pos[:, 1] + tc, pos[:, 2] + ts
    reps = pos.shape[0] // psi_rev.size
    c, s = np.tile(np.cos(psi_rev), reps), np.tile(np.sin(psi_rev), reps)
    a = 2 * math.pi * np.arange(n_blades) / n_blades
    # cos(psi + a) = c cos a - s sin a ; sin(psi + a) = s cos a + c sin a
    a1 = xc * c + xs * s
    a2 = xs * c - xc * s
    return x0[None, :] + np.cos(a)[:, None] * a1[None, :] + np.sin(a)[:, None] * a2[None, :]


def simulate(
    plant: Plant | DiscretePlant,
    controller=None,
    *,
    revolutions: int,
    steps_per_rev: int = 64,
    disturbance: Disturbance | HubDisturbance | AirloadDisturbance | None = None,
    noise: Noise | None = None,
    vibration_weights=None,
    x0=None,
) -> SimulationResult:
    """Simulate ``plant`` under ``controller`` (``None``: no control) for ``revolutions``.

    Parameters
    ----------
    plant : a :class:`~hhc.plant.Plant` or a :class:`DiscretePlant` from :func:`discretize`
        (reuse it across runs to skip the discretization).
    controller : harmonic or sampled controller (module docstring), or ``None``.
    revolutions : number of rotor revolutions (>= 1).
    steps_per_rev : samples per revolution K.
    disturbance : hub (output-additive) and/or airload disturbance.
    noise : measurement noise (seeded).
    vibration_weights : (2p,) or (2p, 2p) weights W of the vibration index (default identity).
    x0 : initial state (default zero).
    """
    if not isinstance(revolutions, int | np.integer) or revolutions < 1:
        raise SimulationError(f"revolutions = {revolutions!r} must be a positive integer")
    dp = plant if isinstance(plant, DiscretePlant) else discretize(plant, steps_per_rev)
    pl = dp.plant
    K = dp.steps_per_rev
    R = int(revolutions)
    n = pl.n_states
    m = pl.n_inputs
    p = 3
    if isinstance(disturbance, HubDisturbance):
        disturbance = Disturbance(hub=disturbance)
    elif isinstance(disturbance, AirloadDisturbance):
        disturbance = Disturbance(airload=disturbance)
    elif disturbance is None:
        disturbance = Disturbance()
    elif not isinstance(disturbance, Disturbance):
        raise SimulationError(
            "disturbance must be a Disturbance, HubDisturbance or AirloadDisturbance"
        )
    gref = pl.g_reference
    hub = (
        disturbance.hub.coefficients(R) * np.repeat(gref, 2)[None, :]
        if disturbance.hub is not None
        else np.zeros((R, 6))
    )
    air = (
        disturbance.airload.coefficients(R) if disturbance.airload is not None else np.zeros((R, 6))
    )
    psi_rev = dp.dt * np.arange(K)
    N = pl.harmonic
    cosN, sinN = np.cos(N * psi_rev), np.sin(N * psi_rev)
    # hub disturbance samples (R, K, p)
    if np.any(hub):
        hub_samples = (
            hub[:, None, 0::2] * cosN[None, :, None] + hub[:, None, 1::2] * sinN[None, :, None]
        )
    else:
        hub_samples = np.zeros((R, K, p))
    if noise is not None and any(s > 0 for s in noise.std_g):
        rng = np.random.default_rng(noise.seed)
        noise_samples = rng.standard_normal((R, K, p)) * (np.asarray(noise.std_g) * gref)
    else:
        noise_samples = np.zeros((R, K, p))
    Wv = _weights(vibration_weights, 2 * p)
    scale = np.repeat(1.0 / gref, 2)

    # open-loop steady-state baseline per revolution, straight in harmonics (2p x n maps)
    Zx = dp.Z_x * scale[:, None]
    Za = dp.Z_air * scale[:, None]
    z_hub = (hub_samples.reshape(R, K * p) @ dp.analyzer.T) * scale[None, :]
    # (the disturbance is usually constant or changes at a few revolutions: solve per distinct row)
    rows, inverse = np.unique(air, axis=0, return_inverse=True)
    x_ss = np.linalg.solve(np.eye(n) - dp.Phi_rev, dp.L_air @ rows.T).T[inverse.ravel()]
    base_h = x_ss @ Zx.T + air @ Za.T + z_hub
    baseline = np.sqrt(np.einsum("ri,ij,rj->r", base_h, Wv, base_h))

    x = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).reshape(n)
    kind = getattr(controller, "kind", "harmonic") if controller is not None else "none"
    if controller is not None:
        controller.reset()
    if kind in ("none", "harmonic"):
        harm, U, histories = _run_harmonic(
            dp, controller, x, R, air, hub_samples, noise_samples, scale
        )
    elif kind == "sampled":
        Y, P, commands = _run_sampled(dp, controller, x, R, air, hub_samples, noise_samples, gref)
        U = commands.reshape(R, K * m) @ _analyzer(K, m, N).T
        harm = (Y.reshape(R, K * p) @ dp.analyzer.T) * scale[None, :]
        samples = {
            "outputs": Y.reshape(R * K, p),
            "commands": commands.reshape(R * K, m),
            "positions": P.reshape(R * K, m),
        }

        def histories():
            return samples
    else:
        raise SimulationError(f"controller kind {kind!r} unknown; expected 'harmonic' or 'sampled'")
    vib = np.sqrt(np.einsum("ri,ij,rj->r", harm, Wv, harm))
    return SimulationResult(
        plant=pl,
        steps_per_rev=K,
        harmonics=harm,
        baseline_harmonics=base_h,
        u_history=U,
        vibration=vib,
        baseline=baseline,
        limits={g.name: g.actuator.limit_deg for g in pl.groups},
        controller_events=tuple(getattr(controller, "events", []) or []),
        harmonic_names=tuple(harmonic_vector_names(list(pl.output_names), N)),
        vibration_weights=Wv,
        _histories=histories,
    )


def _weights(w, size: int) -> np.ndarray:
    if w is None:
        return np.eye(size)
    w = np.asarray(w, dtype=float)
    if w.ndim == 1 and w.shape == (size,):
        w = np.diag(w)
    if w.shape != (size, size) or not np.all(np.isfinite(w)):
        raise SimulationError(f"vibration_weights must be ({size},) or ({size}, {size}), finite")
    if not np.allclose(w, w.T) or np.min(np.linalg.eigvalsh(w)) < -1e-12:
        raise SimulationError("vibration_weights must be symmetric positive semidefinite")
    return w


def _analyzer(K: int, m: int, N: int) -> np.ndarray:
    psi = 2 * math.pi * np.arange(K) / K
    a = np.zeros((2 * m, K, m))
    for i in range(m):
        a[2 * i, :, i] = 2.0 / K * np.cos(N * psi)
        a[2 * i + 1, :, i] = 2.0 / K * np.sin(N * psi)
    return a.reshape(2 * m, K * m)


def _run_harmonic(dp, controller, x, R, air, hub_samples, noise_samples, scale):
    """Lifted simulation, one revolution per step; returns (harmonics (R, 2p), U (R, 2m), a
    function forming the sample histories)."""
    K = dp.steps_per_rev
    m = dp.plant.n_inputs
    p = 3
    n = x.size
    u = np.zeros(2 * m) if controller is None else np.asarray(controller.initial_command(), float)
    if u.shape != (2 * m,):
        raise SimulationError(f"controller command has shape {u.shape}; expected ({2 * m},)")
    O2 = dp.O.reshape(K * p, -1)
    Hu2 = dp.H_u.reshape(K * p, -1)
    Ha2 = dp.H_air.reshape(K * p, -1)
    extra = (hub_samples + noise_samples).reshape(R, K * p)
    # per revolution only the N/rev harmonics (2p x n maps) and the next start state
    Zx = dp.Z_x * scale[:, None]
    Zu = dp.Z_u * scale[:, None]
    z_air = (air @ dp.Z_air.T + extra @ dp.analyzer.T) * scale[None, :]
    x_air = air @ dp.L_air.T
    X = np.empty((R, n))
    U = np.zeros((R, 2 * m))
    if controller is None:
        Phi_rev = dp.Phi_rev
        for r in range(R):
            X[r] = x
            x = Phi_rev @ x + x_air[r]
        harm = X @ Zx.T + z_air
    else:
        harm = np.empty((R, 2 * p))
        # one matrix-vector product each on the stacked [x; u] of the revolution
        Z_xu = np.hstack([Zx, Zu])
        F_xu = np.hstack([dp.Phi_rev, dp.L_u])
        xu = np.empty(n + 2 * m)
        update = controller.update
        for r in range(R):
            U[r] = u
            X[r] = x
            xu[:n], xu[n:] = x, u
            z = Z_xu @ xu + z_air[r]
            harm[r] = z
            x = F_xu @ xu + x_air[r]
            u = np.asarray(update(r, z), dtype=float)
            if u.shape != (2 * m,):
                raise SimulationError(
                    f"controller returned a command of shape {u.shape} at revolution {r}; "
                    f"expected ({2 * m},)"
                )
        bad = ~np.isfinite(U).all(axis=1)
        if bad.any():
            raise SimulationError(
                f"controller returned a non-finite command at revolution {int(np.argmax(bad)) - 1}"
            )

    def histories() -> dict:
        act = dp.actuator_states
        Op2 = dp.O_pos.reshape(K * m, -1)[:, act]
        Y = X @ O2.T + U @ Hu2.T + air @ Ha2.T + extra
        P = X[:, act] @ Op2.T + U @ dp.Hpos_u.reshape(K * m, -1).T
        P += air @ dp.Hpos_air.reshape(K * m, -1).T
        psi_rev = dp.dt * np.arange(K)
        N = dp.plant.harmonic
        # held command at sample k: u_c cos(N psi_k) + u_s sin(N psi_k) per input
        cmd = (
            U[:, None, 0::2] * np.cos(N * psi_rev)[None, :, None]
            + U[:, None, 1::2] * np.sin(N * psi_rev)[None, :, None]
        )
        return {
            "outputs": Y.reshape(R * K, p),
            "commands": cmd.reshape(R * K, m),
            "positions": P.reshape(R * K, m),
        }

    return harm, U, histories


def _run_sampled(dp, controller, x, R, air, hub_samples, noise_samples, gref):
    K = dp.steps_per_rev
    pl = dp.plant
    m = pl.n_inputs
    p = 3
    Ak, Bk, Ck, Dk = (np.asarray(M, dtype=float) for M in controller.discrete(dp.dt))
    nk = Ak.shape[0]
    if Bk.shape != (nk, p) or Ck.shape != (m, nk) or Dk.shape != (m, p):
        raise SimulationError("sampled controller matrices have incompatible shapes")
    # per-step plant matrices (the same at every step for an LTI plant, periodic otherwise)
    Phi, Gam, C, D = dp.step_matrices()
    Cp = pl.C_pos
    # y = y_free + D v and v = Ck xi + Dk y / g: solve the algebraic loop once, if there is one
    if np.any(Dk):
        G_loop = np.linalg.inv(np.eye(p)[None] - D @ (Dk / gref[None, :])[None])
    else:
        G_loop = np.broadcast_to(np.eye(p), (K, p, p))
    xi = np.zeros(nk)
    Y = np.empty((R, K, p))
    P = np.empty((R, K, m))
    V = np.empty((R, K, m))
    inv_g = 1.0 / gref
    for r in range(R):
        for j in range(K):
            y_free = C[j] @ x + dp.D_air[j] @ air[r] + hub_samples[r, j] + noise_samples[r, j]
            y = G_loop[j] @ (y_free + D[j] @ (Ck @ xi))
            v = Ck @ xi + Dk @ (y * inv_g)
            Y[r, j], V[r, j], P[r, j] = y, v, Cp @ x
            x = Phi[j] @ x + Gam[j] @ v + dp.G_air[j] @ air[r]
            xi = Ak @ xi + Bk @ (y * inv_g)
    return Y, P, V


def identify_tmatrix(
    plant: Plant | DiscretePlant,
    *,
    steps_per_rev: int = 64,
    revolutions: int = 40,
    amplitude_deg: float = 1.0,
) -> np.ndarray:
    """The N/rev T-matrix identified from simulated steady states: one open-loop run per
    input harmonic (``amplitude_deg`` in that channel alone), measured after ``revolutions``
    (g units).  For checking :meth:`DiscretePlant.tmatrix` / :meth:`Plant.tmatrix`."""
    if not (isinstance(amplitude_deg, int | float) and amplitude_deg > 0):
        raise SimulationError("amplitude_deg must be a positive number")
    dp = plant if isinstance(plant, DiscretePlant) else discretize(plant, steps_per_rev)
    n = 2 * dp.plant.n_inputs
    base = simulate(dp, None, revolutions=revolutions).harmonics[-1]
    T = np.empty((6, n))
    for j in range(n):
        u = np.zeros(n)
        u[j] = amplitude_deg
        T[:, j] = simulate(dp, OpenLoopInput(u), revolutions=revolutions).harmonics[-1] - base
        T[:, j] /= amplitude_deg
    return T
