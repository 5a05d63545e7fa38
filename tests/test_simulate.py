"""Simulation bookkeeping: blade-frame deflections, limits, disturbances, noise, errors."""

from __future__ import annotations

import numpy as np
import pytest

from hhc.controllers.base import OpenLoopInput
from hhc.core.bladeframe import mbc_to_blades, peak_blade_deflection
from hhc.core.discrete import discretize
from hhc.core.disturbance import HubDisturbance, Noise
from hhc.core.plant import Actuator, make_plant
from hhc.core.simulation import simulate
from hhc.errors import InputError
from hhc.models import FlightCondition


@pytest.fixture(scope="module")
def dplant():
    p = make_plant(
        "ch47-model",
        FlightCondition(0.2),
        actuators="servoflap",
        servoflap=Actuator(bandwidth_per_rev=10.0, damping=0.7, limit_deg=2.0),
    )
    return discretize(p, 64)


def test_blade_deflection_is_mbc_of_positions(dplant):
    """Blade q deflection = x0 + xc cos psi_q + xs sin psi_q of the actuator positions
    (checked against hhc.core.bladeframe.mbc_to_blades, written independently)."""
    u = np.array([0.5, -0.2, 0.3, 0.1, -0.4, 0.25])
    res = simulate(dplant, OpenLoopInput(u), revolutions=30)
    pos = res.positions
    ref = mbc_to_blades(pos[:, 0], pos[:, 1], pos[:, 2], res.psi, 3)
    assert np.allclose(res.blade_deflection["servoflap"], ref, atol=1e-13)


def test_steady_peak_matches_harmonic_peak(dplant):
    """In steady state the actuator positions are N/rev sinusoids with harmonics P u (P from
    the lifted map); the simulated peak over a revolution approaches the continuous-azimuth
    peak of those harmonics from below, within the sampling error of 64 samples/rev."""
    u = np.array([0.5, -0.2, 0.3, 0.1, -0.4, 0.25])
    res = simulate(dplant, OpenLoopInput(u), revolutions=40)
    K = dplant.steps_per_rev
    pos = res.positions[-K:]
    psi = res.psi[-K:]
    c = 2.0 / K * (np.cos(3 * psi) @ pos)
    s = 2.0 / K * (np.sin(3 * psi) @ pos)
    u6 = np.ravel(np.column_stack([c, s]))
    exact = peak_blade_deflection(u6, 3, 3)
    sampled = res.sampled_peak_deflection["servoflap"][-1]
    assert sampled <= exact * (1 + 1e-9)
    assert sampled >= exact * np.cos(4 * np.pi / K)  # Bernstein-Szego sampling bound


def test_limit_events(dplant):
    u = np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    res = simulate(dplant, OpenLoopInput(u), revolutions=10)
    assert res.limit_violations()["servoflap"] > 0
    assert any(e["kind"] == "limit" for e in res.events)
    s = res.summary
    for key in (
        "baseline_vibration_g",
        "final_vibration_g",
        "vibration_reduction_percent",
        "peak_deflection_deg",
        "limit_deg",
        "limit_violations",
        "revolutions",
    ):
        assert key in s
    assert s["limit_deg"] == {"servoflap": 2.0}


def test_drift_and_step_disturbance_coefficients():
    d = HubDisturbance(
        amplitude=(0.1, 0.0, 0.0),
        phase_deg=(0.0, 0.0, 0.0),
        growth_per_rev=0.01,
        phase_rate_deg_per_rev=1.0,
        step_rev=5,
        step_scale=2.0,
        step_phase_deg=90.0,
    )
    c = d.coefficients(8)
    amp = np.hypot(c[:, 0], c[:, 1])
    assert np.allclose(amp[:5], 0.1 * 1.01 ** np.arange(5))
    assert np.allclose(amp[5:], 0.2 * 1.01 ** np.arange(5, 8))
    phase = np.degrees(np.arctan2(-c[:, 1], c[:, 0]))
    assert np.allclose(phase[:5], np.arange(5))
    assert np.allclose(phase[5:], np.arange(5, 8) + 90)


def test_baseline_tracks_drifting_disturbance(dplant):
    """Open loop, the measured index approaches the open-loop steady-state baseline."""
    d = HubDisturbance(amplitude=(0.1, 0.05, 0.0), phase_rate_deg_per_rev=0.5)
    res = simulate(dplant, None, revolutions=30, disturbance=d)
    assert np.allclose(res.vibration, res.baseline, rtol=1e-12)  # output-additive: no lag
    assert res.reduction_percent() == pytest.approx(0.0, abs=1e-9)


def test_noise_is_seeded(dplant):
    d = HubDisturbance(amplitude=(0.05, 0.0, 0.0))
    a = simulate(
        dplant, None, revolutions=5, disturbance=d, noise=Noise((0.01, 0.01, 0.01), seed=4)
    )
    b = simulate(
        dplant, None, revolutions=5, disturbance=d, noise=Noise((0.01, 0.01, 0.01), seed=4)
    )
    c = simulate(
        dplant, None, revolutions=5, disturbance=d, noise=Noise((0.01, 0.01, 0.01), seed=5)
    )
    assert np.array_equal(a.outputs, b.outputs)
    assert not np.array_equal(a.outputs, c.outputs)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"revolutions": 0}, "revolutions"), ({"revolutions": -3}, "revolutions")],
)
def test_bad_simulation_arguments(dplant, kwargs, match):
    with pytest.raises(InputError, match=match):
        simulate(dplant, None, **kwargs)


def test_bad_steps_per_rev():
    p = make_plant("ch47-model", actuators="servoflap")
    with pytest.raises(InputError, match="steps_per_rev"):
        discretize(p, 6)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"amplitude": (-0.1, 0, 0)}, "amplitudes"),
        ({"amplitude": (0.1, 0)}, "three"),
        ({"amplitude": (float("nan"), 0, 0)}, "finite"),
        ({"step_rev": -1}, "step_rev"),
    ],
)
def test_bad_disturbance(kwargs, match):
    with pytest.raises(InputError, match=match):
        HubDisturbance(**kwargs)
