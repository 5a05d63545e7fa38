"""Sampled-data LQG higher-harmonic control with an N/rev internal model.

The design is continuous-time, on the plant of :func:`hhc.core.plant.make_plant` in psi-time
(psi = Omega t, frequencies per rev) with the outputs in g units (``C`` and ``D`` divided by
``plant.g_reference``), commands in degrees.  The controller is then discretized exactly for
the sampled simulation (:meth:`LQGController.discrete`).

Structure (frequency-shaped LQG, the usual HHC-LQG form)
--------------------------------------------------------
*Internal model / cost filter.*  Each output channel ``y_i`` drives an undamped resonator at
N Omega (N = ``harmonic``, the blade-passage harmonic by default)::

    w_i' = [[-z N, N], [-N, -z N]] w_i + [1, 0]' y_i          (z = disturbance_damping)

so ``w`` is the demodulated-and-integrated N/rev content of the measured output (the
continuous counterpart of the integral action of T-matrix HHC).  The LQR is designed on the
plant augmented with these filters, ``xa = [x; w]``, with the cost

    J = int ( w' Q_vib w + x' q_state x + u' R_u u ) dpsi,

i.e. an N/rev resonant frequency weighting on the *total* output.  ``w`` is driven by the
measurement, so the filter poles at +-jN sit in the controller itself and the output
sensitivity S = (I - P K)^-1 has transmission zeros at +-jN in every output direction: the
N/rev hub loads are rejected exactly whenever the closed loop is stable, for *any* plant error
that keeps it stable (internal model principle).  The augmented pair is stabilizable iff
P(s) has full row rank at the filter poles (checked; m >= p inputs and no transmission zero
at N/rev), which is why this version is preferred over the alternative (LQR on x plus a
disturbance feedforward from the regulator equations A Pi + B Gamma = Pi S, C Pi + D Gamma +
E = 0): that feedforward cancels the disturbance only as well as the model T-matrix is right,
while the internal model needs only stability.

*Kalman estimator.*  The plant states are estimated with a Kalman filter (the dual Riccati
equation, as ``control.lqe``) on the plant augmented with an output-additive N/rev
disturbance model per channel (states d_c, d_s,
``d' = [[-z N, N], [-N, -z N]] d``, disturbance = d_c), the oscillators driven by white process
noise (``process_noise``, per state), optional fictitious noise at the plant input
(``input_noise``, loop-transfer-recovery style) and white measurement noise
(``measurement_noise``).  Control law ``u = -K_x x_hat - K_w w``.

Note: with ``input_noise = 0`` the plant states receive no process noise; since the plant is
stable the Kalman gain on them is then exactly zero, ``x_hat`` is an open-loop model copy
driven by ``u`` (an internal-model-control structure) and the disturbance estimate does not
feed the control law (6 unobservable controller states).  ``input_noise > 0`` makes the
estimator correct ``x_hat`` from the innovations (the disturbance model keeps the N/rev
content of ``y`` from being attributed to ``x``) and typically widens the input margins.

*Static gain / trim.*  The filter state w_s responds to a steady output (its DC gain is
-1/N), so the plain design has a static gain and also changes the quasi-steady hub loads
(S(0) != I: the HHC loop would fight the trim).  ``washout_per_rev = a > 0`` designs the whole
LQG on the washed-out plant H(s) P(s), H = s/(s + a) I (the washout states are appended to the
plant, so the LQR and the Kalman filter account for them), and implements K(s) = K_hp(s) H(s):
the loop K P = K_hp (H P) is exactly the designed one, K(0) = 0 (S(0) = I) and the N/rev
internal model is unchanged.
:meth:`LQGController.report` gives S(0).

Controller realization (input y [g], output u [deg]); state ``xi = [x_hat, d_hat, w]``
(with the washout: the design plant's states include its washout states, and the series
washout states follow ``w``)::

    Ak = [[Ae - L Ce - (Be - L De) Kxe, -(Be - L De) Kw], [0, Aw]],  Bk = [[L], [Bw]],
    Ck = -[Kxe, Kw],  Dk = 0.

Separation: the continuous closed-loop poles are those of the LQR (A_aug - B_aug K) and of
the estimator (Ae - L Ce).

Sampled data (:meth:`LQGController.discrete`): the controller is driven by the held output
samples, so its exact ZOH discretization ``[Ad, Bd] = expm([[Ak, Bk], [0, 0]] h)[:nk]`` (one
augmented matrix exponential) is exact for the simulation's held samples.  The discrete
internal model has poles exactly at exp(+-j N h), so sampled N/rev disturbances are rejected
exactly too.  The two holds (the staircase of output samples driving the controller and the
held command, h/2 of lag each) cost about N h rad of phase at N/rev (17 deg at N = 3 and 64
steps/rev), so the discrete closed loop with the exact ZOH plant (``Phi = expm(A h)``) is
checked for every step size: an unstable discrete loop raises :class:`DesignError`
(``on_unstable="raise"``) or is recorded as an event with its spectral radius
(``on_unstable="event"``).

Margins (:meth:`LQGController.report`) are loop-at-a-time at the plant input (loop broken at
one command channel, the others closed) via ``control.stability_margins`` on the exact
frequency response, plus the symmetric MIMO disk margin at the plant input.

References
----------
Hall, S. R., Wereley, N. M., "Performance of Higher Harmonic Control Algorithms for Helicopter
Vibration Reduction", J. Guidance, Control, and Dynamics 16(4), 1993 (HHC as an LTI
compensator with an N/rev internal model).
Francis, B. A., Wonham, W. M., "The internal model principle of control theory", Automatica 12,
1976.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.optimize as so
from numpy.typing import ArrayLike, NDArray

from hhc import defaults
from hhc._validation import FloatArray, check_int, check_real
from hhc.core.discrete import zoh
from hhc.errors import DesignError, InputError
from hhc.models.freqresp import frequency_response as _freqresp

from .base import SampledController, check_sign

__all__ = [
    "LQGController",
    "LQGDesign",
]

#: allowed range of the disturbance / internal-model damping ratio
MAX_DISTURBANCE_DAMPING = 0.1
#: relative rank tolerance of the stabilizability test sigma_min(P) / sigma_max(P)
_RANK_RTOL = 1e-9
ON_UNSTABLE = ("raise", "event")
#: what python-control's lqr/lqe raise when a Riccati equation has no stabilizing solution:
#: ControlArgument (a TypeError) and ControlDimension (a ValueError), scipy's LinAlgError and
#: ValueError from the Riccati solvers
_RICCATI_ERRORS = (ValueError, TypeError, np.linalg.LinAlgError)


# ----------------------------------------------------------------------------------------------
# validation helpers
# ----------------------------------------------------------------------------------------------
def _weight(name: str, value: ArrayLike, *, positive: bool) -> FloatArray:
    """A scalar or 1-D array of finite weights, all > 0 (``positive``) or >= 0; read-only."""
    rng = "> 0" if positive else ">= 0"
    if isinstance(value, bool) or np.iscomplexobj(value):
        raise InputError(f"{name} must be a real number or 1-D list, each {rng}; got {value!r}")
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"{name} must be a real number or 1-D list, each {rng}; got {value!r}"
        ) from exc
    if arr.ndim > 1 or arr.size == 0:
        raise InputError(
            f"{name} must be a scalar or a non-empty 1-D list, each {rng}; got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite and {rng}; got {value!r}")
    if (positive and np.any(arr <= 0.0)) or (not positive and np.any(arr < 0.0)):
        raise InputError(f"{name} must be {rng} (each entry); got {value!r}")
    arr.setflags(write=False)
    return arr


def _expand(name: str, weight: ArrayLike, n: int, label: str) -> FloatArray:
    w = np.asarray(weight, dtype=float)  # validated by the design (_weight)
    if w.ndim == 0:
        return np.full(n, float(w))
    if w.shape != (n,):
        raise InputError(
            f"{name} must be a scalar or have {n} entries (one per {label}); got {w.size}"
        )
    return np.array(w)


def _check_dt(dt: object) -> float:
    return check_real("dt_psi (rad of azimuth)", dt, lo=0.0, lo_open=True)


def _oscillator(N: int, zeta: float) -> FloatArray:
    return np.array([[-zeta * N, float(N)], [-float(N), -zeta * N]])


# ----------------------------------------------------------------------------------------------
# design parameters
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class LQGDesign:
    """Weights and noise intensities of the N/rev LQG (module docstring).

    Scalars apply to every channel; 1-D lists give one value per channel (sizes are checked
    against the plant by :class:`LQGController`).  Time is psi (rad), outputs in g, commands
    in degrees.

    Parameters
    ----------
    q_vib : weight of the N/rev filter states of each output channel (p,), > 0 (an unweighted
        undamped filter mode would make the LQR Riccati equation unsolvable).
    r_u : command weight per input (m,) [1/deg^2], > 0.
    q_state : weight of the plant states x' x, >= 0 (0: the plant is stable, no need).
    process_noise : intensity of the white noise driving each disturbance-oscillator state
        (p,) [g^2/rad], > 0.
    measurement_noise : intensity of the white measurement noise (p,) [g^2 rad], > 0.
    input_noise : intensity of fictitious white noise at the plant input (m,) [deg^2 rad],
        >= 0; default 100 (the estimator then corrects the plant states from the innovations;
        0: the Kalman gain on the plant states vanishes, see the module docstring).
    disturbance_damping : damping ratio z of the disturbance model and internal model,
        0 <= z <= 0.1.  z = 0 rejects N/rev exactly; z > 0 gives finite rejection
        (|S(jN)| > 0, see :meth:`LQGController.report`) and more tolerance of frequency drift.
        The rejection degrades quickly: on the CH-47 servoflap plant with the default weights
        sigma_max(S(jN)) is about 0.05 at z = 0.001, 0.2 at z = 0.005 and 0.67 at z = 0.02.
    washout_per_rev : corner a [per rev] of the DC washout s/(s + a) in front of the design
        (module docstring, "Static gain / trim"); default 0.3/rev (the loop leaves the trim
        alone: S(0) = I); 0: no washout; else 0 < a <= N/2.
    harmonic : harmonic of the internal model (None: the plant's blade-passage harmonic N),
        integer >= 1.
    """

    q_vib: ArrayLike = defaults.LQG_DESIGN["q_vib"]
    r_u: ArrayLike = defaults.LQG_DESIGN["r_u"]
    q_state: float = defaults.LQG_DESIGN["q_state"]
    process_noise: ArrayLike = defaults.LQG_DESIGN["process_noise"]
    measurement_noise: ArrayLike = defaults.LQG_DESIGN["measurement_noise"]
    input_noise: ArrayLike = defaults.LQG_DESIGN["input_noise"]
    disturbance_damping: float = defaults.LQG_DESIGN["disturbance_damping"]
    washout_per_rev: float = defaults.LQG_DESIGN["washout_per_rev"]
    harmonic: int | None = defaults.LQG_DESIGN["harmonic"]

    def __post_init__(self) -> None:
        for name, positive in (
            ("q_vib", True),
            ("r_u", True),
            ("process_noise", True),
            ("measurement_noise", True),
            ("input_noise", False),
        ):
            object.__setattr__(self, name, _weight(name, getattr(self, name), positive=positive))
        qs = _weight("q_state", self.q_state, positive=False)
        if qs.ndim != 0:
            raise InputError(f"q_state must be a scalar >= 0; got {self.q_state!r}")
        object.__setattr__(self, "q_state", float(qs))
        # a lightly damped N/rev model; a washout of 0 is off
        z = check_real(
            "disturbance_damping", self.disturbance_damping, lo=0.0, hi=MAX_DISTURBANCE_DAMPING
        )
        object.__setattr__(self, "disturbance_damping", z)
        object.__setattr__(
            self, "washout_per_rev", check_real("washout_per_rev", self.washout_per_rev, lo=0.0)
        )
        if self.harmonic is not None:
            object.__setattr__(self, "harmonic", check_int("harmonic (None or)", self.harmonic, 1))


#: the default design (its fields are the defaults of :class:`LQGController` and the registry)
_DEFAULT = LQGDesign()


# ----------------------------------------------------------------------------------------------
# the controller
# ----------------------------------------------------------------------------------------------
class LQGController(SampledController):
    """Continuous N/rev LQG designed on ``plant``, simulated as a sampled controller.

    Parameters
    ----------
    plant : hhc.core.plant.Plant
        The design plant (``A, B, C, D, g_reference, harmonic``; psi-time).
    q_vib : float or array_like, shape (p,)
        Weight of the N/rev filter states of each output channel, > 0 (:class:`LQGDesign`).
    r_u : float or array_like, shape (m,)
        Command weight per input [1/deg^2], > 0.
    q_state : float
        Weight of the plant states x' x, >= 0.
    process_noise : float or array_like, shape (p,)
        Intensity of the white noise driving each disturbance-oscillator state [g^2/rad], > 0.
    measurement_noise : float or array_like, shape (p,)
        Intensity of the white measurement noise [g^2 rad], > 0.
    input_noise : float or array_like, shape (m,)
        Intensity of fictitious white noise at the plant input [deg^2 rad], >= 0.
    disturbance_damping : float
        Damping ratio of the disturbance model and internal model, in [0, 0.1].
    washout_per_rev : float
        Corner a [per rev] of the DC washout s/(s + a); 0: no washout; else 0 < a <= N/2.
    harmonic : int or None
        Harmonic of the internal model (None: the plant's blade-passage harmonic N).
    on_unstable : str
        ``"raise"`` (default) or ``"event"``: what :meth:`discrete` does when the discrete
        closed loop with the exact ZOH plant is unstable (spectral radius >= 1).

    Attributes
    ----------
    kind : ``"sampled"`` (the :func:`hhc.core.simulation.simulate` interface).
    events : list of ``{"rev", "kind", "detail"}`` dicts (discrete-loop instability).
    design : the validated :class:`LQGDesign`.
    Ak, Bk, Ck, Dk : continuous controller from y [g] to u [deg] (state ``[x_hat, d_hat, w]``,
        plus the washout states if any).
    K, L : LQR gain on ``[x; w]`` and Kalman gain on ``[x; d]`` (x: the design plant's states).
    lqr_poles, kalman_poles, closed_loop_poles : continuous eigenvalues (per rad).

    Raises
    ------
    InputError
        Invalid weights / noise intensities (names the parameter and range).
    DesignError
        Unstabilizable design (fewer inputs than outputs, or a transmission zero of the plant
        at the internal-model frequency), or Riccati solver failure.
    """

    kind = "sampled"

    def __init__(
        self,
        plant,
        *,
        q_vib: ArrayLike = _DEFAULT.q_vib,
        r_u: ArrayLike = _DEFAULT.r_u,
        q_state: float = _DEFAULT.q_state,
        process_noise: ArrayLike = _DEFAULT.process_noise,
        measurement_noise: ArrayLike = _DEFAULT.measurement_noise,
        input_noise: ArrayLike = _DEFAULT.input_noise,
        disturbance_damping: float = _DEFAULT.disturbance_damping,
        washout_per_rev: float = _DEFAULT.washout_per_rev,
        harmonic: int | None = _DEFAULT.harmonic,
        on_unstable: str = "raise",
    ) -> None:
        design = LQGDesign(
            q_vib=q_vib,
            r_u=r_u,
            q_state=q_state,
            process_noise=process_noise,
            measurement_noise=measurement_noise,
            input_noise=input_noise,
            disturbance_damping=disturbance_damping,
            washout_per_rev=washout_per_rev,
            harmonic=harmonic,
        )
        self._init(plant, design, on_unstable)

    @classmethod
    def from_design(cls, plant, design: LQGDesign, *, on_unstable: str = "raise") -> LQGController:
        """Build the controller from a ready :class:`LQGDesign`.

        Parameters
        ----------
        plant : hhc.core.plant.Plant
            The design plant (psi-time).
        design : LQGDesign
            Weights and noise intensities.
        on_unstable : str, optional
            ``"raise"`` or ``"event"`` (see :class:`LQGController`).

        Returns
        -------
        LQGController
        """
        if not isinstance(design, LQGDesign):
            raise InputError(f"design must be an LQGDesign; got {type(design)!r}")
        self = cls.__new__(cls)
        self._init(plant, design, on_unstable)
        return self

    # -- design --------------------------------------------------------------------------------
    def _init(self, plant, design: LQGDesign, on_unstable: str) -> None:
        if on_unstable not in ON_UNSTABLE:
            raise InputError(f"on_unstable = {on_unstable!r}; allowed: {', '.join(ON_UNSTABLE)}")
        for attr in ("A", "B", "C", "D", "g_reference", "harmonic"):
            if not hasattr(plant, attr):
                raise InputError(f"plant must provide '{attr}' (an hhc.core.plant.Plant)")
        A = np.asarray(plant.A, dtype=float)
        B = np.asarray(plant.B, dtype=float)
        gref = np.asarray(plant.g_reference, dtype=float)
        n, m = B.shape
        p = gref.size
        if A.shape != (n, n) or np.shape(plant.C) != (p, n) or np.shape(plant.D) != (p, m):
            raise InputError("plant A, B, C, D and g_reference have inconsistent shapes")
        if not (np.all(np.isfinite(gref)) and np.all(gref > 0)):
            raise InputError("plant g_reference must be finite and > 0")
        self.plant = plant
        self.design = design
        self.on_unstable = on_unstable
        self.harmonic = int(plant.harmonic) if design.harmonic is None else design.harmonic
        self.events: list[dict[str, Any]] = []
        self._discrete_cache: dict[float, tuple] = {}
        self.discrete_checks: dict[float, dict[str, Any]] = {}

        N, zeta = self.harmonic, design.disturbance_damping
        inv_g = 1.0 / gref
        C = np.asarray(plant.C, dtype=float) * inv_g[:, None]
        D = np.asarray(plant.D, dtype=float) * inv_g[:, None]
        self.A, self.B, self.Cg, self.Dg = A, B, C, D
        self.n_plant, self.n_inputs, self.n_outputs = n, m, p

        q_vib = _expand("q_vib", design.q_vib, p, "output")
        r_u = _expand("r_u", design.r_u, m, "input")
        qd = _expand("process_noise", design.process_noise, p, "output")
        rn = _expand("measurement_noise", design.measurement_noise, p, "output")
        qi = _expand("input_noise", design.input_noise, m, "input")

        a = design.washout_per_rev
        if a > 0.5 * N:
            raise InputError(
                f"washout_per_rev must be 0 (off) or in (0, N/2] = (0, {0.5 * N:g}] so that the "
                f"washout passes N/rev; got {a!r}"
            )
        self.washout_per_rev = a
        # why the washout: without it, on the CH-47 model at mu = 0.2 with the default weights,
        # the singular values of S(0) were measured at about 0.94-1.01 with the servoflaps but
        # 0.37-0.68 with the swashplate (the loop fights the trim).
        # design plant: the plant itself, or the washed-out plant H(s) P(s), H = s/(s + a) I,
        # with the washout states v' = -a v + y appended (y_hp = y - a v)
        if a > 0:
            Ap = np.block([[A, np.zeros((n, p))], [C, -a * np.eye(p)]])
            Bp = np.vstack([B, D])
            Cp = np.hstack([C, -a * np.eye(p)])
        else:
            Ap, Bp, Cp = A, B, C
        Dp = D
        nd = Ap.shape[0]

        osc = _oscillator(N, zeta)
        Aw = np.kron(np.eye(p), osc)
        Bw = np.kron(np.eye(p), np.array([[1.0], [0.0]]))  # (2p, p): y_i drives w_i,c
        self.Aw, self.Bw = Aw, Bw
        self._check_stabilizable(complex(-zeta * N, N))

        # LQR on [x; w] (frequency-shaped cost)
        Aa = np.block([[Ap, np.zeros((nd, 2 * p))], [Bw @ Cp, Aw]])
        Ba = np.vstack([Bp, Bw @ Dp])
        Q = sla.block_diag(
            design.q_state * np.diag(np.r_[np.ones(n), np.zeros(nd - n)]),
            np.diag(np.repeat(q_vib, 2)),
        )
        R = np.diag(r_u)
        try:
            K, lqr_poles = _lqr(Aa, Ba, Q, R)
        except _RICCATI_ERRORS as exc:
            raise DesignError(f"LQR design failed (q_vib, r_u, q_state): {exc}") from exc
        K = np.asarray(K, dtype=float)
        Kx, Kw = K[:, :nd], K[:, nd:]

        # Kalman estimator on [x; d]: y = C x + D u + d_c
        Ae = sla.block_diag(Ap, Aw)
        Ce = np.hstack([Cp, Bw.T])
        Be = np.vstack([Bp, np.zeros((2 * p, m))])
        G = np.zeros((nd + 2 * p, m + 2 * p))
        G[:nd, :m] = Bp * np.sqrt(qi)[None, :]
        G[nd:, m:] = np.eye(2 * p) * np.sqrt(np.repeat(qd, 2))[None, :]
        QN = G @ G.T
        QN = 0.5 * (QN + QN.T)  # the Riccati solver wants it symmetric to round-off
        RN = np.diag(rn)
        try:
            L, kf_poles = _lqe(Ae, Ce, QN, RN)
        except _RICCATI_ERRORS as exc:
            raise DesignError(
                f"Kalman design failed (process_noise, measurement_noise, input_noise): {exc}"
            ) from exc
        L = np.asarray(L, dtype=float)

        Kxe = np.hstack([Kx, np.zeros((m, 2 * p))])
        BeL = Be - L @ Dp
        ne = nd + 2 * p
        Ak = np.block([[Ae - L @ Ce - BeL @ Kxe, -BeL @ Kw], [np.zeros((2 * p, ne)), Aw]])
        Bk = np.vstack([L, Bw])
        Ck = -np.hstack([Kxe, Kw])
        if a > 0:
            # series washout in front of the design controller: v2' = -a v2 + y, y_hp = y - a v2
            nk0 = Ak.shape[0]
            Ak = np.block([[Ak, -a * Bk], [np.zeros((p, nk0)), -a * np.eye(p)]])
            Bk = np.vstack([Bk, np.eye(p)])
            Ck = np.hstack([Ck, np.zeros((m, p))])
        self.Ak, self.Bk, self.Ck = Ak, Bk, Ck
        self.Dk = np.zeros((m, p))
        self.K, self.L = K, L
        self.lqr_poles = np.asarray(lqr_poles)
        self.kalman_poles = np.asarray(kf_poles)
        self.closed_loop_poles = np.linalg.eigvals(self._closed_loop()[0])
        mre = float(np.max(self.closed_loop_poles.real))
        if not mre < 0.0:
            raise DesignError(
                f"the continuous closed loop is unstable (max real part {mre:.4g} per rad); "
                "check q_vib, r_u and the noise intensities"
            )

    def _check_stabilizable(self, lam: complex) -> None:
        """[x; w] is stabilizable iff P(lam) = C (lam I - A)^-1 B + D has full row rank at the
        internal-model poles lam (A is stable, the filter modes are the only unstable ones;
        the washout only scales P(lam) by lam / (lam + a) != 0)."""
        n, m, p = self.n_plant, self.n_inputs, self.n_outputs
        if m < p:
            raise DesignError(
                f"unstabilizable design: {m} plant inputs cannot reject N/rev in {p} outputs "
                f"(the internal model needs inputs >= outputs)"
            )
        P = self.Cg @ np.linalg.solve(lam * np.eye(n) - self.A, self.B) + self.Dg
        sv = np.linalg.svd(P, compute_uv=False)
        if sv[0] == 0.0 or sv[-1] <= _RANK_RTOL * sv[0]:
            raise DesignError(
                f"unstabilizable design: the plant has (nearly) a transmission zero at the "
                f"internal-model frequency {abs(lam.imag):g}/rev (harmonic); singular values of "
                f"P(jN) {np.array2string(sv, precision=3)}"
            )

    # -- closed loops --------------------------------------------------------------------------
    def _closed_loop(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Continuous closed loop [x; xi] with the output disturbance as input and the output
        y [g] as output: (Acl, Bcl, Ccl, Dcl), so that Ccl (sI - Acl)^-1 Bcl + Dcl = S(s)."""
        return _interconnect(self.A, self.B, self.Cg, self.Dg, self.Ak, self.Bk, self.Ck, self.Dk)

    @property
    def n_states(self) -> int:
        """Controller order (plant estimate, disturbance estimate, internal model)."""
        return self.Ak.shape[0]

    def state_space(self, *, sign: int = -1):
        """The continuous controller as a ``control.StateSpace`` (y [g] -> u [deg], psi-time).

        Same as :meth:`compensator` with ``dt_psi=None``: by default in python-control's
        negative-feedback convention, ``u = -K y`` (close with ``control.feedback(G, K)``);
        ``sign=+1`` gives ``u = +K y`` (close with ``control.feedback(G, K, sign=+1)``).

        Parameters
        ----------
        sign : {-1, +1}, optional
            Feedback convention of the returned system (:meth:`compensator`).

        Returns
        -------
        control.StateSpace
            Named ``"lqg"``; inputs the hub loads [g], outputs the commands [deg].
        """
        return self.compensator(None, sign=sign)

    def compensator(self, dt_psi: float | None = None, *, time: str = "psi", sign: int = -1):
        """The compensator as a python-control system with named signals.

        Inputs the hub loads (``CT, CM, CL``) in g units, outputs the commands (the plant's
        input names) in degrees: it closes with ``plant.state_space(units="g")`` (continuous)
        or ``discretize(plant, K).state_space()`` (sampled) without scaling.

        Sign convention: python-control's negative feedback by default, ``u = -K y``, so
        ``control.feedback(G, K)`` is the loop the toolbox simulates; ``sign=+1`` returns the
        same controller as ``u = +K y`` (close it with ``control.feedback(G, K, sign=+1)``).
        Either form runs in the simulation as ``StateSpaceController(K, sign=sign)``.

        Parameters
        ----------
        dt_psi : float, optional
            Sample interval [rad of azimuth]: the discrete controller the simulation runs
            (:meth:`discrete`, ``dt`` = one sample); ``None``: the continuous design.
        time : str, optional
            ``"psi"`` (psi-time, per rev) or ``"s"`` (seconds, using the plant's rotor speed).
        sign : {-1, +1}, optional
            Feedback convention of the returned system: ``-1`` (default) ``u = -K y``, as
            ``control.feedback``; ``+1`` ``u = +K y``.

        Returns
        -------
        control.StateSpace
            ``K`` with ``u = sign * K y``; named ``"lqg"`` (continuous) or ``"lqg_sampled"``.

        Raises
        ------
        InputError
            If ``time`` or ``sign`` is unknown or ``dt_psi`` invalid.
        DesignError
            If the sampled closed loop is unstable and ``on_unstable == "raise"``.
        """
        import control

        if time not in ("psi", "s"):
            raise InputError(f"time = {time!r}; allowed: 'psi', 's'")
        sign = check_sign(sign)
        rate = float(self.plant.omega) if time == "s" else 1.0
        outs = list(getattr(self.plant, "output_names", [f"y{i}" for i in range(self.n_outputs)]))
        ins = list(getattr(self.plant, "input_names", [f"u{i}" for i in range(self.n_inputs)]))
        if dt_psi is None:
            A, B, C, D, dt, name = self.Ak * rate, self.Bk * rate, self.Ck, self.Dk, 0.0, "lqg"
        else:
            (A, B, C, D), dt, name = self.discrete(dt_psi), dt_psi / rate, "lqg_sampled"
        return control.ss(A, B, sign * C, sign * D, dt=dt, inputs=outs, outputs=ins, name=name)

    # -- sampled-controller interface ------------------------------------------------------------
    def reset(self) -> None:
        """Clear the event log (the controller state starts at zero in every simulation)."""
        self.events = []

    def discrete(self, dt_psi: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Exact ZOH discretization (Ad, Bd, Ck, Dk) for held output samples every ``dt_psi``
        rad: xi+ = Ad xi + Bd y_k, u_k = Ck xi_k + Dk y_k (y in g units, u in degrees).

        The discrete closed loop with the ZOH plant (Phi = expm(A dt)) is checked; if its
        spectral radius is >= 1 this raises :class:`DesignError` (``on_unstable="raise"``) or
        appends a ``"discrete_unstable"`` event (``"event"``).  The result of the check is kept
        in :attr:`discrete_checks` [dt].

        Parameters
        ----------
        dt_psi : float
            Sample interval (rad of azimuth, psi = Omega t), > 0; ``2 pi / steps_per_rev``.

        Returns
        -------
        Ad, Bd, Ck, Dk : numpy.ndarray
            Discrete controller from the sampled hub loads (g units) to the commands (degrees).

        Raises
        ------
        InputError
            If ``dt_psi`` is not a finite positive number.
        DesignError
            If the discrete closed loop is unstable and ``on_unstable == "raise"``.
        """
        h = _check_dt(dt_psi)
        if h not in self._discrete_cache:
            Ad, Bd = zoh(self.Ak, self.Bk, h)
            Phi, Gam = zoh(self.A, self.B, h)
            Acl = _interconnect(Phi, Gam, self.Cg, self.Dg, Ad, Bd, self.Ck, self.Dk)[0]
            rho = float(np.max(np.abs(np.linalg.eigvals(Acl))))
            self._discrete_cache[h] = (Ad, Bd, self.Ck.copy(), self.Dk.copy())
            self.discrete_checks[h] = {
                "dt_psi": h,
                "steps_per_rev": 2 * math.pi / h,
                "spectral_radius": rho,
                "stable": rho < 1.0,
            }
        chk = self.discrete_checks[h]
        if not chk["stable"]:
            msg = (
                f"discrete closed loop unstable at dt_psi = {h:.6g} rad "
                f"({chk['steps_per_rev']:.4g} steps/rev): spectral radius "
                f"{chk['spectral_radius']:.6g} >= 1 (sampling/hold delay too large for the design; "
                "raise r_u or the sampling rate)"
            )
            if self.on_unstable == "raise":
                raise DesignError(msg)
            self.events.append({"rev": 0, "kind": "discrete_unstable", "detail": msg})
        return tuple(np.array(M) for M in self._discrete_cache[h])  # type: ignore[return-value]

    # -- frequency responses ---------------------------------------------------------------------
    def plant_response(self, omega_per_rev: ArrayLike) -> NDArray[np.complex128]:
        """(F, p, m) plant response in g units per degree at omega/Omega.

        Parameters
        ----------
        omega_per_rev : array_like, shape (F,)
            Normalized frequencies omega/Omega (per rev).

        Returns
        -------
        numpy.ndarray, complex, shape (F, p, m)
        """
        return _response(self.A, self.B, self.Cg, self.Dg, 1j * np.atleast_1d(omega_per_rev))

    def controller_response(self, omega_per_rev: ArrayLike) -> NDArray[np.complex128]:
        """(F, m, p) controller response [deg/g] (infinite at the internal-model poles).

        Parameters
        ----------
        omega_per_rev : array_like, shape (F,)
            Normalized frequencies omega/Omega (per rev).

        Returns
        -------
        numpy.ndarray, complex, shape (F, m, p)
        """
        s = 1j * np.atleast_1d(np.asarray(omega_per_rev, dtype=float))
        return _response(self.Ak, self.Bk, self.Ck, self.Dk, s)

    def sensitivity(self, omega_per_rev: ArrayLike) -> NDArray[np.complex128]:
        """(F, p, p) output sensitivity S = (I - P K)^-1 (output disturbance -> output), from
        the closed-loop realization (exact also at the internal-model frequency).

        Parameters
        ----------
        omega_per_rev : array_like, shape (F,)
            Normalized frequencies omega/Omega (per rev).

        Returns
        -------
        numpy.ndarray, complex, shape (F, p, p)
            Dimensionless (outputs in g on both sides).
        """
        s = 1j * np.atleast_1d(np.asarray(omega_per_rev, dtype=float))
        return _response(*self._closed_loop(), s)

    # -- report ----------------------------------------------------------------------------------
    def report(self, dt_psi: float | None = None, *, n_freq: int = 1500) -> dict[str, Any]:
        """Stability, margins and sensitivity of the design.

        Parameters
        ----------
        dt_psi : optional sampling step; also report the discrete closed loop's spectral radius
            and the sampled-data input margins for it.
        n_freq : number of log-spaced frequencies (1e-2 .. 1e2 per rev, plus a dense band
            around N/rev) of the margin and peak-sensitivity search, >= 200.

        Returns
        -------
        dict with
        ``harmonic``; ``continuous`` {``max_real_eig`` (per rad), ``stable``,
        ``slowest_time_constant_revs``, ``lqr_max_real_eig``, ``kalman_max_real_eig``};
        ``input_margins``: one dict per plant input (loop broken there, the others closed):
        ``gain_margin_db`` (control.stability_margins' choice, the one closest to 0 dB),
        ``gain_margin_upper_db`` / ``gain_margin_lower_db`` (smallest increase / decrease that
        reaches -1; +inf / -inf if none), ``phase_margin_deg`` (smallest phase change either
        way, >= 0), ``stability_margin`` (min |1 + l|), ``phase_crossover_per_rev``,
        ``gain_crossover_per_rev``, ``all_gain_margins_db``, ``all_phase_margins_deg`` (signed,
        as returned by control.stability_margins);
        ``disk_margin`` (symmetric MIMO disk margin at the plant input, all channels at once):
        ``alpha``, ``gain_margin_db`` (+-), ``phase_margin_deg``;
        ``sensitivity_at_harmonic``: singular values of S(jN); ``sensitivity_at_zero``:
        singular values of S(0) (1 = the trim is untouched); ``sensitivity_peak`` and
        ``sensitivity_peak_per_rev``: max singular value of S over frequency;
        ``discrete`` (with ``dt_psi``): ``spectral_radius``, ``stable``, ``input_margins``,
        ``disk_margin``, ``sensitivity_at_harmonic`` (at z = exp(j N dt)).
        """
        n_freq = check_int("n_freq", n_freq, 200)
        N = self.harmonic
        w = _frequency_grid(N, int(n_freq), upper=100.0)
        P = self.plant_response(w)
        Kc = self.controller_response(w)
        cl = self.closed_loop_poles
        mre = float(np.max(cl.real))
        S_N = np.linalg.svd(self.sensitivity([float(N)])[0], compute_uv=False)
        peak, w_peak = self._sensitivity_peak(w, P, Kc)
        out: dict[str, Any] = {
            "harmonic": N,
            "continuous": {
                "max_real_eig": mre,
                "stable": mre < 0.0,
                "slowest_time_constant_revs": float(-1.0 / mre / (2 * math.pi)),
                "lqr_max_real_eig": float(np.max(self.lqr_poles.real)),
                "kalman_max_real_eig": float(np.max(self.kalman_poles.real)),
            },
            "input_margins": _input_margins(P, Kc, w, N, self._input_names()),
            "disk_margin": _disk_margin(P, Kc),
            "sensitivity_at_harmonic": S_N,
            "sensitivity_at_zero": np.linalg.svd(self.sensitivity([0.0])[0], compute_uv=False),
            "sensitivity_peak": peak,
            "sensitivity_peak_per_rev": w_peak,
        }
        if dt_psi is not None:
            out["discrete"] = self._discrete_report(dt_psi, int(n_freq))
        return out

    def _input_names(self) -> list[str]:
        return list(getattr(self.plant, "input_names", [f"u{i}" for i in range(self.n_inputs)]))

    def _sensitivity_peak(self, w: FloatArray, P, Kc) -> tuple[float, float]:
        """Peak of sigma_max(S) on the grid (S = (I - P K)^-1 pointwise), refined locally."""
        p = self.n_outputs

        def smax_at(x: float) -> float:
            Px, Kx = self.plant_response([x])[0], self.controller_response([x])[0]
            return float(np.linalg.svd(np.linalg.inv(np.eye(p) - Px @ Kx), compute_uv=False)[0])

        S = np.linalg.inv(np.eye(p)[None] - np.einsum("fij,fjk->fik", P, Kc))
        sv = np.linalg.svd(S, compute_uv=False)[:, 0]
        i = int(np.argmax(sv))
        lo, hi = w[max(i - 1, 0)], w[min(i + 1, w.size - 1)]
        best_w, best = float(w[i]), float(sv[i])
        if hi > lo:
            res = so.minimize_scalar(
                lambda x: -smax_at(x), bounds=(lo, hi), method="bounded", options={"xatol": 1e-6}
            )
            if -res.fun > best:
                best_w, best = float(res.x), float(-res.fun)
        return best, best_w

    def _discrete_report(self, dt_psi: float, n_freq: int) -> dict[str, Any]:
        h = _check_dt(dt_psi)
        on = self.on_unstable
        try:
            self.on_unstable = "event"
            n_ev = len(self.events)
            Ad, Bd, Ck, Dk = self.discrete(h)
            del self.events[n_ev:]  # the report does not log simulation events
        finally:
            self.on_unstable = on
        chk = dict(self.discrete_checks[h])
        N = self.harmonic
        nyq = math.pi / h
        w = _frequency_grid(N, n_freq, upper=0.999 * nyq)
        z = np.exp(1j * w * h)
        Phi, Gam = zoh(self.A, self.B, h)
        P = _response(Phi, Gam, self.Cg, self.Dg, z)
        Kd = _response(Ad, Bd, Ck, Dk, z)
        Acl, Bcl, Ccl, Dcl = _interconnect(Phi, Gam, self.Cg, self.Dg, Ad, Bd, Ck, Dk)
        S_N = _response(Acl, Bcl, Ccl, Dcl, np.exp(1j * np.array([N * h])))[0]
        chk.update(
            {
                "input_margins": _input_margins(P, Kd, w, N, self._input_names())
                if chk["stable"]
                else None,
                "disk_margin": _disk_margin(P, Kd) if chk["stable"] else None,
                "sensitivity_at_harmonic": np.linalg.svd(S_N, compute_uv=False),
            }
        )
        return chk


# ----------------------------------------------------------------------------------------------
# helpers (module level)
# ----------------------------------------------------------------------------------------------
def _lqr(A, B, Q, R):
    """Continuous LQR gain K (u = -K x) and the closed-loop poles, from the stabilizing solution
    of A'X + XA - XBR^-1B'X + Q = 0 (``scipy.linalg.solve_continuous_are``, what
    ``control.lqr`` calls without slycot; solved here so that designing an LQG does not import
    python-control)."""
    X = sla.solve_continuous_are(A, B, Q, R)
    K = np.linalg.solve(R, B.T @ X)
    return K, np.linalg.eigvals(A - B @ K)


def _lqe(A, C, QN, RN):
    """Kalman gain L of x' = A x + w, y = C x + v (E ww' = QN, E vv' = RN) and the estimator's
    poles: the dual of :func:`_lqr` (``control.lqe`` with G = I)."""
    P = sla.solve_continuous_are(A.T, C.T, QN, RN)
    L = np.linalg.solve(RN, C @ P).T
    return L, np.linalg.eigvals(A - L @ C)


def _interconnect(A, B, C, D, Ak, Bk, Ck, Dk):
    """Negative-sign-free interconnection u = K y of plant (A, B, C, D) and controller
    (Ak, Bk, Ck, Dk), with an additive output disturbance d as input and y as output:
    y = C x + D u + d.  Valid for continuous (derivatives) and discrete (updates) systems."""
    p, m = D.shape
    M = np.linalg.inv(np.eye(p) - D @ Dk)  # y = M (C x + D Ck xi + d)
    Cy = M @ np.hstack([C, D @ Ck])
    Dy = M
    Cu = np.hstack([np.zeros((m, A.shape[0])), Ck]) + Dk @ Cy  # u = Ck xi + Dk y
    Du = Dk @ Dy
    Acl = np.vstack([B @ Cu, Bk @ Cy])
    Acl[: A.shape[0], : A.shape[0]] += A
    Acl[A.shape[0] :, A.shape[0] :] += Ak
    Bcl = np.vstack([B @ Du, Bk @ Dy])
    return Acl, Bcl, Cy, Dy


def _response(A, B, C, D, s) -> NDArray[np.complex128]:
    """(F, p, m) C (s I - A)^-1 B + D at complex points s (modal sum, or batched direct solves
    when the eigenvectors are ill-conditioned; :func:`hhc.models.freqresp.frequency_response`)."""
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    return _freqresp(A, (B, None, None), C, (D, None, None), s)


def _frequency_grid(N: int, n: int, *, upper: float) -> FloatArray:
    """Log grid 1e-2 .. upper plus a dense band N (1 +- 5 %) that avoids N itself."""
    base = np.logspace(-2, math.log10(upper), n)
    band = N * (1.0 + np.linspace(-0.05, 0.05, n // 4 * 2))  # even count: N not included
    w = np.unique(np.concatenate([base, band[band < upper]]))
    return w[np.abs(w - N) > 1e-6 * N]


def _margins_split(li, w, N):
    """control.stability_margins (returnall) on the two sides of the internal-model pole at N
    (its spline interpolation of the frequency data must not straddle the pole)."""
    import control

    parts = []
    for sel in (w < N, w > N):
        if np.count_nonzero(sel) < 4:
            continue
        lw = li[sel]
        parts.append(
            control.stability_margins(
                (np.abs(lw), np.degrees(np.angle(lw)), w[sel]), returnall=True
            )
        )
    return tuple(
        np.concatenate([np.atleast_1d(np.asarray(pt[k], dtype=float)) for pt in parts])
        for k in range(6)
    )


def _input_margins(P, Kc, w, N, names) -> list[dict[str, Any]]:
    """Loop-at-a-time margins at the plant input: loop L = -K P broken at input i with the
    other inputs closed, l_i = [(I + L E_i)^-1 L]_ii, E_i = I without entry i."""
    m = Kc.shape[1]
    Lin = -np.einsum("fij,fjk->fik", Kc, P)
    eye = np.eye(m)
    out = []
    for i in range(m):
        Ei = np.eye(m)
        Ei[i, i] = 0.0
        li = np.linalg.solve(eye[None] + Lin @ Ei[None], Lin)[:, i, i]
        gm, pm, sm, wpc, wgc, _ = _margins_split(li, w, N)
        keep = np.isfinite(gm) & (gm > 0)
        gm, wpc = gm[keep], wpc[keep]
        gm_db = 20.0 * np.log10(gm)
        if gm.size:
            j = int(np.argmin(np.abs(gm_db)))
            gm_sel, w_sel = float(gm_db[j]), float(wpc[j])
        else:
            gm_sel, w_sel = math.inf, math.nan
        up, down = gm_db[gm_db > 0], gm_db[gm_db < 0]
        if pm.size:
            k = int(np.argmin(np.abs(pm)))
            pm_sel, wc_sel = float(abs(pm[k])), float(wgc[k])
        else:
            pm_sel, wc_sel = math.inf, math.nan
        out.append(
            {
                "input": names[i],
                "gain_margin_db": gm_sel,
                "gain_margin_upper_db": float(up.min()) if up.size else math.inf,
                "gain_margin_lower_db": float(down.max()) if down.size else -math.inf,
                "phase_margin_deg": pm_sel,
                "stability_margin": float(sm.min()) if sm.size else math.inf,
                "phase_crossover_per_rev": w_sel,
                "gain_crossover_per_rev": wc_sel,
                "all_gain_margins_db": gm_db,
                "all_phase_margins_deg": pm,
            }
        )
    return out


def _disk_margin(P, Kc) -> dict[str, float]:
    """Symmetric disk margin at the plant input: alpha = 1 / max_w sigma_max(S_i - I/2) with
    S_i = (I + L)^-1, L = -K P; guaranteed for simultaneous gains in
    [(1 - alpha/2)/(1 + alpha/2), (1 + alpha/2)/(1 - alpha/2)] and phases +-2 atan(alpha/2)."""
    m = Kc.shape[1]
    Lin = -np.einsum("fij,fjk->fik", Kc, P)
    Si = np.linalg.inv(np.eye(m)[None] + Lin)
    peak = float(np.max(np.linalg.svd(Si - 0.5 * np.eye(m)[None], compute_uv=False)[:, 0]))
    alpha = 1.0 / peak
    if alpha >= 2.0:
        gm = math.inf
    else:
        gm = 20.0 * math.log10((1 + alpha / 2) / (1 - alpha / 2))
    return {
        "alpha": alpha,
        "gain_margin_db": gm,
        "phase_margin_deg": math.degrees(2.0 * math.atan(alpha / 2)),
    }
