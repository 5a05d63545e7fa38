"""The control-design plant: the LTI rotor with actuator dynamics and named signals.

Time is nondimensional, psi = Omega t [rad] (one revolution = 2 pi), so frequencies are per
rev; :meth:`Plant.state_space` gives the system to python-control, in psi-time or seconds and
with the hub loads in g units (the default, the controllers' units) or as coefficients
(``units="coefficient", time="s"``).  Every ``state_space``, ``frequency_response`` and
``tmatrix`` of the plants takes the same ``units`` argument with the same default.

Inputs (commands, degrees): ``theta_0, theta_c, theta_s`` (swashplate, root pitch) and
``eta_0, eta_c, eta_s`` per servoflap (``eta1_0, ...`` with several flaps), fixed-frame MBC
components.  Outputs: hub loads ``CT, CM, CL`` (coefficients, thesis Eqs. 2.69-2.73).

Actuators are second-order servos in series with the rotor, y_a'' = w^2 (u - y_a) - 2 zeta w y_a'
(w in rad per rad of azimuth = per rev).  The swashplate servo's acceleration is the thesis
model's root-pitch acceleration input (Eq. 2.79), so the angle command drives the rotor
exactly.  Defaults: servoflap actuator 10/rev, zeta = 0.7 (the bandwidth Hall and Prechtl's
piezoelectric bender could reach with proper inertial scaling, thesis Ch. 1); swashplate servo
8/rev, zeta = 0.7 (a conventional hydraulic HHC servo must pass N Omega with little lag;
~2.7 N/rev for N = 3).  Limits default to +-3 deg root pitch (Shaw et al. 1989 HHC tests) and
+-5 deg servoflap (thesis Ch. 1), imposed in the blade frame.

Units of the harmonic vector ("g units"): the N/rev hub-load harmonics are divided by a 1 g
reference, C_T0 = sigma (C_T/sigma) for thrust and e C_T0 (the nominal thrust acting at the
hinge offset) for the hub moments, so that 0.1 in CT means 0.1 g of vibratory thrust.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from hhc import defaults
from hhc._memo import ObjectMemo
from hhc._validation import check_array, check_int, is_number
from hhc.conventions import DEG, HUB_OUTPUTS, MBC, tmatrix_from_response
from hhc.errors import InputError, ModelError
from hhc.models import FlightCondition, RotorModel, build_model
from hhc.models.freqresp import frequency_response as _freqresp

if TYPE_CHECKING:
    import control

__all__ = [
    "ACTUATOR_CHOICES",
    "LOAD_LIMITS",
    "SERVOFLAP_DEFAULT",
    "SWASHPLATE_DEFAULT",
    "Actuator",
    "ActuatorGroupInfo",
    "Plant",
    "RotorPlant",
    "actuated_columns",
    "actuated_matrices",
    "make_plant",
]

#: actuator sets a plant can use
ACTUATOR_CHOICES = ("swashplate", "servoflap", "both")

#: output units and time variables of the python-control systems (the first is the default)
UNITS = ("g", "coefficient")
TIMES = ("psi", "s")

#: the python-control names of the continuous plant and of its zero-order-hold sampling
PLANT_NAME = "plant"
SAMPLED_PLANT_NAME = "plant_zoh"


#: the servoflap load limits an :class:`Actuator` may carry (held by the allocation only)
LOAD_LIMITS = ("hinge_moment_limit_Nm", "flap_rate_limit_deg_s")


@dataclass(frozen=True)
class Actuator:
    """A second-order actuator in each fixed-frame MBC channel.

    Parameters
    ----------
    bandwidth_per_rev : natural frequency w_a / Omega (> 0)
    damping : damping ratio zeta (> 0)
    limit_deg : blade-frame deflection limit +-limit [deg] (> 0)
    trim_deg : steady (trim) part (x_0, x_c, x_s) [deg] added to the blade deflection when the
        limit is checked (the plant itself is a perturbation model).
    hinge_moment_limit_Nm : servoflap hinge-moment limit +-limit [N m] per blade (> 0), held
        by the allocation (:mod:`hhc.controllers.loadlimits`); None: no limit.
    flap_rate_limit_deg_s : servoflap rate limit +-limit [deg/s] per blade (> 0); None: none.
    """

    bandwidth_per_rev: float
    damping: float
    limit_deg: float
    trim_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    hinge_moment_limit_Nm: float | None = None
    flap_rate_limit_deg_s: float | None = None

    def __post_init__(self) -> None:
        for name in ("bandwidth_per_rev", "damping", "limit_deg"):
            v = getattr(self, name)
            if not is_number(v) or not math.isfinite(v) or v <= 0.0:
                raise InputError(f"actuator {name} = {v!r} must be a positive finite number")
        for name in LOAD_LIMITS:
            v = getattr(self, name)
            if v is not None and (not is_number(v) or not math.isfinite(v) or v <= 0.0):
                raise InputError(
                    f"actuator {name} = {v!r} must be a positive finite number (or absent)"
                )
        trim = check_array(self.trim_deg, "actuator trim_deg (x_0, x_c, x_s)", (3,))
        object.__setattr__(self, "trim_deg", tuple(float(t) for t in trim))


#: default swashplate servo (:mod:`hhc.defaults`)
SWASHPLATE_DEFAULT = Actuator(
    bandwidth_per_rev=defaults.SWASHPLATE_BANDWIDTH_PER_REV,
    damping=defaults.SWASHPLATE_DAMPING,
    limit_deg=defaults.SWASHPLATE_LIMIT_DEG,
)
#: default servoflap actuator (:mod:`hhc.defaults`)
SERVOFLAP_DEFAULT = Actuator(
    bandwidth_per_rev=defaults.SERVOFLAP_BANDWIDTH_PER_REV,
    damping=defaults.SERVOFLAP_DAMPING,
    limit_deg=defaults.SERVOFLAP_LIMIT_DEG,
)


@dataclass(frozen=True)
class ActuatorGroupInfo:
    """Where an actuator's three MBC inputs sit in the plant input vector.

    Parameters
    ----------
    name : str
        Group name: ``'swashplate'``, or ``'servoflap'`` (``'servoflap1'``, ``'servoflap2'``,
        ... with several flaps).
    inputs : tuple of str
        The group's three fixed-frame MBC input names, e.g.
        ``('theta_0', 'theta_c', 'theta_s')`` or ``('eta_0', 'eta_c', 'eta_s')``.
    index : tuple of int
        Their positions in :attr:`Plant.input_names`.
    actuator : Actuator
        The group's actuator (bandwidth, damping, blade-frame limit, trim).
    """

    name: str  # 'swashplate' or 'servoflap', 'servoflap2', ...
    inputs: tuple[str, ...]
    index: tuple[int, ...]
    actuator: Actuator


class RotorPlant:
    """The signals every continuous plant of the rotor shares (LTI :class:`Plant` and periodic
    :class:`hhc.core.periodic.PeriodicPlant`), defined once from four attributes.

    A subclass provides ``model`` (the LTI :class:`~hhc.models.RotorModel`: blade count, rotor
    speed, solidity, loading, hinge offset), ``input_names``, ``output_names``, ``groups`` and
    ``state_names``.
    """

    model: RotorModel
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    groups: tuple[ActuatorGroupInfo, ...]
    state_names: tuple[str, ...]

    @property
    def n_blades(self) -> int:
        return self.model.structure.props.blades

    @property
    def harmonic(self) -> int:
        """The blade-passage harmonic N (N/rev)."""
        return self.n_blades

    @property
    def sigma(self) -> float:
        return self.model.sigma

    @property
    def omega(self) -> float:
        """Rotor speed [rad/s] for conversion to seconds."""
        return self.model.structure.props.omega

    @property
    def ct0(self) -> float:
        """Nominal thrust coefficient C_T0 = sigma (C_T/sigma)."""
        p = self.model.structure.props
        cts = p.ct_sigma if self.model.flight.ct_sigma is None else self.model.flight.ct_sigma
        return self.sigma * cts

    @property
    def g_reference(self) -> np.ndarray:
        """1 g reference of [CT, CM, CL]: [C_T0, e C_T0, e C_T0] (module docstring)."""
        e = self.model.structure.props.hinge_offset
        return np.array([self.ct0, e * self.ct0, e * self.ct0])

    @property
    def n_inputs(self) -> int:
        return len(self.input_names)

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    def group(self, name: str) -> ActuatorGroupInfo:
        """The actuator group called ``name``.

        Parameters
        ----------
        name : str
            Group name, e.g. ``'swashplate'`` or ``'servoflap'``.

        Returns
        -------
        ActuatorGroupInfo

        Raises
        ------
        InputError
            If the plant has no such group.
        """
        for g in self.groups:
            if g.name == name:
                return g
        raise InputError(f"no actuator {name!r}; plant has {[g.name for g in self.groups]}")


@dataclass(frozen=True)
class Plant(RotorPlant):
    """Rotor + actuators as an LTI system in psi-time.

    Use :func:`make_plant` to build one.  State x = [rotor states without root pitch,
    (theta, theta_dot) if the swashplate is used, (eta, eta_dot) per flap if used];
    ``A, B, C, D`` have commands in degrees and the hub loads [CT, CM, CL] as outputs.
    ``C_pos`` gives the actuator positions in degrees (same order as the inputs).
    ``B_alpha, D_alpha`` map the airload disturbance (uniform angle of attack, deg) in.

    Parameters
    ----------
    model : RotorModel
        The LTI rotor the plant was built from.
    A : numpy.ndarray, shape (n_x, n_x)
        State matrix (psi time, per rev); actuator states in rad and rad per rev.
    B : numpy.ndarray, shape (n_x, m)
        Input matrix of the fixed-frame MBC commands in degrees.
    C : numpy.ndarray, shape (3, n_x)
        Output matrix of the hub-load coefficients [CT, CM, CL] (not in g units; divide by
        :attr:`g_reference`).
    D : numpy.ndarray, shape (3, m)
        Feedthrough of the commands to the hub loads.
    C_pos : numpy.ndarray, shape (m, n_x)
        Actuator positions in degrees, in input order.
    B_alpha : numpy.ndarray, shape (n_x, 3)
        Input matrix of the airload disturbance alpha_0, alpha_c, alpha_s (degrees).
    D_alpha : numpy.ndarray, shape (3, 3)
        Its feedthrough to [CT, CM, CL].
    input_names : tuple of str
        Command names, group by group (``theta_0, theta_c, theta_s, eta_0, ...``).
    groups : tuple of ActuatorGroupInfo
        The actuator groups, in input order.
    state_names : tuple of str
        One name per state (rotor states, then ``<input>_pos`` and ``<input>_rate`` per group).
    output_names : tuple of str, optional
        ``("CT", "CM", "CL")``.
    info : dict, optional
        ``{"actuators": actuator set, "blocks": [(block name, n_states), ...]}``.
    """

    model: RotorModel
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    C_pos: np.ndarray
    B_alpha: np.ndarray
    D_alpha: np.ndarray
    input_names: tuple[str, ...]
    groups: tuple[ActuatorGroupInfo, ...]
    state_names: tuple[str, ...]
    output_names: tuple[str, ...] = HUB_OUTPUTS
    info: dict = field(default_factory=dict, repr=False)

    # -- frequency domain --------------------------------------------------------------------
    def frequency_response(
        self, omega_per_rev, *, units: str = "g", g_units: bool | None = None
    ) -> control.FrequencyResponseData:
        """Response of [CT, CM, CL] to the degree commands at omega/Omega, python-control's form.

        Actuator dynamics are included.  The same numbers as
        ``control.frequency_response(self.state_space(units=units), omega_per_rev)``.

        Parameters
        ----------
        omega_per_rev : array_like, shape (F,)
            Normalized frequencies omega/Omega (per rev, the psi-time rad/rad of
            :meth:`state_space`), finite and >= 0; sorted increasing, as python-control does.
        units : {"g", "coefficient"}, optional
            Hub loads in g units (default, the controllers' units: CT / C_T0, CM and CL /
            (e C_T0), :attr:`g_reference`) or as coefficients.
        g_units : bool, optional
            Deprecated spelling of ``units`` (``True`` is ``"g"``); warns.

        Returns
        -------
        control.FrequencyResponseData
            ``frdata`` (and ``complex``) of shape (3, m, F): outputs, inputs, frequencies, as
            ``control.frequency_response``; signals named as :meth:`state_space`'s.
            Version 0.1.0 returned an (F, 3, m) array in coefficients.

        Raises
        ------
        InputError
            If a frequency is negative or not finite, or ``units`` is not allowed.
        """
        units = resolve_units(units, g_units, "Plant.frequency_response")
        w = np.sort(_frequencies(omega_per_rev))
        G = self.response(w, units=units)
        return response_data(G, w, self, name=PLANT_NAME)

    def response(self, omega_per_rev, *, units: str) -> np.ndarray:
        """(F, 3, m) complex response of [CT, CM, CL] per degree of command at omega/Omega, in
        ``units`` (``"g"`` or ``"coefficient"``), in the order given: the array form of
        :meth:`frequency_response`, for computations.

        Parameters
        ----------
        omega_per_rev : array_like, shape (F,)
            Normalized frequencies omega/Omega (per rev), finite and >= 0.
        units : {"g", "coefficient"}
            Hub-load units (no default: callers state them).

        Returns
        -------
        numpy.ndarray, complex, shape (F, 3, m)

        Raises
        ------
        InputError
            If a frequency is negative or not finite, or ``units`` is not allowed.
        """
        w = _frequencies(omega_per_rev)
        output_scale(self, units)  # checks units
        G = _freqresp(self.A, (self.B, None, None), self.C, (self.D, None, None), 1j * w)
        return G / self.g_reference[None, :, None] if units == "g" else G

    def tmatrix(
        self, harmonic: int | None = None, *, units: str = "g", g_units: bool | None = None
    ) -> np.ndarray:
        """Real T-matrix (2p, 2m) with z = z0 + T u between N/rev input harmonics [deg] and
        hub-load harmonics (g units by default), from the frequency response at N/rev.

        This is the continuous-time plant's steady state; the sampled-data loop realizes
        :meth:`hhc.core.discrete.DiscretePlant.tmatrix`.

        Parameters
        ----------
        harmonic : int, optional
            Fixed-frame harmonic N (per rev), >= 1; default the blade-passage harmonic.
        units : {"g", "coefficient"}, optional
            Hub loads in g units (default: CT / C_T0, CM and CL / (e C_T0)) or coefficients.
        g_units : bool, optional
            Deprecated spelling of ``units``; warns.

        Returns
        -------
        numpy.ndarray, shape (6, 2 m)
            Rows ``[CT_Nc, CT_Ns, CM_Nc, CM_Ns, CL_Nc, CL_Ns]``, columns the interleaved
            (cos, sin) harmonics of the inputs, per degree.

        Raises
        ------
        InputError
            If ``harmonic`` is not a positive integer, or ``units`` is not allowed.
        """
        units = resolve_units(units, g_units, "Plant.tmatrix")
        n = self.harmonic if harmonic is None else check_int("harmonic", harmonic, 1)
        G = self.response([float(n)], units=units)[0]
        return tmatrix_from_response(G)

    def state_space(self, *, units: str = "g", time: str = "psi", name: str = PLANT_NAME):
        """The plant as a ``control.StateSpace`` with named signals.

        Inputs are the commands in degrees (:attr:`input_names`), outputs the hub loads
        ``CT, CM, CL`` (:attr:`output_names`), states :attr:`state_names`.

        Parameters
        ----------
        units : {"g", "coefficient"}, optional
            ``"g"`` (default): divided by :attr:`g_reference` (CT / C_T0, CM and CL /
            (e C_T0)), the units every controller of the toolbox measures, so that a
            python-control loop with them closes without scaling; ``"coefficient"``: the
            hub-load coefficients (the default of version 0.1.0).
        time : str, optional
            ``"psi"`` (default): nondimensional time psi = Omega t, frequencies per rev;
            ``"s"``: seconds (d/dt = Omega d/dpsi), frequencies in rad/s.
        name : str, optional
            The system's name (default ``"plant"``; the sampled plant's is ``"plant_zoh"``).

        Returns
        -------
        control.StateSpace

        Raises
        ------
        InputError
            If ``units`` or ``time`` is not one of the allowed values.
        """
        import control

        scale, rate = output_scale(self, units), time_rate(self, time)
        return control.ss(
            self.A * rate,
            self.B * rate,
            self.C * scale[:, None],
            self.D * scale[:, None],
            inputs=list(self.input_names),
            outputs=list(self.output_names),
            states=list(self.state_names),
            name=name,
        )

    def is_stable(self) -> bool:
        return bool(np.max(np.linalg.eigvals(self.A).real) < 0)


def output_scale(plant, units: str) -> np.ndarray:
    """Per-output factor of the hub loads in ``units`` (1, or 1 / g_reference)."""
    if units not in UNITS:
        raise InputError(f"units = {units!r}; allowed: {', '.join(map(repr, UNITS))}")
    gref = np.asarray(plant.g_reference, dtype=float)
    return 1.0 / gref if units == "g" else np.ones_like(gref)


def resolve_units(units: str, g_units: bool | None, where: str) -> str:
    """The hub-load units of a call that may use the deprecated ``g_units`` flag.

    ``g_units=True`` / ``False`` (the spelling of version 0.1.0) still works for one
    release, with a :class:`DeprecationWarning`, as ``units="g"`` / ``"coefficient"``.

    Parameters
    ----------
    units : str
        The ``units`` argument (``"g"`` or ``"coefficient"``).
    g_units : bool or None
        The deprecated flag (``None``: not given).
    where : str
        The method, named in the warning.

    Returns
    -------
    str
        ``"g"`` or ``"coefficient"``.

    Raises
    ------
    InputError
        If ``units`` is not allowed, or ``g_units`` is not a bool or contradicts ``units``.
    """
    if g_units is None:
        resolved = units
    else:
        if not isinstance(g_units, bool | np.bool_):
            raise InputError(f"g_units = {g_units!r} must be True or False (deprecated: use units)")
        resolved = "g" if g_units else "coefficient"
        if units != UNITS[0] and units != resolved:
            raise InputError(
                f"{where}: units = {units!r} contradicts g_units = {g_units!r}; give units only"
            )
        warnings.warn(
            f"{where}(g_units={g_units!r}) is deprecated and will be removed in the next "
            f"release; use units={resolved!r}",
            DeprecationWarning,
            stacklevel=3,
        )
    if resolved not in UNITS:
        raise InputError(f"units = {units!r}; allowed: {', '.join(map(repr, UNITS))}")
    return resolved


def _frequencies(omega_per_rev) -> np.ndarray:
    w = np.atleast_1d(np.asarray(omega_per_rev, dtype=float))
    if w.ndim != 1 or np.any(~np.isfinite(w)) or np.any(w < 0):
        raise InputError("omega_per_rev must be a 1-D sequence of finite frequencies >= 0")
    return w


def response_data(G: np.ndarray, omega, plant, *, name: str, dt: float = 0):
    """An (F, p, m) response as python-control's ``FrequencyResponseData`` (p, m, F), with the
    plant's signal names.

    Parameters
    ----------
    G : numpy.ndarray, complex, shape (F, p, m)
        The response at ``omega``.
    omega : numpy.ndarray, shape (F,)
        Frequencies [rad per unit time of the system].
    plant : Plant
        Names the inputs and outputs.
    name : str
        The system's name.
    dt : float, optional
        Sample time (0: continuous).

    Returns
    -------
    control.FrequencyResponseData
    """
    import control

    return control.FrequencyResponseData(
        np.moveaxis(G, 0, -1),
        omega,
        dt=dt,
        inputs=list(plant.input_names),
        outputs=list(plant.output_names),
        name=name,
    )


def time_rate(plant, time: str) -> float:
    """d/d(time) per d/dpsi: 1 in psi-time, Omega [rad/s] in seconds."""
    if time not in TIMES:
        raise InputError(f"time = {time!r}; allowed: {', '.join(map(repr, TIMES))}")
    return float(plant.omega) if time == "s" else 1.0


def actuated_matrices(A_r, B_r, C_r, D_r, channels) -> tuple[np.ndarray, ...]:
    """The rotor with second-order actuators in series: (A, B, C, D) of the state
    [rotor states, (positions, rates) per channel] and the commands in degrees.

    Each actuator y'' = w^2 (DEG u - y) - 2 zeta w y' (positions in rad) drives the rotor with
    its angle, rate and acceleration through the rotor's angle-form inputs
    (:meth:`hhc.models.RotorModel.angle_form`).  Every matrix may carry leading axes (the
    azimuths of a periodic rotor).

    Parameters
    ----------
    A_r, C_r : numpy.ndarray
        Rotor state and output matrices, (..., nr, nr) and (..., p, nr).
    B_r, D_r : tuple of numpy.ndarray
        The rotor's input matrices of the angle, its rate and its acceleration [rad], each
        (..., nr, n_in) and (..., p, n_in).
    channels : sequence of (slice, Actuator)
        Per actuator group, its three angle-form input columns and its actuator.

    Returns
    -------
    A, B, C, D : numpy.ndarray
        (..., n, n), (..., n, m), (..., p, n), (..., p, m) with n = nr + 6 g, m = 3 g.
    """
    B0, B1, B2 = B_r
    D0, D1, D2 = D_r
    lead, nr, p = A_r.shape[:-2], A_r.shape[-1], C_r.shape[-2]
    n, m = nr + 6 * len(channels), 3 * len(channels)
    A, B = np.zeros((*lead, n, n)), np.zeros((*lead, n, m))
    C, D = np.zeros((*lead, p, n)), np.zeros((*lead, p, m))
    A[..., :nr, :nr] = A_r
    C[..., :nr] = C_r
    I3 = np.eye(3)
    for i, (cols, act) in enumerate(channels):
        w, z = act.bandwidth_per_rev, act.damping
        p0 = nr + 6 * i
        pos, vel = slice(p0, p0 + 3), slice(p0 + 3, p0 + 6)
        ui = slice(3 * i, 3 * i + 3)
        A[..., pos, vel] = I3
        A[..., vel, pos] = -(w**2) * I3
        A[..., vel, vel] = -2 * z * w * I3
        B[..., vel, ui] = w**2 * DEG * I3
        A[..., :nr, pos] += B0[..., cols] - w**2 * B2[..., cols]
        A[..., :nr, vel] += B1[..., cols] - 2 * z * w * B2[..., cols]
        B[..., :nr, ui] += w**2 * DEG * B2[..., cols]
        C[..., pos] += D0[..., cols] - w**2 * D2[..., cols]
        C[..., vel] += D1[..., cols] - 2 * z * w * D2[..., cols]
        D[..., ui] += w**2 * DEG * D2[..., cols]
    return A, B, C, D


def actuated_columns(B_r, channels, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The columns of :func:`actuated_matrices`' A and B that some actuator groups own: their
    states' columns of A and their commands' columns of B (a servoflap's part of a plant, what
    differs between the flap spans of one rotor).

    Parameters
    ----------
    B_r : tuple of numpy.ndarray
        The rotor's input matrices of the angle, its rate and its acceleration [rad] in these
        groups' angle-form columns only (three per group, in order), each (..., nr, 3 g).
    channels : sequence of (int, Actuator)
        Per group, its index among the plant's groups and its actuator.
    n : int
        The plant's states.

    Returns
    -------
    A_cols, B_cols : numpy.ndarray
        (..., n, 6 g) and (..., n, 3 g): the groups' (positions, rates) columns of A and their
        commands' columns of B, the same numbers as :func:`actuated_matrices`'.
    """
    B0, B1, B2 = B_r
    lead, nr = B0.shape[:-2], B0.shape[-2]
    g = len(channels)
    A, B = np.zeros((*lead, n, 6 * g)), np.zeros((*lead, n, 3 * g))
    I3 = np.eye(3)
    for k, (i, act) in enumerate(channels):
        w, z = act.bandwidth_per_rev, act.damping
        p0 = nr + 6 * i
        pos, vel = slice(p0, p0 + 3), slice(p0 + 3, p0 + 6)  # rows
        cp, cv, c = slice(6 * k, 6 * k + 3), slice(6 * k + 3, 6 * k + 6), slice(3 * k, 3 * k + 3)
        A[..., pos, cv] = I3
        A[..., vel, cp] = -(w**2) * I3
        A[..., vel, cv] = -2 * z * w * I3
        B[..., vel, c] = w**2 * DEG * I3
        A[..., :nr, cp] += B0[..., c] - w**2 * B2[..., c]
        A[..., :nr, cv] += B1[..., c] - 2 * z * w * B2[..., c]
        B[..., :nr, c] += w**2 * DEG * B2[..., c]
    return A, B


#: whether a rotor model's state matrix is stable, per model (every actuator set of a rotor
#: and flight condition is built on the same model)
_STABLE = ObjectMemo(64)


def _rotor_stable(model: RotorModel, A_rr: np.ndarray) -> bool:
    """Whether a plant of ``model`` is stable: its A is block upper triangular, the rotor's
    A_rr and the actuators' blocks, whose poles -w (zeta +- sqrt(zeta^2 - 1)) have negative
    real parts for every valid actuator (w, zeta > 0), so only the rotor's eigenvalues decide
    (:meth:`Plant.is_stable` of the whole matrix gives the same answer)."""
    return _STABLE.get(model, "stable", lambda: bool(np.max(np.linalg.eigvals(A_rr).real) < 0))


def make_plant(
    rotor_or_model,
    flight: FlightCondition | None = None,
    *,
    actuators: str = "both",
    swashplate: Actuator = SWASHPLATE_DEFAULT,
    servoflap: Actuator = SERVOFLAP_DEFAULT,
    flaps=None,
    inflow: str = "dynamic",
) -> Plant:
    """Build a :class:`Plant` from a rotor (name, properties, structure) or a ready model.

    Parameters
    ----------
    rotor_or_model : str, RotorProperties, RotorStructure or RotorModel
        The rotor (built with :func:`hhc.models.build_model`), or a ready model (then
        ``flight``, ``flaps`` and ``inflow`` are ignored).
    flight : FlightCondition, optional
        Flight condition (default hover).
    actuators : str, optional
        ``"swashplate"`` (root pitch only), ``"servoflap"`` (flaps only) or ``"both"``.
    swashplate : Actuator, optional
        The swashplate servo in each of theta_0, theta_c, theta_s.
    servoflap : Actuator, optional
        The servoflap actuator in each flap's eta_0, eta_c, eta_s (the same for every flap).
    flaps : list of (float, float), optional
        Servoflap spans r/R overriding the rotor file's.
    inflow : str, optional
        ``"dynamic"``, ``"quasi-static"`` or ``"off"`` (:func:`hhc.models.build_model`).

    Returns
    -------
    Plant

    Raises
    ------
    InputError
        If ``actuators`` is unknown or an actuator is not an :class:`Actuator`.
    ModelError
        If the plant is unstable (the rotor model must be stable).
    """
    if actuators not in ACTUATOR_CHOICES:
        raise InputError(f"actuators = {actuators!r}; allowed: {', '.join(ACTUATOR_CHOICES)}")
    for a in (swashplate, servoflap):
        if not isinstance(a, Actuator):
            raise InputError("swashplate and servoflap must be Actuator instances")
    if isinstance(rotor_or_model, RotorModel):
        model = rotor_or_model
    else:
        model = build_model(rotor_or_model, flight, flaps=flaps, inflow=inflow)
    A_rr, (B0, B1, B2), C_r, (D0, D1, D2) = model.angle_form()
    nr = A_rr.shape[0]
    C_r, D0, D1, D2 = C_r[:3], D0[:3], D1[:3], D2[:3]  # CT, CM, CL
    n_flaps = model.n_flaps
    use_swash = actuators in ("swashplate", "both")
    use_flap = actuators in ("servoflap", "both")
    blocks_state = [("rotor", nr)]
    names_in: list[str] = []
    groups: list[ActuatorGroupInfo] = []
    # angle-form input columns of the rotor: [theta (3), eta (3 per flap)]
    chans: list[tuple[str, tuple[str, ...], slice, Actuator]] = []
    if use_swash:
        chans.append(("swashplate", ("theta_0", "theta_c", "theta_s"), slice(0, 3), swashplate))
    if use_flap:
        for k in range(n_flaps):
            tag = "eta" if n_flaps == 1 else f"eta{k + 1}"
            gname = "servoflap" if n_flaps == 1 else f"servoflap{k + 1}"
            chans.append(
                (gname, tuple(f"{tag}_{b}" for b in MBC), slice(3 + 3 * k, 6 + 3 * k), servoflap)
            )
    channels = tuple((cols, act) for _, _, cols, act in chans)
    A, B, C, D = actuated_matrices(A_rr, (B0, B1, B2), C_r, (D0, D1, D2), channels)
    nx, m = B.shape
    C_pos = np.zeros((m, nx))
    state_names = list(model.state_names[:nr])
    for i, (gname, ins, _, act) in enumerate(chans):
        C_pos[3 * i : 3 * i + 3, nr + 6 * i : nr + 6 * i + 3] = np.eye(3) / DEG
        names_in += list(ins)
        groups.append(ActuatorGroupInfo(gname, ins, tuple(range(3 * i, 3 * i + 3)), act))
        state_names += [f"{n}_pos" for n in ins] + [f"{n}_rate" for n in ins]
    B_alpha = np.zeros((nx, 3))
    B_alpha[:nr] = model.parts["B_alpha"][:nr] * DEG
    D_alpha = model.parts["D_alpha"][:3] * DEG
    blocks_state.append(("actuators", nx - nr))
    plant = Plant(
        model=model,
        A=A,
        B=B,
        C=C,
        D=D,
        C_pos=C_pos,
        B_alpha=B_alpha,
        D_alpha=D_alpha,
        input_names=tuple(names_in),
        groups=tuple(groups),
        state_names=tuple(state_names),
        info={"actuators": actuators, "blocks": blocks_state, "channels": channels},
    )
    if not _rotor_stable(model, A_rr):
        lam = np.linalg.eigvals(A)
        raise ModelError(
            f"the plant is unstable (largest real eigenvalue {lam.real.max():.4g} per rev); "
            "check the rotor file and flight condition"
        )
    return plant
