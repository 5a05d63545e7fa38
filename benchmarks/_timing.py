"""The timing helpers of the benchmarks (imported by the bench_*.py modules): timing and the
headline-figure record every module reports (:func:`figure`)."""

from __future__ import annotations

import time

import numpy as np


def best_and_median(fn, repeat: int) -> tuple[float, float]:
    """Best and median wall time [s] of ``fn()`` over ``repeat`` calls after one warm-up call
    (imports, caches); the best is the figure least disturbed by a shared, noisy machine."""
    fn()
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return min(ts), float(np.median(ts))


def figure(
    name: str,
    value: float,
    unit: str,
    *,
    baseline: float | None = None,
    baseline_label: str = "",
    target: float | None = None,
    note: str = "",
) -> dict:
    """One headline figure of a benchmark, for ``benchmarks/results.json`` and the README.

    With a ``baseline`` (timed in the same run) the figure is the ratio ``value / baseline``
    and ``target`` bounds that ratio; without one, ``target`` bounds the value itself (a count
    such as model evaluations).  ``pass`` is ``None`` without a target.
    """
    ratio = None if baseline is None else float(value) / float(baseline)
    judged = value if ratio is None else ratio
    return {
        "name": name,
        "value": float(value),
        "unit": unit,
        "baseline": None if baseline is None else float(baseline),
        "baseline_label": baseline_label,
        "ratio": ratio,
        "target": target,
        "pass": None if target is None else bool(judged <= target),
        "note": note,
    }
