"""Periodic truth plant benchmarks (issue 10): ratios timed in the same run.

* building the periodic plant's per-step maps for the model CH-47 (mu = 0.3, both actuators,
  64 steps per revolution, tolerance 1e-10) against discretizing the LTI plant: target <= 20;
* 500 revolutions of the periodic closed loop with a fixed-gain HHC against the same loop on
  the LTI plant: target <= 3.

Run by `make bench` (benchmarks/run.py) or directly.  Timings are machine-dependent and never
asserted in tests.
"""

from __future__ import annotations

from _timing import best_and_median

MU = 0.3
STEPS = 64


def run() -> dict:
    from hhc.controllers.hhc import HHCWeights, TMatrixHHC
    from hhc.disturbance import HubDisturbance
    from hhc.models import FlightCondition, rotor_structure
    from hhc.periodic_plant import discretize_periodic, make_periodic_plant
    from hhc.simulation import discretize, simulate

    st = rotor_structure("ch47-model")
    pp = make_periodic_plant(st, FlightCondition(MU), actuators="both")
    build_best, build_med = best_and_median(lambda: discretize_periodic(pp, STEPS), 5)
    lti_best, lti_med = best_and_median(lambda: discretize(pp.lti, STEPS), 5)
    dp, dl = discretize_periodic(pp, STEPS), discretize(pp.lti, STEPS)
    T = dl.tmatrix()
    dist = HubDisturbance(amplitude=(0.05, 0.02, 0.02))

    def closed_loop(d):
        ctl = TMatrixHHC(T, weights=HHCWeights(1.0, 1e-3, 0.0), alpha=0.5)
        return simulate(d, ctl, revolutions=500, disturbance=dist)

    per_best, per_med = best_and_median(lambda: closed_loop(dp), 5)
    cl_best, cl_med = best_and_median(lambda: closed_loop(dl), 5)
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
    }


if __name__ == "__main__":
    for k, v in run().items():
        print(f"{k:>34s}: {v}")
