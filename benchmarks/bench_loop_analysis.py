"""Loop-analysis benchmarks (issue 9): the exact loop radius, the 41 x 41 robustness map and
the robust design search against simulating the loops they replace, timed in the same run
(model CH-47, mu = 0.2, servoflap, 64 steps/rev).  Run by `make bench`; timings are
machine-dependent, not asserted in tests.

The simulation baseline is the cheapest closed loop of the toolbox: the fixed-gain
``TMatrixController`` (no limiter) for 60 revolutions on the default disturbance.  For the map and
the search a sample of those simulations (at model errors of the map) is timed and scaled to
the number of loops the analysis evaluates.
"""

from __future__ import annotations

import numpy as np
from _timing import best_and_median, figure


def run() -> dict:
    from hhc.analysis.loop import loop_spectral_radius
    from hhc.analysis.loop_design import robust_design
    from hhc.analysis.robustness import model_error, radius_map
    from hhc.controllers.tmatrix import HHCDesign
    from hhc.core.discrete import discretize
    from hhc.core.plant import make_plant
    from hhc.core.simulation import simulate
    from hhc.models import FlightCondition
    from hhc.studies.comparison import DEFAULT_DISTURBANCE

    dp = discretize(make_plant("ch47-model", FlightCondition(0.2), actuators="servoflap"), 64)
    T = dp.tmatrix()
    design = HHCDesign(alpha=1.0)  # the current compare default
    ctl = design.controller(T)

    def sim(controller):
        return simulate(dp, controller, revolutions=60, disturbance=DEFAULT_DISTURBANCE)

    sim_best, sim_med = best_and_median(lambda: sim(ctl), 20)
    rho_best, rho_med = best_and_median(lambda: loop_spectral_radius(dp, ctl), 20)

    # a sample of the map's loops: every 84th point of the 41 x 41 default grid
    phis, gains = np.meshgrid(np.linspace(-90, 90, 41), np.linspace(0.5, 1.5, 41), indexing="ij")
    sample = [
        design.controller(model_error(T, float(p), float(g)))
        for p, g in zip(phis.ravel()[::84], gains.ravel()[::84], strict=True)
    ]

    def sims():
        for c in sample:
            sim(c)

    sample_best, _ = best_and_median(sims, 3)
    per_loop = sample_best / len(sample)
    map_best, map_med = best_and_median(lambda: radius_map(dp, design, T), 3)
    rm = radius_map(dp, design, T)

    search_best, _ = best_and_median(lambda: robust_design(dp), 1)
    rd = robust_design(dp)
    return {
        "simulate_60rev_ms": sim_best * 1e3,
        "loop_radius_ms": rho_best * 1e3,
        "ratio_radius_over_simulation": rho_best / sim_best,
        "ratio_radius_target": 0.5,
        "map_41x41_s": map_best,
        "map_reduced_order": rm.reduced_order,
        "simulate_1681_loops_s (scaled)": per_loop * rm.radius.size,
        "ratio_map_over_simulations": map_best / (per_loop * rm.radius.size),
        "ratio_map_target": 0.1,
        "search_s": search_best,
        "search_loops_evaluated": rd.evaluations,
        "simulate_every_candidate_s (scaled)": per_loop * rd.evaluations,
        "ratio_search_over_simulations": search_best / (per_loop * rd.evaluations),
        "ratio_search_target": 0.1,
        "simulate_60rev_median_ms": sim_med * 1e3,
        "loop_radius_median_ms": rho_med * 1e3,
        "map_median_s": map_med,
    }


def figures(r: dict) -> list[dict]:
    """The headline figures (ratios to simulating the same loops in the same run)."""
    per_loop = r["simulate_60rev_ms"] * 1e-3
    return [
        figure(
            "exact loop radius of one HHC design",
            r["loop_radius_ms"] * 1e-3,
            "s",
            baseline=per_loop,
            baseline_label="simulating that loop for 60 revolutions",
            target=0.5,
        ),
        figure(
            "41 x 41 robustness map (phase x gain error)",
            r["map_41x41_s"],
            "s",
            baseline=r["simulate_1681_loops_s (scaled)"],
            baseline_label="simulating its 1,681 loops",
            target=0.1,
        ),
        figure(
            "robust design search",
            r["search_s"],
            "s",
            baseline=r["simulate_every_candidate_s (scaled)"],
            baseline_label="simulating every candidate it evaluates",
            target=0.1,
        ),
    ]


if __name__ == "__main__":
    for k, v in run().items():
        print(f"{k:>38s}: {v:.4g}")
