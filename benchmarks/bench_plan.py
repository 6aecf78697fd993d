"""Benchmark: planning time of the bundled and test tasks, side by side with a baseline checkout.

Each plan runs in its own process (``python -m hyperjump plan ... --json``), as users run it.
The time compared is the JSON's ``planning_time_s`` (planning only: no interpreter start-up)
less the time spent compiling kernels the cache did not have (``timings_s["compile"]``); the
whole process's wall time (start-up, imports, loading the task, planning, writing) is
reported beside it, and this
checkout's breakdown by stage (``timings_s``: velocity segments, release tests,
re-engagement sampling, look-ahead, refinement, transit, per-sample diagnostics). Runs of
this checkout and of the baseline alternate, so that both see the same machine load; the
figures to compare are the ratios.

The baseline is another checkout of the project (for example the commit the speed work
started from) with its own virtual environment::

    git worktree add ../baseline d823ce6
    python -m venv ../baseline/.venv && ../baseline/.venv/bin/pip install -e ../baseline

Run: ``python benchmarks/bench_plan.py [--baseline ../baseline] [--repeats 3] [--cases ...]
[--json results.json]``; ``scripts/benchmarks_page.py`` writes ``BENCHMARKS.md`` from the JSON.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: name -> (task file relative to a checkout's root, overrides, whether the baseline runs it)
CASES: dict[str, tuple[str, dict[str, str], bool]] = {
    "baton N=1": ("problems/baton.yaml", {"half_turns": "1"}, True),
    "baton N=2": ("problems/baton.yaml", {"half_turns": "2"}, True),
    "baton N=5": ("problems/baton.yaml", {"half_turns": "5"}, True),
    "baton N=10": ("problems/baton.yaml", {"half_turns": "10"}, True),
    "ball 1/6 turn": ("problems/three_finger_ball.yaml", {"turns": "1/6"}, True),
    "ball full turn": ("problems/three_finger_ball.yaml", {"turns": "1"}, True),
    "four-finger ball full turn": ("tests/tasks/four_finger_ball.yaml", {"turns": "1"}, False),
}
#: Cases that take long: one seed only (ten baton half turns take 4 s now: three seeds, as
#: the others).
LONG = {"ball full turn", "four-finger ball full turn"}


def command(checkout: Path, task: str, overrides: dict[str, str], seed: int, out: Path):
    """The command line that plans ``task`` in ``checkout`` (its own interpreter)."""
    python = checkout / ".venv" / "bin" / "python"
    python = python if python.exists() else Path(sys.executable)
    entry = (
        ["-m", "hyperjump"] if (checkout / "__main__.py").exists() else [str(checkout / "cli.py")]
    )
    argv = [str(python), *entry, "plan", str(checkout / task), "--seed", str(seed)]
    for name, value in overrides.items():
        argv += ["--set", f"{name}={value}"]
    return [*argv, "--time-limit", "3600", "--json", str(out), "--quiet"]


def run(checkout: Path, task: str, overrides: dict[str, str], seed: int) -> dict:
    """Plan in a fresh process and return its JSON summary (or the failure)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "summary.json"
        env = {**os.environ, "HYPERJUMP_CACHE": str(checkout / ".cache" / "kernels")}
        started = time.perf_counter()
        done = subprocess.run(
            command(checkout, task, overrides, seed, out),
            capture_output=True,
            text=True,
            check=False,
            env=env,
            cwd=checkout,
        )
        wall = time.perf_counter() - started
        if not out.exists():
            return {"outcome": f"exit {done.returncode}", "reason": done.stderr.strip()[-300:]}
        summary = json.loads(out.read_text())
        # a case whose kernels are not in the cache yet compiles them during its first plan:
        # that is not planning (older checkouts do not report it: 0)
        compiling = summary.get("timings_s", {}).get("compile", 0.0)
        summary["search_s"] = summary["planning_time_s"] - compiling
        return {**summary, "process_wall_s": wall}


def _median(results: list[dict], key: str) -> float | None:
    values = [r[key] for r in results if r.get("outcome") == "planned"]
    return statistics.median(values) if values else None


def _describe(checkout: Path) -> str:
    """A checkout by its commit (and its path)."""
    done = subprocess.run(
        ["git", "-C", str(checkout), "rev-parse", "--short", "HEAD"],
        capture_output=True,
        text=True,
        check=False,
    )
    commit = done.stdout.strip() or "unknown commit"
    return f"{commit} ({checkout.name})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, help="a baseline checkout with its .venv")
    parser.add_argument("--repeats", type=int, default=3, help="seeds per case (0, 1, …)")
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    parser.add_argument("--json", type=Path, help="write the results here")
    parser.add_argument(
        "--skip-baseline",
        nargs="*",
        default=[],
        choices=list(CASES),
        help="cases the baseline does not run (the ball's full turn takes it minutes)",
    )
    args = parser.parse_args()
    checkouts = {"this": ROOT}
    if args.baseline is not None:
        checkouts["baseline"] = args.baseline.resolve()
    for checkout in checkouts.values():  # warm-up: compile and cache the kernels
        run(checkout, "problems/baton.yaml", {}, 0)
    results: dict[str, dict] = {}
    for case in args.cases:
        task, overrides, baseline_too = CASES[case]
        seeds = [0] if case in LONG else list(range(args.repeats))
        runs: dict[str, list[dict]] = {name: [] for name in checkouts}
        for seed in seeds:
            for name, checkout in checkouts.items():
                if name == "baseline" and (not baseline_too or case in args.skip_baseline):
                    continue
                runs[name].append(run(checkout, task, overrides, seed))
        entry = {"seeds": seeds}
        for name, found in runs.items():
            if not found:
                continue
            planned = [r for r in found if r.get("outcome") == "planned"]
            timings = [r.get("timings_s", {}) for r in planned]
            stages = sorted({k for t in timings for k in t})
            entry[name] = {
                "planned": len(planned),
                "runs": len(found),
                "median_s": _median(found, "search_s"),
                "median_planning_s": _median(found, "planning_time_s"),
                "median_process_s": _median(found, "process_wall_s"),
                "segments": [r.get("segments") for r in found],
                "jumps": [r.get("jumps") for r in found],
                "stages_s": {k: statistics.median(t.get(k, 0.0) for t in timings) for k in stages},
                "failures": [r.get("reason") for r in found if r.get("outcome") != "planned"],
            }
        this, base = entry.get("this", {}), entry.get("baseline", {})
        if this.get("median_s") and base.get("median_s"):
            entry["speedup"] = base["median_s"] / this["median_s"]
        results[case] = entry
        line = f"{case:<28} this {this.get('median_s') or float('nan'):8.2f} s"
        if base:
            line += f"  baseline {base.get('median_s') or float('nan'):8.2f} s"
        if "speedup" in entry:
            line += f"  {entry['speedup']:5.1f}x"
        print(line, flush=True)
    report = {
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": {
            "platform": platform.platform(),
            "python": platform.python_version(),
            "cpus": os.cpu_count(),
            "load_average": os.getloadavg(),
        },
        "baseline": _describe(args.baseline) if args.baseline else None,
        "cases": results,
    }
    if args.json:
        args.json.write_text(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
