"""The N/rev T-matrix identified from simulation (an independent check of the sampled-data T),
and how fast an identified controller's estimate approaches the true T in a run."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hhc import defaults
from hhc._validation import check_int, check_real
from hhc.controllers.base import OpenLoopInput
from hhc.core.discrete import DiscretePlant, discretize
from hhc.core.plant import Plant
from hhc.core.simulation import simulate
from hhc.errors import InputError

__all__ = [
    "IdentificationHistory",
    "identification_history",
    "identify_tmatrix",
    "simulated_tmatrix",
]


def identify_tmatrix(
    plant: Plant | DiscretePlant,
    *,
    steps_per_rev: int = defaults.STEPS_PER_REV,
    revolutions: int = 40,
    amplitude_deg: float = 1.0,
) -> np.ndarray:
    """The N/rev T-matrix identified from simulated steady states.

    One open-loop run per input harmonic (``amplitude_deg`` in that channel alone), measured
    after ``revolutions``; for checking :meth:`hhc.core.discrete.DiscretePlant.tmatrix`.

    Parameters
    ----------
    plant : Plant or DiscretePlant
        The plant (discretized at ``steps_per_rev`` if continuous).
    steps_per_rev : int
        Samples per revolution.
    revolutions : int
        Revolutions of each run (long enough for the rotor to settle).
    amplitude_deg : float
        Input amplitude [deg] (> 0).

    Returns
    -------
    numpy.ndarray, shape (2p, 2m)
        T in g per degree.
    """
    amp = check_real("amplitude_deg", amplitude_deg, lo=0.0, lo_open=True)
    revs = check_int("revolutions", revolutions, 1)
    dp = plant if isinstance(plant, DiscretePlant) else discretize(plant, steps_per_rev)
    n = 2 * dp.plant.n_inputs
    base = simulate(dp, None, revolutions=revs).harmonics[-1]
    T = np.empty((base.size, n))
    for j in range(n):
        u = np.zeros(n)
        u[j] = amp
        T[:, j] = (simulate(dp, OpenLoopInput(u), revolutions=revs).harmonics[-1] - base) / amp
    return T


def simulated_tmatrix(simulation) -> np.ndarray:
    """The N/rev T-matrix of the sampled-data loop a simulation ran on (g per degree).

    The plant of ``simulation`` discretized at its steps per revolution: the LTI plant's
    :meth:`~hhc.core.discrete.DiscretePlant.tmatrix`, or the periodic rotor's for a run on
    the periodic plant.

    Parameters
    ----------
    simulation : SimulationResult
        A simulation (:func:`hhc.core.simulation.simulate`).

    Returns
    -------
    numpy.ndarray, shape (2p, 2m)
    """
    return discretize(simulation.plant, simulation.steps_per_rev).tmatrix()


@dataclass(frozen=True)
class IdentificationHistory:
    """The controller's T estimate against the true T, update by update.

    Attributes
    ----------
    revolutions : numpy.ndarray, shape (U,)
        Revolution of each update (the estimate after that revolution's measurement).
    relative_error : numpy.ndarray, shape (U,)
        ||T_hat - T||_F / ||T||_F after each update.
    controller : str
        Registry name of the controller (``''`` if unknown).
    vibration : numpy.ndarray, shape (R,)
        The run's vibration index per revolution [g].
    baseline : numpy.ndarray, shape (R,)
        The open-loop vibration index per revolution [g].
    identified : bool
        Whether the controller identifies T online (otherwise the error stays the model's).
    """

    revolutions: np.ndarray
    relative_error: np.ndarray
    controller: str
    vibration: np.ndarray
    baseline: np.ndarray
    identified: bool = True

    @property
    def final_error(self) -> float:
        """The relative error after the last update."""
        return float(self.relative_error[-1])

    def as_dict(self) -> dict:
        """JSON-friendly dict."""
        return {
            "controller": self.controller,
            "identified": self.identified,
            "revolutions": self.revolutions.tolist(),
            "relative_error": self.relative_error.tolist(),
        }


def _controller_of(run):
    ctl = getattr(run, "controller_object", None)
    if ctl is None and hasattr(run, "history"):
        ctl = run
    if ctl is None or not hasattr(ctl, "history"):
        raise InputError(
            "the run has no T-matrix controller history (run a T-matrix HHC: hhc, hhc-clipped, "
            "hhc-rls, hhc-kalman or allocation)"
        )
    return ctl


def identification_history(run, *, T_true: np.ndarray | None = None) -> IdentificationHistory:
    """Relative error of a T-matrix controller's estimate against the true T per update.

    Parameters
    ----------
    run : RunResult
        A run of a T-matrix HHC (:func:`hhc.studies.run.run_scenario`; its
        ``controller_object`` holds the ``history`` with ``T_hat`` after every update).
    T_true : numpy.ndarray, shape (2p, 2m), optional
        The true T [g per degree]; default the sampled-data T of the simulated plant
        (:func:`simulated_tmatrix`).

    Returns
    -------
    IdentificationHistory

    Raises
    ------
    InputError
        If the run has no T-matrix controller history, the history is empty, or ``T_true``
        has the wrong shape.
    """
    ctl = _controller_of(run)
    records = [h for h in ctl.history if h.get("T_hat") is not None]
    if not records:
        raise InputError("the controller made no update: nothing to compare with T")
    sim = getattr(run, "simulation", None)
    if T_true is None:
        if sim is None:
            raise InputError("give T_true, or a RunResult whose simulated plant gives it")
        T_true = simulated_tmatrix(sim)
    T = np.asarray(T_true, dtype=float)
    shape = np.shape(records[0]["T_hat"])
    if T.shape != shape:
        raise InputError(f"T_true must have shape {shape}; got shape {T.shape}")
    norm = float(np.linalg.norm(T))
    revs = np.array([h["rev"] for h in records], dtype=float)
    err = np.array([np.linalg.norm(np.asarray(h["T_hat"]) - T) / norm for h in records])
    scenario = getattr(run, "scenario", None)
    name = scenario.controller.name if scenario is not None else ""
    empty = np.zeros(0)
    return IdentificationHistory(
        revolutions=revs,
        relative_error=err,
        controller=name,
        vibration=np.asarray(sim.vibration) if sim is not None else empty,
        baseline=np.asarray(sim.baseline) if sim is not None else empty,
        identified=getattr(ctl, "identifier", None) is not None,
    )
