"""Disturbance capacity: the largest N/rev disturbance an actuator set can reduce within limits.

For a hub disturbance of a given shape (amplitudes scaled together, relative phases fixed), the
capacity is the largest scale s such that s x the disturbance can be reduced by
``reduction`` (default 90 %, :data:`hhc.defaults.CAPACITY_REDUCTION`) in steady state without
any blade exceeding its actuator limit.  It is one second-order cone program
(:meth:`hhc.controllers.allocation.FlapLimitedAllocator.max_feasible_scale`) in actuator-position
coordinates (the limits hold on the positions the blades reach, between the samples too: each
group carries its servo's hold ripple, :func:`hhc.controllers.limiters.actuator_groups`), with
the vibration index's own weighting (Wz = I).  It is reported in g as the CT amplitude at that
scale (for a disturbance without CT: the Euclidean norm of its g amplitudes).  A servoflap's
hinge-moment and flap-rate limits (:mod:`hhc.controllers.loadlimits`) bound the steady command
too.

This is distinct from the *thrust authority* of :mod:`hhc.analysis.thrust` ((C_T/sigma) per
degree of input).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hhc import defaults
from hhc.controllers.limiters import actuator_groups
from hhc.controllers.tmatrix import HHCWeights
from hhc.core.disturbance import HubDisturbance
from hhc.errors import InputError

__all__ = ["Capacity", "disturbance_capacity"]


@dataclass(frozen=True)
class Capacity:
    """The disturbance capacity of an actuator set.

    Attributes
    ----------
    scale : float
        Largest factor on the disturbance's amplitudes that can be reduced by ``reduction``.
    g : float
        That disturbance's CT amplitude [g] (the norm of its amplitudes if it has no CT).
    reduction : float
        The required reduction (fraction).
    """

    scale: float
    g: float
    reduction: float


def disturbance_capacity(
    dp, disturbance: HubDisturbance, *, P=None, reduction: float = defaults.CAPACITY_REDUCTION
) -> Capacity:
    """Disturbance capacity of the discretized plant ``dp`` for the shape of ``disturbance``.

    Parameters
    ----------
    dp : hhc.core.discrete.DiscretePlant
        The plant (its actuators, limits and trims define the feasible commands).
    disturbance : HubDisturbance
        The shape (amplitudes in g, phases); must not be zero.
    P : array_like, optional
        The position map (default ``dp.position_map()``).
    reduction : float
        Required steady-state reduction, in (0, 1].

    Returns
    -------
    Capacity
    """
    # deferred: the allocator imports clarabel and scipy.sparse
    from hhc.controllers.allocation import PositionLimitedAllocator
    from hhc.controllers.loadlimits import actuator_load_limits

    if not isinstance(disturbance, HubDisturbance):
        raise InputError(f"disturbance must be a HubDisturbance; got {type(disturbance).__name__}")
    if not any(a > 0 for a in disturbance.amplitude):
        raise InputError("the disturbance is zero: give at least one positive amplitude")
    pl = dp.plant
    P = dp.position_map() if P is None else np.asarray(P, dtype=float)
    groups = actuator_groups(pl, steps_per_rev=dp.steps_per_rev)  # with the hold ripple
    alloc = PositionLimitedAllocator(
        P,
        groups,
        HHCWeights(),
        pl.n_blades,
        pl.harmonic,
        compiled=False,
        # the servoflaps' hinge-moment and rate limits (the rate between samples too)
        load_limits=actuator_load_limits(pl, steps_per_rev=dp.steps_per_rev),
    )
    z = disturbance.coefficients(1)[0]
    scale = float(alloc.max_feasible_scale(z, dp.tmatrix(), reduction))
    ct = disturbance.amplitude[0]
    g = scale * (ct if ct > 0 else float(np.linalg.norm(disturbance.amplitude)))
    return Capacity(scale=scale, g=g, reduction=float(reduction))
