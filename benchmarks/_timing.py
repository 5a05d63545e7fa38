"""The one timing helper of the benchmarks (imported by the bench_*.py modules)."""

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
