"""hhc.core: the simulation core between the rotor model and the controllers.

Data flow: :mod:`.plant` (the LTI rotor of :mod:`hhc.models` with actuators in series, named
signals, g units, T-matrices) and :mod:`.periodic` (the same plant around the blade-by-blade
periodic rotor) -> :mod:`.discrete` (exact zero-order-hold discretization of either and the
per-revolution lifted maps; :mod:`.steady` their periodic steady state) -> :mod:`.simulation`
(closed loops with the disturbances of :mod:`.disturbance` and measurement noise) ->
:mod:`.results` (the time histories and summaries; :mod:`.loads` the actuator loads from
them: hinge moments, pitch-link moments, power); :mod:`.intersample` gives the actuator
positions between samples exactly (the continuous blade peak) and the servo's hold ripple and
switching envelope (the bounds that keep the limits at every instant).  :mod:`.harmonics` (N/rev
analysis of sampled signals, peaks of trigonometric polynomials) and :mod:`.bladeframe`
(multi-blade coordinates and the blade-frame map of fixed-frame inputs) are the signal tools the
others and the controllers share.  Nothing here imports a controller: a controller is anything
with the interface of :mod:`hhc.controllers.base`.

The names below are imported on first use, so that importing one submodule (as every command
of the command line does) does not import the others and their dependencies.
"""

from __future__ import annotations

from hhc._lazy import lazy_exports

_EXPORTS = {
    "Actuator": "hhc.core.plant",
    "ActuatorLoadHistories": "hhc.core.loads",
    "AirloadDisturbance": "hhc.core.disturbance",
    "DiscretePlant": "hhc.core.discrete",
    "Disturbance": "hhc.core.disturbance",
    "HubDisturbance": "hhc.core.disturbance",
    "Noise": "hhc.core.disturbance",
    "PeriodicDiscretePlant": "hhc.core.discrete",
    "PeriodicPlant": "hhc.core.periodic",
    "Plant": "hhc.core.plant",
    "SimulationResult": "hhc.core.results",
    "analyzer_matrix": "hhc.core.harmonics",
    "discretize": "hhc.core.discrete",
    "harmonic_analyzer": "hhc.core.harmonics",
    "make_plant": "hhc.core.plant",
    "mbc_to_blades": "hhc.core.bladeframe",
    "peak_blade_deflection": "hhc.core.bladeframe",
    "simulate": "hhc.core.simulation",
    "zoh": "hhc.core.discrete",
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
