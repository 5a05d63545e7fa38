"""Periodic truth plant benchmarks (issue 10): ratios timed in the same run.

* building the periodic plant's per-step maps for the model CH-47 (mu = 0.3, both actuators,
  64 steps per revolution, tolerance 1e-10) against discretizing the LTI plant: target <= 20;
* 500 revolutions of the periodic closed loop with a fixed-gain HHC against the same loop on
  the LTI plant: target <= 3.

Also printed (the accuracy figures quoted with the timings): the continuous-command N/rev T of
the sampled periodic plant against harmonic balance (:func:`hhc.models.periodic.
periodic_tmatrix` behind the actuators), the hover sampled T against the LTI plant's, and the
least-damped Floquet exponent per advance ratio.

Run by `make bench` (benchmarks/run.py) or directly.  Timings are machine-dependent and never
asserted in tests.
"""

from __future__ import annotations

import numpy as np
from _timing import best_and_median, figure

MU = 0.3
STEPS = 64


def run() -> dict:
    from hhc.controllers.tmatrix import HHCWeights, TMatrixController
    from hhc.core.discrete import discretize
    from hhc.core.disturbance import HubDisturbance
    from hhc.core.periodic import PeriodicPlant
    from hhc.core.plant import make_plant
    from hhc.core.simulation import simulate
    from hhc.models import FlightCondition, rotor_structure
    from hhc.models.ltp import floquet_multipliers
    from hhc.models.periodic import periodic_tmatrix

    st = rotor_structure("ch47-model")
    pp = PeriodicPlant.of(make_plant(st, FlightCondition(MU), actuators="both"))
    build_best, build_med = best_and_median(lambda: discretize(pp, STEPS), 5)
    lti_best, lti_med = best_and_median(lambda: discretize(pp.lti, STEPS), 5)
    dp, dl = discretize(pp, STEPS), discretize(pp.lti, STEPS)
    T = dl.tmatrix()
    dist = HubDisturbance(amplitude=(0.05, 0.02, 0.02))

    def closed_loop(d):
        ctl = TMatrixController(T, weights=HHCWeights(1.0, 1e-3, 0.0), alpha=0.5)
        return simulate(d, ctl, revolutions=500, disturbance=dist)

    per_best, per_med = best_and_median(lambda: closed_loop(dp), 5)
    cl_best, cl_med = best_and_median(lambda: closed_loop(dl), 5)
    accuracy = {}
    for name, mu in (("ch47-model", 0.0), ("ch47-model", 0.3), ("h34", 0.0), ("h34", 0.4)):
        q = PeriodicPlant.of(make_plant(name, FlightCondition(mu)))
        d = discretize(q, STEPS, exact_commands=True)
        cols = np.concatenate([np.r_[2 * c.start : 2 * c.stop] for c, _ in q.info["channels"]])
        g = np.repeat(q.g_reference, 2)[:, None]
        T_ref = periodic_tmatrix(q.rotor.system)[:, cols] @ q.actuator_tmatrix() / g
        row = {"exact_T_vs_harmonic_balance": _rel(d.tmatrix(hold="exact"), T_ref)}
        if mu == 0.0:
            row["zoh_T_vs_lti_plant"] = _rel(d.tmatrix(), discretize(q.lti, STEPS).tmatrix())
        accuracy[f"{name} mu={mu}"] = row
    floquet = {
        f"{name} mu={mu}": floquet_multipliers(name, FlightCondition(mu)).least_damped_exponent
        for name, mus in (("ch47-model", (0.0, 0.1, 0.2, 0.3)), ("h34", (0.0, 0.2, 0.4)))
        for mu in mus
    }
    return {
        "periodic_maps_ms": build_best * 1e3,
        "lti_discretize_ms": lti_best * 1e3,
        "ratio_maps_over_lti_discretize": build_best / lti_best,
        "ratio_maps_target": 20.0,
        "substeps_per_step": dp.maps_info["substeps"],
        "fourier_samples": dp.maps_info["n_samples"],
        "maps_error_estimate": dp.maps_info["error_estimate"],
        "periodic_closed_loop_500rev_s": per_best,
        "lti_closed_loop_500rev_s": cl_best,
        "ratio_closed_loop": per_best / cl_best,
        "ratio_closed_loop_target": 3.0,
        "medians_s": {
            "periodic_maps": build_med,
            "lti_discretize": lti_med,
            "periodic_closed_loop": per_med,
            "lti_closed_loop": cl_med,
        },
        "accuracy": accuracy,
        "least_damped_floquet_exponent_per_rev": floquet,
        **_compare_times(),
    }


def _compare_times() -> dict:
    """compare() on the default study with the periodic truth against the LTI plant (both
    after a first call, so that imports and the rotor structure are paid before timing)."""
    from hhc.studies import scenario as sc
    from hhc.studies.comparison import compare
    from hhc.studies.scenario import default_study

    out = {}
    for model in ("lti", "periodic"):
        s = default_study().with_values({"plant.model": model})

        def once(s=s):
            sc._discrete_plant.cache_clear()  # each call builds its plant, as a command does
            compare(s)

        out[f"compare_{model}_s"] = best_and_median(once, 3)[0]
    return out


def figures(r: dict) -> list[dict]:
    """The headline figures (ratios to baselines timed in the same run)."""
    return [
        figure(
            "periodic plant: per-step maps (model CH-47, mu 0.3, 64 steps)",
            r["periodic_maps_ms"] * 1e-3,
            "s",
            baseline=r["lti_discretize_ms"] * 1e-3,
            baseline_label="discretizing the LTI plant",
            target=20.0,
        ),
        figure(
            "periodic closed loop, 500 rev, HHC",
            r["periodic_closed_loop_500rev_s"],
            "s",
            baseline=r["lti_closed_loop_500rev_s"],
            baseline_label="the same loop on the LTI plant",
            target=3.0,
        ),
        figure(
            "compare() with the periodic truth (plant.model periodic)",
            r["compare_periodic_s"],
            "s",
            baseline=r["compare_lti_s"],
            baseline_label="compare() on the LTI plant",
            target=1.5,
        ),
    ]


def _rel(a, b) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


if __name__ == "__main__":
    for k, v in run().items():
        print(f"{k:>34s}: {v}")
