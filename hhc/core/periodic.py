"""The periodic (blade-by-blade, linear time-periodic) rotor as a truth plant for simulation.

:meth:`PeriodicPlant.of` builds, around an LTI plant of :func:`hhc.core.plant.make_plant`, the
same plant (same actuators, commands, hub-load outputs, airload disturbance and g units) with
the periodic rotor of :mod:`hhc.models.ltp` instead of its constant-coefficient MBC
approximation.  The state is [rotor states (blade modal amplitudes and rates per blade,
inflow), actuator positions and rates per group]; the swashplate servo's and the servoflap
actuators' position, rate and acceleration drive the blade-angle inputs exactly, as in
:mod:`hhc.core.plant`.

:func:`hhc.core.discrete.discretize` gives its exact sampled form at K steps per revolution
(:class:`hhc.core.discrete.PeriodicDiscretePlant`), and :mod:`hhc.core.steady` its periodic
steady state: the plant maps an N/rev command onto N/rev and also onto 0, 2N, 3N, ... /rev hub
loads (and, in the blade frame, onto every harmonic).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hhc._memo import AzimuthMemo, is_sample_grid
from hhc.conventions import DEG, tmatrix_from_response
from hhc.core.plant import (
    ActuatorGroupInfo,
    Plant,
    RotorPlant,
    actuated_columns,
    actuated_matrices,
    resolve_units,
)
from hhc.errors import InputError
from hhc.models import RotorModel
from hhc.models.ltp import LTPRotor, ltp_rotor
from hhc.models.periodic import periodic_tmatrix

__all__ = ["PeriodicPlant", "PlantMatrices"]

#: PeriodicPlant.matrices at the sample azimuths of a step count, per plant (read-only)
_SAMPLES = AzimuthMemo(6)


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
class PeriodicPlant(RotorPlant):
    """Rotor (blade-by-blade, periodic) + actuators; build it with :meth:`PeriodicPlant.of`.

    Inputs, outputs, actuator groups and g reference are the LTI plant's (``model``,
    ``input_names``, ``output_names`` and ``groups`` are those of :attr:`lti`); the state is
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
    model : hhc.models.RotorModel
        The LTI rotor model (for its structure, flight condition and summary), ``lti.model``.
    input_names, output_names : tuple of str
        Command and hub-load names, the LTI plant's.
    groups : tuple of ActuatorGroupInfo
        The actuator groups, the LTI plant's.
    """

    rotor: LTPRotor
    lti: Plant
    C_pos: np.ndarray
    state_names: tuple[str, ...]
    info: dict = field(default_factory=dict, repr=False)

    # the LTI plant's signals (RotorPlant derives the rest from them)
    model: RotorModel = field(init=False, repr=False, compare=False)
    input_names: tuple[str, ...] = field(init=False, repr=False, compare=False)
    output_names: tuple[str, ...] = field(init=False, repr=False, compare=False)
    groups: tuple[ActuatorGroupInfo, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("model", "input_names", "output_names", "groups"):
            object.__setattr__(self, name, getattr(self.lti, name))

    @property
    def n_rotor_states(self) -> int:
        return self.rotor.n_states

    @classmethod
    def of(cls, plant: Plant, *, rotor: LTPRotor | None = None) -> PeriodicPlant:
        """The periodic truth plant around an LTI plant: the same rotor, flight condition,
        flaps, inflow model, actuator groups and settings, the rotor blade by blade.

        Parameters
        ----------
        plant : hhc.core.plant.Plant
            The LTI plant (:func:`hhc.core.plant.make_plant`), kept as :attr:`lti`.
        rotor : hhc.models.ltp.LTPRotor, optional
            The periodic rotor of ``plant.model`` if already built (e.g. shared by the plants
            of several actuator sets); built with :func:`hhc.models.ltp.ltp_rotor` otherwise.

        Returns
        -------
        PeriodicPlant

        Raises
        ------
        InputError
            If ``plant`` is not an LTI :class:`~hhc.core.plant.Plant`.
        """
        if not isinstance(plant, Plant):
            raise InputError(
                f"PeriodicPlant.of needs an LTI Plant (make_plant); got {type(plant).__name__}"
            )
        model = plant.model
        if rotor is None:
            file_spans = tuple(tuple(f.span) for f in model.structure.props.servoflaps)
            spans = None if tuple(map(tuple, model.flaps)) == file_spans else model.flaps
            rotor = ltp_rotor(model.structure, model.flight, flaps=spans, inflow=model.inflow_model)
        # the LTI plant's actuator states follow the rotor's: the same blocks after the
        # periodic rotor's states
        nr, nz = dict(plant.info["blocks"])["rotor"], rotor.n_states
        C_pos = np.hstack([np.zeros((plant.n_inputs, nz)), plant.C_pos[:, nr:]])
        names = rotor.state_names + plant.state_names[nr:]
        blocks = [("rotor", nz), ("actuators", len(names) - nz)]
        info = {**plant.info, "blocks": blocks}  # actuator set and channels: the LTI plant's
        return cls(rotor=rotor, lti=plant, C_pos=C_pos, state_names=tuple(names), info=info)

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
        psi = np.atleast_1d(np.asarray(psi, dtype=float))
        if is_sample_grid(psi):  # kept: the discretization and the loads of its runs ask
            psi = psi.copy()
            return _SAMPLES.get(self, psi, lambda: self._matrices(psi))
        return self._matrices(psi)

    def _matrices(self, psi) -> PlantMatrices:
        R = self.rotor.matrices(psi)
        A, B, C, D = actuated_matrices(R.A, R.B, R.C, R.D, self.info["channels"])
        Ba = np.zeros((R.psi.size, self.n_states, 3))
        Ba[:, : self.n_rotor_states] = R.B_alpha * DEG
        return PlantMatrices(R.psi, A, B, Ba, C, D, R.D_alpha * DEG)

    def group_columns(self, psi, groups) -> tuple[np.ndarray, np.ndarray]:
        """Some actuator groups' columns of the plant matrices at azimuths: their states'
        columns of A and their commands' columns of B (a servoflap's forcing of the rotor and
        its actuator), without the rest of :meth:`matrices`.

        Parameters
        ----------
        psi : 1-D array
            Fixed-frame azimuths [rad].
        groups : sequence of int
            Indices into :attr:`groups`, ascending.

        Returns
        -------
        A_cols, B_cols : numpy.ndarray
            (T, n, 6 g) and (T, n, 3 g), the columns of :meth:`matrices`' A and B.
        """
        chans = self.info["channels"]
        cols = np.concatenate([np.arange(chans[i][0].start, chans[i][0].stop) for i in groups])
        B_r = self.rotor.input_columns(psi, cols)
        return actuated_columns(B_r, [(i, chans[i][1]) for i in groups], self.n_states)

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

    def tmatrix(
        self, harmonic: int | None = None, *, units: str = "g", g_units: bool | None = None
    ) -> np.ndarray:
        """Continuous-time N/rev T-matrix of the periodic plant.

        The periodic rotor's harmonic-balance T (:func:`hhc.models.periodic.periodic_tmatrix`)
        behind the actuators' N/rev response: the actuators are time-invariant, so an N/rev
        command gives an exactly N/rev blade-angle input.  Its 2x2 blocks need not have the
        rotation form of an LTI T (module docstring of :mod:`hhc.models.periodic`).

        Parameters
        ----------
        harmonic : int, optional
            Must be N (the default).
        units : {"g", "coefficient"}, optional
            Hub loads divided by the 1 g reference (default) or coefficients.
        g_units : bool, optional
            Deprecated spelling of ``units``; warns.

        Returns
        -------
        numpy.ndarray, shape (2p, 2m)
            z = z0 + T u with u the command harmonics [deg] (docs/conventions.md).
        """
        units = resolve_units(units, g_units, "PeriodicPlant.tmatrix")
        n = self.harmonic if harmonic is None else harmonic
        if n != self.harmonic:
            raise InputError(f"harmonic = {harmonic!r}: the plant's T is defined at N/rev only")
        Tr = periodic_tmatrix(self.rotor.system, harmonic=n)  # (6, 2 n_u) per degree
        cols = np.concatenate([np.r_[2 * c.start : 2 * c.stop] for c, _ in self.info["channels"]])
        T = Tr[:, cols] @ self.actuator_tmatrix()
        if units == "g":
            T = T / np.repeat(self.g_reference, 2)[:, None]
        return T
