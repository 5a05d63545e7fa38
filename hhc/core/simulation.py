"""Time-domain simulation of a plant with injected N/rev disturbances and measurement noise.

The plant is discretized exactly (:func:`hhc.core.discrete.discretize`: zero-order-held
commands, exactly integrated airload sinusoid, sampled hub loads).  Controllers that act once
per revolution (``controller.kind == "harmonic"``, the default) are simulated a whole
revolution per step with the lifted maps of :class:`~hhc.core.discrete.DiscretePlant`;
controllers with ``kind == "sampled"`` (an LQG) are LTI, so their loop closed at every sample
is lifted per revolution too (:func:`_run_sampled`).

Controller interface (abstract classes in :mod:`hhc.controllers.base`):

``kind`` (``"harmonic"`` or ``"sampled"``), ``reset()``, ``events`` (a list of
``{"rev", "kind", "detail"}``), and for harmonic controllers ``initial_command() -> u`` and
``update(rev, z) -> u``: called at the end of revolution ``rev`` with its measured N/rev
harmonic vector z (g units, [CT_Nc, CT_Ns, CM_Nc, ...]); ``u`` is the interleaved N/rev command
harmonic vector in degrees [x1_Nc, x1_Ns, ...] over the plant inputs, applied from the next
revolution on.  Sampled controllers provide ``discrete(dt_psi)`` returning (Ak, Bk, Ck, Dk)
from the sampled outputs in g units to the commands in degrees.

The vibration index is the Euclidean norm of the N/rev hub-load harmonic vector in g units,
sqrt(z^T W z) with W = I by default (``vibration_weights``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from hhc import defaults
from hhc._archive import Archived
from hhc._limits import check_memory
from hhc._validation import check_int, check_weight
from hhc.conventions import harmonic_vector_names
from hhc.core.bladeframe import mbc_to_blades
from hhc.core.discrete import DiscretePlant, discretize
from hhc.core.disturbance import AirloadDisturbance, HubDisturbance, Noise
from hhc.core.harmonics import analyzer_matrix
from hhc.core.intersample import DEFAULT_POINTS_PER_STEP, REFINE_FACTOR, IntersampleMaps
from hhc.core.plant import Actuator, ActuatorGroupInfo, Plant
from hhc.errors import InputError, RunError

__all__ = [
    "Disturbance",
    "PlantSignals",
    "SimulationResult",
    "rotor_summary",
    "run_bytes",
    "simulate",
]

#: local maxima of each revolution's deflection grid refined by
#: :meth:`SimulationResult.continuous_peaks` (per actuator group)
PEAK_CANDIDATES = 8

#: methods a controller must provide, by kind (hhc.controllers.base)
_INTERFACE = {
    "harmonic": ("reset", "initial_command", "update"),
    "sampled": ("reset", "discrete"),
}


@dataclass(frozen=True)
class Disturbance:
    """The disturbances of one simulation (either may be ``None``).

    Parameters
    ----------
    hub : HubDisturbance, optional
        Output-additive N/rev hub loads (g units).
    airload : AirloadDisturbance, optional
        N/rev uniform angle-of-attack airload (deg).
    """

    hub: HubDisturbance | None = None
    airload: AirloadDisturbance | None = None

    def __post_init__(self) -> None:
        if self.hub is not None and not isinstance(self.hub, HubDisturbance):
            raise InputError(f"Disturbance hub must be a HubDisturbance; got {self.hub!r}")
        if self.airload is not None and not isinstance(self.airload, AirloadDisturbance):
            raise InputError(
                f"Disturbance airload must be an AirloadDisturbance; got {self.airload!r}"
            )


def run_bytes(
    revolutions: int, steps_per_rev: int, n_states: int, n_inputs: int, n_blade_groups: int
):
    """Estimated memory of a simulation and its histories [bytes].

    Per sample: the hub-load, noise and output samples (3 each, with temporaries), commands and
    positions (``n_inputs`` each, twice) and the blade-frame deflection of every blade of every
    actuator group (twice); per revolution the start state, the harmonics and the commands.

    Parameters
    ----------
    revolutions, steps_per_rev : int
        R and K.
    n_states, n_inputs : int
        States n and plant inputs m.
    n_blade_groups : int
        Blades x actuator groups (blade-frame histories).

    Returns
    -------
    float
    """
    per_sample = 4 * 3 + 4 * n_inputs + 2 * n_blade_groups
    per_rev = 2 * n_states + 8 * 3 + 4 * n_inputs
    return 8.0 * float(revolutions) * (float(steps_per_rev) * per_sample + per_rev)


def _run_words(revolutions, steps=None) -> tuple[str, str]:
    size = f"{revolutions} revolutions" + ("" if steps is None else f" x {steps} steps")
    return f"a simulation of {size}", "run fewer revolutions or fewer steps per revolution"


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
        import dataclasses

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
                Actuator(
                    **{
                        k: (tuple(v) if isinstance(v, list) else v)
                        for k, v in g["actuator"].items()
                    }
                ),
            )  # fmt: skip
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


def _controller_kind(controller) -> str:
    """The controller's kind, after checking that it provides the interface of that kind."""
    if controller is None:
        return "none"
    kind = getattr(controller, "kind", "harmonic")
    if kind not in _INTERFACE:
        raise InputError(
            f"controller kind {kind!r} unknown; expected 'harmonic' or 'sampled' "
            "(see hhc.controllers.base)"
        )
    missing = [m for m in _INTERFACE[kind] if not callable(getattr(controller, m, None))]
    if missing:
        raise InputError(
            f"{type(controller).__name__} is not a {kind} controller: it lacks "
            f"{', '.join(m + '()' for m in missing)} (derive it from "
            f"hhc.controllers.base.{kind.capitalize()}Controller)"
        )
    return kind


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
    plant : Plant
        The simulated plant.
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

    plant: Plant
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
    _histories: object = field(default=None, repr=False, compare=False)
    _intersample: object = field(default=None, repr=False, compare=False)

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
        self, points_per_step: int = DEFAULT_POINTS_PER_STEP, *, refine: int = REFINE_FACTOR
    ) -> dict:
        """Peak blade deflection per revolution at every instant, from the exact positions.

        The positions at ``t_j + i h / M`` (M = ``points_per_step``) are exact
        (:mod:`hhc.core.intersample`).  Around each revolution's ``PEAK_CANDIDATES`` largest
        local maxima of that grid (per actuator group, the largest over the blades) the
        deflection is then evaluated at ``refine`` times as many instants, over one grid
        interval on either side.  The result is the peak over those instants, so it never falls
        below the sampled peak (the samples are instants of the grid) nor exceeds the true
        continuous peak; it falls short of it by at most ``(h / M)^2 / 8 max|delta''|`` (the
        linear-interpolation error between two instants), and by
        ``(h / (M refine))^2 / 8 max|delta''|`` when the peak lies next to a refined maximum
        (where the true maximum lies unless several maxima of the revolution are within the
        coarse error of each other): below 1e-6 deg at K = 64, M = 16, refine = 16 (5 deg
        N/rev flap commands).

        Parameters
        ----------
        points_per_step : int, optional
            Exact instants per control step (>= 1; 1: the samples only).
        refine : int, optional
            Refinement factor around the maxima (>= 1; 1: none).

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
        R = self.revolutions
        groups = self.plant.groups
        K = self.steps_per_rev
        L = K * M  # grid instants per revolution
        top = min(PEAK_CANDIDATES, L)
        peak = {g.name: np.empty(R) for g in groups}
        cand = {g.name: np.empty((R, top), dtype=np.int64) for g in groups}  # run grid indices
        for r0, r1, psi, pos in self._fine_chunks(M):
            for g in groups:
                a = np.abs(self._deflection(g, pos, psi)).max(axis=0)  # (revs, K M)
                peak[g.name][r0:r1] = a.max(axis=1)
                if refine > 1:
                    # local maxima along time (a revolution's ends count as one-sided)
                    loc = np.ones_like(a, dtype=bool)
                    loc[:, 1:] &= a[:, 1:] >= a[:, :-1]
                    loc[:, :-1] &= a[:, :-1] >= a[:, 1:]
                    score = np.where(loc, a, -np.inf)
                    idx = np.argpartition(score, L - top, axis=1)[:, L - top :]
                    cand[g.name][r0:r1] = idx + (np.arange(r0, r1) * L)[:, None]
        if refine > 1:
            for g in groups:
                peak[g.name] = np.maximum(
                    peak[g.name], self._refined_peak(g, cand[g.name].ravel(), M, refine)
                )
        sampled = self.sampled_peak_deflection
        return {k: np.maximum(v, sampled[k]) for k, v in peak.items()}

    def _refined_peak(self, g, grid: np.ndarray, M: int, refine: int) -> np.ndarray:
        """(R,) peak of group ``g`` at the ``M refine`` instants per step that lie within one
        grid interval (``h / M``) of the run grid instants ``grid`` (indices over the run's
        ``S M`` instants), each instant counted in its own revolution."""
        R, K, nb = self.revolutions, self.steps_per_rev, self.plant.n_blades
        P = M * refine  # fine instants per step
        maps = self._intersample(P)
        total = R * K * P
        fine = (grid[:, None] * refine + np.arange(-refine + 1, refine)).ravel()
        fine = np.clip(fine, 0, total - 1)  # (repeats are harmless: a maximum)
        j, p = np.divmod(fine, P)  # step of the run, instant within the step
        xa = self._samples["actuator_states"][j]
        i0, ic, is_ = g.index
        rows = (i0, ic, is_)
        # positions of the group's three channels at those instants (each its own map)
        CE, CG = maps.CE[:, rows], maps.CG[:, rows]  # (P, 3, na), (P, 3, m)
        pos = np.einsum("nca,na->nc", CE[p], xa) + np.einsum("ncm,nm->nc", CG[p], self.commands[j])
        w = self._samples.get("quadrature")
        if w is not None and maps.CGq is not None:
            pos += np.einsum("ncm,nm->nc", maps.CGq[:, rows][p], w[j])
        t0, tc, ts = g.actuator.trim_deg
        psi = (2 * math.pi / K) * ((j % K) + p / P)  # in-revolution azimuth of blade 1
        psi_q = psi[None, :] + (2 * math.pi / nb) * np.arange(nb)[:, None]
        d = (pos[:, 0] + t0) + (pos[:, 1] + tc) * np.cos(psi_q) + (pos[:, 2] + ts) * np.sin(psi_q)
        out = np.full(R, -np.inf)
        np.maximum.at(out, j // K, np.abs(d).max(axis=0))
        return out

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
        S = self.revolutions * self.steps_per_rev
        psi = (np.arange(S * M) / M) * (2 * math.pi / self.steps_per_rev)
        parts = {g.name: [] for g in self.plant.groups}
        for _, _, psi_rev, pos in self._fine_chunks(M):
            for g in self.plant.groups:
                d = self._deflection(g, pos, psi_rev)
                parts[g.name].append(d.reshape(d.shape[0], -1))
        return psi, {k: np.concatenate(v, axis=1) for k, v in parts.items()}

    def _deflection(self, g, pos, psi) -> np.ndarray:
        """(N_blades, revs, L) deflection of group ``g`` from positions (revs, L, m) at the
        in-revolution azimuths ``psi`` (L,) [rad] (``x_0 + x_c cos psi_q + x_s sin psi_q``)."""
        i0, ic, is_ = g.index
        t0, tc, ts = g.actuator.trim_deg
        nb = self.plant.n_blades
        psi_q = np.asarray(psi)[None, :] + (2 * math.pi / nb) * np.arange(nb)[:, None]
        c, s = np.cos(psi_q)[:, None, :], np.sin(psi_q)[:, None, :]
        d = (pos[None, :, :, i0] + t0) + (pos[None, :, :, ic] + tc) * c
        d += (pos[None, :, :, is_] + ts) * s
        return d

    def _fine_chunks(self, points: int, max_instants: int = 1 << 16):
        """Yield ``(r0, r1, psi, positions)`` for revolutions r0..r1-1: in-revolution azimuths
        (K M,) and positions (r1 - r0, K M, m) at M = ``points`` exact instants per step."""
        if self._intersample is None:
            raise RunError("this result has no actuator states to evaluate between samples")
        maps = self._intersample(int(points))
        R, K, M = self.revolutions, self.steps_per_rev, maps.points
        psi = (np.arange(K * M) / M) * (2 * math.pi / K)
        xa = self._samples["actuator_states"]
        v = self.commands
        w = self._samples.get("quadrature")
        chunk = max(1, max_instants // (K * M))
        for r0 in range(0, R, chunk):
            r1 = min(R, r0 + chunk)
            sl = slice(r0 * K, r1 * K)
            pos = maps.positions(xa[sl], v[sl], None if w is None else w[sl])
            yield r0, r1, psi, pos.reshape(r1 - r0, K * M, -1)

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
        pd = _pandas()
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
        return res

    def summary(self) -> dict:
        """JSON-ready summary: vibration index [g] (baseline, final), reduction [%], peak
        blade deflection per actuator group [deg] at every instant (``peak_deflection_deg``,
        :attr:`peak_deflection`) and at the samples only (``sampled_peak_deflection_deg``),
        limit per group [deg], revolutions over a limit (at some instant), the revolution of
        convergence, revolutions, steps per revolution and the event count."""
        peak = {g: float(np.max(v)) for g, v in self.peak_deflection.items()}
        sampled = {g: float(np.max(v)) for g, v in self.sampled_peak_deflection.items()}
        return {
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
        }


def _pandas():
    """pandas, imported on first use (an optional dependency, like python-control's)."""
    try:
        import pandas
    except ImportError as exc:
        raise ImportError(
            "to_pandas() needs pandas, an optional dependency: pip install 'hhc[pandas]'"
        ) from exc
    return pandas


def simulate(
    plant: Plant | DiscretePlant,
    controller=None,
    *,
    revolutions: int,
    steps_per_rev: int = defaults.STEPS_PER_REV,
    disturbance: Disturbance | HubDisturbance | AirloadDisturbance | None = None,
    noise: Noise | None = None,
    vibration_weights=None,
    x0=None,
) -> SimulationResult:
    """Simulate ``plant`` under ``controller`` (``None``: no control) for ``revolutions``.

    Parameters
    ----------
    plant : a :class:`~hhc.core.plant.Plant` or a :class:`DiscretePlant` from :func:`discretize`
        (reuse it across runs to skip the discretization).
    controller : harmonic or sampled controller (module docstring), or ``None``.
    revolutions : number of rotor revolutions (>= 1).
    steps_per_rev : samples per revolution K.
    disturbance : hub (output-additive) and/or airload disturbance.
    noise : measurement noise (seeded).
    vibration_weights : (2p,) or (2p, 2p) weights W of the vibration index (default identity).
    x0 : initial state (default zero).
    """
    revolutions = check_int("revolutions", revolutions, 1)
    dp = plant if isinstance(plant, DiscretePlant) else discretize(plant, steps_per_rev)
    pl = dp.plant
    K = dp.steps_per_rev
    R = int(revolutions)
    n = pl.n_states
    m = pl.n_inputs
    p = 3
    check_memory(run_bytes(R, K, n, m, pl.n_blades * len(pl.groups)), *_run_words(R, K))
    if isinstance(disturbance, HubDisturbance):
        disturbance = Disturbance(hub=disturbance)
    elif isinstance(disturbance, AirloadDisturbance):
        disturbance = Disturbance(airload=disturbance)
    elif disturbance is None:
        disturbance = Disturbance()
    elif not isinstance(disturbance, Disturbance):
        raise InputError("disturbance must be a Disturbance, HubDisturbance or AirloadDisturbance")
    gref = pl.g_reference
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is checked after the run
        hub = (
            disturbance.hub.coefficients(R) * np.repeat(gref, 2)[None, :]
            if disturbance.hub is not None
            else np.zeros((R, 6))
        )
        air = (
            disturbance.airload.coefficients(R)
            if disturbance.airload is not None
            else np.zeros((R, 6))
        )
        psi_rev = dp.dt * np.arange(K)
        N = pl.harmonic
        cosN, sinN = np.cos(N * psi_rev), np.sin(N * psi_rev)
        # hub disturbance samples (R, K, p)
        if np.any(hub):
            hub_samples = (
                hub[:, None, 0::2] * cosN[None, :, None] + hub[:, None, 1::2] * sinN[None, :, None]
            )
        else:
            hub_samples = np.zeros((R, K, p))
    if noise is not None and any(s > 0 for s in noise.std_g):
        rng = np.random.default_rng(noise.seed)
        noise_samples = rng.standard_normal((R, K, p)) * (np.asarray(noise.std_g) * gref)
    else:
        noise_samples = np.zeros((R, K, p))
    Wv = (
        np.eye(2 * p)
        if vibration_weights is None
        else np.array(check_weight("vibration_weights", vibration_weights, 2 * p, definite=False))
    )
    scale = np.repeat(1.0 / gref, 2)

    with np.errstate(over="ignore", invalid="ignore"):  # a divergence is checked below
        return _simulate(
            dp, controller, R, hub_samples, noise_samples, air, hub, Wv, scale, x0, gref
        )


def _check_finite(harm, vib, baseline, U) -> None:
    """A run whose results overflow is a failure naming where, never a NaN in the summary."""
    for what, arr, hint in (
        (
            "the open-loop baseline (the disturbance alone)",
            baseline,
            "the disturbance grows without bound: check [disturbance] growth_per_rev "
            "(a relative growth per revolution: 0.01 is 1 %/rev)",
        ),
        (
            "the controller's command",
            np.abs(U).sum(axis=1),
            "the controller diverges: reduce alpha, or check its model",
        ),
        (
            "the hub-load harmonics",
            vib,
            "the closed loop diverges: reduce alpha, or check the controller's model",
        ),
    ):
        bad = ~np.isfinite(arr)
        if bad.any():
            r = int(np.argmax(bad))
            raise RunError(
                f"the simulation overflowed: {what} is not finite from revolution {r} of "
                f"{arr.shape[0]} on; {hint}"
            )


def _simulate(dp, controller, R, hub_samples, noise_samples, air, hub, Wv, scale, x0, gref):
    pl = dp.plant
    K = dp.steps_per_rev
    n = pl.n_states
    p = 3
    N = pl.harmonic
    # open-loop steady-state baseline per revolution, straight in harmonics (2p x n maps)
    Zx = dp.Z_x * scale[:, None]
    Za = dp.Z_air * scale[:, None]
    z_hub = (hub_samples.reshape(R, K * p) @ dp.analyzer.T) * scale[None, :]
    # (the disturbance is usually constant or changes at a few revolutions: solve per distinct row)
    rows, inverse = np.unique(air, axis=0, return_inverse=True)
    x_ss = np.linalg.solve(np.eye(n) - dp.Phi_rev, dp.L_air @ rows.T).T[inverse.ravel()]
    base_h = x_ss @ Zx.T + air @ Za.T + z_hub
    baseline = np.sqrt(np.einsum("ri,ij,rj->r", base_h, Wv, base_h))

    x = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).reshape(n)
    kind = _controller_kind(controller)
    if controller is not None:
        controller.reset()
    if kind in ("none", "harmonic"):
        harm, U, histories = _run_harmonic(
            dp, controller, x, R, air, hub_samples, noise_samples, scale
        )
    elif kind == "sampled":
        noisy = noise_samples if np.any(noise_samples) else None
        harm, U, histories = _run_sampled(dp, controller, x, R, air, hub, noisy, gref)
        harm = harm * scale[None, :]

    with np.errstate(over="ignore", invalid="ignore"):
        vib = np.sqrt(np.einsum("ri,ij,rj->r", harm, Wv, harm))
    _check_finite(harm, vib, baseline, U)
    return SimulationResult(
        plant=pl,
        steps_per_rev=K,
        harmonics=harm,
        baseline_harmonics=base_h,
        u_history=U,
        vibration=vib,
        baseline=baseline,
        limits={g.name: g.actuator.limit_deg for g in pl.groups},
        controller_events=tuple(getattr(controller, "events", []) or []),
        harmonic_names=tuple(harmonic_vector_names(list(pl.output_names), N)),
        vibration_weights=Wv,
        _histories=histories,
        _intersample=_intersample_factory(dp),
    )


def _intersample_factory(dp):
    """``points -> IntersampleMaps.of(dp, points)``, each built once (on first use)."""
    built: dict = {}

    def maps(points: int) -> IntersampleMaps:
        if points not in built:
            built[points] = IntersampleMaps.of(dp, points)
        return built[points]

    return maps


def _run_harmonic(dp, controller, x, R, air, hub_samples, noise_samples, scale):
    """Lifted simulation, one revolution per step; returns (harmonics (R, 2p), U (R, 2m), a
    function forming the sample histories)."""
    K = dp.steps_per_rev
    m = dp.plant.n_inputs
    p = 3
    n = x.size
    u = np.zeros(2 * m) if controller is None else np.asarray(controller.initial_command(), float)
    if u.shape != (2 * m,):
        raise InputError(f"controller command has shape {u.shape}; expected ({2 * m},)")
    O2 = dp.O.reshape(K * p, -1)
    Hu2 = dp.H_u.reshape(K * p, -1)
    Ha2 = dp.H_air.reshape(K * p, -1)
    extra = (hub_samples + noise_samples).reshape(R, K * p)
    # per revolution only the N/rev harmonics (2p x n maps) and the next start state
    Zx = dp.Z_x * scale[:, None]
    Zu = dp.Z_u * scale[:, None]
    z_air = (air @ dp.Z_air.T + extra @ dp.analyzer.T) * scale[None, :]
    x_air = air @ dp.L_air.T
    X = np.empty((R, n))
    U = np.zeros((R, 2 * m))
    if controller is None:
        Phi_rev = dp.Phi_rev
        for r in range(R):
            X[r] = x
            x = Phi_rev @ x + x_air[r]
        harm = X @ Zx.T + z_air
    else:
        harm = np.empty((R, 2 * p))
        # one matrix-vector product each on the stacked [x; u] of the revolution
        Z_xu = np.hstack([Zx, Zu])
        F_xu = np.hstack([dp.Phi_rev, dp.L_u])
        xu = np.empty(n + 2 * m)
        update = controller.update
        for r in range(R):
            U[r] = u
            X[r] = x
            xu[:n], xu[n:] = x, u
            z = Z_xu @ xu + z_air[r]
            harm[r] = z
            x = F_xu @ xu + x_air[r]
            u = np.asarray(update(r, z), dtype=float)
            if u.shape != (2 * m,):
                raise InputError(
                    f"controller returned a command of shape {u.shape} at revolution {r}; "
                    f"expected ({2 * m},)"
                )
        bad = ~np.isfinite(U).all(axis=1)
        if bad.any():
            raise RunError(
                f"controller returned a non-finite command at revolution {int(np.argmax(bad)) - 1}"
            )

    def histories() -> dict:
        act = dp.actuator_states
        Op2 = dp.O_pos.reshape(K * m, -1)[:, act]
        Y = X @ O2.T + U @ Hu2.T + air @ Ha2.T + extra
        P = X[:, act] @ Op2.T + U @ dp.Hpos_u.reshape(K * m, -1).T
        P += air @ dp.Hpos_air.reshape(K * m, -1).T
        psi_rev = dp.dt * np.arange(K)
        N = dp.plant.harmonic
        # held command at sample k: u_c cos(N psi_k) + u_s sin(N psi_k) per input
        cmd = (
            U[:, None, 0::2] * np.cos(N * psi_rev)[None, :, None]
            + U[:, None, 1::2] * np.sin(N * psi_rev)[None, :, None]
        )
        # the actuator states at every sample (positions and rates), for the positions between
        # samples; exact recursion of the actuator block from each revolution's start state
        steps = IntersampleMaps.of(dp, 1)
        w = steps.quadrature(U, K)
        xa = steps.sample_states(X[:, act], cmd, w)
        return {
            "outputs": Y.reshape(R * K, p),
            "commands": cmd.reshape(R * K, m),
            "positions": P.reshape(R * K, m),
            "actuator_states": xa.reshape(R * K, -1),
            "quadrature": None if w is None else w.reshape(R * K, m),
        }

    return harm, U, histories


def _run_sampled(dp, controller, x0, R, air, hub, noise_samples, gref):
    """Sampled (LTI) controller on the sampled plant, lifted per revolution.

    The controller is LTI, so the loop closed at every sample is a linear system in
    s = [x; xi] (plant and controller states) whose step maps repeat every revolution (the
    same at every step for an LTI plant, periodic for the periodic plant).  Its exogenous
    inputs per revolution are the airload and hub-disturbance harmonic coefficients
    e = [air (6); hub (6)] (entering through per-step matrices) and the sampled noise.  One
    revolution maps ``s_{r+1} = Psi s_r + G_e e_r + G_w w_r``; every sample of the revolution
    is ``out_j = O_j s_r + T_j e_r (+ noise terms)``, with out = [y; v; positions].  The
    per-revolution harmonics are formed from reduced maps during the run; the sample
    histories on first access.  Returns (harmonics (R, 2p) in coefficients, U (R, 2m) command
    harmonics, histories function).
    """
    K = dp.steps_per_rev
    pl = dp.plant
    m, n, p = pl.n_inputs, x0.size, 3
    N = pl.harmonic
    Ak, Bk, Ck, Dk = (np.asarray(M, dtype=float) for M in controller.discrete(dp.dt))
    nk = Ak.shape[0]
    if Ak.shape != (nk, nk) or Bk.shape != (nk, p) or Ck.shape != (m, nk) or Dk.shape != (m, p):
        raise InputError(
            f"sampled controller matrices have incompatible shapes: Ak {Ak.shape}, Bk "
            f"{Bk.shape}, Ck {Ck.shape}, Dk {Dk.shape}; expected ({nk}, {nk}), ({nk}, {p}), "
            f"({m}, {nk}), ({m}, {p})"
        )
    Phi, Gam, C, D = dp.step_matrices()
    lti = getattr(dp, "time_invariant", True)
    ns = n + nk
    Kd = Dk / gref[None, :]  # g-unit input of the controller
    Kb = Bk / gref[None, :]
    psi = dp.dt * np.arange(K)
    Bh = np.zeros((K, p, 6))  # hub harmonic coefficients -> sample j
    Bh[:, np.arange(p), 2 * np.arange(p)] = np.cos(N * psi)[:, None]
    Bh[:, np.arange(p), 2 * np.arange(p) + 1] = np.sin(N * psi)[:, None]
    Ckz = np.hstack([np.zeros((m, n)), Ck])
    act = dp.actuator_states
    na = act.size
    Sel = np.zeros((na, ns))  # the actuator states, for positions between samples
    Sel[np.arange(na), act] = 1.0
    E = np.concatenate([dp.D_air, Bh], axis=2)  # (K, p, 12): exogenous -> free output

    def loop(j):
        """Step-j closed loop: (Acl, Bw, Cout, Dw, G) with G the algebraic-loop gain."""
        G = np.linalg.inv(np.eye(p) - D[j] @ Kd) if np.any(Dk) else np.eye(p)
        Cy = G @ np.hstack([C[j], D[j] @ Ck])
        Cv = Ckz + Kd @ Cy
        Acl = np.zeros((ns, ns))
        Acl[:n, :n] = Phi[j]
        Acl[n:, n:] = Ak
        Acl[:n] += Gam[j] @ Cv
        Acl[n:] += Kb @ Cy
        Bw = np.vstack([Gam[j] @ Kd @ G, Kb @ G])
        Cout = np.vstack([Cy, Cv, Sel])
        Dw = np.vstack([G, Kd @ G, np.zeros((na, p))])
        return Acl, Bw, Cout, Dw, G

    def exogenous(j, G):
        """Step-j exogenous maps (Be, De) of e = [air; hub]."""
        Dye = G @ E[j]
        Dve = Kd @ Dye
        Be = np.vstack([Gam[j] @ Dve, Kb @ Dye])
        Be[:n, :6] += dp.G_air[j]
        return Be, np.vstack([Dye, Dve, np.zeros((na, 12))])

    q = p + m + na  # out = [y; v; actuator states]
    with_noise = noise_samples is not None
    O = np.empty((K, q, ns))  # sample j of a revolution from the revolution's start state
    Te = np.empty((K, q, 12))  # ... from its exogenous harmonics
    Xe = np.zeros((ns, 12))
    if lti:
        Acl, Bw, Cout, Dw, G = loop(0)
        Orow = Cout
        for j in range(K):  # row recursion O_j = Cout Acl^j: q x ns products only
            Be, De = exogenous(j, G)
            O[j] = Orow
            Te[j] = Cout @ Xe + De
            Xe = Acl @ Xe + Be
            Orow = Orow @ Acl
        Psi = np.linalg.matrix_power(Acl, K)
        if with_noise:
            # Markov parameters H_d: sample j from the noise at sample j - d
            H = np.empty((K, q, p))
            H[0] = Dw
            H[1:] = O[: K - 1] @ Bw
            Gam_w = np.empty((K, ns, p))  # end-of-revolution state from the noise at sample i
            g = Bw
            for i in range(K - 1, -1, -1):
                Gam_w[i] = g
                g = Acl @ g
            Tw = np.zeros((K, q, K, p))
            for d in range(K):
                idx = np.arange(d, K)
                Tw[idx, :, idx - d, :] = H[d]
    else:
        Ps = np.eye(ns)
        if with_noise:
            Xw = np.zeros((ns, K * p))
            Tw = np.zeros((K, q, K, p))
        for j in range(K):  # products of the per-step maps over the revolution
            Acl, Bw, Cout, Dw, G = loop(j)
            Be, De = exogenous(j, G)
            O[j] = Cout @ Ps
            Te[j] = Cout @ Xe + De
            Xe = Acl @ Xe + Be
            Ps = Acl @ Ps
            if with_noise:
                Tw[j] = (Cout @ Xw).reshape(q, K, p)
                Tw[j, :, j, :] += Dw
                Xw = Acl @ Xw
                Xw[:, j * p : (j + 1) * p] += Bw
        Psi = Ps
        if with_noise:
            Gam_w = Xw.reshape(ns, K, p).transpose(1, 0, 2)
    e = np.hstack([air, hub])  # (R, 12)
    F = e @ Xe.T
    if with_noise:
        Wn = noise_samples.reshape(R, K * p)
        F += Wn @ Gam_w.transpose(1, 0, 2).reshape(ns, K * p).T
    S = np.empty((R, ns))
    s_r = np.concatenate([x0, np.zeros(nk)])
    for r in range(R):
        S[r] = s_r
        s_r = Psi @ s_r + F[r]
    if not np.isfinite(S).all():
        raise RunError(
            f"the sampled closed loop diverged (non-finite state at revolution "
            f"{int(np.argmax(~np.isfinite(S).all(axis=1)))})"
        )
    # harmonics per revolution through reduced maps: analyzer x (state, exogenous, noise) maps
    Ay = dp.analyzer  # (2p, K p)
    Au = analyzer_matrix(m, N, K)  # (2m, K m)
    Oy, Ov = O[:, :p].reshape(K * p, ns), O[:, p : p + m].reshape(K * m, ns)
    Tey, Tev = Te[:, :p].reshape(K * p, 12), Te[:, p : p + m].reshape(K * m, 12)
    harm = S @ (Ay @ Oy).T + e @ (Ay @ Tey).T
    U = S @ (Au @ Ov).T + e @ (Au @ Tev).T
    if with_noise:
        harm += Wn @ (Ay @ Tw[:, :p].reshape(K * p, K * p)).T
        U += Wn @ (Au @ Tw[:, p : p + m].reshape(K * m, K * p)).T

    def histories() -> dict:
        out = (S @ O.reshape(K * q, ns).T + e @ Te.reshape(K * q, 12).T).reshape(R, K, q)
        if with_noise:
            out += (Wn @ Tw.reshape(K * q, K * p).T).reshape(R, K, q)
        xa = out[:, :, p + m :].reshape(R * K, na)
        return {
            "outputs": out[:, :, :p].reshape(R * K, p),
            "commands": out[:, :, p : p + m].reshape(R * K, m),
            "positions": xa @ pl.C_pos[:, act].T,
            "actuator_states": xa,
        }

    return harm, U, histories
