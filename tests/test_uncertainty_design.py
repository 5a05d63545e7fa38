"""Robust design against a declared uncertainty set (issue 18, item 2 of the issue):
:func:`hhc.analysis.uncertainty.design_for_set` and ``hhc margins --design``.

Reference: the hand-solved scalar loop of ``tests/test_uncertainty.py`` (one complex element,
a static plant, ``Wu = 0``).  The model ``c t`` gives the command error map ``1 - alpha / c``;
the certificate is exact on the disc ``|c - c0| <= r`` enclosing ``g e^{j phi}``,
``|phi| <= phi_m``, ``g in [g1, g2]`` (``c0 = (g1 + g2) / (2 cos phi_m)``), where the Moebius
image of the disc gives the bound ``|1 - alpha c0 / (c0^2 - r^2)| + alpha r / (c0^2 - r^2)``.
The guaranteed phase tolerance of a given ``alpha`` is the ``phi_m`` at which that bound
reaches 1 (root finding here), and the nominal radius per revolution is ``|1 - alpha|``.
"""

from __future__ import annotations

import json
import math
import types

import numpy as np
import pytest
from scipy.optimize import brentq

from hhc.analysis.uncertainty import (
    NormBoundedUncertainty,
    PerElementUncertainty,
    design_for_set,
    guaranteed_phase_tolerance,
)
from hhc.cli import main
from hhc.controllers.tmatrix import HHCDesign
from hhc.errors import InputError


def _static_plant(T):
    return types.SimpleNamespace(
        Phi_rev=np.zeros((1, 1)),
        L_u=np.zeros((1, T.shape[1])),
        Z_x=np.zeros((T.shape[0], 1)),
        Z_u=T,
        plant=types.SimpleNamespace(g_reference=np.ones(T.shape[0] // 2)),
    )


@pytest.fixture(scope="module")
def scalar_plant():
    t = 0.8 * np.exp(0.3j)
    return _static_plant(np.array([[t.real, t.imag], [-t.imag, t.real]]))


def _disc_bound(phi_deg, alpha, gains=(0.9, 1.1)):
    g1, g2 = gains
    ph = math.radians(phi_deg)
    c0 = (g1 + g2) / (2 * math.cos(ph))
    r = abs(g2 * complex(math.cos(ph), math.sin(ph)) - c0)
    den = c0**2 - r**2
    return abs(1 - alpha * c0 / den) + alpha * r / den


def _hand_tolerance(alpha):
    return brentq(lambda ph: _disc_bound(ph, alpha) - 1.0, 0.01, 85.0)


def test_hand_example_picks_the_alpha_of_the_largest_guaranteed_tolerance(scalar_plant):
    alphas = (0.2, 0.3, 0.5, 0.8)
    res = design_for_set(
        scalar_plant,
        PerElementUncertainty(0.0, (0.9, 1.1)),
        max_radius_per_rev=0.75,
        alphas=alphas,
        wus=(0.0,),
        tol_deg=0.1,
    )
    rows = {c["alpha"]: c for c in res.candidates}
    assert rows[0.2]["phase_tolerance_deg"] is None  # |1 - 0.2| = 0.8 > 0.75: too slow
    for a in (0.3, 0.5, 0.8):
        assert rows[a]["radius_per_rev"] == pytest.approx(abs(1 - a), abs=1e-12)
        if rows[a]["all_plants"]:
            hand = _hand_tolerance(a)
            assert hand - 0.15 <= rows[a]["phase_tolerance_deg"] <= hand + 1e-9
    best = max((0.3, 0.5, 0.8), key=_hand_tolerance)
    assert res.design.alpha == best
    assert res.phase_tolerance_deg == pytest.approx(_hand_tolerance(best), abs=0.15)
    assert res.default_radius_per_rev == pytest.approx(0.5, abs=1e-12)  # alpha 0.5 defaults
    assert res.default_phase_tolerance_deg == pytest.approx(_hand_tolerance(0.5), abs=0.15)
    # the winner is proven at its tolerance: the certificate agrees
    d = HHCDesign(alpha=best)
    again = guaranteed_phase_tolerance(
        scalar_plant, d, PerElementUncertainty(0.0, (0.9, 1.1)), tol_deg=0.1
    )
    assert again == pytest.approx(res.phase_tolerance_deg, abs=1e-12)
    json.dumps(res.as_dict())


def test_design_arguments_are_checked(scalar_plant):
    with pytest.raises(InputError, match="max_radius_per_rev"):
        design_for_set(scalar_plant, max_radius_per_rev=1.5)
    with pytest.raises(InputError, match="uncertainty must be a PerElementUncertainty"):
        design_for_set(scalar_plant, NormBoundedUncertainty(0.1))
    with pytest.raises(InputError, match="no design of the grid converges as fast"):
        design_for_set(scalar_plant, max_radius_per_rev=0.05, alphas=(0.3,), wus=(0.0,))
    with pytest.raises(InputError, match="at least one"):
        design_for_set(scalar_plant, alphas=())
    with pytest.raises(InputError, match="at least one plant"):
        design_for_set([])


def test_cli_design(capsys):
    argv = ["margins", "--mu", "0", "--actuators", "servoflap", "--design", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    d = out["design_for_set"]["servoflap"]
    assert d["radius_per_rev"] <= 0.7
    assert d["phase_tolerance_deg"] >= d["default_phase_tolerance_deg"]
    assert {c["alpha"] for c in d["candidates"]} == {0.3, 0.4, 0.5, 0.6, 0.7}
