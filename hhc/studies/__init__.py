"""hhc.studies: closed-loop studies described by scenarios.

:mod:`.schema` declares every scenario key (type, range, default, unit, doc); :mod:`.scenario`
reads, validates, writes and varies scenarios and builds their simulation objects;
:mod:`.run` simulates one and summarises it; :mod:`.comparison` is a grid of scenarios over
actuator sets x controllers; :mod:`.sweeps` a grid over scenario fields, serial, on local
processes or on dask.

The names below are imported on first use, so that importing one submodule (as every command
of the command line does) does not import the others and their dependencies.
"""

from __future__ import annotations

from hhc._lazy import lazy_exports

_EXPORTS = {
    "ComparisonResult": "hhc.studies.comparison",
    "ControllerSpec": "hhc.studies.scenario",
    "RunResult": "hhc.studies.run",
    "Scenario": "hhc.studies.scenario",
    "SweepResult": "hhc.studies.sweeps",
    "build": "hhc.studies.scenario",
    "compare": "hhc.studies.comparison",
    "default_study": "hhc.studies.scenario",
    "load_result": "hhc.studies.run",
    "load_scenario": "hhc.studies.scenario",
    "run_scenario": "hhc.studies.run",
    "scenario_from_dict": "hhc.studies.scenario",
    "sweep": "hhc.studies.sweeps",
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
