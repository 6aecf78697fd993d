"""Benchmark: what smoothing a plan costs against planning it (issue 17).

For each case (the baton's half turn, §3.5; the ball's 1/6 turn), in one process and after a
warm-up plan (compiled kernels, the time-law NLPs built):

* planning: ``planner.registry.plan(..., smooth=False)``'s ``planning_time_s`` (the search);
* smoothing: ``planner.timing.smooth.smooth_plan`` on that plan (wall time: the paths' derivatives,
  the IPOPT solves, the new segments' diagnostics), per segment its IPOPT iterations and solve
  time, and the segment's duration before and after;
* the final check: ``planner.verify.verify`` of the smoothed plan (its fine-grid check of the
  trajectory is new with smoothing; of the raw plan, for comparison).

Medians over ``--repeats`` seeds; the figures to read are the ratios smoothing / planning and
(smoothing + the fine-grid check's extra time) / planning (target: below 1). The warm-up
plan's smoothing is reported too: it builds the time-law NLPs a process needs.

Run: ``python benchmarks/bench_smoothing.py [--repeats 3] [--cases baton ball]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

from hyperjump import problems
from hyperjump.planner.registry import plan
from hyperjump.planner.timing.smooth import smooth_plan
from hyperjump.planner.verify import verify
from tests.paths import BALL, BATON

CASES = {
    "baton half turn": (BATON, {}),
    "ball 1/6 turn": (BALL, {"turns": "1/6"}),
}


def one_run(problem, seed):
    raw = plan(problem, seed=seed, smooth=False)
    started = time.perf_counter()
    smoothed = smooth_plan(problem, raw)
    smoothing = time.perf_counter() - started
    started = time.perf_counter()
    verify(problem, raw)
    verify_raw = time.perf_counter() - started
    started = time.perf_counter()
    checked = verify(problem, smoothed)
    verify_smoothed = time.perf_counter() - started
    return raw, checked, smoothing, verify_raw, verify_smoothed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=3, help="seeds per case")
    parser.add_argument("--cases", nargs="*", default=["baton", "ball"], help="baton, ball")
    args = parser.parse_args()
    chosen = {k: v for k, v in CASES.items() if any(k.startswith(c) for c in args.cases)}
    for name, (task, overrides) in chosen.items():
        problem = problems.load(task, overrides=overrides)
        warm_up = one_run(problem, 0)  # kernels compiled, the time-law NLPs built
        rows = [one_run(problem, seed) for seed in range(args.repeats)]
        planning = [r[0].planning_time_s for r in rows]
        smoothing = [r[2] for r in rows]
        print(f"\n{name} ({args.repeats} seeds, medians)")
        print(f"  planning            {statistics.median(planning):7.3f} s")
        ratio = statistics.median(s / p for s, p in zip(smoothing, planning, strict=True))
        print(f"  smoothing           {statistics.median(smoothing):7.3f} s   ratio {ratio:.2f}")
        print(
            f"  verify              {statistics.median(r[3] for r in rows):7.3f} s raw, "
            f"{statistics.median(r[4] for r in rows):.3f} s smoothed (fine-grid check)"
        )
        verify_added = [r[4] - r[3] for r in rows]
        extra = [s + v for s, v in zip(smoothing, verify_added, strict=True)]
        ratio = statistics.median(e / p for e, p in zip(extra, planning, strict=True))
        print(
            f"  smoothing + check   {statistics.median(extra):7.3f} s   ratio {ratio:.2f} "
            "(all that smoothing by default adds)"
        )
        print(
            f"  first plan          {warm_up[1].smoothing.time_s:7.3f} s smoothing, of which "
            f"{warm_up[1].smoothing.build_time_s:.3f} s building the time-law NLPs (once per "
            "process and size)"
        )
        raw, smoothed = rows[0][0], rows[0][1]
        print(
            f"  outcome             {smoothed.status.value}; duration "
            f"{raw.segments[-1].t[-1]:.3f} s -> {smoothed.segments[-1].t[-1]:.3f} s"
        )
        for record in smoothed.smoothing.segments:
            print(
                f"  segment {record.segment + 1:2d}          {record.solve_time_s:7.3f} s, "
                f"{record.iterations:3d} IPOPT iterations ({record.ipopt_status}), "
                f"{record.duration_before_s:.3f} s -> {record.duration_after_s:.3f} s"
            )


if __name__ == "__main__":
    main()
