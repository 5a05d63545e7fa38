"""Timing of FlapLimitedAllocator updates: cvxpy Parameter path vs compiled Clarabel path
(derived from the cvxpy statement), and the set-up of a new problem structure.

A closed-loop-like sequence of 200 re-solves (z_meas = z_dist(k) + T u_k, u_{k+1} = u_k + du_k,
slowly rotating disturbance large enough that the blade limits are active) for two actuators
(root pitch + one servoflap, T of shape (6, 12)), N_b = N = 3.  Reports the median wall time per
update of each path (ms); targets: <= 2 ms (Parameter path), <= 0.5 ms (compiled path).  Both
paths' interior-point answers are polished to the exact (KKT-verified) optimum; the compiled
path's answers by the shortcut, by Clarabel and polished are counted per case.

The exact answers' cost (:func:`_against_prepolish`): along the same sequences, per update
and interleaved (CPU time, ``time.process_time``), the default allocator against the
update before the exact KKT polish, measured two ways: the allocation module as it was
before the polish (read from git, commit ``PREPOLISH_COMMIT``, when the checkout has its
history: the update the target "<= 1.2 x" refers to) and today's module with
``polish=False`` (the same path without the exact answers: it also has today's cheaper data,
so it is the stricter baseline).

Run: ``python benchmarks/bench_allocation.py``.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from _timing import best_and_median, figure

from hhc.controllers.allocation import FlapLimitedAllocator
from hhc.controllers.limiters import ActuatorGroup

N_UPDATES = 200
#: the last commit before the exact KKT polish of the allocation (its parent's module)
PREPOLISH_COMMIT = "c5595b6^"


def _scenario(constraint: str, n_inputs: int, seed: int = 7, rate: bool = True):
    """Random T, limits active on every update; ``rate`` adds a blade-frame rate limit on the
    servoflap (it doubles that group's constraint rows)."""
    rng = np.random.default_rng(seed)
    T = rng.normal(size=(6, n_inputs))
    r = 1.0 if rate else None
    groups = [ActuatorGroup.for_actuator("servoflap1", 0, 2.0, rate_limit_deg=r)]
    if n_inputs == 12:
        groups = [
            ActuatorGroup.for_actuator("root_pitch", 0, 0.5, trim_deg=(0.0, 0.1, -0.1)),
            ActuatorGroup.for_actuator("servoflap1", 1, 2.0, rate_limit_deg=r),
        ]
    alloc = FlapLimitedAllocator(
        (6, n_inputs), groups, (1.0, 1e-3, 1e-2), 3, 3, constraint=constraint
    )
    z0 = 4.0 * rng.normal(size=6)
    rot = np.kron(np.eye(3), [[np.cos(0.05), -np.sin(0.05)], [np.sin(0.05), np.cos(0.05)]])
    zs = [z0]
    for _ in range(N_UPDATES - 1):
        zs.append(rot @ zs[-1] + 0.1 * rng.normal(size=6))
    return alloc, T, zs


def _time_path(alloc, T, zs, solve, stat=np.median) -> tuple[float, int, int]:
    u = np.zeros(alloc.n_inputs)
    times, n_active, n_fail = [], 0, 0
    for zd in zs:
        z = zd + T @ u
        t0 = time.perf_counter()
        du, status = solve(z, u, T)
        times.append(time.perf_counter() - t0)
        if status != "optimal":
            n_fail += 1
        du_free = alloc.unconstrained_optimum(z, u, T)
        n_active += bool(np.linalg.norm(du - du_free) > 1e-6)
        u = u + du
    return 1e3 * float(stat(times)), n_active, n_fail


def run() -> dict:
    """Median time per update (ms) of both paths, for the 'sampled' and 'cone' forms."""
    out: dict = {"n_updates": N_UPDATES}
    cases = [(n, c, rate) for n in (6, 12) for c in ("sampled", "cone") for rate in (False, True)]
    for n_inputs, constraint, rate in cases:
        alloc, T, zs = _scenario(constraint, n_inputs, rate=rate)
        key = f"{constraint}_6x{n_inputs}" + ("_rate" if rate else "")
        for path, fn in (
            ("parametric", alloc.solve_parametric),
            ("compiled", alloc.solve_compiled),
        ):
            fn(zs[0], np.zeros(n_inputs), T)  # warm-up (first cvxpy solve canonicalises)
            counts = dict(alloc.solve_counts)
            ms, n_active, n_fail = _time_path(alloc, T, zs, fn)
            out[f"{key}_{path}_ms"] = ms
            out[f"{key}_{path}_active"] = n_active
            out[f"{key}_{path}_failed"] = n_fail
        # the compiled path's answers: by the exact shortcut, by Clarabel (then polished to
        # the exact optimum when its KKT conditions verify)
        for k, v in alloc.solve_counts.items():
            out[f"{key}_compiled_{k}"] = v - counts[k]
        out[f"{key}_n_azimuth"] = alloc.n_azimuth
        out[f"{key}_rows"] = (
            int(alloc._A.shape[0]) if getattr(alloc, "_compiled_ready", False) else None
        )
    out.update(_against_prepolish())
    # headline figures: the default configuration of the HHC allocation (one servoflap,
    # sampled exact-enough limits, position limits); the others are listed above
    out["parametric_ms"] = out["sampled_6x6_parametric_ms"]
    out["compiled_ms"] = out["sampled_6x6_compiled_ms"]
    out.update(_setup())
    out.update(_new_structure_setup())
    return out


def _prepolish_module():
    """The allocation module of ``PREPOLISH_COMMIT`` (read with git, loaded as a sibling of
    today's so that its relative imports resolve), or None without git or that history."""
    root = Path(__file__).resolve().parent.parent
    try:
        src = subprocess.run(
            ["git", "show", f"{PREPOLISH_COMMIT}:controllers/allocation.py"],
            cwd=root,
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    name = "hhc.controllers._allocation_prepolish"
    spec = importlib.util.spec_from_loader(name, loader=None)
    mod = importlib.util.module_from_spec(spec)
    mod.__package__ = "hhc.controllers"
    sys.modules[name] = mod
    exec(compile(src, f"{PREPOLISH_COMMIT}:controllers/allocation.py", "exec"), mod.__dict__)
    return mod


def _against_prepolish(repeats: int = 5) -> dict:
    """CPU ms per update of the default (exact) compiled path, of today's ``polish=False`` and
    of the pre-polish module, interleaved update by update along the sequences of
    :func:`_scenario` (each allocator on its own closed loop): medians over ``repeats`` and
    their ratios."""
    old = _prepolish_module()
    out: dict = {"prepolish_commit": PREPOLISH_COMMIT if old is not None else None}
    clock = time.process_time
    for n_inputs in (6, 12):
        for constraint in ("sampled", "cone"):
            for rate in (False, True):
                exact, T, zs = _scenario(constraint, n_inputs, rate=rate)
                args = ((6, n_inputs), exact.groups, (exact.Wz, exact.Wu, exact.Wdu), 3, 3)
                allocs = [exact, FlapLimitedAllocator(*args, constraint=constraint, polish=False)]
                if old is not None:
                    allocs.append(old.FlapLimitedAllocator(*args, constraint=constraint))
                cpu = np.zeros((repeats, len(allocs)))
                for rep in range(repeats + 1):  # the first: warm-up
                    us = [np.zeros(n_inputs) for _ in allocs]
                    for zd in zs:
                        for i, alloc in enumerate(allocs):
                            z = zd + T @ us[i]
                            t0 = clock()
                            du, _ = alloc.solve_compiled(z, us[i], T)
                            if rep:
                                cpu[rep - 1, i] += clock() - t0
                            us[i] = us[i] + du
                ms = 1e3 * cpu / len(zs)
                key = f"{constraint}_6x{n_inputs}" + ("_rate" if rate else "")
                med = np.median(ms, axis=0)
                out[f"{key}_exact_cpu_ms"] = float(med[0])
                out[f"{key}_nopolish_cpu_ms"] = float(med[1])
                out[f"{key}_exact_vs_nopolish"] = float(med[0] / med[1])
                if old is not None:
                    out[f"{key}_prepolish_cpu_ms"] = float(med[2])
                    out[f"{key}_exact_vs_prepolish"] = float(med[0] / med[2])
    return out


def _new_structure_setup() -> dict:
    """The set-up of an allocator whose structure is new (the cvxpy statement, its
    compilation and the map read from it), paid once per structure.  (The derived compiled
    update was measured against the hand-built path it replaced when it landed: 0.998-1.21 x
    across runs; that frozen copy is not kept.)"""
    from hhc.controllers import allocation as new

    groups = [ActuatorGroup.for_actuator("servoflap1", 0, 2.0)]
    out = {}
    cold = []
    for _ in range(3):
        new._STRUCTURES.clear()
        t0 = time.perf_counter()
        new.FlapLimitedAllocator((6, 6), groups, (1.0, 1e-3, 1e-2), 3, 3)
        cold.append(time.perf_counter() - t0)
    out["new_structure_setup_ms"] = 1e3 * min(cold)
    return out


def _setup() -> dict:
    """Allocator construction for the model CH-47 (mu = 0.2, servoflap, 48 azimuth samples)
    against one compiled update of the same allocator, per actuator group."""
    from hhc.core.discrete import discretize
    from hhc.core.plant import make_plant
    from hhc.models import FlightCondition

    dp = discretize(make_plant("ch47-model", FlightCondition(0.2), actuators="servoflap"), 64)
    T = dp.tmatrix()
    groups = [ActuatorGroup.for_actuator("servoflap", 0, 5.0)]

    def build():
        return FlapLimitedAllocator(T.shape, groups, (1.0, 1e-4, 0.0), 3, 3, n_azimuth=48)

    build_best, _ = best_and_median(build, 20)
    alloc = build()
    rng = np.random.default_rng(3)
    z = 0.3 * rng.normal(size=6)
    u = np.zeros(6)
    upd_best, _ = best_and_median(lambda: alloc.solve_compiled(z, u, T), 50)
    return {
        "setup_ms_per_group": build_best * 1e3 / len(groups),
        "setup_update_ms": upd_best * 1e3,
        "setup_azimuth_samples": alloc.n_azimuth,
    }


def figures(r: dict) -> list[dict]:
    """The headline figures (ratios to baselines timed in the same run)."""
    out = []
    for form in ("cone", "sampled"):
        keys = [
            f"{form}_6x{n}" + ("_rate" if rate else "") for n in (6, 12) for rate in (False, True)
        ]
        worst_np = max(keys, key=lambda k: r[f"{k}_exact_vs_nopolish"])
        note = (
            f"CPU per update, interleaved, the worst of 6x6 / 6x12 with and without rate "
            f"limits ({worst_np}); today's module with polish=False (the same data path "
            f"without the exact answers): {r[f'{worst_np}_exact_vs_nopolish']:.2f} x"
        )
        if r.get("prepolish_commit") is None:
            out.append(
                figure(
                    f"allocation update, {form} form, exact answers",
                    r[f"{worst_np}_exact_cpu_ms"] * 1e-3,
                    "s",
                    baseline=r[f"{worst_np}_nopolish_cpu_ms"] * 1e-3,
                    baseline_label="the same update with polish=False (no git history)",
                    note=note,
                )
            )
            continue
        worst = max(keys, key=lambda k: r[f"{k}_exact_vs_prepolish"])
        out.append(
            figure(
                f"allocation update, {form} form, exact answers",
                r[f"{worst}_exact_cpu_ms"] * 1e-3,
                "s",
                baseline=r[f"{worst}_prepolish_cpu_ms"] * 1e-3,
                baseline_label=f"the update before the exact polish ({r['prepolish_commit']})",
                target=1.2 if form == "cone" else None,
                note=f"{worst}; " + note,
            )
        )
    return out + [
        figure(
            "allocator set-up per actuator group (model CH-47, 48 azimuths)",
            r["setup_ms_per_group"] * 1e-3,
            "s",
            baseline=r["setup_update_ms"] * 1e-3,
            baseline_label="one compiled allocation update",
            target=30.0,
        ),
        figure(
            "allocator set-up, new structure (cvxpy statement, compilation, map read once)",
            r["new_structure_setup_ms"] * 1e-3,
            "s",
            baseline=r["setup_update_ms"] * 1e-3,
            baseline_label="one compiled allocation update",
            note="paid once per structure (shape, groups, constraint form); later allocators "
            "of it cost the set-up above",
        ),
        figure(
            "allocation update, compiled Clarabel path",
            r["compiled_ms"] * 1e-3,
            "s",
            baseline=r["parametric_ms"] * 1e-3,
            baseline_label="the same update through cvxpy Parameters",
            note="200 re-solves with active blade limits",
        ),
    ]


if __name__ == "__main__":
    res = run()
    for k, v in res.items():
        print(f"{k:40s} {v:.3f}" if isinstance(v, float) else f"{k:40s} {v}")
