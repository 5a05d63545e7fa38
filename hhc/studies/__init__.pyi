# generated from _EXPORTS by `make stubs` (tests/test_stubs.py): do not edit
from hhc.studies.comparison import ComparisonResult as ComparisonResult
from hhc.studies.comparison import compare as compare
from hhc.studies.load import load_result as load_result
from hhc.studies.run import RunResult as RunResult
from hhc.studies.run import run_scenario as run_scenario
from hhc.studies.scenario import ControllerSpec as ControllerSpec
from hhc.studies.scenario import Scenario as Scenario
from hhc.studies.scenario import build as build
from hhc.studies.scenario import default_study as default_study
from hhc.studies.scenario import load_scenario as load_scenario
from hhc.studies.scenario import scenario_from_dict as scenario_from_dict
from hhc.studies.sweeps import SweepResult as SweepResult
from hhc.studies.sweeps import sweep as sweep

__all__: list[str]

def __dir__() -> list[str]: ...
