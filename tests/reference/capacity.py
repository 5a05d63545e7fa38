"""A disturbance beyond the servoflap's capacity, derived from the shipped blade.

The limit tests need the clipped HHC and the allocation to sit at the +-5 deg servoflap limit.
On the first release's blade twice the default disturbance did that (1.23 x the servoflap's
disturbance capacity); the recalibrated blade has more servoflap authority, so the factor is
derived from the capacity (:func:`hhc.analysis.capacity.disturbance_capacity`, the convex
allocation's 90 % limit) instead of being fixed.
"""

from __future__ import annotations

import functools

from hhc import defaults
from hhc.analysis.capacity import disturbance_capacity
from hhc.core.discrete import discretize
from hhc.core.disturbance import HubDisturbance
from hhc.core.plant import make_plant
from hhc.models import FlightCondition

#: how far beyond the capacity (the first release's x2 case was 1.23 x its capacity)
BEYOND = 1.23


@functools.cache
def beyond_capacity(mu: float = defaults.STUDY_MU) -> tuple[float, float, float]:
    """Amplitudes [g] of the default disturbance shape at BEYOND x the servoflap's capacity
    (model CH-47, 64 steps per revolution)."""
    dp = discretize(make_plant("ch47-model", FlightCondition(mu), actuators="servoflap"), 64)
    shape = HubDisturbance(
        amplitude=defaults.HUB_DISTURBANCE_G, phase_deg=defaults.HUB_DISTURBANCE_PHASE_DEG
    )
    scale = BEYOND * disturbance_capacity(dp, shape).scale
    return tuple(scale * a for a in defaults.HUB_DISTURBANCE_G)
