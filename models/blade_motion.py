"""One blade's motion for the actuator loads: time histories and steady harmonic responses.

:class:`BladeMotion` holds a blade's modal amplitudes, root pitch, servoflap angles and inflow
with their rates and accelerations at K instants (a simulated time history) or K frequencies
(complex amplitudes).  :class:`BladeResponse` is a steady harmonic motion; it comes from the
model's own frequency response or from the blade in vacuo.

Harmonic responses need hover: in forward flight the blade's section loads have periodic
coefficients that the constant-coefficient MBC model drops, so the LTI model defines no
per-blade harmonic response.  In hover a collective input at omega is every blade's harmonic
at omega (:func:`blade_response`); a cyclic one reaches each blade at omega +- 1
(:func:`blade_harmonics`).  The load operators of :mod:`hhc.models.actuator_loads` take any
:class:`BladeMotion`, forward flight included (u_T and u_P of thesis Eqs. 2.25-2.27 from the
blade's azimuth): give them a simulated blade's time history.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from hhc._validation import check_array, is_number
from hhc.conventions import DEG
from hhc.errors import RotorInputError

from .properties import Servoflap
from .statespace import RotorModel, RotorStructure

__all__ = [
    "BladeMotion",
    "BladeResponse",
    "blade_harmonics",
    "blade_response",
    "blade_response_in_vacuo",
    "combine_harmonics",
]


# -- blade motion ------------------------------------------------------------------------------
@dataclass(frozen=True)
class BladeMotion:
    """One blade's motion at K instants (a time history) or K frequencies (harmonic amplitudes).

    Nondimensional as the model is: time psi = Omega t (rates per radian of azimuth), w in
    units of R.  Real arrays are a time history; complex ones harmonic amplitudes (then the
    rates are i omega x and the accelerations -omega^2 x, :meth:`BladeResponse.motion`).

    Parameters
    ----------
    structure : RotorStructure
        The rotor (modes, integrals) the motion belongs to.
    flaps : tuple of Servoflap
        The blade's servoflaps, in the order of the ``eta`` columns.
    modal, modal_rate, modal_acc : numpy.ndarray, shape (K, n_modes)
        Elastic modal amplitudes a_L and their first and second psi-derivatives.
    theta_r, theta_r_rate, theta_r_acc : numpy.ndarray, shape (K,)
        Root (rigid) pitch [rad] and its derivatives.
    eta, eta_rate, eta_acc : numpy.ndarray, shape (K, n_flaps)
        Servoflap angles [rad] (trailing edge down) and their derivatives.
    inflow : numpy.ndarray, shape (K,)
        Uniform inflow perturbation lambda_0 (of Omega R).
    inflow_r : numpy.ndarray, shape (K,), optional
        Coefficient of r in the blade's inflow (lambda_c cos psi + lambda_s sin psi of the
        linear inflow, thesis Eq. 2.55, at this blade); default zero.
    mu : float, optional
        Advance ratio: u_T = r + mu sin(psi_blade), u_P = lambda + mu w' cos(psi_blade) +
        w_dot (thesis Eqs. 2.25-2.27) in the section loads.
    azimuth : numpy.ndarray, shape (K,), optional
        The blade's azimuth psi_blade [rad] at each instant (needed for mu > 0).
    aerodynamic : bool, optional
        False for a blade in vacuo (no aerodynamic loads).
    """

    structure: RotorStructure
    flaps: tuple[Servoflap, ...]
    modal: np.ndarray
    modal_rate: np.ndarray
    modal_acc: np.ndarray
    theta_r: np.ndarray
    theta_r_rate: np.ndarray
    theta_r_acc: np.ndarray
    eta: np.ndarray
    eta_rate: np.ndarray
    eta_acc: np.ndarray
    inflow: np.ndarray
    inflow_r: np.ndarray | None = None
    mu: float = 0.0
    azimuth: np.ndarray | None = None
    aerodynamic: bool = True

    def __post_init__(self) -> None:
        k = np.shape(self.theta_r)[0] if np.ndim(self.theta_r) == 1 else -1
        nm, nf = self.structure.n_modes, len(self.flaps)
        shapes = {
            "modal": (k, nm), "modal_rate": (k, nm), "modal_acc": (k, nm),
            "theta_r": (k,), "theta_r_rate": (k,), "theta_r_acc": (k,),
            "eta": (k, nf), "eta_rate": (k, nf), "eta_acc": (k, nf), "inflow": (k,),
        }  # fmt: skip
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise RotorInputError(
                    f"BladeMotion.{name} has shape {np.shape(getattr(self, name))}; "
                    f"expected {shape}"
                )
        if self.inflow_r is not None and np.shape(self.inflow_r) != (k,):
            raise RotorInputError(
                f"BladeMotion.inflow_r has shape {np.shape(self.inflow_r)}; expected ({k},)"
            )
        if not is_number(self.mu) or not 0.0 <= self.mu <= 1.0:
            raise RotorInputError(f"BladeMotion.mu = {self.mu!r} must lie in [0, 1]")
        if self.mu > 0 and (self.azimuth is None or np.shape(self.azimuth) != (k,)):
            raise RotorInputError(
                f"BladeMotion with mu = {self.mu} needs the blade azimuth, shape ({k},)"
            )

    @property
    def n_samples(self) -> int:
        """K, the number of instants or frequencies."""
        return int(np.shape(self.theta_r)[0])

    def section(self, r: np.ndarray) -> Mapping[str, np.ndarray]:
        """Section motion at stations r/R, each (K, P).

        Each entry is computed when first read (a load operator reads a few of them; on the
        unit motions of :func:`hhc.core.loads.load_histories`' linear maps, hundreds of
        samples at a hundred stations, the unread ones were most of the cost).

        Parameters
        ----------
        r : numpy.ndarray, shape (P,)
            Stations r/R in [e, 1].

        Returns
        -------
        Mapping of str to numpy.ndarray
            ``w``, ``w_rate``, ``w_acc`` (units of R, per psi), ``slope`` (w'), ``theta``,
            ``theta_rate``, ``theta_acc`` (total pitch: root pitch + elastic twist, rad),
            ``u_T`` (tangential velocity / Omega R) and ``u_P`` (normal velocity / Omega R).
        """
        return _Section(self, np.asarray(r))


class _Section(Mapping):
    """The section motion of :meth:`BladeMotion.section`, each entry formed on first read."""

    _KEYS = ("w", "w_rate", "w_acc", "slope", "theta", "theta_rate", "theta_acc", "u_T", "u_P")

    def __init__(self, motion: BladeMotion, r: np.ndarray) -> None:
        self._motion, self._r = motion, r
        self._shapes = motion.structure.modes.evaluate(r)  # W, S, T
        self._values: dict[str, np.ndarray] = {}

    def __iter__(self):
        return iter(self._KEYS)

    def __len__(self) -> int:
        return len(self._KEYS)

    def __getitem__(self, key: str) -> np.ndarray:
        got = self._values.get(key)
        if got is None:
            if key not in self._KEYS:
                raise KeyError(key)
            got = self._values[key] = self._compute(key)
        return got

    def _compute(self, key: str) -> np.ndarray:
        m, r = self._motion, self._r
        W, S, T = self._shapes
        if key == "w":
            return m.modal @ W.T
        if key == "w_rate":
            return m.modal_rate @ W.T
        if key == "w_acc":
            return m.modal_acc @ W.T
        if key == "slope":
            return m.modal @ S.T
        if key == "theta":
            return m.modal @ T.T + m.theta_r[:, None]
        if key == "theta_rate":
            return m.modal_rate @ T.T + m.theta_r_rate[:, None]
        if key == "theta_acc":
            return m.modal_acc @ T.T + m.theta_r_acc[:, None]
        if key == "u_T":
            u_T = np.broadcast_to(r[None, :], (m.n_samples, r.size)).astype(float)
            if m.mu > 0:
                u_T = u_T + m.mu * np.sin(np.asarray(m.azimuth, float)[:, None])
            return u_T
        u_P = m.inflow[:, None] + self["w_rate"]
        if m.inflow_r is not None:
            u_P = u_P + m.inflow_r[:, None] * r[None, :]
        if m.mu > 0:
            psi = np.asarray(m.azimuth, float)[:, None]
            u_P = u_P + m.mu * np.cos(psi) * self["slope"]
        return u_P


# -- harmonic blade motion ---------------------------------------------------------------------
@dataclass(frozen=True)
class BladeResponse:
    """Steady harmonic motion of one blade at frequencies omega (per rev), nondimensional.

    x(psi) = Re(X exp(i omega psi)), psi = Omega t; every array's first axis is frequency.

    Parameters
    ----------
    structure : RotorStructure
        The rotor (modes, integrals) the motion belongs to.
    flaps : tuple of Servoflap
        The blade's servoflaps, in the order of ``eta``.
    omega : numpy.ndarray, shape (F,)
        Frequencies omega / Omega (per rev), >= 0.
    modal : numpy.ndarray, complex, shape (F, n_modes)
        Elastic modal amplitudes a_L (the modes of ``structure.modes``, w in units of R).
    theta_r : numpy.ndarray, complex, shape (F,)
        Root (rigid) pitch [rad].
    eta : numpy.ndarray, complex, shape (F, n_flaps)
        Servoflap angles [rad], trailing edge down.
    inflow : numpy.ndarray, complex, shape (F,)
        Uniform inflow perturbation lambda_0 (of Omega R).
    aerodynamic : bool
        False for a blade in vacuo (no aerodynamic loads in the actuator loads either).
    inflow_r : numpy.ndarray, complex, shape (F,), optional
        Coefficient of r in the blade's inflow (the cyclic inflow at this blade); default zero.
    """

    structure: RotorStructure
    flaps: tuple[Servoflap, ...]
    omega: np.ndarray
    modal: np.ndarray
    theta_r: np.ndarray
    eta: np.ndarray
    inflow: np.ndarray
    aerodynamic: bool = True
    inflow_r: np.ndarray | None = None

    def __post_init__(self) -> None:
        nf = self.omega.shape[0]
        nm = self.structure.n_modes
        shapes = {
            "modal": (nf, nm),
            "theta_r": (nf,),
            "eta": (nf, len(self.flaps)),
            "inflow": (nf,),
        }
        if self.inflow_r is not None:
            shapes["inflow_r"] = (nf,)
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise RotorInputError(
                    f"BladeResponse.{name} has shape {np.shape(getattr(self, name))}; "
                    f"expected {shape}"
                )

    def scaled(self, factor: complex) -> BladeResponse:
        """The response to ``factor`` times the input (a complex factor shifts its phase:
        x_c cos w psi + x_s sin w psi is Re((x_c - i x_s) e^{i w psi})).

        Parameters
        ----------
        factor : complex
            Input multiplier.

        Returns
        -------
        BladeResponse
        """
        f = complex(factor)
        return dataclasses.replace(
            self,
            modal=f * self.modal,
            theta_r=f * self.theta_r,
            eta=f * self.eta,
            inflow=f * self.inflow,
            inflow_r=None if self.inflow_r is None else f * self.inflow_r,
        )

    def motion(self) -> BladeMotion:
        """The harmonic amplitudes as a :class:`BladeMotion` (rates i omega x, accelerations
        -omega^2 x, per rev).

        Returns
        -------
        BladeMotion
            Complex amplitudes, one sample per frequency.
        """
        s = 1j * self.omega
        s1, s2 = s[:, None], (s * s)[:, None]
        return BladeMotion(
            structure=self.structure,
            flaps=self.flaps,
            modal=self.modal,
            modal_rate=s1 * self.modal,
            modal_acc=s2 * self.modal,
            theta_r=self.theta_r,
            theta_r_rate=s * self.theta_r,
            theta_r_acc=s * s * self.theta_r,
            eta=self.eta,
            eta_rate=s1 * self.eta,
            eta_acc=s2 * self.eta,
            inflow=self.inflow,
            inflow_r=self.inflow_r,
            aerodynamic=self.aerodynamic,
        )


def _flaps_of(model: RotorModel) -> tuple[Servoflap, ...]:
    props = model.structure.props
    if tuple(f.span for f in props.servoflaps) == tuple(model.flaps):
        return props.servoflaps
    return props.with_servoflaps(model.flaps).servoflaps


def _check_omega(omega_per_rev) -> np.ndarray:
    w = np.atleast_1d(check_array(omega_per_rev, "omega_per_rev", error=RotorInputError))
    if w.ndim != 1 or np.any(w < 0):
        raise RotorInputError("omega_per_rev must be >= 0 (one frequency or a 1-d array, per rev)")
    return w.astype(float)


def blade_response(
    model: RotorModel, input: str, omega_per_rev, *, amplitude_deg: float = 1.0
) -> BladeResponse:
    """A blade's harmonic motion under a collective input at frequency omega, from the model.

    Solves the model's angle-form frequency response (:meth:`RotorModel.angle_form`) for the
    states and keeps the collective ones: in hover each blade moves as the collective
    coordinates do (MBC), so they are the blade's rotating-frame harmonic.

    Parameters
    ----------
    model : RotorModel
        A hover model (``flight.mu == 0``) with dynamic inflow or none (``inflow`` =
        ``"dynamic"`` or ``"off"``).
    input : str
        A collective input of :attr:`RotorModel.angle_input_names`: ``"theta_0"`` or a
        servoflap's ``"eta_0"`` (``"eta1_0"``, ... with several flaps).
    omega_per_rev : float or array_like
        Frequencies omega / Omega (per rev), >= 0.
    amplitude_deg : float, optional
        Input amplitude [deg] (loads are linear in it; power quadratic).

    Returns
    -------
    BladeResponse

    Raises
    ------
    RotorInputError
        If the model is not in hover, has quasi-static inflow, or ``input`` is not a
        collective input.
    """
    j, amp, collective = _check_input(model, input, amplitude_deg)
    if input not in collective:
        raise RotorInputError(
            f"input {input!r}: blade_response takes a collective input, one of "
            f"{', '.join(collective)} (blade_harmonics takes any)"
        )
    w = _check_omega(omega_per_rev)
    X = _state_response(model, j, w) * amp
    nm = model.structure.n_modes
    state_names = model.state_names[: X.shape[1]]
    inflow = (
        X[:, state_names.index("lambda_0")]
        if "lambda_0" in state_names
        else np.zeros(w.size, complex)
    )
    flaps = _flaps_of(model)
    theta_r = np.full(w.size, amp if input == "theta_0" else 0.0, dtype=complex)
    eta = np.zeros((w.size, len(flaps)), dtype=complex)
    if input != "theta_0":
        eta[:, (j - 3) // 3] = amp
    return BladeResponse(
        structure=model.structure,
        flaps=flaps,
        omega=w,
        modal=X[:, :nm],
        theta_r=theta_r,
        eta=eta,
        inflow=inflow,
    )


def _check_input(model: RotorModel, input: str, amplitude_deg) -> tuple[int, float, list[str]]:
    """(input index, amplitude in rad, the collective inputs) after checking the model."""
    if model.flight.mu != 0.0:
        raise RotorInputError(
            f"actuator loads from the modal response need hover (mu = 0); got mu = "
            f"{model.flight.mu}: in forward flight the blade's loads have periodic "
            "coefficients that the constant-coefficient model drops"
        )
    if model.inflow_model not in ("dynamic", "off"):
        raise RotorInputError(
            f"actuator loads need inflow = 'dynamic' or 'off'; got {model.inflow_model!r} "
            "(the quasi-static inflow is not a state of the model)"
        )
    names = model.angle_input_names
    if input not in names:
        raise RotorInputError(
            f"input {input!r}: actuator loads take an angle input, one of {', '.join(names)}"
        )
    if not is_number(amplitude_deg) or not math.isfinite(amplitude_deg):
        raise RotorInputError(f"amplitude_deg = {amplitude_deg!r} must be a finite number")
    collective = [n for n in names if n.endswith("_0")]
    return names.index(input), float(amplitude_deg) * DEG, collective


def _state_response(model: RotorModel, j: int, w: np.ndarray) -> np.ndarray:
    """States (F, n) of the angle form (:meth:`RotorModel.angle_form`) per radian of input j."""
    A, (B0, B1, B2), _, _ = model.angle_form()
    n = A.shape[0]
    X = np.empty((w.size, n), dtype=complex)
    for i, wi in enumerate(w):
        s = 1j * wi
        X[i] = np.linalg.solve(s * np.eye(n) - A, B0[:, j] + s * B1[:, j] + s * s * B2[:, j])
    return X


def blade_harmonics(
    model: RotorModel,
    input: str,
    omega_per_rev: float,
    *,
    amplitude_deg: float = 1.0,
    blade: int = 0,
) -> tuple[BladeResponse, ...]:
    """One blade's rotating-frame harmonics under any fixed-frame input at omega (hover).

    Blade q at psi_q = psi + 2 pi q / N moves as x_0 + x_c cos psi_q + x_s sin psi_q
    (multi-blade coordinates, thesis App. B) with every MBC coordinate x = Re(X e^{i omega
    psi}): the collective part is a harmonic at omega, the cyclic parts harmonics at
    omega + 1 (amplitude (X_c - i X_s) e^{i phi_q} / 2) and |omega - 1| (amplitude
    (X_c + i X_s) e^{-i phi_q} / 2, conjugated when omega < 1), phi_q = 2 pi q / N.  A
    fixed-frame N/rev input reaches the blade at (N-1), N and (N+1)/rev.  The cyclic inflow
    lambda_c r cos psi + lambda_s r sin psi enters as ``inflow_r``.

    Parameters
    ----------
    model : RotorModel
        A hover model with dynamic inflow or none (see :func:`blade_response`).
    input : str
        One of :attr:`RotorModel.angle_input_names` (``theta_0``, ``theta_c``, ``theta_s``,
        ``eta_0``, ``eta_c``, ``eta_s``, ...).
    omega_per_rev : float
        Fixed-frame frequency omega / Omega (per rev), >= 0.
    amplitude_deg : float, optional
        Input amplitude [deg].
    blade : int, optional
        Blade index q, 0 .. N - 1.

    Returns
    -------
    tuple of BladeResponse
        One single-frequency response per distinct rotating-frame frequency, ascending; loads
        of the blade are the sums of the loads of the components
        (:func:`servoflap_history`, :func:`pitch_link_history`).
    """
    j, amp, _ = _check_input(model, input, amplitude_deg)
    w = float(_check_omega(omega_per_rev)[0])
    nb = model.structure.props.blades
    if not isinstance(blade, int) or isinstance(blade, bool) or not 0 <= blade < nb:
        raise RotorInputError(f"blade = {blade!r} must be an index 0..{nb - 1}")
    X = _state_response(model, j, np.array([w]))[0] * amp
    nm = model.structure.n_modes
    names = model.state_names[: X.size]
    flaps = _flaps_of(model)
    n_in = 3 + 3 * len(flaps)
    u = np.zeros(n_in, complex)
    u[j] = amp  # the angle inputs, [theta_0, theta_c, theta_s, eta_0, eta_c, eta_s, ...]

    def part(b: int) -> dict[str, np.ndarray]:
        lam = names.index(f"lambda_{'0cs'[b]}") if "lambda_0" in names else None
        return {
            "modal": X[b * nm : (b + 1) * nm],
            "theta_r": u[b : b + 1],
            "eta": u[3 + b :: 3],
            "lam": np.array([X[lam] if lam is not None else 0.0], complex),
        }

    p0, pc, ps = part(0), part(1), part(2)
    phase = np.exp(2j * np.pi * blade / nb)
    comps: dict[float, dict[str, np.ndarray]] = {}

    def add(nu: float, amps: dict[str, np.ndarray], inflow_key: str) -> None:
        if nu < 0:
            nu, amps = -nu, {k: np.conj(v) for k, v in amps.items()}
        acc = comps.setdefault(
            nu,
            {
                "modal": np.zeros(nm, complex),
                "theta_r": np.zeros(1, complex),
                "eta": np.zeros(len(flaps), complex),
                "inflow": np.zeros(1, complex),
                "inflow_r": np.zeros(1, complex),
            },
        )
        for key in ("modal", "theta_r", "eta"):
            acc[key] = acc[key] + amps[key]
        acc[inflow_key] = acc[inflow_key] + amps["lam"]

    add(w, p0, "inflow")
    up = {k: 0.5 * (pc[k] - 1j * ps[k]) * phase for k in p0}
    down = {k: 0.5 * (pc[k] + 1j * ps[k]) / phase for k in p0}
    add(w + 1.0, up, "inflow_r")
    add(w - 1.0, down, "inflow_r")
    out = []
    for nu in sorted(comps):
        c = comps[nu]
        if not any(np.any(v != 0) for v in c.values()):
            continue
        out.append(
            BladeResponse(
                structure=model.structure,
                flaps=flaps,
                omega=np.array([nu]),
                modal=c["modal"][None, :],
                theta_r=c["theta_r"],
                eta=c["eta"][None, :],
                inflow=c["inflow"],
                inflow_r=c["inflow_r"],
            )
        )
    return tuple(out)


def combine_harmonics(*groups) -> tuple[BladeResponse, ...]:
    """Superpose single-frequency responses of one blade (several inputs at once).

    Parameters
    ----------
    *groups : sequence of BladeResponse
        Tuples from :func:`blade_harmonics` (scaled by each input's complex amplitude with
        :meth:`BladeResponse.scaled`), all of the same blade and rotor.

    Returns
    -------
    tuple of BladeResponse
        One response per distinct frequency (the sum of those at that frequency), ascending.
    """
    by_freq: dict[float, BladeResponse] = {}
    for group in groups:
        for comp in group:
            nu = float(comp.omega[0])
            if nu not in by_freq:
                by_freq[nu] = comp
                continue
            acc = by_freq[nu]
            ri = [np.zeros(1, complex) if x is None else x for x in (acc.inflow_r, comp.inflow_r)]
            by_freq[nu] = dataclasses.replace(
                acc,
                modal=acc.modal + comp.modal,
                theta_r=acc.theta_r + comp.theta_r,
                eta=acc.eta + comp.eta,
                inflow=acc.inflow + comp.inflow,
                inflow_r=ri[0] + ri[1],
            )
    return tuple(by_freq[k] for k in sorted(by_freq))


def blade_response_in_vacuo(
    structure: RotorStructure, omega_per_rev, *, theta_r=0.0, eta=()
) -> BladeResponse:
    """The blade's harmonic motion in vacuo (no air): the model's undamped modal equations.

    (K_LL - omega^2 M_LL) a = omega^2 M_L0 theta_r (thesis Eq. 2.20 without Q_L); the
    servoflaps, massless in the model, do not move the blade.

    Parameters
    ----------
    structure : RotorStructure
        The rotor.
    omega_per_rev : float or array_like
        Frequencies omega / Omega (per rev), >= 0, away from the blade's natural frequencies.
    theta_r : complex, optional
        Root-pitch amplitude [rad].
    eta : sequence of complex, optional
        Servoflap amplitudes [rad], one per flap of the rotor file (default zeros).

    Returns
    -------
    BladeResponse
        With ``aerodynamic=False``.
    """
    w = _check_omega(omega_per_rev)
    modes = structure.modes
    flaps = structure.props.servoflaps
    eta_v = np.zeros(len(flaps), complex)
    eta_in = np.asarray(eta, dtype=complex).ravel()
    if eta_in.size not in (0, len(flaps)):
        raise RotorInputError(f"eta has {eta_in.size} values; the rotor has {len(flaps)} flaps")
    if eta_in.size:
        eta_v[:] = eta_in
    modal = np.empty((w.size, structure.n_modes), complex)
    for i, wi in enumerate(w):
        modal[i] = np.linalg.solve(
            modes.K_LL - wi**2 * modes.M_LL,
            (wi**2 * modes.M_L0 - (0.0 if modes.K_L0 is None else modes.K_L0)) * complex(theta_r),
        )
    return BladeResponse(
        structure=structure,
        flaps=flaps,
        omega=w,
        modal=modal,
        theta_r=np.full(w.size, complex(theta_r)),
        eta=np.tile(eta_v, (w.size, 1)),
        inflow=np.zeros(w.size, complex),
        aerodynamic=False,
    )
