"""hhc: a control-design toolbox for helicopter higher-harmonic vibration reduction.

Layers (data flows one way): :mod:`hhc.models` (the thesis's LTI servoflap rotor) ->
:mod:`hhc.plant` (actuators, named signals, T-matrices) -> :mod:`hhc.simulation` (exact
discretization, per-revolution lifting, disturbances) -> :mod:`hhc.controllers` (T-matrix HHC,
identification, LQG, convex flap-limited allocation) -> scenarios, CLI and plots.

The public names below are imported on first use, so ``import hhc`` (and ``hhc --help``) stays
fast; python-control and cvxpy are only loaded by the functions that need them.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    # models
    "FlightCondition": "hhc.models",
    "RotorProperties": "hhc.models",
    "RotorInputError": "hhc.models",
    "load_rotor": "hhc.models",
    "rotor_structure": "hhc.models",
    "build_model": "hhc.models",
    # plant and simulation
    "Actuator": "hhc.plant",
    "Plant": "hhc.plant",
    "make_plant": "hhc.plant",
    "HubDisturbance": "hhc.disturbance",
    "AirloadDisturbance": "hhc.disturbance",
    "Noise": "hhc.disturbance",
    "Disturbance": "hhc.simulation",
    "OpenLoopInput": "hhc.simulation",
    "discretize": "hhc.simulation",
    "simulate": "hhc.simulation",
    "SimulationResult": "hhc.simulation",
    "identify_tmatrix": "hhc.simulation",
    # the periodic (blade-by-blade) truth plant
    "make_periodic_plant": "hhc.periodic_plant",
    "discretize_periodic": "hhc.periodic_plant",
    # scenarios, comparison and sweeps
    "load_scenario": "hhc.scenario",
    "run_scenario": "hhc.scenario",
    "compare": "hhc.comparison",
    "sweep": "hhc.sweeps",
    # harmonics
    "harmonic_analyzer": "hhc.harmonics",
    "tmatrix_from_response": "hhc.harmonics",
    "peak_blade_deflection": "hhc.harmonics",
    # authority
    "authority": "hhc.authority",
    "authority_sweep": "hhc.authority",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'hhc' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
