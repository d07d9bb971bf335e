"""Wall-clock time of a pipeline's stages, shared by the demos."""

from __future__ import annotations

import time


class Laps:
    """Record the seconds since the previous lap (or since creation) under a stage name.

    Examples
    --------
    >>> laps = Laps()
    >>> laps.lap("simulate")
    >>> list(laps.timings)
    ['simulate']
    """

    def __init__(self) -> None:
        self.timings: dict[str, float] = {}
        self._t = time.perf_counter()

    def lap(self, name: str) -> None:
        """Close the stage ``name``: its time is the time since the last lap."""
        now = time.perf_counter()
        self.timings[name] = now - self._t
        self._t = now
