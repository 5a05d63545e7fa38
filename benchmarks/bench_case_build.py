"""Per-case controller build and loop radius of the 100-case sweep (bench_sweep's grid): the
shared path against the unshared one, interleaved case by case in the same run.

Shared (what a sweep case runs): the allocation controller built with the governor's sampled
peak maps and the allocator's sampled constraint rows taken from their per-structure caches, one
transition governor per controller, and the loop radius from the controller's own gains.
Unshared (what each case ran before): the same build with both caches cleared first, the second
governor the limiters' margins were read from, and the gains computed again for the radius.
Both build the same controller (the radius is checked equal to the bit).  CPU time
(``time.process_time``), best of ``REPEAT`` passes over the cases; run by hand:

    cd benchmarks && OMP_NUM_THREADS=1 ../.venv/bin/python bench_case_build.py
"""

from __future__ import annotations

import sys
import time

from bench_sweep import _base, _grid

REPEAT = 3


def _contexts():
    from hhc.controllers.registry import BuildContext
    from hhc.studies.scenario import design_of, plant_of
    from hhc.studies.sweeps import cases

    out = []
    for sc, _ in cases(_base(), _grid(100))[0]:
        _, dp = plant_of(sc)
        design, dd = design_of(sc)
        ctx = BuildContext(design, dd, dd.tmatrix(), sc.seed, sc.source, sc.controller.name)
        out.append((sc, dp, ctx))
    return out


def main() -> int:
    import numpy as np

    from hhc.analysis.loop import lift_plant, loop_spectral_radius, update_matrix
    from hhc.controllers import allocation, limiters, registry
    from hhc.controllers.tmatrix import optimal_gain

    ctxs = _contexts()

    def shared(sc, dp, ctx):
        ctl = registry.build_controller(sc.controller.name, sc.controller.as_dict, ctx)
        return loop_spectral_radius(dp, ctl)

    def unshared(sc, dp, ctx):
        limiters._sample_maps.cache_clear()
        allocation._blade_sample_rows.cache_clear()
        ctl = registry.build_controller(sc.controller.name, sc.controller.as_dict, ctx)
        limiters._sample_maps.cache_clear()
        registry._governor(ctx)  # the governor _groups built for the margins alone
        K, Ku = optimal_gain(ctl.T_hat, ctl.weights)  # the radius's own gains
        lp = lift_plant(dp, **ctl.design.timing)
        M = update_matrix(lp.A, lp.B, lp.Cx, lp.Cu, K, Ku, ctl.alpha)
        return float(np.abs(np.linalg.eigvals(M)).max())

    best = {"shared": np.inf, "unshared": np.inf}
    for _ in range(REPEAT):
        tot = {"shared": 0.0, "unshared": 0.0}
        for sc, dp, ctx in ctxs:
            for name, fn in (("unshared", unshared), ("shared", shared)):
                t = time.process_time()
                rho = fn(sc, dp, ctx)
                tot[name] += time.process_time() - t
                if name == "unshared":
                    rho_u = rho
            assert rho == rho_u, (rho, rho_u)
        for k in best:
            best[k] = min(best[k], tot[k] / len(ctxs))
    s, u = best["shared"], best["unshared"]
    print(
        f"controller build + loop radius per case: shared {s * 1e3:.2f} ms, unshared "
        f"{u * 1e3:.2f} ms (CPU, best of {REPEAT}); saved {(u - s) * 1e3:.2f} ms = "
        f"{1 - s / u:.0%}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
