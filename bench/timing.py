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


def timed(fn, repeat: int, cpu: list | None = None) -> list[float]:
    """Wall times of `repeat` calls after a warm-up; the process CPU times go to `cpu` (on a
    shared machine CPU time is what the code costs, wall time what a user waits)."""
    fn()
    out = []
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        fn()
        out.append(time.perf_counter() - t)
        if cpu is not None:
            cpu.append(time.process_time() - c)
    return out
