"""Sweeps share the periodic rotor's step maps across flap spans (issue 20, item 2).

The periodic plant's A(psi) does not depend on the servoflap (Eqs. 2.49, 2.51 and 2.66 of the
thesis put the flap in the inputs only): the rotor's, the swashplate servo's and the airload's
part of the step maps is integrated once per rotor and flight condition
(:class:`hhc.models.ltp.SharedBlock`) and only the flap actuators' columns per flap span.
Checked here against the unshared integration of every plant: the maps are exact to round-off
(relative 1e-12; both are Magnus integrations to tol = 1e-10, so a different sub-step or
sample count would show as ~1e-11) and a sweep's rows equal the rows of the same cases run with
nothing shared.
"""

from __future__ import annotations

import numpy as np
import pytest

import hhc.core.discrete as discrete
from hhc.core.discrete import discretize, shared_block
from hhc.core.periodic import PeriodicPlant
from hhc.core.plant import make_plant
from hhc.core.subsets import actuator_subset, subset_plant
from hhc.errors import InputError
from hhc.models import FlightCondition, build_model, rotor_structure
from hhc.models.ltp import SharedBlock
from hhc.studies import scenario as scenario_module
from hhc.studies.scenario import default_study
from hhc.studies.sweeps import sweep

SPANS = ([0.40, 0.60], [0.60, 0.80], [0.80, 1.00])
ACTUATORS = ("servoflap", "both")
MAPS = ("Phi_j", "Gamma_j", "G_air", "C_j", "D_j", "Phi_rev", "L_u", "L_air", "Z_x", "Z_u")


def _rel(a, b) -> float:
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


@pytest.fixture(scope="module")
def plants():
    st = rotor_structure("ch47-model")
    fl = FlightCondition(mu=0.25)
    return [
        PeriodicPlant.of(make_plant(build_model(st, fl, flaps=[s]), actuators="both"))
        for s in SPANS
    ]


def test_shared_maps_equal_the_unshared_on_six_cases(plants):
    """3 flap spans x 2 actuator sets: the maps from one shared block equal each plant's own
    unshared discretization (the servoflap-only plant is cut out of the shared one)."""
    block = shared_block(plants[0])
    assert isinstance(block, SharedBlock)
    discretize(plants[0], 64, shared=block)  # seeds the block with its own full maps
    block.seeding = False
    for p in plants:
        shared = discretize(p, 64, shared=block)
        assert shared.maps_info["substeps"] == discretize(p, 64).maps_info["substeps"]
        for acts in ACTUATORS:
            if acts == "both":
                own, cut = discretize(p, 64), shared
            else:
                sub = subset_plant(p, acts)
                own, cut = discretize(sub, 64), actuator_subset(shared, sub)
            for name in MAPS:
                assert _rel(getattr(cut, name), getattr(own, name)) < 1e-12, (acts, name)
    # the block was integrated by the first plant and reused by the other two
    assert block.hits >= 3 * block.misses > 0


def test_a_different_rotor_block_is_integrated_in_full(plants):
    """A plant whose flap-independent block differs (another advance ratio) is not given the
    kept block: its maps are its own full integration's."""
    block = shared_block(plants[0])
    discretize(plants[0], 64, shared=block)
    block.seeding = False
    other = PeriodicPlant.of(
        make_plant(
            build_model(rotor_structure("ch47-model"), FlightCondition(mu=0.3), flaps=[SPANS[0]]),
            actuators="both",
        )
    )
    hits = block.hits
    got = discretize(other, 64, shared=block)
    assert block.hits == hits
    own = discretize(other, 64)
    for name in MAPS:
        assert _rel(getattr(got, name), getattr(own, name)) < 1e-14, name


def test_nothing_to_share_without_both_groups(plants):
    assert shared_block(subset_plant(plants[0], "servoflap")) is None
    with pytest.raises(InputError, match="PeriodicPlant"):
        shared_block(plants[0].lti)


def test_sweep_rows_equal_the_unshared_runs(monkeypatch):
    """The 6-case sweep (3 flap spans x 2 actuator sets, forward flight, allocation) with the
    shared maps gives the rows of the same sweep with nothing shared, to 1e-12."""
    base = default_study().with_values(
        {"controller.name": "allocation", "flight.ct_sigma": 0.1 + 3.7e-6, "flight.mu": 0.2}
    )
    grid = {"flap_span": [f"{a:.2f}-{b:.2f}" for a, b in SPANS], "actuators": list(ACTUATORS)}
    scenario_module._discrete_plant.cache_clear()
    shared = sweep(base, grid, workers=1, progress=False)
    scenario_module._discrete_plant.cache_clear()
    monkeypatch.setattr(discrete, "shared_block", lambda plant: None)
    unshared = sweep(base, grid, workers=1, progress=False)
    assert len(shared.rows) == 6 and not shared.failures
    for a, b in zip(shared.rows, unshared.rows, strict=True):
        assert a.keys() == b.keys()
        for k, va in a.items():
            vb = b[k]
            if isinstance(va, float) and isinstance(vb, float):
                assert va == pytest.approx(vb, rel=1e-12, abs=1e-14), k
            else:
                assert va == vb, k
