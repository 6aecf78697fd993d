"""``hyperjump batch``: the bundled sweep (the baton over two radii and two seeds, half turns)
on the local pool and on a local Ray with two workers, against the single-run CLI; resuming
after a kill; failing runs as rows; the summary and the figure.

Every plan runs in its own process (the runner's and the reference's alike), so these tests
take a while: each baton half turn is a few seconds, 2 at a time on 2 cores.
"""

import csv
import json
import os
import signal
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest
import yaml

from hyperjump import cli
from hyperjump.planner.app import batch
from hyperjump.problems.sweep import load_sweep
from tests.paths import BATON, TASKS

BUNDLED = TASKS / "sweeps" / "baton_radii.yaml"
REQUIRED = (
    "task",
    "params",
    "seed",
    "outcome",
    "reason",
    "segments",
    "jumps",
    "planning_time_s",
    "max_closure_residual",
    "max_rolling_residual",
    "min_margin",
    "csv",
)
#: The keys of a JSON summary that are wall times (they differ from one run to the next).
WALL_TIMES = ("planning_time_s", "timings_s")
#: Longest a test waits for a batch or a plan (s): a guard against a hang, not a measurement.
GUARD_S = 600


def _batch(*argv):
    return cli.main(["batch", *map(str, argv), "--quiet"])


def _table(out):
    return pq.read_table(out / batch.TABLE).to_pylist()


def _stable(rows):
    return [{k: v for k, v in row.items() if k not in batch.VOLATILE_COLUMNS} for row in rows]


@pytest.fixture(scope="module")
def pool_results(tmp_path_factory):
    out = tmp_path_factory.mktemp("pool")
    assert _batch(BUNDLED, "--out", out, "--jobs", 2) == 0
    return out


@pytest.fixture(scope="module")
def ray_results(tmp_path_factory):
    out = tmp_path_factory.mktemp("ray")
    assert _batch(BUNDLED, "--out", out, "--ray", "--jobs", 2) == 0
    return out


@pytest.fixture(scope="module")
def single_runs(tmp_path_factory):
    """Each run of the bundled sweep through ``hyperjump plan``, written by hand (2 at once):
    {(r_o, seed): (CSV bytes, JSON summary)}."""
    out = tmp_path_factory.mktemp("single")
    jobs = {}
    for r_o in ("0.010", "0.012"):
        for seed in (0, 1):
            csv_path, json_path = out / f"{r_o}_{seed}.csv", out / f"{r_o}_{seed}.json"
            command = [sys.executable, "-m", "hyperjump", "plan", str(BATON)]
            command += ["--set", f"r_o={r_o}", "--set", "half_turns=1", "--seed", str(seed)]
            command += ["--time-limit", "60", "--out", str(csv_path), "--json", str(json_path)]
            jobs[(r_o, seed)] = (command, csv_path, json_path)
    keys, running, results = list(jobs), {}, {}
    while keys or running:
        while keys and len(running) < 2:
            key = keys.pop(0)
            running[key] = subprocess.Popen(jobs[key][0], stdout=subprocess.DEVNULL)
        key, child = next(iter(running.items()))
        assert child.wait(timeout=GUARD_S) == 0
        del running[key]
        _, csv_path, json_path = jobs[key]
        results[key] = (csv_path.read_bytes(), json.loads(json_path.read_text()))
    return results


# ---------------------------------------------------------------- pool, Ray, single runs


@pytest.mark.slow
def test_the_table_has_a_row_per_run_with_the_required_columns(pool_results):
    rows = _table(pool_results)
    assert len(rows) == 4
    for name in REQUIRED:
        assert name in rows[0]
    assert [(json.loads(r["params"]), r["seed"]) for r in rows] == [
        ({"r_o": "0.010", "half_turns": "1"}, 0),
        ({"r_o": "0.010", "half_turns": "1"}, 1),
        ({"r_o": "0.012", "half_turns": "1"}, 0),
        ({"r_o": "0.012", "half_turns": "1"}, 1),
    ]
    for row in rows:
        assert row["task"] == "../baton.yaml"
        assert (row["outcome"], row["reason"], row["exit_code"]) == ("planned", None, 0)
        assert row["segments"] == 6
        assert row["jumps"] == 3
        assert row["planning_time_s"] > 0
        assert 0 <= row["max_closure_residual"] < 1e-9
        assert (pool_results / row["csv"]).is_file()
        assert row["csv"] == f"runs/{row['run']}/plan.csv"  # relative to RESULTS_DIR
    copy = list(csv.DictReader((pool_results / batch.TABLE_CSV).open()))
    assert [r["run"] for r in copy] == [r["run"] for r in rows]
    assert [float(r["min_margin"]) for r in copy] == [r["min_margin"] for r in rows]
    assert all(r["reason"] == "" for r in copy)  # no value: an empty cell


@pytest.mark.slow
def test_pool_and_ray_give_the_same_table(pool_results, ray_results):
    pool, ray = _table(pool_results), _table(ray_results)
    assert _stable(pool) == _stable(ray)
    assert all(r["host"] for r in pool + ray)


def _without_wall_times(summary):
    """A summary without the smoothing's wall times (each run measures its own)."""
    smoothing = summary.get("smoothing")
    if smoothing is None:
        return summary
    segments = [{k: v for k, v in s.items() if k != "solve_time_s"} for s in smoothing["segments"]]
    kept = {k: v for k, v in smoothing.items() if k not in ("time_s", "build_time_s")}
    return {**summary, "smoothing": {**kept, "segments": segments}}


@pytest.mark.slow
@pytest.mark.parametrize("results", ["pool_results", "ray_results"])
def test_each_run_writes_what_the_single_run_cli_writes(results, single_runs, request):
    out = request.getfixturevalue(results)
    for row in _table(out):
        reference_csv, reference_json = single_runs[(json.loads(row["params"])["r_o"], row["seed"])]
        assert (out / row["csv"]).read_bytes() == reference_csv
        written = json.loads((out / row["json"]).read_text())
        assert written.pop("planning_time_s") > 0
        written.pop("timings_s")  # wall time per stage
        timeless = {k: v for k, v in reference_json.items() if k not in WALL_TIMES}
        assert _without_wall_times(written) == _without_wall_times(timeless)


@pytest.mark.slow
def test_a_second_batch_skips_every_run_done(pool_results, tmp_path, capsys):
    before = {p: p.stat().st_mtime_ns for p in pool_results.glob("runs/*/*")}
    rows = _table(pool_results)
    assert _batch(BUNDLED, "--out", pool_results) == 0
    assert "4 runs: 4 done before, 0 run" in capsys.readouterr().out
    assert {p: p.stat().st_mtime_ns for p in pool_results.glob("runs/*/*")} == before
    assert _table(pool_results) == rows


@pytest.mark.slow
def test_summary_groups_by_a_parameter_and_plots(pool_results, tmp_path, capsys):
    figure = tmp_path / "sweep.png"
    assert cli.main(["batch", "--summary", str(pool_results), "--plot", str(figure)]) == 0
    out = capsys.readouterr().out
    assert f"{pool_results}: 4 runs: 4 planned, 0 failed" in out
    lines = {line.split()[0]: line.split() for line in out.splitlines()[2:4]}
    assert set(lines) == {"0.010", "0.012"}  # the swept parameter; half_turns is not swept
    assert all(line[1:4] == ["2", "2", "100"] for line in lines.values())
    assert figure.read_bytes().startswith(b"\x89PNG")
    assert cli.main(["batch", "--summary", str(pool_results), "--plot"]) == 0  # the default
    assert (pool_results / "summary.png").read_bytes().startswith(b"\x89PNG")
    capsys.readouterr()
    assert cli.main(["batch", "--summary", str(pool_results), "--by", "seed"]) == 0
    out = capsys.readouterr().out
    groups = [line.split()[:3] for line in out.splitlines()[2:4]]
    assert groups == [["0", "2", "2"], ["1", "2", "2"]]


# ---------------------------------------------------------------- resuming after a kill


@pytest.mark.slow
def test_resuming_after_a_kill_runs_only_what_is_missing(tmp_path, single_runs, capsys):
    """One run at a time; the batch (and its plan processes) are killed with SIGKILL as soon
    as one run is recorded: no half-written file, and the next batch runs only the rest."""
    sweep = tmp_path / "sweep.yaml"
    data = yaml.safe_load(BUNDLED.read_text())
    data.update(tasks=[str(BATON)], grid={"r_o": ["0.010"], "half_turns": 1})
    sweep.write_text(yaml.safe_dump(data))
    out = tmp_path / "results"
    command = [sys.executable, "-m", "hyperjump", "batch", str(sweep), "--out", str(out)]
    child = subprocess.Popen([*command, "--jobs", "1"], start_new_session=True)
    deadline = time.monotonic() + GUARD_S
    while not list(out.glob("runs/*/row.json")):
        assert child.poll() is None, "the batch ended before it was killed"
        assert time.monotonic() < deadline
        time.sleep(0.05)
    os.killpg(child.pid, signal.SIGKILL)
    child.wait()
    done = {p.parent.name: p.stat().st_mtime_ns for p in out.glob("runs/*/row.json")}
    assert 1 <= len(done) <= 2
    for plan in out.glob("runs/*/plan.csv"):  # whatever is there is whole
        assert plan.read_bytes() in {single_runs[("0.010", s)][0] for s in (0, 1)}
    assert _batch(sweep, "--out", out) == 0
    assert f"2 runs: {len(done)} done before, {2 - len(done)} run" in capsys.readouterr().out
    assert {n: (out / "runs" / n / "row.json").stat().st_mtime_ns for n in done} == done
    rows = _table(out)
    assert [r["outcome"] for r in rows] == ["planned", "planned"]
    for row in rows:
        assert (out / row["csv"]).read_bytes() == single_runs[("0.010", row["seed"])][0]
    assert not list(out.rglob("*.tmp"))


# ---------------------------------------------------------------- failures are rows


@pytest.mark.slow
def test_failing_runs_are_rows_with_their_reason(tmp_path, capsys, monkeypatch):
    """A radius the schema refuses (exit 1), one whose start crosses a joint limit (exit 2);
    then runs killed at their timeout (their plan processes stand-ins that never end, so the
    timeout is reached however fast the machine plans). The batch goes on and writes its
    table; a second batch runs the failed ones again."""
    sweep = tmp_path / "sweep.yaml"
    data = {"tasks": [str(BATON)], "grid": {"r_o": ["-0.01", "0.2"]}, "seeds": [3]}
    sweep.write_text(yaml.safe_dump(data))
    out = tmp_path / "results"
    assert _batch(sweep, "--out", out, "--jobs", 2) == 0
    printed = capsys.readouterr().out
    assert "2 runs: 0 done before, 2 run (0 planned, 2 failed)" in printed
    bad, infeasible = _table(out)
    assert (bad["outcome"], bad["exit_code"], bad["seed"]) == ("bad_input", 1, 3)
    assert "object.surface.radius = 'r_o' (= -0.01): expected a value > 0" in bad["reason"]
    assert (infeasible["outcome"], infeasible["exit_code"]) == ("infeasible", 2)
    assert infeasible["reason"].startswith("the start crosses the limit joint:")
    for row in (bad, infeasible):
        assert row["csv"] is None
        assert row["segments"] is None
        assert row["wall_time_s"] > 0
        assert not (out / "runs" / row["run"] / "plan.csv").exists()
        assert "hyperjump: " in (out / "runs" / row["run"] / "log.txt").read_text()
    assert "failed runs:" in printed
    assert _batch(sweep, "--out", out) == 0
    assert "2 runs: 0 done before, 2 run" in capsys.readouterr().out

    never_ends = tmp_path / "never_ends"
    never_ends.write_text("#!/bin/sh\nexec sleep 600\n")
    never_ends.chmod(0o755)
    monkeypatch.setattr(sys, "executable", str(never_ends))  # the interpreter of plan processes
    assert _batch(sweep, "--out", tmp_path / "timeout", "--timeout", "0.5") == 0
    rows = _table(tmp_path / "timeout")
    assert [r["outcome"] for r in rows] == ["timeout", "timeout"]
    assert rows[0]["reason"] == "not done within the timeout of 0.5 s"
    assert rows[0]["exit_code"] is None


@pytest.mark.parametrize(
    ("code", "stderr", "outcome", "reason"),
    [
        (0, "", "planned", None),
        (-11, "", "crashed", "killed by SIGSEGV"),
        (-9, "Fatal Python error: x\n", "crashed", "killed by SIGKILL (Fatal Python error: x)"),
        (3, "hyperjump: internal error: KeyError: 'x'\n", "error", "internal error: KeyError: 'x'"),
        (
            2,
            "WARNING a: b\nhyperjump: infeasible: no jump (no output written)\n",
            "infeasible",
            "no jump",
        ),
        (
            1,
            "hyperjump: t.yaml: a = 1: expected b\nt.yaml: c: missing\n",
            "bad_input",
            "t.yaml: a = 1: expected b; t.yaml: c: missing",
        ),
        (7, "something odd\n", "crashed", "exit code 7: something odd"),
        (
            130,
            "hyperjump: interrupted; nothing was written\n",
            "interrupted",
            "interrupted; nothing was written",
        ),
    ],
)
def test_classify_exit_codes(code, stderr, outcome, reason):
    assert batch.classify(code, stderr) == (outcome, reason)


def test_a_task_file_that_changed_since_the_sweep_was_read_is_an_error(tmp_path):
    task = tmp_path / "task.yaml"
    task.write_text(BATON.read_text())
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(yaml.safe_dump({"tasks": ["task.yaml"]}))
    (run,) = load_sweep(sweep).runs
    task.write_text(BATON.read_text() + "# changed\n")
    result = batch.execute(run, timeout_s=60)
    assert result.outcome == "error"
    assert "is not the one the sweep read" in result.reason
    task.unlink()
    assert "cannot read the task file" in batch.execute(run, timeout_s=60).reason


def test_ray_missing_says_how_to_install_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    out = tmp_path / "results"
    assert _batch(BUNDLED, "--out", out, "--ray") == 1
    err = capsys.readouterr().err
    assert "pip install 'hyperjump[cluster]'" in err
    assert "Traceback" not in err
    assert not out.exists()
