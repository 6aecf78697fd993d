"""The one timing helper the benchmarks share (machines here are noisy: report medians)."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def median_us(function: Callable[[], object], calls: int, repeats: int = 7) -> float:
    """Median over ``repeats`` batches of ``calls`` calls of the time per call (µs)."""
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            function()
        samples.append((time.perf_counter() - start) / calls * 1e6)
    return statistics.median(samples)
