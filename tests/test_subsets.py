"""An actuator subset cut out of the discretized periodic plant with both actuators
(hhc.core.subsets) equals the subset's own discretization, and is what scenarios simulate.

The reference is the independent computation: ``discretize_periodic`` of the plant built with
the subset's actuators only, at the same tolerance (1e-10 per step map).  The cut must agree
with it to that tolerance in every map and in the N/rev T-matrix, for each subset, including
the maps of continuous sinusoidal commands.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hhc.controllers.base import OpenLoopInput
from hhc.core.disturbance import HubDisturbance
from hhc.core.periodic import PeriodicDiscretePlant, discretize_periodic, make_periodic_plant
from hhc.core.plant import SERVOFLAP_DEFAULT, Actuator
from hhc.core.simulation import Disturbance, simulate
from hhc.core.subsets import actuator_subset
from hhc.errors import InputError
from hhc.models import FlightCondition, build_model, rotor_structure
from hhc.studies.scenario import default_study, plant_of

K = 32  # steps per revolution (> 2 (N + 1)); fewer steps than the default keep this quick


@pytest.fixture(scope="module")
def model():
    return build_model(rotor_structure("ch47-model"), FlightCondition(mu=0.3))


@pytest.fixture(scope="module")
def both(model):
    return discretize_periodic(make_periodic_plant(model, actuators="both"), K, exact_commands=True)


@pytest.mark.parametrize("actuators", ["servoflap", "swashplate"])
def test_cut_equals_the_subset_discretization(model, both, actuators):
    plant = make_periodic_plant(model, actuators=actuators)
    direct = discretize_periodic(plant, K, exact_commands=True)
    cut = actuator_subset(both, plant)
    assert cut.plant is plant and cut.steps_per_rev == K
    compared = 0
    for f in dataclasses.fields(PeriodicDiscretePlant):
        a, b = getattr(direct, f.name), getattr(cut, f.name)
        if not isinstance(a, np.ndarray):
            continue
        assert a.shape == b.shape, f.name
        scale = max(float(np.abs(a).max()), 1e-300)
        assert np.abs(a - b).max() <= 1e-9 * scale, f.name
        compared += 1
    assert compared >= 25
    for hold in ("zoh", "exact"):
        T, Tc = direct.tmatrix(hold=hold), cut.tmatrix(hold=hold)
        assert np.abs(T - Tc).max() <= 1e-9 * np.abs(T).max()
    rho = direct.maps_info["floquet_spectral_radius"]
    assert cut.maps_info["floquet_spectral_radius"] == pytest.approx(rho, rel=1e-9)


def test_cut_simulates_like_the_subset(model, both):
    """A 3/rev flap command against a hub disturbance: the same vibration and blade deflection
    histories on the cut as on the subset's own discretization."""
    plant = make_periodic_plant(model, actuators="servoflap")
    dist = Disturbance(hub=HubDisturbance(amplitude=(0.05, 0.02, 0.02)))
    runs = [
        simulate(
            dp, OpenLoopInput([1.0, 0.5, 0.0, 0.3, -0.2, 0.0]), revolutions=6, disturbance=dist
        )
        for dp in (discretize_periodic(plant, K), actuator_subset(both, plant))
    ]
    a, b = runs
    np.testing.assert_allclose(b.harmonics, a.harmonics, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.vibration, a.vibration, rtol=1e-9)
    np.testing.assert_allclose(
        b.peak_deflection["servoflap"], a.peak_deflection["servoflap"], rtol=1e-9
    )


def test_cut_refuses_a_plant_that_is_not_a_subset(model, both):
    other = Actuator(bandwidth_per_rev=12.0, damping=0.7, limit_deg=5.0)
    with pytest.raises(InputError, match="actuator group 'servoflap'"):
        actuator_subset(both, make_periodic_plant(model, actuators="servoflap", servoflap=other))
    for flight, flaps in ((FlightCondition(mu=0.2), None), (FlightCondition(mu=0.3), [[0.5, 0.7]])):
        other_rotor = build_model(rotor_structure("ch47-model"), flight, flaps=flaps)
        with pytest.raises(InputError, match="rotor, flight condition or flaps"):
            actuator_subset(both, make_periodic_plant(other_rotor, actuators="servoflap"))
    with pytest.raises(InputError, match="needs a PeriodicDiscretePlant"):
        actuator_subset(None, make_periodic_plant(model, actuators="servoflap"))


def test_scenarios_share_one_periodic_discretization():
    """plant_of gives every actuator set of one rotor and flight condition its cut of the
    plant with both actuators: the periodic rotor is integrated once for the three."""
    base = default_study().with_values({"flight.mu": 0.25})
    plants = {
        a: plant_of(base.with_values({"actuators.use": a}))[1]
        for a in ("both", "servoflap", "swashplate")
    }
    assert plants["both"].maps_info.get("cut_from") is None
    for a in ("servoflap", "swashplate"):
        assert plants[a].maps_info["cut_from"] == "both"
        assert plants[a].plant.info["actuators"] == a
    assert plants["servoflap"].plant.groups[0].actuator == SERVOFLAP_DEFAULT
