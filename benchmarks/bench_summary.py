"""Run-summary benchmark: what a sweep case spends on its summary (issue 20 item 2).

The 40-case grid of the issue's profile (mu 0.1-0.4 x the first 5 flap spans of
:mod:`bench_sweep` x servoflap / both, allocation, 60 revolutions, periodic rotor) runs serially
in a child process; the child times, inside that sweep, every ``SimulationResult.summary``
and its two costly parts, the continuous peaks (``continuous_peaks``; it includes the first
access to the run's sample histories, ``histories``, timed on their own too) and the actuator
loads (``actuator_loads``), in CPU time (``time.process_time``) and wall time, and the whole
sweep.

A/B: give ``--baseline TREE``, a checkout of the code to compare with (for example
``git archive <commit> | tar -x -C TREE``); the children alternate between that tree and this
one (``PYTHONPATH``), ``--repeat`` times each, in one run, and the per-case figures are the best
of each side with their ratio.  The continuous peaks are also timed within this tree alone,
pruned against refining every candidate (``prune=False``), interleaved in one process.

Run: ``python benchmarks/bench_summary.py [--baseline TREE] [--repeat 3]`` (about 15 s a child);
``make bench`` runs :func:`run` (this tree alone, no baseline).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SPANS = [f"{r:.2f}-{r + 0.2:.2f}" for r in [0.35, 0.40, 0.45, 0.50, 0.55]]
GRID = {"mu": [0.1, 0.2, 0.3, 0.4], "flap_span": SPANS, "actuators": ["servoflap", "both"]}
PARTS = ("summary", "continuous_peaks", "actuator_loads", "histories")


def child() -> dict:
    """Time the 40-case sweep and, inside it, the summaries and their parts (this process)."""
    import functools

    from hhc.core.results import SimulationResult
    from hhc.studies.scenario import default_study
    from hhc.studies.sweeps import sweep

    spent = {p: [0.0, 0.0] for p in PARTS}  # cpu, wall
    depth = {"n": 0}

    def timed(name, fn):
        @functools.wraps(fn)
        def wrapper(*a, **k):
            depth["n"] += 1
            c, t = time.process_time(), time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                spent[name][0] += time.process_time() - c
                spent[name][1] += time.perf_counter() - t
                depth["n"] -= 1

        return wrapper

    summary = SimulationResult.__dict__["summary"]
    SimulationResult.summary = property(timed("summary", summary.fget))
    for name in PARTS[1:3]:
        setattr(SimulationResult, name, timed(name, getattr(SimulationResult, name)))
    # the sample histories, formed on first access (inside the continuous peaks' figure)
    samples = SimulationResult.__dict__["_samples"]
    samples.func = timed("histories", samples.func)

    def base(k: int):
        return default_study().with_values(
            {"controller.name": "allocation", "flight.ct_sigma": 0.1 + 1e-6 * k}
        )

    one = {"mu": [0.2], "flap_span": ["0.60-0.80"], "actuators": ["servoflap"]}
    sweep(base(1), one, workers=1, progress=False)  # imports, rotor structure
    for v in spent.values():
        v[:] = [0.0, 0.0]
    c, t = time.process_time(), time.perf_counter()
    res = sweep(base(2), GRID, workers=1, progress=False)
    cpu, wall = time.process_time() - c, time.perf_counter() - t
    n = len(res.rows)
    assert n == 40 and not res.failures
    out = {"cases": n, "sweep_cpu_ms": 1e3 * cpu / n, "sweep_wall_ms": 1e3 * wall / n}
    for name, (pc, pw) in spent.items():
        out[f"{name}_cpu_ms"] = 1e3 * pc / n
        out[f"{name}_wall_ms"] = 1e3 * pw / n
    return out


def pruning(repeat: int) -> dict:
    """Per-case CPU ms of the continuous peaks, pruned and refining every candidate, timed
    interleaved in this process on 40 fresh results of the grid (their histories formed)."""
    import dataclasses

    import numpy as np

    from hhc.studies.run import run_scenario
    from hhc.studies.scenario import default_study
    from hhc.studies.sweeps import cases

    sc0 = default_study().with_values({"controller.name": "allocation"})
    sims = [run_scenario(sc, details=False).simulation for sc, _ in cases(sc0, GRID)[0]]
    best = {True: np.inf, False: np.inf}
    for _ in range(repeat):
        for prune in (False, True):
            fresh = [dataclasses.replace(s) for s in sims]
            for f, s in zip(fresh, sims, strict=True):
                f.__dict__["_samples"] = s._samples
                f.sampled_peak_deflection  # noqa: B018  (not timed: the same either way)
            c = time.process_time()
            for f in fresh:
                f.continuous_peaks(prune=prune)
            best[prune] = min(best[prune], (time.process_time() - c) / len(fresh))
    return {"refine_all_cpu_ms": 1e3 * best[False], "pruned_cpu_ms": 1e3 * best[True]}


def run_child(tree: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    # run from the tree's benchmarks folder so that this tree's package is not on the path
    cmd = [sys.executable, str(HERE / "bench_summary.py"), "--child"]
    done = subprocess.run(cmd, env=env, cwd=tree, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def run() -> dict:
    """For ``make bench`` (:mod:`run`): this tree's per-case figures (one child sweep, best
    of 2) and the pruning's A/B within this process."""
    sweeps = [run_child(HERE.parent) for _ in range(2)]
    best = {k: min(r[k] for r in sweeps) for k in sweeps[0] if k.endswith("_ms")}
    return {"per_case": best, "continuous_peaks": pruning(3)}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--baseline", type=Path, help="a checkout of the code to compare with")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(child()))
        return
    ours = HERE.parent
    trees = {"this": ours} | ({"baseline": args.baseline.resolve()} if args.baseline else {})
    runs: dict[str, list[dict]] = {k: [] for k in trees}
    for _ in range(args.repeat):
        for name, tree in trees.items():
            runs[name].append(run_child(tree))
    keys = [k for k in runs["this"][0] if k.endswith("_ms")]
    best = {name: {k: min(r[k] for r in rs) for k in keys} for name, rs in runs.items()}
    print(f"per case, best of {args.repeat} (40-case sweep, serial, single-threaded BLAS)")
    print(f"{'':24s}" + "".join(f"{n:>12s}" for n in best) + ("   ratio" if len(best) > 1 else ""))
    for k in keys:
        row = "".join(f"{best[n][k]:12.2f}" for n in best)
        if len(best) > 1:
            row += f"  {best['this'][k] / best['baseline'][k]:6.3f}"
        print(f"{k:24s}{row}")
    p = pruning(args.repeat)
    print(
        f"continuous peaks, this tree: pruned {p['pruned_cpu_ms']:.2f} ms, refining every "
        f"candidate {p['refine_all_cpu_ms']:.2f} ms per case (CPU, interleaved), ratio "
        f"{p['pruned_cpu_ms'] / p['refine_all_cpu_ms']:.3f}"
    )


if __name__ == "__main__":
    main()
