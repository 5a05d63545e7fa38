"""hhc: a control-design toolbox for helicopter higher-harmonic vibration reduction.

Layers (data flows one way; a lower layer never imports a higher one):

1. :mod:`hhc.models` -- the thesis's LTI servoflap rotor (blade properties, finite elements,
   modes, rotor integrals, MBC, inflow, state space) and the periodic rotor it approximates;
2. :mod:`hhc.core` -- the plant (actuators, named signals, g units, T-matrices), exact
   discretization, disturbances and the closed-loop simulation, with the N/rev harmonic and
   blade-frame tools;
3. :mod:`hhc.controllers` -- the controller interfaces and registry, T-matrix HHC (fixed,
   clipped, identified online), convex flap-limited allocation, LQG;
4. :mod:`hhc.analysis` -- thrust authority, Bode data, disturbance capacity, LTI error;
5. :mod:`hhc.studies` -- scenarios (one description of a closed loop), runs, comparisons and
   sweeps;
6. :mod:`hhc.cli` and :mod:`hhc.plotting` -- the command line and the figures.

Below every layer: :mod:`hhc.errors` (the exception hierarchy), :mod:`hhc.conventions`
(units, signal names, the T-matrix block), :mod:`hhc.defaults` (every default value) and
:mod:`hhc.options` (declarative options).

The public names below are imported on first use, so ``import hhc`` (and ``hhc --help``) stays
fast; python-control and cvxpy are only loaded by the functions that need them.
"""

from __future__ import annotations

from hhc._lazy import lazy_exports

#: the package version (also the distribution's: pyproject reads it from here)
__version__ = "0.1.0"

_EXPORTS = {
    # errors: every exception class of hhc.errors
    "CalibrationError": "hhc.errors",
    "DesignError": "hhc.errors",
    "HHCError": "hhc.errors",
    "InputError": "hhc.errors",
    "InputTypeError": "hhc.errors",
    "MissingFileError": "hhc.errors",
    "MissingRotorFileError": "hhc.errors",
    "MissingScenarioFileError": "hhc.errors",
    "ModelError": "hhc.errors",
    "ResourceLimitError": "hhc.errors",
    "RotorInputError": "hhc.errors",
    "RotorInputTypeError": "hhc.errors",
    "RunError": "hhc.errors",
    "ScenarioError": "hhc.errors",
    "ScenarioTypeError": "hhc.errors",
    # models
    "FlightCondition": "hhc.models",
    "RotorProperties": "hhc.models",
    "load_rotor": "hhc.models",
    "rotor_structure": "hhc.models",
    "build_model": "hhc.models",
    # core
    "Actuator": "hhc.core.plant",
    "Plant": "hhc.core.plant",
    "make_plant": "hhc.core.plant",
    "HubDisturbance": "hhc.core.disturbance",
    "AirloadDisturbance": "hhc.core.disturbance",
    "Noise": "hhc.core.disturbance",
    "Disturbance": "hhc.core.disturbance",
    "discretize": "hhc.core.discrete",
    "PeriodicPlant": "hhc.core.periodic",
    "simulate": "hhc.core.simulation",
    "SimulationResult": "hhc.core.results",
    "harmonic_analyzer": "hhc.core.harmonics",
    "tmatrix_from_response": "hhc.conventions",
    "peak_blade_deflection": "hhc.core.bladeframe",
    # controllers
    "BuildContext": "hhc.controllers.registry",
    "OpenLoopInput": "hhc.controllers.base",
    "build_controller": "hhc.controllers.registry",
    # analysis
    "thrust_authority": "hhc.analysis.thrust",
    "thrust_authority_sweep": "hhc.analysis.thrust",
    "disturbance_capacity": "hhc.analysis.capacity",
    "identify_tmatrix": "hhc.analysis.identify",
    # studies
    "Scenario": "hhc.studies.scenario",
    "default_study": "hhc.studies.scenario",
    "load_scenario": "hhc.studies.scenario",
    "scenario_from_dict": "hhc.studies.scenario",
    "run_scenario": "hhc.studies.run",
    "load_result": "hhc.studies.load",
    "compare": "hhc.studies.comparison",
    "sweep": "hhc.studies.sweeps",
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
