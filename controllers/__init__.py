"""hhc.controllers: control laws, their interfaces and the registry that names them.

:mod:`.base` (the abstract :class:`HarmonicController`, :class:`SampledController`,
:class:`Identifier` and :class:`Allocator`, and :class:`OpenLoopInput`), :mod:`.registry`
(name -> options and builder: one name is one controller everywhere), :mod:`.hhc` (T-matrix
HHC algebra and :class:`TMatrixHHC`), :mod:`.identification` (RLS and Kalman T estimates,
probing), :mod:`.allocation` (convex flap-limited allocation), :mod:`.limiters` (the
actuator-position frame and naive clipping) and :mod:`.lqg` (sampled-data LQG with an N/rev
internal model).  Controllers depend on :mod:`hhc.core` (plant, blade frame), never on the
studies or the command line; cvxpy and python-control are imported by the modules that need
them.
"""

from hhc.controllers.base import (
    Allocator,
    HarmonicController,
    Identifier,
    OpenLoopInput,
    SampledController,
)

__all__ = [
    "Allocator",
    "HarmonicController",
    "Identifier",
    "OpenLoopInput",
    "SampledController",
]
