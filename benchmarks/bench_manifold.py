"""Benchmark: the three OMPL constrained spaces and the batched projected sampler side by side
on the baton's re-engagement.

Finger 3 re-engages at configuration b (the object held by fingers 1 and 2): sample valid
states of its 2-D closure manifold (8 ambient coordinates, 6 equations) under form closure.
Reports, per sampler, the median over repeats of the time per valid sample and the
acceptance. "OMPL projected, inside" keeps only states strictly inside the box
(``interior=True``), as re-engagement does; "batched, inside" is ``sample_projected``, the same
kind of draws (uniform in the box, Newton projection) batched in numpy: what re-engagement
uses for ``space: projected``.

Run: ``PYTHONPATH=. python benchmarks/bench_manifold.py`` (it reuses the tests' case,
``tests/paper.py``).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import numpy as np

from hyperjump.planner.search.manifold import (
    SPACES,
    ManifoldSamples,
    sample_manifold,
    sample_projected,
    seed_ompl,
)
from tests.paper import reengagement_batch, reengagement_case, reengagement_constraint

SAMPLES = 20
REPEATS = 5
ATTEMPTS = 4000


def _measure(name: str, draw: Callable[[int], ManifoldSamples]) -> None:
    per_sample, accepted = [], []
    for repeat in range(REPEATS):
        start = time.perf_counter()
        result = draw(repeat)
        elapsed = time.perf_counter() - start
        per_sample.append(elapsed / max(len(result.states), 1) * 1e3)
        accepted.append(len(result.states) / result.attempts)
    print(
        f"  {name:22s} {statistics.median(per_sample):8.2f} ms per valid sample, "
        f"acceptance {statistics.median(accepted):6.1%}"
    )


def main() -> None:
    seed_ompl(1)
    case = reengagement_case()
    box = (case["lower"], case["upper"], case["valid"], SAMPLES)
    print(f"baton re-engagement of finger 3 at b, {SAMPLES} valid samples, median of {REPEATS}:")
    for space in SPACES:
        _measure(
            f"OMPL {space}",
            lambda _, space=space: sample_manifold(
                reengagement_constraint(case),
                *box,
                anchors=[case["x_b"]],
                space=space,
                max_attempts=ATTEMPTS,
            ),
        )
    _measure(
        "OMPL projected, inside",
        lambda _: sample_manifold(
            reengagement_constraint(case), *box, max_attempts=ATTEMPTS, interior=True
        ),
    )
    _measure(
        "batched, inside",
        lambda repeat: sample_projected(
            reengagement_batch(case), *box, np.random.default_rng(repeat), max_attempts=ATTEMPTS
        ),
    )


if __name__ == "__main__":
    main()
