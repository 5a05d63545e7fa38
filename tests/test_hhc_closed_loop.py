"""T-matrix HHC on the simulated rotor: predicted convergence vs observed, phase-error bound.

Reference: the quasi-static theory of the relaxed T-matrix update (Johnson, NASA TP-1996,
1982): with Wu = Wdu = 0 and a square T, a model T_hat = T e^{j phi} gives the update map
I - alpha e^{-j phi} I, spectral radius |1 - alpha e^{-j phi}|, so the loop converges iff
cos(phi) > alpha / 2 (75.52 deg at alpha = 0.5).  On the dynamic rotor the quasi-static
picture holds once the rotor has settled between updates; here the controller waits 4
revolutions and updates every 5, and the hub disturbance is output-additive, so the observed
per-update contraction of the vibration index must equal the prediction closely.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hhc.controllers.tmatrix import HHCWeights, TMatrixController, max_phase_error_deg, rotate_phase
from hhc.core.discrete import discretize
from hhc.core.disturbance import HubDisturbance
from hhc.core.plant import make_plant
from hhc.core.simulation import simulate
from hhc.models import FlightCondition

ALPHA = 0.5
WEIGHTS = HHCWeights(1.0, 0.0, 0.0)
DIST = HubDisturbance(amplitude=(0.02, 0.01, 0.01), phase_deg=(10.0, 40.0, 70.0))


@pytest.fixture(scope="module")
def dplant():
    p = make_plant("ch47-model", FlightCondition(0.2), actuators="servoflap")
    return discretize(p, 64)


def _run(dp, phi_deg, updates=10):
    T = dp.tmatrix()
    ctl = TMatrixController(
        rotate_phase(T, phi_deg), weights=WEIGHTS, alpha=ALPHA, update_every=5, settle_revs=4
    )
    predicted = ctl.quasi_static_spectral_radius(T)
    res = simulate(dp, ctl, revolutions=5 * updates + 5, disturbance=DIST)
    revs = np.array([h["rev"] for h in ctl.history])
    v = res.vibration[revs]
    return predicted, v[1:] / v[:-1]


def test_phase_bound_is_analytic(dplant):
    """max_phase_error_deg equals arccos(alpha/2) for Wu = Wdu = 0 and square T."""
    bound = max_phase_error_deg(dplant.tmatrix(), WEIGHTS, alpha=ALPHA)
    assert bound == pytest.approx(math.degrees(math.acos(ALPHA / 2)), abs=0.05)


@pytest.mark.parametrize("phi", [0.0, 30.0, 55.0, 65.0, 80.0], ids=lambda p: f"phi={p:g}")
def test_observed_contraction_matches_prediction(dplant, phi):
    """Per-update ratio of the vibration index equals the predicted spectral radius to 1e-3
    (the residual rotor transient after a 4-revolution wait is below that)."""
    predicted, ratios = _run(dplant, phi)
    assert predicted == pytest.approx(abs(1 - ALPHA * np.exp(-1j * math.radians(phi))), rel=1e-9)
    assert np.allclose(ratios[2:], predicted, rtol=1e-3)


def test_inside_bound_converges_outside_diverges(dplant):
    bound = max_phase_error_deg(dplant.tmatrix(), WEIGHTS, alpha=ALPHA)
    rho_in, r_in = _run(dplant, bound - 5.0, updates=12)
    rho_out, r_out = _run(dplant, bound + 5.0, updates=12)
    assert rho_in < 1 < rho_out
    assert np.all(r_in < 1) and np.prod(r_in) < 0.7  # converging
    assert np.all(r_out > 1) and np.prod(r_out) > 1.4  # diverging
