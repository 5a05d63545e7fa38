"""hhc.controllers: control laws, their interfaces and the registry that names them.

:mod:`.base` (the abstract :class:`HarmonicController`, :class:`SampledController`,
:class:`Identifier` and :class:`Allocator`, and :class:`OpenLoopInput`), :mod:`.registry`
(name -> options and builder: one name is one controller everywhere), :mod:`.hhc` (T-matrix
HHC algebra, the design :class:`HHCDesign` and :class:`TMatrixHHC`), :mod:`.identification`
(RLS and Kalman T estimates, probing), :mod:`.limiters` (actuator groups and their limits,
steady peaks, naive clipping and the transition governor), :mod:`.allocation` (convex
flap-limited allocation, also in the actuator-position frame) and :mod:`.lqg` (sampled-data
LQG with an N/rev internal model).  Controllers depend on :mod:`hhc.core` (plant, blade
frame), never on the studies or the command line.  The allocation (clarabel, scipy.sparse) and
the LQG (scipy.optimize, python-control) are imported on first use of their names.
"""

from hhc._lazy import lazy_exports
from hhc.controllers.base import (
    Allocator,
    HarmonicController,
    Identifier,
    OpenLoopInput,
    SampledController,
)
from hhc.controllers.hhc import HHCDesign, HHCWeights, TMatrixHHC
from hhc.controllers.identification import KalmanTIdentifier, ProbingSignal, RLSIdentifier
from hhc.controllers.limiters import ActuatorGroup, ClippedHHCAllocator, TransitionGovernor
from hhc.controllers.registry import (
    CONTROLLERS,
    BuildContext,
    ControllerEntry,
    build_controller,
    controller_names,
)

_LAZY = {
    "FlapLimitedAllocator": "hhc.controllers.allocation",
    "PositionLimitedAllocator": "hhc.controllers.allocation",
    "LQGController": "hhc.controllers.lqg",
    "LQGDesign": "hhc.controllers.lqg",
}

__all__ = [
    "CONTROLLERS",
    "ActuatorGroup",
    "Allocator",
    "BuildContext",
    "ClippedHHCAllocator",
    "ControllerEntry",
    "FlapLimitedAllocator",
    "HHCDesign",
    "HHCWeights",
    "HarmonicController",
    "Identifier",
    "KalmanTIdentifier",
    "LQGController",
    "LQGDesign",
    "OpenLoopInput",
    "PositionLimitedAllocator",
    "ProbingSignal",
    "RLSIdentifier",
    "SampledController",
    "TMatrixHHC",
    "TransitionGovernor",
    "build_controller",
    "controller_names",
]

__getattr__, __dir__ = lazy_exports(globals(), _LAZY)
