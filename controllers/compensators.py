"""The controllers as python-control systems, and python-control systems as controllers.

:class:`StateSpaceController` runs any linear compensator designed in python-control (hub loads
in g in, commands in degrees out; continuous or discrete, psi-time or seconds) as a
:class:`~hhc.controllers.base.SampledController` of the toolbox's simulation and scenarios.

The other way round, :func:`hhc_update_system` and :func:`hhc_compensator` give the T-matrix HHC
(:class:`~hhc.controllers.TMatrixController`) as python-control systems with named signals (the
LQG is :meth:`hhc.controllers.lqg.LQGController.compensator`).

Sign convention
---------------
Every system returned here, and every system :class:`StateSpaceController` takes, follows
python-control's negative-feedback convention by default: ``u = -K y``, so
``control.feedback(G, K)`` is the loop the toolbox simulates.  ``sign=+1`` selects ``u = +K y``
(close with ``control.feedback(G, K, sign=+1)``, or connect the signals by name with
``control.interconnect``, which adds no sign).

HHC at the update rate (exact)
------------------------------
Between two updates the HHC holds its N/rev command harmonics ``u_k`` for ``D =
max(update_every, settle_revs + 1)`` revolutions; at the end it measures the harmonics ``z_k``
and updates ``u_{k+1} = (I - alpha Ku) u_k - alpha K z_k`` (``K, Ku`` the gains of
:func:`~hhc.controllers.tmatrix.optimal_gain` on its model).  :func:`hhc_update_system` is that
discrete LTI system (``dt`` = D revolutions, inputs ``CT_Nc, CT_Ns, ...`` [g], outputs
``theta_0_Nc, ...`` [deg]); closed with the plant's revolution map
(:meth:`hhc.core.discrete.DiscretePlant.harmonic_state_space`, D = 1) it reproduces the
simulation's harmonics and its poles are those of :func:`hhc.analysis.loop.loop_update_map`.

HHC at the sample rate (Hall and Wereley 1993)
----------------------------------------------
Demodulating the hub loads at N/rev, filtering the demodulated (baseband) signal and
modulating the result back is a linear time-*invariant* map of the hub loads to the commands
when the baseband filter is time-invariant and commutes with a rotation of the harmonic phase
(its 2x2 blocks have the form ``[[a, b], [-b, a]]``, a complex gain): with complex
demodulation ``w = y e^{-jN psi}``, ``u = Re{(h * w) e^{jN psi}} = Re{h e^{jN .}} * y``.  The
HHC's gains have that form whenever its model T has (every sampled-data or frequency-response
T does) and its weights treat the cos and sin part of each harmonic alike.

The HHC itself analyses fixed revolutions and updates once per interval, which makes it
periodic (period D revolutions) rather than time-invariant; its LTI equivalent in the sense of
Hall and Wereley (J. Guidance 16(4), 1993) analyses the last revolution at every sample (a
sliding one-revolution harmonic analyzer, exact at the revolution ends) and spreads each
update over the ``D K`` samples of an interval (``beta = alpha / (D K)`` per sample).
:func:`hhc_compensator` returns it as a discrete system (``dt`` = one sample; inputs ``CT, CM,
CL`` [g], outputs the plant's commands [deg]); realization, with ``Q(theta)`` the block form of
``e^{j theta}`` per harmonic pair, ``W0`` the analyzer's weights at psi = 0 and ``h = 2 pi /
K``::

    w_k     = sum_{i=0}^{K-1} Q(N h i) W0 y_{k-i}           (delay line of K - 1 samples)
    q_{k+1} = Q(N h) [(I - beta Ku) q_k - beta K w_k]       (command harmonics, rotating frame)
    v_k     = E q_k                                         (cos parts: the modulated command)

It has the HHC's fixed point exactly (the same converged command and residual vibration under
a steady N/rev disturbance, for any alpha) and, as alpha -> 0, the same convergence: its
per-interval contraction differs from the HHC's exact loop radius by O(alpha^2) (the
sliding analyzer's half-revolution delay and the spread update are second-order effects).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hhc._validation import FloatArray
from hhc.conventions import harmonic_vector_names
from hhc.core.discrete import zoh
from hhc.core.harmonics import analyzer_matrix
from hhc.errors import InputError

from .base import SampledController, check_sign
from .tmatrix import TMatrixController, optimal_gain

__all__ = [
    "StateSpaceController",
    "hhc_compensator",
    "hhc_update_system",
    "rotation_blocks",
]

#: relative size of a gain's non-rotational part below which it counts as a complex gain
_STRUCTURE_RTOL = 1e-9


def rotation_blocks(theta: float, n: int) -> FloatArray:
    """Block form of multiplying ``n`` complex harmonics by ``e^{j theta}``, shape (2n, 2n).

    Each block is ``[[cos theta, sin theta], [-sin theta, cos theta]]``
    (:func:`hhc.conventions.tmatrix_from_response` of ``e^{j theta}``).

    Parameters
    ----------
    theta : float
        Phase [rad].
    n : int
        Number of (cos, sin) pairs.

    Returns
    -------
    numpy.ndarray
    """
    c, s = math.cos(theta), math.sin(theta)
    return np.kron(np.eye(n), np.array([[c, s], [-s, c]]))


def _rotational_part(M: FloatArray) -> FloatArray:
    """The part of a (2a, 2b) real matrix that is a complex gain per block (the rest maps a
    harmonic to its conjugate, which demodulation-modulation turns into a 2N/rev term)."""
    a = 0.5 * (M[0::2, 0::2] + M[1::2, 1::2])
    b = 0.5 * (M[0::2, 1::2] - M[1::2, 0::2])
    out = np.empty_like(M)
    out[0::2, 0::2], out[1::2, 1::2] = a, a
    out[0::2, 1::2], out[1::2, 0::2] = b, -b
    return out


def _gains(controller: TMatrixController) -> tuple[FloatArray, FloatArray, int]:
    if not isinstance(controller, TMatrixController):
        raise InputError(
            f"controller must be a TMatrixController (hhc.controllers.tmatrix); got "
            f"{type(controller).__name__}"
        )
    K, Ku = optimal_gain(controller.T_hat, controller.weights)
    D = max(controller.update_every, controller.settle_revs + 1)
    return K, Ku, D


def _check_plant(controller: TMatrixController, plant) -> None:
    for attr in ("steps_per_rev", "dt", "plant"):
        if not hasattr(plant, attr):
            raise InputError(
                "plant must be a DiscretePlant (hhc.core.discrete.discretize) giving the sample "
                f"time and the signal names; got {type(plant).__name__}"
            )
    pl = plant.plant
    if (controller.n_outputs, controller.n_inputs) != (2 * len(pl.output_names), 2 * pl.n_inputs):
        raise InputError(
            f"the controller's T is ({controller.n_outputs}, {controller.n_inputs}); this plant "
            f"needs (2p, 2m) = ({2 * len(pl.output_names)}, {2 * pl.n_inputs})"
        )


def _dt_factor(plant, time: str) -> float:
    if time not in ("psi", "s"):
        raise InputError(f"time = {time!r}; allowed: 'psi', 's'")
    return float(plant.plant.omega) if time == "s" else 1.0


def hhc_update_system(controller: TMatrixController, plant, *, time: str = "psi", sign: int = -1):
    """The HHC update as a discrete system at the update rate (module docstring), exact.

    Parameters
    ----------
    controller : TMatrixController
        The HHC (its current model, weights, relaxation and timing; an identifier's estimate is
        frozen, probing and the allocator's limits are left out: the linear region).
    plant : hhc.core.discrete.DiscretePlant
        The simulated plant (signal names, harmonic, rotor speed).
    time : str, optional
        ``dt`` in ``"psi"`` (2 pi D) or ``"s"`` (seconds).
    sign : {-1, +1}, optional
        Feedback convention (module docstring): ``-1`` (default) the system's output is
        ``-u_k``, closed with ``control.feedback(G, H)``; ``+1`` it is ``u_k``.

    Returns
    -------
    control.StateSpace
        ``u_{k+1} = (I - alpha Ku) u_k - alpha K z_k``, output ``sign * u_k``: inputs the
        hub-load harmonics ``CT_Nc, ...`` [g], outputs the command harmonics ``theta_0_Nc, ...``
        [deg], states ``u_<command harmonic>``; named ``"hhc_update"``.
    """
    import control

    sign = check_sign(sign)
    K, Ku, D = _gains(controller)
    _check_plant(controller, plant)
    pl = plant.plant
    N = pl.harmonic
    a = controller.alpha
    names_u = harmonic_vector_names(list(pl.input_names), N)
    return control.ss(
        np.eye(K.shape[0]) - a * Ku,
        -a * K,
        sign * np.eye(K.shape[0]),
        np.zeros_like(K),
        dt=2.0 * math.pi * D / _dt_factor(plant, time),
        inputs=harmonic_vector_names(list(pl.output_names), N),
        outputs=names_u,
        states=[f"u_{n}" for n in names_u],
        name="hhc_update",
    )


def hhc_compensator(controller: TMatrixController, plant, *, time: str = "psi", sign: int = -1):
    """The HHC's LTI equivalent at the sample rate (Hall and Wereley; module docstring).

    Parameters
    ----------
    controller : TMatrixController
        The HHC (current model, weights, relaxation and update interval).
    plant : hhc.core.discrete.DiscretePlant
        The simulated plant: its sample time, harmonic and signal names.
    time : str, optional
        ``dt`` in ``"psi"`` (2 pi / K) or ``"s"`` (seconds).
    sign : {-1, +1}, optional
        Feedback convention (module docstring): ``-1`` (default) ``u = -K y``, closed with
        ``control.feedback(G, K)``; ``+1`` ``u = +K y``.

    Returns
    -------
    control.StateSpace
        Discrete, ``dt`` = one sample; inputs the hub loads ``CT, CM, CL`` [g], outputs the
        commands [deg] (``u = sign * K y``); states the K - 1 delayed samples of each hub load
        and the rotating command harmonics; named ``"hhc_lti"``.

    Raises
    ------
    InputError
        If the HHC's gains are not complex gains per harmonic pair (weights that treat the cos
        and sin parts differently, or an identified model without that structure): then no LTI
        equivalent exists.
    """
    import control

    sign = check_sign(sign)
    K, Ku, D = _gains(controller)
    _check_plant(controller, plant)
    for name, M in (("K", K), ("Ku", Ku)):
        R = _rotational_part(M)
        scale = max(float(np.linalg.norm(M)), np.finfo(float).tiny)
        if np.linalg.norm(M - R) > _STRUCTURE_RTOL * scale:
            raise InputError(
                f"the HHC gain {name} is not a complex gain per harmonic pair (its cos and sin "
                "parts are weighted or modelled differently), so the HHC has no LTI equivalent; "
                "use weights equal on both parts of each harmonic and a model T from a "
                "frequency response"
            )
    pl = plant.plant
    Kn, N = plant.steps_per_rev, pl.harmonic
    h = 2.0 * math.pi / Kn
    p, m = len(pl.output_names), pl.n_inputs
    beta = controller.alpha / (D * Kn)
    W0 = analyzer_matrix(p, N, Kn).reshape(2 * p, Kn, p)[:, 0, :]
    F = [rotation_blocks(N * h * i, p) @ W0 for i in range(Kn)]  # (2p, p) each
    nd = p * (Kn - 1)
    Qm = rotation_blocks(N * h, m)
    QK = -beta * Qm @ K
    n = nd + 2 * m
    A = np.zeros((n, n))
    B = np.zeros((n, p))
    C = np.zeros((m, n))
    # delay line: d1+ = y, d_i+ = d_{i-1}
    B[:p] = np.eye(p)
    for i in range(1, Kn - 1):
        A[i * p : (i + 1) * p, (i - 1) * p : i * p] = np.eye(p)
    # q+ = Q (I - beta Ku) q - beta Q K (F_0 y + sum_i F_i d_i)
    A[nd:, nd:] = Qm @ (np.eye(2 * m) - beta * Ku)
    for i in range(1, Kn):
        A[nd:, (i - 1) * p : i * p] = QK @ F[i]
    B[nd:] = QK @ F[0]
    C[np.arange(m), nd + 2 * np.arange(m)] = 1.0
    states = [f"y{i}_{o}" for i in range(1, Kn) for o in pl.output_names]
    states += [f"q_{c}" for c in harmonic_vector_names(list(pl.input_names), N)]
    return control.ss(
        A,
        B,
        sign * C,
        np.zeros((m, p)),
        dt=h / _dt_factor(plant, time),
        inputs=list(pl.output_names),
        outputs=list(pl.input_names),
        states=states,
        name="hhc_lti",
    )


class StateSpaceController(SampledController):
    """A linear compensator from python-control, run as a sampled controller.

    Parameters
    ----------
    system : control.StateSpace
        Inputs the hub loads ``CT, CM, CL`` in g units, outputs the plant's commands in degrees
        (names are checked by :meth:`check_signals`).  Continuous (discretized with a
        zero-order hold at the simulation's sample time, as the LQG is) or discrete (its
        ``dt`` must be the simulation's sample time).
    sign : {-1, +1}, optional
        Feedback convention of ``system``: ``-1`` (default, python-control's
        ``control.feedback``) the command is ``u = -K y``; ``+1`` it is ``u = +K y``.  The
        systems of :func:`hhc_compensator` and
        :meth:`~hhc.controllers.lqg.LQGController.compensator` run with the same ``sign``
        they were made with.
    time : str, optional
        Time variable of ``system``: ``"psi"`` (psi = Omega t, per rev) or ``"s"`` (seconds).
    omega : float, optional
        Rotor speed [rad/s], needed with ``time="s"``.
    name : str, optional
        Label for events and messages.

    Attributes
    ----------
    kind : str
        ``"sampled"``.
    events : list of dict
        ``{"rev", "kind", "detail"}`` records (none are produced).
    """

    def __init__(
        self,
        system,
        *,
        sign: int = -1,
        time: str = "psi",
        omega: float | None = None,
        name: str = "statespace",
    ) -> None:
        for attr in ("A", "B", "C", "D", "dt", "input_labels", "output_labels"):
            if not hasattr(system, attr):
                raise InputError(
                    f"system must be a control.StateSpace; got {type(system).__name__}"
                )
        if time not in ("psi", "s"):
            raise InputError(f"time = {time!r}; allowed: 'psi', 's'")
        if time == "s" and not (
            isinstance(omega, int | float) and math.isfinite(omega) and omega > 0
        ):
            raise InputError(f"omega = {omega!r}: give the rotor speed [rad/s] > 0 with time='s'")
        self.sign = check_sign(sign)
        self.system = system
        self.time = time
        self.omega = None if omega is None else float(omega)
        self.name = name
        self.events: list[dict[str, Any]] = []
        mats = [np.asarray(M, dtype=float) for M in (system.A, system.B, system.C, system.D)]
        if not all(np.all(np.isfinite(M)) for M in mats):
            raise InputError(f"{name}: the system matrices must be finite")
        # the toolbox's sampled controllers are u = Ck xi + Dk y: the sign goes into C and D
        self._A, self._B = mats[0], mats[1]
        self._C, self._D = self.sign * mats[2], self.sign * mats[3]

    @property
    def input_names(self) -> list[str]:
        """The system's input names (the hub loads it measures)."""
        return list(self.system.input_labels)

    @property
    def output_names(self) -> list[str]:
        """The system's output names (the commands it drives)."""
        return list(self.system.output_labels)

    def check_signals(self, plant) -> None:
        """Check that the system measures the plant's outputs and drives its inputs, by name.

        Parameters
        ----------
        plant : hhc.core.plant.Plant
            The plant (``output_names``, ``input_names``).

        Raises
        ------
        InputError
            Naming the expected and the given signals.
        """
        for what, got, want in (
            ("inputs", self.input_names, list(plant.output_names)),
            ("outputs", self.output_names, list(plant.input_names)),
        ):
            if got != want:
                raise InputError(
                    f"{self.name}: the system's {what} are {got}; this plant needs {want} "
                    "(hub loads in g in, commands in degrees out)"
                )

    def reset(self) -> None:
        """Clear the events (the state starts at zero in every simulation)."""
        self.events = []

    def discrete(self, dt_psi: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """The compensator for samples every ``dt_psi`` rad of azimuth.

        Parameters
        ----------
        dt_psi : float
            Sample interval [rad of azimuth], > 0.

        Returns
        -------
        Ak, Bk, Ck, Dk : numpy.ndarray
            ``xi+ = Ak xi + Bk y``, ``u = Ck xi + Dk y`` (``y`` in g, ``u`` in degrees).

        Raises
        ------
        InputError
            If a discrete system's ``dt`` is not the simulation's sample time.
        """
        if not (isinstance(dt_psi, int | float) and math.isfinite(dt_psi) and dt_psi > 0):
            raise InputError(f"dt_psi = {dt_psi!r} must be a positive finite number")
        rate = self.omega if self.time == "s" and self.omega is not None else 1.0
        dt = self.system.dt
        if dt in (0, None) or dt is False:
            Ad, Bd = zoh(self._A / rate, self._B / rate, float(dt_psi))
            return Ad, Bd, self._C.copy(), self._D.copy()
        want = dt_psi / rate
        if dt is True or not math.isclose(float(dt), want, rel_tol=1e-9):
            unit = "s" if self.time == "s" else "rad of azimuth"
            raise InputError(
                f"{self.name}: the discrete system's dt = {dt!r} is not the simulation's sample "
                f"time {want:.6g} {unit} (2 pi / steps_per_rev"
                + (" / Omega)" if self.time == "s" else ")")
            )
        return self._A.copy(), self._B.copy(), self._C.copy(), self._D.copy()
