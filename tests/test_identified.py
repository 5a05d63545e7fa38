"""The identified HHC as the remedy for per-element model error (issue 18, item 3): a fast
subset of ``benchmarks/verify_identified.py``.

Each complex element of the controller's model is off by its own phase within +-40 deg and
gain within x0.9-1.1 (:class:`hhc.analysis.uncertainty.PerElementUncertainty`).  Some such
models make the fixed-gain loop diverge (exact loop radius >= 1,
:func:`hhc.analysis.uncertainty.sampled_radii`); ``hhc-rls`` and ``hhc-kalman``, started from
the same model, must still reach >= 90 % reduction within 60 revolutions with no blade over
its limit at any instant, with measurement noise on, on the plant the scenario simulates (the
periodic rotor at mu > 0).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import verify_identified as vi  # noqa: E402

IDENTIFIED = ("hhc-rls", "hhc-kalman")


@pytest.fixture(scope="module")
def swashplate():
    """Model CH-47, mu 0.2, swashplate: cond T 3.1, per-element models that diverge exist."""
    return vi.configuration("ch47-model", 0.2, "swashplate")


@pytest.fixture(scope="module")
def diverging(swashplate):
    """Two models of the +-40 deg x 0.9-1.1 per-element set on which the fixed-gain HHC
    (robust defaults) diverges on the simulated plant, from 200 seeded draws."""
    models = vi.draw_models(swashplate["T"], 200, seed=4)
    radii = vi.fixed_gain_radius(swashplate, models)
    bad = np.nonzero(radii >= 1.0)[0]
    assert bad.size >= 2, f"no diverging draw (largest radius {radii.max():.3f})"
    return [(models[i], float(radii[i])) for i in bad[:2]]


def test_a_diverging_model_defeats_the_fixed_gain_hhc(swashplate, diverging):
    """The premise: with the drawn model the limit-aware fixed-gain HHC does not reach 90 %
    (its loop radius is >= 1; the clipper and the governor keep the limits, the vibration
    is not reduced)."""
    T_model, rho = diverging[0]
    assert rho >= 1.0
    res = _fixed(swashplate, T_model)
    assert res["violations"] == 0
    assert res["reduction_percent"] < 90.0


def _fixed(cfg, T_model):
    from hhc.controllers.registry import BuildContext, build_controller
    from hhc.core.disturbance import HubDisturbance, Noise
    from hhc.core.simulation import simulate
    from hhc.studies.comparison import DEFAULT_DISTURBANCE

    ctx = BuildContext(cfg["design"], cfg["discrete"], T_model, 0)
    ctl = build_controller("hhc-clipped", {}, ctx)
    scale = 0.7 * cfg["capacity"]
    dist = HubDisturbance(amplitude=tuple(scale * a for a in DEFAULT_DISTURBANCE.amplitude))
    noise = Noise(std_g=(vi.NOISE_STD_G,) * 3, seed=1)
    res = simulate(cfg["simulated"], ctl, revolutions=60, disturbance=dist, noise=noise)
    return {
        "reduction_percent": res.reduction_percent(),
        "violations": int(sum(res.limit_violations().values())),
    }


@pytest.mark.parametrize("name", IDENTIFIED)
def test_identified_controllers_recover_from_a_diverging_model(swashplate, diverging, name):
    """From each diverging model, the identified controller reaches >= 90 % within 60
    revolutions at 0.7 x capacity with noise on and no limit violation."""
    for T_model, _ in diverging:
        r = vi.run_identified(swashplate, name, T_model, fraction=0.7, seed=3)
        assert r["violations"] == 0
        assert r["reduction_percent"] >= vi.TARGET_PERCENT
        assert r["rev_90"] is not None and r["rev_90"] < vi.REVOLUTIONS


def test_rls_identification_error_falls(swashplate, diverging):
    """RLS with its default probing (0.02 deg) learns the model: the final relative error of
    T_hat is below the initial one (0.4-0.6 for +-40 deg per element)."""
    for T_model, _ in diverging:
        r = vi.run_identified(swashplate, "hhc-rls", T_model, fraction=0.7, seed=3)
        assert r["id_error"] < 0.8 * r["initial_id_error"]


@pytest.mark.parametrize(
    "rotor, mu, actuators",
    [("ch47-model", 0.0, "servoflap"), ("h34", 0.1, "both")],
    ids=["ch47-hover-servoflap", "h34-mu0.1-both"],
)
def test_random_per_element_models_pass(rotor, mu, actuators):
    """Three random models of the set per case and a random disturbance within 0.5-0.9 x
    capacity (as the benchmark draws them): every run of both identified controllers passes
    (the benchmark's target is >= 95 % over the full grid)."""
    cfg = vi.configuration(rotor, mu, actuators)
    models = vi.draw_models(cfg["T"], 3, seed=21)
    fractions = np.random.default_rng(21).uniform(*vi.FRACTIONS, 3)
    for i, T_model in enumerate(models):
        for name in IDENTIFIED:
            r = vi.run_identified(cfg, name, T_model, fraction=float(fractions[i]), seed=i)
            assert r["passed"], (name, i, r)
