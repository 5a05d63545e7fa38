"""Actuator loads of a simulation as time histories: per blade, per actuator group, SI (issue 19).

A simulation records the plant state at the start of every revolution and the held command of
every step (:mod:`hhc.core.simulation`); :func:`load_histories` re-runs the exact per-step maps
of the discretized plant from those start states over the revolutions asked for, so it has the
full state at every sample, and its psi-derivative from the continuous plant's state equation
(x' = A(psi) x + B(psi) v + B_alpha(psi) alpha, the held command v of the step that starts at
the sample).  From them it forms every blade's motion, a
:class:`~hhc.models.blade_motion.BladeMotion`:

* LTI plant (fixed-frame MBC states): blade q at psi_q = psi + 2 pi q / N moves as
  x_q = x_0 + x_c cos psi_q + x_s sin psi_q for the modal amplitudes, the root pitch (swashplate
  servo position) and each servoflap angle (its actuator position), with the rotating-frame
  rates and accelerations x_q' = x_0' + (x_c' + x_s) cos psi_q + (x_s' - x_c) sin psi_q and
  x_q'' = x_0'' + (x_c'' + 2 x_s' - x_c) cos psi_q + (x_s'' - 2 x_c' - x_s) sin psi_q;
* periodic plant: the modal amplitudes and rates of every blade are states, the actuators
  (fixed-frame) as above;

the inflow lambda_0 + r (lambda_c cos psi_q + lambda_s sin psi_q) (thesis Eq. 2.55) and the
airload disturbance alpha_q = alpha_0 + alpha_c cos psi_q + alpha_s sin psi_q, a uniform angle of
attack over the span, as the normal-velocity change -alpha_q u_T it is (u_T = r + mu sin psi_q).
The load operators of :mod:`hhc.models.actuator_loads` then give, per blade, each servoflap's
hinge moment (aerodynamic + inertial + centrifugal) and the pitch-link moment (force summation
with the propeller and centrifugal cg-offset moments), and the actuator powers moment x rate.

The loads are perturbations about trim, as the plant is (the steady trim pitch, flap angle and
their steady loads are not in it).  The flap's section aerodynamics and mass are the rotor
file's (:func:`hhc.models.actuator_loads.flap_properties`: thin-airfoil flap theory of the
chord fraction unless the file states values).  With held (zero-order-hold) commands the
actuator accelerations, and with them the inertial moments, jump at the sample instants: the
histories hold both ends of every step (:class:`ActuatorLoadHistories`).

The load operators are linear in the blade motion, with coefficients that depend on the blade
azimuth through u_T = r + mu sin psi_q only (degree 2): they are sampled once per rotor, flap
set and advance ratio on unit motions (:func:`_linear_maps`) and applied to every blade's
motion as matrix products, which makes a run's loads cost a few milliseconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hhc._memo import ObjectMemo
from hhc.conventions import DEG
from hhc.errors import InputError, RunError
from hhc.models.actuator_loads import (
    G0,
    SI_SCALE,
    flap_properties,
    pitch_link_moment,
    servoflap_hinge_moment,
)
from hhc.models.blade_motion import BladeMotion

__all__ = ["ActuatorLoadHistories", "blade_motions", "load_histories"]


@dataclass(frozen=True)
class ActuatorLoadHistories:
    """Actuator loads of revolutions ``first .. first + R - 1`` of a run, per blade, SI.

    T = R K samples (K per revolution), blade q at psi_q = psi + 2 pi q / N.  Every history is
    (N_blades, T, 2): ``[..., 0]`` at the sample, the value of the step that starts there, and
    ``[..., 1]`` at the end of that step, just before the next sample.  Held commands make the
    actuator accelerations, and with them the inertial moments, jump at the samples; the two
    ends of every step give the statistics below by the trapezoidal rule over each step, whose
    error falls as 1 / K^2 (the samples alone would carry a 1 / K bias from the jumps).  Where
    nothing jumps (continuous commands) the end of a step is the next sample's value.

    Moments are what the actuator applies (the servoflap actuator on its flap about the hinge,
    trailing edge down; the pitch link on the blade at the root, nose up); power is moment x
    rate, positive when the actuator does work (:mod:`hhc.models.actuator_loads`).

    Parameters
    ----------
    psi : numpy.ndarray, shape (T,)
        Fixed-frame azimuth of every sample [rad] (of the run: 2 pi per revolution).
    first : int
        The first revolution.
    steps_per_rev : int
        K.
    omega : float
        Rotor speed [rad/s].
    hinge_moment : dict of str to numpy.ndarray
        Servoflap group -> hinge moment [N m], (N_blades, T, 2).
    flap_rate : dict of str to numpy.ndarray
        Servoflap group -> flap rate eta_dot [rad/s].
    pitch_link_moment : numpy.ndarray
        Pitch-link moment [N m] (in every run: with no swashplate actuator the link is held).
    pitch_rate : numpy.ndarray
        Root-pitch rate theta_r_dot [rad/s] (zero without a swashplate actuator).
    power : dict of str to numpy.ndarray
        Actuator group -> power [W]: a servoflap group's H eta_dot, the swashplate's pitch-link
        moment x theta_r_dot.
    centrifugal_g : dict of str to float
        Servoflap group -> centrifugal acceleration Omega^2 r at the flap's mid-span [g].
    """

    psi: np.ndarray
    first: int
    steps_per_rev: int
    omega: float
    hinge_moment: dict
    flap_rate: dict
    pitch_link_moment: np.ndarray
    pitch_rate: np.ndarray
    power: dict
    centrifugal_g: dict

    @property
    def revolutions(self) -> int:
        """R, the revolutions held."""
        return self.psi.size // self.steps_per_rev

    def summary(self) -> dict:
        """Per actuator group, over the revolutions held and all blades (JSON-ready floats).

        Returns
        -------
        dict
            ``peak_hinge_moment_Nm`` (servoflap groups: max |H| at both ends of every step),
            ``peak_pitch_moment_Nm`` (``{"swashplate": max |pitch-link moment|}``, in every
            run), ``actuator_power_W`` (actuated groups: the time mean of |P| per blade, the
            mean of the blades: what an actuator that cannot recover energy supplies),
            ``mean_actuator_power_W`` (the net time mean per blade), ``peak_actuator_power_W``
            (max |P|) and ``servoflap_centrifugal_g`` (mid-span).
        """

        def peak(x):
            return float(np.max(np.abs(x)))

        def mean(x):  # the trapezoidal rule over every step: the mean of its two ends
            return float(np.mean(x))

        return {
            "peak_hinge_moment_Nm": {g: peak(h) for g, h in self.hinge_moment.items()},
            "peak_pitch_moment_Nm": {"swashplate": peak(self.pitch_link_moment)},
            "actuator_power_W": {g: mean(np.abs(p)) for g, p in self.power.items()},
            "mean_actuator_power_W": {g: mean(p) for g, p in self.power.items()},
            "peak_actuator_power_W": {g: peak(p) for g, p in self.power.items()},
            "servoflap_centrifugal_g": dict(self.centrifugal_g),
        }


#: the plant matrices at the sample azimuths per discretization and the linear load maps per
#: rotor structure, flaps and advance ratio, while their owner lives: computed once, they are
#: shared by the runs of a comparison or a sweep
_CACHE = ObjectMemo(512)


def _step_maps(dp):
    """Per-step maps (K, n, n) Phi_j, (K, n, m) Gamma_j (or (K, n, 2m) G_cmd for continuous
    commands) of a discretization, and whether its commands are continuous."""
    K = dp.steps_per_rev
    if hasattr(dp, "Phi_j"):
        if dp.commands == "continuous":
            return dp.Phi_j, dp.G_cmd, True
        return dp.Phi_j, dp.Gamma_j, False
    return (
        np.broadcast_to(dp.Phi, (K, *dp.Phi.shape)),
        np.broadcast_to(dp.Gamma, (K, *dp.Gamma.shape)),
        False,
    )


def _sample_states(dp, X, V, U, air) -> np.ndarray:
    """(R, K + 1, n) plant states at every sample and at the end of each revolution from the
    start states X (R, n), the held commands V (R, K, m), the command harmonics U (R, 2m) and
    airload coefficients air (R, 6), with the exact per-step maps of the discretization."""
    K = dp.steps_per_rev
    R, n = X.shape
    Phi, G, continuous = _step_maps(dp)
    # the input increments of every step at once, (K, n, R): commands (held, or the harmonics
    # of continuous ones) and the airload
    if continuous:
        inc = G @ U.T
    else:
        inc = G @ V.transpose(1, 2, 0)
    inc += dp.G_air @ air.T
    x = np.array(X.T, dtype=float)  # (n, R): the states as columns
    out = np.empty((K + 1, n, R))
    for j in range(K):
        out[j] = x
        x = Phi[j] @ x + inc[j]
    out[K] = x  # the end of the revolution
    return out.transpose(2, 0, 1)


def _rate_matrices(dp):
    """(A, B, B_alpha) of the continuous plant at the K sample azimuths (periodic plant:
    (K, ...) each; LTI: the constant matrices)."""
    pl = dp.plant
    # only the rows of the rates are needed (their derivatives are the accelerations)
    rows = [i for i, s in enumerate(pl.state_names) if s.endswith(("_dot", "_rate"))]
    if hasattr(dp, "Phi_j"):
        # PeriodicPlant.matrices at the samples: kept from the discretization, and the periodic
        # rotor's part shared by the plants of one rotor (the actuator sets of a comparison or
        # a sweep)
        M = pl.matrices(dp.dt * np.arange(dp.steps_per_rev))
        return rows, M.A[:, rows], M.B[:, rows], M.B_alpha[:, rows]
    return rows, pl.A[rows], pl.B[rows], pl.B_alpha[rows]


def _state_rates(dp, x, V, air, shift: int) -> np.ndarray:
    """(R, K, n) psi-derivatives x' = A x + B v + B_alpha alpha at psi_{j + shift}, j = 0..K-1,
    of the states x (R, K, n) there under the commands V (R, K, m) (those of the rate states;
    the others, not needed, are left zero)."""
    pl = dp.plant
    K = dp.steps_per_rev
    psi = dp.dt * (np.arange(K) + shift)
    N = pl.harmonic
    # alpha_b(psi) [deg] of each MBC component b from the coefficient pairs (cos, sin)
    alpha = (
        air[:, None, 0::2] * np.cos(N * psi)[None, :, None]
        + air[:, None, 1::2] * np.sin(N * psi)[None, :, None]
    )
    rows, A, B, Ba = _CACHE.get(dp, "rates", lambda: _rate_matrices(dp))
    out = np.zeros(x.shape)
    if A.ndim == 3:  # batched over the azimuths, (K, R, n)
        if shift:  # the operands at psi_{j + 1} beside the matrices there, at (j + 1) mod K
            x, V, alpha = (np.roll(a, shift, axis=1) for a in (x, V, alpha))
        t = (0, 2, 1)
        dx = (
            x.transpose(1, 0, 2) @ A.transpose(t)
            + V.transpose(1, 0, 2) @ B.transpose(t)
            + alpha.transpose(1, 0, 2) @ Ba.transpose(t)
        )
        out[:, :, rows] = (
            np.roll(dx.transpose(1, 0, 2), -shift, axis=1) if shift else dx.transpose(1, 0, 2)
        )
    else:
        out[:, :, rows] = x @ A.T + V @ B.T + alpha @ Ba.T
    return out


def _flaps(model):
    """The model's servoflaps (the rotor file's, moved to the model's spans)."""
    props = model.structure.props
    if tuple(f.span for f in props.servoflaps) == tuple(model.flaps):
        return props.servoflaps
    return props.with_servoflaps(model.flaps).servoflaps


def blade_motions(dp, X, V, U, air, *, at: str = "start") -> tuple[BladeMotion, ...]:
    """Every blade's motion at the samples of R revolutions of a simulation, or at the ends of
    the steps that start there.

    Parameters
    ----------
    dp : DiscretePlant or PeriodicDiscretePlant
        The simulated plant's discretization.
    X : numpy.ndarray, shape (R, n)
        Plant states at the start of each revolution.
    V : numpy.ndarray, shape (R, K, m)
        Held commands of every step [deg].
    U : numpy.ndarray, shape (R, 2m)
        The N/rev command harmonics of each revolution [deg] (for continuous commands).
    air : numpy.ndarray, shape (R, 6)
        Airload disturbance coefficients of each revolution [deg].
    at : {"start", "end"}, optional
        ``"start"``: at the samples psi_j, the step's held command applied (the right limit);
        ``"end"``: at psi_{j+1}, the end of step j, under its command (the left limit of the
        next sample).

    Returns
    -------
    tuple of BladeMotion
        One per blade, R K samples each.

    Raises
    ------
    RunError
        If the model's inflow is quasi-static (not a state: the loads need it).
    InputError
        If ``at`` is neither ``"start"`` nor ``"end"``.
    """
    if at not in ("start", "end"):
        raise InputError(f"at = {at!r}; allowed: 'start', 'end'")
    if dp.plant.model.inflow_model == "quasi-static":
        raise RunError(
            "actuator loads need inflow = 'dynamic' or 'off' (the quasi-static inflow is not a "
            "state of the simulation); set [rotor] inflow"
        )
    X, V, U, air = (np.asarray(a, dtype=float) for a in (X, V, U, air))
    return _motions(dp, _sample_states(dp, X, V, U, air), V, air, 0 if at == "start" else 1)


def _layout(pl) -> dict:
    """Where a plant's states are (index arrays, one lookup per plant): the modal amplitudes
    and rates (LTI: (3, n_m) by MBC component and mode; periodic: (N, n_m) by blade), each
    actuator group's positions and rates (3,) or None, the inflow (3,) or None."""
    idx = {s: i for i, s in enumerate(pl.state_names)}
    nm = pl.model.structure.n_modes
    periodic = "a1_b0" in idx
    if periodic:
        rows = [[f"a{k + 1}_b{q}" for k in range(nm)] for q in range(pl.n_blades)]
    else:
        rows = [[f"a{k + 1}_{b}" for k in range(nm)] for b in "0cs"]
    modal = np.array([[idx[n] for n in r] for r in rows])
    modal_dot = np.array([[idx[n + "_dot"] for n in r] for r in rows])

    def actuator(prefix: str):
        pos = [idx.get(f"{prefix}_{b}_pos") for b in "0cs"]
        if any(i is None for i in pos):
            return None
        return np.array(pos), np.array([idx[f"{prefix}_{b}_rate"] for b in "0cs"])

    model = pl.model
    flaps = _CACHE.get(model.structure, ("flaps", model.flaps), lambda: _flaps(model))
    nf = len(flaps)
    lam = [idx.get(f"lambda_{b}") for b in "0cs"]
    return {
        "periodic": periodic,
        "modal": modal,
        "modal_dot": modal_dot,
        "theta": actuator("theta"),
        "eta": [actuator("eta" if nf == 1 else f"eta{k + 1}") for k in range(nf)],
        "lambda": None if lam[0] is None else np.array(lam),
        "flaps": flaps,
    }


def _fields(dp, states, V, air, shift: int) -> dict:
    """Every blade's motion fields (:data:`_FIELDS`, each (N, T, ...)) from the states
    (R, K + 1, n) of :func:`_sample_states`, at the samples (shift 0) or the ends of the steps
    (shift 1)."""
    pl = dp.plant
    K = dp.steps_per_rev
    R = states.shape[0]
    lay = _CACHE.get(pl, "layout", lambda: _layout(pl))
    x = states[:, shift : shift + K]
    if shift and getattr(dp, "commands", "zoh") == "continuous":
        V = np.roll(V, -1, axis=1)  # the sinusoid at psi_{j+1} (the harmonics are per revolution)
    dx = _state_rates(dp, x, V, air, shift)
    T = R * K
    x, dx = x.reshape(T, -1), dx.reshape(T, -1)
    nb = pl.n_blades
    nf = len(lay["flaps"])
    psi = dp.dt * (np.arange(T) + shift)
    psi_q = psi[None, :] + 2.0 * math.pi * np.arange(nb)[:, None] / nb  # (N, T)
    c, s = np.cos(psi_q)[:, :, None], np.sin(psi_q)[:, :, None]

    def rotating(v, d1, d2):
        """A blade's value, rate and acceleration (each (N, T, k)) from MBC triples (T, 3, k)
        of a quantity, its psi-rate and its psi-acceleration (module docstring)."""
        val = v[:, 0] + v[:, 1] * c + v[:, 2] * s
        rate = d1[:, 0] + (d1[:, 1] + v[:, 2]) * c + (d1[:, 2] - v[:, 1]) * s
        acc = d2[:, 0] + (d2[:, 1] + 2 * d1[:, 2] - v[:, 1]) * c
        acc = acc + (d2[:, 2] - 2 * d1[:, 1] - v[:, 2]) * s
        return val, rate, acc

    out: dict = {}
    if lay["periodic"]:
        m, md = lay["modal"], lay["modal_dot"]
        out["modal"] = x[:, m].transpose(1, 0, 2)
        out["modal_rate"] = x[:, md].transpose(1, 0, 2)
        out["modal_acc"] = dx[:, md].transpose(1, 0, 2)
    else:
        out["modal"], out["modal_rate"], out["modal_acc"] = rotating(
            x[:, lay["modal"]], x[:, lay["modal_dot"]], dx[:, lay["modal_dot"]]
        )
    th = lay["theta"]
    if th is None:
        for f in ("theta_r", "theta_r_rate", "theta_r_acc"):
            out[f] = np.zeros((nb, T))
    else:
        pos, rate = th
        vals = rotating(x[:, pos, None], x[:, rate, None], dx[:, rate, None])
        out["theta_r"], out["theta_r_rate"], out["theta_r_acc"] = (v[:, :, 0] for v in vals)
    for f in ("eta", "eta_rate", "eta_acc"):
        out[f] = np.zeros((nb, T, nf))
    for k, e in enumerate(lay["eta"]):
        if e is not None:
            pos, rate = e
            vals = rotating(x[:, pos, None], x[:, rate, None], dx[:, rate, None])
            for f, v in zip(("eta", "eta_rate", "eta_acc"), vals, strict=True):
                out[f][:, :, k] = v[:, :, 0]
    lam = np.zeros((T, 3)) if lay["lambda"] is None else x[:, lay["lambda"]]
    # the airload disturbance angle [rad] of each MBC component, then of each blade
    N = pl.harmonic
    cn, sn = np.cos(N * psi[:K]), np.sin(N * psi[:K])  # (the same in every revolution)
    alpha = (
        (air[:, None, 0::2] * cn[None, :, None] + air[:, None, 1::2] * sn[None, :, None]) * DEG
    ).reshape(T, 3)
    c, s = c[:, :, 0], s[:, :, 0]
    alpha_q = alpha[:, 0] + alpha[:, 1] * c + alpha[:, 2] * s
    mu = float(pl.model.flight.mu)
    out["inflow"] = lam[:, 0] - alpha_q * mu * s
    out["inflow_r"] = lam[:, 1] * c + lam[:, 2] * s - alpha_q
    out["psi_q"] = psi_q
    # [1, cos, sin, cos 2, sin 2] of the blade azimuths, (N, T, 5): the load maps' functions
    out["trig"] = np.stack([np.ones_like(c), c, s, c * c - s * s, 2.0 * s * c], axis=-1)
    return out


def _motions(dp, states, V, air, shift: int) -> tuple[BladeMotion, ...]:
    """:func:`blade_motions` from the states (R, K + 1, n) of :func:`_sample_states`."""
    f = _fields(dp, states, V, air, shift)
    return tuple(_motion(dp, f, q) for q in range(dp.plant.n_blades))


def _motion(dp, fields: dict, q: int) -> BladeMotion:
    """Blade q's :class:`BladeMotion` from :func:`_fields`."""
    model = dp.plant.model
    mu = float(model.flight.mu)
    return BladeMotion(
        structure=model.structure,
        flaps=_CACHE.get(dp.plant, "layout", lambda: _layout(dp.plant))["flaps"],
        **{f: fields[f][q] for f in _FIELDS},
        mu=mu,
        azimuth=fields["psi_q"][q] if mu > 0 else None,
    )


#: fields of a BladeMotion, in the order of the motion vector z of the linear load maps
_FIELDS = (
    "modal", "modal_rate", "modal_acc", "theta_r", "theta_r_rate", "theta_r_acc",
    "eta", "eta_rate", "eta_acc", "inflow", "inflow_r",
)  # fmt: skip
#: azimuths at which the load operators are sampled to find their azimuthal dependence in
#: forward flight (in hover they have none: one)
_N_AZIMUTHS = 6
#: the harmonics of the blade azimuth the load coefficients hold (u_T = r + mu sin psi enters
#: at most squared: the dynamic pressure); more are checked for and must vanish
_DEGREE = 2


def _trig(psi: np.ndarray, degree: int) -> np.ndarray:
    """(T, 2 degree + 1) [1, cos psi, sin psi, cos 2 psi, sin 2 psi, ...]."""
    k = np.arange(1, degree + 1)
    a = np.multiply.outer(psi, k)
    out = np.empty((psi.size, 2 * degree + 1))
    out[:, 0] = 1.0
    out[:, 1::2], out[:, 2::2] = np.cos(a), np.sin(a)
    return out


def _linear_maps(template: BladeMotion, ops) -> list[np.ndarray] | None:
    """Each load operator as load(t) = sum_k f_k(psi_q) (z(t) @ C[k]), C (2 D + 1, d), with
    f = [1, cos psi_q, sin psi_q, cos 2 psi_q, sin 2 psi_q] (D = 2) of the blade azimuth.

    The operators of :mod:`hhc.models.actuator_loads` are linear in the motion with
    coefficients that depend on the azimuth only through u_T = r + mu sin psi (at most
    squared) and mu cos psi: a trigonometric polynomial of degree 2, found exactly from its
    values on unit motions at 6 azimuths (which resolve the cosine of degree 3 too: it is
    checked to vanish); in hover (mu = 0) from one azimuth.  None if they are not of that form
    (then the caller evaluates them directly)."""
    widths = [np.reshape(getattr(template, f), (template.n_samples, -1)).shape[1] for f in _FIELDS]
    d = sum(widths)
    mu = template.mu
    P = _N_AZIMUTHS if mu > 0 else 1
    psi = 2.0 * math.pi * np.arange(P) / P
    Z = np.tile(np.eye(d), (P, 1))  # sample (a, i): unit motion i at azimuth a
    az = np.repeat(psi, d)
    fields, j = {}, 0
    for name, w in zip(_FIELDS, widths, strict=True):
        col = Z[:, j : j + w]
        fields[name] = col if np.ndim(getattr(template, name)) == 2 else col[:, 0]
        j += w
    basis = BladeMotion(
        structure=template.structure,
        flaps=template.flaps,
        **fields,
        mu=mu,
        azimuth=az if mu > 0 else None,
        aerodynamic=template.aerodynamic,
    )
    # [1, cos, sin, cos 2, sin 2, cos 3] at the 6 azimuths (sin 3 psi vanishes there)
    F = _trig(psi, P // 2)[:, :P]
    maps = []
    for op in ops:
        vals = np.asarray(op(basis), dtype=float).reshape(P, d)
        coef = np.zeros((2 * _DEGREE + 2, d))
        coef[:P] = np.linalg.solve(F, vals)  # trigonometric coefficients
        scale = np.max(np.abs(coef)) or 1.0
        if np.max(np.abs(coef[2 * _DEGREE + 1 :])) > 1e-11 * scale:
            return None
        maps.append(coef[: 2 * _DEGREE + 1])
    return maps


def _operators(props, flaps, index: dict, template: BladeMotion):
    """The load operators (each servoflap group's hinge moment, then the pitch-link moment) and
    their linear maps (:func:`_linear_maps`)."""

    def hinge(k: int):
        aero, mass = flap_properties(props, flaps[k])
        return lambda m: servoflap_hinge_moment(m, k, aero=aero, mass=mass)["total"]

    ops = [hinge(k) for k in index.values()] + [
        lambda m: pitch_link_moment(m, total_only=True)["total"]
    ]
    return ops, _linear_maps(template, ops)


def load_histories(dp, X, V, U, air, first: int = 0) -> ActuatorLoadHistories:
    """Actuator loads of R revolutions of a simulation (module docstring).

    The load operators are linear in the blade motion with coefficients of degree 2 in the
    blade azimuth (:func:`_linear_maps`): they are sampled once on unit motions and applied
    to every blade's motion vector, exactly (to round-off) and at a cost independent of the
    operators' quadrature.

    Parameters
    ----------
    dp : DiscretePlant or PeriodicDiscretePlant
        The simulated plant's discretization.
    X : numpy.ndarray, shape (R, n)
        Plant states at the start of each revolution.
    V : numpy.ndarray, shape (R, K, m)
        Held commands of every step [deg].
    U : numpy.ndarray, shape (R, 2m)
        The N/rev command harmonics of each revolution [deg] (for continuous commands).
    air : numpy.ndarray, shape (R, 6)
        Airload disturbance coefficients of each revolution [deg].
    first : int, optional
        Index of the first revolution (for the azimuth ``psi`` of the result).

    Returns
    -------
    ActuatorLoadHistories
    """
    pl = dp.plant
    model = pl.model
    props = model.structure.props
    Om = props.omega
    if model.inflow_model == "quasi-static":
        blade_motions(dp, X, V, U, air)  # raises the error that explains it
    X, V, U, air = (np.asarray(a, dtype=float) for a in (X, V, U, air))
    states = _sample_states(dp, X, V, U, air)
    ends = [_fields(dp, states, V, air, shift) for shift in (0, 1)]
    flaps = _CACHE.get(pl, "layout", lambda: _layout(pl))["flaps"]
    nf = len(flaps)
    flap_groups = [g for g in pl.groups if g.name != "swashplate"]
    index = {
        g.name: (0 if nf == 1 else int(g.name.removeprefix("servoflap")) - 1) for g in flap_groups
    }
    mu = float(model.flight.mu)
    key = ("load maps", tuple(flaps), tuple(index.items()), mu)
    ops, maps = _CACHE.get(
        model.structure, key, lambda: _operators(props, flaps, index, _motion(dp, ends[0], 0))
    )
    nb, T = ends[0]["psi_q"].shape
    # loads (operator, blade, sample, end) and the rates (blade, sample, end) they multiply
    loads = np.empty((len(ops), nb, T, 2))
    for e, f in enumerate(ends):
        if maps is None:  # not of the expected form: evaluate directly
            for q in range(nb):
                m = _motion(dp, f, q)
                loads[:, q, :, e] = [op(m) for op in ops]
            continue
        z = np.concatenate([np.reshape(f[n], (nb, T, -1)) for n in _FIELDS], axis=2)
        for i, C in enumerate(maps):
            loads[i, :, :, e] = np.einsum("qtk,qtk->qt", f["trig"], z @ C.T)

    def rates(field: str, k: int | None = None) -> np.ndarray:
        v = [f[field] if k is None else f[field][:, :, k] for f in ends]
        return np.stack(v, axis=-1) * Om

    hinge: dict[str, np.ndarray] = {}
    rate: dict[str, np.ndarray] = {}
    power: dict[str, np.ndarray] = {}
    g_load: dict[str, float] = {}
    R_si = props.radius * SI_SCALE[props.units]["length"]
    for i, grp in enumerate(flap_groups):
        k = index[grp.name]
        hinge[grp.name], rate[grp.name] = loads[i], rates("eta_rate", k)
        power[grp.name] = loads[i] * rate[grp.name]
        g_load[grp.name] = Om**2 * 0.5 * (flaps[k].inner + flaps[k].outer) * R_si / G0
    link = loads[-1]
    pitch_rate = rates("theta_r_rate")
    if any(g.name == "swashplate" for g in pl.groups):
        power["swashplate"] = link * pitch_rate
    power = {g.name: power[g.name] for g in pl.groups}  # in group order
    h = dp.dt
    return ActuatorLoadHistories(
        psi=2.0 * math.pi * first + h * np.arange(T),
        first=int(first),
        steps_per_rev=dp.steps_per_rev,
        omega=float(Om),
        hinge_moment=hinge,
        flap_rate=rate,
        pitch_link_moment=link,
        pitch_rate=pitch_rate,
        power=power,
        centrifugal_g=g_load,
    )
