"""An actuator subset cut out of the plant and the discretization with both actuators
(hhc.core.subsets) equals the subset's own plant and discretization, and is what scenarios
simulate.

The reference is the independent computation: ``make_plant`` / ``PeriodicPlant.of`` with the
subset's actuators only, and ``discretize`` of it (the periodic one at
its tolerance, 1e-10 per step map).  The cut must agree with it to that tolerance in every map
and in the N/rev T-matrix, for each subset and both plant kinds, including the maps of
continuous sinusoidal commands.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hhc.controllers.base import OpenLoopInput
from hhc.core.discrete import DiscretePlant, PeriodicDiscretePlant, discretize
from hhc.core.disturbance import Disturbance, HubDisturbance
from hhc.core.periodic import PeriodicPlant
from hhc.core.plant import SERVOFLAP_DEFAULT, Actuator, make_plant
from hhc.core.simulation import simulate
from hhc.core.subsets import actuator_subset, subset_plant
from hhc.errors import InputError
from hhc.models import FlightCondition, build_model, rotor_structure
from hhc.studies.scenario import default_study, plant_of

K = 32  # steps per revolution (> 2 (N + 1)); fewer steps than the default keep this quick


@pytest.fixture(scope="module")
def model():
    return build_model(rotor_structure("ch47-model"), FlightCondition(mu=0.3))


@pytest.fixture(scope="module")
def both(model):
    return discretize(PeriodicPlant.of(make_plant(model, actuators="both")), K, exact_commands=True)


def _assert_same_maps(direct, cut, kind, n_fields):
    compared = 0
    for f in dataclasses.fields(kind):
        a, b = getattr(direct, f.name), getattr(cut, f.name)
        if not isinstance(a, np.ndarray):
            continue
        assert a.shape == b.shape, f.name
        scale = max(float(np.abs(a).max()), 1e-6)  # Hpos_air is round-off (~1e-16) only
        assert np.abs(a - b).max() <= 1e-9 * scale, f.name
        compared += 1
    assert compared == n_fields


def _assert_same_plant(direct, sub):
    for name in ("A", "B", "C", "D", "C_pos", "B_alpha", "D_alpha"):
        np.testing.assert_array_equal(getattr(sub, name), getattr(direct, name), err_msg=name)
    assert sub.input_names == direct.input_names and sub.state_names == direct.state_names
    assert sub.groups == direct.groups and sub.info == direct.info


@pytest.mark.parametrize("actuators", ["servoflap", "swashplate", "both"])
def test_lti_subset_plant_and_cut(model, actuators):
    """The LTI plant with fewer actuators is make_plant's, entry for entry; its cut
    discretization is discretize's to round-off."""
    full = make_plant(model, actuators="both")
    direct = make_plant(model, actuators=actuators)
    sub = subset_plant(full, actuators)
    _assert_same_plant(direct, sub)
    cut = actuator_subset(discretize(full, K), sub)
    _assert_same_maps(discretize(direct, K), cut, DiscretePlant, 19)
    np.testing.assert_allclose(cut.tmatrix(), discretize(direct, K).tmatrix(), rtol=1e-12)


@pytest.mark.parametrize("actuators", ["servoflap", "swashplate"])
def test_periodic_subset_plant(model, actuators):
    """The periodic plant with fewer actuators around the same rotor object is
    PeriodicPlant.of's: the same matrices at any azimuth, signals and groups."""
    full = PeriodicPlant.of(make_plant(model, actuators="both"))
    direct = PeriodicPlant.of(make_plant(model, actuators=actuators))
    sub = subset_plant(full, actuators)
    assert sub.rotor is full.rotor
    _assert_same_plant(direct.lti, sub.lti)
    np.testing.assert_array_equal(sub.C_pos, direct.C_pos)
    assert sub.state_names == direct.state_names and sub.info == direct.info
    psi = np.array([0.0, 0.7, 2.9])
    a, b = direct.matrices(psi), sub.matrices(psi)
    for f in ("A", "B", "B_alpha", "C", "D", "D_alpha"):
        np.testing.assert_array_equal(getattr(b, f), getattr(a, f), err_msg=f)


def test_subset_plant_errors(model):
    swash = make_plant(model, actuators="swashplate")
    with pytest.raises(InputError, match="no servoflap to keep"):
        subset_plant(swash, "servoflap")
    with pytest.raises(InputError, match="allowed: swashplate, servoflap, both"):
        subset_plant(swash, "flap")
    with pytest.raises(InputError, match="needs a Plant or a PeriodicPlant"):
        subset_plant(None, "servoflap")


@pytest.mark.parametrize("actuators", ["servoflap", "swashplate"])
def test_cut_equals_the_subset_discretization(model, both, actuators):
    plant = subset_plant(both.plant, actuators)
    direct = discretize(
        PeriodicPlant.of(make_plant(model, actuators=actuators)), K, exact_commands=True
    )
    cut = actuator_subset(both, plant)
    assert cut.plant is plant and cut.steps_per_rev == K
    _assert_same_maps(direct, cut, PeriodicDiscretePlant, 28)
    for hold in ("zoh", "exact"):
        T, Tc = direct.tmatrix(hold=hold), cut.tmatrix(hold=hold)
        assert np.abs(T - Tc).max() <= 1e-9 * np.abs(T).max()
    rho = direct.maps_info["floquet_spectral_radius"]
    assert cut.maps_info["floquet_spectral_radius"] == pytest.approx(rho, rel=1e-9)


def test_cut_simulates_like_the_subset(model, both):
    """A 3/rev flap command against a hub disturbance: the same vibration and blade deflection
    histories on the cut as on the subset's own discretization."""
    plant = PeriodicPlant.of(make_plant(model, actuators="servoflap"))
    dist = Disturbance(hub=HubDisturbance(amplitude=(0.05, 0.02, 0.02)))
    runs = [
        simulate(
            dp, OpenLoopInput([1.0, 0.5, 0.0, 0.3, -0.2, 0.0]), revolutions=6, disturbance=dist
        )
        for dp in (discretize(plant, K), actuator_subset(both, plant))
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
        actuator_subset(
            both, PeriodicPlant.of(make_plant(model, actuators="servoflap", servoflap=other))
        )
    for flight, flaps in ((FlightCondition(mu=0.2), None), (FlightCondition(mu=0.3), [[0.5, 0.7]])):
        other_rotor = build_model(rotor_structure("ch47-model"), flight, flaps=flaps)
        with pytest.raises(InputError, match="rotor, flight condition or flaps"):
            actuator_subset(both, PeriodicPlant.of(make_plant(other_rotor, actuators="servoflap")))
    with pytest.raises(InputError, match="needs a DiscretePlant and a Plant"):
        actuator_subset(None, PeriodicPlant.of(make_plant(model, actuators="servoflap")))
    with pytest.raises(InputError, match="needs a DiscretePlant and a Plant"):
        actuator_subset(both, make_plant(model, actuators="servoflap"))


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
        assert plants[a].plant.rotor is plants["both"].plant.rotor
        assert plants[a].plant.info["actuators"] == a
    assert plants["servoflap"].plant.groups[0].actuator == SERVOFLAP_DEFAULT
