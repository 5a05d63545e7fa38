"""One convention for every plant's python-control view (issue 21, item 2).

Every ``state_space``, ``frequency_response`` and ``tmatrix`` of :class:`Plant`,
:class:`DiscretePlant`, :class:`PeriodicPlant` and :class:`PeriodicDiscretePlant` takes the
same ``units`` argument with the same default, g (the controllers' units); the old boolean
``g_units`` still works for one release with a :class:`DeprecationWarning`.  Frequency
responses are python-control's :class:`control.FrequencyResponseData` (outputs, inputs,
frequencies), checked against :func:`control.frequency_response` of the plant's own state
space; the continuous and the sampled plant have distinct system names; both result types
give their summary as a dict property.

The reference of the unit conversion is the plant's 1 g reference itself (the definition of
"g units": CT / C_T0, CM and CL / (e C_T0)); the reference of the response shape and values is
python-control's independent evaluation of the state space, to round-off.
"""

from __future__ import annotations

import warnings

import control
import numpy as np
import pytest

from hhc.controllers.base import OpenLoopInput
from hhc.core.discrete import discretize
from hhc.core.periodic import PeriodicPlant
from hhc.core.simulation import simulate
from hhc.core.steady import output_harmonics, steady_harmonics
from hhc.errors import InputError
from hhc.studies.run import run_scenario
from hhc.studies.scenario import default_study, plant_of

K_STEPS = 32
W = np.array([0.5, 3.0, 1.0, 6.0])  # per rev, unsorted on purpose (python-control sorts)


def _frd(f):
    """The response array of a FrequencyResponseData: ``frdata`` (python-control >= 0.10.2,
    where ``fresp`` is deprecated) or ``fresp`` (the declared minimum, 0.10.1)."""
    return f.frdata if hasattr(f, "frdata") else f.fresp


@pytest.fixture(scope="module")
def plants():
    """The model CH-47 servoflap plant in hover and its ZOH sampling, and the periodic plant
    at mu = 0.1 with its sampling (exact command maps)."""
    pl, dp = plant_of(default_study().with_values({"flight.mu": 0.0}))
    pp, _ = plant_of(default_study().with_values({"flight.mu": 0.1}))
    assert isinstance(pp, PeriodicPlant)  # forward flight runs the periodic rotor
    return pl, dp, pp, discretize(pp, K_STEPS, exact_commands=True)


def _gref(pl):
    return np.asarray(pl.g_reference, dtype=float)


def test_state_space_defaults_to_g_for_both_plants(plants):
    """dcgain of the default state space equals the "coefficient" one divided by the 1 g
    reference, output by output, for the continuous and the sampled plant alike (the issue
    found a factor of ~118 between their defaults)."""
    pl, dp, _, _ = plants
    g = _gref(pl)
    for sys_g, sys_c in (
        (pl.state_space(), pl.state_space(units="coefficient")),
        (dp.state_space(), dp.state_space(units="coefficient")),
    ):
        Kg, Kc = np.asarray(control.dcgain(sys_g)), np.asarray(control.dcgain(sys_c))
        np.testing.assert_allclose(Kg, Kc / g[:, None], rtol=1e-12, atol=0)
    # the two defaults now agree with each other: the ZOH holds a constant exactly
    Kd, Kp = (
        np.asarray(control.dcgain(dp.state_space())),
        np.asarray(control.dcgain(pl.state_space())),
    )
    np.testing.assert_allclose(Kd, Kp, rtol=1e-9, atol=1e-12 * np.abs(Kp).max())


@pytest.mark.parametrize("which", ["continuous", "sampled"])
def test_frequency_response_is_python_controls(plants, which):
    """Same shape (outputs, inputs, F), order of frequencies, values and signal names as
    control.frequency_response of the plant's own state space, in both units."""
    pl, dp, _, _ = plants
    obj = pl if which == "continuous" else dp
    for units in ("g", "coefficient"):
        mine = obj.frequency_response(W, units=units)
        ref = control.frequency_response(obj.state_space(units=units), W)
        assert isinstance(mine, control.FrequencyResponseData)
        assert _frd(mine).shape == _frd(ref).shape == (3, pl.n_inputs, W.size)
        np.testing.assert_array_equal(mine.omega, ref.omega)
        np.testing.assert_allclose(
            _frd(mine), _frd(ref), rtol=1e-9, atol=1e-12 * np.abs(_frd(ref)).max()
        )
        assert mine.input_labels == list(pl.input_names)
        assert mine.output_labels == ["CT", "CM", "CL"]
        assert mine.isdtime() == (which == "sampled")
    # the default is g: the same numbers as units="g", and coefficient = g x g_reference
    G, Gg = _frd(obj.frequency_response(W)), _frd(obj.frequency_response(W, units="g"))
    np.testing.assert_array_equal(G, Gg)
    Gc = _frd(obj.frequency_response(W, units="coefficient"))
    np.testing.assert_allclose(Gc, G * _gref(pl)[:, None, None], rtol=1e-13, atol=0)


def test_tmatrix_units_for_every_plant(plants):
    """tmatrix() is in g for all four plant kinds, and units="coefficient" is g_reference
    times larger row pair by row pair."""
    pl, dp, pp, dpp = plants
    for obj, ref in ((pl, pl), (dp, pl), (pp, pp), (dpp, pp)):
        g2 = np.repeat(_gref(ref), 2)[:, None]
        T, Tc = obj.tmatrix(), obj.tmatrix(units="coefficient")
        np.testing.assert_array_equal(T, obj.tmatrix(units="g"))
        np.testing.assert_allclose(Tc, T * g2, rtol=1e-13, atol=0)


def test_g_units_is_a_deprecated_alias(plants):
    """The old spelling gives the same numbers and warns, naming the new one; contradicting
    arguments and a non-bool flag are refused."""
    pl, dp, pp, dpp = plants
    calls = [
        (lambda **k: pl.tmatrix(**k), "Plant.tmatrix"),
        (lambda **k: dp.tmatrix(**k), "DiscretePlant.tmatrix"),
        (lambda **k: pp.tmatrix(**k), "PeriodicPlant.tmatrix"),
        (lambda **k: dpp.tmatrix(**k), "PeriodicDiscretePlant.tmatrix"),
        (lambda **k: _frd(pl.frequency_response(W, **k)), "Plant.frequency_response"),
        (lambda **k: _frd(dp.frequency_response(W, **k)), "DiscretePlant.frequency_response"),
        (lambda **k: steady_harmonics(dp, **k)["coefficients"], "steady_harmonics"),
    ]
    for call, where in calls:
        for flag, units in ((True, "g"), (False, "coefficient")):
            with pytest.warns(DeprecationWarning, match=rf"{where}\(g_units={flag}\).*units='"):
                old = call(g_units=flag)
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                new = call(units=units)
            np.testing.assert_array_equal(old, new)
        with pytest.raises(InputError, match="contradicts"):
            call(units="coefficient", g_units=True)
        with pytest.raises(InputError, match="g_units = 'yes' must be True or False"):
            call(g_units="yes")
    with pytest.raises(InputError, match="units = 'coefficients'; allowed: 'g', 'coefficient'"):
        pl.tmatrix(units="coefficients")


def test_output_harmonics_units(plants):
    """output_harmonics of a run: the default (g) times g_reference is the coefficient form."""
    pl, dp, _, _ = plants
    sim = simulate(dp, OpenLoopInput(np.full(pl.n_inputs * 2, 0.1)), revolutions=2)
    g = np.repeat(_gref(pl), 2)
    a = output_harmonics(sim)["coefficients"]
    b = output_harmonics(sim, units="coefficient")["coefficients"]
    # a harmonic is a sum over the revolution's samples: round-off relative to the largest
    np.testing.assert_allclose(b, a * g, rtol=1e-12, atol=1e-13 * np.abs(b).max())
    with pytest.warns(DeprecationWarning, match="output_harmonics"):
        np.testing.assert_array_equal(output_harmonics(sim, g_units=True)["coefficients"], a)


def test_system_names_are_distinct(plants):
    """The continuous, sampled and harmonic plants are three systems with three names, so an
    interconnection of two of them is unambiguous."""
    pl, dp, _, _ = plants
    names = [pl.state_space().name, dp.state_space().name, dp.harmonic_state_space().name]
    assert len(set(names)) == 3, names
    assert pl.frequency_response(W).name == pl.state_space().name
    assert dp.frequency_response(W).name == dp.state_space().name


def test_summary_is_a_dict_property_for_both_results():
    """SimulationResult.summary and RunResult.summary are both dict properties; the
    RunResult's contains the simulation's; calling the simulation's (the old method form)
    still works with a DeprecationWarning and returns the same dict."""
    run = run_scenario(default_study().with_values({"simulation.revolutions": 6}))
    sim_summary, run_summary = run.simulation.summary, run.summary
    assert isinstance(sim_summary, dict) and isinstance(run_summary, dict)
    assert run_summary["vibration_reduction_percent"] == sim_summary["vibration_reduction_percent"]
    with pytest.warns(DeprecationWarning, match="summary is a property"):
        called = run.simulation.summary()
    assert called == dict(sim_summary) and type(called) is dict
