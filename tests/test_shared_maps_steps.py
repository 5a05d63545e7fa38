"""The step maps' flap-independent block is composed and expanded once per rotor and flight
condition (issue 20, item 2): the periodic plant's step map F over 2 pi / K is the product of
its sub-step maps, block upper triangular with the states ordered [rotor and swashplate servo,
flap servos] (A(psi) does not depend on the servoflap, thesis Eqs. 2.49, 2.51, 2.66), so its
rotor-and-swashplate block is the same for every flap span and only the flap columns are
composed per span (:class:`hhc.models.ltp.SharedBlock`, ``step_hits``).

Checked against each plant's own unshared discretization: relative 1e-12 on every map (both
are the same sixth-order Magnus integration to tol = 1e-10, composed in another order, so any
difference is round-off; a different sub-step or sample count would show as ~1e-11), and the
accuracy figures that steer the refinement (error estimate, Fourier tail) agree to 1e-9.
"""

from __future__ import annotations

import numpy as np
import pytest

from hhc.core.discrete import discretize, shared_block
from hhc.core.periodic import PeriodicPlant
from hhc.core.plant import make_plant
from hhc.models import FlightCondition, build_model, rotor_structure

SPANS = ([0.45, 0.65], [0.55, 0.75], [0.75, 0.95])
MAPS = ("Phi_j", "Gamma_j", "G_air", "Phi_rev", "L_u", "L_air", "Z_x", "Z_u")


def _rel(a, b) -> float:
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


@pytest.fixture(scope="module")
def plants():
    st = rotor_structure("ch47-model")
    fl = FlightCondition(mu=0.35)
    return [
        PeriodicPlant.of(make_plant(build_model(st, fl, flaps=[s]), actuators="both"))
        for s in SPANS
    ]


@pytest.mark.parametrize("symmetry", [True, False], ids=["blade-symmetry", "all-samples"])
def test_step_block_is_composed_once_and_exact(plants, symmetry):
    """Seeded by the first span, the other two take the kept step block, and their maps equal
    their own unshared discretizations."""
    block = shared_block(plants[0])
    discretize(plants[0], 64, symmetry=symmetry, shared=block)
    block.seeding = False
    assert block.step_hits == 0  # the seeding plant composes its own maps in full
    for k, p in enumerate(plants[1:], start=1):
        got = discretize(p, 64, symmetry=symmetry, shared=block)
        assert block.step_hits == k
        own = discretize(p, 64, symmetry=symmetry)
        for key in ("substeps", "n_samples"):
            assert got.maps_info[key] == own.maps_info[key], key
        for key in ("error_estimate", "fourier_tail"):
            assert got.maps_info[key] == pytest.approx(own.maps_info[key], rel=1e-9), key
        for name in MAPS:
            assert _rel(getattr(got, name), getattr(own, name)) < 1e-12, (SPANS[k], name)


def test_another_step_count_is_composed_in_full(plants):
    """A plant discretized at a step count the seeding plant did not use gets no kept step
    block (its sub-step maps differ), and its maps are its own."""
    block = shared_block(plants[0])
    discretize(plants[0], 64, shared=block)
    block.seeding = False
    got = discretize(plants[1], 48, shared=block)
    assert block.step_hits == 0
    own = discretize(plants[1], 48)
    for name in MAPS:
        assert _rel(getattr(got, name), getattr(own, name)) < 1e-14, name
