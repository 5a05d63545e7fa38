"""Exact discretization of a plant (LTI or periodic) and its per-revolution lifted maps.

Discretization (exact, psi-time, K = ``steps_per_rev`` steps of h = 2 pi / K per revolution) of
an LTI :class:`~hhc.core.plant.Plant` (a periodic plant's per-step maps come from
:func:`hhc.models.ltp.transition_maps` instead, see :func:`discretize`):

* plant: x+ = Phi x + Gamma v with Phi = expm(A h) and Gamma = int_0^h expm(A s) ds B from one
  augmented matrix exponential (:func:`zoh`); commands v are held constant over a step
  (**zero-order hold**, what a digital controller outputs);
* disturbances: the airload sinusoid is integrated exactly over each step (Van Loan's augmented
  exponential with the N/rev generator, complex form), so an N/rev disturbance carries none of
  the amplitude/phase error of a ZOH or FOH approximation; hub-load disturbances add to the
  sampled outputs at the sample instants.

The lifted maps take the state at the start of a revolution and that revolution's command
harmonics / disturbance coefficients to the next start state, to the K output samples, to the
actuator positions and to the N/rev harmonics of the outputs (:func:`lifted_maps`, the same for
both kinds of plant); :func:`hhc.core.simulation.simulate` advances a harmonic controller's loop
one revolution per step with them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np
import scipy.linalg

from hhc import defaults
from hhc._limits import check_memory
from hhc.conventions import harmonic_vector_names, tmatrix_from_response
from hhc.core.harmonics import analyzer_matrix
from hhc.core.periodic import PeriodicPlant
from hhc.core.plant import (
    SAMPLED_PLANT_NAME,
    Plant,
    output_scale,
    resolve_units,
    response_data,
    time_rate,
)
from hhc.errors import InputError, ModelError
from hhc.models.ltp import SharedBlock, transition_maps

if TYPE_CHECKING:
    import control

__all__ = [
    "DiscretePlant",
    "PeriodicDiscretePlant",
    "discretize",
    "lifted_bytes",
    "lifted_maps",
    "shared_block",
    "zoh",
]


@dataclass(frozen=True)
class DiscretePlant:
    """Exact one-step and one-revolution maps of a plant at K steps per revolution.

    Build it with :func:`discretize`.  Step ``j`` runs from ``psi_j = j h`` to ``(j + 1) h``,
    ``h = 2 pi / K``; n states, m commands (degrees), p = 3 hub loads [CT, CM, CL] in
    coefficient ("raw") units unless stated.  A command harmonic vector is the interleaved
    N/rev ``[x1_Nc, x1_Ns, ...]`` (2m,) in degrees; an airload coefficient vector is
    ``[a0_c, a0_s, ac_c, ac_s, as_c, as_s]`` (6,) of the angle-of-attack disturbance alpha_0,
    alpha_c, alpha_s in degrees.

    Parameters
    ----------
    plant : Plant or PeriodicPlant
        The continuous plant.
    steps_per_rev : int
        K, samples (and held command steps) per revolution.
    Phi : numpy.ndarray, shape (n, n)
        One-step state transition ``expm(A h)``.
    Gamma : numpy.ndarray, shape (n, m)
        One-step zero-order-hold input matrix.
    G_air : numpy.ndarray, shape (K, n, 6)
        Airload coefficient vector -> state increment over step j (exact sinusoid).
    D_air : numpy.ndarray, shape (K, p, 6)
        Airload coefficient vector -> output at sample j.
    S : numpy.ndarray, shape (K, m, 2m)
        Command harmonic vector -> held command at step j.
    Phi_rev : numpy.ndarray, shape (n, n)
        Start state of a revolution -> start state of the next.
    L_u : numpy.ndarray, shape (n, 2m)
        The revolution's command harmonics -> next start state.
    L_air : numpy.ndarray, shape (n, 6)
        The revolution's airload coefficients -> next start state.
    O : numpy.ndarray, shape (K, p, n)
        Start state -> output sample j.
    H_u : numpy.ndarray, shape (K, p, 2m)
        Command harmonics -> output sample j.
    H_air : numpy.ndarray, shape (K, p, 6)
        Airload coefficients -> output sample j.
    O_pos : numpy.ndarray, shape (K, m, n)
        Start state -> actuator positions [deg] at sample j (rotor columns zero).
    Hpos_u : numpy.ndarray, shape (K, m, 2m)
        Command harmonics -> actuator positions [deg] at sample j.
    Hpos_air : numpy.ndarray, shape (K, m, 6)
        Airload coefficients -> actuator positions at sample j (zero up to round-off: the
        actuators are not driven by the rotor).
    analyzer : numpy.ndarray, shape (2p, K p)
        One revolution of samples (K, p), flattened -> N/rev harmonic vector (raw units).
    actuator_states : numpy.ndarray of int
        Indices of the actuator states (the positions depend on these only).
    Z_x : numpy.ndarray, shape (2p, n)
        Start state -> the revolution's N/rev output harmonics (``analyzer`` composed with
        ``O``; raw coefficient units).
    Z_u : numpy.ndarray, shape (2p, 2m)
        Command harmonics -> N/rev output harmonics (raw units).
    Z_air : numpy.ndarray, shape (2p, 6)
        Airload coefficients -> N/rev output harmonics (raw units).
    """

    #: the step maps are the same at every step (a periodic plant's are not)
    time_invariant: ClassVar[bool] = True

    plant: Plant | PeriodicPlant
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

    def step_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The per-step matrices ``(Phi, Gamma, C, D)`` of steps ``j = 0..K-1``.

        Returns
        -------
        tuple of numpy.ndarray
            Each of shape ``(K, ...)``: the same matrices at every step for an LTI plant
            (read-only broadcast views); a periodic plant has its own per step.
        """
        K, pl = self.steps_per_rev, self.plant
        assert isinstance(pl, Plant)  # a periodic plant's discretization has its own method
        Phi, Gamma, C, D = (
            np.broadcast_to(M, (K, *M.shape)) for M in (self.Phi, self.Gamma, pl.C, pl.D)
        )
        return Phi, Gamma, C, D

    @property
    def dt(self) -> float:
        return 2.0 * math.pi / self.steps_per_rev

    def frequency_response(
        self, omega_per_rev, *, units: str = "g", g_units: bool | None = None
    ) -> control.FrequencyResponseData:
        """Exact sampled-data response C (zI - Phi)^-1 Gamma + D, z = e^{j omega h}: the steady
        state of the samples under a sampled, zero-order-held sinusoid, python-control's form.

        The same numbers as ``control.frequency_response(self.state_space(units=units),
        omega_per_rev)``.

        Parameters
        ----------
        omega_per_rev : array_like, shape (F,)
            Normalized frequencies omega/Omega (per rev), finite and >= 0; sorted increasing,
            as python-control does.
        units : {"g", "coefficient"}, optional
            Hub loads in g units (default: CT / C_T0, CM and CL / (e C_T0),
            :attr:`Plant.g_reference`) or as coefficients.
        g_units : bool, optional
            Deprecated spelling of ``units``; warns.

        Returns
        -------
        control.FrequencyResponseData
            Discrete (``dt`` = one sample in psi), ``frdata`` of shape (p, m, F); signals named
            as :meth:`state_space`'s.  Version 0.1.0 returned an (F, p, m) array in
            coefficients.

        Raises
        ------
        InputError
            For a periodic plant: a sinusoid comes out at several harmonics (use
            :meth:`tmatrix`); for a negative or non-finite frequency or unknown ``units``.
        """
        units = resolve_units(units, g_units, "DiscretePlant.frequency_response")
        w = np.sort(np.atleast_1d(np.asarray(omega_per_rev, dtype=float)))
        G = self.response(w, units=units)
        return response_data(G, w, self.plant, name=SAMPLED_PLANT_NAME, dt=self.dt)

    def response(self, omega_per_rev, *, units: str) -> np.ndarray:
        """(F, p, m) complex sampled-data response per degree in ``units``, in the order
        given: the array form of :meth:`frequency_response`, for computations.

        Parameters
        ----------
        omega_per_rev : array_like, shape (F,)
            Normalized frequencies omega/Omega (per rev), finite and >= 0.
        units : {"g", "coefficient"}
            Hub-load units (no default: callers state them).

        Returns
        -------
        numpy.ndarray, complex, shape (F, p, m)

        Raises
        ------
        InputError
            As :meth:`frequency_response`.
        """
        pl = self.plant
        if not isinstance(pl, Plant):
            raise InputError(
                "a periodic plant has no frequency response (a sinusoid comes out at several "
                "harmonics); use tmatrix() for the N/rev T-matrix or steady_harmonics()"
            )
        w = np.atleast_1d(np.asarray(omega_per_rev, dtype=float))
        if w.ndim != 1 or np.any(~np.isfinite(w)) or np.any(w < 0):
            raise InputError("omega_per_rev must be a 1-D sequence of finite frequencies >= 0")
        output_scale(pl, units)  # checks units
        z = np.exp(1j * w * self.dt)
        n = self.Phi.shape[0]
        X = np.linalg.solve(z[:, None, None] * np.eye(n)[None] - self.Phi[None], self.Gamma[None])
        G = np.einsum("pn,fnm->fpm", pl.C, X) + pl.D[None]
        return G / pl.g_reference[None, :, None] if units == "g" else G

    def tmatrix(
        self, harmonic: int | None = None, *, units: str = "g", g_units: bool | None = None
    ) -> np.ndarray:
        """The T-matrix the sampled simulation realizes exactly (ZOH commands, sampled
        outputs); it tends to :meth:`Plant.tmatrix` as steps_per_rev grows (the hold's
        half-step lag is N pi / K rad).

        Parameters
        ----------
        harmonic : int, optional
            Fixed-frame harmonic N (per rev); default the plant's blade-passage harmonic.
        units : {"g", "coefficient"}, optional
            Hub loads in g units (default: CT / C_T0, CM and CL / (e C_T0)) or coefficients.
        g_units : bool, optional
            Deprecated spelling of ``units``; warns.

        Returns
        -------
        numpy.ndarray, shape (6, 2m)
            Rows ``[CT_Nc, CT_Ns, CM_Nc, ...]``, columns the interleaved command harmonics, per
            degree.
        """
        units = resolve_units(units, g_units, "DiscretePlant.tmatrix")
        n = self.plant.harmonic if harmonic is None else harmonic
        G = self.response([float(n)], units=units)[0]
        return tmatrix_from_response(G)

    def state_space(self, *, units: str = "g", time: str = "psi", name: str = SAMPLED_PLANT_NAME):
        """The exact zero-order-hold plant as a discrete ``control.StateSpace``.

        ``x+ = Phi x + Gamma v``, ``y = C x + D v`` with the held commands ``v`` [deg] as inputs
        (:attr:`Plant.input_names`) and the sampled hub loads as outputs (``CT, CM, CL``):
        closed in python-control with a controller of the same sample time it reproduces
        :func:`hhc.core.simulation.simulate` sample by sample.

        Parameters
        ----------
        units : {"g", "coefficient"}, optional
            ``"g"`` (default, what the controllers measure) or ``"coefficient"``.
        time : str, optional
            Sample time ``dt`` in ``"psi"`` (2 pi / K rad of azimuth) or ``"s"`` (seconds).
        name : str, optional
            The system's name (default ``"plant_zoh"``, distinct from the continuous
            :meth:`Plant.state_space`'s ``"plant"``).

        Returns
        -------
        control.StateSpace
            Discrete, ``dt`` = one sample.

        Raises
        ------
        InputError
            For a periodic plant (not LTI at the sample rate: use :meth:`harmonic_state_space`)
            or an unknown ``units`` / ``time``.
        """
        import control

        pl = self.plant
        if not isinstance(pl, Plant):
            raise InputError(
                "a periodic plant is not time-invariant at the sample rate; use "
                "harmonic_state_space() (one revolution per sample) instead"
            )
        scale = output_scale(pl, units)
        return control.ss(
            self.Phi,
            self.Gamma,
            pl.C * scale[:, None],
            pl.D * scale[:, None],
            dt=self.dt / time_rate(pl, time),
            inputs=list(pl.input_names),
            outputs=list(pl.output_names),
            states=list(pl.state_names),
            name=name,
        )

    def harmonic_state_space(self, *, time: str = "psi", name: str = "plant_harmonics"):
        """The plant seen by a harmonic controller: one sample per revolution, exactly.

        ``x_{r+1} = Phi_rev x_r + L_u u_r``, ``z_r = G^-1 (Z_x x_r + Z_u u_r)``: the state at
        the start of revolution ``r`` under the N/rev command harmonics ``u_r`` held over it
        (inputs ``theta_0_Nc, theta_0_Ns, ...`` [deg]) to the revolution's measured N/rev
        hub-load harmonics (outputs ``CT_Nc, CT_Ns, ...`` in g units), as
        :func:`hhc.core.simulation.simulate` advances a harmonic controller.  Exact for the LTI
        and the periodic plant alike.

        Parameters
        ----------
        time : str, optional
            Sample time ``dt`` in ``"psi"`` (2 pi per revolution) or ``"s"`` (seconds).
        name : str, optional
            The system's name.

        Returns
        -------
        control.StateSpace
            Discrete, ``dt`` = one revolution.
        """
        import control

        pl = self.plant
        scale = np.repeat(output_scale(pl, "g"), 2)
        N = pl.harmonic
        return control.ss(
            self.Phi_rev,
            self.L_u,
            self.Z_x * scale[:, None],
            self.Z_u * scale[:, None],
            dt=2.0 * math.pi / time_rate(pl, time),
            inputs=harmonic_vector_names(list(pl.input_names), N),
            outputs=harmonic_vector_names(list(pl.output_names), N),
            name=name,
        )

    def position_map(self) -> np.ndarray:
        """Steady-state N/rev actuator-position harmonics per N/rev command harmonic, (2m, 2m).

        ``v = P u``: a zero-order-held N/rev command (interleaved harmonic vector ``u``, deg)
        makes the sampled actuator positions settle to N/rev sinusoids with harmonic vector
        ``v`` (deg), exactly at the samples: ``P`` is the T-matrix block form of
        ``C_pos (zI - Phi)^-1 Gamma`` at ``z = exp(j N h)``, one gain-and-lag block per MBC
        channel (actuator dynamics and the hold's lag).
        """
        pl = self.plant
        zN = np.exp(1j * pl.harmonic * self.dt)
        n = self.Phi.shape[0]
        G = pl.C_pos @ np.linalg.solve(zN * np.eye(n) - self.Phi, self.Gamma)
        return tmatrix_from_response(G)


def zoh(A, B, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretization of x' = A x + B v over a step h.

    Parameters
    ----------
    A : array_like, shape (n, n)
        System matrix (per unit of the time variable, here psi).
    B : array_like, shape (n, m)
        Input matrix.
    h : float
        Step (rad of azimuth for psi-time systems).

    Returns
    -------
    Phi, Gamma : numpy.ndarray
        ``expm(A h)`` and ``int_0^h expm(A s) ds B``, from one augmented exponential
        ``expm([[A, B], [0, 0]] h)``.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = scipy.linalg.expm(M * h)
    return E[:n, :n], E[:n, n:]


def lifted_bytes(steps_per_rev: int, n_states: int, n_inputs: int, n_outputs: int) -> float:
    """Estimated memory of the per-sample lifted maps of a discretization [bytes].

    Outputs and actuator positions per sample, each a row over the states, the inputs' cos/sin
    pair and the six airload coefficients, with a factor 4 for the temporaries.

    Parameters
    ----------
    steps_per_rev : int
        K.
    n_states, n_inputs, n_outputs : int
        n, m and p of the plant.

    Returns
    -------
    float
    """
    row = n_states + 2 * n_inputs + 6
    return 8.0 * 4 * float(steps_per_rev) * (n_outputs + n_inputs) * row


@dataclass(frozen=True, kw_only=True)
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

    Phi_j: np.ndarray
    Gamma_j: np.ndarray
    C_j: np.ndarray
    D_j: np.ndarray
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
        ``exact_commands=True`` in :func:`discretize`."""
        L, H, Hp, Z = self.L_cmd, self.H_cmd, self.Hpos_cmd, self.Z_cmd
        if L is None or H is None or Hp is None or Z is None:
            raise InputError("continuous_commands() needs discretize(..., exact_commands=True)")
        return dataclasses.replace(
            self,
            L_u=L,
            H_u=H,
            Hpos_u=Hp,
            Z_u=Z,
            maps_info={**self.maps_info, "commands": "continuous"},
        )

    def tmatrix(
        self,
        harmonic: int | None = None,
        *,
        units: str = "g",
        g_units: bool | None = None,
        hold: str = "zoh",
    ) -> np.ndarray:
        """Steady-state N/rev T-matrix the sampled loop realizes.

        Parameters
        ----------
        harmonic : int, optional
            Must be N (the default): the lifted maps are N/rev.
        units : {"g", "coefficient"}, optional
            Hub loads divided by the 1 g reference (default) or coefficients.
        g_units : bool, optional
            Deprecated spelling of ``units``; warns.
        hold : {"zoh", "exact"}
            Commands held by the zero-order hold (what :func:`hhc.core.simulation.simulate`
            applies) or continuous sinusoids (needs ``exact_commands=True`` in
            :func:`discretize`).

        Returns
        -------
        numpy.ndarray, shape (2p, 2m)
            z = z0 + T u from the N/rev command harmonics u [deg] to the N/rev harmonics z of
            the output samples, (I - Phi_rev)^-1 through the lifted maps.
        """
        units = resolve_units(units, g_units, "PeriodicDiscretePlant.tmatrix")
        n = self.plant.harmonic if harmonic is None else harmonic
        if n != self.plant.harmonic:
            raise InputError(f"harmonic = {harmonic!r}: the lifted maps are N/rev only")
        if hold == "zoh":
            L, Z = self.L_u, self.Z_u
        elif hold == "exact":
            if self.L_cmd is None or self.Z_cmd is None:
                raise InputError('hold="exact" needs discretize(..., exact_commands=True)')
            L, Z = self.L_cmd, self.Z_cmd
        else:
            raise InputError(f'hold = {hold!r}; allowed: "zoh", "exact"')
        nx = self.Phi_rev.shape[0]
        T = self.Z_x @ np.linalg.solve(np.eye(nx) - self.Phi_rev, L) + Z
        if units == "g":
            T = T / np.repeat(self.plant.g_reference, 2)[:, None]
        return T


def discretize(
    plant: Plant | PeriodicPlant,
    steps_per_rev: int = defaults.STEPS_PER_REV,
    *,
    tol: float = 1e-10,
    exact_commands: bool = False,
    symmetry: bool = True,
    shared: SharedBlock | None = None,
) -> DiscretePlant:
    """Exact discretization and the per-revolution lifted maps of an LTI or a periodic plant.

    An LTI :class:`~hhc.core.plant.Plant` gives a :class:`DiscretePlant` (module docstring); a
    :class:`~hhc.core.periodic.PeriodicPlant` a :class:`PeriodicDiscretePlant`: per-step maps
    x_{j+1} = Phi_j x_j + Gamma_j v_j + G_air_j a (commands v zero-order held, the N/rev
    airload sinusoid integrated exactly), samples y_j = C_j x_j + D_j v_j + D_air_j a, computed
    once per revolution to the tolerance ``tol`` (:func:`hhc.models.ltp.transition_maps`; the
    system is 2 pi / N-periodic in the fixed frame).  Both have the same lifted maps
    (:func:`lifted_maps`), so :func:`hhc.core.simulation.simulate` runs either unchanged.

    Parameters
    ----------
    plant : Plant or hhc.core.periodic.PeriodicPlant
        The continuous plant (psi time).
    steps_per_rev : int, optional
        Samples per revolution K > 2 (N + 1), so that the (N+1)/rev blade-frame content is
        resolved; the step is h = 2 pi / K rad of azimuth.
    tol : float, optional
        Periodic plant: relative accuracy of every per-step map (an LTI plant's maps are
        matrix exponentials, exact to round-off).
    exact_commands : bool, optional
        Periodic plant: also compute the maps of continuous sinusoidal commands (``G_cmd``,
        ``L_cmd``, for ``tmatrix(hold="exact")`` and
        :meth:`PeriodicDiscretePlant.continuous_commands`).
    symmetry : bool, optional
        Periodic plant: use the blade symmetry (integrate 1/N of the Fourier samples, the rest
        by permutation); ``False`` integrates them all (a check).
    shared : hhc.models.ltp.SharedBlock, optional
        Periodic plant: the part of the per-step maps it shares with other plants of the same
        rotor, flight condition and swashplate servo (:func:`shared_block`, e.g. the plants of
        a sweep over flap spans), computed by the first and kept; the maps equal the unshared
        ones to round-off.

    Returns
    -------
    DiscretePlant or PeriodicDiscretePlant

    Raises
    ------
    InputError
        If ``plant`` is neither kind of plant, ``steps_per_rev`` is not an integer > 2 (N + 1),
        or ``exact_commands`` is asked of an LTI plant.
    ModelError
        If a periodic plant is unstable (a Floquet multiplier on or outside the unit circle).
    """
    if not isinstance(plant, Plant | PeriodicPlant):
        raise InputError(f"plant must be a Plant or a PeriodicPlant; got {type(plant).__name__}")
    N = plant.harmonic
    if not isinstance(steps_per_rev, int | np.integer) or steps_per_rev <= 2 * (N + 1):
        raise InputError(
            f"steps_per_rev = {steps_per_rev!r} must be an integer > {2 * (N + 1)} "
            f"(to resolve the {N + 1}/rev blade-frame content)"
        )
    K = int(steps_per_rev)
    if isinstance(plant, PeriodicPlant):
        return _discretize_periodic(plant, K, tol, exact_commands, symmetry, shared)
    if exact_commands:
        raise InputError("exact_commands=True is for a PeriodicPlant (an LTI plant's are exact)")
    h = 2 * math.pi / K
    A, B, C = plant.A, plant.B, plant.C
    n, m = B.shape
    check_memory(
        lifted_bytes(K, n, m, C.shape[0]),
        f"the lifted maps of {K} steps per revolution ({n} states)",
        "use fewer steps per revolution (the default is 64)",
    )
    Phi, Gamma = zoh(A, B, h)
    # exact sinusoid integration: W = int_0^h e^{A(h-s)} B_alpha e^{jNs} ds (Van Loan)
    q = plant.B_alpha.shape[1]
    M = np.zeros((n + q, n + q), dtype=complex)
    M[:n, :n], M[:n, n:] = A, plant.B_alpha
    M[n:, n:] = 1j * N * np.eye(q)
    W = scipy.linalg.expm(M * h)[:n, n:]
    # a cos + b sin = Re{(a - j b) e^{jN psi}}  ->  contribution Re{W e} a + Im{W e} b
    rot = np.exp(1j * N * (h * np.arange(K)))  # e^{jN psi_j}
    Wj = W[None, :, :] * rot[:, None, None]
    G_air = np.empty((K, n, 2 * q))
    G_air[:, :, 0::2], G_air[:, :, 1::2] = Wj.real, Wj.imag

    def steps(M):
        return np.broadcast_to(M, (K, *M.shape))

    maps = lifted_maps(
        plant, steps(Phi), steps(Gamma), steps(C), steps(plant.D), G_air, plant.D_alpha
    )
    return DiscretePlant(plant=plant, steps_per_rev=K, Phi=Phi, Gamma=Gamma, **maps)


def lifted_maps(plant, Phi, Gamma, C, D, G_air, D_alpha, G_cmd=None) -> dict:
    """The per-revolution lifted maps of a plant from its per-step maps (LTI or periodic).

    Step j (j = 0..K-1, psi_j = 2 pi j / K) maps x_{j+1} = Phi_j x_j + Gamma_j v_j + G_air_j a
    with the held command v_j = S_j u of the revolution's N/rev command harmonics u and the
    airload coefficients a; the samples are y_j = C_j x_j + D_j v_j + D_air_j a.

    Parameters
    ----------
    plant : Plant or PeriodicPlant
        The continuous plant (for N, the actuator-position map ``C_pos`` and its state blocks).
    Phi, Gamma, C, D : numpy.ndarray
        Per-step maps, shapes (K, n, n), (K, n, m), (K, p, n), (K, p, m) (broadcast views of
        one matrix for an LTI plant).
    G_air : numpy.ndarray, shape (K, n, 6)
        Airload coefficients -> state increment of step j.
    D_alpha : numpy.ndarray, shape (p, 3) or (K, p, 3)
        Airload angle [deg] -> outputs at the samples.
    G_cmd : numpy.ndarray, shape (K, n, 2m), optional
        State increment of step j per command harmonic for continuous (not held) commands;
        gives the extra maps ``L_cmd``, ``H_cmd``, ``Hpos_cmd``, ``Z_cmd``.

    Returns
    -------
    dict
        The :class:`DiscretePlant` fields ``G_air, D_air, S, Phi_rev, L_u, L_air, O, H_u,
        H_air, O_pos, Hpos_u, Hpos_air, analyzer, actuator_states, Z_x, Z_u, Z_air`` (and the
        ``*_cmd`` maps with ``G_cmd``).
    """
    return _lifted_maps(plant, Phi, Gamma, C, D, G_air, D_alpha, G_cmd)[0]


def _lifted_maps(plant, Phi, Gamma, C, D, G_air, D_alpha, G_cmd=None, cols=None, kept=None):
    """:func:`lifted_maps`, and the columns ``cols`` of the recursion's samples that a plant
    with the same shared block (:func:`shared_block`) has too.

    The recursion P_{j+1} = Phi_j P_j + [0 | inc_j] runs column by column, so the columns of
    P that only the shared block reaches (its states, its commands' harmonics, the airload:
    rows outside the block are zero there, and the block's Phi_j, increments and output rows
    C_j are the same in every such plant) are those of the plant that seeded the block.
    With ``kept`` (what a seeding call returned) they are taken from it and only the other
    columns run here; with ``cols`` alone they are returned for keeping.

    Returns
    -------
    maps : dict
        As :func:`lifted_maps`.
    keep : tuple or None
        (cols, Y, Ypos, P_K) of the columns ``cols``: the output and position rows of the
        samples and the end state map; None without ``cols`` (or with ``kept``).
    """
    K, n, m = Gamma.shape
    p = C.shape[1]
    N = plant.harmonic
    psi = 2 * math.pi / K * np.arange(K)
    cosN, sinN = np.cos(N * psi), np.sin(N * psi)
    D_air = np.empty((K, p, 6))
    D_air[:, :, 0::2] = D_alpha * cosN[:, None, None]
    D_air[:, :, 1::2] = D_alpha * sinN[:, None, None]
    S = np.zeros((K, m, 2 * m))
    idx = np.arange(m)
    S[:, idx, 2 * idx] = cosN[:, None]
    S[:, idx, 2 * idx + 1] = sinN[:, None]
    cmd = G_cmd is not None
    ncmd = 2 * m if cmd else 0
    # the state at sample j as a map of the revolution's start state, commands, airload (and
    # continuous commands), P_j = [Px | Pu | Pa | Pc]: one recursion, then the sampled maps of
    # every step at once
    cu, ca, cc = n, n + 2 * m, n + 2 * m + 6
    # the input increments of a step; Gamma_j S_j is the interleave of Gamma_j cos, sin (S_j
    # has one entry per column: exact)
    inc = np.empty((K, n, cc + ncmd - n))
    inc[:, :, 0 : 2 * m : 2] = Gamma * cosN[:, None, None]
    inc[:, :, 1 : 2 * m : 2] = Gamma * sinN[:, None, None]
    inc[:, :, 2 * m : 2 * m + 6] = G_air
    if cmd:
        inc[:, :, 2 * m + 6 :] = G_cmd
    keep = None
    if kept is not None:
        # the shared columns are the seeding plant's: run the others only
        cS, Y_S, Ypos_S, PK_S = kept
        rest = np.setdiff1d(np.arange(cc + ncmd), cS)
        sr = rest[rest < n]  # the other states' columns, then the inputs' increments
        Pr = np.zeros((K + 1, n, rest.size))
        Pr[0, sr, np.arange(sr.size)] = 1.0
        inc_r = inc[:, :, rest[sr.size :] - n]
        for j in range(K):
            np.matmul(Phi[j], Pr[j], out=Pr[j + 1])
            Pr[j + 1, :, sr.size :] += inc_r[j]
        Y = np.empty((K, p, cc + ncmd))
        Ypos = np.empty((K, m, cc + ncmd))
        Y[:, :, cS], Y[:, :, rest] = Y_S, C @ Pr[:K]
        Ypos[:, :, cS], Ypos[:, :, rest] = Ypos_S, plant.C_pos @ Pr[:K]
        PK = np.empty((n, cc + ncmd))
        PK[:, cS], PK[:, rest] = PK_S, Pr[K]
    else:
        P = np.empty((K + 1, n, cc + ncmd))
        P[0] = 0.0
        P[0, :, :n] = np.eye(n)
        for j in range(K):
            np.matmul(Phi[j], P[j], out=P[j + 1])
            P[j + 1, :, n:] += inc[j]
        Y = C @ P[:K]  # (K, p, n + 2m + 6 + ncmd)
        Ypos = plant.C_pos @ P[:K]
        PK = P[K]
        if cols is not None:
            keep = (cols, Y[:, :, cols], Ypos[:, :, cols], PK[:, cols])
    DS = np.empty((K, p, 2 * m))
    DS[:, :, 0::2] = D * cosN[:, None, None]
    DS[:, :, 1::2] = D * sinN[:, None, None]
    # (contiguous copies: the maps keep no view of the work arrays)
    O, O_pos = Y[:, :, :n].copy(), Ypos[:, :, :n].copy()
    H_u, H_air = Y[:, :, cu:ca] + DS, Y[:, :, ca:cc] + D_air
    Hpos_u, Hpos_air = Ypos[:, :, cu:ca].copy(), Ypos[:, :, ca:cc].copy()
    H_cmd, Hpos_cmd = (Y[:, :, cc:] + DS if cmd else Y[:, :, cc:].copy()), Ypos[:, :, cc:].copy()
    Px, Pu, Pa = (PK[:, s].copy() for s in (slice(0, n), slice(cu, ca), slice(ca, cc)))
    Pc = PK[:, cc:].copy()
    # the actuators are not driven by the rotor: positions depend on the actuator states only,
    # and the rotor columns of the position maps hold only round-off, removed here
    nr = dict(plant.info.get("blocks", [])).get("rotor", 0)
    O_pos[:, :, :nr] = 0.0
    analyzer = analyzer_matrix(p, N, K)
    maps = {
        "G_air": G_air,
        "D_air": D_air,
        "S": S,
        "Phi_rev": Px,
        "L_u": Pu,
        "L_air": Pa,
        "O": O,
        "H_u": H_u,
        "H_air": H_air,
        "O_pos": O_pos,
        "Hpos_u": Hpos_u,
        "Hpos_air": Hpos_air,
        "analyzer": analyzer,
        "actuator_states": np.arange(nr, n),
        "Z_x": analyzer @ O.reshape(K * p, n),
        "Z_u": analyzer @ H_u.reshape(K * p, 2 * m),
        "Z_air": analyzer @ H_air.reshape(K * p, 6),
    }
    if cmd:
        maps |= {
            "L_cmd": Pc,
            "H_cmd": H_cmd,
            "Hpos_cmd": Hpos_cmd,
            "Z_cmd": analyzer @ H_cmd.reshape(K * p, ncmd),
        }
    return maps, keep


def shared_block(plant: PeriodicPlant) -> SharedBlock | None:
    """The block of a periodic plant's step maps that does not depend on its servoflaps: the
    rotor's states and the swashplate servo's states and commands, and the airload (the
    rotor's A(psi) and its root-pitch and airload inputs do not depend on the flaps; the flap
    actuators' states and commands are the rest).  Pass it to :func:`discretize` as
    ``shared=`` for every plant of one rotor, flight condition, inflow model and swashplate
    servo, and the block is integrated once.

    Parameters
    ----------
    plant : hhc.core.periodic.PeriodicPlant
        A plant with a swashplate and at least one servoflap group.

    Returns
    -------
    hhc.models.ltp.SharedBlock or None
        None if the plant has no swashplate or no flap (nothing to share).
    """
    if not isinstance(plant, PeriodicPlant):
        raise InputError(f"shared_block needs a PeriodicPlant; got {type(plant).__name__}")
    names = [g.name for g in plant.groups]
    if "swashplate" not in names or len(names) < 2:
        return None
    i = names.index("swashplate")
    nz, m = plant.n_rotor_states, plant.n_inputs
    states = np.r_[np.arange(nz), nz + 6 * i + np.arange(6)]
    inputs = np.r_[np.asarray(plant.groups[i].index), m + np.arange(6)]
    return SharedBlock(states, inputs)


def _block_source(pplant: PeriodicPlant) -> list:
    """What a periodic plant's shared block of the generator (:func:`shared_block`: the
    rotor's A(psi), its root-pitch and airload inputs, the swashplate servo) is computed from:
    the periodic rotor's state coefficients P, its blade-pitch columns of Q and of the
    blade-angle map, the mass inverses, the inflow model and the swashplate channel."""
    s, R = pplant.rotor.system, pplant.rotor
    N = s.n_blades

    def poly(pm, rows=slice(None), cols=slice(None)):
        js = sorted(pm.terms)
        return (tuple(js), np.array([pm.terms[j][rows, cols] for j in js]))

    i = [g.name for g in pplant.groups].index("swashplate")
    return [
        (pplant.n_states, pplant.n_inputs, pplant.harmonic, s.inflow_model, s.n_lag),
        pplant.info["channels"][i],
        *(poly(s.P[d]) for d in range(3)),
        *(poly(s.Q[d], cols=slice(0, N)) for d in range(3)),
        poly(s.Mw, slice(0, N), slice(0, 3)),
        R.M_inv,
        R.M_lambda_inv,
    ]


def _same(a, b) -> bool:
    """Equality of nested tuples and lists of arrays and plain values, to the bit."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (
            isinstance(a, np.ndarray)
            and isinstance(b, np.ndarray)
            and a.shape == b.shape
            and bool(np.array_equal(a, b))
        )
    if isinstance(a, tuple | list) and isinstance(b, tuple | list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return type(a) is type(b) and bool(a == b)


def _rest_generator(pplant: PeriodicPlant, shared: SharedBlock | None):
    """The generator's columns outside the shared block alone (the servoflap groups' states
    and commands, :meth:`~hhc.core.periodic.PeriodicPlant.group_columns`) for a plant whose
    block is computed from the same coefficients as the seeding plant's (:func:`_block_source`,
    kept by the first plant), so that its sub-steps take the block's columns as kept; None
    otherwise (the first plant records its source)."""
    if shared is None:
        return None
    src = _block_source(pplant)
    kept = shared._memo.get("source")
    if kept is None:
        if shared.seeding and not shared._memo:  # the first plant: its block seeds the rest
            shared._memo["source"] = src
        return None
    if not _same(kept, src):
        return None
    n, m, nz = pplant.n_states, pplant.n_inputs, pplant.n_rotor_states
    flap = [i for i, g in enumerate(pplant.groups) if g.name != "swashplate"]
    rest = shared.columns(n, n + m + 6)[1]
    order = np.concatenate(
        [nz + 6 * i + np.arange(6) for i in flap]
        + [n + np.asarray(pplant.groups[i].index) for i in flap]
    )
    if not np.array_equal(order, rest):
        return None

    def rest_generator(psi):
        A_cols, B_cols = pplant.group_columns(psi, flap)
        return np.concatenate([A_cols, B_cols], axis=2)

    return rest_generator


def _shared_columns(shared: SharedBlock, n: int, m: int) -> np.ndarray:
    """The columns of the lifted maps' recursion (:func:`_lifted_maps`: states, command
    harmonics, airload coefficients) that only a shared block's states and inputs reach."""
    idx = [np.asarray(shared.states)]
    for k in np.asarray(shared.inputs):
        if k < m:  # a command: its cos and sin harmonics
            idx.append(np.array([n + 2 * k, n + 2 * k + 1]))
        else:  # an airload column of the generator, [cos (3), sin (3)] -> interleaved pairs
            a = int(k) - m
            idx.append(np.array([n + 2 * m + (2 * a if a < 3 else 2 * (a - 3) + 1)]))
    return np.sort(np.concatenate(idx))


def _discretize_periodic(
    pplant: PeriodicPlant,
    K: int,
    tol: float,
    exact_commands: bool,
    symmetry: bool,
    shared: SharedBlock | None = None,
) -> PeriodicDiscretePlant:
    """:func:`discretize` of a periodic plant (arguments checked there)."""
    N = pplant.harmonic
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

    rest = _rest_generator(pplant, shared)
    tm = transition_maps(
        generator,
        n,
        K,
        permutation=pplant.permutation() if symmetry else None,
        symmetry=pplant.n_blades,
        tol=tol,
        shared=shared,
        rest_generator=None if exact_commands else rest,
    )
    Phi_j = tm.Phi
    Gamma_j = tm.Gamma[:, :, :m]
    G_air = np.empty((K, n, 6))
    G_air[:, :, 0::2] = tm.Gamma[:, :, m : m + 3]
    G_air[:, :, 1::2] = tm.Gamma[:, :, m + 3 : m + 6]
    G_cmd = tm.Gamma[:, :, m + 6 :] if exact_commands else None
    Ms = pplant.matrices(2 * math.pi / K * np.arange(K))
    # a plant whose step maps seeded or took a shared block's also shares the block's columns
    # of the lifted maps' recursion and the block's Floquet multipliers
    lifted = cols = kept = None
    if shared is not None and tm.shared_steps is not None:
        role, ckey = tm.shared_steps
        lifted = ("lifted", *ckey, exact_commands)
        C_S = Ms.C[:, :, shared.states]
        got = shared._memo.get(lifted)
        if role == "seed":
            cols = _shared_columns(shared, n, m)
        elif got is not None and np.array_equal(got[1], C_S):  # the block's output rows too
            kept = got[0]
            shared.lifted_hits += 1
    maps, keep = _lifted_maps(
        pplant, Phi_j, Gamma_j, Ms.C, Ms.D, G_air, Ms.D_alpha, G_cmd, cols, kept
    )
    if kept is not None:
        # block upper triangular: the shared block's multipliers and the flap servos'
        assert shared is not None and lifted is not None
        sF = shared.columns(n, n)[2]
        rho_F = np.abs(np.linalg.eigvals(maps["Phi_rev"][np.ix_(sF, sF)])).max(initial=0.0)
        rho = max(shared._memo[lifted][2], float(rho_F))
    else:
        rho = float(np.abs(np.linalg.eigvals(maps["Phi_rev"])).max())
    if keep is not None:
        assert shared is not None and lifted is not None
        S = shared.states
        rho_S = float(np.abs(np.linalg.eigvals(maps["Phi_rev"][np.ix_(S, S)])).max())
        shared._memo[lifted] = (keep, C_S.copy(), rho_S)
    if not rho < 1.0:
        raise ModelError(
            f"the periodic plant is unstable (largest Floquet multiplier modulus {rho:.4g}); "
            "check the rotor file and flight condition"
        )
    return PeriodicDiscretePlant(
        plant=pplant,
        steps_per_rev=K,
        Phi=Phi_j[0],
        Gamma=Gamma_j[0],
        Phi_j=Phi_j,
        Gamma_j=Gamma_j,
        C_j=Ms.C,
        D_j=Ms.D,
        G_cmd=G_cmd,
        maps_info={
            "tol": tol,
            "substeps": tm.substeps,
            "n_samples": tm.n_samples,
            "error_estimate": tm.error_estimate,
            "fourier_tail": tm.fourier_tail,
            "floquet_spectral_radius": rho,
        },
        **maps,
    )
