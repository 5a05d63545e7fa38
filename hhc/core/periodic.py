"""The periodic (blade-by-blade, linear time-periodic) rotor as a truth plant for simulation.

:func:`make_periodic_plant` builds the same plant as :func:`hhc.core.plant.make_plant` (same
actuators, commands, hub-load outputs, airload disturbance and g units) around the periodic
rotor of :mod:`hhc.models.ltp` instead of its constant-coefficient MBC approximation.  The
state is [rotor states (blade modal amplitudes and rates per blade, inflow), actuator positions
and rates per group]; the swashplate servo's and the servoflap actuators' position, rate and
acceleration drive the blade-angle inputs exactly, as in :mod:`hhc.core.plant`.

:func:`discretize_periodic` gives its exact sampled form at K steps per revolution: per-step
maps x_{j+1} = Phi_j x_j + Gamma_j v_j + G_air_j a (commands v zero-order held, the N/rev
airload sinusoid integrated exactly), samples y_j = C_j x_j + D_j v_j + D_air_j a, and the
per-revolution lifted maps with the same fields as :class:`hhc.core.discrete.DiscretePlant`, so
:func:`hhc.core.simulation.simulate` runs it unchanged (harmonic controllers through the lifted
maps, sampled controllers such as the LQG through :meth:`PeriodicDiscretePlant.step_matrices`).
The system is 2 pi / N-periodic in the fixed frame; the step maps are computed once per
revolution to a stated tolerance (:func:`hhc.models.ltp.transition_maps`).

The periodic plant maps an N/rev command onto N/rev and also onto 0, 2N, 3N, ... /rev hub loads
(and, in the blade frame, onto every harmonic): :func:`steady_harmonics` and
:func:`output_harmonics` report harmonics 0..2N of the sampled outputs, and
:func:`steady_blade_outputs` the blade-frame tip twist and section lift coefficient.

The exact per-update radius of an HHC loop on this plant is
:func:`hhc.analysis.loop.loop_spectral_radius` (it reads only the lifted maps).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from hhc import defaults
from hhc._limits import check_memory
from hhc.conventions import tmatrix_from_response
from hhc.core.discrete import DiscretePlant
from hhc.core.harmonics import analyzer_matrix, per_revolution_harmonics
from hhc.core.plant import (
    SERVOFLAP_DEFAULT,
    SWASHPLATE_DEFAULT,
    Actuator,
    ActuatorGroupInfo,
    Plant,
    make_plant,
)
from hhc.core.simulation import SimulationResult
from hhc.errors import InputError, ModelError
from hhc.models import FlightCondition, RotorModel
from hhc.models.ltp import BladeOutputs, LTPRotor, blade_outputs, ltp_rotor, transition_maps
from hhc.models.periodic import periodic_tmatrix

__all__ = [
    "PeriodicDiscretePlant",
    "PeriodicPlant",
    "PlantMatrices",
    "discretize_periodic",
    "make_periodic_plant",
    "output_harmonics",
    "steady_blade_outputs",
    "steady_harmonics",
]

DEG = math.pi / 180.0


@dataclass(frozen=True)
class PlantMatrices:
    """The periodic plant at azimuths: x' = A x + B v + B_alpha alpha, y = C x + D v + D_alpha
    alpha, with commands v and airload alpha in degrees and y = [CT, CM, CL] (coefficients).

    Attributes
    ----------
    psi : numpy.ndarray, shape (T,)
        Azimuths [rad].
    A, B, B_alpha : numpy.ndarray
        Shapes (T, n, n), (T, n, m), (T, n, 3).
    C, D, D_alpha : numpy.ndarray
        Shapes (T, 3, n), (T, 3, m), (T, 3, 3).
    """

    psi: np.ndarray
    A: np.ndarray
    B: np.ndarray
    B_alpha: np.ndarray
    C: np.ndarray
    D: np.ndarray
    D_alpha: np.ndarray


@dataclass(frozen=True)
class PeriodicPlant:
    """Rotor (blade-by-blade, periodic) + actuators; build it with :func:`make_periodic_plant`.

    Inputs, outputs, actuator groups and g reference are the LTI plant's; the state is
    [rotor states (``rotor.state_names``), actuator states].

    Attributes
    ----------
    rotor : hhc.models.ltp.LTPRotor
        The first-order periodic rotor.
    lti : hhc.core.plant.Plant
        The LTI plant of the same rotor, flight condition, actuators and flaps (the model
        controllers are designed on).
    C_pos : numpy.ndarray, shape (m, n)
        Actuator positions [deg] from the state.
    state_names : tuple of str
        Names of the states.
    info : dict
        Construction details (actuator channels, state blocks).
    """

    rotor: LTPRotor
    lti: Plant
    C_pos: np.ndarray
    state_names: tuple[str, ...]
    info: dict = field(default_factory=dict, repr=False)

    # -- the LTI plant's signals -------------------------------------------------------------
    @property
    def n_blades(self) -> int:
        return self.lti.n_blades

    @property
    def harmonic(self) -> int:
        """The blade-passage harmonic N (N/rev)."""
        return self.lti.harmonic

    @property
    def sigma(self) -> float:
        return self.lti.sigma

    @property
    def omega(self) -> float:
        """Rotor speed [rad/s]."""
        return self.lti.omega

    @property
    def ct0(self) -> float:
        return self.lti.ct0

    @property
    def g_reference(self) -> np.ndarray:
        """1 g reference of [CT, CM, CL] (see :mod:`hhc.core.plant`)."""
        return self.lti.g_reference

    @property
    def input_names(self) -> tuple[str, ...]:
        return self.lti.input_names

    @property
    def output_names(self) -> tuple[str, ...]:
        return self.lti.output_names

    @property
    def groups(self) -> tuple[ActuatorGroupInfo, ...]:
        return self.lti.groups

    @property
    def n_inputs(self) -> int:
        return self.lti.n_inputs

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def n_rotor_states(self) -> int:
        return self.rotor.n_states

    @property
    def model(self) -> RotorModel:
        """The LTI rotor model (for its structure, flight condition and summary)."""
        return self.lti.model

    def group(self, name: str) -> ActuatorGroupInfo:
        """The actuator group ``name`` (as :meth:`hhc.core.plant.Plant.group`).

        Parameters
        ----------
        name : str
            Group name (``"swashplate"``, ``"servoflap"``, ...).

        Returns
        -------
        ActuatorGroupInfo
        """
        return self.lti.group(name)

    # -- the periodic matrices -----------------------------------------------------------------
    def matrices(self, psi) -> PlantMatrices:
        """The plant matrices at given azimuths.

        Parameters
        ----------
        psi : float or 1-D array
            Fixed-frame azimuths [rad].

        Returns
        -------
        PlantMatrices
            Commands and airload in degrees, hub-load coefficients out.
        """
        R = self.rotor.matrices(psi)
        T = R.psi.size
        nz, n, m = self.n_rotor_states, self.n_states, self.n_inputs
        A = np.zeros((T, n, n))
        B = np.zeros((T, n, m))
        C = np.zeros((T, 3, n))
        D = np.zeros((T, 3, m))
        A[:, :nz, :nz] = R.A
        C[:, :, :nz] = R.C
        B0, B1, B2 = R.B
        D0, D1, D2 = R.D
        for i, (cols, act) in enumerate(self.info["channels"]):
            w, z = act.bandwidth_per_rev, act.damping
            p0 = nz + 6 * i
            pos, vel = slice(p0, p0 + 3), slice(p0 + 3, p0 + 6)
            ui = slice(3 * i, 3 * i + 3)
            I3 = np.eye(3)
            A[:, pos, vel] = I3
            A[:, vel, pos] = -(w**2) * I3
            A[:, vel, vel] = -2 * z * w * I3
            B[:, vel, ui] = w**2 * DEG * I3
            # rotor driven by the actuator's angle, rate and acceleration (rad)
            A[:, :nz, pos] += B0[:, :, cols] - w**2 * B2[:, :, cols]
            A[:, :nz, vel] += B1[:, :, cols] - 2 * z * w * B2[:, :, cols]
            B[:, :nz, ui] += w**2 * DEG * B2[:, :, cols]
            C[:, :, pos] += D0[:, :, cols] - w**2 * D2[:, :, cols]
            C[:, :, vel] += D1[:, :, cols] - 2 * z * w * D2[:, :, cols]
            D[:, :, ui] += w**2 * DEG * D2[:, :, cols]
        Ba = np.zeros((T, n, 3))
        Ba[:, :nz] = R.B_alpha * DEG
        return PlantMatrices(R.psi, A, B, Ba, C, D, R.D_alpha * DEG)

    def permutation(self) -> np.ndarray:
        """Blade permutation of the plant state, (n,) indices (the rotor part of
        :meth:`hhc.models.ltp.LTPRotor.blade_permutation`; the actuator states, fixed-frame,
        stay)."""
        p = self.rotor.blade_permutation()
        return np.concatenate([p, np.arange(self.n_rotor_states, self.n_states)])

    def actuator_tmatrix(self) -> np.ndarray:
        """Steady-state N/rev response of the continuous actuators.

        Returns
        -------
        numpy.ndarray, shape (2m, 2m)
            Position harmonics [deg] per command harmonic [deg], one block
            [[g_r, g_i], [-g_i, g_r]] per channel with g = w^2 / (w^2 - N^2 + 2 j zeta w N).
        """
        N = self.harmonic
        g = np.empty(self.n_inputs, dtype=complex)
        for grp in self.groups:
            a = grp.actuator
            w, z = a.bandwidth_per_rev, a.damping
            g[list(grp.index)] = w**2 / (w**2 - N**2 + 2j * z * w * N)
        return tmatrix_from_response(np.diag(g))

    def tmatrix(self, harmonic: int | None = None, *, g_units: bool = True) -> np.ndarray:
        """Continuous-time N/rev T-matrix of the periodic plant.

        The periodic rotor's harmonic-balance T (:func:`hhc.models.periodic.periodic_tmatrix`)
        behind the actuators' N/rev response: the actuators are time-invariant, so an N/rev
        command gives an exactly N/rev blade-angle input.  Its 2x2 blocks need not have the
        rotation form of an LTI T (module docstring of :mod:`hhc.models.periodic`).

        Parameters
        ----------
        harmonic : int, optional
            Must be N (the default).
        g_units : bool
            Hub loads divided by the 1 g reference (default), else coefficients.

        Returns
        -------
        numpy.ndarray, shape (2p, 2m)
            z = z0 + T u with u the command harmonics [deg] (docs/conventions.md).
        """
        n = self.harmonic if harmonic is None else harmonic
        if n != self.harmonic:
            raise InputError(f"harmonic = {harmonic!r}: the plant's T is defined at N/rev only")
        Tr = periodic_tmatrix(self.rotor.system, harmonic=n)  # (6, 2 n_u) per degree
        cols = np.concatenate([np.r_[2 * c.start : 2 * c.stop] for c, _ in self.info["channels"]])
        T = Tr[:, cols] @ self.actuator_tmatrix()
        if g_units:
            T = T / np.repeat(self.g_reference, 2)[:, None]
        return T


def make_periodic_plant(
    rotor_or_model,
    flight: FlightCondition | None = None,
    *,
    actuators: str = "both",
    swashplate: Actuator = SWASHPLATE_DEFAULT,
    servoflap: Actuator = SERVOFLAP_DEFAULT,
    flaps=None,
    inflow: str = "dynamic",
) -> PeriodicPlant:
    """Build a :class:`PeriodicPlant`; arguments as :func:`hhc.core.plant.make_plant`.

    Parameters
    ----------
    rotor_or_model : str, RotorProperties, RotorStructure or RotorModel
        The rotor (a :class:`~hhc.models.RotorModel` supplies its structure, flight
        condition, flaps and inflow model).
    flight : FlightCondition, optional
        Flight condition (default hover; ignored for a RotorModel).
    actuators : {"swashplate", "servoflap", "both"}
    swashplate, servoflap : Actuator
        Actuator settings (bandwidth per rev, damping, blade-frame limit, trim).
    flaps : list of (inner, outer) r/R spans, optional
    inflow : {"dynamic", "quasi-static", "off"}

    Returns
    -------
    PeriodicPlant
    """
    lti = make_plant(
        rotor_or_model,
        flight,
        actuators=actuators,
        swashplate=swashplate,
        servoflap=servoflap,
        flaps=flaps,
        inflow=inflow,
    )
    model = lti.model
    file_spans = tuple(tuple(f.span) for f in model.structure.props.servoflaps)
    spans = None if tuple(map(tuple, model.flaps)) == file_spans else model.flaps
    rotor = ltp_rotor(model.structure, model.flight, flaps=spans, inflow=model.inflow_model)
    # the LTI plant's actuator channels, in its input order: (rotor input columns, actuator)
    channels = []
    for g in lti.groups:
        if g.name == "swashplate":
            cols = slice(0, 3)
        else:
            k = 1 if g.name == "servoflap" else int(g.name.removeprefix("servoflap"))
            cols = slice(3 * k, 3 * k + 3)
        channels.append((cols, g.actuator))
    nz = rotor.n_states
    names = list(rotor.state_names)
    for g in lti.groups:
        names += [f"{x}_pos" for x in g.inputs] + [f"{x}_rate" for x in g.inputs]
    n, m = len(names), lti.n_inputs
    C_pos = np.zeros((m, n))
    for i in range(len(channels)):
        C_pos[3 * i : 3 * i + 3, nz + 6 * i : nz + 6 * i + 3] = np.eye(3) / DEG
    return PeriodicPlant(
        rotor=rotor,
        lti=lti,
        C_pos=C_pos,
        state_names=tuple(names),
        info={
            "actuators": actuators,
            "blocks": [("rotor", nz), ("actuators", n - nz)],
            "channels": tuple(channels),
        },
    )


# ---------------------------------------------------------------------------------------------
# exact sampled discretization
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PeriodicDiscretePlant(DiscretePlant):
    """Exact sampled periodic plant: per-step maps and the lifted per-revolution maps.

    All :class:`~hhc.core.discrete.DiscretePlant` fields have their meaning there, with ``G_air``
    and ``D_air`` per step as before; ``Phi`` and ``Gamma`` hold the first step's maps only
    (the actuator block, the only part the actuator-position map ``C_pos`` reads, is the same
    at every step).  :meth:`continuous_commands` swaps the ``*_cmd`` maps in.

    Attributes
    ----------
    Phi_j, Gamma_j : numpy.ndarray
        Per-step maps, (K, n, n) and (K, n, m).
    C_j, D_j : numpy.ndarray
        Sampled output matrices, (K, p, n) and (K, p, m).
    G_cmd : numpy.ndarray, shape (K, n, 2m), or None
        State increment of step j per command harmonic for a continuous (not held) sinusoidal
        command, if computed.
    L_cmd, H_cmd, Hpos_cmd, Z_cmd : numpy.ndarray or None
        Its lifted maps: next start state (n, 2m), output samples (K, p, 2m), position samples
        (K, m, 2m) and N/rev harmonics of the output samples (2p, 2m).
    maps_info : dict
        Sub-steps, Fourier samples, error estimate and tolerance of the maps.
    """

    time_invariant: ClassVar[bool] = False

    Phi_j: np.ndarray = None
    Gamma_j: np.ndarray = None
    C_j: np.ndarray = None
    D_j: np.ndarray = None
    G_cmd: np.ndarray | None = None
    L_cmd: np.ndarray | None = None
    Z_cmd: np.ndarray | None = None
    H_cmd: np.ndarray | None = None
    Hpos_cmd: np.ndarray | None = None
    maps_info: dict = field(default_factory=dict, repr=False)

    @property
    def commands(self) -> str:
        """``"zoh"`` (held commands, as a digital controller outputs) or ``"continuous"``."""
        return self.maps_info.get("commands", "zoh")

    def step_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(Phi_j, Gamma_j, C_j, D_j) per step j, for sampled (LQG) simulation."""
        if self.commands != "zoh":
            raise InputError(
                "a plant with continuous sinusoidal commands runs harmonic controllers only"
            )
        return self.Phi_j, self.Gamma_j, self.C_j, self.D_j

    def continuous_commands(self) -> PeriodicDiscretePlant:
        """The same plant with the N/rev command harmonics applied as continuous sinusoids
        instead of held samples (for harmonic controllers and open-loop inputs; a check of
        the sampled loop against the continuous-time periodic T).  Needs
        ``exact_commands=True`` in :func:`discretize_periodic`."""
        if self.L_cmd is None:
            raise InputError(
                "continuous_commands() needs discretize_periodic(..., exact_commands=True)"
            )
        return dataclasses.replace(
            self,
            L_u=self.L_cmd,
            H_u=self.H_cmd,
            Hpos_u=self.Hpos_cmd,
            Z_u=self.Z_cmd,
            maps_info={**self.maps_info, "commands": "continuous"},
        )

    def frequency_response(self, omega_per_rev, *, g_units: bool = False) -> np.ndarray:
        """Not defined for a periodic plant: always raises.

        Parameters
        ----------
        omega_per_rev : array_like
            Frequencies (ignored).
        g_units : bool
            Ignored.

        Raises
        ------
        InputError
            Always: a sinusoid comes out at several harmonics (use :meth:`tmatrix`).
        """
        raise InputError(
            "a periodic plant has no frequency response (a sinusoid comes out at several "
            "harmonics); use tmatrix() for the N/rev T-matrix or steady_harmonics()"
        )

    def tmatrix(
        self, harmonic: int | None = None, *, g_units: bool = True, hold: str = "zoh"
    ) -> np.ndarray:
        """Steady-state N/rev T-matrix the sampled loop realizes.

        Parameters
        ----------
        harmonic : int, optional
            Must be N (the default): the lifted maps are N/rev.
        g_units : bool
            Hub loads divided by the 1 g reference (default), else coefficients.
        hold : {"zoh", "exact"}
            Commands held by the zero-order hold (what :func:`hhc.core.simulation.simulate`
            applies) or continuous sinusoids (needs ``exact_commands=True`` in
            :func:`discretize_periodic`).

        Returns
        -------
        numpy.ndarray, shape (2p, 2m)
            z = z0 + T u from the N/rev command harmonics u [deg] to the N/rev harmonics z of
            the output samples, (I - Phi_rev)^-1 through the lifted maps.
        """
        n = self.plant.harmonic if harmonic is None else harmonic
        if n != self.plant.harmonic:
            raise InputError(f"harmonic = {harmonic!r}: the lifted maps are N/rev only")
        if hold == "zoh":
            L, Z = self.L_u, self.Z_u
        elif hold == "exact":
            if self.L_cmd is None:
                raise InputError('hold="exact" needs discretize_periodic(..., exact_commands=True)')
            L, Z = self.L_cmd, self.Z_cmd
        else:
            raise InputError(f'hold = {hold!r}; allowed: "zoh", "exact"')
        nx = self.Phi_rev.shape[0]
        T = self.Z_x @ np.linalg.solve(np.eye(nx) - self.Phi_rev, L) + Z
        if g_units:
            T = T / np.repeat(self.plant.g_reference, 2)[:, None]
        return T


def discretize_periodic(
    pplant: PeriodicPlant,
    steps_per_rev: int = defaults.STEPS_PER_REV,
    *,
    tol: float = 1e-10,
    exact_commands: bool = False,
    symmetry: bool = True,
) -> PeriodicDiscretePlant:
    """Exact sampled discretization of a :class:`PeriodicPlant` at K steps per revolution.

    Parameters
    ----------
    pplant : PeriodicPlant
    steps_per_rev : int
        K > 2 (N + 1), as for :func:`hhc.core.discrete.discretize`.
    tol : float
        Relative accuracy of every per-step map (:func:`hhc.models.ltp.transition_maps`).
    exact_commands : bool
        Also compute the maps of continuous sinusoidal commands (``G_cmd``, ``L_cmd``, for
        ``tmatrix(hold="exact")`` and :meth:`PeriodicDiscretePlant.continuous_commands`).
    symmetry : bool
        Use the blade symmetry (integrate 1/N of the Fourier samples, the rest by
        permutation); ``False`` integrates them all (a check).

    Returns
    -------
    PeriodicDiscretePlant

    Raises
    ------
    InputError
        If the periodic plant is unstable (a Floquet multiplier on or outside the unit
        circle).
    """
    if not isinstance(pplant, PeriodicPlant):
        raise InputError("discretize_periodic needs a PeriodicPlant (make_periodic_plant)")
    N = pplant.harmonic
    if not isinstance(steps_per_rev, int | np.integer) or steps_per_rev <= 2 * (N + 1):
        raise InputError(
            f"steps_per_rev = {steps_per_rev!r} must be an integer > {2 * (N + 1)} "
            f"(to resolve the {N + 1}/rev blade-frame content)"
        )
    K = int(steps_per_rev)
    h = 2 * math.pi / K
    n, m, p = pplant.n_states, pplant.n_inputs, 3
    ncmd = 2 * m if exact_commands else 0
    # per-step transition maps (n x (n + m + 2 + ncmd)), their output and position rows, and
    # the integrator's stages (a factor 4), besides the lifted maps of the LTI case
    per_step = n * (n + m + 2 + ncmd) + (p + m) * (n + 2 * m + 6)
    check_memory(
        8.0 * 4 * K * per_step,
        f"the per-step maps of the periodic plant at {K} steps per revolution ({n} states)",
        "use fewer steps per revolution (the default is 64)",
    )

    def generator(psi):
        M = pplant.matrices(psi)
        c, s = np.cos(N * M.psi)[:, None, None], np.sin(N * M.psi)[:, None, None]
        blocks = [M.A, M.B, M.B_alpha * c, M.B_alpha * s]
        if exact_commands:
            cmd = np.empty((M.psi.size, n, 2 * m))
            cmd[:, :, 0::2], cmd[:, :, 1::2] = M.B * c, M.B * s
            blocks.append(cmd)
        return np.concatenate(blocks, axis=2)

    tm = transition_maps(
        generator,
        n,
        K,
        permutation=pplant.permutation() if symmetry else None,
        symmetry=pplant.n_blades,
        tol=tol,
    )
    Phi_j = tm.Phi
    Gamma_j = tm.Gamma[:, :, :m]
    G_air = np.empty((K, n, 6))
    G_air[:, :, 0::2] = tm.Gamma[:, :, m : m + 3]
    G_air[:, :, 1::2] = tm.Gamma[:, :, m + 3 : m + 6]
    G_cmd = tm.Gamma[:, :, m + 6 :] if exact_commands else None
    psi = h * np.arange(K)
    Ms = pplant.matrices(psi)
    C_j, D_j = Ms.C, Ms.D
    cosN, sinN = np.cos(N * psi), np.sin(N * psi)
    D_air = np.empty((K, p, 6))
    D_air[:, :, 0::2] = Ms.D_alpha * cosN[:, None, None]
    D_air[:, :, 1::2] = Ms.D_alpha * sinN[:, None, None]
    S = np.zeros((K, m, 2 * m))
    idx = np.arange(m)
    S[:, idx, 2 * idx] = cosN[:, None]
    S[:, idx, 2 * idx + 1] = sinN[:, None]
    # lifting over one revolution (as hhc.core.discrete.discretize, with per-step maps)
    O = np.empty((K, p, n))
    O_pos = np.empty((K, m, n))
    H_u = np.empty((K, p, 2 * m))
    H_air = np.empty((K, p, 6))
    Hpos_u = np.empty((K, m, 2 * m))
    Hpos_air = np.empty((K, m, 6))
    Px, Pu, Pa = np.eye(n), np.zeros((n, 2 * m)), np.zeros((n, 6))
    Pc = np.zeros((n, ncmd))
    H_cmd = np.empty((K, p, ncmd))
    Hpos_cmd = np.empty((K, m, ncmd))
    Cp = pplant.C_pos
    for j in range(K):
        O[j], O_pos[j] = C_j[j] @ Px, Cp @ Px
        H_u[j] = C_j[j] @ Pu + D_j[j] @ S[j]
        if exact_commands:  # the command's value at a sample is the held one
            H_cmd[j] = C_j[j] @ Pc + D_j[j] @ S[j]
            Hpos_cmd[j] = Cp @ Pc
        H_air[j] = C_j[j] @ Pa + D_air[j]
        Hpos_u[j], Hpos_air[j] = Cp @ Pu, Cp @ Pa
        Px = Phi_j[j] @ Px
        Pu = Phi_j[j] @ Pu + Gamma_j[j] @ S[j]
        Pa = Phi_j[j] @ Pa + G_air[j]
        if exact_commands:
            Pc = Phi_j[j] @ Pc + G_cmd[j]
    rho = float(np.abs(np.linalg.eigvals(Px)).max())
    if not rho < 1.0:
        raise ModelError(
            f"the periodic plant is unstable (largest Floquet multiplier modulus {rho:.4g}); "
            "check the rotor file and flight condition"
        )
    nz = pplant.n_rotor_states
    act = np.arange(nz, n)
    O_pos[:, :, :nz] = 0.0  # positions depend on the actuator states only (round-off removed)
    an = analyzer_matrix(p, N, K)
    return PeriodicDiscretePlant(
        plant=pplant,
        steps_per_rev=K,
        Phi=Phi_j[0],
        Gamma=Gamma_j[0],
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
        analyzer=an,
        actuator_states=act,
        Z_x=an @ O.reshape(K * p, n),
        Z_u=an @ H_u.reshape(K * p, 2 * m),
        Z_air=an @ H_air.reshape(K * p, 6),
        Phi_j=Phi_j,
        Gamma_j=Gamma_j,
        C_j=C_j,
        D_j=D_j,
        G_cmd=G_cmd,
        L_cmd=Pc if exact_commands else None,
        Z_cmd=an @ H_cmd.reshape(K * p, ncmd) if exact_commands else None,
        H_cmd=H_cmd if exact_commands else None,
        Hpos_cmd=Hpos_cmd if exact_commands else None,
        maps_info={
            "tol": tol,
            "substeps": tm.substeps,
            "n_samples": tm.n_samples,
            "error_estimate": tm.error_estimate,
            "fourier_tail": tm.fourier_tail,
            "floquet_spectral_radius": rho,
        },
    )


# ---------------------------------------------------------------------------------------------
# steady state, harmonics and blade outputs
# ---------------------------------------------------------------------------------------------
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
    continuous = getattr(dp, "commands", "zoh") == "continuous"
    X = np.empty((K, n))
    for j in range(K):
        X[j] = x
        du = dp.G_cmd[j] @ u if continuous else Gam[j] @ (dp.S[j] @ u)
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
    g_units: bool = True,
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
    g_units : bool
        Divide by the g reference (else coefficients).

    Returns
    -------
    dict
        ``harmonics`` (H,) ints and ``coefficients`` (H, 6): interleaved [CT_kc, CT_ks, CM_kc,
        CM_ks, CL_kc, CL_ks] per harmonic k (for k = 0 the mean and 0), ``samples`` (K, 3).
    """
    pl = dp.plant
    K = dp.steps_per_rev
    hs = list(range(0, 2 * pl.harmonic + 1)) if harmonics is None else [int(k) for k in harmonics]
    X, u, a = _steady_states(dp, u, airload)
    _, _, C, D = _step_arrays(dp)
    Y = np.einsum("jpn,jn->jp", C, X) + np.einsum("jpm,jmk,k->jp", D, dp.S, u)
    Y += np.einsum("jpk,k->jp", dp.D_air, a)
    if g_units:
        Y = Y / pl.g_reference[None, :]
    coef = np.array([per_revolution_harmonics(Y, k, K)[0] for k in hs])
    return {"harmonics": np.array(hs), "coefficients": coef, "samples": Y}


def output_harmonics(result: SimulationResult, harmonics=None, *, g_units: bool = True) -> dict:
    """Per-revolution harmonics of the simulated (sampled) hub loads.

    Parameters
    ----------
    result : SimulationResult
    harmonics : sequence of int, optional
        Harmonics in [0, K/2) (default 0..2N).
    g_units : bool
        Divide by the g reference.

    Returns
    -------
    dict
        ``harmonics`` (H,) and ``coefficients`` (R, H, 6): per revolution and harmonic k the
        interleaved [CT_kc, CT_ks, CM_kc, CM_ks, CL_kc, CL_ks] (k = 0: mean and 0).
    """
    pl = result.plant
    K = result.steps_per_rev
    hs = list(range(0, 2 * pl.harmonic + 1)) if harmonics is None else [int(k) for k in harmonics]
    Y = result.outputs / (pl.g_reference[None, :] if g_units else 1.0)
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
    if not isinstance(dp, PeriodicDiscretePlant):
        raise InputError("steady_blade_outputs needs a PeriodicDiscretePlant")
    pl = dp.plant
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
