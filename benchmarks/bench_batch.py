"""Benchmark: throughput of a 40-run baton sweep (2 object radii x 20 seeds, half turns).

Three ways, each repeated, the repeats interleaved so that load on the machine falls on all:

* sequential (the baseline): the 40 plans one after another, each ``hyperjump plan ... --out
  --json`` in its own process, as a user would script it;
* pool: ``hyperjump batch SWEEP --out DIR --jobs J`` (a local pool, one process per plan);
* ray: ``hyperjump batch SWEEP --out DIR --ray --jobs J`` (a local Ray started for the batch:
  its start-up and shutdown are inside the wall time; measured alone too).

Reported per way (medians over the repeats): the wall time of the sweep, the speed-up against
sequential, the per-run overhead ``(slots * wall - sum of planning times) / runs`` (the time
of a worker slot per run not spent planning: interpreter start-up, imports, loading, writing,
scheduling; slots = 1 sequential, J otherwise), from the runs themselves the median of
``wall_time_s - planning_time_s`` (one run's cost besides planning, seen by its worker), and
the CPU time (user + system) of the way's processes per run with the cores it got (CPU time /
wall time). On a machine shared with other work the wall times say how much of the machine
the way got; the CPU time per run does not depend on that (Ray's plan processes are not
children of this one: its CPU time is not counted). The planning time limit is 60 s, so that
a loaded machine does not turn slow plans into failures. The compiled kernels are in the
cache after a warm-up run.

Run: ``python benchmarks/bench_batch.py [--repeats R] [--jobs J] [--seeds N]``.
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pyarrow.parquet as pq
import yaml

ROOT = Path(__file__).resolve().parent.parent
BATON = ROOT / "problems" / "baton.yaml"
RADII = ("0.010", "0.012")


def write_sweep(folder: Path, seeds: int) -> Path:
    """The benchmark's sweep file: 2 radii x ``seeds`` seeds of the baton's half turn."""
    path = folder / "sweep.yaml"
    data = {
        "description": "bench_batch: the baton over two radii",
        "tasks": [str(BATON)],
        "grid": {"r_o": list(RADII), "half_turns": 1},
        "seeds": {"count": seeds},
        "settings": [{"time_limit": 60}],
        "timeout": 300,
    }
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def plan_once(folder: Path, r_o: str, seed: int) -> dict:
    """One plan through ``hyperjump plan`` in a fresh process: its summary and wall time."""
    csv_path, json_path = folder / f"{r_o}_{seed}.csv", folder / f"{r_o}_{seed}.json"
    command = [sys.executable, "-m", "hyperjump", "plan", str(BATON), "--set", f"r_o={r_o}"]
    command += ["--set", "half_turns=1", "--seed", str(seed), "--time-limit", "60"]
    command += ["--out", str(csv_path), "--json", str(json_path), "--quiet"]
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        return {"outcome": f"exit {done.returncode}", "wall_time_s": wall}
    summary = json.loads(json_path.read_text())
    return {**summary, "wall_time_s": wall}


def children_cpu_s() -> float:
    """User + system CPU time of this process's finished children and theirs (s)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def sequential(seeds: int) -> tuple[float, float, list[dict]]:
    """The baseline: every plan one after another. (wall s, CPU s, one dict per run)."""
    with tempfile.TemporaryDirectory() as tmp:
        cpu, start = children_cpu_s(), time.perf_counter()
        runs = [plan_once(Path(tmp), r_o, seed) for r_o in RADII for seed in range(seeds)]
        return time.perf_counter() - start, children_cpu_s() - cpu, runs


def batch(sweep: Path, jobs: int, ray: bool) -> tuple[float, float, list[dict]]:
    """``hyperjump batch`` into a fresh directory. (wall s, CPU s, the table's rows)."""
    with tempfile.TemporaryDirectory() as tmp:
        command = [sys.executable, "-m", "hyperjump", "batch", str(sweep), "--out", tmp]
        command += ["--jobs", str(jobs), "--quiet", *(["--ray"] if ray else [])]
        cpu, start = children_cpu_s(), time.perf_counter()
        done = subprocess.run(command, capture_output=True, text=True, check=False)
        wall, cpu = time.perf_counter() - start, children_cpu_s() - cpu
        if done.returncode != 0:
            raise SystemExit(f"batch failed ({done.returncode}): {done.stderr}")
        return wall, cpu, pq.read_table(Path(tmp) / "results.parquet").to_pylist()


def ray_start_s(jobs: int) -> float:
    """A local Ray's start-up and shutdown alone, as the batch starts it (s)."""
    code = (
        "import logging, os, time; os.environ.setdefault('RAY_USAGE_STATS_ENABLED', '0');"
        "import ray; t = time.perf_counter();"
        f"ray.init(num_cpus={jobs}, include_dashboard=False, log_to_driver=False,"
        " logging_level=logging.WARNING, _node_ip_address='127.0.0.1');"
        "ray.shutdown(); print(time.perf_counter() - t)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--seeds", type=int, default=20, help="seeds per radius (runs: 2x)")
    args = parser.parse_args()
    n_runs = len(RADII) * args.seeds
    with tempfile.TemporaryDirectory() as tmp:
        sweep = write_sweep(Path(tmp), args.seeds)
        plan_once(Path(tmp), RADII[0], 0)  # warm-up: compile and cache the kernels
        results: dict[str, list[tuple[float, float, list[dict]]]] = {"sequential": [], "pool": []}
        results["ray"] = []
        for _ in range(args.repeats):
            results["sequential"].append(sequential(args.seeds))
            results["pool"].append(batch(sweep, args.jobs, ray=False))
            results["ray"].append(batch(sweep, args.jobs, ray=True))
        ray_alone = statistics.median(ray_start_s(args.jobs) for _ in range(args.repeats))
    print(
        f"baton half turns, {n_runs} runs (2 radii x {args.seeds} seeds), {args.jobs} jobs, "
        f"medians over {args.repeats} repeats"
    )
    print(
        f"{'way':<11} {'wall (s)':>9} {'speed-up':>9} {'overhead/run (s)':>17} "
        f"{'run - planning (s)':>19} {'CPU/run (s)':>12} {'cores':>6} {'planned':>8}"
    )
    baseline = statistics.median(wall for wall, _, _ in results["sequential"])
    for way, repeats in results.items():
        slots = 1 if way == "sequential" else args.jobs
        walls, overheads, extras, planned, cpus, cores = [], [], [], [], [], []
        for wall, cpu, runs in repeats:
            ok = [r for r in runs if r.get("outcome") == "planned"]
            planning = sum(r["planning_time_s"] for r in ok)
            walls.append(wall)
            overheads.append((slots * wall - planning) / len(runs))
            extras.append(statistics.median(r["wall_time_s"] - r["planning_time_s"] for r in ok))
            planned.append(len(ok))
            cpus.append(cpu / len(runs))
            cores.append(cpu / wall)
        wall = statistics.median(walls)
        cpu_text = "n/a" if way == "ray" else f"{statistics.median(cpus):.2f}"
        core_text = "n/a" if way == "ray" else f"{statistics.median(cores):.2f}"
        print(
            f"{way:<11} {wall:>9.1f} {baseline / wall:>9.2f} {statistics.median(overheads):>17.2f} "
            f"{statistics.median(extras):>19.2f} {cpu_text:>12} {core_text:>6} "
            f"{min(planned):>5}/{n_runs}"
        )
    print(f"a local Ray's start-up and shutdown alone: {ray_alone:.1f} s (inside ray's wall)")


if __name__ == "__main__":
    main()
