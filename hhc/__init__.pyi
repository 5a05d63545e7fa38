# generated from _EXPORTS by `make stubs` (tests/test_stubs.py): do not edit
from hhc.analysis.capacity import disturbance_capacity as disturbance_capacity
from hhc.analysis.identify import identify_tmatrix as identify_tmatrix
from hhc.analysis.thrust import thrust_authority as thrust_authority
from hhc.analysis.thrust import thrust_authority_sweep as thrust_authority_sweep
from hhc.controllers.base import OpenLoopInput as OpenLoopInput
from hhc.controllers.registry import BuildContext as BuildContext
from hhc.controllers.registry import build_controller as build_controller
from hhc.conventions import tmatrix_from_response as tmatrix_from_response
from hhc.core.bladeframe import peak_blade_deflection as peak_blade_deflection
from hhc.core.discrete import discretize as discretize
from hhc.core.disturbance import AirloadDisturbance as AirloadDisturbance
from hhc.core.disturbance import Disturbance as Disturbance
from hhc.core.disturbance import HubDisturbance as HubDisturbance
from hhc.core.disturbance import Noise as Noise
from hhc.core.harmonics import harmonic_analyzer as harmonic_analyzer
from hhc.core.periodic import PeriodicPlant as PeriodicPlant
from hhc.core.plant import Actuator as Actuator
from hhc.core.plant import Plant as Plant
from hhc.core.plant import make_plant as make_plant
from hhc.core.results import SimulationResult as SimulationResult
from hhc.core.simulation import simulate as simulate
from hhc.errors import CalibrationError as CalibrationError
from hhc.errors import DesignError as DesignError
from hhc.errors import HHCError as HHCError
from hhc.errors import InputError as InputError
from hhc.errors import InputTypeError as InputTypeError
from hhc.errors import MissingFileError as MissingFileError
from hhc.errors import MissingRotorFileError as MissingRotorFileError
from hhc.errors import MissingScenarioFileError as MissingScenarioFileError
from hhc.errors import ModelError as ModelError
from hhc.errors import ResourceLimitError as ResourceLimitError
from hhc.errors import RotorInputError as RotorInputError
from hhc.errors import RotorInputTypeError as RotorInputTypeError
from hhc.errors import RunError as RunError
from hhc.errors import ScenarioError as ScenarioError
from hhc.errors import ScenarioTypeError as ScenarioTypeError
from hhc.models import FlightCondition as FlightCondition
from hhc.models import RotorProperties as RotorProperties
from hhc.models import build_model as build_model
from hhc.models import load_rotor as load_rotor
from hhc.models import rotor_structure as rotor_structure
from hhc.studies.comparison import compare as compare
from hhc.studies.load import load_result as load_result
from hhc.studies.run import run_scenario as run_scenario
from hhc.studies.scenario import Scenario as Scenario
from hhc.studies.scenario import default_study as default_study
from hhc.studies.scenario import load_scenario as load_scenario
from hhc.studies.scenario import scenario_from_dict as scenario_from_dict
from hhc.studies.sweeps import sweep as sweep

__version__: str
__all__: list[str]

def __dir__() -> list[str]: ...
