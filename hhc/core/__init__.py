"""hhc.core: the simulation core between the rotor model and the controllers.

Data flow: :mod:`.plant` (the LTI rotor of :mod:`hhc.models` with actuators in series, named
signals, g units, T-matrices) -> :mod:`.discrete` (exact zero-order-hold discretization and the
per-revolution lifted maps) -> :mod:`.simulation` (closed loops with the disturbances of
:mod:`.disturbance` and measurement noise); :mod:`.intersample` gives the actuator positions
between samples exactly (the continuous blade peak) and the servo's hold ripple and switching
envelope (the bounds that keep the limits at every instant).  :mod:`.harmonics` (N/rev
analysis of sampled signals, peaks of trigonometric polynomials) and :mod:`.bladeframe`
(multi-blade coordinates and the blade-frame map of fixed-frame inputs) are the signal tools the
others and the controllers share.  Nothing here imports a controller: a controller is anything
with the interface of :mod:`hhc.controllers.base`.
"""

from hhc.core.bladeframe import mbc_to_blades, peak_blade_deflection
from hhc.core.discrete import DiscretePlant, discretize, zoh
from hhc.core.disturbance import AirloadDisturbance, HubDisturbance, Noise
from hhc.core.harmonics import analyzer_matrix, harmonic_analyzer
from hhc.core.plant import Actuator, Plant, make_plant
from hhc.core.simulation import Disturbance, SimulationResult, simulate

__all__ = [
    "Actuator",
    "AirloadDisturbance",
    "DiscretePlant",
    "Disturbance",
    "HubDisturbance",
    "Noise",
    "Plant",
    "SimulationResult",
    "analyzer_matrix",
    "discretize",
    "harmonic_analyzer",
    "make_plant",
    "mbc_to_blades",
    "peak_blade_deflection",
    "simulate",
    "zoh",
]
