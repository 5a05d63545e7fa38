"""hhc.studies: closed-loop studies described by scenarios.

:mod:`.schema` declares every scenario key (type, range, default, unit, doc); :mod:`.scenario`
reads, validates, writes and varies scenarios and builds their simulation objects;
:mod:`.run` simulates one and summarises it; :mod:`.compare` is a grid of scenarios over
actuator sets x controllers; :mod:`.sweep` a grid over scenario fields, serial, on local
processes or on dask.
"""

from hhc.studies.comparison import ComparisonResult, compare
from hhc.studies.run import RunResult, run_scenario
from hhc.studies.scenario import (
    ControllerSpec,
    Scenario,
    build,
    default_study,
    load_scenario,
    scenario_from_dict,
)
from hhc.studies.sweeps import SweepResult, sweep

__all__ = [
    "ComparisonResult",
    "ControllerSpec",
    "RunResult",
    "Scenario",
    "SweepResult",
    "build",
    "compare",
    "default_study",
    "load_scenario",
    "run_scenario",
    "scenario_from_dict",
    "sweep",
]
