"""Per-stage wall time of one algorithm call: the `timing_s` of a GraspResult."""

from __future__ import annotations

import time


class StageTimer:
    """Wall seconds per named stage, each `lap` adding the time since the previous one (a stage
    lapped twice accumulates); `done()` adds `total`, the time since the timer started."""

    def __init__(self) -> None:
        self.t0 = self._last = time.perf_counter()
        self.stages: dict[str, float] = {}

    def lap(self, name: str) -> None:
        now = time.perf_counter()
        self.stages[name] = self.stages.get(name, 0.0) + now - self._last
        self._last = now

    def done(self) -> dict[str, float]:
        """The stages and their `total` (wall time since the start)."""
        self.stages["total"] = time.perf_counter() - self.t0
        return self.stages
