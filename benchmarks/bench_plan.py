"""Benchmark: planning the baton for N half turns (N = 1, 2, 5, 10), median of repeats.

Each plan runs in its own process (``hyperjump plan ... --json``), as users run it: OMPL seeds
once per process, so a fresh process per plan is what the CLI's determinism rests on. The
time reported is the JSON's ``planning_time_s`` (planning only: no interpreter start-up;
the compiled kernels are in the cache after a warm-up run). The growth in N should be linear.

Run: ``python benchmarks/bench_plan.py [--repeats R] [--turns 1 2 5 10]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def run(half_turns: int, seed: int) -> dict:
    """Plan the baton in a fresh process and return its JSON summary."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "summary.json"
        command = [
            sys.executable,
            "-m",
            "hyperjump",
            "plan",
            str(ROOT / "problems/baton.yaml"),
            "--set",
            f"half_turns={half_turns}",
            "--seed",
            str(seed),
            "--time-limit",
            str(60 * half_turns),
            "--json",
            str(out),
            "--quiet",
        ]
        done = subprocess.run(command, capture_output=True, text=True, check=False)
        if not out.exists():
            return {"outcome": f"exit {done.returncode}: {done.stderr.strip()[:200]}"}
        return json.loads(out.read_text())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--turns", type=int, nargs="+", default=[1, 2, 5, 10])
    args = parser.parse_args()
    run(1, 0)  # warm-up: compile and cache the kernels
    print(f"baton, N half turns: median planning time over {args.repeats} seeds (0..)")
    print(f"{'N':>3} {'segments':>9} {'jumps':>6} {'time (s)':>9} {'per half turn (s)':>18}")
    for n in args.turns:
        results = [run(n, seed) for seed in range(args.repeats)]
        planned = [r for r in results if r.get("outcome") == "planned"]
        if not planned:
            print(f"{n:>3}  no plan: {results[0].get('reason') or results[0].get('outcome')}")
            continue
        median = statistics.median(r["planning_time_s"] for r in planned)
        note = "" if len(planned) == len(results) else f"  ({len(planned)}/{len(results)} planned)"
        velocity = planned[0]["segments"] - planned[0]["jumps"]
        print(
            f"{n:>3} {velocity:>9} {planned[0]['jumps']:>6} {median:>9.2f} "
            f"{median / n:>18.2f}{note}"
        )


if __name__ == "__main__":
    main()
