"""Time-domain simulation of a plant with injected N/rev disturbances and measurement noise.

The plant is discretized exactly (:func:`hhc.core.discrete.discretize`: zero-order-held
commands, exactly integrated airload sinusoid, sampled hub loads).  Controllers that act once
per revolution (``controller.kind == "harmonic"``, the default) are simulated a whole
revolution per step with the lifted maps of :class:`~hhc.core.discrete.DiscretePlant`;
controllers with ``kind == "sampled"`` (an LQG) are LTI, so their loop closed at every sample
is lifted per revolution too (:func:`_run_sampled`).

Controller interface (abstract classes in :mod:`hhc.controllers.base`):

``kind`` (``"harmonic"`` or ``"sampled"``), ``reset()``, ``events`` (a list of
``{"rev", "kind", "detail"}``), and for harmonic controllers ``initial_command() -> u`` and
``update(rev, z) -> u``: called at the end of revolution ``rev`` with its measured N/rev
harmonic vector z (g units, [CT_Nc, CT_Ns, CM_Nc, ...]); ``u`` is the interleaved N/rev command
harmonic vector in degrees [x1_Nc, x1_Ns, ...] over the plant inputs, applied from the next
revolution on.  Sampled controllers provide ``discrete(dt_psi)`` returning (Ak, Bk, Ck, Dk)
from the sampled outputs in g units to the commands in degrees.

The result is a :class:`hhc.core.results.SimulationResult`.  The vibration index is the
Euclidean norm of the N/rev hub-load harmonic vector in g units, sqrt(z^T W z) with W = I by
default (``vibration_weights``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hhc import defaults
from hhc._limits import check_memory
from hhc._threads import single_threaded
from hhc._validation import check_int, check_weight
from hhc.conventions import harmonic_vector_names
from hhc.core.discrete import DiscretePlant, discretize
from hhc.core.disturbance import AirloadDisturbance, Disturbance, HubDisturbance, Noise
from hhc.core.harmonics import analyzer_matrix
from hhc.core.intersample import IntersampleMaps
from hhc.core.loads import ActuatorLoadHistories, load_histories
from hhc.core.plant import Plant
from hhc.core.results import SimulationResult
from hhc.errors import InputError, RunError

__all__ = ["run_bytes", "simulate"]

#: methods a controller must provide, by kind (hhc.controllers.base)
_INTERFACE = {
    "harmonic": ("reset", "initial_command", "update"),
    "sampled": ("reset", "discrete"),
}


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


@single_threaded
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
        noisy = noise_samples if np.any(noise_samples) else None
        harm, U, histories = _run_sampled(dp, controller, x, R, air, hub, noisy, gref)
        harm = harm * scale[None, :]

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
        _intersample=_intersample_factory(dp),
        _loads=_loads_factory(dp, air),
    )


def _loads_factory(dp: DiscretePlant, air: np.ndarray) -> Callable[..., ActuatorLoadHistories]:
    """``(first, stop, X, V, U) -> ActuatorLoadHistories`` of revolutions first .. stop - 1 from
    the start states X (R, n), held commands V (R, K, m) and command harmonics U (R, 2m) of
    the run (:func:`hhc.core.loads.load_histories`)."""

    def loads(first: int, stop: int, X, V, U) -> ActuatorLoadHistories:
        sl = slice(first, stop)
        return load_histories(dp, X[sl], V[sl], U[sl], air[sl], first)

    return loads


def _intersample_factory(dp: DiscretePlant) -> Callable[[int], IntersampleMaps]:
    """``points -> IntersampleMaps.of(dp, points)``, each built once (on first use)."""
    built: dict[int, IntersampleMaps] = {}

    def maps(points: int) -> IntersampleMaps:
        if points not in built:
            built[points] = IntersampleMaps.of(dp, points)
        return built[points]

    return maps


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
        # the actuator states at every sample (positions and rates), for the positions between
        # samples; exact recursion of the actuator block from each revolution's start state
        steps = IntersampleMaps.of(dp, 1)
        w = steps.quadrature(U, K)
        xa = steps.sample_states(X[:, act], cmd, w)
        return {
            "outputs": Y.reshape(R * K, p),
            "commands": cmd.reshape(R * K, m),
            "positions": P.reshape(R * K, m),
            "actuator_states": xa.reshape(R * K, -1),
            "quadrature": None if w is None else w.reshape(R * K, m),
            "start_states": X,
        }

    return harm, U, histories


def _run_sampled(dp, controller, x0, R, air, hub, noise_samples, gref):
    """Sampled (LTI) controller on the sampled plant, lifted per revolution.

    The controller is LTI, so the loop closed at every sample is a linear system in
    s = [x; xi] (plant and controller states) whose step maps repeat every revolution (the
    same at every step for an LTI plant, periodic for the periodic plant).  Its exogenous
    inputs per revolution are the airload and hub-disturbance harmonic coefficients
    e = [air (6); hub (6)] (entering through per-step matrices) and the sampled noise.  One
    revolution maps ``s_{r+1} = Psi s_r + G_e e_r + G_w w_r``; every sample of the revolution
    is ``out_j = O_j s_r + T_j e_r (+ noise terms)``, with out = [y; v; positions].  The
    per-revolution harmonics are formed from reduced maps during the run; the sample
    histories on first access.  Returns (harmonics (R, 2p) in coefficients, U (R, 2m) command
    harmonics, histories function).
    """
    K = dp.steps_per_rev
    pl = dp.plant
    m, n, p = pl.n_inputs, x0.size, 3
    N = pl.harmonic
    Ak, Bk, Ck, Dk = (np.asarray(M, dtype=float) for M in controller.discrete(dp.dt))
    nk = Ak.shape[0]
    if Ak.shape != (nk, nk) or Bk.shape != (nk, p) or Ck.shape != (m, nk) or Dk.shape != (m, p):
        raise InputError(
            f"sampled controller matrices have incompatible shapes: Ak {Ak.shape}, Bk "
            f"{Bk.shape}, Ck {Ck.shape}, Dk {Dk.shape}; expected ({nk}, {nk}), ({nk}, {p}), "
            f"({m}, {nk}), ({m}, {p})"
        )
    Phi, Gam, C, D = dp.step_matrices()
    lti = getattr(dp, "time_invariant", True)
    ns = n + nk
    Kd = Dk / gref[None, :]  # g-unit input of the controller
    Kb = Bk / gref[None, :]
    psi = dp.dt * np.arange(K)
    Bh = np.zeros((K, p, 6))  # hub harmonic coefficients -> sample j
    Bh[:, np.arange(p), 2 * np.arange(p)] = np.cos(N * psi)[:, None]
    Bh[:, np.arange(p), 2 * np.arange(p) + 1] = np.sin(N * psi)[:, None]
    Ckz = np.hstack([np.zeros((m, n)), Ck])
    act = dp.actuator_states
    na = act.size
    Sel = np.zeros((na, ns))  # the actuator states, for positions between samples
    Sel[np.arange(na), act] = 1.0
    E = np.concatenate([dp.D_air, Bh], axis=2)  # (K, p, 12): exogenous -> free output

    def loop(j):
        """Step-j closed loop: (Acl, Bw, Cout, Dw, G) with G the algebraic-loop gain."""
        G = np.linalg.inv(np.eye(p) - D[j] @ Kd) if np.any(Dk) else np.eye(p)
        Cy = G @ np.hstack([C[j], D[j] @ Ck])
        Cv = Ckz + Kd @ Cy
        Acl = np.zeros((ns, ns))
        Acl[:n, :n] = Phi[j]
        Acl[n:, n:] = Ak
        Acl[:n] += Gam[j] @ Cv
        Acl[n:] += Kb @ Cy
        Bw = np.vstack([Gam[j] @ Kd @ G, Kb @ G])
        Cout = np.vstack([Cy, Cv, Sel])
        Dw = np.vstack([G, Kd @ G, np.zeros((na, p))])
        return Acl, Bw, Cout, Dw, G

    def exogenous(j, G):
        """Step-j exogenous maps (Be, De) of e = [air; hub]."""
        Dye = G @ E[j]
        Dve = Kd @ Dye
        Be = np.vstack([Gam[j] @ Dve, Kb @ Dye])
        Be[:n, :6] += dp.G_air[j]
        return Be, np.vstack([Dye, Dve, np.zeros((na, 12))])

    q = p + m + na  # out = [y; v; actuator states]
    with_noise = noise_samples is not None
    O = np.empty((K, q, ns))  # sample j of a revolution from the revolution's start state
    Te = np.empty((K, q, 12))  # ... from its exogenous harmonics
    Xe = np.zeros((ns, 12))
    if lti:
        Acl, Bw, Cout, Dw, G = loop(0)
        Orow = Cout
        for j in range(K):  # row recursion O_j = Cout Acl^j: q x ns products only
            Be, De = exogenous(j, G)
            O[j] = Orow
            Te[j] = Cout @ Xe + De
            Xe = Acl @ Xe + Be
            Orow = Orow @ Acl
        Psi = np.linalg.matrix_power(Acl, K)
        if with_noise:
            # Markov parameters H_d: sample j from the noise at sample j - d
            H = np.empty((K, q, p))
            H[0] = Dw
            H[1:] = O[: K - 1] @ Bw
            Gam_w = np.empty((K, ns, p))  # end-of-revolution state from the noise at sample i
            g = Bw
            for i in range(K - 1, -1, -1):
                Gam_w[i] = g
                g = Acl @ g
            Tw = np.zeros((K, q, K, p))
            for d in range(K):
                idx = np.arange(d, K)
                Tw[idx, :, idx - d, :] = H[d]
    else:
        Ps = np.eye(ns)
        if with_noise:
            Xw = np.zeros((ns, K * p))
            Tw = np.zeros((K, q, K, p))
        for j in range(K):  # products of the per-step maps over the revolution
            Acl, Bw, Cout, Dw, G = loop(j)
            Be, De = exogenous(j, G)
            O[j] = Cout @ Ps
            Te[j] = Cout @ Xe + De
            Xe = Acl @ Xe + Be
            Ps = Acl @ Ps
            if with_noise:
                Tw[j] = (Cout @ Xw).reshape(q, K, p)
                Tw[j, :, j, :] += Dw
                Xw = Acl @ Xw
                Xw[:, j * p : (j + 1) * p] += Bw
        Psi = Ps
        if with_noise:
            Gam_w = Xw.reshape(ns, K, p).transpose(1, 0, 2)
    e = np.hstack([air, hub])  # (R, 12)
    F = e @ Xe.T
    if with_noise:
        Wn = noise_samples.reshape(R, K * p)
        F += Wn @ Gam_w.transpose(1, 0, 2).reshape(ns, K * p).T
    S = np.empty((R, ns))
    s_r = np.concatenate([x0, np.zeros(nk)])
    for r in range(R):
        S[r] = s_r
        s_r = Psi @ s_r + F[r]
    if not np.isfinite(S).all():
        raise RunError(
            f"the sampled closed loop diverged (non-finite state at revolution "
            f"{int(np.argmax(~np.isfinite(S).all(axis=1)))})"
        )
    # harmonics per revolution through reduced maps: analyzer x (state, exogenous, noise) maps
    Ay = dp.analyzer  # (2p, K p)
    Au = analyzer_matrix(m, N, K)  # (2m, K m)
    Oy, Ov = O[:, :p].reshape(K * p, ns), O[:, p : p + m].reshape(K * m, ns)
    Tey, Tev = Te[:, :p].reshape(K * p, 12), Te[:, p : p + m].reshape(K * m, 12)
    harm = S @ (Ay @ Oy).T + e @ (Ay @ Tey).T
    U = S @ (Au @ Ov).T + e @ (Au @ Tev).T
    if with_noise:
        harm += Wn @ (Ay @ Tw[:, :p].reshape(K * p, K * p)).T
        U += Wn @ (Au @ Tw[:, p : p + m].reshape(K * m, K * p)).T

    def histories() -> dict:
        out = (S @ O.reshape(K * q, ns).T + e @ Te.reshape(K * q, 12).T).reshape(R, K, q)
        if with_noise:
            out += (Wn @ Tw.reshape(K * q, K * p).T).reshape(R, K, q)
        xa = out[:, :, p + m :].reshape(R * K, na)
        return {
            "outputs": out[:, :, :p].reshape(R * K, p),
            "commands": out[:, :, p : p + m].reshape(R * K, m),
            "positions": xa @ pl.C_pos[:, act].T,
            "actuator_states": xa,
            "start_states": S[:, :n],
        }

    return harm, U, histories
