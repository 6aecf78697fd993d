"""Benchmark: the three OMPL constrained spaces side by side on the baton's re-engagement.

Finger 3 re-engages at configuration b (the object held by fingers 1 and 2): sample valid
states of its 2-D closure manifold (8 ambient coordinates, 6 equations) under form closure.
Reports, per space, the median over repeats of the time per valid sample and the acceptance.

Run: ``PYTHONPATH=. python benchmarks/bench_manifold.py`` (it reuses the test's case).
"""

from __future__ import annotations

import statistics
import time

from hyperjump.planner.manifold import SPACES, sample_manifold, seed_ompl
from tests.test_manifold import _constraint, reengagement_case

SAMPLES = 20
REPEATS = 5


def main() -> None:
    seed_ompl(1)
    case = reengagement_case()
    print(f"baton re-engagement of finger 3 at b, {SAMPLES} valid samples, median of {REPEATS}:")
    for space in SPACES:
        per_sample, accepted = [], []
        for _ in range(REPEATS):
            start = time.perf_counter()
            result = sample_manifold(
                _constraint(case),
                case["lower"],
                case["upper"],
                case["valid"],
                SAMPLES,
                anchors=[case["x_b"]],
                space=space,
                max_attempts=4000,
            )
            elapsed = time.perf_counter() - start
            n = max(len(result.states), 1)
            per_sample.append(elapsed / n * 1e3)
            accepted.append(len(result.states) / result.attempts)
        print(
            f"  {space:15s} {statistics.median(per_sample):8.2f} ms per valid sample, "
            f"acceptance {statistics.median(accepted):6.1%}"
        )


if __name__ == "__main__":
    main()
