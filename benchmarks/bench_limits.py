"""Limits at every instant: the cost of the continuous blade peak and of the tightened limiters.

* the continuous peak (exact positions at 16 instants per step, refined around each
  revolution's peak) against the sampled peak, after a 60- and a 500-revolution closed loop
  (the simulation itself does not change: both are formed on first access);
* one allocation update with the hold-ripple cones against one without (same data), and one
  transition-governor check (a step it accepts, a step it shortens);
* the 60-revolution closed loops of ``allocation`` and ``hhc-clipped`` as the registry builds
  them (hold ripple + governor) against the same controllers without either.

Model CH-47, mu = 0.2, servoflap, the default disturbance at 1.23 x the servoflap's capacity
(the limit active).  Run by
`make bench`; timings are machine-dependent, not asserted in tests.
"""

from __future__ import annotations

import numpy as np
from _timing import best_and_median


def run() -> dict:
    from hhc import defaults
    from hhc.analysis.capacity import disturbance_capacity
    from hhc.controllers.allocation import PositionLimitedAllocator
    from hhc.controllers.limiters import (
        ClippedHHCAllocator,
        actuator_groups,
        default_weights,
    )
    from hhc.controllers.tmatrix import TMatrixController
    from hhc.core.disturbance import HubDisturbance
    from hhc.core.simulation import simulate
    from hhc.studies.scenario import build, default_study, design_of

    shape = HubDisturbance(defaults.HUB_DISTURBANCE_G, defaults.HUB_DISTURBANCE_PHASE_DEG)
    scale = 1.23 * disturbance_capacity(design_of(default_study())[1], shape).scale
    amp = [scale * a for a in defaults.HUB_DISTURBANCE_G]
    dist = HubDisturbance(amplitude=tuple(amp))
    out = {}
    built = {}
    for name in ("allocation", "hhc-clipped"):
        sc = default_study().with_values(
            {"controller.name": name, "disturbance.hub.amplitude_g": amp}
        )
        built[name] = build(sc)
    _, dp, alloc_ctl, _, _ = built["allocation"]

    # -- the continuous peak against the sampled one ------------------------------------------
    for revs in (60, 500):
        runs = [simulate(dp, alloc_ctl, revolutions=revs, disturbance=dist) for _ in range(4)]
        it = iter(runs)
        samp, _ = best_and_median(lambda it=it: next(it).sampled_peak_deflection, 3)
        runs = [simulate(dp, alloc_ctl, revolutions=revs, disturbance=dist) for _ in range(4)]
        for r in runs:
            r.sampled_peak_deflection  # noqa: B018 - the samples first, as summary() does
        it = iter(runs)
        cont, _ = best_and_median(lambda it=it: next(it).peak_deflection, 3)
        sim, _ = best_and_median(
            lambda revs=revs: simulate(dp, alloc_ctl, revolutions=revs, disturbance=dist), 3
        )
        out[f"simulate_{revs}rev_ms"] = 1e3 * sim
        out[f"sampled_peak_{revs}rev_ms"] = 1e3 * samp
        out[f"continuous_peak_{revs}rev_ms"] = 1e3 * cont

    # -- one allocation update, one governor check -------------------------------------------
    plant = dp.plant
    P, T = dp.position_map(), dp.tmatrix()
    w = default_weights(T)
    z0 = dist.coefficients(1)[0]
    K = dp.steps_per_rev
    for label, groups in (
        ("allocation_update_ms", actuator_groups(plant, steps_per_rev=K)),
        ("allocation_update_no_ripple_ms", actuator_groups(plant)),
    ):
        al = PositionLimitedAllocator(P, groups, w, 3, 3)
        u = 0.5 * al.solve(z0, np.zeros(6), T)[0]
        z = z0 + T @ u
        best, _ = best_and_median(lambda al=al, z=z, u=u: al.solve(z, u, T), 50)
        out[label] = 1e3 * best
    gov = alloc_ctl.transition
    u_old = np.linalg.solve(P, np.array([2.0, 1.0, 1.5, -0.5, -1.0, 0.8]))
    rot = np.kron(np.eye(3), [[0.0, -1.0], [1.0, 0.0]])
    u_rot = np.linalg.solve(P, rot @ (P @ u_old))
    for label, u_new in (("governor_accept_ms", 1.02 * u_old), ("governor_shorten_ms", u_rot)):
        best, _ = best_and_median(lambda u_new=u_new: gov.fraction(u_old, u_new), 50)
        out[label] = 1e3 * best

    # -- closed loops: as registered against without ripple and governor -----------------------
    old = {
        "allocation": TMatrixController(
            T,
            weights=w,
            alpha=0.5,
            allocator=PositionLimitedAllocator(P, actuator_groups(plant), w, 3, 3),
        ),
        "hhc-clipped": TMatrixController(
            T,
            weights=w,
            alpha=0.5,
            allocator=ClippedHHCAllocator(P, actuator_groups(plant), w, 3, 3),
        ),
    }
    for name in ("allocation", "hhc-clipped"):
        ctl = built[name][2]
        new_s, _ = best_and_median(
            lambda ctl=ctl: simulate(dp, ctl, revolutions=60, disturbance=dist), 5
        )
        old_s, _ = best_and_median(
            lambda name=name: simulate(dp, old[name], revolutions=60, disturbance=dist), 5
        )
        out[f"{name}_60rev_limited_ms"] = 1e3 * new_s
        out[f"{name}_60rev_before_ms"] = 1e3 * old_s
    return out


if __name__ == "__main__":
    for k, v in run().items():
        print(f"{k:>36s}: {v:.4g}")
