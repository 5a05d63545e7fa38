"""The transition governor along a chain of updates near the limit: each step's fraction is
the exact transition bound's decision (:meth:`TransitionGovernor.peak_bound`, evaluated
afresh with exact peaks), while the governor itself carries the last step's steady bound
to the next call, an upper bound from the sampled deflection (Bernstein-Szego) where that
already settles the step, the exact peak otherwise."""

from __future__ import annotations

import numpy as np
import pytest

from hhc import defaults
from hhc.controllers.limiters import ActuatorGroup, TransitionGovernor, amplitude_sum
from hhc.core.bladeframe import peak_blade_deflection
from hhc.core.intersample import hold_envelope

K = defaults.STEPS_PER_REV
LIMIT = defaults.SERVOFLAP_LIMIT_DEG
W, ZETA = defaults.SERVOFLAP_BANDWIDTH_PER_REV, defaults.SERVOFLAP_DAMPING


@pytest.mark.parametrize("n_blades, harmonic", [(3, 3), (4, 4)], ids=str)
def test_chain_of_steps_takes_the_exact_bounds_decision(n_blades, harmonic):
    """A closed-loop-like chain (the applied command of each step is the next step's old
    command, as TMatrixController applies it): commands drift along and towards the limit
    (steady bound 98-100 % of it), each step a small rotation and growth, every third a
    quarter turn (a large step along the limit).  The whole step is
    taken exactly when its exact bound is within the limit; otherwise the shortened step's
    bound is within it and the whole step's is not."""
    env = hold_envelope(W, ZETA, harmonic, K)
    g = ActuatorGroup("flap", tuple(range(6)), LIMIT, trim_deg=(0.3, -0.2, 0.1), ripple=env.ripple)
    gov = TransitionGovernor(None, [g], n_blades, harmonic, {"flap": env})
    rng = np.random.default_rng(5)
    v = rng.normal(size=6)

    def steady(x):
        peak = float(peak_blade_deflection(x, n_blades, harmonic, trim=g.trim_deg))
        return peak + env.ripple * float(amplitude_sum(x))

    v *= 0.98 * (LIMIT - g.trim_peak_deg) / (steady(v) - g.trim_peak_deg)
    while gov.peak_bound(v, v)["flap"] > LIMIT:
        v *= 0.998
    whole = short = 0
    for k in range(80):
        phase = np.pi / 2 if k % 3 == 2 else 0.03  # now and then a step along the limit
        c, s = np.cos(phase), np.sin(phase)
        rot = np.kron(np.eye(3), [[c, -s], [s, c]])
        target = rot @ v * (1.005 + 0.01 * rng.normal()) + 0.02 * rng.normal(size=6)
        while gov.peak_bound(target, target)["flap"] > LIMIT:  # the steady bound within it,
            target *= 0.998  # as the allocator keeps it
        lam = gov.fraction(v, target)[0]
        bound = gov.peak_bound(v, target)["flap"]
        if lam == 1.0:
            assert bound <= LIMIT + 1e-9, k
            whole += 1
        else:
            assert bound > LIMIT, k
            assert gov.peak_bound(v, v + lam * (target - v))["flap"] <= LIMIT + 1e-9, k
            short += 1
        v = v + lam * (target - v)
    assert whole >= 20 and short >= 5, (whole, short)
