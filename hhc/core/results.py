"""The result of a simulation: time histories, per-revolution summaries, named columns, files.

:class:`SimulationResult` is what :func:`hhc.core.simulation.simulate` returns; a saved result
(:meth:`SimulationResult.from_dict`) keeps of its plant only the :class:`PlantSignals` (names,
actuator groups and limits, g reference).  The blade deflection between the samples and its
continuous peak come from :class:`hhc.core.intersample.RunDeflection`.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from hhc._archive import Archived
from hhc._validation import check_int
from hhc.conventions import harmonic_vector_names
from hhc.core.bladeframe import mbc_to_blades
from hhc.core.intersample import (
    DEFAULT_POINTS_PER_STEP,
    REFINE_FACTOR,
    IntersampleMaps,
    RunDeflection,
)
from hhc.core.loads import ActuatorLoadHistories
from hhc.core.plant import Actuator, ActuatorGroupInfo, RotorPlant
from hhc.errors import InputError, RunError

__all__ = ["PlantSignals", "SimulationResult", "require_pandas", "rotor_summary"]


def rotor_summary(plant) -> dict:
    """The rotor's summary (``RotorProperties.summary()`` and the flap spans) of a plant.

    Parameters
    ----------
    plant : Plant, PeriodicPlant or PlantSignals
        The plant (a :class:`PlantSignals` keeps the summary).

    Returns
    -------
    dict
    """
    if isinstance(plant, PlantSignals):
        return dict(plant.rotor)
    model = plant.model
    return model.structure.props.summary() | {"flaps": [list(f) for f in model.flaps]}


@dataclass(frozen=True)
class PlantSignals:
    """What a result keeps of its plant: signal names, actuator groups, blade count, harmonic,
    rotor speed, 1 g reference and the rotor's summary (a saved result has no matrices).

    It answers what the result objects and the plots ask a plant (``input_names``,
    ``output_names``, ``groups``, ``n_blades``, ``harmonic``, ``omega``, ``g_reference``,
    ``n_inputs``), so a loaded result behaves like the simulated one.

    Parameters
    ----------
    input_names : tuple of str
        Command names, group by group.
    output_names : tuple of str
        Hub-load names (``CT, CM, CL``).
    groups : tuple of ActuatorGroupInfo
        The actuator groups (names, input positions, actuators with limits and trims).
    n_blades : int
        Blade count.
    harmonic : int
        The blade-passage harmonic N.
    omega : float
        Rotor speed [rad/s].
    g_reference : tuple of float
        1 g reference of the hub loads ``[C_T0, e C_T0, e C_T0]``.
    rotor : dict
        :func:`rotor_summary`.
    """

    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    groups: tuple[ActuatorGroupInfo, ...]
    n_blades: int
    harmonic: int
    omega: float
    g_reference: np.ndarray
    rotor: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        gref = np.array(self.g_reference, dtype=float).reshape(-1)
        if gref.size != len(self.output_names) or not np.all(gref > 0):
            raise InputError("PlantSignals g_reference must be one positive value per output")
        gref.setflags(write=False)
        object.__setattr__(self, "g_reference", gref)

    @property
    def n_inputs(self) -> int:
        return len(self.input_names)

    @classmethod
    def of(cls, plant) -> PlantSignals:
        """The signals of a plant (an LTI or periodic plant, or a PlantSignals).

        Parameters
        ----------
        plant : Plant, PeriodicPlant or PlantSignals
            The plant.

        Returns
        -------
        PlantSignals
        """
        if isinstance(plant, PlantSignals):
            return plant
        return cls(
            tuple(plant.input_names),
            tuple(plant.output_names),
            tuple(plant.groups),
            int(plant.n_blades),
            int(plant.harmonic),
            float(plant.omega),
            np.asarray(plant.g_reference, dtype=float),
            rotor_summary(plant),
        )

    def to_dict(self) -> dict:
        """JSON-ready content (:meth:`from_dict` reads it back)."""
        return {
            "input_names": list(self.input_names),
            "output_names": list(self.output_names),
            "groups": [
                {
                    "name": g.name,
                    "inputs": list(g.inputs),
                    "index": list(g.index),
                    "actuator": dataclasses.asdict(g.actuator),
                }
                for g in self.groups
            ],
            "n_blades": self.n_blades,
            "harmonic": self.harmonic,
            "omega": self.omega,
            "g_reference": [float(x) for x in self.g_reference],
            "rotor": self.rotor,
        }

    @classmethod
    def from_dict(cls, d: dict) -> PlantSignals:
        """The inverse of :meth:`to_dict`.

        Parameters
        ----------
        d : dict
            :meth:`to_dict`'s content.

        Returns
        -------
        PlantSignals
        """
        groups = tuple(
            ActuatorGroupInfo(
                g["name"],
                tuple(g["inputs"]),
                tuple(int(i) for i in g["index"]),
                Actuator(**g["actuator"]),  # its trim (a list in JSON) becomes a tuple
            )
            for g in d["groups"]
        )
        return cls(
            tuple(d["input_names"]),
            tuple(d["output_names"]),
            groups,
            int(d["n_blades"]),
            int(d["harmonic"]),
            float(d["omega"]),
            np.asarray(d["g_reference"], dtype=float),
            dict(d.get("rotor", {})),
        )


@dataclass(frozen=True)
class SimulationResult(Archived):
    """Time histories and per-revolution summaries of a simulation.

    Time: ``psi`` [rad] (``revs`` = psi / 2 pi, ``seconds`` via the rotor speed).  The
    per-revolution results are computed during the run; the per-sample histories
    (``outputs``, ``commands``, ``positions``, ``blade_deflection``) and what derives from them
    (``peak_deflection``, limit ``events``) are formed from the recorded revolution start
    states on first access, in one vectorized pass.

    Between samples the actuators move on: their positions at any instant are an exact
    function of their state at the last sample and the held command
    (:mod:`hhc.core.intersample`).  :meth:`continuous_blade_deflection` evaluates them at
    ``points_per_step`` exact instants of every step, and :attr:`peak_deflection`, the limit
    ``events`` and :meth:`limit_violations` use that continuous peak (16 instants per step);
    :attr:`sampled_peak_deflection` is the peak over the samples alone.

    R revolutions, p = 3 hub loads, m commands; harmonic vectors interleave (cos, sin) at the
    blade-passage harmonic N (``[CT_Nc, CT_Ns, CM_Nc, ...]``).

    Parameters
    ----------
    plant : Plant, PeriodicPlant or PlantSignals
        The simulated plant (a loaded result's :class:`PlantSignals`).
    steps_per_rev : int
        Samples per revolution K.
    harmonics : numpy.ndarray, shape (R, 2p)
        Measured N/rev hub-load harmonics per revolution, g units.
    baseline_harmonics : numpy.ndarray, shape (R, 2p)
        Open-loop steady-state harmonics for each revolution's disturbance, g units.
    u_history : numpy.ndarray, shape (R, 2m)
        N/rev command harmonic vector applied in each revolution [deg] (for a sampled
        controller, the N/rev harmonics of its held commands over the revolution).
    vibration : numpy.ndarray, shape (R,)
        Vibration index per revolution, sqrt(z' W z) [g].
    baseline : numpy.ndarray, shape (R,)
        Open-loop steady-state vibration index [g].
    limits : dict of str to float
        Actuator group -> blade-frame deflection limit [deg].
    controller_events : tuple of dict, optional
        The controller's ``{"rev", "kind", "detail"}`` records.
    harmonic_names : tuple of str, optional
        Names of the harmonic vector entries (``CT_3c``, ``CT_3s``, ...).
    vibration_weights : numpy.ndarray, shape (2p, 2p), optional
        Weights W of the vibration index.
    """

    plant: RotorPlant | PlantSignals
    steps_per_rev: int
    harmonics: np.ndarray  # (R, 2p) measured N/rev harmonics per revolution, g units
    baseline_harmonics: np.ndarray  # (R, 2p) open-loop steady-state harmonics, g units
    u_history: np.ndarray  # (R, 2m) command harmonic vector applied in each revolution
    vibration: np.ndarray  # (R,) vibration index per revolution [g]
    baseline: np.ndarray  # (R,) open-loop steady-state vibration index [g]
    limits: dict  # actuator group -> limit [deg]
    controller_events: tuple = ()
    harmonic_names: tuple[str, ...] = ()
    vibration_weights: np.ndarray | None = None
    # the sample histories, formed on first access, and the intersample maps by instants per step
    _histories: Callable[[], dict] = field(default=dict, repr=False, compare=False)
    _intersample: Callable[[int], IntersampleMaps] | None = field(
        default=None, repr=False, compare=False
    )
    # (first, stop, start states, held commands, command harmonics) -> actuator loads
    _loads: Callable[..., ActuatorLoadHistories] | None = field(
        default=None, repr=False, compare=False
    )

    @cached_property
    def _samples(self) -> dict:
        return self._histories()

    @property
    def psi(self) -> np.ndarray:
        """(S,) azimuth of every sample [rad]."""
        return 2 * math.pi / self.steps_per_rev * np.arange(self.revolutions * self.steps_per_rev)

    @property
    def outputs(self) -> np.ndarray:
        """(S, 3) measured CT, CM, CL (coefficients, including disturbance and noise)."""
        return self._samples["outputs"]

    @property
    def commands(self) -> np.ndarray:
        """(S, m) held actuator commands [deg]."""
        return self._samples["commands"]

    @property
    def positions(self) -> np.ndarray:
        """(S, m) actuator positions [deg] (fixed-frame MBC components)."""
        return self._samples["positions"]

    @cached_property
    def blade_deflection(self) -> dict:
        """Actuator group -> (N_blades, S) blade-frame deflection [deg] (trim included)."""
        pos = self.positions
        out = {}
        for g in self.plant.groups:
            x = pos[:, list(g.index)] + np.asarray(g.actuator.trim_deg)[None, :]
            out[g.name] = mbc_to_blades(x[:, 0], x[:, 1], x[:, 2], self.psi, self.plant.n_blades)
        return out

    @cached_property
    def sampled_peak_deflection(self) -> dict:
        """Actuator group -> (R,) peak blade deflection over blades and samples [deg]."""
        R, K, nb = self.revolutions, self.steps_per_rev, self.plant.n_blades
        return {
            name: np.max(np.abs(d).reshape(nb, R, K), axis=(0, 2))
            for name, d in self.blade_deflection.items()
        }

    @cached_property
    def peak_deflection(self) -> dict:
        """Actuator group -> (R,) peak blade deflection over blades and continuous time [deg].

        :meth:`continuous_peaks` at its defaults: the maximum over 16 exact instants per step
        (the samples included), refined to 256 instants per step around each revolution's
        largest local maxima.
        """
        return self.continuous_peaks()

    def continuous_peaks(
        self,
        points_per_step: int = DEFAULT_POINTS_PER_STEP,
        *,
        refine: int = REFINE_FACTOR,
        prune: bool = True,
    ) -> dict:
        """Peak blade deflection per revolution at every instant, from the exact positions.

        The positions at ``t_j + i h / M`` (M = ``points_per_step``) are exact
        (:mod:`hhc.core.intersample`, :class:`~hhc.core.intersample.RunDeflection`).  Around
        each revolution's ``PEAK_CANDIDATES`` largest local maxima of that grid (per actuator
        group, the largest over the blades) the deflection is then evaluated at ``refine``
        times as many instants, over one grid interval on either side.  The result is the peak
        over those instants, so it never falls below the sampled peak (the samples are instants
        of the grid) nor exceeds the true continuous peak; it falls short of it by at most
        ``(h / M)^2 / 8 max|delta''|`` (the linear-interpolation error between two instants),
        and by ``(h / (M refine))^2 / 8 max|delta''|`` when the peak lies next to a refined
        maximum (where the true maximum lies unless several maxima of the revolution are
        within the coarse error of each other): below 1e-6 deg at K = 64, M = 16, refine = 16
        (5 deg N/rev flap commands).  Only the maxima whose neighbourhood may rise above the
        revolution's grid peak are refined (an exact upper bound over each grid interval's
        fine instants, :meth:`~hhc.core.intersample.RunDeflection.interval_bounds`, prunes the
        rest): the peaks are exactly those of refining every one (``prune=False``).

        Parameters
        ----------
        points_per_step : int, optional
            Exact instants per control step (>= 1; 1: the samples only).
        refine : int, optional
            Refinement factor around the maxima (>= 1; 1: none).
        prune : bool, optional
            Skip the maxima that provably cannot exceed the grid peak (default); ``False``
            refines every candidate (the same result, slower).

        Returns
        -------
        dict of str to numpy.ndarray
            Actuator group -> (R,) peak over blades and instants [deg], trim included.

        Raises
        ------
        InputError
            If ``points_per_step`` or ``refine`` is not a positive integer.
        """
        M = check_int("points_per_step", points_per_step, 1)
        refine = check_int("refine", refine, 1)
        peak = self._continuous.peaks(M, refine, prune=bool(prune))
        sampled = self.sampled_peak_deflection
        return {k: np.maximum(v, sampled[k]) for k, v in peak.items()}

    def continuous_blade_deflection(
        self, points_per_step: int = DEFAULT_POINTS_PER_STEP
    ) -> tuple[np.ndarray, dict]:
        """Blade deflections at ``points_per_step`` exact instants of every step.

        Parameters
        ----------
        points_per_step : int, optional
            Instants per control step (>= 1).

        Returns
        -------
        psi : numpy.ndarray, shape (S M,)
            Azimuth of every instant [rad] (S samples, M = ``points_per_step``).
        deflection : dict of str to numpy.ndarray
            Actuator group -> (N_blades, S M) blade deflection [deg] (trim included).

        Raises
        ------
        InputError
            If ``points_per_step`` is not a positive integer.
        """
        M = check_int("points_per_step", points_per_step, 1)
        return self._continuous.blade_deflection(M)

    @cached_property
    def _continuous(self) -> RunDeflection:
        if self._intersample is None:
            raise RunError("this result has no actuator states to evaluate between samples")
        return RunDeflection(
            self._intersample,
            self._samples["actuator_states"],
            self.commands,
            self._samples.get("quadrature"),
            tuple(self.plant.groups),
            self.plant.n_blades,
            self.steps_per_rev,
        )

    @cached_property
    def events(self) -> list:
        """Controller events and one 'limit' event per revolution and actuator over its limit."""
        events = list(self.controller_events)
        for name, pk in self.peak_deflection.items():
            lim = self.limits[name]
            for r in np.nonzero(pk > lim * (1 + 1e-9))[0]:
                events.append(
                    {
                        "rev": int(r),
                        "kind": "limit",
                        "detail": f"{name} blade deflection {pk[r]:.3f} deg exceeds +-{lim} deg",
                    }
                )
        return events

    @property
    def revolutions(self) -> int:
        return self.harmonics.shape[0]

    @property
    def revs(self) -> np.ndarray:
        return self.psi / (2 * math.pi)

    @property
    def seconds(self) -> np.ndarray:
        return self.psi / self.plant.omega

    def final_vibration(self, window: int | None = None) -> float:
        """Mean vibration index over the last ``window`` revolutions.

        Parameters
        ----------
        window : int, optional
            Revolutions averaged (clipped to 1..R); default 10 % of the run, at least one.

        Returns
        -------
        float
            Vibration index [g].
        """
        w = self._window(window)
        return float(np.mean(self.vibration[-w:]))

    def baseline_vibration(self, window: int | None = None) -> float:
        """Open-loop steady-state vibration index for the disturbance of the same final window.

        Parameters
        ----------
        window : int, optional
            Revolutions averaged, as in :meth:`final_vibration`.

        Returns
        -------
        float
            Mean baseline vibration index [g].
        """
        w = self._window(window)
        return float(np.mean(self.baseline[-w:]))

    def _window(self, window):
        R = self.revolutions
        return max(1, R // 10) if window is None else max(1, min(R, int(window)))

    def reduction_percent(self, window: int | None = None) -> float:
        """Vibration reduction against the open-loop baseline over the final window.

        Parameters
        ----------
        window : int, optional
            Revolutions averaged, as in :meth:`final_vibration`.

        Returns
        -------
        float
            ``100 (1 - final / baseline)`` [%]; 0 if the baseline is zero.
        """
        b = self.baseline_vibration(window)
        if b <= 0:
            return 0.0
        return 100.0 * (1.0 - self.final_vibration(window) / b)

    def converged_rev(self, fraction: float = 0.95) -> int | None:
        """First revolution from which the vibration index stays within (1 - fraction) of the
        achieved reduction of its final value.

        That is, VI_r <= final + (1 - fraction)(baseline - final) for every later revolution.

        Parameters
        ----------
        fraction : float, optional
            Share of the achieved reduction that must have been reached.

        Returns
        -------
        int or None
            0-based revolution; ``None`` if nothing was reduced.
        """
        final, base = self.final_vibration(), self.baseline_vibration()
        if base <= final:
            return None
        bound = final + (1 - fraction) * (base - final)
        above = np.nonzero(self.vibration > bound)[0]
        return 0 if above.size == 0 else int(above[-1] + 1)

    def limit_violations(self, tol: float = 1e-9) -> dict:
        """Number of revolutions in which each actuator exceeded its blade-frame limit at some
        instant (the continuous :attr:`peak_deflection`, not only the samples).

        Parameters
        ----------
        tol : float, optional
            Relative tolerance: a peak counts when it exceeds ``limit (1 + tol)``.

        Returns
        -------
        dict of str to int
            Actuator group -> revolutions over its limit.
        """
        return {
            g: int(np.sum(self.peak_deflection[g] > self.limits[g] * (1 + tol)))
            for g in self.peak_deflection
        }

    # -- actuator loads ------------------------------------------------------------------------
    def actuator_loads(self, first: int = 0, stop: int | None = None) -> ActuatorLoadHistories:
        """Actuator loads at every sample of revolutions ``first .. stop - 1``, per blade, SI.

        Each servoflap group's hinge moment (aerodynamic + inertial + centrifugal) [N m], flap
        rate and power; the pitch-link moment [N m] and the swashplate's power; the centrifugal
        acceleration at each flap [g] (:mod:`hhc.core.loads`: computed on call from the run's
        revolution start states with the exact per-step maps, the LTI and the periodic plant
        alike; perturbations about trim).

        Parameters
        ----------
        first : int, optional
            First revolution (0-based).
        stop : int, optional
            One past the last revolution; default the run's end.

        Returns
        -------
        ActuatorLoadHistories

        Raises
        ------
        InputError
            If the revolutions are not ``0 <= first < stop <= revolutions``.
        RunError
            If the result has no plant model to compute them from (a saved result keeps only
            their summary) or the inflow is quasi-static.
        """
        R = self.revolutions
        stop = R if stop is None else check_int("stop", stop, 1)
        first = check_int("first", first, 0)
        if not first < stop <= R:
            raise InputError(
                f"revolutions first = {first}, stop = {stop} must satisfy 0 <= first < stop <= "
                f"{R} (the run's revolutions)"
            )
        if self._loads is None or "start_states" not in self._samples:
            raise RunError(
                "this result has no plant states to compute actuator loads from (a saved result "
                "keeps their summary only: summary()['peak_hinge_moment_Nm'], ...)"
            )
        K, m = self.steps_per_rev, self.plant.n_inputs
        V = self.commands.reshape(R, K, m)
        return self._loads(first, stop, self._samples["start_states"], V, self.u_history)

    @cached_property
    def load_summary(self) -> dict:
        """The actuator loads at the achieved reduction: :meth:`ActuatorLoadHistories.summary`
        over the final window of :meth:`final_vibration` (10 % of the run, at least one
        revolution); empty if they cannot be computed (quasi-static inflow, a result saved
        without them).

        Returns
        -------
        dict
            ``peak_hinge_moment_Nm``, ``peak_pitch_moment_Nm``, ``actuator_power_W`` (mean
            absolute, per blade), ``mean_actuator_power_W``, ``peak_actuator_power_W``,
            ``servoflap_centrifugal_g``, per actuator group.
        """
        try:
            return self.actuator_loads(self.revolutions - self._window(None)).summary()
        except RunError:
            return {}

    # -- named columns, tables and files ---------------------------------------------------------
    def sample_columns(self) -> dict[str, np.ndarray]:
        """Every per-sample history as a named column (S samples).

        ``psi`` [rad], ``rev`` (psi / 2 pi), ``time_s`` [s]; the hub loads under the plant's
        output names (``CT, CM, CL``, coefficients as :attr:`outputs`) and in g units
        (``CT_g, CM_g, CL_g``); the held commands under the input names (``theta_0``,
        ``eta_c``, ... [deg]); the actuator positions ``<input>_pos`` [deg]; the blade-frame
        deflections ``<group>_blade<q>`` [deg] (trim included).

        Returns
        -------
        dict of str to numpy.ndarray
        """
        pl = self.plant
        cols: dict[str, np.ndarray] = {"psi": self.psi, "rev": self.revs, "time_s": self.seconds}
        y = self.outputs
        gref = np.asarray(pl.g_reference, dtype=float)
        for i, name in enumerate(pl.output_names):
            cols[name] = y[:, i]
        for i, name in enumerate(pl.output_names):
            cols[f"{name}_g"] = y[:, i] / gref[i]
        for i, name in enumerate(pl.input_names):
            cols[name] = self.commands[:, i]
        for i, name in enumerate(pl.input_names):
            cols[f"{name}_pos"] = self.positions[:, i]
        for g, d in self.blade_deflection.items():
            for q in range(d.shape[0]):
                cols[f"{g}_blade{q + 1}"] = d[q]
        return cols

    def revolution_columns(self) -> dict[str, np.ndarray]:
        """Every per-revolution result as a named column (R revolutions).

        ``rev``; ``vibration_g`` and ``baseline_g`` (vibration index); the measured N/rev
        harmonics (``CT_3c, CT_3s, ...`` [g]) and their open-loop baseline
        (``baseline_CT_3c, ...``); the command harmonics (``eta_0_3c, ...`` [deg]); the peak
        blade deflection per actuator group (``peak_<group>_deg``).

        Returns
        -------
        dict of str to numpy.ndarray
        """
        pl = self.plant
        cols: dict[str, np.ndarray] = {"rev": np.arange(self.revolutions)}
        cols["vibration_g"], cols["baseline_g"] = self.vibration, self.baseline
        for i, name in enumerate(self.harmonic_names):
            cols[name] = self.harmonics[:, i]
        for i, name in enumerate(self.harmonic_names):
            cols[f"baseline_{name}"] = self.baseline_harmonics[:, i]
        for i, name in enumerate(harmonic_vector_names(list(pl.input_names), pl.harmonic)):
            cols[name] = self.u_history[:, i]
        for g, pk in self.peak_deflection.items():
            cols[f"peak_{g}_deg"] = pk
        return cols

    def to_pandas(self, per: str = "sample"):
        """The named columns as a ``pandas.DataFrame`` (needs pandas: ``pip install hhc[pandas]``).

        Parameters
        ----------
        per : str, optional
            ``"sample"``: :meth:`sample_columns`, indexed by ``time_s``; ``"revolution"``:
            :meth:`revolution_columns`, indexed by ``rev``.

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        InputError
            If ``per`` is not ``"sample"`` or ``"revolution"``.
        ImportError
            If pandas is not installed.
        """
        if per not in ("sample", "revolution"):
            raise InputError(f"per = {per!r}; allowed: 'sample', 'revolution'")
        pd = require_pandas()
        if per == "sample":
            return pd.DataFrame(self.sample_columns()).set_index("time_s")
        return pd.DataFrame(self.revolution_columns()).set_index("rev")

    def _tree(self) -> dict:
        return {
            "plant": PlantSignals.of(self.plant).to_dict(),
            "steps_per_rev": self.steps_per_rev,
            "harmonics": self.harmonics,
            "baseline_harmonics": self.baseline_harmonics,
            "u_history": self.u_history,
            "vibration": self.vibration,
            "baseline": self.baseline,
            "limits": dict(self.limits),
            "controller_events": [dict(e) for e in self.controller_events],
            "harmonic_names": list(self.harmonic_names),
            "vibration_weights": self.vibration_weights,
            "samples": {
                "outputs": self.outputs,
                "commands": self.commands,
                "positions": self.positions,
            },
            # the peaks per revolution: the continuous one needs the actuator states and the
            # plant's matrices, which a saved result does not keep
            "peaks": {
                "continuous": dict(self.peak_deflection),
                "sampled": dict(self.sampled_peak_deflection),
            },
            # the loads need the plant's model, which a saved result does not keep
            "load_summary": self.load_summary,
        }

    @classmethod
    def from_dict(cls, d: dict) -> SimulationResult:
        """A result from :meth:`to_dict`'s content (lists or arrays).

        Parameters
        ----------
        d : dict
            The content.

        Returns
        -------
        SimulationResult
            Its ``plant`` is a :class:`PlantSignals` (names, groups, limits; no matrices).
        """

        def arr(x):
            return np.asarray(x, dtype=float)

        samples = {k: arr(v) for k, v in d["samples"].items()}
        w = d.get("vibration_weights")
        res = cls(
            plant=PlantSignals.from_dict(d["plant"]),
            steps_per_rev=int(d["steps_per_rev"]),
            harmonics=arr(d["harmonics"]),
            baseline_harmonics=arr(d["baseline_harmonics"]),
            u_history=arr(d["u_history"]),
            vibration=arr(d["vibration"]),
            baseline=arr(d["baseline"]),
            limits={k: float(v) for k, v in d["limits"].items()},
            controller_events=tuple(d.get("controller_events", ())),
            harmonic_names=tuple(d.get("harmonic_names", ())),
            vibration_weights=None if w is None else arr(w),
            _histories=lambda: samples,
        )
        peaks = d.get("peaks")
        if peaks is not None:  # fill the cached peaks: no states to recompute them from
            for key, attr in (
                ("continuous", "peak_deflection"),
                ("sampled", "sampled_peak_deflection"),
            ):
                res.__dict__[attr] = {g: arr(v) for g, v in peaks[key].items()}
        res.__dict__["load_summary"] = dict(d.get("load_summary", {}))
        return res

    @property
    def summary(self) -> dict:
        """JSON-ready summary (a dict, as :attr:`hhc.studies.run.RunResult.summary`):
        vibration index [g] (baseline, final), reduction [%], peak blade deflection per
        actuator group [deg] at every instant (``peak_deflection_deg``,
        :attr:`peak_deflection`) and at the samples only (``sampled_peak_deflection_deg``),
        limit per group [deg], revolutions over a limit (at some instant), the revolution of
        convergence, revolutions, steps per revolution, the event count and the actuator loads
        at the achieved reduction (:attr:`load_summary`: peak hinge moment and pitch-link
        moment [N m], actuator power [W], centrifugal load [g], per actuator group).

        Calling it, ``summary()`` (a method in version 0.1.0), still works for one release
        with a :class:`DeprecationWarning`."""
        peak = {g: float(np.max(v)) for g, v in self.peak_deflection.items()}
        sampled = {g: float(np.max(v)) for g, v in self.sampled_peak_deflection.items()}
        return _Summary(
            {
                "baseline_vibration_g": self.baseline_vibration(),
                "final_vibration_g": self.final_vibration(),
                "vibration_reduction_percent": self.reduction_percent(),
                "peak_deflection_deg": peak,
                "sampled_peak_deflection_deg": sampled,
                "limit_deg": dict(self.limits),
                "limit_violations": self.limit_violations(),
                "converged_rev": self.converged_rev(),
                "revolutions": self.revolutions,
                "steps_per_rev": self.steps_per_rev,
                "events": len(self.events),
                **self.load_summary,
            }
        )


class _Summary(dict):
    """A summary dict that may still be called, as the method it was (deprecated)."""

    def __call__(self) -> dict:
        warnings.warn(
            "SimulationResult.summary is a property (a dict, like RunResult.summary); "
            "summary() is deprecated and will be removed in the next release: drop the ()",
            DeprecationWarning,
            stacklevel=2,
        )
        return dict(self)


def require_pandas():
    """pandas, imported on first use (an optional dependency, like python-control's).

    Returns
    -------
    module
        The ``pandas`` module.

    Raises
    ------
    ImportError
        If pandas is not installed, saying how to install it.
    """
    try:
        import pandas
    except ImportError as exc:
        raise ImportError(
            "to_pandas() needs pandas, an optional dependency: pip install 'hhc[pandas]'"
        ) from exc
    return pandas
