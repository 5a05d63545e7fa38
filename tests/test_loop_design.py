"""Robust HHC design: the search against brute force and the quasi-static closed form, and
the robust defaults on the issue's cases.

References
----------
* Quasi-static relaxed update (Johnson, NASA TP-1996, 1982) with ``Wu = 0`` and a square T:
  a model ``g T e^{j phi}`` gives the per-update radius ``|1 - alpha e^{-j phi} / g|``; the
  best ``alpha`` over a phase x gain box is the minimiser of its maximum over the box,
  computed here by a dense grid.
* Issue 9: with the current defaults (alpha 1, update every revolution) the loop ``hhc
  compare`` builds on a model 0.9 x T rotated +40 deg diverges (true radius 1.13); the
  defaults must converge for every model within +-40 deg and x0.9-1.1 and reach 90 %
  reduction in 60 revolutions without a limit violation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hhc.analysis.loop import loop_spectral_radius
from hhc.analysis.loop_design import ROBUST_DEFAULTS, DesignSpace, robust_design
from hhc.analysis.robustness import ModelUncertainty, model_error, worst_case_radius
from hhc.controllers.allocation import PositionLimitedAllocator
from hhc.controllers.limiters import ClippedHHCAllocator, actuator_groups
from hhc.controllers.tmatrix import HHCDesign
from hhc.core.discrete import discretize
from hhc.core.plant import make_plant
from hhc.core.simulation import simulate
from hhc.defaults import WIDE_T_WU
from hhc.errors import InputError
from hhc.models import FlightCondition
from hhc.studies.comparison import DEFAULT_DISTURBANCE

UNC = ModelUncertainty(40.0, (0.9, 1.1))
# What the issue's requirement needs of the worst-case loop: >= 90 % reduction well inside 60
# revolutions and below 10 % of the open-loop level from revolution 20 (checked in simulation
# below).  A per-update radius of 0.85 decays to 10 % in 14 revolutions (0.85**20 = 0.04,
# leaving a factor 2.5 for the transient's constant).
RHO_MAX = 0.85


@pytest.fixture(scope="module")
def plants():
    return {
        act: discretize(make_plant("ch47-model", FlightCondition(0.2), actuators=act), 64)
        for act in ("servoflap", "swashplate", "both")
    }


def test_search_beats_every_candidate(plants):
    """The chosen design is at least as good (within the tie tolerance) as every candidate
    of a small space, each evaluated independently by worst_case_radius."""
    dp = plants["servoflap"]
    space = DesignSpace(
        settle_revs=(0, 1), update_every=(1,), average=(False,), wu=(0.0, 1e-2),
        alpha=(0.3, 0.5, 0.7, 1.0),
    )  # fmt: skip
    rd = robust_design(dp, UNC, space=space)
    chosen = rd.worst_per_revolution
    for s in (0, 1):
        for wu in (0.0, 1e-2):
            for a in (0.3, 0.5, 0.7, 1.0):
                d = HHCDesign(alpha=a, settle_revs=s, wu=wu)
                assert worst_case_radius(dp, d, UNC).per_revolution >= chosen - 0.01 - 1e-9
    assert rd.design.period == 1 and rd.design.wu == 0.0  # the simplest of the fastest
    # the exact-model optimum is the fastest nominal loop of the space, and the robust
    # design costs nominal speed (or not) but never diverges on the set
    assert max(rd.exact_optimum_nominal) ** (1 / rd.exact_optimum.period) <= (
        max(rd.nominal_radius) ** (1 / rd.design.period) + 1e-9
    )
    assert all(w.radius < 1 for w in rd.worst)


def test_search_quasi_static_closed_form(plants):
    """Long settle only: the best alpha and worst radius are those of the closed form."""
    dp = plants["swashplate"]
    alphas = tuple(np.round(np.arange(0.3, 1.0001, 0.05), 2))
    space = DesignSpace(settle_revs=(8,), update_every=(1,), average=(False,), wu=(0.0,),
                        alpha=alphas)  # fmt: skip
    rd = robust_design(dp, UNC, space=space)
    phi = np.radians(np.linspace(-40, 40, 161))[:, None, None]
    g = np.linspace(0.9, 1.1, 41)[None, :, None]
    a = np.linspace(0.3, 1.0, 1401)[None, None, :]
    worst = np.max(np.abs(1 - a * np.exp(-1j * phi) / g), axis=(0, 1))
    assert rd.design.alpha == pytest.approx(float(a.ravel()[np.argmin(worst)]), abs=2e-3)
    assert rd.worst[0].radius == pytest.approx(float(worst.min()), abs=1e-4)
    assert rd.worst_per_revolution == pytest.approx(float(worst.min()) ** (1 / 9), abs=1e-5)


def test_timings_give_distinct_loops():
    """(settle 1, every 1), (settle 0, every 2) and (settle 1, every 2, averaged) are one
    loop (the update uses revolution 1 of 2 in each); (settle 0, every 2, averaged) is not."""
    space = DesignSpace(settle_revs=(0, 1), update_every=(1, 2), average=(False, True))
    assert space.timings() == [(0, 1, False), (1, 1, False), (0, 2, True)]


def test_residual_bound_rejects_heavy_weighting(plants):
    """A control weight large enough to leave > residual_max of the disturbance is rejected;
    with nothing admissible the search says so."""
    dp = plants["servoflap"]
    space = DesignSpace(settle_revs=(0,), update_every=(1,), average=(False,),
                        wu=(0.0, 1.0), alpha=(0.5,), refine_alpha=False)  # fmt: skip
    rd = robust_design(dp, UNC, space=space)
    rows = {r["wu"]: r for r in rd.candidates}
    assert rows[1.0]["admissible"] is False and rows[1.0]["residual"] > 0.05
    assert rows[0.0]["residual"] < 1e-9  # Wu = 0, square T: cancels whatever the model
    only_heavy = DesignSpace(settle_revs=(0,), update_every=(1,), average=(False,),
                             wu=(1.0,), alpha=(0.5,))  # fmt: skip
    with pytest.raises(InputError, match="no admissible design"):
        robust_design(dp, UNC, space=only_heavy)


def test_wide_t_gets_tikhonov(plants):
    T = plants["both"].tmatrix()
    assert ROBUST_DEFAULTS.for_model(T).wu == pytest.approx(WIDE_T_WU)
    assert ROBUST_DEFAULTS.for_model(plants["servoflap"].tmatrix()).wu == 0.0
    # a wide T without control weighting is not admissible in the search
    space = DesignSpace(settle_revs=(0,), update_every=(1,), average=(False,),
                        wu=(0.0, WIDE_T_WU), alpha=(0.5,), refine_alpha=False)  # fmt: skip
    rd = robust_design(plants["both"], UNC, space=space)
    assert rd.design.wu == pytest.approx(WIDE_T_WU)


@pytest.mark.parametrize("act", ["servoflap", "swashplate"])
@pytest.mark.parametrize("corner", [(40.0, 0.9), (-40.0, 0.9), (40.0, 1.1), (-40.0, 1.1)])
def test_robust_defaults_on_the_issue_cases(plants, act, corner):
    """The issue's model errors: the first release's defaults (alpha = 1) diverge at +40 deg x
    0.9; the robust defaults converge at RHO_MAX per update, and the compare-like loops
    (clipped HHC and allocation) reduce the default disturbance by >= 90 % within 60
    revolutions without a limit violation."""
    dp = plants[act]
    T = dp.tmatrix()
    T_hat = model_error(T, *corner)
    if corner == (40.0, 0.9):
        assert loop_spectral_radius(dp, HHCDesign(alpha=1.0).controller(T_hat)) > 1.0
    d = ROBUST_DEFAULTS.for_model(T_hat)
    assert loop_spectral_radius(dp, d.controller(T_hat)) < RHO_MAX
    pl, P = dp.plant, dp.position_map()
    w = d.weights(T_hat)
    for limiter in (
        ClippedHHCAllocator(P, actuator_groups(pl), w, pl.n_blades, pl.harmonic),
        PositionLimitedAllocator(P, actuator_groups(pl), w, pl.n_blades, pl.harmonic),
    ):
        res = simulate(dp, d.controller(T_hat, allocator=limiter), revolutions=60,
                       disturbance=DEFAULT_DISTURBANCE)  # fmt: skip
        assert res.reduction_percent() >= 90.0
        assert sum(res.limit_violations().values()) == 0
        assert np.all(res.vibration[20:] <= 0.1 * res.baseline[20:])


def test_defaults_worst_case_on_the_declared_set(plants):
    """Jointly over the three actuator sets at mu = 0.2 the defaults keep the worst case per
    revolution below RHO_MAX, i.e. under 15 revolutions per decade (measured 0.83 on the
    calibrated blade, 12.2 revolutions per decade)."""
    for dp in plants.values():
        d = ROBUST_DEFAULTS.for_model(dp.tmatrix())
        wc = worst_case_radius(dp, d, UNC)
        assert wc.per_revolution < RHO_MAX
        assert wc.revolutions_to(10.0) < math.log(10) / -math.log(RHO_MAX)
    assert ROBUST_DEFAULTS.period == 1 and math.isclose(ROBUST_DEFAULTS.alpha, 0.5)


def test_design_space_errors(plants):
    with pytest.raises(InputError, match="alpha"):
        DesignSpace(alpha=(0.0, 0.5))
    with pytest.raises(InputError, match="settle_revs"):
        DesignSpace(settle_revs=())
    with pytest.raises(InputError, match="average"):
        DesignSpace(average=(0,))
    with pytest.raises(InputError, match="residual_max"):
        robust_design(plants["servoflap"], residual_max=1.5)
    with pytest.raises(InputError, match="one T per plant"):
        robust_design([plants["servoflap"]], models=[])


def test_search_with_additive_error(plants):
    """With delta > 0 the verified worst case includes an additive error of the declared
    norm, and is no better than the box alone."""
    dp = plants["servoflap"]
    space = DesignSpace(settle_revs=(0,), update_every=(1,), average=(False,), wu=(0.0,),
                        alpha=(0.4, 0.5, 0.6))  # fmt: skip
    box = ModelUncertainty(20.0, (0.9, 1.1))
    both = ModelUncertainty(20.0, (0.9, 1.1), 0.05)
    rd = robust_design(dp, both, space=space, n_verify=1)
    w = rd.worst[0]
    assert np.linalg.norm(w.dT, 2) == pytest.approx(0.05 * np.linalg.norm(dp.tmatrix(), 2))
    assert w.radius >= worst_case_radius(dp, rd.design, box).radius
