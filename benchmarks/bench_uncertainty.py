"""Uncertainty-set benchmarks (issue 18): the guaranteed bound of one design against one exact
loop radius evaluation, timed interleaved in the same run, processor and wall time (model
CH-47 hover, servoflap, 64 steps/rev, the alpha 0.5 robust defaults, per-element error +-20
deg x 0.9-1.1; the raw results add the processor-time ratio on H-34 hover with both actuator
sets, a wide T).  Run by `make bench`; timings are machine-dependent, not asserted in tests.

``python benchmarks/bench_uncertainty.py --table`` also prints the share of random
per-element models whose exact loop radius is >= 1 (the issue's table) for model CH-47 hover
swashplate and H-34 mu = 0.3 servoflap.  ``--cases`` prints, for every built-in rotor at mu 0
and 0.3 and every actuator set (LTI plant, 64 steps/rev, the defaults), the worst radius found,
the guaranteed radius of one certificate and of the subdivided set (its leaves, outcome and
time; processor time over one exact radius evaluation's), their gaps and the guaranteed phase
tolerance of one certificate (``--cases --tolerance``: also with subdivision, slow);
``--design`` whether the defaults are guaranteed there (``--design --mu 0.1 0.2``: at those
advance ratios instead), what ``[controller] design =
"robust"`` picks (:func:`hhc.studies.run.robust_choice`: the design of the grid the
certificate proves with the smallest control weight, then the fastest), the share of the
vibration its weighted optimum leaves, whether a singular rotor of the set proves that no
integral-action gain can be (:func:`hhc.analysis.fixed_gain.singular_member`) and the cost of
the choice; ``--both`` the wider search on the two model CH-47 ``both`` cases.
"""

from __future__ import annotations

import sys

import numpy as np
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
    wc = worst_case(dp, design, uset)

    def radius() -> float:
        return design_update_map(dp, design, T).radius

    def bound():
        return guaranteed_radius(dp, design, uset, lower=wc.radius)

    # the two timed interleaved (rounds of 4 radii and one bound), processor time (one thread:
    # less sensitive to a machine shared by other jobs, which preempt a 20 ms computation more
    # often than a 1 ms one) and wall time; the best of each
    radius(), bound()
    rho_cpu = rho_wall = bound_cpu = bound_wall = float("inf")
    rho_walls, bound_walls = [], []
    for _ in range(7):
        for _ in range(4):
            c, w = _timed(radius)
            rho_cpu, rho_wall = min(rho_cpu, c), min(rho_wall, w)
            rho_walls.append(w)
        c, w = _timed(bound)
        bound_cpu, bound_wall = min(bound_cpu, c), min(bound_wall, w)
        bound_walls.append(w)
    wc_best, _ = best_and_median(lambda: worst_case(dp, design, uset), 2)
    gb = bound()
    wide = _wide_ratio(uset)
    return {
        "exact_radius_ms": rho_wall * 1e3,
        "guaranteed_bound_s": bound_wall,
        "ratio_bound_over_radius": bound_wall / rho_wall,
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
        "exact_radius_median_ms": float(np.median(rho_walls)) * 1e3,
        "guaranteed_bound_median_s": float(np.median(bound_walls)),
        **wide,
    }


def _wide_ratio(uset, rounds: int = 3) -> dict:
    """The same processor-time ratio on a wide set (H-34 hover, both actuator sets: the
    error appears twice per element, and the relative weight's factor once more)."""
    from hhc.analysis.loop import design_update_map, steady_tmatrix
    from hhc.analysis.uncertainty import guaranteed_radius, worst_case
    from hhc.controllers.tmatrix import HHCDesign

    dp = _plant("h34", 0.0, "both")
    T = steady_tmatrix(dp)
    design = HHCDesign().for_model(T)
    wc = worst_case(dp, design, uset)
    rho = bnd = float("inf")
    for _ in range(rounds):
        for _ in range(4):
            rho = min(rho, _timed(lambda: design_update_map(dp, design, T).radius)[0])
        bnd = min(bnd, _timed(lambda: guaranteed_radius(dp, design, uset, lower=wc.radius))[0])
    gb = guaranteed_radius(dp, design, uset, lower=wc.radius)
    return {
        "wide_worst_radius_found": wc.radius,
        "wide_guaranteed_radius": gb.radius,
        "wide_ratio_bound_over_radius_cpu": bnd / rho,
    }


def _timed(fn) -> tuple[float, float]:
    """Processor and wall time of one call [s]."""
    import time

    c, w = time.process_time(), time.perf_counter()
    fn()
    return time.process_time() - c, time.perf_counter() - w


def _cpu(fn, repeat: int) -> float:
    """Smallest processor time of ``repeat`` calls [s]."""
    return min(_timed(fn)[0] for _ in range(repeat))


def figures(r: dict) -> list[dict]:
    """The headline figure: processor time of the bound over one exact radius evaluation's,
    timed interleaved in the same run (the wall-time ratio in the note)."""
    return [
        figure(
            "guaranteed bound over a per-element set (+-20 deg x 0.9-1.1), processor time",
            r["guaranteed_bound_cpu_s"],
            "s",
            baseline=r["exact_radius_cpu_ms"] * 1e-3,
            baseline_label="one exact loop radius evaluation (processor time)",
            target=50.0,
            note=f"bounds {r['worst_radius_found']:.4f} / {r['guaranteed_radius']:.4f}; "
            f"wall time ratio {r['ratio_bound_over_radius']:.0f} x",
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


ACTUATOR_SETS = ("swashplate", "servoflap", "both")
CASES = tuple(
    (rotor, mu, act)
    for rotor in ("ch47-model", "h34")
    for mu in (0.0, 0.3)
    for act in ACTUATOR_SETS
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


def design_table(mus: tuple[float, ...] = (0.0, 0.3)) -> None:
    """Print, per built-in case, whether the defaults are guaranteed over the per-element set
    +-20 deg x 0.9-1.1 and what ``[controller] design = "robust"`` picks there
    (:func:`hhc.studies.run.robust_choice`, which calls
    :func:`hhc.analysis.uncertainty.fastest_guaranteed_design` over the grid ``ROBUST_*``: the
    smallest relative wu certified, then the fastest): alpha, relative wu, settle, nominal
    radius per revolution, guaranteed radius per update, the share of a steady disturbance its
    weighted optimum leaves (worst direction), the designs certified in turn, whether a
    singular rotor of the set proves that no integral-action gain can be
    (:func:`hhc.analysis.fixed_gain.singular_member`) and the processor time of the choice."""
    import time

    from hhc.analysis.fixed_gain import singular_member
    from hhc.analysis.loop import design_update_map, steady_tmatrix
    from hhc.analysis.uncertainty import PerElementUncertainty, guaranteed_radius, worst_case
    from hhc.controllers.tmatrix import HHCDesign
    from hhc.studies.run import robust_choice

    uset = PerElementUncertainty(20.0, (0.9, 1.1))
    print(
        "case | defaults: nominal/rev, worst found, guaranteed | design = 'robust': alpha, "
        "wu, settle | nominal/rev, guaranteed, residual | tried | singular rotor (no "
        "integral gain) | cpu of the choice [s] (over one exact radius, timed in the same run)"
    )
    cases = [(r, m, a) for r in ("ch47-model", "h34") for m in mus for a in ACTUATOR_SETS]
    for rotor, mu, act in cases:
        dp = _plant(rotor, mu, act)
        T = steady_tmatrix(dp)
        d0 = HHCDesign().for_model(T)
        wc = worst_case(dp, d0, uset)
        g0 = guaranteed_radius(dp, d0, uset, lower=wc.radius).radius
        radius = _cpu(lambda: design_update_map(dp, d0, T).radius, 5)  # noqa: B023
        t0 = time.process_time()
        choice = robust_choice(dp, uset)
        cpu = time.process_time() - t0
        res = choice.result
        square = T.shape[0] == T.shape[1]
        if choice.certified:
            d = res.design
            best = (
                f"{d.alpha:g}, {float(d.wu):g}, {d.settle_revs} | {res.radius_per_rev:.3f}/rev, "
                f"{res.guaranteed_radius:.4f}, {choice.residual:.0%}"
            )
            sing = singular_member(T, *uset.bounds(T)) if square else None
        else:
            best = "none certified | -"
            sing = choice.singular
        proof = "proven" if sing is not None else "none found" if square else "wide T"
        print(
            f"{rotor} mu {mu:g} {act} | {wc.nominal_radius:.3f}, {wc.radius:.4g}, {g0:.4g} "
            f"({'yes' if g0 < 1 else 'no'}) | {best} | {res.tried} | {proof} | {cpu:.2f} "
            f"({cpu / radius:.0f} x one exact radius)",
            flush=True,
        )


def both_search() -> None:
    """The wider search on the two model CH-47 ``both`` cases (issue 18 item 2), which the
    grid of the defaults left undecided: alpha 0.05-0.5 x relative wu 0-3 x settle 0-2 rev,
    and relative wdu 0-3 at settle 0 (alpha 0.5, 1).  Per design: the nominal radius per
    revolution, the worst radius found (60 samples, one ascent), the certificate's scaled
    direct-term gain (>= 1: no radius can be certified), whether one certificate passes the
    unit circle, the share of a steady disturbance the weighted optimum leaves (worst
    direction) and the processor time of the certificate."""
    import time

    from hhc.analysis.loop import steady_tmatrix
    from hhc.analysis.uncertainty import (
        PerElementUncertainty,
        _certificate,
        _lift,
        _radii,
        enclosing_disc,
        worst_case,
    )
    from hhc.controllers.tmatrix import HHCDesign
    from hhc.studies.run import weighted_residual

    uset = PerElementUncertainty(20.0, (0.9, 1.1))
    c0, r0 = enclosing_disc(20.0, (0.9, 1.1))
    print(
        f"disc enclosing each element's sector +-20 deg x 0.9-1.1: centre {c0:.4f}, radius {r0:.4f}"
    )
    grid = [
        (a, w, 0.0, s)
        for s in (0, 1, 2)
        for w in (0.0, 0.01, 0.1, 0.3, 1.0, 3.0)
        for a in (0.05, 0.1, 0.2, 0.3, 0.4, 0.5)
    ] + [(a, w, wdu, 0) for w in (1e-4, 0.3, 1.0) for wdu in (1.0, 3.0) for a in (0.5, 1.0)]
    print(
        "case | alpha, wu, wdu, settle | nominal/rev | worst found | direct gain | passes 1 | "
        "residual | cpu [s]"
    )
    for mu in (0.0, 0.3):
        dp = _plant("ch47-model", mu, "both")
        T = steady_tmatrix(dp)
        for a, w, wdu, s in grid:
            d = HHCDesign(alpha=a, wu=w, wdu=wdu, settle_revs=s).for_model(T)
            lp = _lift(dp, d)
            nominal = float(_radii(lp, d, T[None])[0]) ** (1 / lp.period)
            wc = worst_case(dp, d, uset, T, n_samples=60, n_starts=1, iterations=10)
            t0 = time.process_time()
            cert = _certificate(dp, d, uset, T)[0]
            ok = cert.passes(1.0)
            cpu = time.process_time() - t0
            print(
                f"ch47-model mu {mu:g} both | {a:g}, {w:g}, {wdu:g}, {s} | {nominal:.3f} | "
                f"{wc.radius:.4f} | {cert.infinity_gain:.3f} | {'yes' if ok else 'no'} | "
                f"{weighted_residual(d, T):.0%} | {cpu:.2f}",
                flush=True,
            )


if __name__ == "__main__":
    if "--cases" in sys.argv:
        cases_table(tolerance="--tolerance" in sys.argv)
    elif "--design" in sys.argv:  # --design [--mu 0.1 0.2]: other advance ratios
        mus = (
            [float(a) for a in sys.argv[sys.argv.index("--mu") + 1 :]] if "--mu" in sys.argv else []
        )
        design_table(tuple(mus) or (0.0, 0.3))
    elif "--both" in sys.argv:
        both_search()
    elif "--table" in sys.argv:
        for row in share_table():
            print(row)
    else:
        for k, v in run().items():
            print(f"{k:>38s}: {v:.4g}")
