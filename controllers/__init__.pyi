# generated from _EXPORTS by `make stubs` (tests/test_stubs.py): do not edit
from hhc.controllers.allocation import FlapLimitedAllocator as FlapLimitedAllocator
from hhc.controllers.allocation import PositionLimitedAllocator as PositionLimitedAllocator
from hhc.controllers.base import Allocator as Allocator
from hhc.controllers.base import HarmonicController as HarmonicController
from hhc.controllers.base import Identifier as Identifier
from hhc.controllers.base import OpenLoopInput as OpenLoopInput
from hhc.controllers.base import SampledController as SampledController
from hhc.controllers.compensators import StateSpaceController as StateSpaceController
from hhc.controllers.identification import KalmanTIdentifier as KalmanTIdentifier
from hhc.controllers.identification import ProbingSignal as ProbingSignal
from hhc.controllers.identification import RLSIdentifier as RLSIdentifier
from hhc.controllers.limiters import ActuatorGroup as ActuatorGroup
from hhc.controllers.limiters import ClippedHHCAllocator as ClippedHHCAllocator
from hhc.controllers.limiters import TransitionGovernor as TransitionGovernor
from hhc.controllers.lqg import LQGController as LQGController
from hhc.controllers.lqg import LQGDesign as LQGDesign
from hhc.controllers.registry import BuildContext as BuildContext
from hhc.controllers.registry import ControllerEntry as ControllerEntry
from hhc.controllers.registry import build_controller as build_controller
from hhc.controllers.registry import controller_names as controller_names
from hhc.controllers.tmatrix import HHCDesign as HHCDesign
from hhc.controllers.tmatrix import HHCWeights as HHCWeights
from hhc.controllers.tmatrix import TMatrixController as TMatrixController

__all__: list[str]

def __dir__() -> list[str]: ...
