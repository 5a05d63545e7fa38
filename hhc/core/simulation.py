"""Time-domain simulation of a plant with injected N/rev disturbances and measurement noise.

The plant is discretized exactly (:func:`hhc.core.discrete.discretize`: zero-order-held
commands, exactly integrated airload sinusoid, sampled hub loads).  Controllers that act once
per revolution (``controller.kind == "harmonic"``, the default) are simulated a whole
revolution per step with the lifted maps of :class:`~hhc.core.discrete.DiscretePlant`;
controllers with ``kind == "sampled"`` (an LQG) are simulated step by step.

Controller interface (abstract classes in :mod:`hhc.controllers.base`):

``kind`` (``"harmonic"`` or ``"sampled"``), ``reset()``, ``events`` (a list of
``{"rev", "kind", "detail"}``), and for harmonic controllers ``initial_command() -> u`` and
``update(rev, z) -> u``: called at the end of revolution ``rev`` with its measured N/rev
harmonic vector z (g units, [CT_Nc, CT_Ns, CM_Nc, ...]); ``u`` is the interleaved N/rev command
harmonic vector in degrees [x1_Nc, x1_Ns, ...] over the plant inputs, applied from the next
revolution on.  Sampled controllers provide ``discrete(dt_psi)`` returning (Ak, Bk, Ck, Dk)
from the sampled outputs in g units to the commands in degrees.

The vibration index is the Euclidean norm of the N/rev hub-load harmonic vector in g units,
sqrt(z^T W z) with W = I by default (``vibration_weights``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from hhc import defaults
from hhc._limits import check_memory
from hhc._validation import check_int, check_weight
from hhc.conventions import harmonic_vector_names
from hhc.core.bladeframe import mbc_to_blades
from hhc.core.discrete import DiscretePlant, discretize
from hhc.core.disturbance import AirloadDisturbance, HubDisturbance, Noise
from hhc.core.harmonics import analyzer_matrix
from hhc.core.plant import Plant
from hhc.errors import InputError, RunError

__all__ = ["Disturbance", "SimulationResult", "run_bytes", "simulate"]

#: methods a controller must provide, by kind (hhc.controllers.base)
_INTERFACE = {
    "harmonic": ("reset", "initial_command", "update"),
    "sampled": ("reset", "discrete"),
}


@dataclass(frozen=True)
class Disturbance:
    """The disturbances of one simulation (either may be ``None``).

    Parameters
    ----------
    hub : HubDisturbance, optional
        Output-additive N/rev hub loads (g units).
    airload : AirloadDisturbance, optional
        N/rev uniform angle-of-attack airload (deg).
    """

    hub: HubDisturbance | None = None
    airload: AirloadDisturbance | None = None

    def __post_init__(self) -> None:
        if self.hub is not None and not isinstance(self.hub, HubDisturbance):
            raise InputError(f"Disturbance hub must be a HubDisturbance; got {self.hub!r}")
        if self.airload is not None and not isinstance(self.airload, AirloadDisturbance):
            raise InputError(
                f"Disturbance airload must be an AirloadDisturbance; got {self.airload!r}"
            )


def run_bytes(
    revolutions: int, steps_per_rev: int, n_states: int, n_inputs: int, n_blade_groups: int
):
    """Estimated memory of a simulation and its histories [bytes].

    Per sample: the hub-load, noise and output samples (3 each, with temporaries), commands and
    positions (``n_inputs`` each, twice) and the blade-frame deflection of every blade of every
    actuator group (twice); per revolution the start state, the harmonics and the commands.

    Parameters
    ----------
    revolutions, steps_per_rev : int
        R and K.
    n_states, n_inputs : int
        States n and plant inputs m.
    n_blade_groups : int
        Blades x actuator groups (blade-frame histories).

    Returns
    -------
    float
    """
    per_sample = 4 * 3 + 4 * n_inputs + 2 * n_blade_groups
    per_rev = 2 * n_states + 8 * 3 + 4 * n_inputs
    return 8.0 * float(revolutions) * (float(steps_per_rev) * per_sample + per_rev)


def _run_words(revolutions, steps=None) -> tuple[str, str]:
    size = f"{revolutions} revolutions" + ("" if steps is None else f" x {steps} steps")
    return f"a simulation of {size}", "run fewer revolutions or fewer steps per revolution"


def _controller_kind(controller) -> str:
    """The controller's kind, after checking that it provides the interface of that kind."""
    if controller is None:
        return "none"
    kind = getattr(controller, "kind", "harmonic")
    if kind not in _INTERFACE:
        raise InputError(
            f"controller kind {kind!r} unknown; expected 'harmonic' or 'sampled' "
            "(see hhc.controllers.base)"
        )
    missing = [m for m in _INTERFACE[kind] if not callable(getattr(controller, m, None))]
    if missing:
        raise InputError(
            f"{type(controller).__name__} is not a {kind} controller: it lacks "
            f"{', '.join(m + '()' for m in missing)} (derive it from "
            f"hhc.controllers.base.{kind.capitalize()}Controller)"
        )
    return kind


@dataclass(frozen=True)
class SimulationResult:
    """Time histories and per-revolution summaries of a simulation.

    Time: ``psi`` [rad] (``revs`` = psi / 2 pi, ``seconds`` via the rotor speed).  The
    per-revolution results are computed during the run; the per-sample histories
    (``outputs``, ``commands``, ``positions``, ``blade_deflection``) and what derives from them
    (``peak_deflection``, limit ``events``) are formed from the recorded revolution start
    states on first access, in one vectorized pass.

    R revolutions, p = 3 hub loads, m commands; harmonic vectors interleave (cos, sin) at the
    blade-passage harmonic N (``[CT_Nc, CT_Ns, CM_Nc, ...]``).

    Parameters
    ----------
    plant : Plant
        The simulated plant.
    steps_per_rev : int
        Samples per revolution K.
    harmonics : numpy.ndarray, shape (R, 2p)
        Measured N/rev hub-load harmonics per revolution, g units.
    baseline_harmonics : numpy.ndarray, shape (R, 2p)
        Open-loop steady-state harmonics for each revolution's disturbance, g units.
    u_history : numpy.ndarray, shape (R, 2m)
        N/rev command harmonic vector applied in each revolution [deg] (for a sampled
        controller, the N/rev harmonics of its held commands over the revolution).
    vibration : numpy.ndarray, shape (R,)
        Vibration index per revolution, sqrt(z' W z) [g].
    baseline : numpy.ndarray, shape (R,)
        Open-loop steady-state vibration index [g].
    limits : dict of str to float
        Actuator group -> blade-frame deflection limit [deg].
    controller_events : tuple of dict, optional
        The controller's ``{"rev", "kind", "detail"}`` records.
    harmonic_names : tuple of str, optional
        Names of the harmonic vector entries (``CT_3c``, ``CT_3s``, ...).
    vibration_weights : numpy.ndarray, shape (2p, 2p), optional
        Weights W of the vibration index.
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
        pos = self.positions
        out = {}
        for g in self.plant.groups:
            x = pos[:, list(g.index)] + np.asarray(g.actuator.trim_deg)[None, :]
            out[g.name] = mbc_to_blades(x[:, 0], x[:, 1], x[:, 2], self.psi, self.plant.n_blades)
        return out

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
        """Mean vibration index over the last ``window`` revolutions.

        Parameters
        ----------
        window : int, optional
            Revolutions averaged (clipped to 1..R); default 10 % of the run, at least one.

        Returns
        -------
        float
            Vibration index [g].
        """
        w = self._window(window)
        return float(np.mean(self.vibration[-w:]))

    def baseline_vibration(self, window: int | None = None) -> float:
        """Open-loop steady-state vibration index for the disturbance of the same final window.

        Parameters
        ----------
        window : int, optional
            Revolutions averaged, as in :meth:`final_vibration`.

        Returns
        -------
        float
            Mean baseline vibration index [g].
        """
        w = self._window(window)
        return float(np.mean(self.baseline[-w:]))

    def _window(self, window):
        R = self.revolutions
        return max(1, R // 10) if window is None else max(1, min(R, int(window)))

    def reduction_percent(self, window: int | None = None) -> float:
        """Vibration reduction against the open-loop baseline over the final window.

        Parameters
        ----------
        window : int, optional
            Revolutions averaged, as in :meth:`final_vibration`.

        Returns
        -------
        float
            ``100 (1 - final / baseline)`` [%]; 0 if the baseline is zero.
        """
        b = self.baseline_vibration(window)
        if b <= 0:
            return 0.0
        return 100.0 * (1.0 - self.final_vibration(window) / b)

    def converged_rev(self, fraction: float = 0.95) -> int | None:
        """First revolution from which the vibration index stays within (1 - fraction) of the
        achieved reduction of its final value.

        That is, VI_r <= final + (1 - fraction)(baseline - final) for every later revolution.

        Parameters
        ----------
        fraction : float, optional
            Share of the achieved reduction that must have been reached.

        Returns
        -------
        int or None
            0-based revolution; ``None`` if nothing was reduced.
        """
        final, base = self.final_vibration(), self.baseline_vibration()
        if base <= final:
            return None
        bound = final + (1 - fraction) * (base - final)
        above = np.nonzero(self.vibration > bound)[0]
        return 0 if above.size == 0 else int(above[-1] + 1)

    def limit_violations(self, tol: float = 1e-9) -> dict:
        """Number of revolutions in which each actuator exceeded its blade-frame limit.

        Parameters
        ----------
        tol : float, optional
            Relative tolerance: a peak counts when it exceeds ``limit (1 + tol)``.

        Returns
        -------
        dict of str to int
            Actuator group -> revolutions over its limit.
        """
        return {
            g: int(np.sum(self.peak_deflection[g] > self.limits[g] * (1 + tol)))
            for g in self.peak_deflection
        }

    def summary(self) -> dict:
        """JSON-ready summary: vibration index [g] (baseline, final), reduction [%], peak
        blade deflection and limit per actuator group [deg], revolutions over a limit, the
        revolution of convergence, revolutions, steps per revolution and the event count."""
        peak = {g: float(np.max(v)) for g, v in self.peak_deflection.items()}
        return {
            "baseline_vibration_g": self.baseline_vibration(),
            "final_vibration_g": self.final_vibration(),
            "vibration_reduction_percent": self.reduction_percent(),
            "peak_deflection_deg": peak,
            "limit_deg": dict(self.limits),
            "limit_violations": self.limit_violations(),
            "converged_rev": self.converged_rev(),
            "revolutions": self.revolutions,
            "steps_per_rev": self.steps_per_rev,
            "events": len(self.events),
        }


def simulate(
    plant: Plant | DiscretePlant,
    controller=None,
    *,
    revolutions: int,
    steps_per_rev: int = defaults.STEPS_PER_REV,
    disturbance: Disturbance | HubDisturbance | AirloadDisturbance | None = None,
    noise: Noise | None = None,
    vibration_weights=None,
    x0=None,
) -> SimulationResult:
    """Simulate ``plant`` under ``controller`` (``None``: no control) for ``revolutions``.

    Parameters
    ----------
    plant : a :class:`~hhc.core.plant.Plant` or a :class:`DiscretePlant` from :func:`discretize`
        (reuse it across runs to skip the discretization).
    controller : harmonic or sampled controller (module docstring), or ``None``.
    revolutions : number of rotor revolutions (>= 1).
    steps_per_rev : samples per revolution K.
    disturbance : hub (output-additive) and/or airload disturbance.
    noise : measurement noise (seeded).
    vibration_weights : (2p,) or (2p, 2p) weights W of the vibration index (default identity).
    x0 : initial state (default zero).
    """
    revolutions = check_int("revolutions", revolutions, 1)
    dp = plant if isinstance(plant, DiscretePlant) else discretize(plant, steps_per_rev)
    pl = dp.plant
    K = dp.steps_per_rev
    R = int(revolutions)
    n = pl.n_states
    m = pl.n_inputs
    p = 3
    check_memory(run_bytes(R, K, n, m, pl.n_blades * len(pl.groups)), *_run_words(R, K))
    if isinstance(disturbance, HubDisturbance):
        disturbance = Disturbance(hub=disturbance)
    elif isinstance(disturbance, AirloadDisturbance):
        disturbance = Disturbance(airload=disturbance)
    elif disturbance is None:
        disturbance = Disturbance()
    elif not isinstance(disturbance, Disturbance):
        raise InputError("disturbance must be a Disturbance, HubDisturbance or AirloadDisturbance")
    gref = pl.g_reference
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is checked after the run
        hub = (
            disturbance.hub.coefficients(R) * np.repeat(gref, 2)[None, :]
            if disturbance.hub is not None
            else np.zeros((R, 6))
        )
        air = (
            disturbance.airload.coefficients(R)
            if disturbance.airload is not None
            else np.zeros((R, 6))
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
    Wv = (
        np.eye(2 * p)
        if vibration_weights is None
        else np.array(check_weight("vibration_weights", vibration_weights, 2 * p, definite=False))
    )
    scale = np.repeat(1.0 / gref, 2)

    with np.errstate(over="ignore", invalid="ignore"):  # a divergence is checked below
        return _simulate(
            dp, controller, R, hub_samples, noise_samples, air, hub, Wv, scale, x0, gref
        )


def _check_finite(harm, vib, baseline, U) -> None:
    """A run whose results overflow is a failure naming where, never a NaN in the summary."""
    for what, arr, hint in (
        (
            "the open-loop baseline (the disturbance alone)",
            baseline,
            "the disturbance grows without bound: check [disturbance] growth_per_rev "
            "(a relative growth per revolution: 0.01 is 1 %/rev)",
        ),
        (
            "the controller's command",
            np.abs(U).sum(axis=1),
            "the controller diverges: reduce alpha, or check its model",
        ),
        (
            "the hub-load harmonics",
            vib,
            "the closed loop diverges: reduce alpha, or check the controller's model",
        ),
    ):
        bad = ~np.isfinite(arr)
        if bad.any():
            r = int(np.argmax(bad))
            raise RunError(
                f"the simulation overflowed: {what} is not finite from revolution {r} of "
                f"{arr.shape[0]} on; {hint}"
            )


def _simulate(dp, controller, R, hub_samples, noise_samples, air, hub, Wv, scale, x0, gref):
    pl = dp.plant
    K = dp.steps_per_rev
    n = pl.n_states
    m = pl.n_inputs
    p = 3
    N = pl.harmonic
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
    kind = _controller_kind(controller)
    if controller is not None:
        controller.reset()
    if kind in ("none", "harmonic"):
        harm, U, histories = _run_harmonic(
            dp, controller, x, R, air, hub_samples, noise_samples, scale
        )
    elif kind == "sampled":
        Y, P, commands = _run_sampled(dp, controller, x, R, air, hub_samples, noise_samples, gref)
        U = commands.reshape(R, K * m) @ analyzer_matrix(m, N, K).T
        harm = (Y.reshape(R, K * p) @ dp.analyzer.T) * scale[None, :]
        samples = {
            "outputs": Y.reshape(R * K, p),
            "commands": commands.reshape(R * K, m),
            "positions": P.reshape(R * K, m),
        }

        def histories():
            return samples

    with np.errstate(over="ignore", invalid="ignore"):
        vib = np.sqrt(np.einsum("ri,ij,rj->r", harm, Wv, harm))
    _check_finite(harm, vib, baseline, U)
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


def _run_harmonic(dp, controller, x, R, air, hub_samples, noise_samples, scale):
    """Lifted simulation, one revolution per step; returns (harmonics (R, 2p), U (R, 2m), a
    function forming the sample histories)."""
    K = dp.steps_per_rev
    m = dp.plant.n_inputs
    p = 3
    n = x.size
    u = np.zeros(2 * m) if controller is None else np.asarray(controller.initial_command(), float)
    if u.shape != (2 * m,):
        raise InputError(f"controller command has shape {u.shape}; expected ({2 * m},)")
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
                raise InputError(
                    f"controller returned a command of shape {u.shape} at revolution {r}; "
                    f"expected ({2 * m},)"
                )
        bad = ~np.isfinite(U).all(axis=1)
        if bad.any():
            raise RunError(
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
        raise InputError("sampled controller matrices have incompatible shapes")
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
