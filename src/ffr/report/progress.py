"""A progress bar on stderr that appears only when a run is going to take a while."""
from __future__ import annotations

import sys
import time
from typing import TextIO

from tqdm import tqdm


class DeferredProgress:
    """Counts work units; opens a tqdm bar once the projected run time exceeds `threshold_s`.

    Short runs (tests, quick checks) stay silent; a long run shows its bar after the first
    ~`probe_s` seconds, when the rate is known well enough to project the total.
    """

    def __init__(self, total: int, unit: str = "step", enabled: bool = True, threshold_s: float = 2.0,
                 probe_s: float = 0.5, stream: TextIO | None = None) -> None:
        self.total = int(total)
        self.unit = unit
        self.enabled = enabled
        self.threshold_s = threshold_s
        self.probe_s = probe_s
        self.stream = stream if stream is not None else sys.stderr
        self.done = 0
        self._start = time.perf_counter()
        self._bar: tqdm | None = None

    def update(self, n: int) -> None:
        """Record n more units of work done."""
        self.done += int(n)
        if self._bar is not None:
            self._bar.update(int(n))
            return
        if not self.enabled or self.done <= 0:
            return
        elapsed = time.perf_counter() - self._start
        if elapsed < self.probe_s:
            return
        projected = elapsed * self.total / self.done
        if projected > self.threshold_s and self.done < self.total:
            self._bar = tqdm(total=self.total, initial=self.done, unit=self.unit, file=self.stream,
                             dynamic_ncols=True, leave=False)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> "DeferredProgress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
