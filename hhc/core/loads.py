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
with the propeller moment), and the actuator powers moment x rate.

The loads are perturbations about trim, as the plant is (the steady trim pitch, flap angle and
their steady loads are not in it).  The flap's section aerodynamics and mass are the rotor
file's (:func:`hhc.models.actuator_loads.flap_properties`: thin-airfoil flap theory of the
chord fraction unless the file states values).  With held (zero-order-hold) commands the
actuator accelerations, and with them the inertial hinge moment, jump at the sample instants;
the value at a sample is that of the step starting there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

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


def _blade_combination(x0, xc, xs, psi_q):
    """x_q = x0 + xc cos psi_q + xs sin psi_q over the trailing axis pairs (T, k) x (T,)."""
    c, s = np.cos(psi_q)[:, None], np.sin(psi_q)[:, None]
    return x0 + xc * c + xs * s


def _rotating(x, d1, d2, psi_q):
    """A blade's value, rate and acceleration from MBC triples (each (T, 3, k)) of a quantity,
    its psi-rate and its psi-acceleration (module docstring)."""
    c, s = np.cos(psi_q)[:, None], np.sin(psi_q)[:, None]
    val = x[:, 0] + x[:, 1] * c + x[:, 2] * s
    rate = d1[:, 0] + (d1[:, 1] + x[:, 2]) * c + (d1[:, 2] - x[:, 1]) * s
    acc = (
        d2[:, 0] + (d2[:, 1] + 2 * d1[:, 2] - x[:, 1]) * c + (d2[:, 2] - 2 * d1[:, 1] - x[:, 2]) * s
    )
    return val, rate, acc


class _Cache:
    """A few values kept per object (compared by identity, the object held so that its id is
    not reused): the plant matrices at the sample azimuths per discretization, the linear
    load maps per rotor structure, flaps and advance ratio.  Computed once, they are shared
    by the runs of a comparison or a sweep on one plant."""

    def __init__(self, size: int = 16) -> None:
        self.size = size
        self.items: dict = {}

    def get(self, owner, key, make):
        k = (id(owner), key)
        hit = self.items.get(k)
        if hit is not None and hit[0] is owner:
            return hit[1]
        value = make()
        if len(self.items) >= self.size:
            self.items.pop(next(iter(self.items)))
        self.items[k] = (owner, value)
        return value


_CACHE = _Cache()


def _step_maps(dp):
    """Per-step maps (K, n, n) Phi_j^T, (K, n, m) Gamma_j (or (K, n, 2m) G_cmd for continuous
    commands) of a discretization, and whether its commands are continuous."""
    K = dp.steps_per_rev
    if hasattr(dp, "Phi_j"):
        PhiT = np.ascontiguousarray(dp.Phi_j.transpose(0, 2, 1))
        if dp.commands == "continuous":
            return PhiT, dp.G_cmd, True
        return PhiT, dp.Gamma_j, False
    PhiT = np.ascontiguousarray(dp.Phi.T)
    return (
        np.broadcast_to(PhiT, (K, *PhiT.shape)),
        np.broadcast_to(dp.Gamma, (K, *dp.Gamma.shape)),
        False,
    )


def _sample_states(dp, X, V, U, air) -> np.ndarray:
    """(R, K + 1, n) plant states at every sample and at the end of each revolution from the
    start states X (R, n), the held
    commands V (R, K, m), the command harmonics U (R, 2m) and airload coefficients air (R, 6),
    with the exact per-step maps of the discretization."""
    K = dp.steps_per_rev
    R, n = X.shape
    PhiT, G, continuous = _CACHE.get(dp, "steps", lambda: _step_maps(dp))
    # the input increments of every step at once, (K, R, n): commands (held, or the harmonics
    # of continuous ones) and the airload
    if continuous:
        inc = U @ G.transpose(0, 2, 1)
    else:
        inc = V.transpose(1, 0, 2) @ G.transpose(0, 2, 1)
    inc += air @ dp.G_air.transpose(0, 2, 1)
    x = np.array(X, dtype=float)
    out = np.empty((K + 1, R, n))
    for j in range(K):
        out[j] = x
        x = x @ PhiT[j] + inc[j]
    out[K] = x  # the end of the revolution
    return out.transpose(1, 0, 2)


def _rate_matrices(dp):
    """(A, B, B_alpha) of the continuous plant at the K sample azimuths (periodic plant:
    (K, ...) each; LTI: the constant matrices)."""
    pl = dp.plant
    # only the rows of the rates are needed (their derivatives are the accelerations)
    rows = [i for i, s in enumerate(pl.state_names) if s.endswith(("_dot", "_rate"))]
    if hasattr(dp, "Phi_j"):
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
        A, B, Ba = (np.roll(M, -shift, axis=0) for M in (A, B, Ba))
        t = (0, 2, 1)
        dx = (
            x.transpose(1, 0, 2) @ A.transpose(t)
            + V.transpose(1, 0, 2) @ B.transpose(t)
            + alpha.transpose(1, 0, 2) @ Ba.transpose(t)
        )
        out[:, :, rows] = dx.transpose(1, 0, 2)
    else:
        out[:, :, rows] = x @ A.T + V @ B.T + alpha @ Ba.T
    return out


def _flaps(model):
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


def _motions(dp, states, V, air, shift: int) -> tuple[BladeMotion, ...]:
    """:func:`blade_motions` from the states (R, K + 1, n) of :func:`_sample_states`, at the
    samples (shift 0) or the ends of the steps (shift 1)."""
    pl = dp.plant
    model = pl.model
    K = dp.steps_per_rev
    R = states.shape[0]
    x = states[:, shift : shift + K]
    if shift and getattr(dp, "commands", "zoh") == "continuous":
        V = np.roll(V, -1, axis=1)  # the sinusoid at psi_{j+1} (the harmonics are per revolution)
    dx = _state_rates(dp, x, V, air, shift)
    T = R * K
    x, dx = x.reshape(T, -1), dx.reshape(T, -1)
    names = list(pl.state_names)
    idx = {s: i for i, s in enumerate(names)}
    nb, nm = pl.n_blades, model.structure.n_modes
    flaps = _flaps(model)
    nf = len(flaps)
    psi = dp.dt * (np.arange(T) + shift)
    mu = float(model.flight.mu)

    def triples(fmt: str, k: int) -> list[int]:
        return [idx[fmt.format(k=k + 1, b=b)] for b in "0cs"]

    def actuator(prefix: str) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """(T, 3, 1) position, rate and acceleration [rad, per psi] of one actuator group's
        MBC channels, or None if not actuated."""
        pos = [idx.get(f"{prefix}_{b}_pos") for b in "0cs"]
        if any(i is None for i in pos):
            return None
        rate = [idx[f"{prefix}_{b}_rate"] for b in "0cs"]
        return x[:, pos, None], x[:, rate, None], dx[:, rate, None]

    theta = actuator("theta")
    etas = [actuator("eta" if nf == 1 else f"eta{k + 1}") for k in range(nf)]
    periodic = "a1_b0" in idx
    if not periodic:
        mod = np.stack([x[:, triples("a{k}_{b}", k)] for k in range(nm)], axis=2)
        mod_d = np.stack([x[:, triples("a{k}_{b}_dot", k)] for k in range(nm)], axis=2)
        mod_dd = np.stack([dx[:, triples("a{k}_{b}_dot", k)] for k in range(nm)], axis=2)
    lam = [idx.get(f"lambda_{b}") for b in "0cs"]
    lam_x = x[:, lam] if lam[0] is not None else np.zeros((T, 3))
    # the airload disturbance angle [rad] of each MBC component at the samples
    N = pl.harmonic
    cn, sn = np.cos(N * psi[:K]), np.sin(N * psi[:K])  # (the same in every revolution)
    alpha = (
        (air[:, None, 0::2] * cn[None, :, None] + air[:, None, 1::2] * sn[None, :, None]) * DEG
    ).reshape(T, 3)
    out = []
    for q in range(nb):
        psi_q = psi + 2.0 * math.pi * q / nb
        if periodic:
            a = [idx[f"a{k + 1}_b{q}"] for k in range(nm)]
            ad = [idx[f"a{k + 1}_b{q}_dot"] for k in range(nm)]
            modal, modal_rate, modal_acc = x[:, a], x[:, ad], dx[:, ad]
        else:
            modal, modal_rate, modal_acc = _rotating(mod, mod_d, mod_dd, psi_q)
        zero = np.zeros(T)
        if theta is None:
            th = (zero, zero, zero)
        else:
            th = tuple(v[:, 0] for v in _rotating(*theta, psi_q))
        eta = np.zeros((3, T, nf))
        for k, e in enumerate(etas):
            if e is not None:
                eta[:, :, k] = np.stack([v[:, 0] for v in _rotating(*e, psi_q)])
        alpha_q = _blade_combination(alpha[:, :1], alpha[:, 1:2], alpha[:, 2:3], psi_q)[:, 0]
        inflow = lam_x[:, 0] - alpha_q * mu * np.sin(psi_q)
        inflow_r = lam_x[:, 1] * np.cos(psi_q) + lam_x[:, 2] * np.sin(psi_q) - alpha_q
        out.append(
            BladeMotion(
                structure=model.structure,
                flaps=flaps,
                modal=modal,
                modal_rate=modal_rate,
                modal_acc=modal_acc,
                theta_r=th[0],
                theta_r_rate=th[1],
                theta_r_acc=th[2],
                eta=eta[0],
                eta_rate=eta[1],
                eta_acc=eta[2],
                inflow=inflow,
                inflow_r=inflow_r,
                mu=mu,
                azimuth=psi_q if mu > 0 else None,
            )
        )
    return tuple(out)


#: fields of a BladeMotion, in the order of the motion vector z of :func:`_motion_vector`
_FIELDS = (
    "modal", "modal_rate", "modal_acc", "theta_r", "theta_r_rate", "theta_r_acc",
    "eta", "eta_rate", "eta_acc", "inflow", "inflow_r",
)  # fmt: skip
#: azimuths at which the load operators are sampled to find their azimuthal dependence
_N_AZIMUTHS = 8
#: the harmonics of the blade azimuth the load coefficients hold (u_T = r + mu sin psi enters
#: at most squared: the dynamic pressure); more are checked for and must vanish
_DEGREE = 2


def _motion_vector(m: BladeMotion) -> np.ndarray:
    """(K, d) the motion's fields side by side (z of the linear load maps; the motions here
    have every field, ``inflow_r`` included)."""
    return np.hstack([np.reshape(getattr(m, f), (m.n_samples, -1)) for f in _FIELDS])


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
    values on unit motions at 8 azimuths (which resolve degree 4: the degree-3 and -4 parts
    are checked to vanish).  None if they do not (then the caller evaluates directly)."""
    widths = [np.reshape(getattr(template, f), (template.n_samples, -1)).shape[1] for f in _FIELDS]
    d = sum(widths)
    psi = 2.0 * math.pi * np.arange(_N_AZIMUTHS) / _N_AZIMUTHS
    Z = np.tile(np.eye(d), (_N_AZIMUTHS, 1))  # sample (a, i): unit motion i at azimuth a
    az = np.repeat(psi, d)
    fields, j = {}, 0
    for name, w in zip(_FIELDS, widths, strict=True):
        col = Z[:, j : j + w]
        fields[name] = col if np.ndim(getattr(template, name)) == 2 else col[:, 0]
        j += w
    mu = template.mu
    basis = BladeMotion(
        structure=template.structure,
        flaps=template.flaps,
        **fields,
        mu=mu,
        azimuth=az if mu > 0 else None,
        aerodynamic=template.aerodynamic,
    )
    F = _trig(psi, _N_AZIMUTHS // 2)  # (8, 9): exact for degree 3 plus the Nyquist cosine
    F = F[:, :_N_AZIMUTHS]  # drop sin 4 psi (zero at the samples)
    maps = []
    for op in ops:
        vals = np.asarray(op(basis), dtype=float).reshape(_N_AZIMUTHS, d)
        coef = np.linalg.solve(F, vals)  # (8, d) trigonometric coefficients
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

    ops = [hinge(k) for k in index.values()] + [lambda m: pitch_link_moment(m)["total"]]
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
    ends = [_motions(dp, states, V, air, shift) for shift in (0, 1)]
    flaps = ends[0][0].flaps
    nf = len(flaps)
    flap_groups = [g for g in pl.groups if g.name != "swashplate"]
    index = {
        g.name: (0 if nf == 1 else int(g.name.removeprefix("servoflap")) - 1) for g in flap_groups
    }
    template = ends[0][0]
    key = ("load maps", tuple(flaps), tuple(index.items()), template.mu)
    ops, maps = _CACHE.get(model.structure, key, lambda: _operators(props, flaps, index, template))
    nb = len(ends[0])
    T = template.n_samples
    h = dp.dt
    # loads (operator, blade, sample, end) and the rates (blade, sample, end) they multiply
    loads = np.empty((len(ops), nb, T, 2))
    for e, motions in enumerate(ends):
        psi = h * (np.arange(T) + e)
        for q, m in enumerate(motions):
            if maps is None:  # not of the expected form: evaluate directly
                loads[:, q, :, e] = [op(m) for op in ops]
                continue
            z = _motion_vector(m)
            f = _trig(psi + 2.0 * math.pi * q / nb, _DEGREE)
            for i, C in enumerate(maps):
                loads[i, q, :, e] = np.einsum("tk,tk->t", f, z @ C.T)

    def rates(field: str, k: int | None = None) -> np.ndarray:
        v = [
            [getattr(m, field) if k is None else getattr(m, field)[:, k] for m in motions]
            for motions in ends
        ]
        return np.stack([np.stack(v[0]), np.stack(v[1])], axis=-1) * Om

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
