"""The N/rev T-matrix identified from simulation: an independent check of the sampled-data T."""

from __future__ import annotations

import numpy as np

from hhc import defaults
from hhc._validation import check_int, check_real
from hhc.controllers.base import OpenLoopInput
from hhc.core.discrete import DiscretePlant, discretize
from hhc.core.plant import Plant
from hhc.core.simulation import simulate

__all__ = ["identify_tmatrix"]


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
