"""Plant benchmarks: the lifted per-revolution closed loop against control.forced_response; the
sampled LQG loop (lifted too) against the harmonic HHC loop; the T-matrix at one frequency
against one complex solve of the same size.  Run by `make bench`; timings are machine-dependent,
never asserted in tests."""

from __future__ import annotations

import numpy as np
from _timing import best_and_median, figure


def run() -> dict:
    import control

    from hhc.controllers.lqg import LQGController, LQGDesign
    from hhc.controllers.tmatrix import HHCWeights, TMatrixController
    from hhc.core.discrete import discretize
    from hhc.core.disturbance import HubDisturbance
    from hhc.core.plant import make_plant
    from hhc.core.simulation import simulate
    from hhc.models import FlightCondition

    plant = make_plant("ch47-model", FlightCondition(0.2), actuators="both")
    dp = discretize(plant, 64)
    T = dp.tmatrix()
    dist = HubDisturbance(amplitude=(0.05, 0.02, 0.02))

    def closed_loop():
        ctl = TMatrixController(T, weights=HHCWeights(1.0, 1e-3, 0.0), alpha=0.5)
        return simulate(dp, ctl, revolutions=500, disturbance=dist)

    def closed_loop_with_histories():
        # the per-sample histories (outputs, positions, blade deflections, limit events) are
        # formed lazily on first access; this times the run plus all of them
        res = closed_loop()
        res.events  # noqa: B018 - forces outputs, positions, blade deflections, peaks
        res.outputs  # noqa: B018
        res.commands  # noqa: B018

    sysd = control.ss(dp.Phi, dp.Gamma, plant.C, plant.D, dp.dt)
    t = dp.dt * np.arange(500 * 64)
    U = np.random.default_rng(0).normal(size=(plant.n_inputs, t.size))

    def forced():
        control.forced_response(sysd, T=t, U=U)

    sim_best, sim_med = best_and_median(closed_loop, 5)
    hist_best, _ = best_and_median(closed_loop_with_histories, 5)
    fr_best, fr_med = best_and_median(forced, 3)
    tm_best, tm_med = best_and_median(lambda: plant.tmatrix(), 50)
    disc_best, _ = best_and_median(lambda: discretize(plant, 64), 5)
    # one complex solve (j N I - A) X = B of the plant's size: the floor of a T-matrix
    M = 3j * np.eye(plant.n_states) - plant.A
    Bc = plant.B.astype(complex)
    solve_best, _ = best_and_median(lambda: np.linalg.solve(M, Bc), 50)
    # the LQG's sampled loop against the HHC loop, both 500 revolutions on the same plant
    lqg = LQGController.from_design(plant, LQGDesign())
    lqg_best, _ = best_and_median(lambda: simulate(dp, lqg, revolutions=500, disturbance=dist), 5)
    return {
        "closed_loop_500rev_s": sim_best,
        "closed_loop_500rev_with_histories_s": hist_best,
        "forced_response_500rev_s": fr_best,
        "ratio_sim_over_forced": sim_best / fr_best,
        "ratio_target": 0.1,
        "tmatrix_ms": tm_best * 1e3,
        "tmatrix_target_ms": 5.0,
        "discretize_64_ms": disc_best * 1e3,
        "one_complex_solve_ms": solve_best * 1e3,
        "lqg_500rev_s": lqg_best,
        "ratio_tmatrix_over_solve": tm_best / solve_best,
        "ratio_lqg_over_hhc": lqg_best / sim_best,
    }


def figures(r: dict) -> list[dict]:
    """The headline figures (ratios to baselines timed in the same run)."""
    return [
        figure(
            "closed loop, 500 rev x 64 steps, HHC",
            r["closed_loop_500rev_s"],
            "s",
            baseline=r["forced_response_500rev_s"],
            baseline_label="control.forced_response, same plant and samples",
            target=0.1,
        ),
        figure(
            "closed loop, 500 rev, LQG (sampled, lifted)",
            r["lqg_500rev_s"],
            "s",
            baseline=r["closed_loop_500rev_s"],
            baseline_label="the HHC loop above",
            target=2.0,
        ),
        figure(
            "T-matrix at N/rev (plant.tmatrix)",
            r["tmatrix_ms"] * 1e-3,
            "s",
            baseline=r["one_complex_solve_ms"] * 1e-3,
            baseline_label="one complex solve of the plant's size",
            target=3.0,
        ),
    ]


if __name__ == "__main__":
    for k, v in run().items():
        print(f"{k:>34s}: {v:.4g}")
