"""hhc.controllers: control laws, their interfaces and the registry that names them.

:mod:`.base` (the abstract :class:`HarmonicController`, :class:`SampledController`,
:class:`Identifier` and :class:`Allocator`, and :class:`OpenLoopInput`), :mod:`.registry`
(name -> options and builder: one name is one controller everywhere), :mod:`.tmatrix` (T-matrix
HHC algebra, the design :class:`HHCDesign` and :class:`TMatrixController`), :mod:`.identification`
(RLS and Kalman T estimates, probing), :mod:`.limiters` (actuator groups and their limits,
steady peaks, naive clipping and the transition governor), :mod:`.allocation` (convex
flap-limited allocation, also in the actuator-position frame) and :mod:`.lqg` (sampled-data
LQG with an N/rev internal model).  Controllers depend on :mod:`hhc.core` (plant, blade
frame), never on the studies or the command line.  The allocation (clarabel, scipy.sparse) and
the LQG (scipy.optimize, python-control) are imported on first use of their names.

The controller classes, their interfaces, the design object and the registry's
:func:`build_controller` and :class:`BuildContext` are exported here (imported on first use, so
that importing the registry does not load cvxpy or python-control).
"""

from __future__ import annotations

from hhc._lazy import lazy_exports

_EXPORTS = {
    # interfaces
    "Allocator": "hhc.controllers.base",
    "HarmonicController": "hhc.controllers.base",
    "Identifier": "hhc.controllers.base",
    "OpenLoopInput": "hhc.controllers.base",
    "SampledController": "hhc.controllers.base",
    # the registry
    "BuildContext": "hhc.controllers.registry",
    "ControllerEntry": "hhc.controllers.registry",
    "build_controller": "hhc.controllers.registry",
    "controller_names": "hhc.controllers.registry",
    # controllers and their design
    "HHCDesign": "hhc.controllers.tmatrix",
    "HHCWeights": "hhc.controllers.tmatrix",
    "TMatrixController": "hhc.controllers.tmatrix",
    "LQGController": "hhc.controllers.lqg",
    "LQGDesign": "hhc.controllers.lqg",
    "StateSpaceController": "hhc.controllers.compensators",
    # allocators and limiters
    "FlapLimitedAllocator": "hhc.controllers.allocation",
    "PositionLimitedAllocator": "hhc.controllers.allocation",
    "ActuatorGroup": "hhc.controllers.limiters",
    "ClippedHHCAllocator": "hhc.controllers.limiters",
    "TransitionGovernor": "hhc.controllers.limiters",
    # identifiers
    "KalmanTIdentifier": "hhc.controllers.identification",
    "ProbingSignal": "hhc.controllers.identification",
    "RLSIdentifier": "hhc.controllers.identification",
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
