"""Uncertainty-set benchmarks (issue 18): the guaranteed bound of one design against one exact
loop radius evaluation, timed in the same run (model CH-47 hover, servoflap, 64
steps/rev, the alpha 0.5 robust defaults, per-element error +-20 deg x 0.9-1.1).  Run by
`make bench`; timings are machine-dependent, not asserted in tests.

``python benchmarks/bench_uncertainty.py --table`` also prints the share of random
per-element models whose exact loop radius is >= 1 (the issue's table) for model CH-47 hover
swashplate and H-34 mu = 0.3 servoflap.  ``--cases`` prints, for every built-in rotor at mu 0
and 0.3 and every actuator set (LTI plant, 64 steps/rev, the defaults), the worst radius found,
the guaranteed radius of one certificate and of the subdivided set (its leaves, outcome and
time; processor time over one exact radius evaluation's), their gaps and the guaranteed phase
tolerance of one certificate (``--cases --tolerance``: also with subdivision, slow);
``--design`` the guaranteed tolerance of alpha 0.2-0.5 there
(:func:`hhc.analysis.uncertainty.design_for_set`).
"""

from __future__ import annotations

import sys

from _timing import best_and_median, figure

#: (phase bound [deg], gain interval) of the issue's table columns
TABLE_SETS = ((20.0, (1.0, 1.0)), (30.0, (1.0, 1.0)), (40.0, (1.0, 1.0)), (40.0, (0.9, 1.1)))
TABLE_CASES = (("ch47-model", 0.0, "swashplate"), ("h34", 0.3, "servoflap"))


def _plant(rotor: str, mu: float, actuators: str):
    from hhc.core.discrete import discretize
    from hhc.core.plant import make_plant
    from hhc.models import FlightCondition

    return discretize(make_plant(rotor, FlightCondition(mu), actuators=actuators), 64)


def run() -> dict:
    from hhc.analysis.loop import design_update_map, steady_tmatrix
    from hhc.analysis.uncertainty import PerElementUncertainty, guaranteed_radius, worst_case
    from hhc.controllers.tmatrix import HHCDesign

    dp = _plant("ch47-model", 0.0, "servoflap")
    T = steady_tmatrix(dp)
    design = HHCDesign().for_model(T)
    uset = PerElementUncertainty(20.0, (0.9, 1.1))
    rho_best, rho_med = best_and_median(lambda: design_update_map(dp, design, T).radius, 20)
    wc = worst_case(dp, design, uset)
    bound_best, bound_med = best_and_median(
        lambda: guaranteed_radius(dp, design, uset, lower=wc.radius), 5
    )
    # processor time of the same two (one thread): less sensitive to a machine shared by other
    # jobs, which preempt a 0.1 s computation more often than a 1 ms one
    rho_cpu = _cpu(lambda: design_update_map(dp, design, T).radius, 20)
    bound_cpu = _cpu(lambda: guaranteed_radius(dp, design, uset, lower=wc.radius), 5)
    wc_best, _ = best_and_median(lambda: worst_case(dp, design, uset), 2)
    gb = guaranteed_radius(dp, design, uset, lower=wc.radius)
    return {
        "exact_radius_ms": rho_best * 1e3,
        "guaranteed_bound_s": bound_best,
        "ratio_bound_over_radius": bound_best / rho_best,
        "ratio_bound_target": 50.0,
        "worst_case_s": wc_best,
        "worst_radius_found": wc.radius,
        "guaranteed_radius": gb.radius,
        "gap": gb.radius / wc.radius - 1.0,
        "circles_tested": gb.solves,
        "arcs_evaluated": gb.samples,
        "ratio_bound_over_radius_cpu": bound_cpu / rho_cpu,
        "exact_radius_cpu_ms": rho_cpu * 1e3,
        "guaranteed_bound_cpu_s": bound_cpu,
        "exact_radius_median_ms": rho_med * 1e3,
        "guaranteed_bound_median_s": bound_med,
    }


def _cpu(fn, repeat: int) -> float:
    """Smallest processor time of ``repeat`` calls [s]."""
    import time

    best = float("inf")
    for _ in range(repeat):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return best


def figures(r: dict) -> list[dict]:
    """The headline figure (ratio to one exact radius evaluation in the same run)."""
    return [
        figure(
            "guaranteed bound over a per-element set (+-20 deg x 0.9-1.1)",
            r["guaranteed_bound_s"],
            "s",
            baseline=r["exact_radius_ms"] * 1e-3,
            baseline_label="one exact loop radius evaluation",
            target=50.0,
            note=f"bounds {r['worst_radius_found']:.4f} / {r['guaranteed_radius']:.4f}; "
            f"processor time ratio {r['ratio_bound_over_radius_cpu']:.0f} x",
        )
    ]


def share_table(n: int = 2000, seed: int = 0) -> list[dict]:
    """Share of ``n`` random per-element models (phase and gain uniform per element) with an
    exact loop radius >= 1, for the alpha 0.5 defaults, per case and set of the issue."""
    import numpy as np

    from hhc.analysis.loop import steady_tmatrix
    from hhc.analysis.uncertainty import PerElementUncertainty, sampled_radii
    from hhc.controllers.tmatrix import HHCDesign

    rows = []
    for rotor, mu, act in TABLE_CASES:
        dp = _plant(rotor, mu, act)
        T = steady_tmatrix(dp)
        design = HHCDesign().for_model(T)
        row = {"rotor": rotor, "mu": mu, "actuators": act, "cond_T": float(np.linalg.cond(T))}
        for phase, gain in TABLE_SETS:
            r = sampled_radii(
                dp, design, PerElementUncertainty(phase, gain).sample(T, n, seed=seed)
            )
            key = f"+-{phase:g} deg" + ("" if gain == (1.0, 1.0) else f" x {gain[0]:g}-{gain[1]:g}")
            row[key] = float(np.mean(r >= 1.0))
        rows.append(row)
    return rows


CASES = tuple(
    (rotor, mu, act)
    for rotor in ("ch47-model", "h34")
    for mu in (0.0, 0.3)
    for act in ("swashplate", "servoflap", "both")
)


def cases_table(max_leaves: int = 1024, max_seconds: float = 60.0, tolerance: bool = False) -> None:
    """Print the bounds of the per-element set +-20 deg x 0.9-1.1 on every built-in case:
    the worst radius found, the single certificate's bound and the subdivided one
    (:mod:`hhc.analysis.subdivision`, budget ``max_leaves`` boxes / ``max_seconds`` of
    processor time), its leaves, outcome and time, and the guaranteed phase tolerance of one
    certificate and (``tolerance``) with subdivision (16 boxes / 10 s per phase bound tried:
    up to minutes per case)."""
    import time

    from hhc.analysis.loop import design_update_map, steady_tmatrix
    from hhc.analysis.uncertainty import (
        PerElementUncertainty,
        guaranteed_phase_tolerance,
        guaranteed_radius,
        worst_case,
    )
    from hhc.controllers.tmatrix import HHCDesign

    uset = PerElementUncertainty(20.0, (0.9, 1.1))
    print(
        "case | nominal | worst found | bound before | gap | bound after | gap | leaves | "
        "outcome | seconds (cpu) | cpu ratio | tolerance before / after [deg]"
    )
    for rotor, mu, act in CASES:
        dp = _plant(rotor, mu, act)
        T = steady_tmatrix(dp)
        design = HHCDesign().for_model(T)
        wc = worst_case(dp, design, uset)
        one = guaranteed_radius(dp, design, uset, lower=wc.radius)
        t, c = time.perf_counter(), time.process_time()
        sub = guaranteed_radius(
            dp,
            design,
            uset,
            lower=wc.radius,
            lower_params=wc.params,
            subdivide=True,
            max_leaves=max_leaves,
            max_seconds=max_seconds,
        )
        wall, cpu = time.perf_counter() - t, time.process_time() - c
        r = _cpu(lambda: design_update_map(dp, design, T).radius, 20)  # noqa: B023
        tol0 = guaranteed_phase_tolerance(dp, design, uset, T)
        tol1 = (
            guaranteed_phase_tolerance(dp, design, uset, T, subdivide=True)
            if tolerance
            else float("nan")
        )
        found = max(wc.radius, sub.lower)

        def gap(g: float, lo: float) -> str:
            return f"{g / lo - 1:+.1%}" if g < float("inf") else "inf"

        print(
            f"{rotor} mu {mu:g} {act} | {wc.nominal_radius:.4f} | {found:.4g} | "
            f"{one.radius:.4f} | {gap(one.radius, wc.radius)} | {sub.radius:.4f} | "
            f"{gap(sub.radius, found)} | {sub.leaves} | {sub.outcome} | {wall:.1f} ({cpu:.1f}) "
            f"| {cpu / r:.0f} x | {tol0:.1f} / {tol1:.1f}",
            flush=True,
        )


def design_table() -> None:
    """Print the guaranteed per-element tolerance (gain 0.9-1.1) of alpha 0.2-0.5."""
    from hhc.analysis.uncertainty import PerElementUncertainty, design_for_set

    for rotor, mu, act in CASES:
        alphas = (0.2, 0.3, 0.4, 0.5) if act != "both" else (0.3, 0.5)
        r = design_for_set(
            _plant(rotor, mu, act),
            PerElementUncertainty(20.0, (0.9, 1.1)),
            max_radius_per_rev=0.85,
            alphas=alphas,
            wus=(0.0,),
        )
        tols = {c["alpha"]: c["phase_tolerance_deg"] for c in r.candidates}
        print(
            f"{rotor} mu {mu:g} {act}: best alpha {r.design.alpha:g}, "
            f"{r.phase_tolerance_deg:.1f} deg at {r.radius_per_rev:.3f}/rev; defaults "
            f"{r.default_phase_tolerance_deg:.1f} deg at {r.default_radius_per_rev:.3f}/rev; "
            f"per alpha {tols}",
            flush=True,
        )


if __name__ == "__main__":
    if "--cases" in sys.argv:
        cases_table(tolerance="--tolerance" in sys.argv)
    elif "--design" in sys.argv:
        design_table()
    elif "--table" in sys.argv:
        for row in share_table():
            print(row)
    else:
        for k, v in run().items():
            print(f"{k:>38s}: {v:.4g}")
