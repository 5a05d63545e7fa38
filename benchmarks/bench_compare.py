"""Timing of :func:`hhc.studies.comparison.compare` on its defaults (target: <= 15 s wall time).

The defaults are the toolbox's main job (``hhc demo``): model CH-47, mu = 0.2, the default
3/rev hub disturbance, 3 actuator sets x 3 controllers, 60 revolutions x 64 steps, plus one
authority SOCP per actuator set.  The first call includes the one-off imports (python-control,
cvxpy) and is reported separately; the target applies to it, since that is what a user waits
for.  Per-stage times come from ``ComparisonResult.timings_s``.

Note: dense LAPACK calls of the LQG design (Riccati QZ, eigenvalues of ~150-state matrices)
slow down several-fold when multi-threaded BLAS competes for busy cores; set
``OPENBLAS_NUM_THREADS=1`` on a shared machine for stable numbers.

Run: ``python benchmarks/bench_compare.py``.
"""

from __future__ import annotations

import time

from _timing import figure

TARGET_S = 15.0


def run() -> dict:
    """Wall time of ``compare()`` on defaults: first call (with imports) and a repeat."""
    t0 = time.perf_counter()
    from hhc.studies.comparison import compare

    first = compare()
    t_first = time.perf_counter() - t0
    t1 = time.perf_counter()
    again = compare()
    t_again = time.perf_counter() - t1
    stages: dict[str, float] = {}
    for key, v in again.timings_s.items():
        stage = key.split("/")[-1]
        stages[stage] = stages.get(stage, 0.0) + v
    return {
        "first_call_s": t_first,
        "repeat_call_s": t_again,
        "target_s": TARGET_S,
        "within_target": t_first <= TARGET_S,
        "runs": len(first.runs),
        "repeat_stage_totals_s": stages,
    }


def figures(r: dict) -> list[dict]:
    """The headline figure: one comparison on defaults, imports already paid."""
    return [
        figure(
            f"compare() on defaults ({r['runs']} closed loops + capacities), repeat call",
            r["repeat_call_s"],
            "s",
            note=f"first call with imports {r['first_call_s']:.2f} s",
        )
    ]


def format_table(results: dict) -> str:
    lines = [
        f"compare() on defaults ({results['runs']} closed loops + authorities)",
        f"  first call (with imports)  {results['first_call_s']:7.2f} s   "
        f"target <= {results['target_s']:g} s: {'ok' if results['within_target'] else 'SLOW'}",
        f"  repeat call                {results['repeat_call_s']:7.2f} s",
        "  repeat, per stage (summed over actuator sets):",
    ]
    for k, v in sorted(results["repeat_stage_totals_s"].items(), key=lambda kv: -kv[1]):
        lines.append(f"    {k:<24} {v:7.3f} s")
    return "\n".join(lines)


if __name__ == "__main__":
    print(format_table(run()))
