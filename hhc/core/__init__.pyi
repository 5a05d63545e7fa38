# generated from _EXPORTS by `make stubs` (tests/test_stubs.py): do not edit
from hhc.core.bladeframe import mbc_to_blades as mbc_to_blades
from hhc.core.bladeframe import peak_blade_deflection as peak_blade_deflection
from hhc.core.discrete import DiscretePlant as DiscretePlant
from hhc.core.discrete import PeriodicDiscretePlant as PeriodicDiscretePlant
from hhc.core.discrete import discretize as discretize
from hhc.core.discrete import zoh as zoh
from hhc.core.disturbance import AirloadDisturbance as AirloadDisturbance
from hhc.core.disturbance import Disturbance as Disturbance
from hhc.core.disturbance import HubDisturbance as HubDisturbance
from hhc.core.disturbance import Noise as Noise
from hhc.core.harmonics import analyzer_matrix as analyzer_matrix
from hhc.core.harmonics import harmonic_analyzer as harmonic_analyzer
from hhc.core.loads import ActuatorLoadHistories as ActuatorLoadHistories
from hhc.core.periodic import PeriodicPlant as PeriodicPlant
from hhc.core.plant import Actuator as Actuator
from hhc.core.plant import Plant as Plant
from hhc.core.plant import make_plant as make_plant
from hhc.core.results import SimulationResult as SimulationResult
from hhc.core.simulation import simulate as simulate

__all__: list[str]

def __dir__() -> list[str]: ...
