"""Timing shared by the benchmark scripts (they run as `python bench/<name>.py`)."""

from __future__ import annotations

import statistics
import time


def median_time(fn, repeat: int) -> float:
    """Median wall time of `repeat` calls of `fn` after one warm-up call (imports, caches)."""
    fn()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)
